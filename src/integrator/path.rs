//! Mitsuba's `path` integrator: unidirectional path tracing with next-event
//! estimation, BSDF sampling and multiple importance sampling (power
//! heuristic) between them, and Russian roulette.
//!
//! The estimator for a path x₀…x_k: each vertex adds
//! β·f·L_e·w_light/p_light (light sampling) and, when the BSDF-sampled ray
//! hits an emitter, β·L_e·w_bsdf, with β the throughput Π f·cos/p.
//!
//! | Parameter       | Type    | Default | Meaning                                   |
//! |-----------------|---------|---------|-------------------------------------------|
//! | `max_depth`     | integer | −1      | longest path: 1 = emitters seen directly, 2 = direct light, −1 = unlimited |
//! | `rr_depth`      | integer | 5       | depth from which Russian roulette may end paths (survival probability min(max throughput·η², 0.9999)) |
//! | `hide_emitters` | boolean | false   | directly visible emitters appear black     |
//! | `ambient`       | rgb / float / "auto" | 0 | ambient radiance for the paths `max_depth` cuts (extension) |
//! | `sample_emitters` | boolean | true  | next-event estimation; false: BSDF sampling only (extension, pbrt-v4 `simplepath`'s `samplelights`) |
//! | `reuse`         | integer | 2       | path reuse: the edge of the square blocks of pixels whose second path vertices each pixel's indirect light reuses; 1 = off (extension, [`super::path_reuse`]; where it cannot apply the path tracer runs without it, with a warning only when the scene sets `reuse`) |
//! | `emitter_selection` | string | `spatial` | how light sampling picks an emitter: `spatial` by a model of each one's irradiance at the shading point, `uniform` as Mitsuba (extension, [`crate::scene::EmitterSelection`]) |
//! | `adaptive`      | boolean | false   | adaptive sample allocation: a pilot decides how many samples each pixel gets, to minimise the image's relMSE (extension; below) |
//! | `adaptive_pilot` | float  | 0.125   | the pilot's share f of the sample budget, in (0, 1) (extension; below) |
//! | `adaptive_cell` | integer | 0       | edge of the square cells of the sensor image within which the budget is allocated; 0 = the whole image (extension; below) |
//!
//! The defaults are [`PathIntegrator::default`]'s.
//!
//! **Ambient approximation** (OpenGL's ambient term used for what it stands
//! for): when `max_depth` ends a path at a surface, the light that surface
//! would have reflected toward the path — its direct and indirect light — is
//! approximated by ambient_m·L_ambient instead of 0, with ambient_m the
//! material's `ambient_reflectance` (default: its diffuse reflectance). With
//! `ambient = "auto"`, L_ambient is the mean radiance arriving at the
//! surfaces the camera sees, estimated by a short unbiased pre-pass
//! ([`estimate_ambient`]). The default 0 leaves the estimator untouched.
//!
//! **BSDF sampling only** (`sample_emitters = false`, pbrt-v4's
//! `simplepath` with `samplelights false`; Mitsuba's `path` has no such
//! switch): no shadow rays, and every emitter a BSDF-sampled ray hits counts
//! with weight 1. Unbiased, usually noisier, but the one estimator whose
//! every path is exact where each BSDF sample weight f·cos/p is exact: in a
//! closed diffuse enclosure of albedo ρ emitting 1 (cosine sampling gives
//! the weight ρ exactly) every path of max depth D gives Σ_{k<D} ρᵏ =
//! (1 − ρ^D)/(1 − ρ), whatever the shape, so a per-pixel check of a torus,
//! an implicit or a parametric surface from inside tests intersection alone
//! (a leaking ray reads less), while next-event estimation with MIS is
//! zero-variance only where light and BSDF densities coincide (a sphere).
//! A parameter of `path` rather than a second integrator: one loop, and the
//! switch is a const generic of it, so the default instance's per-bounce
//! code is the one it always was.
//!
//! **Adaptive sample allocation** (`adaptive = true`; Mitsuba has no such
//! option; the renderer's part: `crate::render::adaptive`). A pass to N
//! samples per pixel spends them in two steps:
//!
//! 1. *Pilot*: every pixel i draws n_p = max(2, round(f·N)) samples (indices
//!    0…n_p − 1), with mean P̄_i and per-channel sample variance s²_i. Its
//!    relative variance per sample is m_i = mean over channels of
//!    s²_i / (P̄_i² + ε), ε = 0.01 (the ε of `compare/metrics.py`'s relMSE).
//! 2. *Allocation*: the remaining budget R = (N − n_p)·|C| of each cell C
//!    (the `adaptive_cell`² blocks of the sensor image, corners at
//!    multiples of the cell size, clipped to the image, or the whole image:
//!    fixed in the image, so a crop allocates exactly as the whole render
//!    does, and traces the pilot of its cells' pixels outside it) is split as
//!    n_i = clamp(λ·√m_i, n_min, n_max), λ chosen so that Σ_C n_i = R
//!    (integers, summing to R exactly), n_min = max(1, ⌈(N − n_p)/8⌉),
//!    n_max = 8·(N − n_p). Minimising Σ_i m_i/n_i (the relMSE of the
//!    post-pilot part) under Σ n_i = R gives n_i ∝ √m_i (Neyman); the clamps
//!    bound the damage of a pilot that saw no variance where there is some.
//!    A cell with no variance at all gets n_i = N − n_p everywhere. The
//!    whole image is the default cell because most of the gain is between
//!    regions, not within 16×16 blocks: with exact variances the most
//!    Neyman allocation can gain is 1.19× / 1.08× / 1.13× within 16² cells
//!    on cornell-box / bunny / veach-mis, 1.43× / 1.64× / 1.26× over the
//!    whole image (`compare/results/adaptive.md`).
//!
//!    Pixel i then draws n_i samples of indices n_p … n_p + n_i − 1 (after
//!    the decision: independent of the pilot given n_i), mean Q̄_i.
//!
//! *The estimate* combines both with weights fixed before any sample is
//! drawn: F_i = w·P̄_i + (1 − w)·Q̄_i, w = n_p/N. E[P̄_i] = μ_i, and
//! E[Q̄_i | pilot] = μ_i whatever n_i the pilot chose (the later samples
//! are fresh), so E[F_i] = μ_i: unbiased. Weights that depended on the
//! data would not be: averaging all n_p + n_i samples (w = n_p/(n_p + n_i))
//! gives the pilot less weight exactly where it saw high variance, which
//! for the skewed radiance of a path tracer is where it also saw a high
//! mean, and biases the image low. Dropping the pilot (w = 0) is unbiased
//! too but wastes the share f of the budget; with w = n_p/N the pilot
//! keeps the weight it has in a uniform render (with n_i = N − n_p
//! everywhere F_i is the plain mean of N samples), and the relMSE becomes
//! [f·mean(m) + (1 − f)·mean(√m)²]/N against mean(m)/N uniform.
//!
//! The film holds F_i as a plain pixel: the pilot samples are added as
//! they are and the later ones scaled by (N − n_p)/n_i, with the count set
//! to N, so the mean S₁/N is F_i, merges stay exact, and a pixel is either
//! untouched or done (an interrupted render resumes bit for bit: the
//! decision is a deterministic function of the cell's pilot). Per-sample
//! variances mean nothing here (`--aov variance` is refused). Where it does
//! not fit, the render falls back to uniform sampling: a pass over pixels
//! that already hold other than 0 or N samples (resuming with more spp;
//! the command line refuses it), N < 3, a film starting at a sample other
//! than 0 (`--samples` parts; refused too), AOV channels, a filter other
//! than `box` (its samples reach other pixels), and path reuse: `adaptive`
//! and `reuse` > 1 are an error together; a default `reuse` > 1 is turned
//! off by `adaptive`.

