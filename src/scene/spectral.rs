//! Spectral mode (`render --mode spectral`): the scene's colours at a
//! path's four hero wavelengths, and [`RenderColor`], the colour type the
//! integrators are generic over (`Rgb` or [`Spectral4`]).
//!
//! # Design
//!
//! The scene stays the RGB scene: its materials, textures and emitters are
//! what RGB mode renders, and the BSDF and emitter code computes everything
//! that does not depend on wavelength (directions, densities, lobe choices,
//! geometric factors, texture lookups) exactly as in RGB mode. Beside it,
//! [`SpectralTables`] holds, per material and per emitter, the *spectral
//! form* of its colour parameters ([`SpectralParam`], read by the loader
//! from the same XML properties). At a hit, spectral mode takes the RGB
//! material (textures already looked up) and replaces each colour by its
//! spectrum at the path's wavelengths: a constant parameter by its
//! [`SpectralParam`] (a `<spectrum>`'s pairs, a blackbody, an `<rgb>`'s
//! upsampled spectrum computed once at load), a textured one by the
//! upsampled spectrum of the texel the RGB material looked up
//! ([`SpectralSlot::Resolved`]). The BSDF is then evaluated generically
//! (`Diffuse<Spectral4>`, `Phong<Spectral4>`: the same code as RGB).
//!
//! Emitters: an emitter whose colour is a constant gets the unit colour
//! (1, 1, 1) in the RGB scene when spectral mode is enabled
//! ([`Scene::enable_spectral_mode`]), so what its RGB code returns (a
//! sample's radiance L·1, a point light's 1/d², divided by the selection
//! probability) is the geometric factor in every channel; spectral mode
//! multiplies it by the colour's spectrum. An emitter whose colour varies
//! (an `envmap`, a textured `area` or `spot`) keeps its RGB colours and has
//! the RGB value it returns upsampled as an emission per lookup
//! ([`SpectralEmission::Upsampled`], Mitsuba's `d65` of that colour).
//!
//! Why this instead of making every plugin generic over its colour
//! parameter (the first plan of [`crate::spectrum`]): the loader, texture
//! and emitter code stay as they are (one representation of the scene, no
//! `C::Param` threaded through 40 files), RGB mode does not change at all,
//! and only the BSDFs' per-hit evaluation is generic over the colour type,
//! where the spectral values must flow through the same formulas. What it
//! gives up: the few models whose sampling densities depend on colour
//! (Phong's lobe choice) keep the density of the RGB colours, which is
//! still unbiased.
//!
//! Conductors (`conductor`, `roughconductor`) keep the RGB model's
//! directions and densities and take the Fresnel term per wavelength from
//! η(λ), κ(λ): a named `material`'s measured data
//! ([`crate::bsdf::conductor_spectra::conductor_spectra`], as Mitsuba's
//! spectral variants read data/ior) or the `eta`/`k` given.
//!
//! `plastic`, `roughplastic`, `roughdielectric`, `thindielectric` and
//! `null` ([`SpectralMaterial::Lanes`]) treat each colour channel by
//! itself, with directions, densities and lobe choices independent of
//! the colours; spectral mode evaluates the RGB model twice, with the
//! colours at λ_0..λ_2 and at λ_3 in its channels, so every formula is
//! applied per wavelength (Mitsuba's spectral variants evaluate a
//! plastic's ρ and its internal-scattering term ρ/(1 − F_dr·ρ) per
//! wavelength too). A `mask`/`blendbsdf` renders the spectra of the part
//! the mix number chose ([`RenderColor::hit_bsdf`] repeats the choice); a
//! `normalmap`/`bumpmap` evaluates its nested BSDF's spectral form in
//! the perturbed frame ([`crate::bsdf::PerturbedFrame`] is generic over
//! the colour).
//!
//! A `dielectric` whose `int_ior` or `ext_ior` is a spectrum (dispersion)
//! picks its lobe and refracts with each wavelength's own η, terminating
//! the secondary wavelengths where their directions part
//! ([`DispersiveDielectric`]).
//!
//! Not supported in spectral mode (a load error naming the plugin, see
//! [`SpectralTables`]): the `opengl` and `radiosity` integrators (RGB
//! models with no wavelength in them); a `roughdielectric` or
//! `thindielectric` η is a constant.

use std::cell::Cell;

use glam::{Vec2, Vec3};

