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

use glam::{DAffine3, DMat3, DMat4, DVec3, Mat3, Vec3};

use crate::accel::Accel;
use crate::bsdf::{check_twosided_nesting, Bsdf, Diffuse, Material, MaterialTextures, Phong};
use crate::diagnostic::{Diagnostic, Location, Result};
use crate::geometry::{Disk, Shape, ShapeGeometry, Sphere, TriangleMesh};
use crate::integrator::{
    estimate_ambient, DirectIntegrator, Integrator, IntegratorSettings, OpenGlIntegrator, PathIntegrator,
    RadiosityIntegrator,
};
use crate::light::{
    AreaLight, ConstantLight, DirectionalLight, Emitter, EnvMap, EnvMapLight, GlLight, GlPosition, GlSpot, PointLight,
    SpotLight,
};
use crate::math::Rgb;
use crate::params::{PluginParams, TextureSlot};
use crate::sampling::SamplerKind;
use crate::scene::{horizontal_fov, FovAxis, PerspectiveCamera, Scene};
use crate::texture::{Bitmap, Checkerboard, Texture, UvTransform};

use super::image_io;
use super::mesh_io::{self, MeshData};
use super::props::{describe, Props};
use super::xml::{self, SceneObject};

/// A scene ready to render, with the settings its file gave; with
/// `I` = [`IntegratorSettings`] ([`load_file_unprepared`]), its integrator
/// still has to be prepared ([`IntegratorSettings::prepare`]).
pub struct LoadedScene<I = Integrator> {
    /// The scene.
    pub scene: Scene,
    /// The integrator.
    pub integrator: I,
    /// The emitters as OpenGL lights (their OpenGL parameters), for
    /// preparing the `opengl` integrator.
    pub gl_lights: Vec<GlLight>,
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
    /// Time spent in [`IntegratorSettings::prepare`] (the radiosity solve).
    pub preprocess_time: Duration,
    /// World position of the render-space origin: world = render + this.
    pub world_offset: DVec3,
}

/// Loads a Mitsuba 3 XML scene; `overrides` are `-D name=value` definitions.
pub fn load_file(path: &Path, overrides: &[(String, String)]) -> Result<LoadedScene> {
    let start = Instant::now();
    let tree = xml::parse_file(path, overrides)?;
    prepare(build(tree, path, start)?)
}

/// Like [`load_file`], but leaves the integrator unprepared (call
/// [`IntegratorSettings::prepare`] before rendering), for callers that
/// change its settings first.
pub fn load_file_unprepared(path: &Path, overrides: &[(String, String)]) -> Result<LoadedScene<IntegratorSettings>> {
    let start = Instant::now();
    let tree = xml::parse_file(path, overrides)?;
    Ok(build(tree, path, start)?.0)
}

/// Loads a scene from a string; relative paths resolve against
/// `virtual_path`'s directory.
pub fn load_str(text: &str, virtual_path: &Path, overrides: &[(String, String)]) -> Result<LoadedScene> {
    let start = Instant::now();
    let tree = xml::parse_str(text, virtual_path, overrides)?;
    prepare(build(tree, virtual_path, start)?)
}

/// Prepares a built scene's integrator; its warnings point at `location`
/// (the `<integrator>`, or the `<scene>` without one).
fn prepare((loaded, location): (LoadedScene<IntegratorSettings>, Location)) -> Result<LoadedScene> {
    let start = Instant::now();
    let (integrator, warnings) = loaded.integrator.prepare(&loaded.scene, &loaded.gl_lights)?;
    let mut all_warnings = loaded.warnings;
    all_warnings.extend(warnings.into_iter().map(|w| Diagnostic::at(location.clone(), w)));
    Ok(LoadedScene {
        scene: loaded.scene,
        integrator,
        gl_lights: loaded.gl_lights,
        spp: loaded.spp,
        seed: loaded.seed,
        sampler: loaded.sampler,
        warnings: all_warnings,
        source: loaded.source,
        load_time: loaded.load_time,
        bvh_time: loaded.bvh_time,
        preprocess_time: start.elapsed(),
        world_offset: loaded.world_offset,
    })
}

/// Largest film accepted (pixels).
const MAX_FILM_PIXELS: u64 = 1 << 28;
/// Bytes of exact sample statistics per pixel (see `film::exact`).
const STATISTICS_BYTES_PER_PIXEL: u64 = std::mem::size_of::<crate::film::PixelStats>() as u64;
/// Bytes of memory per pixel while rendering (statistics, image, tile copies).
const FILM_BYTES_PER_PIXEL: u64 = 2 * STATISTICS_BYTES_PER_PIXEL + 12;
/// Memory while loading and rendering a mesh, per byte of its file (a binary
/// PLY spends ~25 bytes per triangle on disk and ~200 in memory: positions,
/// normals, indices, BVH nodes and the BVH-ordered copy).
const MESH_BYTES_PER_FILE_BYTE: u64 = 8;