use glam::Vec2;

use crate::bsdf::Material;
use crate::diagnostic::Result;
use crate::geometry::SurfaceInteraction;
use crate::math::{Ray, Rgb};
use crate::properties::Props;
use crate::sampling::Sampler;
use crate::scene::{GeneralKernel, Kernel, RenderColor, Scene, SelectionMode};
use crate::spectrum::Color;

use super::mis::power_heuristic;
use super::RadianceEstimator;

/// Path tracer settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathIntegrator {
    /// Maximum number of path segments; `u32::MAX` for unlimited.
    pub max_depth: u32,
    /// Depth at which Russian roulette starts.
    pub rr_depth: u32,
    /// Hide directly visible emitters.
    pub hide_emitters: bool,
    /// Ambient radiance for paths cut by `max_depth` (0 = off).
    pub ambient: Rgb,
    /// `ambient = "auto"`: the loader sets `ambient` to [`estimate_ambient`]
    /// of the scene.
    pub ambient_auto: bool,
    /// Next-event estimation (false: BSDF sampling only).
    pub sample_emitters: bool,
    /// Edge of the pixel blocks sharing paths ([`super::path_reuse`]); 1 = off.
    pub reuse: u32,
    /// The scene set `reuse` (a reuse that cannot apply is then a warning).
    pub reuse_asked: bool,
    /// Adaptive sample allocation (the module documentation); None = off.
    pub adaptive: Option<AdaptiveSampling>,
    /// How light sampling picks an emitter (read by the loader into the scene).
    pub emitter_selection: SelectionMode,
}

