//! Scene assembly: Mitsuba plugins → penumbra's scene, with Mitsuba's
//! parameter names, defaults and conventions. Unsupported plugins and unknown
//! parameters are errors naming the file, line and what is supported.
//!
//! All world-space data is moved into *render space*, the world translated so
//! the camera sits at the origin (computed in f64), so a scene far from the
//! origin keeps the precision of one at the origin. The camera is the one
//! of the scene file as written (its `<default>` values): `-D` values that
//! move the camera move it within that render space (`render_origin`), so
//! the frames of a sequence that moves the camera share one render space,
//! and with it their shapes, BVH and radiosity mesh
//! ([`crate::render::sequence`]); without `-D` values, or when they leave
//! the camera in place, the camera sits at the origin as before.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{DMat4, DVec3, Mat3, Vec2, Vec3};

use crate::accel::Accel;
use crate::bsdf::{
    blendbsdf, bumpmap::BumpMap, check_twosided_nesting, check_twosided_transmission, mask, normalmap::NormalMap, Bsdf,
    Conductor, Dielectric, Diffuse, FramePerturbation, Material, MaterialMix, MaterialTextures, NullBsdf, Phong,
    Plastic, RoughConductor, RoughDielectric, RoughPlastic, ThinDielectric,
};
use crate::diagnostic::{Diagnostic, Location, Result};
use crate::film::{Film, FilmSettings, HdrFilm, PixelRect, ReconstructionFilter};
use crate::geometry::{
    AttributeRequest, Cone, Cylinder, Disk, Hyperboloid, ImplicitSurface, Paraboloid, ParametricSurface, Shape,
    ShapeGeometry, Sphere, Torus, TriangleMesh,
};
use crate::integrator::{
    estimate_ambient, AovIntegrator, DirectIntegrator, Integrator, IntegratorSettings, MomentIntegrator,
    OpenGlIntegrator, PathIntegrator, RadiosityIntegrator,
};
use crate::light::{AreaLight, ConstantLight, DirectionalLight, Emitter, EnvMapLight, GlLight, PointLight, SpotLight};
use crate::math::Rgb;
use crate::params::{PluginParams, TextureSlot};
use crate::sampling::{SamplerKind, SamplerSettings};
use crate::scene::{
    EmitterSelection, PerspectiveCamera, Scene, Sensor, SpectralEmission, SpectralMaterial, SpectralTables,
    NOT_SUPPORTED,
};
use crate::texture::{Bitmap, Checkerboard, MeshAttributeTexture, RawConstant, Texture, UvTransform};

use super::cache::SceneCache;
use super::instance::{shapegroup_members, Instance};
use super::xml::{self, SceneObject};
use crate::properties::{describe, Props};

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
    /// The sensor's film (what the output file is).
    pub film: FilmSettings,
    /// The files the scene reads: the scene file, its includes, and every
    /// `filename` its objects name (which outputs must not overwrite).
    pub inputs: Vec<PathBuf>,
    /// The film's reconstruction filter (make films with [`LoadedScene::film`]).
    pub rfilter: ReconstructionFilter,
}

impl<I> LoadedScene<I> {
    /// An empty film of the pixels `rect` of the sensor image, for its
    /// reconstruction filter, whose samples start at index `first_sample`.
    pub fn film(&self, rect: PixelRect, first_sample: u64) -> Film {
        Film::filtered(rect, first_sample, self.rfilter)
    }
}

/// Loads a Mitsuba 3 XML scene; `overrides` are `-D name=value` definitions.
pub fn load_file(path: &Path, overrides: &[(String, String)]) -> Result<LoadedScene> {
    let start = Instant::now();
    let tree = xml::parse_file(path, overrides)?;
    let origin = render_origin(overrides, || xml::parse_file(path, &[]));
    prepare(build(tree, path, start, origin, None)?)
}

/// Loads frame after frame of one scene with other `-D` values (a
/// sequence), reusing through `cache` what did not change (see
/// [`SceneCache`]); the integrator is left unprepared, with where its
/// preparation's warnings point.
pub fn load_frame(
    path: &Path,
    overrides: &[(String, String)],
    cache: &mut SceneCache,
) -> Result<(LoadedScene<IntegratorSettings>, Location)> {
    let start = Instant::now();
    let tree = xml::parse_file(path, overrides)?;
    let origin = render_origin(overrides, || xml::parse_file(path, &[]));
    build(tree, path, start, origin, Some(cache))
}

/// The render-space origin of a scene loaded with `overrides`: the position
/// of its first sensor in the file as written (`parse_as_written` parses it
/// without overrides), so that `-D` values do not move render space. `None`
/// (the loaded camera's own position) without overrides, without a sensor,
/// or when the file does not parse without its overrides.
fn render_origin(
    overrides: &[(String, String)],
    parse_as_written: impl FnOnce() -> Result<xml::SceneTree>,
) -> Option<DVec3> {
    if overrides.is_empty() {
        return None;
    }
    let tree = parse_as_written().ok()?;
    let sensor = tree.root.children.iter().find(|c| c.object.tag == "sensor")?;
    let to_world = sensor.object.properties.iter().find(|p| p.name == "to_world").map(|p| &p.value);
    match to_world {
        Some(xml::Value::Transform(m)) => Some(m.w_axis.truncate()),
        Some(_) => None,
        None => Some(DVec3::ZERO),
    }
}

