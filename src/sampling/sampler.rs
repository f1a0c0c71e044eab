//! Samplers: the source of every random number an integrator uses.
//!
//! A sampler is positioned on a (pixel, sample index) pair by
//! [`Sampler::start_sample`] and then hands out dimensions in order. Its state
//! depends only on the scene seed, the pixel and the sample index, never on
//! the thread or tile that renders it, so images are reproducible bit for bit.
//!
//! Mitsuba's `<sampler>` plugins, read by [`SamplerSettings::from_props`]:
//! `independent` ([`IndependentSampler`]) and `ldsampler`
//! ([`super::SobolSampler`]: padded Owen-scrambled (0,2)-sequences);
//! `stratified`, `multijitter` and `orthogonal` are rendered as `ldsampler`,
//! with a warning.
//!
//! | Parameter      | Type    | Default | Meaning                                   |
//! |----------------|---------|---------|-------------------------------------------|
//! | `sample_count` | integer | 4       | samples per pixel, ≥ 1                    |
//! | `seed`         | integer | 0       | scene seed, ≥ 0                           |
//! | `jitter`       | boolean | true    | `stratified`, `multijitter`: accepted, unused |
//! | `strength`     | float   | —       | `orthogonal`: accepted, unused            |

use glam::{UVec2, Vec2};

use crate::diagnostic::{Diagnostic, Result};
use crate::loader::props::Props;

use super::rng::{hash_combine, Pcg32};
use super::SamplerKind;

/// What the scene's `<sampler>` asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplerSettings {
    /// Which sampler.
    pub kind: SamplerKind,
    /// Samples per pixel.
    pub sample_count: u32,
    /// Scene seed.
    pub seed: u64,
}

impl Default for SamplerSettings {
    /// Mitsuba's: `independent`, 4 samples per pixel, seed 0.
    fn default() -> Self {
        Self { kind: SamplerKind::Independent, sample_count: 4, seed: 0 }
    }
}

impl SamplerSettings {
    /// Reads the `<sampler>` of plugin `plugin` (warnings for samplers
    /// rendered as another go to `warnings`).
    pub fn from_props(props: &Props, plugin: &str, warnings: &mut Vec<Diagnostic>) -> Result<Self> {
        let defaults = Self::default();
        let sample_count = props.integer_in("sample_count", defaults.sample_count as i64, 1, u32::MAX as i64)? as u32;
        let seed = props.integer_in("seed", defaults.seed as i64, 0, i64::MAX)? as u64;
        let kind = match plugin {
            "independent" => SamplerKind::Independent,
            "ldsampler" => SamplerKind::LowDiscrepancy,
            "stratified" | "multijitter" | "orthogonal" => {
                props.boolean("jitter", true)?;
                props.float_opt("strength")?;
                warnings.push(
                    props.error("this sampler is not implemented: using 'ldsampler' (stratified (0,2)-sequences)"),
                );
                SamplerKind::LowDiscrepancy
            }
            _ => return Err(props.error("unsupported sampler; supported: independent, ldsampler")),
        };
        Ok(Self { kind, sample_count, seed })
    }
}

/// A stream of sample values in [0, 1) for one (pixel, sample index).
pub trait Sampler {
    /// Positions the sampler on sample `index` of `pixel`.
    fn start_sample(&mut self, pixel: UVec2, index: u64);
    /// The next dimension.
    fn next_1d(&mut self) -> f32;
    /// The next two dimensions.
    fn next_2d(&mut self) -> Vec2;

    /// The next dimension, set aside for a number the caller may not need
    /// (Phong's lobe choice, needless on a diffuse hit): [`Self::resolve_1d`]
    /// gives the value [`Self::next_1d`] would have given here, and the
    /// dimensions after it are the same either way, so deferring never
    /// changes an image. Resolve before the next `start_sample`.
    type Deferred: Copy;
    /// Sets the next dimension aside.
    fn defer_1d(&mut self) -> Self::Deferred;
    /// The value of a set-aside dimension.
    fn resolve_1d(&self, deferred: Self::Deferred) -> f32;
}

/// Mitsuba's `independent` sampler: uncorrelated uniform numbers, one PCG32
/// stream per (seed, pixel, sample index).
#[derive(Clone, Debug)]
pub struct IndependentSampler {
    seed: u64,
    rng: Pcg32,
}

impl IndependentSampler {
    /// A sampler for the scene seed `seed`.
    pub fn new(seed: u64) -> Self {
        Self { seed, rng: Pcg32::new(seed, 0) }
    }
}

impl Sampler for IndependentSampler {
    #[inline]
    fn start_sample(&mut self, pixel: UVec2, index: u64) {
        let pixel_key = ((pixel.y as u64) << 32) | pixel.x as u64;
        let state = hash_combine(hash_combine(self.seed, pixel_key), index);
        self.rng = Pcg32::new(state, hash_combine(state, 0x5eed));
    }

    #[inline]
    fn next_1d(&mut self) -> f32 {
        self.rng.next_f32()
    }

    #[inline]
    fn next_2d(&mut self) -> Vec2 {
        let x = self.rng.next_f32();
        Vec2::new(x, self.rng.next_f32())
    }

    /// A stream must be drawn in order: the number is drawn now (cheap).
    type Deferred = f32;
    #[inline]
    fn defer_1d(&mut self) -> f32 {
        self.rng.next_f32()
    }
    #[inline]
    fn resolve_1d(&self, deferred: f32) -> f32 {
        deferred
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loader::props::with_props;

    #[test]
    fn settings_and_their_errors() {
        let mut warnings = Vec::new();
        let mut read = |xml: &str, plugin: &str| {
            with_props(&format!(r#"<sampler type="{plugin}">{xml}</sampler>"#), |p| {
                SamplerSettings::from_props(p, plugin, &mut warnings)
            })
        };
        assert_eq!(read("", "independent").unwrap(), SamplerSettings::default());
        let ld = read(r#"<integer name="sample_count" value="64"/><integer name="seed" value="7"/>"#, "ldsampler");
        assert_eq!(ld.unwrap(), SamplerSettings { kind: SamplerKind::LowDiscrepancy, sample_count: 64, seed: 7 });
        assert_eq!(read("", "stratified").unwrap().kind, SamplerKind::LowDiscrepancy);
        let e = read(r#"<integer name="sample_count" value="0"/>"#, "independent").unwrap_err();
        assert!(e.to_string().contains("'sample_count' must be in [1, 4294967295], got 0"), "{e}");
        assert!(read("", "halton").unwrap_err().to_string().contains("unsupported sampler"));
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].to_string().contains("not implemented"));
    }

    #[test]
    fn same_pixel_and_index_give_the_same_numbers() {
        let mut a = IndependentSampler::new(3);
        let mut b = IndependentSampler::new(3);
        b.start_sample(UVec2::new(9, 9), 5);
        b.next_2d();
        a.start_sample(UVec2::new(4, 2), 17);
        b.start_sample(UVec2::new(4, 2), 17);
        for _ in 0..10 {
            assert_eq!(a.next_1d(), b.next_1d());
        }
        a.start_sample(UVec2::new(4, 2), 18);
        b.start_sample(UVec2::new(2, 4), 17);
        assert_ne!(a.next_1d(), b.next_1d());
    }
}