/// The `adaptive` option of [`PathIntegrator`] (the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveSampling {
    /// The pilot's share f of the samples.
    pub pilot: f32,
    /// Edge of the cells of the sensor image within which the budget is
    /// allocated; 0 = the whole image.
    pub cell: u32,
    /// How pilot and later samples are combined.
    pub weights: PilotWeights,
}

/// How an adaptive pixel combines its pilot samples and the later ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PilotWeights {
    /// F = w·P̄ + (1 − w)·Q̄ with w = n_p/N fixed: unbiased (the scene files' choice).
    Fixed,
    /// The mean of all n_p + n_i samples: biased (the weight depends on the
    /// pilot); never chosen by a scene file, only by tests that must catch it.
    Pooled,
}

impl Default for AdaptiveSampling {
    fn default() -> Self {
        Self { pilot: 0.125, cell: 0, weights: PilotWeights::Fixed }
    }
}

impl Default for PathIntegrator {
    fn default() -> Self {
        Self {
            max_depth: u32::MAX,
            rr_depth: 5,
            hide_emitters: false,
            ambient: Rgb::ZERO,
            ambient_auto: false,
            sample_emitters: true,
            reuse: super::path_reuse::DEFAULT_BLOCK,
            adaptive: None,
            reuse_asked: false,
            emitter_selection: SelectionMode::default(),
        }
    }
}

impl PathIntegrator {
    /// Reads `<integrator type="path">`'s parameters (table above).
    pub fn from_props(props: &Props) -> Result<Self> {
        let defaults = Self::default();
        let default_depth = if defaults.max_depth == u32::MAX { -1 } else { defaults.max_depth as i64 };
        let max_depth = props.integer_in("max_depth", default_depth, -1, u32::MAX as i64 - 1)?;
        let rr_depth = props.integer_in("rr_depth", defaults.rr_depth as i64, 1, u32::MAX as i64)? as u32;
        let hide_emitters = props.boolean("hide_emitters", defaults.hide_emitters)?;
        let sample_emitters = props.boolean("sample_emitters", defaults.sample_emitters)?;
        let mut reuse =
            props.integer_in("reuse", defaults.reuse as i64, 1, super::path_reuse::MAX_BLOCK as i64)? as u32;
        let adaptive = Self::read_adaptive(props, defaults.adaptive.is_some())?;
        if adaptive.is_some() && reuse > 1 {
            if props.has("reuse") {
                return Err(props.parameter_error(
                    "reuse",
                    "> 1 cannot be combined with 'adaptive' (path reuse shares sample indices across a block, \
                     adaptive sampling gives each pixel its own count): choose one",
                ));
            }
            reuse = 1;
        }
        let (ambient, ambient_auto) = if props.is_string("ambient") {
            props.choice("ambient", "auto", &["auto"])?;
            (defaults.ambient, true)
        } else {
            (props.emission("ambient", defaults.ambient)?, false)
        };
        Ok(Self {
            max_depth: if max_depth < 0 { u32::MAX } else { max_depth as u32 },
            rr_depth,
            hide_emitters,
            ambient,
            ambient_auto,
            sample_emitters,
            reuse,
            adaptive,
            reuse_asked: props.has("reuse"),
            emitter_selection: SelectionMode::from_props(props)?,
        })
    }