/// Like [`load_file`], but leaves the integrator unprepared (call
/// [`IntegratorSettings::prepare`] before rendering), for callers that
/// change its settings first.
pub fn load_file_unprepared(path: &Path, overrides: &[(String, String)]) -> Result<LoadedScene<IntegratorSettings>> {
    let start = Instant::now();
    let tree = xml::parse_file(path, overrides)?;
    let origin = render_origin(overrides, || xml::parse_file(path, &[]));
    Ok(build(tree, path, start, origin, None)?.0)
}

/// Loads a scene from a string; relative paths resolve against
/// `virtual_path`'s directory.
pub fn load_str(text: &str, virtual_path: &Path, overrides: &[(String, String)]) -> Result<LoadedScene> {
    let start = Instant::now();
    let tree = xml::parse_str(text, virtual_path, overrides)?;
    let origin = render_origin(overrides, || xml::parse_str(text, virtual_path, &[]));
    prepare(build(tree, virtual_path, start, origin, None)?)
}

/// Prepares a built scene's integrator; its warnings point at `location`
/// (the `<integrator>`, or the `<scene>` without one).
fn prepare((loaded, location): (LoadedScene<IntegratorSettings>, Location)) -> Result<LoadedScene> {
    let start = Instant::now();
    let (integrator, warnings) = loaded.integrator.prepare(&loaded.scene, &loaded.gl_lights)?;
    let warnings = warnings.into_iter().map(|w| Diagnostic::at(location.clone(), w)).collect();
    Ok(loaded.with_integrator(integrator, warnings, start.elapsed()))
}

impl LoadedScene<IntegratorSettings> {
    /// The scene with its integrator prepared (by the caller, in
    /// `preprocess_time`, with `warnings`).
    pub fn with_integrator(
        self,
        integrator: Integrator,
        warnings: Vec<Diagnostic>,
        preprocess_time: Duration,
    ) -> LoadedScene {
        let mut all_warnings = self.warnings;
        all_warnings.extend(warnings);
        LoadedScene {
            scene: self.scene,
            integrator,
            gl_lights: self.gl_lights,
            spp: self.spp,
            seed: self.seed,
            sampler: self.sampler,
            warnings: all_warnings,
            source: self.source,
            load_time: self.load_time,
            bvh_time: self.bvh_time,
            preprocess_time,
            world_offset: self.world_offset,
            film: self.film,
            inputs: self.inputs,
            rfilter: self.rfilter,
        }
    }
}

const ROOT_OBJECTS: &[&str] =
    &["integrator", "sensor", "shape", "emitter", "bsdf", "texture", "sampler", "film", "rfilter"];
/// Scene-level objects that only take effect where a `<ref>` uses them
/// (Mitsuba's scene keeps them as children and ignores them otherwise).
const USED_BY_REFERENCE: &[&str] = &["sampler", "film", "rfilter"];
const SHAPES: &str = "obj, ply, serialized, rectangle, cube, sphere, disk, cylinder, torus, cone, paraboloid, \
     hyperboloid, implicit, parametric, shapegroup, instance";
const BSDFS: &str = "diffuse, phong, plastic, roughplastic, conductor, roughconductor, dielectric, \
     thindielectric, roughdielectric, twosided, null, mask, blendbsdf, normalmap, bumpmap";
const EMITTERS: &str = "area (nested in a shape), point, spot, directional, constant, envmap";
const TEXTURES: &str = "bitmap, checkerboard, mesh_attribute, rawconstant";
/// Integrator plugins: name → `from_props`.
type IntegratorConstructor = fn(&Props) -> Result<IntegratorSettings>;
const INTEGRATORS: &[(&str, IntegratorConstructor)] = &[
    ("path", |p| PathIntegrator::from_props(p).map(IntegratorSettings::Path)),
    ("direct", |p| DirectIntegrator::from_props(p).map(IntegratorSettings::Direct)),
    ("opengl", |p| OpenGlIntegrator::from_props(p).map(IntegratorSettings::OpenGl)),
    ("radiosity", |p| RadiosityIntegrator::from_props(p).map(IntegratorSettings::Radiosity)),
    ("moment", |p| MomentIntegrator::from_props(p, &integrator).map(IntegratorSettings::Moment)),
    ("aov", |p| AovIntegrator::from_props(p, &integrator).map(IntegratorSettings::Aov)),
];

struct Builder {
    warnings: Vec<Diagnostic>,
    /// World position of the render-space origin (the camera).
    offset: DVec3,
    materials: Vec<Material>,
    /// Parallel to `materials`.
    material_textures: Vec<Option<MaterialTextures>>,
    /// Parallel to `materials`: the mixes (`mask`, `blendbsdf`).
    material_mixes: Vec<Option<MaterialMix>>,
    /// Parallel to `materials`: the `normalmap` / `bumpmap` frames.
    material_perturbations: Vec<Option<FramePerturbation>>,
    /// The shared null material of masks.
    null_material: Option<u32>,
    material_cache: HashMap<*const SceneObject, u32>,
    textures: Vec<Texture>,
    texture_cache: HashMap<*const SceneObject, u32>,
    /// The shared default BSDFs: [of a plain shape, of an emitting shape].
    default_material: [Option<u32>; 2],
    shapes: Vec<Shape>,
    emitters: Vec<Emitter>,
    environment: Option<u32>,
    gl_lights: Vec<GlLight>,
    /// Every object some other object nests or references (not the scene).
    nested: HashSet<*const SceneObject>,
    /// The `area` emitters attached to a shape, and where that shape is.
    attached_area_emitters: HashMap<*const SceneObject, Location>,
    /// The names of mesh attributes that `mesh_attribute` textures read,
    /// by id (what meshes key their attributes by).
    attribute_names: Vec<String>,
    /// The attribute requests of the textures given to plugins since the
    /// material being built began (a scratch stack).
    attribute_requests: Vec<AttributeRequest>,
    /// The attribute requests of each material that has some (its
    /// `mesh_attribute` textures, its parts' too).
    material_attribute_requests: HashMap<u32, Vec<AttributeRequest>>,
    /// What a sequence of loads reuses ([`load_frame`]; none for a single
    /// load).
    cache: Option<SceneCache>,
    /// Parallel to `materials` and `emitters`: their spectral forms.
    spectral_materials: Vec<Result<SpectralMaterial>>,
    spectral_emitters: Vec<SpectralEmission>,
}

