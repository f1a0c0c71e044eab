//! Scene assembly: Mitsuba plugins → penumbra's scene, with Mitsuba's
//! parameter names, defaults and conventions. Unsupported plugins and unknown
//! parameters are errors naming the file, line and what is supported.
//!
//! All world-space data is moved into *render space*, the world translated so
//! the camera sits at the origin (computed in f64), so a scene far from the
//! origin keeps the precision of one at the origin.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{DMat4, DVec3, Mat3, Vec3};

use crate::accel::Accel;
use crate::bsdf::{Bsdf, Diffuse, Material, MaterialTextures, Phong};
use crate::diagnostic::{Diagnostic, Result};
use crate::film::HdrFilm;
use crate::geometry::{Disk, Shape, ShapeGeometry, Sphere, TriangleMesh};
use crate::integrator::{estimate_ambient, DirectIntegrator, Integrator, OpenGlIntegrator, PathIntegrator, Shading};
use crate::light::{AreaLight, ConstantLight, DirectionalLight, Emitter, EnvMapLight, GlLight, PointLight, SpotLight};
use crate::math::{round_to_f16, Rgb};
use crate::sampling::{SamplerKind, SamplerSettings};
use crate::scene::{PerspectiveCamera, PerspectiveSensor, Scene};
use crate::texture::{Bitmap, Checkerboard, FilterType, Texture, UvTransform, WrapMode};

use super::image_io::{self, SampleFormat};
use super::props::{describe, Props};
use super::xml::{self, SceneObject};

/// A scene ready to render, with the settings its file gave.
pub struct LoadedScene {
    /// The scene.
    pub scene: Scene,
    /// The integrator.
    pub integrator: Integrator,
    /// Samples per pixel (`sample_count`).
    pub spp: u32,
    /// Sampler seed.
    pub seed: u64,
    /// Sampler type.
    pub sampler: SamplerKind,
    /// Warnings collected while loading.
    pub warnings: Vec<Diagnostic>,
    /// The scene file.
    pub source: PathBuf,
    /// Time spent parsing and loading meshes.
    pub load_time: Duration,
    /// Time spent building the BVHs.
    pub bvh_time: Duration,
    /// Time spent in [`Integrator::prepare`] (the radiosity solve).
    pub preprocess_time: Duration,
    /// World position of the render-space origin: world = render + this.
    pub world_offset: DVec3,
}

/// Loads a Mitsuba 3 XML scene; `overrides` are `-D name=value` definitions.
pub fn load_file(path: &Path, overrides: &[(String, String)]) -> Result<LoadedScene> {
    let start = Instant::now();
    let tree = xml::parse_file(path, overrides)?;
    build(tree, path, start, true)
}

/// Like [`load_file`], but leaves the integrator unprepared (call
/// [`Integrator::prepare`] before rendering), for callers that change its
/// settings first.
pub fn load_file_unprepared(path: &Path, overrides: &[(String, String)]) -> Result<LoadedScene> {
    let start = Instant::now();
    let tree = xml::parse_file(path, overrides)?;
    build(tree, path, start, false)
}

/// Loads a scene from a string; relative paths resolve against
/// `virtual_path`'s directory.
pub fn load_str(text: &str, virtual_path: &Path, overrides: &[(String, String)]) -> Result<LoadedScene> {
    let start = Instant::now();
    let tree = xml::parse_str(text, virtual_path, overrides)?;
    build(tree, virtual_path, start, true)
}

const ROOT_OBJECTS: &[&str] = &["integrator", "sensor", "shape", "emitter", "bsdf", "texture"];
const SHAPES: &str = "obj, ply, rectangle, cube, sphere, disk";
const BSDFS: &str = "diffuse, phong, twosided";
const EMITTERS: &str = "area (nested in a shape), point, spot, directional, constant, envmap";
const TEXTURES: &str = "bitmap, checkerboard";
const INTEGRATORS: &str = "path, direct, opengl, radiosity";

/// The path integrator's `ambient` setting.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Ambient {
    Value(Rgb),
    Auto,
}