use crate::bsdf::dielectric::{DielectricIor, DispersiveDielectric};
use crate::bsdf::fresnel::{fresnel_conductor, reflect};
use crate::bsdf::twosided::flip_z;
use crate::bsdf::{Bsdf, BsdfModel, BsdfSample, Diffuse, Material, MaterialTextures, Phong};
use crate::diagnostic::{Diagnostic, Result};
use crate::geometry::SurfaceInteraction;
use crate::light::Emitter;
use crate::math::Rgb;
use crate::sampling::Sampler;
use crate::spectrum::param::{upsampled_emission_at, upsampled_reflectance_at, SpectralParam};
use crate::spectrum::tristimulus::{sample_xyz, xyz_to_linear_srgb};
use crate::spectrum::wavelengths::HeroWavelengths;
use crate::spectrum::{Color, Spectral4};

use super::{Kernel, Scene};

/// One colour parameter of a material in spectral mode.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectralSlot {
    /// A constant: its spectrum.
    Fixed(SpectralParam),
    /// A texture: the upsampled spectrum of the value the RGB material
    /// looked up at the hit.
    Resolved,
}

impl SpectralSlot {
    /// The slot at `hero`'s wavelengths, `resolved` the RGB material's value.
    #[inline]
    fn eval(&self, resolved: Rgb, hero: &HeroWavelengths) -> Spectral4 {
        match self {
            SpectralSlot::Fixed(p) => p.eval(hero),
            SpectralSlot::Resolved => upsampled_reflectance_at(resolved, hero),
        }
    }

    /// The slot of an RGB value, textured or not.
    fn of_rgb(value: Rgb, texture: Option<u32>) -> Self {
        match texture {
            Some(_) => SpectralSlot::Resolved,
            None => SpectralSlot::Fixed(SpectralParam::RgbReflectance(value)),
        }
    }
}

/// The colour parameters of a material that spectral mode renders.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectralMaterial {
    /// `diffuse`: ρ.
    Diffuse {
        /// `reflectance`.
        reflectance: SpectralSlot,
    },
    /// `phong`: kd and ks.
    Phong {
        /// `diffuse_reflectance`.
        diffuse: SpectralSlot,
        /// `specular_reflectance`.
        specular: SpectralSlot,
    },
    /// `dielectric` (a constant η: no dispersion): its tints.
    Dielectric {
        /// `specular_reflectance`.
        reflectance: SpectralSlot,
        /// `specular_transmittance`.
        transmittance: SpectralSlot,
    },
    /// `dielectric` with an η that varies with wavelength (dispersion,
    /// [`DispersiveDielectric`]): its tints and indices.
    DispersiveDielectric {
        /// `specular_reflectance`.
        reflectance: SpectralSlot,
        /// `specular_transmittance`.
        transmittance: SpectralSlot,
        /// `int_ior` and `ext_ior`.
        ior: DielectricIor,
    },
    /// `conductor` and `roughconductor`: η and κ per wavelength (a named
    /// `material`'s measured data, `conductor_spectra`) and the tint.
    Conductor {
        /// η.
        eta: SpectralParam,
        /// κ.
        k: SpectralParam,
        /// `specular_reflectance`.
        specular: SpectralSlot,
    },
    /// A model whose two colours act wavelength by wavelength, through
    /// formulas that mix no wavelengths ([`SpectralBsdf::Lanes`]):
    /// `plastic` and `roughplastic` (ρ, ks), `roughdielectric` and
    /// `thindielectric` (R, T), `null` (no colours: both 1).
    Lanes {
        /// ρ (`diffuse_reflectance`) or R (`specular_reflectance`).
        first: SpectralSlot,
        /// ks (`specular_reflectance`) or T (`specular_transmittance`).
        second: SpectralSlot,
    },
}

