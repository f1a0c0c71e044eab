//! # penumbra
//!
//! A physically based Monte Carlo path tracer that reads Mitsuba 3 scenes.
//! It estimates the rendering equation
//!
//! L_o(x, ω_o) = L_e(x, ω_o) + ∫_Ω f(x, ω_i, ω_o) L_i(x, ω_i) cos θ_i dω_i
//!
//! by path tracing with next-event estimation and multiple importance
//! sampling; beside it, [`radiosity`] solves the diffuse finite-element
//! problem. Layers point down: `math` (with `params`, the interface plugins
//! read their parameters through) → `sampling`, `geometry`, `texture` →
//! `bsdf`, `light`, `accel` → `scene` → `radiosity` → `integrator` →
//! `loader`, `render`, `film` → the CLI in `main.rs` (`film` itself needs
//! only `math`; `radiosity` uses its sRGB encoding for the PLY export).

pub mod accel;
pub mod bsdf;
pub mod diagnostic;
pub mod film;
pub mod geometry;
pub mod integrator;
pub mod io;
pub mod light;
pub mod loader;
pub mod math;
pub mod params;
pub mod radiosity;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod stats;
pub mod texture;
