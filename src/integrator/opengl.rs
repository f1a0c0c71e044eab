//! The `opengl` integrator: the OpenGL local lighting model of the lecture,
//! evaluated at the first surface a camera ray hits — no interreflection, no
//! soft shadows, no color bleeding — for side-by-side comparison with the
//! path tracer on the same scene. Per shading point:
//!
//! intensity = emission_m + ambient_global·ambient_m
//!           + Σ_lights att·spot·[ambient_l·ambient_m + max(l·n, 0)·diffuse_l·diffuse_m
//!                                + max(h·n, 0)^shininess·specular_l·specular_m]
//!
//! (lights: see [`crate::light::GlLight`]). Material terms from the scene's
//! BSDFs: ambient_m = `ambient_reflectance`; diffuse_m = ρ/π (so that with
//! physical settings — attenuation (0, 0, 1), no ambient, no specular,
//! shadows on — the image equals the `direct` integrator's); for `phong`,
//! specular_m = ks·(n+2)/(2π) and shininess = n (the lecture's Blinn–Phong
//! half-vector lobe with the Phong exponent: an approximation of the
//! modified Phong BSDF); emission_m = the area emitter's radiance on its
//! front side.
//!
//! | Parameter    | Type        | Default | Meaning                                      |
//! |--------------|-------------|---------|----------------------------------------------|
//! | `ambient`    | rgb / float | 0       | global ambient (plus any `constant` emitter)  |
//! | `two_sided`  | boolean     | false   | GL_LIGHT_MODEL_TWO_SIDE: back faces lit with the flipped normal |
//! | `shadows`    | boolean     | false   | hard shadow rays (OpenGL has none)            |
//! | `shading`    | string      | phong   | `flat` (face normal, constant per triangle), `gouraud` (lighting at the vertices, colors blended with barycentric weights), `phong` (normals interpolated, lighting per pixel) |
//! | `hide_emitters` | boolean  | false   | no emission term                              |
//!
//! Analytic shapes (spheres, disks) have no vertices: `gouraud` shades them
//! per pixel like `phong`, and `flat` uses their geometric normal.
//!
//! The defaults are [`OpenGlIntegrator::default`]'s. Preparing
//! ([`OpenGlIntegrator::prepare`]) gives the renderable [`PreparedOpenGl`]:
//! the settings with the scene's lights and its global ambient
//! (`ambient` + the environment's mean radiance), the state only this model
//! needs.

use glam::Vec3;

use crate::bsdf::Material;
use crate::diagnostic::Result;
use crate::geometry::{ShapeGeometry, SurfaceInteraction};
use crate::light::{Emitter, GlLight};
use crate::math::{gamma, offset_ray_origin, Ray, Rgb, INV_PI, INV_TWO_PI};
use crate::properties::Props;
use crate::sampling::Sampler;
use crate::scene::Scene;

use super::RadianceEstimator;

/// How normals and lighting are interpolated across triangles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shading {
    /// Face normal, lighting at the triangle's centroid.
    Flat,
    /// Lighting at the vertices, colors interpolated.
    Gouraud,
    /// Normals interpolated, lighting per pixel.
    Phong,
}

impl Shading {
    /// The parameter value.
    pub fn name(&self) -> &'static str {
        match self {
            Shading::Flat => "flat",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
        }
    }
}

/// The OpenGL material terms of a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlMaterial {
    /// emission_m.
    pub emission: Rgb,
    /// ambient_m.
    pub ambient: Rgb,
    /// diffuse_m.
    pub diffuse: Rgb,
    /// specular_m.
    pub specular: Rgb,
    /// Shininess exponent.
    pub shininess: f32,
}

impl GlMaterial {
    /// The terms of a scene material (no emission).
    pub fn from_material(material: &Material) -> Self {
        let (specular, shininess) = match material.bsdf.specular_lobe() {
            Some((ks, n)) => (ks * ((n + 2.0) * INV_TWO_PI), n),
            None => (Rgb::ZERO, 0.0),
        };
        Self {
            emission: Rgb::ZERO,
            ambient: material.ambient,
            diffuse: material.bsdf.diffuse_reflectance() * INV_PI,
            specular,
            shininess,
        }
    }
}

