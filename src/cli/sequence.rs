//! `penumbra render --frames N`: the progress and summary of a frame
//! sequence (the sequence itself is `penumbra::render::sequence`).

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use penumbra::diagnostic::Diagnostic;
use penumbra::integrator::Integrator;
use penumbra::render::sequence::{self, FrameReport, RadiosityWork, Sequence, SequenceObserver, SequenceOptions};
use penumbra::render::session::{state_path, SessionObserver};

use super::render::ProgressDisplay;

/// Prints a sequence's progress ("frame k/N" before the bar) and, unless
/// quiet, one summary line per frame.
pub struct Printer {
    quiet: bool,
    visible: bool,
}

impl Printer {
    pub fn new(quiet: bool, visible: bool) -> Self {
        Printer { quiet, visible }
    }
}

/// "built 8 shapes, BVH; reused 2 textures; radiosity solved (412 shots)".
fn work_text(report: &FrameReport) -> String {
    let w = &report.work;
    let mut built = Vec::new();
    let mut reused = Vec::new();
    let count = |n: usize, what: &str, into: &mut Vec<String>| {
        if n > 0 {
            into.push(format!("{n} {what}"));
        }
    };
    count(w.shapes_built, "shapes", &mut built);
    count(w.textures_built, "textures", &mut built);
    count(w.shapes_reused, "shapes", &mut reused);
    count(w.textures_reused, "textures", &mut reused);
    match w.bvh_built {
        true => built.push("BVH".into()),
        false => reused.push("BVH".into()),
    }
    let mut text = format!("built {}", if built.is_empty() { "nothing".into() } else { built.join(", ") });
    if !reused.is_empty() {
        text += &format!("; reused {}", reused.join(", "));
    }
    match w.radiosity {
        Some(RadiosityWork::Solved { shots }) => text += &format!("; radiosity solved ({shots} shots)"),
        Some(RadiosityWork::Reused) => text += "; radiosity reused (0 shots)",
        Some(RadiosityWork::Updated { shots }) => text += &format!("; radiosity updated ({shots} shots)"),
        None => {}
    }
    text
}

impl SequenceObserver for Printer {
    fn frame_started(&self, k: u32, frames: u32, pixel_samples: Option<u64>) -> Box<dyn SessionObserver> {
        let display = ProgressDisplay::new(self.visible, pixel_samples);
        let template = match pixel_samples {
            None => format!("frame {k}/{frames} {{spinner}} [{{elapsed_precise}}] {{pos}} pixel samples"),
            Some(_) => format!("frame {k}/{frames} {{spinner}} [{{elapsed_precise}}] [{{wide_bar}}] {{percent:>3}}%"),
        };
        if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
            display.0.set_style(style);
        }
        Box::new(display)
    }

    fn warning(&self, warning: &Diagnostic) {
        match warning.to_string().strip_prefix("note: ") {
            Some(note) => eprintln!("note: {note}"),
            None => eprintln!("warning: {warning}"),
        }
    }

    fn frame_done(&self, report: &FrameReport) {
        let loaded = report.session.loaded();
        if let Integrator::Radiosity(r) = &loaded.integrator {
            super::report_interrupted_solve(r.solution());
        }
        if report.outcome.interrupted || self.quiet {
            return;
        }
        super::warn_rejected(&report.outcome.film);
        let defines: Vec<String> = report.overrides.iter().map(|(k, v)| format!("-D {k}={v}")).collect();
        let ldr = report.session.ldr_output(&report.output).0;
        outln!(
            "frame {:<5} {}  {}  load {:.3} s | BVH {:.3} s | preprocess {:.3} s | render {:.3} s | frame {:.3} s  \
             wrote {}{}",
            report.index,
            defines.join(" "),
            work_text(report),
            loaded.load_time.as_secs_f64(),
            loaded.bvh_time.as_secs_f64(),
            loaded.preprocess_time.as_secs_f64(),
            report.outcome.stats.time.as_secs_f64(),
            report.seconds,
            report.output.display(),
            if report.session.writes_exr(&report.output) { format!(" and {}", ldr.display()) } else { String::new() }
        );
    }
}

/// Renders the sequence and prints its summary (or, after a Ctrl-C, what
/// was kept and how to go on).
pub fn run(
    sequence: &Sequence,
    options: &SequenceOptions,
    output: Option<&Path>,
    printer: &Printer,
    cancel: &AtomicBool,
) -> Result<(), Diagnostic> {
    let start = Instant::now();
    let rendering = penumbra::interrupt::enter(penumbra::interrupt::Phase::Rendering);
    let outcome = sequence::render(sequence, options, output, printer, cancel)?;
    drop(rendering);
    let (n, frames) = (sequence.frames(), &outcome.frames);
    if outcome.interrupted {
        if let Some(&k) = frames.last() {
            let out = output.map(|o| sequence.frame_output(o, k));
            let state = out.as_deref().map(state_path).map(|p| p.display().to_string()).unwrap_or_default();
            eprintln!(
                "interrupted in frame {k} of 0..{n}: frames {}..{k} are done, frame {k} is written as far as it got; \
                 continue with --frames {n} --frame-range {k}..{} --resume {state} (and the same -D values)",
                frames[0], options.frames.end
            );
        }
        return Ok(());
    }
    if printer.quiet {
        return Ok(());
    }
    let seconds = start.elapsed().as_secs_f64();
    let c = outcome.counters;
    outln!(
        "sequence    {} frames in {seconds:.3} s ({:.3} s per frame); BVH built {}× (reused {}×), shapes built {} \
         (reused {}), textures read {} (reused {})",
        frames.len(),
        seconds / frames.len().max(1) as f64,
        c.bvh_builds,
        c.bvh_reuses,
        c.shapes_built,
        c.shapes_reused,
        c.textures_built,
        c.textures_reused
    );
    if let Some(preview) = &outcome.preview {
        outln!("preview     {}", preview.display());
    }
    Ok(())
}
