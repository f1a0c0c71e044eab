//! Which emitter next-event estimation samples from a shading point p.
//!
//! Mitsuba picks one of the N emitters uniformly, P(i) = 1/N. That spends
//! most light samples on the emitters that matter least wherever their
//! contributions differ: on the bunny scene half of them go to a dim sky that
//! BSDF sampling already finds well, on veach-mis four in five to small lights
//! far from the floor, or to lights that a glossy plate does not reflect.
//!
//! **Spatial selection** (the default, `emitter_selection` = `spatial`)
//! weights each emitter by a cheap model of what it contributes at p: the
//! irradiance it gives p, Ê_i(p) ([`IrradianceProxy`]: I/max(d², r²) for
//! finite emitters, with a cosine lobe for flat one-sided ones, E for
//! emitters at infinity), times the density q_i with which the BSDF at p
//! samples the direction toward it (toward a finite emitter's centre or a
//! directional light; 1/π, a cosine lobe's density at its axis, for an
//! environment, which lies in every direction) plus the uniform density
//! c = 1/(4π). The model ignores occlusion and the emitter's extent: a
//! light whose centre sits just below a surface's horizon (q_i = 0) may
//! still show its upper part, and a sharp lobe may miss a centre yet see an
//! edge. c keeps such emitters weighted by their irradiance alone (without
//! it the bunny scene's relMSE is 2.2× higher), and a uniform share α keeps
//! every emitter in play:
//!
//! w_i = Ê_i(p)·(q_i + c),   P(i | p) = α/N + (1 − α)·w_i / Σ_j w_j,
//! α = [`UNIFORM_SHARE`], c = [`UNIFORM_DENSITY`].
//!
//! The estimator stays unbiased: P(i | p) ≥ α/N > 0 for every emitter, the
//! light sample's density is P(i | p)·p_i(ω), and MIS weighs an emitter that
//! a BSDF sample hits with the same P(i | p) of the vertex it left (the
//! integrators keep that vertex's [`LocalSelection`]). Where Σ w_j is 0 or not
//! finite, P is uniform. pbrt-v4's BVH light sampler is the same idea with a
//! tree and orientation bounds, without the BSDF; with a linear pass per
//! vertex this one serves up to [`MAX_SPATIAL`] emitters, and falls back to
//! uniform selection above.
//!
//! Cost: N proxy and BSDF density evaluations per vertex that samples a
//! light; a scene with one emitter does none. Measured on the benchmark
//! scenes in `compare/results/emitter-selection.md`.
//!
//! `emitter_selection` = `uniform` is Mitsuba's choice, kept for comparisons.

use glam::Vec3;

use crate::geometry::Shape;
use crate::light::{Emitter, IrradianceProxy};

/// Uniform share α of the spatial selection probabilities.
pub const UNIFORM_SHARE: f32 = 0.1;

/// The density c = 1/(4π) (uniform on the sphere) added to the BSDF's in
/// the weights.
pub const UNIFORM_DENSITY: f32 = 0.25 * std::f32::consts::FRAC_1_PI;

/// Most emitters the spatial selection weighs (one pass per sample); more
/// are selected uniformly.
pub const MAX_SPATIAL: usize = 16;

/// How light sampling chooses an emitter (the integrators'
/// `emitter_selection` parameter).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SelectionMode {
    /// P(i | p) from the emitters' irradiance at p (the module documentation).
    #[default]
    Spatial,
    /// P(i) = 1/N, Mitsuba's choice.
    Uniform,
}

impl SelectionMode {
    /// The parameter's values, in the order of the variants.
    pub const NAMES: [&'static str; 2] = ["spatial", "uniform"];

    /// Reads an integrator's `emitter_selection` parameter.
    pub fn from_props(props: &crate::properties::Props) -> crate::diagnostic::Result<Self> {
        let name = props.choice("emitter_selection", Self::NAMES[0], &Self::NAMES)?;
        Ok(Self::from_name(&name).unwrap_or_default())
    }

    /// The mode a parameter value names.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "spatial" => Some(Self::Spatial),
            "uniform" => Some(Self::Uniform),
            _ => None,
        }
    }
}