/// Memory the system can give us (Linux's MemAvailable), if known.
fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuses up front what would not fit in memory, instead of aborting later.
fn check_memory(props: &Props, what: &str, bytes: u64) -> Result<()> {
    match available_memory() {
        Some(available) if bytes > available => Err(props.error(format!(
            "{what} needs about {:.1} GiB of memory, but only {:.1} GiB are available",
            bytes as f64 / (1u64 << 30) as f64,
            available as f64 / (1u64 << 30) as f64
        ))),
        _ => Ok(()),
    }
}

const ROOT_OBJECTS: &[&str] = &["integrator", "sensor", "shape", "emitter", "bsdf", "texture"];
const SHAPES: &str = "obj, ply, rectangle, cube, sphere, disk";
const BSDFS: &str = "diffuse, phong, twosided";
const EMITTERS: &str = "area (nested in a shape), point, spot, directional, constant, envmap";
const TEXTURES: &str = "bitmap, checkerboard";
/// Integrator plugins: name → `from_props`.
type IntegratorConstructor = fn(&Props) -> Result<IntegratorSettings>;
const INTEGRATORS: &[(&str, IntegratorConstructor)] = &[
    ("path", |p| PathIntegrator::from_props(p).map(IntegratorSettings::Path)),
    ("direct", |p| DirectIntegrator::from_props(p).map(IntegratorSettings::Direct)),
    ("opengl", |p| OpenGlIntegrator::from_props(p).map(IntegratorSettings::OpenGl)),
    ("radiosity", |p| RadiosityIntegrator::from_props(p).map(IntegratorSettings::Radiosity)),
];

struct SensorSettings {
    to_world: DMat4,
    tan_half_fov_x: f64,
    near_clip: f64,
    far_clip: f64,
    width: u32,
    height: u32,
}

struct Builder {
    warnings: Vec<Diagnostic>,
    /// World position of the render-space origin (the camera).
    offset: DVec3,
    materials: Vec<Material>,
    /// Parallel to `materials`.
    material_textures: Vec<Option<MaterialTextures>>,
    material_cache: HashMap<*const SceneObject, u32>,
    textures: Vec<Texture>,
    texture_cache: HashMap<*const SceneObject, u32>,
    /// The shared default BSDFs: [of a plain shape, of an emitting shape].
    default_material: [Option<u32>; 2],
    shapes: Vec<Shape>,
    emitters: Vec<Emitter>,
    environment: Option<u32>,
    gl_lights: Vec<GlLight>,
}

