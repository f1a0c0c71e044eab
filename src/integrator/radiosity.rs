//! The `radiosity` integrator: a thin view over a [`crate::radiosity`]
//! solution, computed once before rendering: [`RadiosityIntegrator::prepare`]
//! turns the parsed settings into a [`PreparedRadiosity`] holding the
//! solution, the only form that renders.
//! Per camera ray it shows
//!
//! - `flat`: the radiance L = B_e/π of the element hit (constant per element);
//! - `gouraud`: L = Σ_k w_k B_{v_k}/π, the vertex radiosities interpolated
//!   with the hit's barycentric weights w_k in the element (smooth, but
//!   shadows and highlights smaller than an element are lost or smeared);
//! - `final_gather`: one bounce of path tracing that looks the solution up
//!   instead of recursing. At the camera hit x,
//!   L(x) = L_e(x) + L_direct(x) + ∫ f(x) (B(y) − E(y))/π cos θ dω,
//!   where the direct light (emitters, by light sampling and BSDF sampling
//!   with MIS, exactly as the path tracer's first bounce) is computed per
//!   pixel and only the *reflected* part of the radiosity at the gathered
//!   point y (its B minus its own emission E) comes from the mesh. Meshing
//!   artifacts move one bounce away, where they are averaged over the
//!   hemisphere; x may have any BSDF (glossy Phong is rendered exactly at x).
//!
//! Radiosity is view-independent and diffuse: flat and gouraud show every
//! surface as Lambertian with its diffuse reflectance.
//!
//! | Parameter            | Type    | Default      | Meaning |
//! |----------------------|---------|--------------|---------|
//! | `patch_size`         | float   | —            | longest patch edge (scene units); excludes `patch_count` |
//! | `patch_count`        | integer | 1000         | about this many patches, 1 to 50 000 000 |
//! | `subdivision`        | integer | 1            | elements per patch edge (m² elements per patch: patches shoot, elements receive) |
//! | `form_factors`       | string  | hemicube     | `hemicube` or `rays` |
//! | `hemicube_resolution`| integer | 128          | cells per hemicube edge, 2 to 8192 (rounded down to even) |
//! | `rays`               | integer | 16           | visibility rays per (element, patch) pair (`rays` method; 1 to 65536) |
//! | `adaptive_rays`      | boolean | true         | 4 pilot rays decide a pair when they agree (all `rays` otherwise) |
//! | `solver`             | string  | progressive  | `progressive`, `jacobi` (generations) or `gauss_seidel` (assembled matrix, small scenes) |
//! | `tolerance`          | float   | 0.001        | stop when unshot power / emitted power is below this (Gauss–Seidel: the last sweep's change) |
//! | `max_iterations`     | integer | unlimited    | shots (progressive) or sweeps |
//! | `time_budget`        | float   | unlimited    | seconds of solve time |
//! | `max_depth`          | integer | −1           | Mitsuba's path length: light bounced at most D − 1 times reaches the eye (D − 2 in the solution with `final_gather`); implies Jacobi |
//! | `display`            | string  | final_gather | `flat`, `gouraud`, `final_gather` |
//! | `gather_lookup`      | string  | gouraud      | final gather reads the solution `flat` or `gouraud` |
//! | `ambient`            | boolean | true         | add the ambient term of the unshot remainder (progressive) |
//! | `batch`              | integer | 4            | patches shot at once (in parallel) |
//! | `direct_samples`     | integer | 16           | light samples per element for point, spot, directional and constant emitters |
//!
//! The defaults are [`RadiosityIntegrator::default`]'s (the solver's
//! [`RadiositySettings::default`] and the `DEFAULT_*` constants of
//! [`crate::radiosity`] for the form-factor methods not chosen).

use std::sync::Arc;

use crate::bsdf::BsdfModel;
use crate::diagnostic::Result;
use crate::math::{Ray, Rgb, INV_PI};
use crate::properties::Props;
use crate::radiosity::{
    bounce_limit, parameters, solve, FormFactorMethod, RadiositySettings, Resolution, Solution, SolverKind,
    StopCriteria, DEFAULT_ADAPTIVE_RAYS, DEFAULT_HEMICUBE_RESOLUTION, DEFAULT_PATCH_COUNT, DEFAULT_RAYS,
};
use crate::sampling::Sampler;
use crate::scene::Scene;

use super::mis::power_heuristic;
use super::RadianceEstimator;

/// How the solution is shown (the `display` parameter).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RadiosityDisplay {
    /// Element values.
    Flat,
    /// Vertex values interpolated.
    Gouraud,
    /// One bounce of path tracing into the solution.
    FinalGather,
}