/// The scene's emitter selection: the emitters' irradiance proxies when it
/// is spatial, none when uniform.
#[derive(Clone, Debug, Default)]
pub struct EmitterSelection {
    count: usize,
    /// Empty: uniform selection.
    proxies: Vec<IrradianceProxy>,
}

/// The selection probabilities P(i | p) at one vertex p (the default: no
/// emitters).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LocalSelection {
    count: usize,
    /// P(i | p); unused (uniform) when `spatial` is false.
    probabilities: [f32; MAX_SPATIAL],
    spatial: bool,
}

/// The picked emitter, `u` rescaled to [0, 1) within its share, and P(i | p).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Selected {
    /// Emitter index.
    pub index: usize,
    /// The number that chose it, rescaled for reuse by the emitter's sampling.
    pub u: f32,
    /// P(index | p).
    pub probability: f32,
}

impl EmitterSelection {
    /// The selection of `emitters` (the shapes hold the area lights'
    /// geometry) in `mode`; spatial needs 2 to [`MAX_SPATIAL`] emitters,
    /// otherwise it is uniform.
    pub fn new(emitters: &[Emitter], shapes: &[Shape], mode: SelectionMode) -> Self {
        let spatial = mode == SelectionMode::Spatial && (2..=MAX_SPATIAL).contains(&emitters.len());
        let proxies = if spatial { emitters.iter().map(|e| e.irradiance_proxy(shapes)).collect() } else { Vec::new() };
        Self { count: emitters.len(), proxies }
    }

    /// True when P(i | p) depends on p.
    pub fn is_spatial(&self) -> bool {
        !self.proxies.is_empty()
    }

    /// The probabilities at p, with `bsdf_density(ω)` the density with
    /// which the vertex's BSDF samples the unit world direction ω (called
    /// only when the selection is spatial).
    #[inline]
    pub fn at(&self, p: Vec3, bsdf_density: impl FnMut(Vec3) -> f32) -> LocalSelection {
        let mut local = self.uniform();
        self.update(&mut local, p, bsdf_density);
        local
    }

    /// The uniform probabilities 1/N, and where a path starts (a uniform
    /// selection stays this, so its integrators set it once per path).
    #[inline]
    pub fn uniform(&self) -> LocalSelection {
        LocalSelection { count: self.count, probabilities: [0.0; MAX_SPATIAL], spatial: false }
    }

    /// Sets `local` to the probabilities at p ([`Self::at`]); a uniform
    /// selection leaves it as it is and asks nothing.
    #[inline]
    pub fn update(&self, local: &mut LocalSelection, p: Vec3, mut bsdf_density: impl FnMut(Vec3) -> f32) {
        if !self.is_spatial() {
            return;
        }
        let mut total = 0.0;
        for (w, proxy) in local.probabilities.iter_mut().zip(&self.proxies) {
            let density = match *proxy {
                IrradianceProxy::Finite { center, .. } => bsdf_density((center - p).normalize_or_zero()),
                IrradianceProxy::Infinite { direction: Some(d), .. } => bsdf_density(d),
                IrradianceProxy::Infinite { direction: None, .. } => std::f32::consts::FRAC_1_PI,
            };
            let weight = proxy.at(p) * (density + UNIFORM_DENSITY);
            // Each in [0, f32::MAX / MAX_SPATIAL] (NaN to 0): the sum stays finite.
            *w = if weight > 0.0 { weight.min(f32::MAX / MAX_SPATIAL as f32) } else { 0.0 };
            total += *w;
        }
        if total > 0.0 {
            let uniform = UNIFORM_SHARE / self.count as f32;
            for w in &mut local.probabilities[..self.count] {
                *w = uniform + (1.0 - UNIFORM_SHARE) * (*w / total);
            }
        }
        local.spatial = total > 0.0;
    }
}

impl LocalSelection {
    /// P(emitter | p).
    #[inline]
    pub fn probability(&self, emitter: usize) -> f32 {
        if self.spatial {
            self.probabilities[emitter]
        } else {
            1.0 / self.count as f32
        }
    }

