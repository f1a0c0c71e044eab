//! What a sequence of loads of one scene keeps from frame to frame
//! ([`crate::render::sequence`]): the shapes' geometry (meshes read and
//! transformed), the bitmap textures, and the BVH, each reused when the
//! objects that made it are unchanged.
//!
//! "Unchanged" is decided on the parsed scene, after the frame's `-D`
//! values are substituted: a shape's key is its plugin, its properties
//! (values and where they are written), its search paths, its `to_world` in
//! render space and the mesh attributes its material asks for; a bitmap's
//! key is its plugin, its properties and its search paths. Equal keys give
//! the same geometry bit for bit (the build is a deterministic function of
//! them), so a reused shape is the one a fresh load builds. The BVH is a
//! deterministic function of the shapes' geometry in order: it is reused
//! when every shape of the frame has the key it had in the frame that built
//! it. Files are not read again, so a mesh or texture file edited during a
//! sequence is not seen.
//!
//! A plain load ([`crate::loader::load_file`]) uses no cache and computes
//! no key.

use std::collections::{HashMap, HashSet};

use crate::accel::Accel;
use crate::diagnostic::Diagnostic;
use crate::geometry::ShapeGeometry;
use crate::texture::Texture;

/// What was built and what was reused, counted over all loads so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CacheCounters {
    /// Shapes whose geometry was built (a mesh file read).
    pub shapes_built: usize,
    /// Shapes whose geometry was reused.
    pub shapes_reused: usize,
    /// Bitmap textures read.
    pub textures_built: usize,
    /// Bitmap textures reused.
    pub textures_reused: usize,
    /// BVH builds.
    pub bvh_builds: usize,
    /// Loads that reused the BVH of the load before.
    pub bvh_reuses: usize,
}

/// A built object with the warnings its build gave (repeated on reuse, so a
/// frame reports what a single load of it would).
#[derive(Clone)]
struct Built<T> {
    value: T,
    warnings: Vec<Diagnostic>,
}

/// The cache of a sequence of loads; see the module documentation.
#[derive(Default)]
pub struct SceneCache {
    shapes: HashMap<String, Built<ShapeGeometry>>,
    textures: HashMap<String, Built<Texture>>,
    /// Keys used by the load in progress (the others are dropped at its end).
    used: HashSet<String>,
    /// The keys of the load in progress's shapes, in order (`None` once a
    /// shape was built without a key).
    frame_keys: Option<Vec<String>>,
    /// The BVH handed back after the last frame, with its shapes' keys.
    accel: Option<(Vec<String>, Accel)>,
    /// The keys of the last load's shapes.
    last_keys: Option<Vec<String>>,
    /// Counts so far.
    pub counters: CacheCounters,
}

impl SceneCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// Starts a load.
    pub(super) fn begin(&mut self) {
        self.used.clear();
        self.frame_keys = Some(Vec::new());
    }

    /// The geometry of the shape with key `key`, built by `build` unless
    /// cached; its warnings go to `warnings`. Returns whether it was reused.
    pub(super) fn shape<E>(
        &mut self,
        key: String,
        warnings: &mut Vec<Diagnostic>,
        build: impl FnOnce(&mut Vec<Diagnostic>) -> Result<Option<ShapeGeometry>, E>,
    ) -> Result<(Option<ShapeGeometry>, bool), E> {
        let cached = self.shapes.get(&key).cloned();
        let (geometry, reused) = match cached {
            Some(built) => {
                warnings.extend(built.warnings);
                self.counters.shapes_reused += 1;
                (Some(built.value), true)
            }
            None => {
                let first = warnings.len();
                let Some(value) = build(warnings)? else { return Ok((None, false)) };
                self.counters.shapes_built += 1;
                let built = Built { value, warnings: warnings[first..].to_vec() };
                self.shapes.insert(key.clone(), built.clone());
                (Some(built.value), false)
            }
        };
        if let Some(keys) = &mut self.frame_keys {
            keys.push(key.clone());
        }
        self.used.insert(key);
        Ok((geometry, reused))
    }

    /// The bitmap texture with key `key` if cached (its warnings go to
    /// `warnings`).
    pub(super) fn cached_texture(&mut self, key: &str, warnings: &mut Vec<Diagnostic>) -> Option<Texture> {
        let built = self.textures.get(key)?;
        warnings.extend(built.warnings.iter().cloned());
        self.counters.textures_reused += 1;
        self.used.insert(key.to_string());
        Some(built.value.clone())
    }

    /// Keeps a bitmap texture just built, with the warnings it gave.
    pub(super) fn keep_texture(&mut self, key: String, texture: &Texture, warnings: &[Diagnostic]) {
        self.counters.textures_built += 1;
        self.used.insert(key.clone());
        self.textures.insert(key, Built { value: texture.clone(), warnings: warnings.to_vec() });
    }

    /// Ends a load: the BVH over `shapes` (the last frame's, handed back
    /// with [`Self::keep_accel`], when the shapes are the same), and the
    /// cache entries this load did not use are dropped.
    pub(super) fn finish(&mut self, shapes: &[crate::geometry::Shape]) -> Accel {
        self.shapes.retain(|k, _| self.used.contains(k));
        self.textures.retain(|k, _| self.used.contains(k));
        let keys = self.frame_keys.take();
        let reusable = match (&keys, &self.accel) {
            (Some(keys), Some((built_for, _))) => keys == built_for,
            _ => false,
        };
        self.last_keys = keys;
        match (reusable, self.accel.take()) {
            (true, Some((_, mut accel))) => {
                self.counters.bvh_reuses += 1;
                accel.stats.build_time = std::time::Duration::ZERO;
                accel
            }
            _ => {
                self.counters.bvh_builds += 1;
                Accel::build(shapes)
            }
        }
    }

    /// Hands back the BVH of the last load once its frame is rendered, for
    /// the next load to reuse.
    pub fn keep_accel(&mut self, accel: Accel) {
        if let Some(keys) = self.last_keys.clone() {
            self.accel = Some((keys, accel));
        }
    }
}