/// The scene with its integrator as parsed, and where the integrator is
/// declared (for its preparation's warnings).
fn build(
    tree: xml::SceneTree,
    path: &Path,
    start: Instant,
    origin: Option<DVec3>,
    mut cache: Option<&mut SceneCache>,
) -> Result<(LoadedScene<IntegratorSettings>, Location)> {
    let root = tree.root.clone();
    let mut owned_cache = cache.as_deref_mut().map(std::mem::take);
    if let Some(c) = &mut owned_cache {
        c.begin();
    }
    let mut builder = Builder {
        warnings: tree.warnings,
        offset: DVec3::ZERO,
        materials: Vec::new(),
        material_textures: Vec::new(),
        material_mixes: Vec::new(),
        material_perturbations: Vec::new(),
        null_material: None,
        material_cache: HashMap::new(),
        textures: Vec::new(),
        texture_cache: HashMap::new(),
        default_material: [None; 2],
        shapes: Vec::new(),
        emitters: Vec::new(),
        environment: None,
        gl_lights: Vec::new(),
        nested: nested_objects(&root),
        attached_area_emitters: HashMap::new(),
        attribute_names: Vec::new(),
        attribute_requests: Vec::new(),
        material_attribute_requests: HashMap::new(),
        cache: owned_cache,
        spectral_materials: Vec::new(),
        spectral_emitters: Vec::new(),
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
    let mut sampler = SamplerSettings::default();
    let mut film = FilmSettings::default();
    let sensor = match sensors.first() {
        Some(s) => {
            let (camera, offset, sensor_film, sampler_settings) = builder.sensor(s)?;
            sampler = sampler_settings;
            film = sensor_film;
            match origin {
                Some(origin) if origin != offset => {
                    builder.offset = origin;
                    Some(camera.placed_at((offset - origin).as_vec3()))
                }
                _ => {
                    builder.offset = offset;
                    Some(camera)
                }
            }
        }
        None => None,
    };

    let integrators = root_props.children("integrator");
    if integrators.len() > 1 {
        return Err(Diagnostic::at(integrators[1].location.clone(), "more than one <integrator>"));
    }
    let mut integrator = match integrators.first() {
        Some(i) => integrator(i)?,
        None => IntegratorSettings::Path(PathIntegrator::default()),
    };

    for texture in root_props.children("texture") {
        builder.texture(texture)?;
    }
    for bsdf in root_props.children("bsdf") {
        builder.material(bsdf)?;
    }
    builder.attribute_requests.clear();
    for shape in root_props.children("shape") {
        builder.shape(shape)?;
    }
    for emitter in root_props.children("emitter") {
        builder.emitter(emitter)?;
    }
    for tag in USED_BY_REFERENCE {
        for object in root_props.children(tag) {
            builder.used_by_reference(object)?;
        }
    }
    root_props.finish()?;

    let bounds = scene_bounds(&builder.shapes);
    let camera = match sensor {
        Some(camera) => camera,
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
    let accel = match &mut builder.cache {
        Some(c) => c.finish(&builder.shapes),
        None => Accel::build(&builder.shapes),
    };
    if let (Some(given), Some(kept)) = (cache, builder.cache.take()) {
        *given = kept;
    }
    let bvh_time = accel.stats.build_time;
    // Only scenes with anisotropic or perturbed materials build Mitsuba's tangent frames.
    let shape_tangent_frames = builder.shape_tangent_frames();
    // Only scenes with a textured material pay for uvs and lookups.
    let material_textures =
        if builder.material_textures.iter().any(|t| t.is_some()) { builder.material_textures } else { Vec::new() };
    let material_mixes =
        if builder.material_mixes.iter().any(|m| m.is_some()) { builder.material_mixes } else { Vec::new() };
    let material_perturbations = if builder.material_perturbations.iter().any(|p| p.is_some()) {
        builder.material_perturbations
    } else {
        Vec::new()
    };
    let emitter_selection = EmitterSelection::new(&builder.emitters, &builder.shapes, integrator.emitter_selection());
    let scene = Scene {
        emitter_selection,
        shapes: builder.shapes,
        materials: builder.materials,
        material_textures,
        material_mixes,
        material_perturbations,
        shape_tangent_frames,
        textures: builder.textures,
        emitters: builder.emitters,
        environment: builder.environment,
        accel,
        camera,
        bounds,
        world_offset: builder.offset,
        spectral: SpectralTables {
            materials: builder.spectral_materials,
            emitters: builder.spectral_emitters,
            integrator: super::spectral::integrator(integrators.first().map(|i| i.as_ref())),
            enabled: false,
        },
    };
    if let IntegratorSettings::Path(path) = &mut integrator {
        if path.ambient_auto {
            path.ambient = estimate_ambient(&scene, sampler.seed);
        }
    }
    let location = integrators.first().map_or_else(|| root.location.clone(), |i| i.location.clone());
    let load_time = start.elapsed() - bvh_time;
    let loaded = LoadedScene {
        scene,
        integrator,
        gl_lights: builder.gl_lights,
        spp: sampler.sample_count,
        seed: sampler.seed,
        sampler: sampler.kind,
        warnings: builder.warnings,
        source: path.to_path_buf(),
        load_time,
        bvh_time,
        preprocess_time: Duration::ZERO,
        world_offset: builder.offset,
        rfilter: film.base().rfilter,
        film,
        inputs: input_files(&root),
    };
    Ok((loaded, location))
}

/// An `<integrator>`: the table of integrator plugins.
fn integrator(obj: &SceneObject) -> Result<IntegratorSettings> {
    let props = Props::new(obj);
    let Some((_, from_props)) = INTEGRATORS.iter().find(|(name, _)| *name == obj.plugin_type) else {
        let names: Vec<&str> = INTEGRATORS.iter().map(|(name, _)| *name).collect();
        return Err(props.error(format!("unsupported integrator; supported: {}", names.join(", "))));
    };
    let integrator = from_props(&props)?;
    props.finish()?;
    Ok(integrator)
}

/// The files a scene tree reads: the files its objects and properties are
/// declared in, and the files its `filename` parameters resolve to.
fn input_files(root: &Arc<SceneObject>) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = Vec::new();
    let mut seen: std::collections::HashSet<*const SceneObject> = std::collections::HashSet::new();
    let mut stack = vec![root];
    while let Some(object) = stack.pop() {
        if !seen.insert(Arc::as_ptr(object)) {
            continue;
        }
        let mut add = |file: PathBuf| {
            if !files.contains(&file) {
                files.push(file);
            }
        };
        add(object.location.file.clone());
        for p in &object.properties {
            add(p.location.file.clone());
            if let (true, xml::Value::String(name)) = (p.name == "filename", &p.value) {
                if let Some(file) = object.resolve_file(name) {
                    add(file);
                }
            }
        }
        stack.extend(object.children.iter().map(|c| &c.object));
    }
    files
}

fn scene_bounds(shapes: &[Shape]) -> (Vec3, Vec3) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for shape in shapes {
        let (a, b) = shape.bounds();
        lo = lo.min(a);
        hi = hi.max(b);
    }
    if lo.x > hi.x {
        (Vec3::ZERO, Vec3::ZERO)
    } else {
        (lo, hi)
    }
}

