//! `penumbra compare`: error metrics of an image against a reference, and a
//! block z-test when the variances of both are known.

use std::path::PathBuf;

use penumbra::diagnostic::Diagnostic;
use penumbra::film::write_png;
use penumbra::io::output_plan::{FileKind, OutputPlan};

#[derive(clap::Args)]
pub struct CompareArgs {
    /// The image under test.
    test: PathBuf,
    /// The reference. If NAME.var.exr and NAME.json (with "spp") lie beside
    /// it, as reference/render.py writes them, they are used for the z-test.
    reference: PathBuf,
    /// Per-pixel variance of one sample of the test image (as written by
    /// `render --aov variance`); enables the z-test together with --test-spp.
    #[arg(long)]
    test_variance: Option<PathBuf>,
    /// Samples per pixel of the test image.
    #[arg(long)]
    test_spp: Option<f64>,
    /// Exit with an error unless the two images are identical bit for bit.
    #[arg(long)]
    expect_identical: bool,
    /// Block edge in pixels for the z-test.
    #[arg(long, default_value_t = 16)]
    block: u32,
    /// Write a false-color image of the signed luminance difference (red:
    /// test brighter, blue: darker; full color at the 99th percentile).
    #[arg(long)]
    diff: Option<PathBuf>,
}

pub fn run(args: CompareArgs) -> Result<(), Diagnostic> {
    use penumbra::stats::compare::{block_z_test, image_z, metrics, sidak_z, Estimate, Reference};
    if let Some(spp) = args.test_spp {
        if !(spp.is_finite() && spp >= 1.0) {
            return Err(Diagnostic::new(format!("--test-spp must be at least 1, got {spp}")));
        }
    }
    for note in output_plan(&args).check()? {
        eprintln!("note: {note}");
    }
    let test = penumbra::film::read_exr(&args.test)?;
    let reference_mean = penumbra::film::read_exr(&args.reference)?;
    let m = metrics(&test, &reference_mean)?;
    outln!("MSE         {:.6e}", m.mse);
    outln!("relMSE      {:.6e}  (ε = 0.01)", m.rel_mse);
    outln!("SMAPE       {:.6e}", m.smape);
    outln!("max |Δ|     {:.6e}", m.max_abs);
    outln!("mean test   {:.6} {:.6} {:.6}", m.mean_a[0], m.mean_a[1], m.mean_a[2]);
    outln!("mean ref    {:.6} {:.6} {:.6}", m.mean_b[0], m.mean_b[1], m.mean_b[2]);
    if !m.all_finite() {
        outln!(
            "non-finite  test {}, reference {} of {} values are NaN or ±inf (left out of the metrics above)",
            m.non_finite_a,
            m.non_finite_b,
            test.pixels.len() * 3
        );
    }
    let differing = penumbra::stats::compare::differing_values(&test, &reference_mean)?;
    let values = test.pixels.len() * 3;
    match differing {
        0 => outln!("identical   yes, bit for bit ({values} values)"),
        n => outln!("identical   no: {n} of {values} values differ in their bits"),
    }
    // Without its NAME.json the reference has no variance: no z-test. With
    // it, a broken one (an "spp" of 0) is an error, not a skipped test.
    let reference = match Reference::load(&args.reference) {
        Ok(r) => Some(r),
        Err(e) if Reference::sidecars(&args.reference)[1].exists() => return Err(e),
        Err(_) => None,
    };
    let verdict = match (&args.test_variance, args.test_spp, &reference) {
        (Some(var_path), Some(spp), Some(reference)) => {
            let variance = penumbra::film::read_exr(var_path)?;
            let ours = Estimate { mean: &test, variance: &variance, spp };
            let blocks = block_z_test(ours, reference.estimate(), args.block.max(1))?;
            let critical = sidak_z(1e-3, blocks.tests);
            let global = image_z(ours, reference.estimate())?;
            outln!(
                "block z     max |z| = {:.2} at block ({}, {}) channel {} (critical {:.2} for α = 1e-3 over {} tests), var(z) = {:.3}",
                blocks.max_abs_z, blocks.worst.0, blocks.worst.1, blocks.worst.2, critical, blocks.tests, blocks.z_variance
            );
            outln!("image z     {:.2} {:.2} {:.2}", global[0], global[1], global[2]);
            let pass = blocks.max_abs_z < critical && global.iter().all(|z| z.abs() < 4.5);
            outln!(
                "verdict     {}",
                if pass { "consistent with the reference" } else { "DIFFERENT from the reference" }
            );
            Some(pass)
        }
        _ => {
            outln!("block z     skipped (needs --test-variance, --test-spp and NAME.var.exr + NAME.json beside the reference)");
            None
        }
    };
    if let Some(path) = &args.diff {
        write_png(path, &penumbra::stats::compare::false_color_difference(&test, &reference_mean)?)?;
        outln!("wrote       {}", path.display());
    }
    if args.expect_identical && differing > 0 {
        return Err(Diagnostic::new(format!(
            "{} and {} are not identical: {differing} of {values} values differ",
            args.test.display(),
            args.reference.display()
        )));
    }
    if !m.all_finite() {
        let mut which = Vec::new();
        for (count, path) in [(m.non_finite_a, &args.test), (m.non_finite_b, &args.reference)] {
            if count > 0 {
                which.push(format!("{} holds {count} NaN or infinite values", path.display()));
            }
        }
        return Err(Diagnostic::new(format!("{}: the comparison is not valid", which.join("; "))));
    }
    match verdict {
        Some(false) => Err(Diagnostic::new("the images differ beyond their noise")),
        _ => Ok(()),
    }
}

/// What `compare` writes (`--diff`) and reads (the images, the variances,
/// the reference's JSON).
fn output_plan(args: &CompareArgs) -> OutputPlan {
    let mut plan = OutputPlan::new();
    plan.output_opt(args.diff.as_ref(), "--diff", FileKind::Png);
    plan.input(&args.test, "the image under test");
    plan.input(&args.reference, "the reference");
    plan.inputs(args.test_variance.as_slice(), "the test variance (--test-variance)");
    plan.inputs(&penumbra::stats::compare::Reference::sidecars(&args.reference), "the reference's variance or JSON");
    plan
}
