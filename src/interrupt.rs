//! Ctrl-C: what an interruption stops and what it keeps, by phase.
//!
//! The command line's signal handler asks [`phase`] what is running and
//! calls [`request`]; long computations poll [`requested`] (one relaxed
//! atomic load per batch of work, never per sample):
//!
//! | phase | on Ctrl-C | kept |
//! |---|---|---|
//! | [`Phase::Loading`] (parsing, meshes, BVH build, writing) | the handler exits at once, status 130 | nothing (nothing renderable exists yet) |
//! | [`Phase::Solving`] (a radiosity solve) | the solve stops after the shots or sweep in flight and takes the request ([`take`]) | the solution so far, which the views (or the render) then display |
//! | [`Phase::Rendering`] | each tile stops after its sample round in flight (about a thousand samples) | every sample done; the image and the render state are written |
//!
//! A second Ctrl-C while a request is pending exits at once. [`happened`]
//! stays true once any interruption was requested: the command then ends
//! with status 130 after writing what it kept.

use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};

/// What the process is doing, for the signal handler.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Anything that keeps nothing when stopped: exit at once.
    Loading = 0,
    /// A radiosity solve: stop it and keep the solution so far.
    Solving = 1,
    /// Rendering: stop after the sample rounds in flight, keep the samples.
    Rendering = 2,
}

static PHASE: AtomicU8 = AtomicU8::new(Phase::Loading as u8);
static PENDING: AtomicBool = AtomicBool::new(false);
static HAPPENED: AtomicBool = AtomicBool::new(false);

/// The phase running now.
pub fn phase() -> Phase {
    match PHASE.load(Ordering::SeqCst) {
        1 => Phase::Solving,
        2 => Phase::Rendering,
        _ => Phase::Loading,
    }
}

/// Restores the phase that was running before [`enter`] when dropped.
#[must_use = "the phase ends when the guard is dropped"]
pub struct PhaseGuard(u8);

impl Drop for PhaseGuard {
    fn drop(&mut self) {
        PHASE.store(self.0, Ordering::SeqCst);
    }
}

/// Enters `phase` until the guard is dropped.
pub fn enter(phase: Phase) -> PhaseGuard {
    PhaseGuard(PHASE.swap(phase as u8, Ordering::SeqCst))
}

/// Records a Ctrl-C; returns true when one was already pending (the
/// second: the caller exits at once).
pub fn request() -> bool {
    HAPPENED.store(true, Ordering::SeqCst);
    PENDING.swap(true, Ordering::SeqCst)
}

/// The flag a render polls ([`crate::render::Control::cancel`]).
pub fn flag() -> &'static AtomicBool {
    &PENDING
}

/// True while a request is pending (a relaxed load: poll it per batch).
#[inline]
pub fn requested() -> bool {
    PENDING.load(Ordering::Relaxed)
}

/// Takes a pending request (true if there was one): the solve that stopped
/// for it has honoured it, and what follows runs on.
pub fn take() -> bool {
    PENDING.swap(false, Ordering::SeqCst)
}

/// True once any interruption was requested in this process.
pub fn happened() -> bool {
    HAPPENED.load(Ordering::SeqCst)
}