/// Mitsuba's camera for scenes without a sensor: 45° fov, looking along +z at
/// the bounding box from in front of its min-z face.
fn default_camera((lo, hi): (Vec3, Vec3)) -> Sensor {
    let center = (lo + hi) * 0.5;
    let extent = (hi - lo).max_element().max(1e-3);
    let distance = extent / (2.0 * (22.5f32).to_radians().tan());
    let film = HdrFilm::default();
    Sensor::Perspective(PerspectiveCamera {
        width: film.width,
        height: film.height,
        origin: Vec3::new(center.x, center.y, lo.z - distance),
        frame: Mat3::IDENTITY,
        tan_half_fov_x: (22.5f32).to_radians().tan(),
        near_clip: distance / 100.0,
        far_clip: extent * 5.0 + distance,
        principal_point_offset: Vec2::ZERO,
    })
}

impl Builder {
    fn warn(&mut self, props: &Props, message: impl AsRef<str>) {
        self.warnings.push(props.error(message));
    }

    /// World → render space.
    fn to_render(&self, m: DMat4) -> DMat4 {
        DMat4::from_translation(-self.offset) * m
    }

    /// The `<sensor>` with its film and sampler: the camera in render space,
    /// the world position of the render-space origin, the film, the sampler.
    fn sensor(&mut self, obj: &SceneObject) -> Result<(Sensor, DVec3, FilmSettings, SamplerSettings)> {
        let props = Props::new(obj);
        let mut warnings = Vec::new();
        let mut film = FilmSettings::default();
        let film_size = || {
            if let Some(f) = props.child("film")? {
                film = self.film(f)?;
            }
            Ok((film.base().width, film.base().height))
        };
        let (camera, offset) = Sensor::from_props(&obj.plugin_type, &props, film_size, &mut warnings)?;
        self.warnings.extend(warnings);
        let sampler = match props.child("sampler")? {
            Some(s) => self.sampler(s)?,
            None => SamplerSettings::default(),
        };
        props.finish()?;
        Ok((camera, offset, film, sampler))
    }