struct Builder {
    warnings: Vec<Diagnostic>,
    ambient: Ambient,
    /// World position of the render-space origin (the camera).
    offset: DVec3,
    materials: Vec<Material>,
    /// Parallel to `materials`.
    material_textures: Vec<Option<MaterialTextures>>,
    material_cache: HashMap<*const SceneObject, u32>,
    textures: Vec<Texture>,
    texture_cache: HashMap<*const SceneObject, u32>,
    default_material: Option<u32>,
    shapes: Vec<Shape>,
    emitters: Vec<Emitter>,
    environment: Option<u32>,
    gl_lights: Vec<GlLight>,
}

fn build(tree: xml::SceneTree, path: &Path, start: Instant, prepare: bool) -> Result<LoadedScene> {
    let root = tree.root.clone();
    let mut builder = Builder {
        warnings: tree.warnings,
        ambient: Ambient::Value(Rgb::ZERO),
        offset: DVec3::ZERO,
        materials: Vec::new(),
        material_textures: Vec::new(),
        material_cache: HashMap::new(),
        textures: Vec::new(),
        texture_cache: HashMap::new(),
        default_material: None,
        shapes: Vec::new(),
        emitters: Vec::new(),
        environment: None,
        gl_lights: Vec::new(),
    };
    for child in &root.children {
        if !ROOT_OBJECTS.contains(&child.object.tag.as_str()) {
            return Err(Diagnostic::at(
                child.location.clone(),
                format!(
                    "unsupported object {} in <scene>; supported: {}",
                    describe(&child.object),
                    ROOT_OBJECTS.iter().map(|t| format!("<{t}>")).collect::<Vec<_>>().join(", ")
                ),
            ));
        }
    }
    let root_props = Props::new(&root);

    let sensors = root_props.children("sensor");
    if sensors.len() > 1 {
        builder
            .warnings
            .push(Diagnostic::at(sensors[1].location.clone(), "more than one <sensor>: rendering with the first one"));
    }
    let mut sampler = (SamplerKind::Independent, 4u32, 0u64);
    let sensor = match sensors.first() {
        Some(s) => {
            let (settings, sampler_settings) = builder.sensor(s)?;
            sampler = sampler_settings;
            builder.offset = settings.to_world.w_axis.truncate();
            Some(settings)
        }
        None => None,
    };

    let integrators = root_props.children("integrator");
    if integrators.len() > 1 {
        return Err(Diagnostic::at(integrators[1].location.clone(), "more than one <integrator>"));
    }
    let mut integrator = match integrators.first() {
        Some(i) => builder.integrator(i)?,
        None => Integrator::Path(PathIntegrator::default()),
    };

    for texture in root_props.children("texture") {
        builder.texture(texture)?;
    }
    for bsdf in root_props.children("bsdf") {
        builder.material(bsdf)?;
    }
    for shape in root_props.children("shape") {
        builder.shape(shape)?;
    }
    for emitter in root_props.children("emitter") {
        builder.emitter(emitter)?;
    }
    root_props.finish()?;

    let bounds = scene_bounds(&builder.shapes);
    let camera = match sensor {
        Some(s) => builder.camera(&s),
        None => {
            builder.warnings.push(Diagnostic::at(
                root.location.clone(),
                "no <sensor>: using a 45° perspective camera that sees the whole scene (Mitsuba's default)",
            ));
            default_camera(bounds)
        }
    };
    if builder.emitters.is_empty() {
        builder
            .warnings
            .push(Diagnostic::at(root.location.clone(), "the scene has no emitters: the image will be black"));
    }
    let accel = Accel::build(&builder.shapes);
    let bvh_time = accel.stats.build_time;
    // Only scenes with a textured material pay for uvs and lookups.
    let material_textures =
        if builder.material_textures.iter().any(|t| t.is_some()) { builder.material_textures } else { Vec::new() };
    let scene = Scene {
        shapes: builder.shapes,
        materials: builder.materials,
        material_textures,
        textures: builder.textures,
        emitters: builder.emitters,
        environment: builder.environment,
        accel,
        camera,
        bounds,
        gl_lights: builder.gl_lights,
    };
    if let (Ambient::Auto, Integrator::Path(path)) = (builder.ambient, &mut integrator) {
        path.ambient = estimate_ambient(&scene, sampler.2);
    }
    let preprocess_start = Instant::now();
    if prepare {
        let location = integrators.first().map_or_else(|| root.location.clone(), |i| i.location.clone());
        for w in integrator.prepare(&scene)? {
            builder.warnings.push(Diagnostic::at(location.clone(), w));
        }
    }
    let preprocess_time = preprocess_start.elapsed();
    let load_time = start.elapsed() - bvh_time - preprocess_time;
    Ok(LoadedScene {
        scene,
        integrator,
        spp: sampler.1,
        seed: sampler.2,
        sampler: sampler.0,
        warnings: builder.warnings,
        source: path.to_path_buf(),
        load_time,
        bvh_time,
        preprocess_time,
        world_offset: builder.offset,
    })
}