impl SpectralMaterial {
    /// The spectral form of an RGB material's colours (each `<rgb>`
    /// upsampled, each grey uniform, each texture resolved per hit); None
    /// for a model spectral mode does not render.
    pub fn of_rgb(material: &Material, textures: &MaterialTextures) -> Option<Self> {
        match &material.bsdf {
            Bsdf::Diffuse(d) => {
                Some(SpectralMaterial::Diffuse { reflectance: SpectralSlot::of_rgb(d.reflectance, textures.diffuse) })
            }
            Bsdf::Phong(p) => Some(SpectralMaterial::Phong {
                diffuse: SpectralSlot::of_rgb(p.diffuse, textures.diffuse),
                specular: SpectralSlot::of_rgb(p.specular, textures.specular),
            }),
            Bsdf::Dielectric(d) => Some(SpectralMaterial::Dielectric {
                reflectance: SpectralSlot::of_rgb(d.tints.reflectance, textures.specular),
                transmittance: SpectralSlot::of_rgb(d.tints.transmittance, textures.transmittance),
            }),
            // η and κ: the loader sets their spectra (`material` or `eta`/`k`).
            Bsdf::Conductor(c) => Some(SpectralMaterial::conductor(c.eta, c.k, c.specular, textures)),
            Bsdf::RoughConductor(c) => Some(SpectralMaterial::conductor(c.eta, c.k, c.specular, textures)),
            Bsdf::Plastic(_) | Bsdf::RoughPlastic(_) | Bsdf::RoughDielectric(_) | Bsdf::ThinDielectric(_) => {
                let (first, second) = lane_colors(&material.bsdf);
                let (first_texture, second_texture) = match material.bsdf {
                    Bsdf::Plastic(_) | Bsdf::RoughPlastic(_) => (textures.diffuse, textures.specular),
                    _ => (textures.specular, textures.transmittance),
                };
                Some(SpectralMaterial::Lanes {
                    first: SpectralSlot::of_rgb(first, first_texture),
                    second: SpectralSlot::of_rgb(second, second_texture),
                })
            }
            Bsdf::Null(_) => Some(SpectralMaterial::Lanes {
                first: SpectralSlot::Fixed(SpectralParam::Uniform(1.0)),
                second: SpectralSlot::Fixed(SpectralParam::Uniform(1.0)),
            }),
        }
    }
}

impl SpectralMaterial {
    /// A conductor of constant η and κ (their RGB values' channel means:
    /// the loader replaces them by the spectra the plugin was given).
    fn conductor(eta: Rgb, k: Rgb, specular: Rgb, textures: &MaterialTextures) -> Self {
        let uniform = |c: Rgb| SpectralParam::Uniform((c.x + c.y + c.z) / 3.0);
        SpectralMaterial::Conductor {
            eta: uniform(eta),
            k: uniform(k),
            specular: SpectralSlot::of_rgb(specular, textures.specular),
        }
    }
}

/// How spectral mode gets an emitter's radiance from what its RGB code
/// returns (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub enum SpectralEmission {
    /// A constant colour: the RGB emitter has the unit colour, its value
    /// is the geometric factor, times this spectrum.
    Fixed(SpectralParam),
    /// A varying colour: the RGB value upsampled as an emission.
    Upsampled,
}

/// What the loader found for spectral mode, per material and per emitter
/// (indexed like [`Scene::materials`] and [`Scene::emitters`]), an error
/// naming the plugin where spectral mode cannot render it; and whether
/// spectral mode is on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpectralTables {
    /// Per material.
    pub materials: Vec<Result<SpectralMaterial>>,
    /// Per emitter.
    pub emitters: Vec<SpectralEmission>,
    /// The scene file's integrator's error, if spectral mode cannot run it
    /// (checked with the integrator a render runs,
    /// `LoadedScene::use_spectral_mode`).
    pub integrator: Option<Diagnostic>,
    /// Spectral mode is on: renders estimate radiance per wavelength.
    pub enabled: bool,
}

/// The message of everything spectral mode refuses.
pub const NOT_SUPPORTED: &str = "not supported with --mode spectral";

