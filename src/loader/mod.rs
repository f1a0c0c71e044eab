//! Reading scenes: Mitsuba 3 XML ([`xml`]) (mesh and image files are read
//! by [`crate::io`], built-in meshes made by [`crate::geometry::builtin_mesh`]), and the
//! assembly of a [`crate::scene::Scene`] from them ([`load_file`]).
//!
//! Assembly decides what a render needs: triangle and analytic BVHs are built
//! only for the primitives present, area sampling tables only for emissive
//! meshes, and light sampling is skipped when there is nothing to sample.

mod builder;
mod cache;
mod instance;
mod spectral;
pub mod xml;

pub use crate::sampling::SamplerKind;
pub use builder::{load_file, load_file_unprepared, load_frame, load_str, LoadedScene};
pub use cache::{CacheCounters, SceneCache};
