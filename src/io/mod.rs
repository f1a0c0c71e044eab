//! Files in and out, in one place: meshes ([`ply`] read and written,
//! [`obj`] and Mitsuba's [`serialized`] read, into [`MeshData`]), texture
//! images ([`image`]), the one atomic file writer every writer of the
//! library uses ([`write_atomically`]), the check of a command's output
//! paths before it starts ([`output_plan`]), and the memory budget and
//! bounded input files every reader uses ([`limits`]).
//!
//! This layer sits low: it uses only `math` and `diagnostic`, and knows
//! nothing of scenes; the loader, the film and radiosity call it. (The
//! film's EXR and PNG files stay in `film/io.rs`: they are written from
//! `film::RgbImage`, a type above this layer, through [`write_atomically`].)

pub mod atomic;
pub mod image;
pub mod limits;
pub(crate) mod mesh;
pub mod obj;
pub mod output_plan;
pub mod ply;
pub mod serialized;

pub use atomic::write_atomically;
pub use mesh::{MeshAttribute, MeshData};