impl Scene {
    /// Turns spectral mode on (see the module documentation): an error
    /// naming the first plugin it cannot render, if any.
    pub fn enable_spectral_mode(&mut self) -> Result<()> {
        if self.spectral.enabled {
            return Ok(());
        }
        for used in self.shapes.iter().map(|s| s.material as usize) {
            if let Some(Err(e)) = self.spectral.materials.get(used) {
                return Err(e.clone());
            }
        }
        let prepare = |slot: &mut SpectralSlot| {
            if let SpectralSlot::Fixed(p) = slot {
                *p = p.prepared();
            }
        };
        for material in self.spectral.materials.iter_mut().flatten() {
            match material {
                SpectralMaterial::Diffuse { reflectance } => prepare(reflectance),
                SpectralMaterial::Conductor { eta, k, specular } => {
                    (*eta, *k) = (eta.prepared(), k.prepared());
                    prepare(specular);
                }
                SpectralMaterial::Phong { diffuse: a, specular: b }
                | SpectralMaterial::Dielectric { reflectance: a, transmittance: b }
                | SpectralMaterial::DispersiveDielectric { reflectance: a, transmittance: b, .. }
                | SpectralMaterial::Lanes { first: a, second: b } => {
                    prepare(a);
                    prepare(b);
                }
            }
        }
        for emission in &mut self.spectral.emitters {
            if let SpectralEmission::Fixed(p) = emission {
                *p = p.prepared();
            }
        }
        for (emitter, spectral) in self.emitters.iter_mut().zip(&self.spectral.emitters) {
            if let SpectralEmission::Fixed(_) = spectral {
                match emitter {
                    Emitter::Area(l) => l.radiance = Rgb::ONE,
                    Emitter::Point(l) => l.intensity = Rgb::ONE,
                    Emitter::Spot(l) => l.intensity = Rgb::ONE,
                    Emitter::Directional(l) => l.irradiance = Rgb::ONE,
                    Emitter::Constant(l) => l.radiance = Rgb::ONE,
                    Emitter::EnvMap(_) => {}
                }
            }
        }
        self.spectral.enabled = true;
        Ok(())
    }

    /// True in spectral mode.
    #[inline]
    pub fn is_spectral(&self) -> bool {
        self.spectral.enabled
    }
}

/// A material's BSDF at a hit in spectral mode, its colours at the path's
/// wavelengths.
#[derive(Clone, Copy, Debug)]
pub enum SpectralBsdf {
    /// Lambertian.
    Diffuse(Diffuse<Spectral4>),
    /// Modified Phong.
    Phong(Phong<Spectral4>),
    /// A smooth dielectric of constant η: the RGB model's lobe choice and
    /// direction, with these tints.
    Dielectric {
        /// R.
        reflectance: Spectral4,
        /// T.
        transmittance: Spectral4,
    },
    /// A smooth dielectric of η(λ): its own lobe choice and directions.
    DispersiveDielectric(DispersiveDielectric),
    /// A smooth or rough conductor: the RGB model's directions and
    /// densities, with this Fresnel term's η, κ and tint.
    Conductor {
        /// η.
        eta: Spectral4,
        /// κ.
        k: Spectral4,
        /// `specular_reflectance`.
        specular: Spectral4,
    },
    /// A model of [`SpectralMaterial::Lanes`]: the RGB model with its two
    /// colours at the first three wavelengths (`first`) and at the fourth
    /// (`fourth`, in every channel). Its formulas treat each channel by
    /// itself and its directions, densities and lobe choices do not depend
    /// on the colours, so lane i of the spectral value is channel i of
    /// `first` (i < 3) or channel 0 of `fourth`: the value at λ_i, with
    /// everything per wavelength (a plastic's ρ/(1 − F_dr·ρ) included).
    Lanes {
        /// The model at λ_0, λ_1, λ_2.
        first: Bsdf,
        /// The model at λ_3.
        fourth: Bsdf,
    },
}

/// The two colours of a [`SpectralMaterial::Lanes`] model (as its RGB
/// material holds them: textures looked up).
fn lane_colors(bsdf: &Bsdf) -> (Rgb, Rgb) {
    match bsdf {
        Bsdf::Plastic(p) => (p.diffuse, p.specular),
        Bsdf::RoughPlastic(p) => (p.diffuse, p.specular),
        Bsdf::RoughDielectric(d) => (d.tints.reflectance, d.tints.transmittance),
        Bsdf::ThinDielectric(d) => (d.tints.reflectance, d.tints.transmittance),
        _ => (Rgb::ONE, Rgb::ONE),
    }
}

/// `bsdf` with the two colours of [`lane_colors`] replaced.
fn with_lane_colors(bsdf: &Bsdf, first: Rgb, second: Rgb) -> Bsdf {
    let mut bsdf = *bsdf;
    match &mut bsdf {
        Bsdf::Plastic(p) => (p.diffuse, p.specular) = (first, second),
        Bsdf::RoughPlastic(p) => (p.diffuse, p.specular) = (first, second),
        Bsdf::RoughDielectric(d) => (d.tints.reflectance, d.tints.transmittance) = (first, second),
        Bsdf::ThinDielectric(d) => (d.tints.reflectance, d.tints.transmittance) = (first, second),
        _ => {}
    }
    bsdf
}