fn scene_bounds(shapes: &[Shape]) -> (Vec3, Vec3) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for shape in shapes {
        match &shape.geometry {
            ShapeGeometry::Mesh(m) => {
                for p in &m.positions {
                    if p.is_finite() {
                        lo = lo.min(*p);
                        hi = hi.max(*p);
                    }
                }
            }
            ShapeGeometry::Sphere(s) => {
                lo = lo.min(s.center - Vec3::splat(s.radius));
                hi = hi.max(s.center + Vec3::splat(s.radius));
            }
            ShapeGeometry::Disk(d) => {
                let (a, b) = d.bounds();
                lo = lo.min(a);
                hi = hi.max(b);
            }
        }
    }
    if lo.x > hi.x {
        (Vec3::ZERO, Vec3::ZERO)
    } else {
        (lo, hi)
    }
}

/// Mitsuba's camera for scenes without a sensor: 45° fov, looking along +z at
/// the bounding box from in front of its min-z face.
fn default_camera((lo, hi): (Vec3, Vec3)) -> PerspectiveCamera {
    let center = (lo + hi) * 0.5;
    let extent = (hi - lo).max_element().max(1e-3);
    let distance = extent / (2.0 * (22.5f32).to_radians().tan());
    PerspectiveCamera {
        width: 768,
        height: 576,
        origin: Vec3::new(center.x, center.y, lo.z - distance),
        frame: Mat3::IDENTITY,
        tan_half_fov_x: (22.5f32).to_radians().tan(),
        near_clip: distance / 100.0,
        far_clip: extent * 5.0 + distance,
    }
}

impl Builder {
    fn warn(&mut self, props: &Props, message: impl AsRef<str>) {
        self.warnings.push(props.error(message));
    }

    /// World → render space.
    fn to_render(&self, m: DMat4) -> DMat4 {
        DMat4::from_translation(-self.offset) * m
    }

    /// The `<sensor>` (only `perspective`) with its film and sampler.
    fn sensor(&mut self, obj: &SceneObject) -> Result<(PerspectiveSensor, (SamplerKind, u32, u64))> {
        let props = Props::new(obj);
        if obj.plugin_type != "perspective" {
            return Err(props.error("unsupported sensor type; supported: perspective"));
        }
        let settings = PerspectiveSensor::from_props(&props, || {
            let film = match props.child("film")? {
                Some(f) => self.film(f)?,
                None => HdrFilm::default(),
            };
            Ok((film.width, film.height))
        })?;
        let sampler = match props.child("sampler")? {
            Some(s) => self.sampler(s)?,
            None => SamplerSettings::default(),
        };
        props.finish()?;
        Ok((settings, (sampler.kind, sampler.sample_count, sampler.seed)))
    }

    fn camera(&self, s: &PerspectiveSensor) -> PerspectiveCamera {
        s.camera(self.offset)
    }

    /// The `<film>` (only `hdrfilm`).
    fn film(&mut self, obj: &SceneObject) -> Result<HdrFilm> {
        let props = Props::new(obj);
        if obj.plugin_type != "hdrfilm" {
            return Err(props.error("unsupported film type; supported: hdrfilm"));
        }
        let film = HdrFilm::from_props(&props, &mut self.warnings)?;
        props.finish()?;
        Ok(film)
    }

    /// The `<sampler>`.
    fn sampler(&mut self, obj: &SceneObject) -> Result<SamplerSettings> {
        let props = Props::new(obj);
        let sampler = SamplerSettings::from_props(&props, &obj.plugin_type, &mut self.warnings)?;
        props.finish()?;
        Ok(sampler)
    }

