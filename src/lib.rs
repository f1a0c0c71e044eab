//! # penumbra
//!
//! A physically based Monte Carlo path tracer that reads Mitsuba 3 scenes.
//! It estimates the rendering equation
//!
//! L_o(x, ω_o) = L_e(x, ω_o) + ∫_Ω f(x, ω_i, ω_o) L_i(x, ω_i) cos θ_i dω_i
//!
//! by path tracing with next-event estimation and multiple importance
//! sampling; beside it, [`radiosity`] solves the diffuse finite-element
//! problem. Layers point down (nothing outside `#[cfg(test)]` imports
//! upward): `math`, `spectrum` (spectra and their conversion to RGB, as
//! Mitsuba's RGB variants do it), `diagnostic` → `properties` (a plugin's parameters as
//! parsed, Mitsuba's `Properties`) and `params` (the interface BSDFs and
//! textures read them through), `io` (file formats: PLY, OBJ, images, atomic
//! writes) → `sampling`, `geometry`, `texture` → `bsdf`, `light`, `accel` →
//! `scene` → `radiosity` → `integrator` → `loader` (the XML parser and the
//! table from plugin names to each plugin's `from_props`), `film`, `render`
//! → the CLI in `main.rs`.

pub mod accel;
pub mod bsdf;
pub mod diagnostic;
pub mod film;
pub mod geometry;
pub mod integrator;
pub mod interrupt;
pub mod io;
pub mod light;
pub mod loader;
pub mod math;
pub mod params;
pub mod properties;
pub mod radiosity;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod spectrum;
pub mod stats;
pub mod texture;