/// The spectral value of lanes `first` (λ_0..λ_2) and `fourth` (λ_3).
#[inline]
fn join_lanes(first: Rgb, fourth: Rgb) -> Spectral4 {
    first.extend(fourth.x)
}

/// The sample of a [`SpectralBsdf::Lanes`] model from its two RGB samples
/// (the same direction: it does not depend on the colours); a lane whose
/// model gives no sample (its weight 0) is 0.
fn join_lane_samples(first: Option<BsdfSample>, fourth: Option<BsdfSample>) -> Option<BsdfSample<Spectral4>> {
    let (s, weight) = match (first, fourth) {
        (Some(a), Some(b)) => (a, join_lanes(a.weight, b.weight)),
        (Some(a), None) => (a, join_lanes(a.weight, Rgb::ZERO)),
        (None, Some(b)) => (b, join_lanes(Rgb::ZERO, b.weight)),
        (None, None) => return None,
    };
    Some(BsdfSample { wo: s.wo, pdf: s.pdf, weight, delta: s.delta, eta: s.eta })
}

/// A perturbed material's nested BSDF in spectral mode (what a `normalmap`
/// or `bumpmap` frame evaluates, [`crate::bsdf::PerturbedFrame`]): the
/// material without its perturbation and its two-sided mirroring (both
/// done outside), with its colours at the path's wavelengths. When it
/// samples, it carries the path's wavelengths, which a dispersive nested
/// dielectric may terminate (read back after the frame's `sample`);
/// evaluation needs none.
struct PerturbedSpectral<'a> {
    nested: Material,
    bsdf: &'a SpectralBsdf,
    wavelengths: Option<Cell<HeroWavelengths>>,
}

impl<'a> PerturbedSpectral<'a> {
    fn new(material: &Material, bsdf: &'a SpectralBsdf, wavelengths: Option<HeroWavelengths>) -> Self {
        let mut nested = *material;
        (nested.two_sided, nested.perturbation) = (false, None);
        Self { nested, bsdf, wavelengths: wavelengths.map(Cell::new) }
    }
}

impl BsdfModel<Spectral4> for PerturbedSpectral<'_> {
    fn eval(&self, wi: Vec3, wo: Vec3) -> Spectral4 {
        self.eval_pdf(wi, wo).0
    }
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        self.eval_pdf(wi, wo).1
    }
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (Spectral4, f32) {
        Spectral4::eval_pdf::<super::GeneralKernel>(&self.nested, self.bsdf, wi, wo)
    }
    fn sample(&self, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample<Spectral4>> {
        // Built with the path's wavelengths wherever a frame samples
        // (`Spectral4::sample`); without them there is nothing to sample.
        let cell = self.wavelengths.as_ref()?;
        let mut wavelengths = cell.get();
        let s = Spectral4::sample::<super::GeneralKernel>(&self.nested, self.bsdf, wi, u_lobe, u, &mut wavelengths);
        cell.set(wavelengths);
        s
    }
    /// Not asked in spectral mode (the views that show albedos, `opengl`
    /// and radiosity, are refused there): 0.
    fn albedo(&self, _wi: Vec3) -> Spectral4 {
        Spectral4::ZERO
    }
    fn has_smooth_lobe(&self) -> bool {
        self.nested.has_smooth_lobe()
    }
}

/// The conductor Fresnel term of [`fresnel_conductor`] at four wavelengths.
#[inline]
fn fresnel_conductor4(cos_theta_i: f32, eta: Spectral4, k: Spectral4) -> Spectral4 {
    let f = fresnel_conductor(cos_theta_i, eta.truncate(), k.truncate());
    let w = fresnel_conductor(cos_theta_i, Rgb::splat(eta.w), Rgb::splat(k.w));
    f.extend(w.x)
}

/// The colour type of a render: what the integrators are generic over.
/// `Rgb`'s methods are the RGB scene's own queries (their associated
/// types `()`), so RGB mode compiles to the code it was before.
pub trait RenderColor: Color {
    /// The wavelengths a path carries (`()` for RGB).
    type Wavelengths: Copy;
    /// A material's BSDF colours at a hit (`()` for RGB: the material has them).
    type HitBsdf: Copy;
    /// True for the spectral type (the render loop's compile-time choice).
    const SPECTRAL: bool;

    /// Draws a path's wavelengths (RGB draws nothing).
    fn sample_wavelengths<S: Sampler>(sampler: &mut S) -> Self::Wavelengths;