    fn integrator(&mut self, obj: &SceneObject) -> Result<Integrator> {
        let props = Props::new(obj);
        let integrator = match obj.plugin_type.as_str() {
            "path" => {
                let max_depth = props.integer_in("max_depth", -1, -1, u32::MAX as i64 - 1)?;
                let rr_depth = props.integer_in("rr_depth", 5, 1, u32::MAX as i64)? as u32;
                let hide_emitters = props.boolean("hide_emitters", false)?;
                let ambient = if props.is_string("ambient") {
                    props.choice("ambient", "auto", &["auto"])?;
                    Ambient::Auto
                } else {
                    Ambient::Value(props.color_nonnegative("ambient", Rgb::ZERO)?)
                };
                self.ambient = ambient;
                Integrator::Path(PathIntegrator {
                    max_depth: if max_depth < 0 { u32::MAX } else { max_depth as u32 },
                    rr_depth,
                    hide_emitters,
                    ambient: match ambient {
                        Ambient::Value(v) => v,
                        Ambient::Auto => Rgb::ZERO,
                    },
                })
            }
            "direct" => {
                let shading = props.integer_in("shading_samples", 1, 0, 1 << 16)? as u32;
                let emitter_samples = props.integer_in("emitter_samples", shading as i64, 0, 1 << 16)? as u32;
                let bsdf_samples = props.integer_in("bsdf_samples", shading as i64, 0, 1 << 16)? as u32;
                let hide_emitters = props.boolean("hide_emitters", false)?;
                Integrator::Direct(DirectIntegrator { emitter_samples, bsdf_samples, hide_emitters })
            }
            "opengl" => {
                let shading = match props.choice("shading", "phong", &["flat", "gouraud", "phong"])?.as_str() {
                    "flat" => Shading::Flat,
                    "gouraud" => Shading::Gouraud,
                    _ => Shading::Phong,
                };
                Integrator::OpenGl(OpenGlIntegrator {
                    ambient: props.color_nonnegative("ambient", Rgb::ZERO)?,
                    two_sided: props.boolean("two_sided", false)?,
                    shadows: props.boolean("shadows", false)?,
                    shading,
                    hide_emitters: props.boolean("hide_emitters", false)?,
                })
            }
            "radiosity" => Integrator::Radiosity(super::radiosity::radiosity_integrator(&props)?),
            _ => return Err(props.error(format!("unsupported integrator; supported: {INTEGRATORS}"))),
        };
        props.finish()?;
        Ok(integrator)
    }

    /// The material index of a `<bsdf>` (built once per object).
    fn material(&mut self, obj: &Arc<SceneObject>) -> Result<u32> {
        let key = Arc::as_ptr(obj);
        if let Some(&index) = self.material_cache.get(&key) {
            return Ok(index);
        }
        let material = if obj.plugin_type == "twosided" {
            let props = Props::new(obj);
            let nested = props.children("bsdf");
            if nested.len() != 1 {
                return Err(props.error(format!(
                    "expected exactly one nested <bsdf>, got {} (different front and back BSDFs are not supported)",
                    nested.len()
                )));
            }
            if nested[0].plugin_type == "twosided" {
                return Err(Diagnostic::at(
                    nested[0].location.clone(),
                    "<bsdf type=\"twosided\"> cannot be nested in another twosided",
                ));
            }
            let (bsdf, ambient, textures) = self.bsdf_model(nested[0])?;
            props.finish()?;
            (Material { bsdf, two_sided: true, ambient }, textures)
        } else {
            let (bsdf, ambient, textures) = self.bsdf_model(obj)?;
            (Material { bsdf, two_sided: false, ambient }, textures)
        };
        let (material, textures) = material;
        let index = self.materials.len() as u32;
        self.materials.push(material);
        self.material_textures.push((textures != MaterialTextures::default()).then_some(textures));
        self.material_cache.insert(key, index);
        Ok(index)
    }