impl RadiosityDisplay {
    /// The parameter value.
    pub fn name(&self) -> &'static str {
        match self {
            RadiosityDisplay::Flat => "flat",
            RadiosityDisplay::Gouraud => "gouraud",
            RadiosityDisplay::FinalGather => "final_gather",
        }
    }

    /// From the parameter value.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "flat" => Some(RadiosityDisplay::Flat),
            "gouraud" => Some(RadiosityDisplay::Gouraud),
            "final_gather" => Some(RadiosityDisplay::FinalGather),
            _ => None,
        }
    }
}

/// The `solver` parameter's values.
const SOLVERS: [(&str, SolverKind); 3] = [
    ("progressive", SolverKind::Progressive),
    ("jacobi", SolverKind::Jacobi),
    ("gauss_seidel", SolverKind::GaussSeidel),
];

/// The `radiosity` integrator's settings, as parsed.
#[derive(Clone, Debug, PartialEq)]
pub struct RadiosityIntegrator {
    /// What to solve.
    pub settings: RadiositySettings,
    /// How to show it.
    pub display: RadiosityDisplay,
    /// Final gather reads interpolated (true) or element (false) values.
    pub gather_smooth: bool,
}

impl Default for RadiosityIntegrator {
    fn default() -> Self {
        Self { settings: RadiositySettings::default(), display: RadiosityDisplay::FinalGather, gather_smooth: true }
    }
}

/// The integer parameter `range.name` (or `default`), checked against its
/// range ([`parameters`]: the flags are checked by the same ranges).
fn checked(props: &Props, range: &parameters::IntegerRange, default: u32) -> Result<u32> {
    let value = props.integer(range.name, default as i64)?;
    Ok(range.check(value).map_err(|m| props.parameter_error(range.name, m))? as u32)
}

impl RadiosityIntegrator {
    /// Reads `<integrator type="radiosity">`'s parameters (table above).
    pub fn from_props(props: &Props) -> Result<Self> {
        let defaults = Self::default();
        let d = &defaults.settings;
        let resolution = match (props.float_opt("patch_size")?, props.has("patch_count")) {
            (Some(_), true) => return Err(props.error("give either 'patch_size' or 'patch_count', not both")),
            (Some(size), false) => Resolution::PatchSize(
                parameters::check_patch_size(size).map_err(|m| props.parameter_error("patch_size", m))?,
            ),
            (None, _) => Resolution::PatchCount(checked(props, &parameters::PATCH_COUNT, DEFAULT_PATCH_COUNT)?),
        };
        let subdivision = checked(props, &parameters::SUBDIVISION, d.subdivision)?;
        let resolution_cells = checked(props, &parameters::HEMICUBE_RESOLUTION, DEFAULT_HEMICUBE_RESOLUTION)?;
        let rays = checked(props, &parameters::RAYS, DEFAULT_RAYS)?;
        let adaptive = props.boolean("adaptive_rays", DEFAULT_ADAPTIVE_RAYS)?;
        let default_method = match d.form_factors {
            FormFactorMethod::Hemicube { .. } => "hemicube",
            FormFactorMethod::Rays { .. } => "rays",
        };
        let form_factors = match props.choice("form_factors", default_method, &["hemicube", "rays"])?.as_str() {
            "rays" => FormFactorMethod::Rays { rays, adaptive },
            _ => FormFactorMethod::Hemicube { resolution: resolution_cells & !1 },
        };
        let default_solver = SOLVERS.iter().find(|(_, kind)| *kind == d.solver).map_or(SOLVERS[0].0, |(name, _)| name);
        let solver_name = props.choice("solver", default_solver, &SOLVERS.map(|(name, _)| name))?;
        let solver = SOLVERS.iter().find(|(name, _)| *name == solver_name).map_or(d.solver, |(_, kind)| *kind);
        let tolerance = parameters::check_tolerance(props.float("tolerance", d.stop.tolerance)?)
            .map_err(|m| props.parameter_error("tolerance", m))?;
        let max_iterations =
            props.has("max_iterations").then(|| props.integer_in("max_iterations", 0, 0, i64::MAX)).transpose()?;
        let time_budget =
            match props.float_opt("time_budget")? {
                Some(t) => Some(crate::params::positive_duration(t).ok_or_else(|| {
                    props.error(format!("'time_budget' must be a positive number of seconds, got {t}"))
                })?),
                None => d.stop.time_budget,
            };
        let default_depth = d.max_depth.map_or(-1, |depth| depth as i64);
        let max_depth = props.integer_in("max_depth", default_depth, -1, u32::MAX as i64 - 1)?;
        let display_name = props.choice("display", defaults.display.name(), &["flat", "gouraud", "final_gather"])?;
        let display = RadiosityDisplay::from_name(&display_name).unwrap_or(defaults.display);
        let default_lookup = if defaults.gather_smooth { "gouraud" } else { "flat" };
        let gather_smooth = props.choice("gather_lookup", default_lookup, &["flat", "gouraud"])? == "gouraud";
        let settings = RadiositySettings {
            resolution,
            subdivision,
            form_factors,
            solver,
            stop: StopCriteria {
                tolerance,
                max_iterations: max_iterations.map(|m| m as u64).or(d.stop.max_iterations),
                time_budget,
            },
            max_depth: (max_depth >= 0).then_some(max_depth as u32),
            ambient: props.boolean("ambient", d.ambient)?,
            batch: props.integer_in("batch", d.batch as i64, 1, 1024)? as usize,
            direct_samples: props.integer_in("direct_samples", d.direct_samples as i64, 1, 1 << 16)? as u32,
        };
        Ok(Self { settings, display, gather_smooth })
    }

