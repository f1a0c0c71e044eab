//! The `penumbra` command line: parse the flags, call the library, report.
//! Each subcommand's flags and printing are in `cli/`; the work is done by
//! the library (`penumbra::render::session` and its neighbours).

/// `println!` that ignores a closed stdout: `penumbra compare … | head`
/// must not panic on a broken pipe, and a finished render's summary must not
/// abort the process after its images are written.
macro_rules! outln {
    () => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout());
    }};
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// `print!` that ignores a closed stdout (see `outln!`).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

mod cli;

use std::process::ExitCode;

use penumbra::interrupt;

use clap::{Parser, Subcommand};

/// penumbra: a physically based path tracer for Mitsuba 3 scenes.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Memory budget for what input asks to allocate (films, images, meshes,
    /// radiosity): bytes, or a size like 512M or 2G. Default: the smallest of
    /// the available memory, the address-space limit (ulimit -v) and the
    /// cgroup memory limit. Input beyond it is refused before allocating.
    #[arg(long, global = true, value_name = "SIZE", value_parser = penumbra::io::limits::parse_size)]
    memory_limit: Option<u64>,
}

#[derive(Subcommand)]
enum Command {
    /// Render a Mitsuba 3 XML scene to a linear EXR plus an sRGB PNG preview.
    Render(cli::render::RenderArgs),
    /// Compare two EXR images: error metrics, and a block z-test when the
    /// variances of both are known.
    Compare(cli::compare::CompareArgs),
    /// Solve a scene by radiosity: mesh, form factors, progressive
    /// refinement; export the mesh with per-vertex radiosity (PLY) and
    /// render views of the solution.
    Radiosity(cli::radiosity::RadiosityArgs),
    /// Merge parts of a render (written by `render --samples A..B` and/or
    /// `--crop`) into its image: exact, so the parts of a render merge into
    /// the one-machine image bit for bit.
    Merge(cli::merge::MergeArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    penumbra::io::limits::set_memory_limit(cli.memory_limit);
    // Ctrl-C while loading: leave at once (nothing to keep). While solving
    // or rendering: stop after the work in flight and write what was done
    // (`penumbra::interrupt`). Ctrl-C again: leave at once. `exit` runs no
    // destructors, so the temporary files of writes in flight are removed
    // first.
    let _ = ctrlc::set_handler(|| {
        let phase = interrupt::phase();
        if phase == interrupt::Phase::Loading {
            eprintln!("\ninterrupted before anything was rendered: nothing written");
            penumbra::io::atomic::remove_partial_files();
            std::process::exit(130);
        }
        if interrupt::request() {
            penumbra::io::atomic::remove_partial_files();
            std::process::exit(130);
        }
        match phase {
            interrupt::Phase::Solving => eprintln!(
                "\ninterrupt: stopping the radiosity solve; its solution so far is displayed (Ctrl-C again to abort)"
            ),
            _ => eprintln!("\ninterrupt: finishing the tiles in flight and writing the image (Ctrl-C again to abort)"),
        }
    });
    let result = match cli.command {
        Command::Render(args) => cli::render::run(args, interrupt::flag()),
        Command::Compare(args) => cli::compare::run(args),
        Command::Radiosity(args) => cli::radiosity::run(args),
        Command::Merge(args) => cli::merge::run(args),
    };
    match result {
        Ok(()) if interrupt::happened() => ExitCode::from(130),
        Ok(()) => ExitCode::SUCCESS,
        // An error is reported even after a Ctrl-C (a state that could not
        // be written must say so), with the interruption's status.
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if interrupt::happened() { 130 } else { 1 })
        }
    }
}