/// The scene with its integrator as parsed, and where the integrator is
/// declared (for its preparation's warnings).
fn build(tree: xml::SceneTree, path: &Path, start: Instant) -> Result<(LoadedScene<IntegratorSettings>, Location)> {
    let root = tree.root.clone();
    let mut builder = Builder {
        warnings: tree.warnings,
        offset: DVec3::ZERO,
        materials: Vec::new(),
        material_textures: Vec::new(),
        material_cache: HashMap::new(),
        textures: Vec::new(),
        texture_cache: HashMap::new(),
        default_material: [None; 2],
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
        None => IntegratorSettings::Path(PathIntegrator::default()),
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
    };
    if let IntegratorSettings::Path(path) = &mut integrator {
        if path.ambient_auto {
            path.ambient = estimate_ambient(&scene, sampler.2);
        }
    }
    let location = integrators.first().map_or_else(|| root.location.clone(), |i| i.location.clone());
    let load_time = start.elapsed() - bvh_time;
    let loaded = LoadedScene {
        scene,
        integrator,
        gl_lights: builder.gl_lights,
        spp: sampler.1,
        seed: sampler.2,
        sampler: sampler.0,
        warnings: builder.warnings,
        source: path.to_path_buf(),
        load_time,
        bvh_time,
        preprocess_time: Duration::ZERO,
        world_offset: builder.offset,
    };
    Ok((loaded, location))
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

    fn sensor(&mut self, obj: &SceneObject) -> Result<(SensorSettings, (SamplerKind, u32, u64))> {
        let props = Props::new(obj);
        if obj.plugin_type != "perspective" {
            return Err(props.error("unsupported sensor type; supported: perspective"));
        }
        let to_world = props.transform("to_world")?;
        let m3 = DMat3::from_mat4(to_world);
        if !(m3.determinant().abs() > 0.0) {
            return Err(props.error("'to_world' is singular"));
        }
        if [m3.x_axis, m3.y_axis, m3.z_axis].iter().any(|c| (c.length() - 1.0).abs() > 1e-3) {
            // Mitsuba refuses them too: clip distances would silently change.
            return Err(props.error("scale factors in the sensor's 'to_world' are not allowed (as in Mitsuba)"));
        }
        let film = props.child("film")?;
        let (width, height) = match film {
            Some(f) => self.film(f)?,
            None => (768, 576),
        };
        let aspect = width as f64 / height as f64;
        let fov_x = if props.has("focal_length") && props.has("fov") {
            return Err(props.error("give either 'fov' or 'focal_length', not both"));
        } else if props.has("fov") {
            let fov = props.float("fov", 0.0)?;
            if !(fov > 0.0 && fov < 180.0) {
                return Err(props.error(format!("'fov' must be in (0, 180) degrees, got {fov}")));
            }
            let axis = match props.choice("fov_axis", "x", &["x", "y", "diagonal", "smaller", "larger"])?.as_str() {
                "y" => FovAxis::Y,
                "diagonal" => FovAxis::Diagonal,
                "smaller" => FovAxis::Smaller,
                "larger" => FovAxis::Larger,
                _ => FovAxis::X,
            };
            horizontal_fov(fov, axis, aspect)
        } else {
            let text = props.string("focal_length", "50mm")?;
            let mm: f64 = text.trim().trim_end_matches("mm").trim().parse().map_err(|_| {
                props.error(format!("'focal_length' must be a length in mm such as \"50mm\", got '{text}'"))
            })?;
            if !(mm > 0.0 && mm.is_finite()) {
                return Err(props.error(format!("'focal_length' must be positive, got {mm}")));
            }
            let diagonal_fov = 2.0 * ((36f64 * 36.0 + 24.0 * 24.0).sqrt() / (2.0 * mm)).atan().to_degrees();
            horizontal_fov(diagonal_fov, FovAxis::Diagonal, aspect)
        };
        let near_clip = props.float("near_clip", 1e-2)?;
        let far_clip = props.float("far_clip", 1e4)?;
        if !(near_clip > 0.0 && far_clip > near_clip) {
            return Err(props
                .error(format!("need 0 < near_clip < far_clip, got near_clip = {near_clip}, far_clip = {far_clip}")));
        }
        let sampler = match props.child("sampler")? {
            Some(s) => self.sampler(s)?,
            None => (SamplerKind::Independent, 4, 0),
        };
        props.finish()?;
        let settings = SensorSettings {
            to_world,
            tan_half_fov_x: (fov_x.to_radians() / 2.0).tan(),
            near_clip,
            far_clip,
            width,
            height,
        };
        Ok((settings, sampler))
    }

    fn camera(&self, s: &SensorSettings) -> PerspectiveCamera {
        let m = self.to_render(s.to_world);
        PerspectiveCamera {
            width: s.width,
            height: s.height,
            origin: m.w_axis.truncate().as_vec3(),
            frame: DMat3::from_mat4(m).as_mat3(),
            tan_half_fov_x: s.tan_half_fov_x as f32,
            near_clip: s.near_clip as f32,
            far_clip: s.far_clip as f32,
        }
    }

    fn film(&mut self, obj: &SceneObject) -> Result<(u32, u32)> {
        let props = Props::new(obj);
        if obj.plugin_type != "hdrfilm" {
            return Err(props.error("unsupported film type; supported: hdrfilm"));
        }
        let width = props.integer_in("width", 768, 1, 1 << 20)? as u32;
        let height = props.integer_in("height", 576, 1, 1 << 20)? as u32;
        if width as u64 * height as u64 > MAX_FILM_PIXELS {
            return Err(props.error(format!(
                "a {width}×{height} film needs {} GiB of sample statistics; the limit is {MAX_FILM_PIXELS} pixels",
                (width as u64 * height as u64 * STATISTICS_BYTES_PER_PIXEL) >> 30
            )));
        }
        check_memory(&props, &format!("a {width}×{height} film"), width as u64 * height as u64 * FILM_BYTES_PER_PIXEL)?;
        props.choice("pixel_format", "rgb", &["rgb", "rgba"])?;
        props.choice("component_format", "float32", &["float16", "float32"])?;
        props.choice("file_format", "openexr", &["openexr", "exr"])?;
        if let Some(filter) = props.child("rfilter")? {
            let fp = Props::new(filter);
            match filter.plugin_type.as_str() {
                "box" => {
                    let radius = fp.float("radius", 0.5)?;
                    if radius != 0.5 {
                        self.warn(&fp, "box filters other than radius 0.5 are rendered as radius 0.5");
                    }
                }
                "gaussian" | "tent" | "mitchell" | "catmullrom" | "lanczos" => {
                    for name in ["stddev", "radius", "B", "C", "lobes"] {
                        fp.float_opt(name)?;
                    }
                    self.warn(&fp, "this reconstruction filter is approximated by a box filter (pixel averages)");
                }
                _ => return Err(fp.error("unsupported rfilter; supported: box (gaussian, tent, mitchell, catmullrom, lanczos are approximated by box)")),
            }
            fp.finish()?;
        }
        props.finish()?;
        Ok((width, height))
    }

    fn sampler(&mut self, obj: &SceneObject) -> Result<(SamplerKind, u32, u64)> {
        let props = Props::new(obj);
        let spp = props.integer_in("sample_count", 4, 1, u32::MAX as i64)? as u32;
        let seed = props.integer_in("seed", 0, 0, i64::MAX)? as u64;
        let kind = match obj.plugin_type.as_str() {
            "independent" => SamplerKind::Independent,
            "ldsampler" => SamplerKind::LowDiscrepancy,
            "stratified" | "multijitter" | "orthogonal" => {
                props.boolean("jitter", true)?;
                props.float_opt("strength")?;
                self.warn(&props, "this sampler is not implemented: using 'ldsampler' (stratified (0,2)-sequences)");
                SamplerKind::LowDiscrepancy
            }
            _ => return Err(props.error("unsupported sampler; supported: independent, ldsampler")),
        };
        props.finish()?;
        Ok((kind, spp, seed))
    }

    fn integrator(&self, obj: &SceneObject) -> Result<IntegratorSettings> {
        let props = Props::new(obj);
        let Some((_, from_props)) = INTEGRATORS.iter().find(|(name, _)| *name == obj.plugin_type) else {
            let names: Vec<&str> = INTEGRATORS.iter().map(|(name, _)| *name).collect();
            return Err(props.error(format!("unsupported integrator; supported: {}", names.join(", "))));
        };
        let integrator = from_props(&props)?;
        props.finish()?;
        Ok(integrator)
    }

    /// The material index of a `<bsdf>` (built once per object).
    fn material(&mut self, obj: &Arc<SceneObject>) -> Result<u32> {
        let key = Arc::as_ptr(obj);
        if let Some(&index) = self.material_cache.get(&key) {
            return Ok(index);
        }
        let (material, textures) = if obj.plugin_type == "twosided" {
            let props = Props::new(obj);
            let nested = props.children("bsdf");
            let plugins: Vec<_> = nested.iter().map(|b| (b.plugin_type.as_str(), &b.location)).collect();
            check_twosided_nesting(&PluginContext { obj, props: &props, builder: self }, &plugins)?;
            let built = self.bsdf_model(nested[0], true)?;
            props.finish()?;
            built
        } else {
            self.bsdf_model(obj, false)?
        };
        let index = self.materials.len() as u32;
        self.materials.push(material);
        self.material_textures.push((textures != MaterialTextures::default()).then_some(textures));
        self.material_cache.insert(key, index);
        Ok(index)
    }

    /// A BSDF plugin (the table from names to `from_props`) as a shape wears
    /// it, and which of its reflectances are textured.
    fn bsdf_model(&mut self, obj: &SceneObject, two_sided: bool) -> Result<(Material, MaterialTextures)> {
        let props = Props::new(obj);
        let mut params = PluginContext { obj, props: &props, builder: self };
        let mut textures = MaterialTextures::default();
        let bsdf: Bsdf = match obj.plugin_type.as_str() {
            "diffuse" => Diffuse::from_props(&mut params, &mut textures)?.into(),
            "phong" => Phong::from_props(&mut params, &mut textures)?.into(),
            _ => return Err(props.error(format!("unsupported BSDF type; supported: {BSDFS}"))),
        };
        let material = Material::from_props(&mut params, bsdf, two_sided, &mut textures)?;
        props.finish()?;
        Ok((material, textures))
    }

    /// The index of a `<texture>` (built once per object): the table from
    /// texture plugin names to `from_props`.
    fn texture(&mut self, obj: &Arc<SceneObject>) -> Result<u32> {
        let key = Arc::as_ptr(obj);
        if let Some(&index) = self.texture_cache.get(&key) {
            return Ok(index);
        }
        let props = Props::new(obj);
        let mut params = PluginContext { obj, props: &props, builder: self };
        let texture = match obj.plugin_type.as_str() {
            "bitmap" => Texture::Bitmap(Bitmap::from_props(&mut params)?),
            "checkerboard" => Texture::Checkerboard(Checkerboard::from_props(&params)?),
            _ => {
                // A bad `to_uv` is reported before the unknown type, as it was.
                UvTransform::from_props(&params)?;
                return Err(props.error(format!("unsupported texture type; supported: {TEXTURES}")));
            }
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

    /// The BSDF of a shape that declares none, as Mitsuba's `Shape`
    /// constructor chooses it (src/render/shape.cpp): `diffuse` with
    /// reflectance 0.5, or reflectance 0 (black) when the shape carries an
    /// emitter, so that a light's own surface reflects nothing.
    fn default_material(&mut self, emitting: bool) -> u32 {
        let (slot, reflectance) = if emitting {
            (&mut self.default_material[1], Rgb::ZERO)
        } else {
            (&mut self.default_material[0], Diffuse::default().reflectance)
        };
        *slot.get_or_insert_with(|| {
            self.materials.push(Material::new(Bsdf::Diffuse(Diffuse { reflectance }), false));
            self.materials.len() as u32 - 1
        })
    }

    fn shape(&mut self, obj: &Arc<SceneObject>) -> Result<()> {
        let props = Props::new(obj);
        let to_world = self.to_render(props.transform("to_world")?);
        let flip_normals = props.boolean("flip_normals", false)?;
        let geometry = match obj.plugin_type.as_str() {
            "obj" | "ply" => {
                let filename = props
                    .string_opt("filename")?
                    .ok_or_else(|| props.error("missing required parameter 'filename' (<string>)"))?;
                let face_normals = props.boolean("face_normals", false)?;
                let flip_tex_coords =
                    if obj.plugin_type == "obj" { props.boolean("flip_tex_coords", true)? } else { false };
                let path = obj.resolve_file(&filename).ok_or_else(|| {
                    props.error(format!(
                        "mesh file '{filename}' not found (searched: {})",
                        obj.search_paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
                    ))
                })?;
                let file_bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
                check_memory(&props, &format!("mesh '{filename}'"), file_bytes * MESH_BYTES_PER_FILE_BYTE)?;
                let mut data =
                    if obj.plugin_type == "obj" { mesh_io::load_obj(&path) } else { mesh_io::load_ply(&path) }
                        .map_err(|e| {
                            Diagnostic::new(format!("{}: {e}", props.describe())).with_location(obj.location.clone())
                        })?;
                // mesh_io::load_obj already flips v as Mitsuba's default does
                // (checked against Mitsuba: tests/data/mitsuba-probes.txt);
                // `flip_tex_coords = false` undoes it.
                if !flip_tex_coords && obj.plugin_type == "obj" {
                    if let Some(uvs) = &mut data.uvs {
                        for uv in uvs.iter_mut() {
                            uv.y = 1.0 - uv.y;
                        }
                    }
                }
                match self.mesh(&props, data, to_world, face_normals, true, flip_normals)? {
                    Some(mesh) => ShapeGeometry::Mesh(mesh),
                    None => return props.finish(),
                }
            }
            "rectangle" | "cube" => {
                let data = if obj.plugin_type == "cube" { mesh_io::cube() } else { mesh_io::rectangle() };
                match self.mesh(&props, data, to_world, true, false, flip_normals)? {
                    Some(mesh) => ShapeGeometry::Mesh(mesh),
                    None => return props.finish(),
                }
            }
            "sphere" => {
                let center = props.point_opt("center")?.unwrap_or(DVec3::ZERO);
                let radius = props.float("radius", 1.0)?;
                if !(radius > 0.0) {
                    return Err(props.error(format!("'radius' must be positive, got {radius}")));
                }
                let scales = [DVec3::X, DVec3::Y, DVec3::Z].map(|a| to_world.transform_vector3(a).length());
                let scale = scales[0];
                if scales.iter().any(|s| (s - scale).abs() > 1e-5 * scale) || !(scale > 0.0) {
                    return Err(props.error("a sphere's 'to_world' must scale uniformly (use 'radius')"));
                }
                let c = to_world.transform_point3(center);
                let r = (radius * scale) as f32;
                if !(r > 0.0 && r.is_finite()) {
                    return Err(
                        props.error(format!("radius {} is not representable in single precision", radius * scale))
                    );
                }
                let to_object = (DMat3::from_mat4(to_world) / scale).inverse().as_mat3();
                ShapeGeometry::Sphere(Sphere { center: c.as_vec3(), radius: r, flip_normals, to_object })
            }
            "disk" => {
                let affine = DAffine3::from_mat4(to_world);
                let disk = Disk::new(affine, flip_normals)
                    .ok_or_else(|| props.error("'to_world' collapses the disk to zero area"))?;
                ShapeGeometry::Disk(disk)
            }
            _ => return Err(props.error(format!("unsupported shape type; supported: {SHAPES}"))),
        };

        let material = match props.child("bsdf")? {
            Some(b) => self.material(b)?,
            None => self.default_material(props.child("emitter")?.is_some()),
        };
        let shape_index = self.shapes.len() as u32;
        let mut area_gl = None;
        let emitter = match props.child("emitter")? {
            Some(e) => {
                let ep = Props::new(e);
                if e.plugin_type != "area" {
                    return Err(ep.error("only 'area' emitters can be attached to a shape"));
                }
                let radiance = ep.color_nonnegative("radiance", Rgb::ONE)?;
                let gl = GlParams::read(&ep, false)?;
                ep.finish()?;
                self.emitters.push(Emitter::Area(AreaLight { shape: shape_index, radiance }));
                area_gl = Some((radiance, gl));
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
        if let Some((radiance, gl)) = area_gl {
            self.gl_lights.push(area_far_field(&shape, radiance, gl));
        }
        self.shapes.push(shape);
        Ok(())
    }

    /// Moves mesh data to render space, drops degenerate triangles (with a
    /// warning that counts them), and sets up normals the way Mitsuba does:
    /// file normals if present, else angle-weighted vertex normals unless
    /// `face_normals`. None when no triangle survives.
    fn mesh(
        &mut self,
        props: &Props,
        mut data: MeshData,
        to_world: DMat4,
        face_normals: bool,
        compute_normals: bool,
        flip_normals: bool,
    ) -> Result<Option<TriangleMesh>> {
        for p in data.positions.iter_mut() {
            *p = to_world.transform_point3(p.as_dvec3()).as_vec3();
        }
        let normal_matrix = DMat3::from_mat4(to_world).inverse().transpose();
        let vertex_count = data.positions.len();
        let mut non_finite = 0usize;
        let mut zero_area = 0usize;
        data.triangles.retain(|t| {
            let [a, b, c] = t.map(|i| data.positions[i as usize]);
            if !(a.is_finite() && b.is_finite() && c.is_finite()) {
                non_finite += 1;
                return false;
            }
            let area2 = (b - a).cross(c - a).length_squared();
            if !(area2 > 0.0 && area2.is_finite()) {
                zero_area += 1;
                return false;
            }
            true
        });
        if non_finite + zero_area > 0 {
            self.warn(
                props,
                format!(
                    "skipped {} degenerate triangles ({zero_area} with zero area, {non_finite} with non-finite vertices)",
                    non_finite + zero_area
                ),
            );
        }
        if data.triangles.is_empty() {
            self.warn(props, "no valid triangles left: the shape is ignored");
            return Ok(None);
        }
        if face_normals {
            data.normals = None;
        } else if let Some(normals) = &mut data.normals {
            let mut invalid = 0usize;
            for n in normals.iter_mut() {
                let t = (normal_matrix * n.as_dvec3()).as_vec3();
                let len = t.length();
                *n = if len > 0.0 && len.is_finite() {
                    t / len
                } else {
                    invalid += 1;
                    Vec3::ZERO
                };
            }
            if invalid > 0 {
                self.warn(props, format!("{invalid} zero or non-finite vertex normals: the face normal is used there"));
            }
        } else if compute_normals {
            let invalid = mesh_io::compute_vertex_normals(&mut data);
            if invalid > 0 {
                self.warn(props, format!("{invalid} vertices without a valid computed normal"));
            }
        }
        if let (true, Some(normals)) = (flip_normals, &mut data.normals) {
            for n in normals.iter_mut() {
                *n = -*n;
            }
        }
        debug_assert!(data.positions.len() == vertex_count);
        Ok(Some(TriangleMesh::new(data.positions, data.normals, data.uvs, data.triangles, flip_normals)))
    }

    fn emitter(&mut self, obj: &SceneObject) -> Result<()> {
        let props = Props::new(obj);
        let emitter = match obj.plugin_type.as_str() {
            "point" => {
                let intensity = props.color_nonnegative("intensity", Rgb::ONE)?;
                let position = match (props.point_opt("position")?, props.transform_opt("to_world")?) {
                    (Some(_), Some(_)) => return Err(props.error("give either 'position' or 'to_world', not both")),
                    (Some(p), None) => p,
                    (None, Some(m)) => m.w_axis.truncate(),
                    (None, None) => DVec3::ZERO,
                };
                let position = (position - self.offset).as_vec3();
                self.gl_lights.push(GlParams::read(&props, false)?.light(
                    GlPosition::Point(position),
                    intensity,
                    GlSpot::None,
                ));
                Emitter::Point(PointLight { position, intensity })
            }
            "spot" => {
                let intensity = props.color_nonnegative("intensity", Rgb::ONE)?;
                let cutoff = props.float("cutoff_angle", 20.0)?;
                if !(cutoff > 0.0 && cutoff <= 180.0) {
                    return Err(props.error(format!("'cutoff_angle' must be in (0, 180] degrees, got {cutoff}")));
                }
                let beam = props.float("beam_width", cutoff * 0.75)?;
                if !(beam >= 0.0 && beam <= cutoff) {
                    return Err(
                        props.error(format!("'beam_width' must be in [0, cutoff_angle = {cutoff}], got {beam}"))
                    );
                }
                let m = self.to_render(props.transform("to_world")?);
                let axis = m.transform_vector3(DVec3::Z);
                if !(axis.length() > 0.0) {
                    return Err(props.error("'to_world' collapses the spot direction"));
                }
                let spot = SpotLight {
                    position: m.w_axis.truncate().as_vec3(),
                    axis: axis.normalize().as_vec3(),
                    intensity,
                    cutoff: cutoff.to_radians() as f32,
                    beam_width: beam.to_radians() as f32,
                };
                let gl = GlParams::read(&props, true)?;
                let cone = match gl.spot_exponent {
                    Some(exponent) if cutoff >= 180.0 => {
                        let _ = exponent;
                        GlSpot::None
                    }
                    Some(exponent) => GlSpot::Cone { axis: spot.axis, cos_cutoff: spot.cutoff.cos(), exponent },
                    None => GlSpot::Mitsuba(spot),
                };
                self.gl_lights.push(gl.light(GlPosition::Point(spot.position), intensity, cone));
                Emitter::Spot(spot)
            }
            "directional" => {
                let irradiance = props.color_nonnegative("irradiance", Rgb::ONE)?;
                let direction = match (props.vector_opt("direction")?, props.transform_opt("to_world")?) {
                    (Some(_), Some(_)) => return Err(props.error("give either 'direction' or 'to_world', not both")),
                    (Some(d), None) => d,
                    (None, Some(m)) => m.transform_vector3(DVec3::Z),
                    (None, None) => DVec3::Z,
                };
                if !(direction.length() > 0.0) {
                    return Err(props.error("the light direction is zero"));
                }
                let direction = direction.normalize().as_vec3();
                self.gl_lights.push(GlParams::read(&props, false)?.light(
                    GlPosition::Direction(-direction),
                    irradiance,
                    GlSpot::None,
                ));
                Emitter::Directional(DirectionalLight { direction, irradiance })
            }
            "constant" => {
                let radiance = props.color_nonnegative("radiance", Rgb::ONE)?;
                Emitter::Constant(ConstantLight { radiance })
            }
            "envmap" => {
                let scale = props.float("scale", 1.0)?;
                if !(scale >= 0.0) {
                    return Err(props.error(format!("'scale' must be non-negative, got {scale}")));
                }
                let m3 = DMat3::from_mat4(props.transform("to_world")?);
                let gram = m3.transpose() * m3;
                if !gram.abs_diff_eq(DMat3::IDENTITY, 1e-5) {
                    return Err(props.error(
                        "'to_world' of an envmap must be a rotation (no scale or shear: directions are not renormalised)",
                    ));
                }
                let mis_compensation = props.boolean("mis_compensation", false)?;
                let (path, filename) = self.image_file(obj, &props)?;
                let image = image_io::read_image(&path, true)
                    .map_err(|e| props.error(format!("environment map '{filename}' ({}): {e}", path.display())))?;
                let map = EnvMap::new(image.width, image.height, &image.to_rgb(), m3.as_mat3(), mis_compensation)
                    .map_err(|e| props.error(format!("environment map '{filename}': {e}")))?;
                Emitter::EnvMap(EnvMapLight { map: Arc::new(map), scale: scale as f32 })
            }
            "area" => return Err(props.error("an 'area' emitter must be nested inside a <shape>")),
            _ => return Err(props.error(format!("unsupported emitter type; supported: {EMITTERS}"))),
        };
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

/// A plugin's parameters as [`PluginParams`] gives them to its `from_props`:
/// the object's [`Props`], with the builder for nested textures, file search
/// and warnings.
struct PluginContext<'a, 'o> {
    obj: &'o SceneObject,
    props: &'a Props<'o>,
    builder: &'a mut Builder,
}

impl PluginParams for PluginContext<'_, '_> {
    fn describe(&self) -> String {
        self.props.describe()
    }
    fn error(&self, message: &str) -> Diagnostic {
        self.props.error(message)
    }
    fn warn(&mut self, message: &str) {
        self.builder.warn(self.props, message);
    }
    fn warn_at(&mut self, location: &Location, message: &str) {
        self.builder.warnings.push(Diagnostic::at(location.clone(), format!("{}: {message}", self.props.describe())));
    }
    fn has(&self, name: &'static str) -> bool {
        self.props.has(name)
    }
    fn float(&self, name: &'static str, default: f64) -> Result<f64> {
        self.props.float(name, default)
    }
    fn boolean(&self, name: &'static str, default: bool) -> Result<bool> {
        self.props.boolean(name, default)
    }
    fn choice(&self, name: &'static str, default: &'static str, choices: &[&'static str]) -> Result<String> {
        self.props.choice(name, default, choices)
    }
    fn color_opt(&self, name: &'static str) -> Result<Option<Rgb>> {
        self.props.color_opt(name)
    }
    fn reflectance(&self, name: &'static str, default: Rgb) -> Result<Rgb> {
        self.props.reflectance(name, default)
    }
    fn transform_opt(&self, name: &'static str) -> Result<Option<DMat4>> {
        self.props.transform_opt(name)
    }
    fn texture(&mut self, name: &'static str) -> Result<Option<TextureSlot>> {
        let Some(child) = self.props.named_child(name) else { return Ok(None) };
        if child.object.tag != "texture" {
            return Err(Diagnostic::at(
                child.location.clone(),
                format!(
                    "{}: '{name}' must be an <rgb>, a <float> or a <texture>, got {}",
                    self.props.describe(),
                    describe(&child.object)
                ),
            ));
        }
        let index = self.builder.texture(&child.object)?;
        let texture = &self.builder.textures[index as usize];
        Ok(Some(TextureSlot {
            index,
            min: texture.min_value(),
            max: texture.max_value(),
            mean: texture.mean(),
            location: child.location.clone(),
        }))
    }
    fn image_file(&self) -> Result<(PathBuf, String)> {
        self.builder.image_file(self.obj, self.props)
    }
}

fn props_error(obj: &SceneObject, message: &str) -> Diagnostic {
    Diagnostic::at(obj.location.clone(), format!("{}: {message}", describe(obj)))
}

/// The OpenGL extension parameters of an emitter (see [`crate::light::GlLight`]).
struct GlParams {
    ambient: Rgb,
    attenuation: [f32; 3],
    spot_exponent: Option<f32>,
}

impl GlParams {
    fn read(props: &Props, spot: bool) -> Result<Self> {
        let ambient = props.color_nonnegative("ambient", Rgb::ZERO)?;
        let mut attenuation = [0.0f32; 3];
        for (k, (name, default)) in
            [("constant_attenuation", 0.0), ("linear_attenuation", 0.0), ("quadratic_attenuation", 1.0)]
                .iter()
                .enumerate()
        {
            let v = props.float(name, *default)?;
            if v < 0.0 {
                return Err(props.error(format!("'{name}' must be non-negative, got {v}")));
            }
            attenuation[k] = v as f32;
        }
        if attenuation == [0.0; 3] {
            return Err(props.error("the attenuation coefficients cannot all be 0"));
        }
        let spot_exponent = if spot {
            match props.float_opt("spot_exponent")? {
                Some(e) if e < 0.0 => return Err(props.error(format!("'spot_exponent' must be ≥ 0, got {e}"))),
                e => e.map(|e| e as f32),
            }
        } else {
            None
        };
        Ok(Self { ambient, attenuation, spot_exponent })
    }

    fn light(&self, position: GlPosition, intensity: Rgb, spot: GlSpot) -> GlLight {
        GlLight {
            position,
            ambient: self.ambient,
            diffuse: intensity,
            specular: intensity,
            attenuation: self.attenuation,
            spot,
        }
    }
}

/// An area emitter's OpenGL stand-in, its far field: a flat emitter of area A
/// and radiance L is a cosine spot (exponent 1, cutoff 90°) at its centroid
/// with intensity L·A along its normal; any other shape (closed, curved) an
/// isotropic point light with L·A/4 (exact for convex bodies, e.g. a sphere:
/// L·πr²).
fn area_far_field(shape: &Shape, radiance: Rgb, gl: GlParams) -> GlLight {
    let area = shape.area();
    let (centroid, net_normal) = match &shape.geometry {
        ShapeGeometry::Mesh(m) => {
            let (mut c, mut n) = (Vec3::ZERO, Vec3::ZERO);
            for i in 0..m.triangles.len() {
                let [p0, p1, p2] = m.vertices(i);
                let a = m.triangle_area(i);
                c += (p0 + p1 + p2) / 3.0 * a;
                n += m.face_normal(i) * a;
            }
            (c / area.max(f32::MIN_POSITIVE), n)
        }
        ShapeGeometry::Sphere(s) => (s.center, Vec3::ZERO),
        ShapeGeometry::Disk(d) => {
            let (lo, hi) = d.bounds();
            ((lo + hi) * 0.5, d.normal * area)
        }
    };
    if net_normal.length() > 0.99 * area {
        let axis = net_normal.normalize();
        gl.light(GlPosition::Point(centroid), radiance * area, GlSpot::Cone { axis, cos_cutoff: 0.0, exponent: 1.0 })
    } else {
        gl.light(GlPosition::Point(centroid), radiance * (area / 4.0), GlSpot::None)
    }
}