    /// A BSDF, its ambient reflectance (`ambient_reflectance`, default the
    /// diffuse reflectance: an extension for the OpenGL model) and which of
    /// them are textured. A textured reflectance's constant stand-in in the
    /// returned BSDF is the texture's mean.
    fn bsdf_model(&mut self, obj: &SceneObject) -> Result<(Bsdf, Rgb, MaterialTextures)> {
        let props = Props::new(obj);
        let mut textures = MaterialTextures::default();
        let bsdf = match obj.plugin_type.as_str() {
            "diffuse" => {
                let rho = self.reflectance(&props, "reflectance", Rgb::splat(0.5))?;
                textures.diffuse = rho.texture();
                Bsdf::Diffuse(Diffuse { reflectance: rho.value(&self.textures) })
            }
            "phong" => {
                let kd_param = self.reflectance(&props, "diffuse_reflectance", Rgb::splat(0.5))?;
                let ks_param = self.reflectance(&props, "specular_reflectance", Rgb::splat(0.2))?;
                textures.diffuse = kd_param.texture();
                textures.specular = ks_param.texture();
                let mut kd = kd_param.value(&self.textures);
                let mut ks = ks_param.value(&self.textures);
                let exponent = props.float("exponent", 30.0)?;
                if !(exponent >= 0.0) || exponent as f32 == f32::INFINITY {
                    return Err(props.error(format!("'exponent' must be finite and ≥ 0, got {exponent}")));
                }
                if textures.diffuse.is_some() || textures.specular.is_some() {
                    let bound = kd_param.max(&self.textures) + ks_param.max(&self.textures);
                    if bound.max_element() > 1.0 {
                        self.warn(
                            &props,
                            format!(
                                "diffuse + specular reflectance can exceed 1 (up to {bound}): both are scaled per hit where they do"
                            ),
                        );
                    }
                } else {
                    let sum = kd + ks;
                    if sum.max_element() > 1.0 {
                        let scale = Rgb::ONE / sum.max(Rgb::ONE);
                        kd *= scale;
                        ks *= scale;
                        self.warn(
                            &props,
                            format!(
                                "diffuse + specular reflectance exceeds 1 ({sum}): both scaled to kd = {kd}, ks = {ks}"
                            ),
                        );
                    }
                }
                Bsdf::Phong(Phong::new(kd, ks, exponent as f32))
            }
            _ => return Err(props.error(format!("unsupported BSDF type; supported: {BSDFS}"))),
        };
        let ambient = if props.has("ambient_reflectance") || props.named_child("ambient_reflectance").is_some() {
            let a = self.reflectance(&props, "ambient_reflectance", Rgb::ZERO)?;
            textures.ambient = a.texture();
            a.value(&self.textures)
        } else {
            textures.ambient = textures.diffuse;
            bsdf.diffuse_reflectance()
        };
        props.finish()?;
        Ok((bsdf, ambient, textures))
    }

    /// A reflectance parameter: an `<rgb>`/`<float>` in [0, 1], or a texture
    /// nested or referenced in the slot `name`.
    fn reflectance(&mut self, props: &Props, name: &'static str, default: Rgb) -> Result<Reflectance> {
        let Some(child) = props.named_child(name) else {
            return Ok(Reflectance::Constant(props.reflectance(name, default)?));
        };
        if child.object.tag != "texture" {
            return Err(Diagnostic::at(
                child.location.clone(),
                format!(
                    "{}: '{name}' must be an <rgb>, a <float> or a <texture>, got {}",
                    props.describe(),
                    describe(&child.object)
                ),
            ));
        }
        let index = self.texture(&child.object)?;
        let texture = &self.textures[index as usize];
        let (lo, hi) = (texture.min_value(), texture.max_value());
        if lo.min_element() < 0.0 || hi.max_element() > 1.0 {
            self.warnings.push(Diagnostic::at(
                child.location.clone(),
                format!(
                    "{}: the texture for '{name}' has values outside [0, 1] (from {lo} to {hi}); they are used as they are",
                    props.describe()
                ),
            ));
        }
        Ok(Reflectance::Texture(index))
    }