    /// The number of bounces the solution must carry for this display.
    pub fn bounce_limit(&self) -> Option<u64> {
        bounce_limit(self.settings.max_depth, self.display == RadiosityDisplay::FinalGather)
    }

    /// This view of `solution` (e.g. an intermediate one, or one solved
    /// by the caller).
    pub fn with_solution(&self, solution: Arc<Solution>) -> PreparedRadiosity {
        PreparedRadiosity { settings: self.clone(), solution }
    }

    /// Meshes the scene and solves; returns the view and the warnings.
    pub fn prepare(&self, scene: &Scene) -> Result<(PreparedRadiosity, Vec<String>)> {
        let solution =
            solve(&scene.shapes, &scene.materials, &scene.emitters, &self.settings, self.bounce_limit(), &mut |_| {})?;
        let mut warnings = solution.mesh.warnings.clone();
        warnings.extend(crate::radiosity::texture_warnings(scene));
        Ok((self.with_solution(Arc::new(solution)), warnings))
    }
}

/// The `radiosity` integrator with its solution: what renders.
#[derive(Clone, Debug)]
pub struct PreparedRadiosity {
    /// The settings (the solution was solved for them; changing `display`
    /// shows the same solution another way).
    pub settings: RadiosityIntegrator,
    solution: Arc<Solution>,
}

impl PreparedRadiosity {
    /// The solution shown.
    pub fn solution(&self) -> &Arc<Solution> {
        &self.solution
    }

    fn final_gather<S: Sampler>(
        &self,
        scene: &Scene,
        solution: &Solution,
        si: &crate::geometry::SurfaceInteraction,
        sampler: &mut S,
        rays: &mut u64,
    ) -> Rgb {
        let mut radiance = scene.surface_emission(si).map_or(Rgb::ZERO, |(le, _)| le);
        let depth = self.settings.settings.max_depth.unwrap_or(u32::MAX);
        if depth < 2 {
            return radiance;
        }
        let u_mix = if scene.has_material_mixes() { sampler.next_1d() } else { 0.0 };
        let mut resolved = None;
        let material = scene.material_at(si, u_mix, &mut resolved);
        let wi = si.shading.to_local(si.wi);
        // Direct light: light sampling, MIS-weighted (the path tracer's first bounce).
        let selection = scene.emitter_selection_at(si.p, |d| material.pdf(wi, si.shading.to_local(d)));
        if scene.emitter_count() > 0 {
            if let Some(light) = scene.sample_emitter(si, &selection, sampler.next_2d()) {
                let ls = light.sample;
                let (f, bsdf_pdf) = material.eval_pdf(wi, si.shading.to_local(ls.wi));
                if f != Rgb::ZERO {
                    *rays += 1;
                    if !scene.occluded(&ls.shadow_ray) {
                        let weight = if ls.delta { 1.0 } else { power_heuristic(ls.pdf, bsdf_pdf) };
                        radiance += f * ls.radiance * (weight / ls.pdf);
                    }
                }
            }
        }
        // BSDF sampling: emitters (MIS-weighted) and the solution's reflected light.
        let u_lobe = sampler.next_1d();
        let Some(bs) = material.sample(wi, u_lobe, sampler.next_2d()) else {
            return radiance;
        };
        let d = si.shading.to_world(bs.wo);
        *rays += 1;
        let Some(y) = scene.intersect(&si.spawn_ray(d)) else {
            let le = scene.environment_radiance(d);
            if le != Rgb::ZERO {
                radiance += bs.weight * le * power_heuristic(bs.pdf, scene.environment_pdf(si.p, d, &selection));
            }
            return radiance;
        };
        if let Some((le, emitter)) = scene.surface_emission(&y) {
            if le != Rgb::ZERO {
                radiance += bs.weight * le * power_heuristic(bs.pdf, scene.emitter_pdf(emitter, si.p, &y, &selection));
            }
        }
        if depth >= 3 {
            if let Some((e, w)) = solution.mesh.locate(&y) {
                let b = if self.settings.gather_smooth { solution.interpolated(e, w) } else { solution.element(e) };
                let reflected = (b - solution.emission(e)).max(Rgb::ZERO);
                radiance += bs.weight * reflected * INV_PI;
            }
        }
        radiance
    }
}

