//! Issue 17's robustness tests: each row of the adversarial table as a test
//! that runs the `penumbra` binary (or the library) on a hostile input and
//! asserts a clear error, a bounded resource or a kept result.
//!
//! - `integrity`: checksummed render states and parts, resume checks, the
//!   corruption fuzzer.
//! - `resources`: memory budgets (`RLIMIT_AS`, `--memory-limit`), sizes read
//!   from files, non-regular files, thread counts.
//! - `outputs`: output paths checked before work starts, temporary files,
//!   numbers validated where they enter.
//! - `interrupt`: degenerate geometry, BVH build on duplicates, Ctrl-C in
//!   every phase.

mod common_cli;
mod integrity;
mod interrupt;
mod outputs;
mod resources;
