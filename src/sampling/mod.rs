//! Random numbers, samplers, and warps from the unit square to directions and
//! points. Every warp comes as a triple: `sample_*`, `*_pdf` (with its measure
//! in the name or the doc comment) and `invert_*`.

mod distribution;
mod rng;
mod sampler;
mod sobol;
pub mod warp;

pub use distribution::{CellSample, Distribution1D, Distribution2D};
pub use rng::{hash_combine, Pcg32};
pub use sampler::{IndependentSampler, Sampler, SamplerSettings};
pub use sobol::SobolSampler;

/// Which sampler renders (Mitsuba's `<sampler type=...>`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SamplerKind {
    /// `independent`: uncorrelated random numbers.
    #[default]
    Independent,
    /// `ldsampler`: padded Owen-scrambled (0,2)-sequences.
    LowDiscrepancy,
}

impl SamplerKind {
    /// The Mitsuba plugin name.
    pub fn name(&self) -> &'static str {
        match self {
            SamplerKind::Independent => "independent",
            SamplerKind::LowDiscrepancy => "ldsampler",
        }
    }
}
