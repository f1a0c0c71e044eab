//! Random numbers, samplers, and warps from the unit square to directions and
//! points. Every warp comes as a triple: `sample_*`, `*_pdf` (with its measure
//! in the name or the doc comment) and `invert_*`.

mod distribution;
mod rng;
mod sampler;
pub mod warp;

pub use distribution::Distribution1D;
pub use rng::{hash_combine, Pcg32};
pub use sampler::{IndependentSampler, Sampler};