    /// The index of a `<texture>` (built once per object).
    fn texture(&mut self, obj: &Arc<SceneObject>) -> Result<u32> {
        let key = Arc::as_ptr(obj);
        if let Some(&index) = self.texture_cache.get(&key) {
            return Ok(index);
        }
        let props = Props::new(obj);
        let to_uv = uv_transform(&props)?;
        let texture = match obj.plugin_type.as_str() {
            "bitmap" => {
                let filter = match props.choice("filter_type", "bilinear", &["bilinear", "nearest"])?.as_str() {
                    "nearest" => FilterType::Nearest,
                    _ => FilterType::Bilinear,
                };
                let wrap = match props.choice("wrap_mode", "repeat", &["repeat", "mirror", "clamp"])?.as_str() {
                    "mirror" => WrapMode::Mirror,
                    "clamp" => WrapMode::Clamp,
                    _ => WrapMode::Repeat,
                };
                let raw = props.boolean("raw", false)?;
                let format = props.choice("format", "auto", &["auto", "variant", "fp16"])?;
                props.boolean("accel", true)?; // CUDA texture units: nothing to do on a CPU
                let (path, filename) = self.image_file(obj, &props)?;
                let image = image_io::read_image(&path, !raw)
                    .map_err(|e| props.error(format!("texture file '{filename}' ({}): {e}", path.display())))?;
                // Mitsuba's storage: half precision for 16-bit files with
                // format "auto" (measured: 8-bit files keep f32) or "fp16".
                let half = format == "fp16" || (format == "auto" && image.format == SampleFormat::U16);
                let mut texels: Vec<Rgb> = image
                    .pixels
                    .iter()
                    .map(|p| {
                        if half {
                            Rgb::new(round_to_f16(p[0]), round_to_f16(p[1]), round_to_f16(p[2]))
                        } else {
                            Rgb::new(p[0] as f32, p[1] as f32, p[2] as f32)
                        }
                    })
                    .collect();
                let (mut width, mut height) = (image.width, image.height);
                if width < 2 || height < 2 {
                    // Mitsuba up-samples to 2 texels with a tent filter, which
                    // for a single row or column is a copy of it.
                    self.warn(
                        &props,
                        format!("the image is {width}×{height}: up-sampled to at least 2×2 (as Mitsuba does)"),
                    );
                    let (w2, h2) = (width.max(2), height.max(2));
                    texels = (0..w2 * h2)
                        .map(|k| texels[(k / w2).min(height - 1) * width + (k % w2).min(width - 1)])
                        .collect();
                    (width, height) = (w2, h2);
                }
                let mut bitmap = Bitmap::new(width as u32, height as u32, texels, filter, wrap);
                bitmap.to_uv = to_uv;
                Texture::Bitmap(bitmap)
            }
            "checkerboard" => {
                let color0 = props.color_opt("color0")?.unwrap_or(Rgb::splat(0.4));
                let color1 = props.color_opt("color1")?.unwrap_or(Rgb::splat(0.2));
                Texture::Checkerboard(Checkerboard { color0, color1, to_uv })
            }
            _ => return Err(props.error(format!("unsupported texture type; supported: {TEXTURES}"))),
        };
        props.finish()?;
        let index = self.textures.len() as u32;
        self.textures.push(texture);
        self.texture_cache.insert(key, index);
        Ok(index)
    }

    /// The required `filename` of an image, resolved along the search paths.
    fn image_file(&self, obj: &SceneObject, props: &Props) -> Result<(PathBuf, String)> {
        let filename = props
            .string_opt("filename")?
            .ok_or_else(|| props.error("missing required parameter 'filename' (<string>)"))?;
        let path = obj.resolve_file(&filename).ok_or_else(|| {
            props.error(format!(
                "image file '{filename}' not found (searched: {})",
                obj.search_paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
            ))
        })?;
        Ok((path, filename))
    }

    fn default_material(&mut self) -> u32 {
        *self.default_material.get_or_insert_with(|| {
            self.materials.push(Material::new(Bsdf::Diffuse(Diffuse { reflectance: Rgb::splat(0.5) }), false));
            self.materials.len() as u32 - 1
        })
    }