    /// The BSDF colours of `material` (the RGB material at `si`, textures
    /// looked up) at the path's wavelengths.
    /// `u_mix` is the number that chose `material` within a mix
    /// ([`Scene::material_at`]).
    fn hit_bsdf(
        scene: &Scene,
        si: &SurfaceInteraction,
        material: &Material,
        u_mix: f32,
        wl: &Self::Wavelengths,
    ) -> Self::HitBsdf;

    /// [`BsdfModel::eval_pdf`] in kernel `K`.
    fn eval_pdf<K: Kernel>(material: &Material, bsdf: &Self::HitBsdf, wi: Vec3, wo: Vec3) -> (Self, f32);

    /// [`BsdfModel::sample`] in kernel `K`, at the path's wavelengths `wl`
    /// (spectral mode: a dispersive refraction terminates the secondary
    /// wavelengths and records it there).
    fn sample<K: Kernel>(
        material: &Material,
        bsdf: &Self::HitBsdf,
        wi: Vec3,
        u_lobe: f32,
        u: Vec2,
        wl: &mut Self::Wavelengths,
    ) -> Option<BsdfSample<Self>>;

    /// The radiance of emitter `emitter` from the RGB value `rgb` its code
    /// returned.
    fn emission(scene: &Scene, emitter: u32, rgb: Rgb, wl: &Self::Wavelengths) -> Self;

    /// An RGB reflectance (the ambient extension's) at the wavelengths.
    fn reflectance(rgb: Rgb, wl: &Self::Wavelengths) -> Self;

    /// An RGB emission (the ambient extension's) at the wavelengths.
    fn emitted(rgb: Rgb, wl: &Self::Wavelengths) -> Self;

    /// The linear sRGB value the film gets for the path's estimate `self`.
    fn to_film(self, wl: &Self::Wavelengths) -> Rgb;

    /// The CIE XYZ estimate of the sample `self` where the colour type has
    /// one of its own (spectral: the sample's XYZ, Mitsuba's
    /// `spectrum_to_xyz`); None for RGB, whose XYZ is its RGB converted.
    fn film_xyz(self, wl: &Self::Wavelengths) -> Option<Rgb>;

    /// The value of an integrator that estimates RGB only (`opengl`,
    /// radiosity): `rgb()` in RGB mode; 0 in spectral mode, which refuses
    /// those integrators (`LoadedScene::use_spectral_mode`).
    fn rgb_only(rgb: impl FnOnce() -> Rgb) -> Self;
}

impl RenderColor for Rgb {
    type Wavelengths = ();
    type HitBsdf = ();
    const SPECTRAL: bool = false;

    #[inline(always)]
    fn sample_wavelengths<S: Sampler>(_: &mut S) {}

    #[inline(always)]
    fn hit_bsdf(_: &Scene, _: &SurfaceInteraction, _: &Material, _: f32, _: &()) {}

    #[inline(always)]
    fn eval_pdf<K: Kernel>(material: &Material, _: &(), wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        K::eval_pdf(material, wi, wo)
    }

    #[inline(always)]
    fn sample<K: Kernel>(
        material: &Material,
        _: &(),
        wi: Vec3,
        u_lobe: f32,
        u: Vec2,
        _: &mut (),
    ) -> Option<BsdfSample> {
        K::sample(material, wi, u_lobe, u)
    }

    #[inline(always)]
    fn emission(_: &Scene, _: u32, rgb: Rgb, _: &()) -> Rgb {
        rgb
    }

    #[inline(always)]
    fn reflectance(rgb: Rgb, _: &()) -> Rgb {
        rgb
    }

    #[inline(always)]
    fn emitted(rgb: Rgb, _: &()) -> Rgb {
        rgb
    }

    #[inline(always)]
    fn to_film(self, _: &()) -> Rgb {
        self
    }

    #[inline(always)]
    fn film_xyz(self, _: &()) -> Option<Rgb> {
        None
    }

    #[inline(always)]
    fn rgb_only(rgb: impl FnOnce() -> Rgb) -> Rgb {
        rgb()
    }
}

impl RenderColor for Spectral4 {
    type Wavelengths = HeroWavelengths;
    type HitBsdf = SpectralBsdf;
    const SPECTRAL: bool = true;

    #[inline]
    fn sample_wavelengths<S: Sampler>(sampler: &mut S) -> HeroWavelengths {
        HeroWavelengths::sample(f64::from(sampler.next_1d()))
    }

