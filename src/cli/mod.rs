//! The subcommands of the `penumbra` binary: each file holds a subcommand's
//! flags (clap) and its printing; the work is a library call.

pub mod compare;
pub mod merge;
pub mod radiosity;
pub mod render;
pub mod sequence;

use std::time::Duration;

use penumbra::diagnostic::Diagnostic;

/// The extra images `--aov` can ask for.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AovArg {
    Variance,
}

/// Parses the `-D NAME=VALUE` scene parameters.
pub fn parse_defines(defines: &[String]) -> Result<Vec<(String, String)>, Diagnostic> {
    defines
        .iter()
        .map(|d| match d.split_once('=') {
            Some((k, v)) if !k.is_empty() => Ok((k.to_string(), v.to_string())),
            _ => Err(Diagnostic::new(format!("-D expects NAME=VALUE, got '{d}'"))),
        })
        .collect()
}

/// A positive, finite number of seconds (saturating: see
/// [`penumbra::params::positive_duration`]); else `complaint, got TEXT`.
pub fn positive_seconds(text: &str, complaint: &str) -> Result<Duration, String> {
    let t: f64 = text.parse().map_err(|e| format!("{e}"))?;
    penumbra::params::positive_duration(t).ok_or_else(|| format!("{complaint}, got {t}"))
}

/// Warns about samples that were NaN or infinite (recorded as 0).
pub fn warn_rejected(film: &penumbra::film::Film) {
    if film.rejected_samples > 0 {
        eprintln!("warning: {} samples were NaN or infinite and were recorded as 0", film.rejected_samples);
    }
}

/// The radiosity summary lines of `render` and `radiosity`.
/// Says on stderr that Ctrl-C stopped the radiosity solve early (the
/// process then ends with status 130 after writing what it shows).
pub fn report_interrupted_solve(solution: &penumbra::radiosity::Solution) {
    let s = &solution.stats;
    if s.interrupted {
        eprintln!(
            "interrupted: the radiosity solve stopped after {} shots, {} sweeps (unshot fraction {:.3e}); the solution \
             so far is displayed",
            s.shots, s.sweeps, s.unshot_fraction
        );
    }
}

pub fn print_radiosity_summary(solution: &penumbra::radiosity::Solution, seconds: f64) {
    let s = &solution.stats;
    outln!(
        "radiosity   {} patches, {} elements, {} vertices (patch size {:.4}); {} shots, {} sweeps, unshot fraction {:.3e}",
        s.patches, s.elements, s.vertices, s.patch_size, s.shots, s.sweeps, s.unshot_fraction
    );
    outln!(
        "            meshing {:.3} s | set-up {:.3} s | solve {:.3} s | preprocess total {:.3} s",
        s.meshing.as_secs_f64(),
        s.setup.as_secs_f64(),
        s.solve.as_secs_f64(),
        seconds
    );
}