    /// The `<film>`.
    fn film(&mut self, obj: &SceneObject) -> Result<FilmSettings> {
        let props = Props::new(obj);
        let film = FilmSettings::from_props(&obj.plugin_type, &props, &mut self.warnings)?;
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

    /// The material index of a `<bsdf>` (built once per object).
    fn material(&mut self, obj: &Arc<SceneObject>) -> Result<u32> {
        let key = Arc::as_ptr(obj);
        if let Some(&index) = self.material_cache.get(&key) {
            if let Some(requests) = self.material_attribute_requests.get(&index) {
                self.attribute_requests.extend_from_slice(requests);
            }
            return Ok(index);
        }
        let first_request = self.attribute_requests.len();
        let index = self.new_material(obj)?;
        if self.attribute_requests.len() > first_request {
            self.material_attribute_requests.insert(index, self.attribute_requests[first_request..].to_vec());
        }
        Ok(index)
    }

    /// A `<bsdf>` not built before (see [`Self::material`]).
    fn new_material(&mut self, obj: &Arc<SceneObject>) -> Result<u32> {
        let key = Arc::as_ptr(obj);
        if obj.plugin_type == "mask" || obj.plugin_type == "blendbsdf" {
            let index = self.material_mix(obj)?;
            self.material_cache.insert(key, index);
            return Ok(index);
        }
        if obj.plugin_type == "normalmap" || obj.plugin_type == "bumpmap" {
            let index = self.perturbed_material(obj)?;
            self.material_cache.insert(key, index);
            return Ok(index);
        }
        let (material, textures) = if obj.plugin_type == "twosided" {
            let props = Props::new(obj);
            let nested = props.children("bsdf");
            let plugins: Vec<_> = nested.iter().map(|b| (b.plugin_type.as_str(), &b.location)).collect();
            check_twosided_nesting(&PluginContext { obj, props: &props, builder: self }, &plugins)?;
            let built = self.bsdf_model(nested[0], true)?;
            check_twosided_transmission(&PluginContext { obj, props: &props, builder: self }, &built.0.bsdf)?;
            props.finish()?;
            built
        } else {
            self.bsdf_model(obj, false)?
        };
        let index = self.push_material(material, textures, None);
        let dielectric_ior = |model: &SceneObject| {
            let props = Props::new(model);
            crate::bsdf::dielectric::DielectricIor::from_props(&PluginContext {
                obj: model,
                props: &props,
                builder: self,
            })
        };
        let spectral = super::spectral::material(obj, &material, &textures, dielectric_ior);
        self.spectral_materials[index as usize] = spectral;
        self.material_cache.insert(key, index);
        Ok(index)
    }

    /// Adds a material, keeping the tables parallel to `materials` aligned.
    fn push_material(&mut self, material: Material, textures: MaterialTextures, mix: Option<MaterialMix>) -> u32 {
        self.materials.push(material);
        self.material_textures.push((textures != MaterialTextures::default()).then_some(textures));
        self.material_mixes.push(mix);
        self.material_perturbations.push(None);
        let spectral = SpectralMaterial::of_rgb(&material, &textures);
        self.spectral_materials
            .push(spectral.ok_or_else(|| Diagnostic::new(format!("a null BSDF is {NOT_SUPPORTED}"))));
        self.materials.len() as u32 - 1
    }

    /// A `normalmap` or `bumpmap`: its nested material, copied with the
    /// frame perturbation that its plugin reads.
    fn perturbed_material(&mut self, obj: &Arc<SceneObject>) -> Result<u32> {
        let props = Props::new(obj);
        let mut nested = Vec::new();
        for child in props.children("bsdf") {
            nested.push(self.material(child)?);
        }
        let mut textures = Vec::new();
        if obj.plugin_type == "bumpmap" {
            for child in props.children("texture") {
                let index = self.texture(child)?;
                textures.push((index, matches!(self.textures[index as usize], Texture::Bitmap(_))));
            }
        }
        let mut params = PluginContext { obj, props: &props, builder: self };
        let perturbation = if obj.plugin_type == "normalmap" {
            let map = NormalMap::from_props(&mut params, nested.len())?;
            let texture = &params.builder.textures[map.texture as usize];
            map.check_texture(&params, matches!(texture, Texture::Bitmap(_) | Texture::RawConstant(_)))?;
            FramePerturbation::NormalMap(map)
        } else {
            FramePerturbation::BumpMap(BumpMap::from_props(&mut params, nested.len(), &textures)?)
        };
        let inner = nested[0] as usize;
        if self.material_mixes[inner].is_some() || self.material_perturbations[inner].is_some() {
            return Err(props.error(format!(
                "a nested {} is not supported here (only a plain BSDF or a twosided one)",
                describe(props.children("bsdf")[0])
            )));
        }
        props.finish()?;
        let (material, textures) = (self.materials[inner], self.material_textures[inner].unwrap_or_default());
        let index = self.push_material(material, textures, None);
        self.material_perturbations[index as usize] = Some(perturbation);
        self.spectral_materials[index as usize] = self.spectral_materials[inner].clone();
        Ok(index)
    }

    /// Per shape, whether its material (any part of a mix) needs Mitsuba's
    /// tangent frame; empty when no shape does.
    fn shape_tangent_frames(&self) -> Vec<bool> {
        let needs = |mut stack: Vec<u32>| {
            while let Some(m) = stack.pop() {
                let m = m as usize;
                let textures = self.material_textures[m].unwrap_or_default();
                if self.material_perturbations[m].is_some()
                    || self.materials[m].bsdf.is_anisotropic()
                    || textures.alpha_u != textures.alpha_v
                {
                    return true;
                }
                if let Some(mix) = self.material_mixes[m] {
                    stack.extend([mix.first, mix.second]);
                }
            }
            false
        };
        let flags: Vec<bool> = self.shapes.iter().map(|s| needs(vec![s.material])).collect();
        if flags.iter().any(|&f| f) {
            flags
        } else {
            Vec::new()
        }
    }

    /// A `mask` or `blendbsdf`: its nested materials, then the mix of them.
    /// Its own entry in `materials` is what the deterministic views
    /// (`opengl`, radiosity) use: the part u = ½ chooses at the weight's mean.
    fn material_mix(&mut self, obj: &Arc<SceneObject>) -> Result<u32> {
        let props = Props::new(obj);
        let mut nested = Vec::new();
        for child in props.children("bsdf") {
            nested.push(self.material(child)?);
        }
        let null = if obj.plugin_type == "mask" { Some(self.null_material()) } else { None };
        let mut params = PluginContext { obj, props: &props, builder: self };
        let mix = match null {
            Some(null) => mask::from_props(&mut params, &nested, null)?,
            None => blendbsdf::from_props(&mut params, &nested)?,
        };
        props.finish()?;
        let mean_weight = match mix.weight {
            crate::bsdf::MixWeight::Constant(w) => w,
            crate::bsdf::MixWeight::Texture(t) => crate::math::luminance(self.textures[t as usize].mean()),
        };
        let shown = if 0.5 < mean_weight { mix.second } else { mix.first };
        let stand_in = self.materials[shown as usize];
        let index = self.push_material(stand_in, MaterialTextures::default(), Some(mix));
        // Spectral mode renders the mix if it renders both parts.
        let parts = [mix.first, mix.second].map(|m| self.spectral_materials[m as usize].clone());
        self.spectral_materials[index as usize] = parts.into_iter().find(Result::is_err).unwrap_or_else(|| {
            let stand_in = &self.spectral_materials[shown as usize];
            stand_in.clone()
        });
        Ok(index)
    }

    /// The shared `null` material of masks.
    fn null_material(&mut self) -> u32 {
        if let Some(index) = self.null_material {
            return index;
        }
        let index = self.push_material(Material::new(Bsdf::Null(NullBsdf), false), MaterialTextures::default(), None);
        self.null_material = Some(index);
        index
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
            "plastic" => Plastic::from_props(&mut params, &mut textures)?.into(),
            "roughplastic" => RoughPlastic::from_props(&mut params, &mut textures)?.into(),
            "conductor" => Conductor::from_props(&mut params, &mut textures)?.into(),
            "roughconductor" => RoughConductor::from_props(&mut params, &mut textures)?.into(),
            "dielectric" => Dielectric::from_props(&mut params, &mut textures)?.into(),
            "thindielectric" => ThinDielectric::from_props(&mut params, &mut textures)?.into(),
            "roughdielectric" => RoughDielectric::from_props(&mut params, &mut textures)?.into(),
            "null" => Bsdf::Null(NullBsdf),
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
        // A sequence reads a bitmap once (see `SceneCache`).
        let cache_key = (self.cache.is_some() && obj.plugin_type == "bitmap" && obj.children.is_empty())
            .then(|| format!("{}|{:?}|{:?}", obj.plugin_type, obj.properties, obj.search_paths));
        let cached = match (&cache_key, self.cache.as_mut()) {
            (Some(key), Some(cache)) => cache.cached_texture(key, &mut self.warnings),
            _ => None,
        };
        let first_warning = self.warnings.len();
        let reused = cached.is_some();
        let texture = match cached {
            Some(texture) => {
                props.mark_properties_used();
                texture
            }
            None => self.new_texture(obj, &props)?,
        };
        props.finish()?;
        if let (Some(key), Some(cache), false) = (cache_key, self.cache.as_mut(), reused) {
            cache.keep_texture(key, &texture, &self.warnings[first_warning..]);
        }
        let mut texture = texture;
        if let Texture::MeshAttribute(t) = &mut texture {
            t.attribute = self.attribute_id(&t.name);
        }
        let index = self.textures.len() as u32;
        self.textures.push(texture);
        self.texture_cache.insert(key, index);
        Ok(index)
    }

    /// A texture plugin (the table from names to `from_props`).
    fn new_texture(&mut self, obj: &Arc<SceneObject>, props: &Props) -> Result<Texture> {
        let mut params = PluginContext { obj, props, builder: self };
        Ok(match obj.plugin_type.as_str() {
            "bitmap" => Texture::Bitmap(Bitmap::from_props(&mut params)?),
            "checkerboard" => Texture::Checkerboard(Checkerboard::from_props(&params)?),
            "mesh_attribute" => Texture::MeshAttribute(MeshAttributeTexture::from_props(&params)?),
            "rawconstant" => Texture::RawConstant(RawConstant::from_props(props)?),
            _ => {
                // A bad `to_uv` is reported before the unknown type, as it was.
                UvTransform::from_props(&params)?;
                return Err(props.error(format!("unsupported texture type; supported: {TEXTURES}")));
            }
        })
    }

    /// A copy of the `<texture>` `obj` (built once), for an emitter.
    fn texture_value(&mut self, obj: &Arc<SceneObject>) -> Result<Texture> {
        let index = self.texture(obj)?;
        Ok(self.textures[index as usize].clone())
    }

    /// The scene's id of the mesh attribute `name`.
    fn attribute_id(&mut self, name: &str) -> u32 {
        match self.attribute_names.iter().position(|n| n == name) {
            Some(id) => id as u32,
            None => {
                self.attribute_names.push(name.to_owned());
                self.attribute_names.len() as u32 - 1
            }
        }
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
        let slot = usize::from(emitting);
        if let Some(index) = self.default_material[slot] {
            return index;
        }
        let reflectance = if emitting { Rgb::ZERO } else { Diffuse::default().reflectance };
        let material = Material::new(Bsdf::Diffuse(Diffuse { reflectance }), false);
        let index = self.push_material(material, MaterialTextures::default(), None);
        self.default_material[slot] = Some(index);
        index
    }

    /// A `<shape>`: a `shapegroup` is only checked (its instances draw it),
    /// an `instance` adds copies of its group's shapes (see
    /// [`super::instance`]), any other shape is built.
    fn shape(&mut self, obj: &Arc<SceneObject>) -> Result<()> {
        match obj.plugin_type.as_str() {
            "shapegroup" => {
                let props = Props::new(obj);
                shapegroup_members(&props, obj)?;
                props.finish()
            }
            "instance" => {
                let props = Props::new(obj);
                let instance = Instance::from_props(&props, obj)?;
                props.finish()?;
                let group = Props::new(instance.group);
                for member in shapegroup_members(&group, instance.group)? {
                    self.placed_shape(member, Some(instance.to_world))?;
                }
                group.finish()
            }
            _ => self.placed_shape(obj, None),
        }
    }

    /// A shape plugin (the table from names to `from_props`), its
    /// `to_world` preceded by `parent` (an instance's; without one the
    /// matrix is used as given, not multiplied by the identity).
    fn placed_shape(&mut self, obj: &Arc<SceneObject>, parent: Option<DMat4>) -> Result<()> {
        let props = Props::new(obj);
        let own = props.transform("to_world")?;
        let to_world = self.to_render(parent.map_or(own, |p| p * own));
        let flip_normals = props.boolean("flip_normals", false)?;
        // The material first: the mesh keeps the attributes its textures read.
        let material = match props.child("bsdf")? {
            Some(b) => self.material(b)?,
            None => self.default_material(props.child("emitter")?.is_some()),
        };
        self.attribute_requests.clear();
        let requests = self.material_attribute_requests.get(&material).cloned().unwrap_or_default();
        let shape_geometry = |warnings: &mut Vec<Diagnostic>| -> Result<Option<ShapeGeometry>> {
            Ok(match obj.plugin_type.as_str() {
                "obj" | "ply" | "serialized" | "rectangle" | "cube" => {
                    TriangleMesh::from_props(&props, obj, to_world, flip_normals, &requests, warnings)?
                        .map(ShapeGeometry::Mesh)
                }
                "sphere" | "disk" | "implicit" | "parametric" if !requests.is_empty() => {
                    return Err(requests[0]
                        .error(format!("a <shape type=\"{}\"> is not a mesh and has no attributes", obj.plugin_type)))
                }
                "sphere" => Some(ShapeGeometry::Sphere(Sphere::from_props(&props, to_world, flip_normals)?)),
                "disk" => Some(ShapeGeometry::Disk(Disk::from_props(&props, to_world, flip_normals)?)),
                "cylinder" => Some(ShapeGeometry::Cylinder(Cylinder::from_props(&props, to_world, flip_normals)?)),
                "parametric" => Some(ShapeGeometry::Parametric(std::sync::Arc::new(ParametricSurface::from_props(
                    &props,
                    to_world,
                    flip_normals,
                )?))),
                "implicit" => Some(ShapeGeometry::Implicit(std::sync::Arc::new(ImplicitSurface::from_props(
                    &props,
                    to_world,
                    flip_normals,
                )?))),
                "torus" => Some(ShapeGeometry::Revolved(Torus::from_props(&props, to_world, flip_normals)?)),
                "cone" => Some(ShapeGeometry::Revolved(Cone::from_props(&props, to_world, flip_normals)?)),
                "paraboloid" => Some(ShapeGeometry::Revolved(Paraboloid::from_props(&props, to_world, flip_normals)?)),
                "hyperboloid" => {
                    Some(ShapeGeometry::Revolved(Hyperboloid::from_props(&props, to_world, flip_normals)?))
                }
                _ => return Err(props.error(format!("unsupported shape type; supported: {SHAPES}"))),
            })
        };
        let geometry = match self.cache.as_mut() {
            Some(cache) => {
                let key = format!(
                    "{}|{:?}|{:?}|{:?}|{:?}",
                    obj.plugin_type, obj.properties, obj.search_paths, to_world, requests
                );
                let (geometry, reused) = cache.shape(key, &mut self.warnings, shape_geometry)?;
                if reused {
                    props.mark_properties_used();
                }
                geometry
            }
            None => shape_geometry(&mut self.warnings)?,
        };
        let Some(geometry) = geometry else {
            // A mesh with no valid triangles is skipped (with its warning)
            // with its nested BSDF and emitter, as Mitsuba loads it.
            props.child("emitter")?;
            return props.finish();
        };

        let shape_index = self.shapes.len() as u32;
        let mut area_gl = None;
        let emitter = match props.child("emitter")? {
            Some(e) => {
                let ep = Props::new(e);
                if e.plugin_type != "area" {
                    return Err(ep.error("only 'area' emitters can be attached to a shape"));
                }
                if let Some(first) = self.attached_area_emitters.insert(Arc::as_ptr(e), obj.location.clone()) {
                    return Err(Diagnostic::at(
                        child_location(obj, e),
                        format!(
                            "{}: an emitter can be attached to only one shape; this one is already attached to the \
                             shape at {first}",
                            describe(e)
                        ),
                    ));
                }
                let (light, gl) = AreaLight::from_props(&ep, shape_index, &mut |t| self.texture_value(t))?;
                ep.finish()?;
                self.emitters.push(Emitter::Area(light.clone()));
                self.spectral_emitters.push(super::spectral::emission(e, &Emitter::Area(light.clone()))?);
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

    /// A scene-level `<sampler>`, `<film>` or `<rfilter>`: what a `<ref>`
    /// uses is built there; one that nothing references is checked (as
    /// Mitsuba instantiates it) and ignored with a warning.
    fn used_by_reference(&mut self, obj: &SceneObject) -> Result<()> {
        if self.nested.contains(&(obj as *const SceneObject)) {
            return Ok(());
        }
        match obj.tag.as_str() {
            "sampler" => {
                self.sampler(obj)?;
            }
            "film" => {
                self.film(obj)?;
            }
            _ => {}
        }
        self.warnings
            .push(props_error(obj, "declared in <scene> but never referenced (<ref>): ignored, as Mitsuba does"));
        Ok(())
    }

    /// A top-level `<emitter>`: the table of emitter plugins.
    fn emitter(&mut self, obj: &SceneObject) -> Result<()> {
        let props = Props::new(obj);
        let (emitter, gl_light) =
            match obj.plugin_type.as_str() {
                "point" => with_gl(Emitter::Point, PointLight::from_props(&props, self.offset)?),
                "spot" => {
                    let offset = self.offset;
                    with_gl(Emitter::Spot, SpotLight::from_props(&props, offset, &mut |t| self.texture_value(t))?)
                }
                "directional" => with_gl(Emitter::Directional, DirectionalLight::from_props(&props)?),
                "constant" => (Emitter::Constant(ConstantLight::from_props(&props)?), None),
                "envmap" => {
                    let (light, warning) = EnvMapLight::from_props(&props, |p| self.image_file(obj, p))?;
                    self.warnings.extend(warning);
                    (Emitter::EnvMap(light), None)
                }
                // Built by the shape that nests or references it.
                "area" if self.nested.contains(&(obj as *const SceneObject)) => return Ok(()),
                "area" => return Err(props.error(
                    "an 'area' emitter must be nested inside a <shape> (or declared with an id and referenced from \
                     one with <ref>)",
                )),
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
        self.spectral_emitters.push(super::spectral::emission(obj, &emitter)?);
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
    fn is_string(&self, name: &'static str) -> bool {
        self.props.is_string(name)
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
    fn string(&self, name: &'static str, default: &'static str) -> Result<String> {
        self.props.string(name, default)
    }
    fn color_opt(&self, name: &'static str) -> Result<Option<Rgb>> {
        self.props.color_opt(name)
    }
    fn unbounded_color_opt(&self, name: &'static str) -> Result<Option<Rgb>> {
        self.props.unbounded_color_opt(name)
    }
    fn reflectance(&self, name: &'static str, default: Rgb) -> Result<Rgb> {
        self.props.reflectance(name, default)
    }
    fn sampled_spectrum_opt(&self, name: &'static str) -> Option<(crate::spectrum::SampledSpectrum, Location)> {
        self.props.sampled_spectrum_opt(name)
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
        if let Some(t) = texture.mesh_attribute() {
            let request = AttributeRequest {
                id: t.attribute,
                name: t.name.clone(),
                scalar: false,
                location: child.location.clone(),
            };
            self.builder.attribute_requests.push(request);
        }
        Ok(Some(TextureSlot {
            index,
            min: texture.min_value(),
            max: texture.max_value(),
            mean: texture.mean(),
            mitsuba_mean: texture.mitsuba_mean(),
            location: child.location.clone(),
        }))
    }
    fn float_texture(&mut self, name: &'static str) -> Result<Option<TextureSlot>> {
        let first = self.builder.attribute_requests.len();
        let slot = self.texture(name)?;
        for request in &mut self.builder.attribute_requests[first..] {
            request.scalar = true;
        }
        Ok(slot)
    }
    fn image_file(&self) -> Result<(PathBuf, String)> {
        self.builder.image_file(self.obj, self.props)
    }
}

/// Every object that another object nests or references (the objects
/// reachable from the scene's children, without those children themselves
/// unless something else uses them too).
fn nested_objects(root: &SceneObject) -> HashSet<*const SceneObject> {
    let mut nested = HashSet::new();
    let mut stack: Vec<&SceneObject> = root.children.iter().map(|c| c.object.as_ref()).collect();
    while let Some(object) = stack.pop() {
        for child in &object.children {
            if nested.insert(Arc::as_ptr(&child.object)) {
                stack.push(&child.object);
            }
        }
    }
    nested
}

/// Where `parent` nests or references `child` (the `<ref>` for a reference).
fn child_location(parent: &SceneObject, child: &Arc<SceneObject>) -> Location {
    parent
        .children
        .iter()
        .find(|c| Arc::ptr_eq(&c.object, child))
        .map_or_else(|| child.location.clone(), |c| c.location.clone())
}

fn props_error(obj: &SceneObject, message: &str) -> Diagnostic {
    Diagnostic::at(obj.location.clone(), format!("{}: {message}", describe(obj)))
}

/// An emitter and its OpenGL stand-in, as the builder stores them.
fn with_gl<T>(variant: fn(T) -> Emitter, (light, gl): (T, GlLight)) -> (Emitter, Option<GlLight>) {
    (variant(light), Some(gl))
}
