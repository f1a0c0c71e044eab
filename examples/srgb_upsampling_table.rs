//! Writes penumbra's sRGB → spectrum upsampling table (Jakob and Hanika
//! 2019; the optimization is `penumbra::spectrum::upsampling_fit`, the file
//! format `penumbra::spectrum::upsampling`), or measures the round-trip
//! error of several resolutions.
//!
//!     cargo run --profile ci --example srgb_upsampling_table -- write RES OUT.coeff
//!     cargo run --profile ci --example srgb_upsampling_table -- measure RES [RES …]
//!
//! `write` prints the provenance (resolution, fits, Gauss–Newton iterations,
//! residuals, time, size) as Markdown lines for `src/spectrum/data/README.md`.
//! `measure` fits each resolution in memory and prints a table row per
//! resolution: file size, fitting time and the round-trip error RGB → table →
//! spectrum → RGB over the grid {0, 1/32, …, 1}³ (35937 colours).
//!
//! Why a Rust example: it runs the library's own fit (the same CIE tables,
//! D65, Y_n and balanced matrix as the film, so the table cannot drift from
//! the renderer), the unit tests call the same `fit_column` to check that
//! the committed table is reproduced, and the 3·n³ fits take seconds.
use std::time::Instant;

use penumbra::spectrum::upsampling::RgbUpsamplingTable;
use penumbra::spectrum::upsampling_fit::{fit_table, round_trip_errors, FitStatistics};

fn threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

fn fit(resolution: usize) -> Result<(RgbUpsamplingTable, FitStatistics, f64), String> {
    let start = Instant::now();
    let (table, stats) = fit_table(resolution, threads())?;
    Ok((table, stats, start.elapsed().as_secs_f64()))
}

/// Round-trip errors over the grid {0, 1/steps, …, 1}³: (max, 99th
/// percentile, mean, the worst colour).
fn round_trip(table: &RgbUpsamplingTable, steps: usize) -> (f64, f64, f64, [f32; 3]) {
    let mut errors = round_trip_errors(table, steps);
    errors.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (max, worst) = errors[errors.len() - 1];
    let p99 = errors[(errors.len() * 99) / 100].0;
    let mean = errors.iter().map(|e| e.0).sum::<f64>() / errors.len() as f64;
    (max, p99, mean, worst)
}

fn run(args: &[String]) -> Result<(), String> {
    let usage = "usage: srgb_upsampling_table write RES OUT.coeff | measure RES [RES ...]";
    let parse = |s: &String| s.parse::<usize>().map_err(|_| format!("not a resolution: {s}\n{usage}"));
    match args.first().map(String::as_str) {
        Some("write") if args.len() == 3 => {
            let resolution = parse(&args[1])?;
            let (table, stats, seconds) = fit(resolution)?;
            let bytes = table.to_bytes();
            std::fs::write(&args[2], &bytes).map_err(|e| format!("{}: {e}", args[2]))?;
            let (max, p99, mean, worst) = round_trip(&table, 32);
            println!("- resolution: {resolution} (3 x {resolution}^3 nodes)");
            println!(
                "- fits: {}, Gauss-Newton iterations: {} in all, at most {} per fit",
                stats.fits, stats.iterations, stats.max_iterations
            );
            println!(
                "- largest final residual (z > 0): {:.3e} dE*ab; fits above 1e-3 dE*ab: {}",
                stats.max_residual, stats.unconverged
            );
            println!("- fitting time: {seconds:.1} s on {} threads", threads());
            println!("- size: {} bytes", bytes.len());
            println!("- round trip over {{0, 1/32, ..., 1}}^3: max {max:.2e} (at {worst:?}), 99th percentile {p99:.2e}, mean {mean:.2e}");
            Ok(())
        }
        Some("measure") if args.len() >= 2 => {
            println!("| resolution | size | fitting time | max round-trip error | 99th percentile | mean | worst colour | GN iterations (max) |");
            println!("|---|---|---|---|---|---|---|---|");
            for arg in &args[1..] {
                let resolution = parse(arg)?;
                let (table, stats, seconds) = fit(resolution)?;
                let (max, p99, mean, worst) = round_trip(&table, 32);
                println!(
                    "| {resolution} | {:.2} MB | {seconds:.1} s | {max:.2e} | {p99:.2e} | {mean:.2e} | {worst:?} | {} ({}) |",
                    table.to_bytes().len() as f64 / 1e6,
                    stats.iterations,
                    stats.max_iterations
                );
            }
            Ok(())
        }
        _ => Err(usage.into()),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Err(message) = run(&args) {
        eprintln!("{message}");
        std::process::exit(2);
    }
}