/// The OpenGL lighting model at point `p` with unit normal `n`, unit vector
/// to the eye `v`. `visible(light, l, distance)` decides shadowing (return
/// true for OpenGL's unshadowed lights).
pub fn gl_light_model(
    p: Vec3,
    n: Vec3,
    v: Vec3,
    material: &GlMaterial,
    lights: &[GlLight],
    global_ambient: Rgb,
    mut visible: impl FnMut(&GlLight, Vec3, f32) -> bool,
) -> Rgb {
    let mut color = material.emission + global_ambient * material.ambient;
    for light in lights {
        let (l, dist) = light.direction_from(p);
        let factor = light.attenuation_at(dist) * light.spot_at(l);
        if factor == 0.0 {
            continue;
        }
        let mut term = light.ambient * material.ambient;
        let n_dot_l = n.dot(l);
        if n_dot_l > 0.0 && visible(light, l, dist) {
            term += light.diffuse * material.diffuse * n_dot_l;
            if material.specular != Rgb::ZERO {
                let h = (l + v).normalize_or_zero();
                let n_dot_h = n.dot(h).max(0.0);
                let power = if material.shininess == 0.0 { 1.0 } else { n_dot_h.powf(material.shininess) };
                term += light.specular * material.specular * power;
            }
        }
        color += term * factor;
    }
    color
}

/// The `opengl` integrator's settings, as parsed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpenGlIntegrator {
    /// Global ambient radiance.
    pub ambient: Rgb,
    /// Light back faces with the flipped normal.
    pub two_sided: bool,
    /// Trace hard shadow rays.
    pub shadows: bool,
    /// Interpolation mode.
    pub shading: Shading,
    /// Drop the emission term.
    pub hide_emitters: bool,
}

impl Default for OpenGlIntegrator {
    fn default() -> Self {
        Self { ambient: Rgb::ZERO, two_sided: false, shadows: false, shading: Shading::Phong, hide_emitters: false }
    }
}

impl OpenGlIntegrator {
    /// Reads `<integrator type="opengl">`'s parameters (table above).
    pub fn from_props(props: &Props) -> Result<Self> {
        let defaults = Self::default();
        let shading = match props.choice("shading", defaults.shading.name(), &["flat", "gouraud", "phong"])?.as_str() {
            "flat" => Shading::Flat,
            "gouraud" => Shading::Gouraud,
            _ => Shading::Phong,
        };
        Ok(Self {
            ambient: props.emission("ambient", defaults.ambient)?,
            two_sided: props.boolean("two_sided", defaults.two_sided)?,
            shadows: props.boolean("shadows", defaults.shadows)?,
            shading,
            hide_emitters: props.boolean("hide_emitters", defaults.hide_emitters)?,
        })
    }

    /// These settings with the scene's OpenGL lights (the emitters' OpenGL
    /// parameters, read by the loader) and global ambient.
    pub fn prepare(&self, scene: &Scene, lights: &[GlLight]) -> PreparedOpenGl {
        PreparedOpenGl {
            settings: *self,
            lights: lights.to_vec(),
            global_ambient: self.ambient + environment_mean(scene),
        }
    }
}

/// The environment's mean radiance over the sphere (the OpenGL model's
/// global ambient): a `constant` emitter's radiance, an `envmap`'s mean.
fn environment_mean(scene: &Scene) -> Rgb {
    match scene.environment.map(|e| &scene.emitters[e as usize]) {
        Some(Emitter::Constant(l)) => l.radiance,
        Some(Emitter::EnvMap(l)) => l.map.mean() * l.scale,
        _ => Rgb::ZERO,
    }
}

/// The `opengl` integrator prepared for a scene: what renders.
#[derive(Clone, Debug, PartialEq)]
pub struct PreparedOpenGl {
    /// The settings.
    pub settings: OpenGlIntegrator,
    /// The scene's emitters as OpenGL lights.
    lights: Vec<GlLight>,
    /// `ambient` plus the environment's mean radiance.
    global_ambient: Rgb,
}

impl RadianceEstimator for PreparedOpenGl {
    /// The color along `ray` (deterministic: draws no random numbers).
    fn li<S: Sampler>(&self, scene: &Scene, ray: Ray, _sampler: &mut S, rays: &mut u64) -> Rgb {
        *rays += 1;
        let Some(si) = scene.intersect(&ray) else {
            return if self.settings.hide_emitters { Rgb::ZERO } else { scene.environment_radiance(ray.d) };
        };
        self.shade_hit(scene, &si, ray.o, rays)
    }
}

impl PreparedOpenGl {
    /// The scene's emitters as OpenGL lights.
    pub fn lights(&self) -> &[GlLight] {
        &self.lights
    }

