//! The loader's half of spectral mode ([`crate::scene::SpectralTables`]):
//! the spectral form of each material's and emitter's colour parameters,
//! read from the same properties its plugin read, or the error naming the
//! plugin that spectral mode does not render yet.

use crate::bsdf::conductor_spectra::conductor_spectra;
use crate::bsdf::dielectric::DielectricIor;
use crate::bsdf::{Bsdf, Material, MaterialTextures};
use crate::diagnostic::{Diagnostic, Result};
use crate::light::Emitter;
use crate::properties::{describe, Props, SceneObject};
use crate::scene::{SpectralEmission, SpectralMaterial, SpectralSlot, NOT_SUPPORTED};
use crate::spectrum::param::SpectralParam;

/// What spectral mode renders, for the refusals.
const SPECTRAL_BSDFS: &str = "diffuse, phong, plastic, roughplastic, dielectric, roughdielectric, \
     thindielectric, conductor, roughconductor, null, and twosided, mask, blendbsdf, normalmap, bumpmap of them";

/// The error at `obj`: its plugin is not supported in spectral mode.
pub(super) fn unsupported(obj: &SceneObject, supported: &str) -> Diagnostic {
    Diagnostic::at(obj.location.clone(), format!("{} is {NOT_SUPPORTED} (supported there: {supported})", describe(obj)))
}

/// The spectral form of the material `obj` (a BSDF plugin, or a `twosided`
/// of one) that the loader built as `material` with `textures`;
/// `dielectric_ior` reads a `dielectric`'s indices from its object
/// ([`DielectricIor::from_props`]).
pub(super) fn material(
    obj: &SceneObject,
    material: &Material,
    textures: &MaterialTextures,
    dielectric_ior: impl FnOnce(&SceneObject) -> Result<DielectricIor>,
) -> Result<SpectralMaterial> {
    let model = match obj.plugin_type.as_str() {
        "twosided" => Props::new(obj).children("bsdf").first().copied().map_or(obj, |b| b.as_ref()),
        _ => obj,
    };
    let Some(mut spectral) = SpectralMaterial::of_rgb(material, textures) else {
        return Err(unsupported(model, SPECTRAL_BSDFS));
    };
    let props = Props::new(model);
    let read = |slot: &mut SpectralSlot, name: &'static str| -> Result<()> {
        if let (SpectralSlot::Fixed(_), Some(param)) = (&slot, props.spectral_color(name, false)?) {
            *slot = SpectralSlot::Fixed(param);
        }
        Ok(())
    };
    match &mut spectral {
        SpectralMaterial::Diffuse { reflectance } => read(reflectance, "reflectance")?,
        SpectralMaterial::Phong { diffuse, specular } => {
            read(diffuse, "diffuse_reflectance")?;
            read(specular, "specular_reflectance")?;
        }
        SpectralMaterial::Dielectric { reflectance, transmittance } => {
            read(reflectance, "specular_reflectance")?;
            read(transmittance, "specular_transmittance")?;
        }
        SpectralMaterial::DispersiveDielectric { .. } => {}
        SpectralMaterial::Lanes { first, second } => {
            let names = match material.bsdf {
                Bsdf::Plastic(_) | Bsdf::RoughPlastic(_) => Some(("diffuse_reflectance", "specular_reflectance")),
                Bsdf::RoughDielectric(_) | Bsdf::ThinDielectric(_) => {
                    Some(("specular_reflectance", "specular_transmittance"))
                }
                _ => None,
            };
            if let Some((first_name, second_name)) = names {
                read(first, first_name)?;
                read(second, second_name)?;
            }
        }
        SpectralMaterial::Conductor { eta, k, specular } => {
            read(specular, "specular_reflectance")?;
            // The plugin checked `material` against `eta`/`k` and the names.
            let name = props.string("material", "none")?;
            if let Some((eta_spectrum, k_spectrum)) = conductor_spectra(&name) {
                (*eta, *k) = (SpectralParam::Sampled(eta_spectrum.into()), SpectralParam::Sampled(k_spectrum.into()));
            }
            for (param, name) in [(eta, "eta"), (k, "k")] {
                if let Some(value) = props.spectral_color(name, false)? {
                    *param = value;
                }
            }
        }
    }
    if let SpectralMaterial::Dielectric { reflectance, transmittance } = &spectral {
        let ior = dielectric_ior(model)?;
        if ior.is_dispersive() {
            let (reflectance, transmittance) = (reflectance.clone(), transmittance.clone());
            spectral = SpectralMaterial::DispersiveDielectric { reflectance, transmittance, ior };
        }
    }
    Ok(spectral)
}

