//! Files in and out, in one place: meshes ([`ply`], [`obj`], into
//! [`MeshData`]), images ([`image`]: textures in, film EXR and PNG out) and
//! the one atomic file writer every writer uses ([`write_atomically`]).
//!
//! This layer sits low: it uses only `math` and `diagnostic`, and knows
//! nothing of scenes; the loader and the film call it.

pub mod atomic;
pub mod image;
pub(crate) mod mesh;
pub mod obj;
pub mod ply;

pub use atomic::write_atomically;
pub use mesh::MeshData;