    /// `adaptive` and `adaptive_pilot` (the table above).
    fn read_adaptive(props: &Props, default_on: bool) -> Result<Option<AdaptiveSampling>> {
        let defaults = AdaptiveSampling::default();
        let pilot = props.float("adaptive_pilot", defaults.pilot as f64)?;
        if !(pilot > 0.0 && pilot < 1.0) {
            return Err(props.parameter_error("adaptive_pilot", format!("must be in (0, 1), got {pilot}")));
        }
        let cell = props.integer_in("adaptive_cell", defaults.cell as i64, 0, u32::MAX as i64)? as u32;
        let on = props.boolean("adaptive", default_on)?;
        Ok(on.then_some(AdaptiveSampling { pilot: pilot as f32, cell, ..defaults }))
    }
}

impl super::Integrator {
    /// The adaptive sample allocation this integrator asks for (`path` with
    /// `adaptive`), if any.
    pub fn adaptive(&self) -> Option<AdaptiveSampling> {
        match self {
            super::Integrator::Path(tracer) => tracer.adaptive,
            _ => None,
        }
    }
}

/// Mean radiance arriving at the surfaces the camera sees: for a 32×32 grid
/// of pixels × 4 samples, the first hit's incident radiance along a
/// cosine-distributed direction (on the side facing the camera), estimated
/// by unbiased path tracing (unlimited depth, Russian roulette from depth 5).
/// Deterministic for a given seed.
pub fn estimate_ambient(scene: &Scene, seed: u64) -> Rgb {
    use crate::sampling::{warp, IndependentSampler};
    use glam::{UVec2, Vec2, Vec3};
    use rayon::prelude::*;
    const GRID: u32 = 32;
    const SAMPLES: u64 = 4;
    let tracer = PathIntegrator::default();
    let cam = &scene.camera;
    let (sum, count) = (0..GRID * GRID)
        .into_par_iter()
        .map(|cell| {
            let mut sampler = IndependentSampler::new(seed ^ 0xa3b1_e27c);
            let (gx, gy) = (cell % GRID, cell / GRID);
            let mut rays = 0u64;
            let (mut sum, mut count) = (Rgb::ZERO, 0u32);
            for index in 0..SAMPLES {
                sampler.start_sample(UVec2::new(gx, gy), index);
                let u = sampler.next_2d();
                let film = Vec2::new(
                    (gx as f32 + u.x) / GRID as f32 * cam.width() as f32,
                    (gy as f32 + u.y) / GRID as f32 * cam.height() as f32,
                );
                let Some(si) = scene.intersect(&cam.sample_ray(film, &mut sampler)) else { continue };
                let mut local = warp::sample_cosine_hemisphere(sampler.next_2d());
                if si.shading.n.dot(si.wi) < 0.0 {
                    local = Vec3::new(local.x, local.y, -local.z);
                }
                let li = tracer.li(scene, si.spawn_ray(si.shading.to_world(local)), &mut sampler, &mut rays);
                if li.is_finite() {
                    sum += li;
                    count += 1;
                }
            }
            (sum, count)
        })
        .reduce(|| (Rgb::ZERO, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    if count == 0 {
        Rgb::ZERO
    } else {
        sum / count as f32
    }
}

/// Russian roulette keeps a path with probability q = min(max β, this), β the
/// throughput. Unlike Mitsuba's cap of 0.95, which gives enclosures with
/// albedo above √0.95 ≈ 0.975 an estimator of infinite variance (β grows as
/// (ρ/0.95)^k while paths survive as 0.95^k), this keeps β ≤ 1 after every
/// roulette, so each sample is bounded by the path length; the cap below 1
/// still ends paths in a lossless enclosure. Same expected value as Mitsuba.
///
/// As in Mitsuba, the throughput is taken times η², η the product of the
/// relative indices of the refractions on the path ([`crate::bsdf::BsdfSample::eta`]):
/// inside glass the radiance factor 1/η² of refraction would otherwise make
/// roulette end paths that will regain the factor on the way out. Without
/// refraction η = 1 exactly, and so is the product (bit-identical images).
const RR_MAX_PROBABILITY: f32 = 0.9999;

impl RadianceEstimator for PathIntegrator {
    /// Radiance along `ray`.
    #[inline]
    fn li<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64) -> Rgb {
        self.li_in::<GeneralKernel, S>(scene, ray, sampler, rays)
    }
}

impl PathIntegrator {
    /// [`RadianceEstimator::li`] in kernel `K`, which must admit the scene
    /// ([`Scene::kernel_choice`]; the kernels and what they skip:
    /// [`crate::scene::Kernel`]). Every kernel gives the general one's
    /// value bit for bit.
    #[inline]
    pub fn li_in<K: Kernel, S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64) -> Rgb {
        if self.sample_emitters {
            self.trace::<K, S, Rgb, true, NoSplit>(scene, ray, sampler, rays, &(), &mut NoSplit)
        } else {
            self.trace::<K, S, Rgb, false, NoSplit>(scene, ray, sampler, rays, &(), &mut NoSplit)
        }
    }

    /// The path tracer in kernel `K` and colour type `C` (at the path's
    /// wavelengths `wl`), with next-event estimation and MIS when
    /// `NEXT_EVENT`, by BSDF sampling alone otherwise (the module's
    /// documentation). With `H::SPLIT` (path reuse), `split` is shown the
    /// first two surface vertices, and the radiance from the second vertex y
    /// on (what y reflects, NEE at y included, its emission not) is returned
    /// without x's BSDF weight (the radiance up to y's emission and that
    /// weight go to [`PathSplit::second_vertex`]); Russian roulette still
    /// decides on the whole path's throughput, except right after x, where
    /// it is not played (x's sample must reach y).
    #[inline(always)]
    pub(super) fn trace<K: Kernel, S: Sampler, C: RenderColor, const NEXT_EVENT: bool, H: PathSplit<C>>(
        &self,
        scene: &Scene,
        mut ray: Ray,
        sampler: &mut S,
        rays: &mut u64,
        wl: &C::Wavelengths,
        split: &mut H,
    ) -> C {
        if self.max_depth == 0 {
            return C::ZERO;
        }
        let mut radiance = C::ZERO;
        let mut throughput = C::ONE;
        // The previous vertex and the BSDF density of the direction leaving it;
        // None for the camera vertex and after a Dirac lobe (no other strategy
        // finds that direction: the emitter gets MIS weight 1).
        let mut previous: Option<(glam::Vec3, f32)> = None;
        // The emitter selection probabilities of the last vertex that sampled
        // a light: the previous vertex's wherever `previous` is Some (a
        // uniform selection never changes them).
        let mut selection = scene.emitter_selection.uniform();
        let mut depth: u32 = 0;
        // Product of the relative indices of refraction along the path.
        let mut eta: f32 = 1.0;
        let has_emitters = NEXT_EVENT && scene.emitter_count() > 0;
        let has_mixes = scene.has_material_mixes_in::<K>();
        // The wavelengths as the path changes them (spectral mode's termination).
        let mut wl = *wl;
        let wl = &mut wl;
        // With `H::SPLIT`: x's BSDF weight, which the roulette counts in.
        let mut roulette_scale = C::ONE;
        loop {
            // The choice within a mix of materials (only scenes with mixes draw it).
            let u_mix = if has_mixes { sampler.next_1d() } else { 0.0 };
            // This vertex's random numbers, drawn before its ray is traced
            // (none when max_depth ends the path here): they do not depend on
            // the hit, so the CPU overlaps the sampler's dependency chains
            // (hashes, scrambles) with the traversal instead of waiting for
            // them after it. The numbers are the same as when drawn where they
            // are used (same order; a path that ends here just discards
            // them), so images are bit-identical. Measured: ldsampler −5% time
            // on the Cornell box.
            let (mut u_light, mut u_bsdf, mut u_roulette) = (Vec2::ZERO, Vec2::ZERO, 0.0);
            let mut u_lobe = None;
            if depth + 1 < self.max_depth {
                if has_emitters {
                    u_light = sampler.next_2d();
                }
                // Only a material with a lobe choice reads it (below).
                u_lobe = Some(sampler.defer_1d());
                u_bsdf = sampler.next_2d();
                if depth + 1 >= self.rr_depth {
                    u_roulette = sampler.next_1d();
                }
            }
            *rays += 1;
            let Some(si) = scene.intersect_in::<K>(&ray) else {
                if !(self.hide_emitters && depth == 0) {
                    let le = scene.environment_radiance_in::<K>(ray.d);
                    if le != Rgb::ZERO {
                        let weight = match previous {
                            Some((p, bsdf_pdf)) => {
                                power_heuristic(bsdf_pdf, scene.environment_pdf(p, ray.d, &selection))
                            }
                            None => 1.0,
                        };
                        radiance += throughput * C::emission(scene, scene.environment.unwrap_or(0), le, wl) * weight;
                    }
                }
                break;
            };

            if !(self.hide_emitters && depth == 0) {
                if let Some((le, emitter)) = scene.surface_emission_in::<K>(&si) {
                    if le != Rgb::ZERO {
                        let weight = match previous {
                            Some((p, bsdf_pdf)) => {
                                power_heuristic(bsdf_pdf, scene.emitter_pdf_in::<K>(emitter, p, &si, &selection))
                            }
                            None => 1.0,
                        };
                        radiance += throughput * C::emission(scene, emitter, le, wl) * weight;
                    }
                }
            }

            let mut resolved = None;
            let material = scene.material_in::<K>(&si, u_mix, &mut resolved);
            if H::SPLIT && depth <= 1 {
                if depth == 0 {
                    split.first_vertex(&si, material, scene.shapes[si.shape as usize].material);
                } else {
                    split.second_vertex(&si, material, radiance, throughput);
                    (radiance, roulette_scale, throughput) = (C::ZERO, throughput, C::ONE);
                }
            }
            if depth + 1 >= self.max_depth {
                if self.ambient != Rgb::ZERO {
                    radiance += throughput * C::reflectance(material.ambient, wl) * C::emitted(self.ambient, wl);
                }
                break;
            }

            let wi = si.shading.to_local(si.wi);
            let bsdf = C::hit_bsdf(scene, &si, material, u_mix, wl);

            // Next-event estimation (a BSDF of Dirac lobes only has eval 0 for
            // every light direction: no shadow ray is traced).
            if has_emitters && K::has_smooth_lobe(material) {
                scene
                    .emitter_selection
                    .update(&mut selection, si.p, |d| C::eval_pdf::<K>(material, &bsdf, wi, si.shading.to_local(d)).1);
                if let Some(light) = scene.sample_emitter_in::<K>(&si, &selection, u_light) {
                    let ls = light.sample;
                    let wo = si.shading.to_local(ls.wi);
                    let (f, bsdf_pdf) = C::eval_pdf::<K>(material, &bsdf, wi, wo);
                    if f != C::ZERO {
                        *rays += 1;
                        if !scene.occluded(&ls.shadow_ray) {
                            let weight = if ls.delta { 1.0 } else { power_heuristic(ls.pdf, bsdf_pdf) };
                            let le = C::emission(scene, light.emitter, ls.radiance, wl);
                            radiance += throughput * f * le * (weight / ls.pdf);
                        }
                    }
                }
            }

            // BSDF sampling.
            let u_lobe = match u_lobe {
                Some(deferred) if material.chooses_lobe() => sampler.resolve_1d(deferred),
                _ => 0.0,
            };
            let Some(bs) = C::sample::<K>(material, &bsdf, wi, u_lobe, u_bsdf, wl) else {
                break;
            };
            throughput *= bs.weight;
            eta *= bs.eta;
            let d = si.shading.to_world(bs.wo);
            ray = si.spawn_ray(d);
            previous = (NEXT_EVENT && !bs.delta).then_some((si.p, bs.pdf));
            depth += 1;

            if H::SPLIT && depth == 1 {
                continue;
            }
            let throughput_max = throughput.max_lane();
            if !(throughput_max > 0.0) || !throughput_max.is_finite() {
                break;
            }
            if depth >= self.rr_depth {
                let path_max = if H::SPLIT { split_roulette_max(throughput, roulette_scale) } else { throughput_max };
                let q = (path_max * (eta * eta)).min(RR_MAX_PROBABILITY);
                if u_roulette >= q {
                    break;
                }
                throughput /= q;
            }
        }
        radiance
    }
}