    #[inline]
    fn hit_bsdf(
        scene: &Scene,
        si: &SurfaceInteraction,
        material: &Material,
        u_mix: f32,
        wl: &HeroWavelengths,
    ) -> SpectralBsdf {
        let mut index = scene.shapes[si.shape as usize].material as usize;
        if scene.has_material_mixes() {
            // The part of the mix that `material` is (the same choice).
            index = scene.choose_material(index, si, u_mix);
        }
        match (scene.spectral.materials.get(index), &material.bsdf) {
            (Some(Ok(SpectralMaterial::Diffuse { reflectance })), Bsdf::Diffuse(d)) => {
                SpectralBsdf::Diffuse(Diffuse { reflectance: reflectance.eval(d.reflectance, wl) })
            }
            (Some(Ok(SpectralMaterial::Phong { diffuse, specular })), Bsdf::Phong(p)) => {
                SpectralBsdf::Phong(p.with_colors(diffuse.eval(p.diffuse, wl), specular.eval(p.specular, wl)))
            }
            (Some(Ok(SpectralMaterial::Dielectric { reflectance, transmittance })), Bsdf::Dielectric(d)) => {
                SpectralBsdf::Dielectric {
                    reflectance: reflectance.eval(d.tints.reflectance, wl),
                    transmittance: transmittance.eval(d.tints.transmittance, wl),
                }
            }
            (
                Some(Ok(SpectralMaterial::DispersiveDielectric { reflectance, transmittance, ior })),
                Bsdf::Dielectric(d),
            ) => SpectralBsdf::DispersiveDielectric(DispersiveDielectric {
                eta: ior.relative4(&wl.wavelengths),
                reflectance: reflectance.eval(d.tints.reflectance, wl),
                transmittance: transmittance.eval(d.tints.transmittance, wl),
            }),
            (Some(Ok(SpectralMaterial::Conductor { eta, k, specular })), Bsdf::Conductor(c)) => {
                SpectralBsdf::Conductor { eta: eta.eval(wl), k: k.eval(wl), specular: specular.eval(c.specular, wl) }
            }
            (Some(Ok(SpectralMaterial::Conductor { eta, k, specular })), Bsdf::RoughConductor(c)) => {
                SpectralBsdf::Conductor { eta: eta.eval(wl), k: k.eval(wl), specular: specular.eval(c.specular, wl) }
            }
            (Some(Ok(SpectralMaterial::Lanes { first, second })), bsdf) => {
                let (rgb_first, rgb_second) = lane_colors(bsdf);
                let (a, b) = (first.eval(rgb_first, wl), second.eval(rgb_second, wl));
                SpectralBsdf::Lanes {
                    first: with_lane_colors(bsdf, a.truncate(), b.truncate()),
                    fourth: with_lane_colors(bsdf, Rgb::splat(a.w), Rgb::splat(b.w)),
                }
            }
            // Refused by `enable_spectral_mode`: never met.
            _ => SpectralBsdf::Diffuse(Diffuse { reflectance: Spectral4::ZERO }),
        }
    }

    #[inline]
    fn eval_pdf<K: Kernel>(material: &Material, bsdf: &SpectralBsdf, wi: Vec3, wo: Vec3) -> (Spectral4, f32) {
        let (wi, wo) = if material.mirrored(wi) { (flip_z(wi), flip_z(wo)) } else { (wi, wo) };
        if let Some(frame) = &material.perturbation {
            return frame.eval_pdf(&PerturbedSpectral::new(material, bsdf, None), wi, wo);
        }
        match bsdf {
            SpectralBsdf::Diffuse(b) => b.eval_pdf(wi, wo),
            SpectralBsdf::Phong(b) => b.eval_pdf(wi, wo),
            SpectralBsdf::Dielectric { .. } | SpectralBsdf::DispersiveDielectric(_) => (Spectral4::ZERO, 0.0),
            SpectralBsdf::Conductor { eta, k, specular } => match &material.bsdf {
                Bsdf::RoughConductor(c) if wi.z > 0.0 && wo.z > 0.0 => {
                    let (value, pdf, h) = c.eval_pdf_parts(wi, wo);
                    (fresnel_conductor4(wi.dot(h), *eta, *k) * *specular * value, pdf)
                }
                _ => (Spectral4::ZERO, 0.0),
            },
            SpectralBsdf::Lanes { first, fourth } => {
                let (value, pdf) = first.eval_pdf(wi, wo);
                (join_lanes(value, fourth.eval(wi, wo)), pdf)
            }
        }
    }