impl RadianceEstimator for PreparedRadiosity {
    /// Radiance along `ray`.
    fn li<S: Sampler>(&self, scene: &Scene, ray: Ray, sampler: &mut S, rays: &mut u64) -> Rgb {
        let solution = &*self.solution;
        *rays += 1;
        let Some(si) = scene.intersect(&ray) else {
            return scene.environment_radiance(ray.d);
        };
        if self.settings.settings.max_depth == Some(0) {
            return Rgb::ZERO;
        }
        match self.settings.display {
            RadiosityDisplay::Flat => {
                solution.mesh.locate(&si).map_or(Rgb::ZERO, |(e, _)| solution.element(e) * INV_PI)
            }
            RadiosityDisplay::Gouraud => {
                solution.mesh.locate(&si).map_or(Rgb::ZERO, |(e, w)| solution.interpolated(e, w) * INV_PI)
            }
            RadiosityDisplay::FinalGather => self.final_gather(scene, solution, &si, sampler, rays),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{read, scene_with};
    use super::*;

    /// The loader prepares the view; another display of it shares the solution.
    #[test]
    fn prepared_view_holds_the_solution() {
        let loaded =
            scene_with(r#"<integrator type="radiosity"><integer name="patch_count" value="16"/></integrator>"#);
        let crate::integrator::Integrator::Radiosity(view) = &loaded.integrator else { panic!("not radiosity") };
        assert!(!view.solution().mesh.elements.is_empty());
        let flat = RadiosityIntegrator { display: RadiosityDisplay::Flat, ..view.settings.clone() }
            .with_solution(view.solution().clone());
        assert!(Arc::ptr_eq(flat.solution(), view.solution()));
        let mut sampler = crate::sampling::IndependentSampler::new(1);
        sampler.start_sample(glam::UVec2::ZERO, 0);
        let ray = Ray::new(glam::Vec3::new(0.0, 0.0, 4.0), glam::Vec3::new(0.0, 0.0, -1.0));
        assert!(flat.li(&loaded.scene, ray, &mut sampler, &mut 0).max_element() > 0.0);
    }

    #[test]
    fn parameters_are_read() {
        let r = read(
            "radiosity",
            r#"<float name="patch_size" value="0.5"/><string name="form_factors" value="rays"/><integer name="rays" value="8"/><string name="solver" value="gauss_seidel"/><integer name="max_depth" value="3"/><string name="display" value="flat"/><string name="gather_lookup" value="flat"/>"#,
            RadiosityIntegrator::from_props,
        )
        .unwrap();
        assert_eq!(r.settings.resolution, Resolution::PatchSize(0.5));
        assert_eq!(r.settings.form_factors, FormFactorMethod::Rays { rays: 8, adaptive: DEFAULT_ADAPTIVE_RAYS });
        assert_eq!(r.settings.solver, SolverKind::GaussSeidel);
        assert_eq!(r.settings.max_depth, Some(3));
        assert_eq!((r.display, r.gather_smooth), (RadiosityDisplay::Flat, false));
        for (name, kind) in SOLVERS {
            let body = format!(r#"<string name="solver" value="{name}"/>"#);
            assert_eq!(read("radiosity", &body, RadiosityIntegrator::from_props).unwrap().settings.solver, kind);
        }
        let both = r#"<float name="patch_size" value="1"/><integer name="patch_count" value="10"/>"#;
        let e = read("radiosity", both, RadiosityIntegrator::from_props).unwrap_err();
        assert!(e.to_string().contains("give either 'patch_size' or 'patch_count', not both"), "{e}");
        let e = read("radiosity", r#"<float name="tolerance" value="-1"/>"#, RadiosityIntegrator::from_props);
        assert!(e.unwrap_err().to_string().contains("'tolerance' must be ≥ 0"));
    }

    #[test]
    fn display_names_round_trip() {
        for d in [RadiosityDisplay::Flat, RadiosityDisplay::Gouraud, RadiosityDisplay::FinalGather] {
            assert_eq!(RadiosityDisplay::from_name(d.name()), Some(d));
        }
        assert_eq!(RadiosityDisplay::from_name("smooth"), None);
    }
}