/// The spectral form of the colour of `emitter`, built from `obj`.
pub(super) fn emission(obj: &SceneObject, emitter: &Emitter) -> Result<SpectralEmission> {
    let name = match emitter {
        Emitter::Area(l) if l.texture.is_some() => return Ok(SpectralEmission::Upsampled),
        Emitter::Spot(l) if l.projection.is_some() => return Ok(SpectralEmission::Upsampled),
        Emitter::EnvMap(_) => return Ok(SpectralEmission::Upsampled),
        Emitter::Area(_) | Emitter::Constant(_) => "radiance",
        Emitter::Point(_) | Emitter::Spot(_) => "intensity",
        Emitter::Directional(_) => "irradiance",
    };
    // Absent: the plugin's default, 1 (Mitsuba's d65 of white).
    let default = crate::spectrum::param::SpectralParam::RgbEmission(crate::math::Rgb::ONE);
    Ok(SpectralEmission::Fixed(Props::new(obj).spectral_color(name, true)?.unwrap_or(default)))
}

/// What spectral mode runs, for the refusals of integrators.
const SPECTRAL_INTEGRATORS: &str = "the path and direct integrators, and moment and aov of them";

/// The error of an integrator spectral mode does not run (`path`,
/// `direct`, and `moment`/`aov` of them it does), at `obj` or the nested
/// integrator it names.
pub(super) fn integrator(obj: Option<&SceneObject>) -> Option<Diagnostic> {
    let obj = obj?;
    match obj.plugin_type.as_str() {
        "path" | "direct" => None,
        "moment" | "aov" => Props::new(obj).children("integrator").into_iter().find_map(|c| integrator(Some(c))),
        _ => Some(unsupported(obj, SPECTRAL_INTEGRATORS)),
    }
}

impl super::LoadedScene {
    /// Turns spectral mode on (`render --mode spectral`,
    /// [`crate::scene::Scene::enable_spectral_mode`]): an error naming the
    /// first plugin it cannot render (the integrator first).
    pub fn use_spectral_mode(&mut self) -> Result<()> {
        if !self.integrator.runs_per_wavelength() {
            return Err(self.scene.spectral.integrator.clone().unwrap_or_else(|| {
                Diagnostic::new(format!(
                    "the '{}' integrator is {NOT_SUPPORTED} (supported there: {SPECTRAL_INTEGRATORS})",
                    self.integrator.name()
                ))
            }));
        }
        self.scene.enable_spectral_mode()
    }
}

impl<I> super::LoadedScene<I> {
    /// The integrator's name as parts, render states and EXR metadata
    /// record it: with ` --mode spectral` in spectral mode, so that parts
    /// and states of the two modes are refused together (the merge and the
    /// resume name both).
    pub fn integrator_label(&self, name: &'static str) -> &'static str {
        match (self.scene.is_spectral(), name) {
            (false, _) => name,
            (true, "path") => "path --mode spectral",
            (true, "direct") => "direct --mode spectral",
            (true, "moment") => "moment --mode spectral",
            (true, "aov") => "aov --mode spectral",
            (true, _) => "(unsupported) --mode spectral",
        }
    }
}