    /// The color of the hit `si` seen from `eye`.
    pub fn shade_hit(&self, scene: &Scene, si: &SurfaceInteraction, eye: Vec3, rays: &mut u64) -> Rgb {
        // The local model is deterministic: a mix takes the part u = ½ chooses
        // (a mask is an alpha test at opacity ½, a blend its heavier part).
        let mut material = GlMaterial::from_material(scene.material_at(si, 0.5, &mut None));
        if !self.settings.hide_emitters {
            if let Some((le, _)) = scene.surface_emission(si) {
                material.emission = le;
            }
        }
        let shape = &scene.shapes[si.shape as usize];
        let mesh = match &shape.geometry {
            ShapeGeometry::Mesh(m) => Some(m),
            _ => None,
        };
        // The side the viewer sees decides two-sided flipping, per polygon.
        let flip = self.settings.two_sided && si.n.dot(si.wi) < 0.0;
        let orient = |n: Vec3| if flip { -n } else { n };
        match (self.settings.shading, mesh) {
            (Shading::Flat, Some(mesh)) => {
                let i = si.triangle as usize;
                let [p0, p1, p2] = mesh.vertices(i);
                let c = (p0 + p1 + p2) / 3.0;
                self.shade_point(scene, c, orient(mesh.face_normal(i)), eye, &material, rays)
            }
            (Shading::Flat, None) => self.shade_point(scene, si.p, orient(si.n), eye, &material, rays),
            (Shading::Gouraud, Some(mesh)) => {
                let i = si.triangle as usize;
                let [p0, p1, p2] = mesh.vertices(i);
                let b = [1.0 - si.barycentric.x - si.barycentric.y, si.barycentric.x, si.barycentric.y];
                let [i0, i1, i2] = mesh.triangles[i].map(|v| v as usize);
                let face = mesh.face_normal(i);
                let normal_at = |k: usize| match &mesh.normals {
                    Some(ns) if ns[k] != Vec3::ZERO => ns[k],
                    _ => face,
                };
                let c0 = self.shade_point(scene, p0, orient(normal_at(i0)), eye, &material, rays);
                let c1 = self.shade_point(scene, p1, orient(normal_at(i1)), eye, &material, rays);
                let c2 = self.shade_point(scene, p2, orient(normal_at(i2)), eye, &material, rays);
                c0 * b[0] + c1 * b[1] + c2 * b[2]
            }
            _ => self.shade_point(scene, si.p, orient(si.shading.n), eye, &material, rays),
        }
    }

    /// The lighting model at one point with its normal, shadowed if enabled.
    pub fn shade_point(
        &self,
        scene: &Scene,
        p: Vec3,
        n: Vec3,
        eye: Vec3,
        material: &GlMaterial,
        rays: &mut u64,
    ) -> Rgb {
        let v = (eye - p).normalize_or_zero();
        let p_error = p.abs() * gamma(8);
        gl_light_model(p, n, v, material, &self.lights, self.global_ambient, |light, l, dist| {
            if !self.settings.shadows {
                return true;
            }
            *rays += 1;
            let origin = offset_ray_origin(p, p_error, n, l);
            let mut ray = Ray::new(origin, l);
            if dist.is_finite() {
                let _ = light;
                ray.tmax = (dist - (origin - p).length()) * (1.0 - crate::geometry::SHADOW_EPSILON);
            }
            !scene.occluded(&ray)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{read, scene_with};
    use super::*;

    /// Preparing takes the lights the loader read and adds the constant
    /// emitter's radiance to the global ambient.
    #[test]
    fn prepare_owns_the_lights_and_the_global_ambient() {
        let loaded = scene_with(r#"<integrator type="opengl"><float name="ambient" value="0.5"/></integrator>"#);
        let crate::integrator::Integrator::OpenGl(gl) = &loaded.integrator else { panic!("not opengl") };
        assert_eq!(gl.global_ambient, Rgb::splat(0.75));
        assert_eq!(gl.lights(), &loaded.gl_lights[..]);
        assert!(!gl.lights().is_empty());
        let without = gl.settings.prepare(&loaded.scene, &[]);
        assert!(without.lights().is_empty());
        assert_eq!(without.global_ambient, gl.global_ambient);
    }

    #[test]
    fn parameters_are_read() {
        let gl = read(
            "opengl",
            r#"<string name="shading" value="Gouraud"/><rgb name="ambient" value="0.1, 0.2, 0.3"/><boolean name="two_sided" value="true"/><boolean name="shadows" value="true"/><boolean name="hide_emitters" value="true"/>"#,
            OpenGlIntegrator::from_props,
        )
        .unwrap();
        assert_eq!(
            gl,
            OpenGlIntegrator {
                ambient: Rgb::new(0.1, 0.2, 0.3),
                two_sided: true,
                shadows: true,
                shading: Shading::Gouraud,
                hide_emitters: true
            }
        );
        let e = read("opengl", r#"<string name="shading" value="toon"/>"#, OpenGlIntegrator::from_props).unwrap_err();
        assert!(e.to_string().contains("must be one of flat, gouraud, phong, got 'toon'"), "{e}");
    }
}