    fn shape(&mut self, obj: &Arc<SceneObject>) -> Result<()> {
        let props = Props::new(obj);
        let to_world = self.to_render(props.transform("to_world")?);
        let flip_normals = props.boolean("flip_normals", false)?;
        let warnings = &mut self.warnings;
        let geometry = match obj.plugin_type.as_str() {
            "obj" | "ply" | "rectangle" | "cube" => {
                TriangleMesh::from_props(&props, obj, to_world, flip_normals, warnings)?.map(ShapeGeometry::Mesh)
            }
            "sphere" => Some(ShapeGeometry::Sphere(Sphere::from_props(&props, to_world, flip_normals)?)),
            "disk" => Some(ShapeGeometry::Disk(Disk::from_props(&props, to_world, flip_normals)?)),
            _ => return Err(props.error(format!("unsupported shape type; supported: {SHAPES}"))),
        };
        let Some(geometry) = geometry else { return props.finish() };

        let material = match props.child("bsdf")? {
            Some(b) => self.material(b)?,
            None => self.default_material(),
        };
        let shape_index = self.shapes.len() as u32;
        let mut area_gl = None;
        let emitter = match props.child("emitter")? {
            Some(e) => {
                let ep = Props::new(e);
                if e.plugin_type != "area" {
                    return Err(ep.error("only 'area' emitters can be attached to a shape"));
                }
                let (light, gl) = AreaLight::from_props(&ep, shape_index)?;
                ep.finish()?;
                self.emitters.push(Emitter::Area(light));
                area_gl = Some((light, gl));
                Some(self.emitters.len() as u32 - 1)
            }
            None => None,
        };
        props.finish()?;
        let mut shape = Shape { geometry, material, emitter };
        if emitter.is_some() {
            if let ShapeGeometry::Mesh(mesh) = &mut shape.geometry {
                mesh.prepare_sampling();
            }
        }
        if let Some((light, gl)) = area_gl {
            self.gl_lights.push(light.far_field(&shape, &gl));
        }
        self.shapes.push(shape);
        Ok(())
    }

    /// A top-level `<emitter>`: the table of emitter plugins.
    fn emitter(&mut self, obj: &SceneObject) -> Result<()> {
        let props = Props::new(obj);
        let (emitter, gl_light) = match obj.plugin_type.as_str() {
            "point" => with_gl(Emitter::Point, PointLight::from_props(&props, self.offset)?),
            "spot" => with_gl(Emitter::Spot, SpotLight::from_props(&props, self.offset)?),
            "directional" => with_gl(Emitter::Directional, DirectionalLight::from_props(&props)?),
            "constant" => (Emitter::Constant(ConstantLight::from_props(&props)?), None),
            "envmap" => (Emitter::EnvMap(EnvMapLight::from_props(&props, |p| self.image_file(obj, p))?), None),
            "area" => return Err(props.error("an 'area' emitter must be nested inside a <shape>")),
            _ => return Err(props.error(format!("unsupported emitter type; supported: {EMITTERS}"))),
        };
        self.gl_lights.extend(gl_light);
        props.finish()?;
        if emitter.is_environment() {
            if self.environment.is_some() {
                return Err(props_error(obj, "only one environment emitter (constant, envmap) is allowed"));
            }
            self.environment = Some(self.emitters.len() as u32);
        }
        self.emitters.push(emitter);
        Ok(())
    }
}

/// A reflectance parameter as given.
#[derive(Clone, Copy, Debug)]
enum Reflectance {
    Constant(Rgb),
    Texture(u32),
}

impl Reflectance {
    fn texture(self) -> Option<u32> {
        match self {
            Reflectance::Constant(_) => None,
            Reflectance::Texture(t) => Some(t),
        }
    }

    /// The constant, or the texture's mean as its stand-in.
    fn value(self, textures: &[Texture]) -> Rgb {
        match self {
            Reflectance::Constant(c) => c,
            Reflectance::Texture(t) => textures[t as usize].mean(),
        }
    }

    /// The largest value per channel.
    fn max(self, textures: &[Texture]) -> Rgb {
        match self {
            Reflectance::Constant(c) => c,
            Reflectance::Texture(t) => textures[t as usize].max_value(),
        }
    }
}

/// A texture's `to_uv`: rows and columns 0, 1 and 3 of the 4×4 transform,
/// as Mitsuba takes a 3×3 uv matrix from an XML `<transform>`.
fn uv_transform(props: &Props) -> Result<UvTransform> {
    Ok(match props.transform_opt("to_uv")? {
        None => UvTransform::IDENTITY,
        Some(m) => {
            let e = |r: usize, c: usize| m.col(c)[r] as f32;
            UvTransform { rows: [[e(0, 0), e(0, 1), e(0, 3)], [e(1, 0), e(1, 1), e(1, 3)]] }
        }
    })
}

fn props_error(obj: &SceneObject, message: &str) -> Diagnostic {
    Diagnostic::at(obj.location.clone(), format!("{}: {message}", describe(obj)))
}

/// An emitter and its OpenGL stand-in, as the builder stores them.
fn with_gl<T>(variant: fn(T) -> Emitter, (light, gl): (T, GlLight)) -> (Emitter, Option<GlLight>) {
    (variant(light), Some(gl))
}