    #[inline]
    fn sample<K: Kernel>(
        material: &Material,
        bsdf: &SpectralBsdf,
        wi: Vec3,
        u_lobe: f32,
        u: Vec2,
        wl: &mut HeroWavelengths,
    ) -> Option<BsdfSample<Spectral4>> {
        let mirrored = material.mirrored(wi);
        let wi = if mirrored { flip_z(wi) } else { wi };
        let s = match bsdf {
            // A `normalmap` or `bumpmap`: the nested BSDF in its frame.
            _ if material.perturbation.is_some() => material.perturbation.and_then(|frame| {
                let nested = PerturbedSpectral::new(material, bsdf, Some(*wl));
                let s = frame.sample(&nested, wi, u_lobe, u);
                if let Some(cell) = &nested.wavelengths {
                    *wl = cell.get();
                }
                s
            }),
            SpectralBsdf::Diffuse(b) => b.sample(wi, u_lobe, u),
            SpectralBsdf::Phong(b) => b.sample(wi, u_lobe, u),
            SpectralBsdf::Dielectric { reflectance, transmittance } => {
                // The RGB model's choice (tints do not enter it); refraction
                // carries the radiance factor η_ti² = 1/η².
                let s = material.bsdf.sample(wi, u_lobe, u)?;
                let refracted = s.wo.z * wi.z < 0.0;
                let weight = if refracted { *transmittance * (1.0 / (s.eta * s.eta)) } else { *reflectance };
                Some(BsdfSample { wo: s.wo, pdf: s.pdf, weight, delta: s.delta, eta: s.eta })
            }
            SpectralBsdf::DispersiveDielectric(b) => b.sample(wi, u_lobe, &mut wl.secondary_terminated),
            SpectralBsdf::Conductor { eta, k, specular } => match &material.bsdf {
                _ if wi.z <= 0.0 => None,
                Bsdf::RoughConductor(c) => c.sample_parts(wi, u).map(|(wo, pdf, weight, cos_m)| BsdfSample {
                    wo,
                    pdf,
                    weight: fresnel_conductor4(cos_m, *eta, *k) * *specular * weight,
                    delta: false,
                    eta: 1.0,
                }),
                _ => Some(BsdfSample {
                    wo: reflect(wi),
                    pdf: 1.0,
                    weight: fresnel_conductor4(wi.z, *eta, *k) * *specular,
                    delta: true,
                    eta: 1.0,
                }),
            },
            SpectralBsdf::Lanes { first, fourth } => {
                join_lane_samples(first.sample(wi, u_lobe, u), fourth.sample(wi, u_lobe, u))
            }
        }?;
        Some(if mirrored { BsdfSample { wo: flip_z(s.wo), ..s } } else { s })
    }

    #[inline]
    fn emission(scene: &Scene, emitter: u32, rgb: Rgb, wl: &HeroWavelengths) -> Spectral4 {
        match scene.spectral.emitters.get(emitter as usize) {
            Some(SpectralEmission::Fixed(p)) => p.eval(wl) * rgb.x,
            _ => upsampled_emission_at(rgb, wl),
        }
    }

    #[inline]
    fn reflectance(rgb: Rgb, wl: &HeroWavelengths) -> Spectral4 {
        upsampled_reflectance_at(rgb, wl)
    }

    #[inline]
    fn emitted(rgb: Rgb, wl: &HeroWavelengths) -> Spectral4 {
        upsampled_emission_at(rgb, wl)
    }

    #[inline]
    fn to_film(self, wl: &HeroWavelengths) -> Rgb {
        let rgb = xyz_to_linear_srgb(sample_xyz(&self.to_array().map(f64::from), wl));
        Rgb::new(rgb[0] as f32, rgb[1] as f32, rgb[2] as f32)
    }

    #[inline]
    fn film_xyz(self, wl: &HeroWavelengths) -> Option<Rgb> {
        let xyz = sample_xyz(&self.to_array().map(f64::from), wl);
        Some(Rgb::new(xyz[0] as f32, xyz[1] as f32, xyz[2] as f32))
    }

    fn rgb_only(_: impl FnOnce() -> Rgb) -> Spectral4 {
        Spectral4::ZERO
    }
}