    /// Picks an emitter with the number u ∈ [0, 1); None without emitters.
    #[inline]
    pub fn pick(&self, u: f32) -> Option<Selected> {
        let count = self.count;
        if count == 0 {
            return None;
        }
        let rescale = |u: f32| u.clamp(0.0, 1.0 - f32::EPSILON / 2.0);
        if !self.spatial {
            let scaled = u * count as f32;
            let index = (scaled as usize).min(count - 1);
            return Some(Selected { index, u: rescale(scaled - index as f32), probability: 1.0 / count as f32 });
        }
        // Walk the cumulative distribution; every share is ≥ α/N > 0, and
        // rounding that leaves u past the last bound picks the last emitter.
        let mut below = 0.0;
        for (index, &probability) in self.probabilities[..count].iter().enumerate() {
            if u < below + probability || index == count - 1 {
                return Some(Selected { index, u: rescale((u - below) / probability), probability });
            }
            below += probability;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::{ConstantLight, DirectionalLight, PointLight};
    use crate::math::Rgb;

    fn point(x: f32, intensity: f32) -> Emitter {
        Emitter::Point(PointLight { position: Vec3::new(x, 0.0, 0.0), intensity: Rgb::splat(intensity) })
    }

    /// A BSDF density that prefers +x: (1 + ω.x)/(4π)·3, say.
    fn toward_plus_x(d: Vec3) -> f32 {
        3.0 * (1.0 + d.x) * UNIFORM_DENSITY
    }

    /// The probabilities sum to 1 and follow the model: irradiance times
    /// (BSDF density + c), with the uniform share; `pick` chooses each
    /// emitter with its probability (the fraction of a fine grid of u that
    /// lands on it) and reports it.
    #[test]
    fn pick_follows_the_probabilities() {
        let emitters =
            [point(0.0, 1.0), point(3.0, 4.0), Emitter::Constant(ConstantLight::default()), point(-9.0, 0.0)];
        let selection = EmitterSelection::new(&emitters, &[], SelectionMode::Spatial);
        assert!(selection.is_spatial());
        let p = Vec3::new(1.0, 0.0, 0.0);
        let local = selection.at(p, toward_plus_x);
        // Ê: 1/1 (toward −x), 4/4 (toward +x), π·1 (everywhere), 0 (a black
        // light keeps only the uniform share).
        let c = UNIFORM_DENSITY;
        let w = [toward_plus_x(-Vec3::X) + c, toward_plus_x(Vec3::X) + c, std::f32::consts::PI * (1.0 / PI + c), 0.0];
        let total: f32 = w.iter().sum();
        let expected: Vec<f32> = w.iter().map(|w| UNIFORM_SHARE / 4.0 + (1.0 - UNIFORM_SHARE) * w / total).collect();
        let probabilities: Vec<f32> = (0..4).map(|i| local.probability(i)).collect();
        for (got, want) in probabilities.iter().zip(&expected) {
            assert!((got - want).abs() < 1e-6, "{probabilities:?} vs {expected:?}");
        }
        assert!((probabilities.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        let n = 100_000;
        let mut counts = [0usize; 4];
        for k in 0..n {
            let picked = local.pick((k as f32 + 0.5) / n as f32).unwrap();
            assert_eq!(picked.probability, probabilities[picked.index]);
            assert!((0.0..1.0).contains(&picked.u));
            counts[picked.index] += 1;
        }
        for (count, want) in counts.iter().zip(&expected) {
            assert!((*count as f32 / n as f32 - want).abs() < 1e-4, "{counts:?} vs {expected:?}");
        }
    }
    use std::f32::consts::PI;

    /// Within an emitter's share the rescaled number runs over [0, 1) in
    /// order, so the emitter's own sampling keeps the sampler's stratification.
    #[test]
    fn the_rescaled_number_spans_each_share() {
        let emitters = [point(0.0, 1.0), point(2.0, 1.0)];
        let local = EmitterSelection::new(&emitters, &[], SelectionMode::Spatial).at(Vec3::new(0.5, 0.0, 0.0), |_| 1.0);
        let first = local.probability(0);
        let a = local.pick(0.0).unwrap();
        let b = local.pick(first * 0.5).unwrap();
        let c = local.pick(first).unwrap();
        assert_eq!((a.index, b.index, c.index), (0, 0, 1));
        assert_eq!(a.u, 0.0);
        assert!((b.u - 0.5).abs() < 1e-6 && c.u.abs() < 1e-6, "{b:?} {c:?}");
        assert_eq!(local.pick(1.0 - f32::EPSILON / 2.0).unwrap().index, 1);
    }

    /// Uniform mode, one emitter, more than MAX_SPATIAL emitters, and points
    /// where every weight is 0 or overflows all select uniformly, without
    /// asking the BSDF; none of them gives NaN.
    #[test]
    fn falls_back_to_uniform() {
        let never = |_: Vec3| -> f32 { panic!("a uniform selection asked for the BSDF density") };
        let two = [point(0.0, 1.0), point(1.0, 2.0)];
        let uniform = EmitterSelection::new(&two, &[], SelectionMode::Uniform).at(Vec3::ZERO, never);
        assert_eq!(uniform.probability(1), 0.5);
        assert_eq!(uniform.pick(0.75).unwrap(), Selected { index: 1, u: 0.5, probability: 0.5 });
        assert!(!EmitterSelection::new(&two[..1], &[], SelectionMode::Spatial).is_spatial());
        let many: Vec<Emitter> = (0..=MAX_SPATIAL).map(|i| point(i as f32, 1.0)).collect();
        assert!(!EmitterSelection::new(&many, &[], SelectionMode::Spatial).is_spatial());
        assert_eq!(EmitterSelection::new(&[], &[], SelectionMode::Spatial).at(Vec3::ZERO, never).pick(0.5), None);
        assert_eq!(LocalSelection::default().pick(0.5), None);

        let black = [point(0.0, 0.0), point(1.0, 0.0)];
        let local = EmitterSelection::new(&black, &[], SelectionMode::Spatial).at(Vec3::new(0.5, 0.0, 0.0), |_| 1.0);
        assert_eq!(local.probability(0), 0.5);
        // At a point light's own position, 1e30 away from both, and with a
        // BSDF density that is NaN or ∞.
        let stiff = EmitterSelection::new(&two, &[], SelectionMode::Spatial);
        for (p, density) in [
            (Vec3::ZERO, 1.0),
            (Vec3::splat(1e30), 1.0),
            (Vec3::splat(f32::MAX), 1.0),
            (Vec3::X * 0.5, f32::NAN),
            (Vec3::X * 0.5, f32::INFINITY),
        ] {
            let local = stiff.at(p, |_| density);
            let probabilities = [local.probability(0), local.probability(1)];
            assert!(probabilities.iter().all(|q| q.is_finite() && *q > 0.0), "{p}: {probabilities:?}");
            assert!((probabilities[0] + probabilities[1] - 1.0).abs() < 1e-6, "{p}: {probabilities:?}");
        }
        let sun = [
            Emitter::Directional(DirectionalLight { direction: -Vec3::Z, irradiance: Rgb::splat(f32::MAX) }),
            point(1.0, 1.0),
        ];
        let local = EmitterSelection::new(&sun, &[], SelectionMode::Spatial).at(Vec3::ZERO, |_| 1.0);
        assert!(local.probability(0) > 0.9 && local.probability(1) >= UNIFORM_SHARE / 2.0);
    }

    /// The BSDF is asked about the direction toward each finite emitter's
    /// centre and toward a directional light, not about environments.
    #[test]
    fn asks_the_bsdf_toward_each_emitter() {
        let emitters = [
            point(3.0, 1.0),
            Emitter::Directional(DirectionalLight { direction: -Vec3::Z, irradiance: Rgb::ONE }),
            Emitter::Constant(ConstantLight::default()),
        ];
        let mut asked = Vec::new();
        EmitterSelection::new(&emitters, &[], SelectionMode::Spatial).at(Vec3::new(1.0, 0.0, 0.0), |d| {
            asked.push(d);
            1.0
        });
        assert_eq!(asked, [Vec3::X, Vec3::Z]);
    }

    #[test]
    fn mode_names() {
        for name in SelectionMode::NAMES {
            assert_eq!(SelectionMode::NAMES[SelectionMode::from_name(name).unwrap() as usize], name);
        }
        assert_eq!(SelectionMode::from_name("power"), None);
    }
}