/// What [`PathIntegrator::trace`] shows path reuse ([`super::path_reuse`]);
/// [`NoSplit`] (nothing, compiled out) for every other render.
pub(super) trait PathSplit<C> {
    /// Split the path at its second vertex and report the first two.
    const SPLIT: bool;
    /// The first surface vertex x, whose BSDF is sampled next, and the
    /// index of its material in the scene.
    fn first_vertex(&mut self, si: &SurfaceInteraction, material: &Material, material_index: u32);
    /// The second surface vertex y, with the radiance so far (emission at
    /// x and y, NEE at x) and x's BSDF weight f·cos/p.
    fn second_vertex(&mut self, si: &SurfaceInteraction, material: &Material, head: C, weight: C);
}

/// No split: today's path tracer.
pub(super) struct NoSplit;

impl<C> PathSplit<C> for NoSplit {
    const SPLIT: bool = false;
    #[inline(always)]
    fn first_vertex(&mut self, _: &SurfaceInteraction, _: &Material, _: u32) {}
    #[inline(always)]
    fn second_vertex(&mut self, _: &SurfaceInteraction, _: &Material, _: C, _: C) {}
}

/// The throughput the roulette of a split path decides on: max(β_x∘β_y),
/// or, where x's weight β_x and y's β_y have no channel in common,
/// max β_y·max β_x (positive: the continuation from y must survive with
/// positive probability, as other pixels reuse it).
#[inline]
fn split_roulette_max<C: Color>(throughput: C, scale: C) -> f32 {
    let m = (throughput * scale).max_lane();
    if m > 0.0 {
        m
    } else {
        throughput.max_lane() * scale.max_lane()
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::read;
    use super::*;

    #[test]
    fn max_depth_zero_is_black_and_one_sees_only_emitters() {
        let loaded = super::super::tests::scene_with("");
        let ray = Ray::new(glam::Vec3::new(0.0, 0.0, 4.0), glam::Vec3::new(0.0, 0.0, -1.0));
        let mut sampler = crate::sampling::IndependentSampler::new(3);
        sampler.start_sample(glam::UVec2::ZERO, 0);
        let li = |max_depth| {
            let tracer = PathIntegrator { max_depth, ..PathIntegrator::default() };
            tracer.li(&loaded.scene, ray, &mut sampler.clone(), &mut 0)
        };
        assert_eq!(li(0), Rgb::ZERO);
        // The rectangle is not an emitter: depth 1 shows nothing, depth 2 its direct light.
        assert_eq!(li(1), Rgb::ZERO);
        assert!(li(2).max_element() > 0.0);
    }

    /// A split path's roulette decides on the whole path's throughput, and
    /// stays positive where x's and y's weights share no channel.
    #[test]
    fn split_roulette_uses_the_whole_paths_throughput() {
        assert_eq!(split_roulette_max(Rgb::new(0.5, 0.2, 0.1), Rgb::new(0.5, 1.0, 1.0)), 0.25);
        assert_eq!(split_roulette_max(Rgb::new(0.0, 0.0, 0.5), Rgb::new(0.8, 0.0, 0.0)), 0.4);
    }

    #[test]
    fn parameters_are_read() {
        let p = read(
            "path",
            r#"<integer name="max_depth" value="3"/><integer name="rr_depth" value="2"/><boolean name="hide_emitters" value="true"/><float name="ambient" value="0.5"/>"#,
            PathIntegrator::from_props,
        )
        .unwrap();
        assert_eq!(
            p,
            PathIntegrator {
                max_depth: 3,
                rr_depth: 2,
                hide_emitters: true,
                ambient: Rgb::splat(0.5),
                ambient_auto: false,
                sample_emitters: true,
                reuse: crate::integrator::path_reuse::DEFAULT_BLOCK,
                adaptive: None,
                reuse_asked: false,
                emitter_selection: SelectionMode::Spatial,
            }
        );
        let uniform = read("path", r#"<string name="emitter_selection" value="uniform"/>"#, PathIntegrator::from_props);
        assert_eq!(uniform.unwrap().emitter_selection, SelectionMode::Uniform);
        let bsdf_only = read("path", r#"<boolean name="sample_emitters" value="false"/>"#, PathIntegrator::from_props);
        assert_eq!(bsdf_only.unwrap(), PathIntegrator { sample_emitters: false, ..PathIntegrator::default() });
        let auto = read("path", r#"<string name="ambient" value="auto"/>"#, PathIntegrator::from_props).unwrap();
        assert!(auto.ambient_auto && auto.ambient == Rgb::ZERO);
        let e = read("path", r#"<integer name="max_depth" value="-2"/>"#, PathIntegrator::from_props).unwrap_err();
        assert!(e.to_string().contains("'max_depth' must be in [-1,"), "{e}");
        assert!(read("path", r#"<string name="ambient" value="on"/>"#, PathIntegrator::from_props).is_err());
    }

    #[test]
    fn adaptive_parameters_are_read() {
        let on = read("path", r#"<boolean name="adaptive" value="true"/>"#, PathIntegrator::from_props).unwrap();
        assert_eq!(on.adaptive, Some(AdaptiveSampling::default()));
        let p = read(
            "path",
            r#"<boolean name="adaptive" value="true"/><float name="adaptive_pilot" value="0.25"/><integer name="adaptive_cell" value="16"/>"#,
            PathIntegrator::from_props,
        )
        .unwrap();
        assert_eq!(p.adaptive, Some(AdaptiveSampling { pilot: 0.25, cell: 16, weights: PilotWeights::Fixed }));
        assert_eq!(read("path", "", PathIntegrator::from_props).unwrap().adaptive, None);
        for bad in [r#"<float name="adaptive_pilot" value="1"/>"#, r#"<float name="adaptive_pilot" value="0"/>"#] {
            let e = read("path", bad, PathIntegrator::from_props).unwrap_err();
            assert!(e.to_string().contains("parameter 'adaptive_pilot' must be in (0, 1)"), "{e}");
        }
        let both = r#"<boolean name="adaptive" value="true"/><integer name="reuse" value="2"/>"#;
        let e = read("path", both, PathIntegrator::from_props).unwrap_err();
        assert!(e.to_string().contains("parameter 'reuse' > 1 cannot be combined with 'adaptive'"), "{e}");
    }
}
