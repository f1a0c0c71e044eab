//! Rendering a film: tiles in parallel, deterministic seeding, progress.
//!
//! Each pixel sample draws its random numbers from a sampler positioned on
//! (scene seed, pixel, sample index), and each pixel's samples are added in
//! index order, so the image is the same bit for bit for any thread count and
//! tiling. A pass brings every pixel up to a target sample count, rendering
//! each pixel's samples [its count, target): a render can be continued
//! (progressive rendering, after an interruption, from a checkpoint) without
//! restarting, and the result equals the uninterrupted render bit for bit.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use glam::{UVec2, Vec2};
use rayon::prelude::*;

pub mod adaptive;
pub mod merge;
pub mod radiosity_session;
pub mod sequence;
pub mod session;

use crate::diagnostic::Diagnostic;
use crate::film::{Film, PixelStats, ReconstructionFilter, RgbImage, SplatSums, SquareSums};
use crate::integrator::{AovEstimator, Integrator, TilePlace};
use crate::loader::LoadedScene;
use crate::math::{is_finite_rgb, Rgb};
use crate::sampling::{IndependentSampler, Sampler, SamplerKind, SobolSampler};
use crate::scene::{GeneralKernel, Kernel, KernelChoice, LambertPhongKernel, RenderColor, Scene};
use crate::spectrum::Spectral4;

/// Edge length of a square tile in pixels.
pub const TILE_SIZE: u32 = 16;

/// Samples a tile renders between two looks at the cancel flag (at least one
/// per pixel; a full 16×16 tile: 16 spp per round, so renders of up to
/// 16 spp run one round as before): tens of milliseconds of work in ordinary
/// scenes, so Ctrl-C is honoured well within a second even on a one-tile
/// film at 65536 spp.
pub const ROUND_SAMPLES: u64 = 4096;

/// What a pass did.
#[derive(Clone, Copy, Debug, Default)]
pub struct PassStats {
    /// Camera paths traced.
    pub paths: u64,
    /// Rays traced (camera, bounce and shadow rays).
    pub rays: u64,
    /// Wall time.
    pub time: Duration,
    /// The pass was cancelled before every tile was done.
    pub cancelled: bool,
}

impl std::ops::AddAssign for PassStats {
    fn add_assign(&mut self, o: Self) {
        self.paths += o.paths;
        self.rays += o.rays;
        self.time += o.time;
        self.cancelled |= o.cancelled;
    }
}

/// Called after each finished tile with the number of pixel samples it added.
pub trait Progress: Sync {
    /// `samples` pixel samples are done.
    fn advance(&self, samples: u64);
}

impl Progress for () {
    fn advance(&self, _: u64) {}
}

/// A periodic snapshot of the film during a render (`--checkpoint`).
pub struct Checkpoint<'a> {
    /// Time between snapshots.
    pub interval: Duration,
    /// Writes a snapshot (called from a worker thread between tiles).
    pub write: &'a (dyn Fn(&Film) + Sync),
    last: std::sync::Mutex<Instant>,
}

impl<'a> Checkpoint<'a> {
    /// Snapshots every `interval`, starting one interval from now.
    pub fn new(interval: Duration, write: &'a (dyn Fn(&Film) + Sync)) -> Self {
        Self { interval, write, last: std::sync::Mutex::new(Instant::now()) }
    }

    fn due(&self) -> bool {
        match self.last.lock() {
            Ok(mut last) if last.elapsed() >= self.interval => {
                *last = Instant::now();
                true
            }
            _ => false,
        }
    }
}

/// What a caller can do to a running render: watch it, stop it, snapshot it.
#[derive(Clone, Copy)]
pub struct Control<'a> {
    /// Told about finished tiles.
    pub progress: &'a dyn Progress,
    /// When it becomes true, tiles not yet started are skipped.
    pub cancel: &'a AtomicBool,
    /// Periodic snapshots.
    pub checkpoint: Option<&'a Checkpoint<'a>>,
}

static NEVER: AtomicBool = AtomicBool::new(false);
static QUIET: () = ();

impl Default for Control<'_> {
    fn default() -> Self {
        Self { progress: &QUIET, cancel: &NEVER, checkpoint: None }
    }
}

/// The tiles of a film, row-major: (x0, y0, x1, y1).
fn tiles(width: u32, height: u32) -> Vec<(u32, u32, u32, u32)> {
    let mut out = Vec::new();
    for y0 in (0..height).step_by(TILE_SIZE as usize) {
        for x0 in (0..width).step_by(TILE_SIZE as usize) {
            out.push((x0, y0, (x0 + TILE_SIZE).min(width), (y0 + TILE_SIZE).min(height)));
        }
    }
    out
}

/// Renders samples until every pixel of `film` has `target` of them (sample
/// indices `film.first_sample + count` on, at the film's pixels of the
/// sensor image). Each
/// finished tile is written into the film at once, so a cancelled pass keeps
/// every finished tile, and checkpoints see the progress. When
/// `control.cancel` becomes true, tiles not yet started are skipped and
/// started ones stop after their round of [`ROUND_SAMPLES`] in flight; their
/// pixels keep fewer samples, and the film's per-pixel counts say so.
pub fn render_pass(
    scene: &Scene,
    integrator: &Integrator,
    sampler: SamplerKind,
    seed: u64,
    film: &mut Film,
    target: u64,
    control: Control,
) -> PassStats {
    let pass = Pass { scene, integrator, target, control };
    render_pass_in(scene.kernel_choice(), pass, sampler, seed, film)
}

/// [`render_pass`] of `pass` in the render kernel `kernel`
/// ([`crate::scene::Kernel`]), which must admit the scene:
/// [`Scene::kernel_choice`] or [`KernelChoice::General`] (the same image
/// bit for bit). A specialized kernel runs only the `path` integrator into
/// a box-filtered film without AOVs; anything else runs in the general
/// kernel.
fn render_pass_in(kernel: KernelChoice, pass: Pass, sampler: SamplerKind, seed: u64, film: &mut Film) -> PassStats {
    if pass.scene.is_spectral() {
        return render_spectral(pass, sampler, seed, film);
    }
    let specialized = matches!(pass.integrator, Integrator::Path(_)) && film.rfilter.is_box();
    let kernel = if specialized { kernel } else { KernelChoice::General };
    // A film with extra channels takes the integrator's AOVs (a loop of its
    // own: films without them pay nothing for it).
    match (sampler, film.aovs.channels() > 0) {
        (SamplerKind::Independent, false) => render_plain(kernel, pass, IndependentSampler::new(seed), film),
        (SamplerKind::LowDiscrepancy, false) => render_plain(kernel, pass, SobolSampler::new(seed), film),
        (SamplerKind::Independent, true) => render_pass_with::<_, true>(pass, IndependentSampler::new(seed), film),
        (SamplerKind::LowDiscrepancy, true) => render_pass_with::<_, true>(pass, SobolSampler::new(seed), film),
    }
}

/// A pass without AOVs in `kernel` (a box filter for the specialized ones):
/// one instantiation of the render loop per kernel.
fn render_plain<S: Sampler + Clone + Sync>(kernel: KernelChoice, pass: Pass, sampler: S, film: &mut Film) -> PassStats {
    let none = |_| NoSplats;
    match kernel {
        KernelChoice::General => render_pass_with::<_, false>(pass, sampler, film),
        KernelChoice::LambertPhong { two_sided: false, area_lights: false } => {
            render_tiles::<_, _, LambertPhongKernel<false, false>, Rgb, false>(pass, sampler, film, none)
        }
        KernelChoice::LambertPhong { two_sided: false, area_lights: true } => {
            render_tiles::<_, _, LambertPhongKernel<false, true>, Rgb, false>(pass, sampler, film, none)
        }
        KernelChoice::LambertPhong { two_sided: true, area_lights: false } => {
            render_tiles::<_, _, LambertPhongKernel<true, false>, Rgb, false>(pass, sampler, film, none)
        }
        KernelChoice::LambertPhong { two_sided: true, area_lights: true } => {
            render_tiles::<_, _, LambertPhongKernel<true, true>, Rgb, false>(pass, sampler, film, none)
        }
    }
}

/// What every tile of a pass needs besides its sampler and film.
#[derive(Clone, Copy)]
struct Pass<'a> {
    scene: &'a Scene,
    integrator: &'a Integrator,
    /// Samples every pixel is to have.
    target: u64,
    control: Control<'a>,
}

/// [`render_pass`] for one sampler type (monomorphized: no dispatch per
/// sample), for the box filter or another one, with the film's extra
/// channels when `AOVS`.
fn render_pass_with<S: Sampler + Clone + Sync, const AOVS: bool>(pass: Pass, sampler: S, film: &mut Film) -> PassStats {
    match film.rfilter.is_box() {
        true => render_tiles::<_, _, GeneralKernel, Rgb, AOVS>(pass, sampler, film, |_| NoSplats),
        false => {
            let (filter, size) = (film.rfilter, (film.width, film.height));
            render_tiles::<_, _, GeneralKernel, Rgb, AOVS>(pass, sampler, film, |tile| {
                TileSplats::new(filter, tile, size)
            })
        }
    }
}

/// [`render_pass`] in spectral mode ([`crate::scene::RenderColor`] for
/// [`Spectral4`]): the general kernel, the film's filter, the AOVs of
/// `moment` and `aov` when the film has them.
fn render_spectral(pass: Pass, sampler: SamplerKind, seed: u64, film: &mut Film) -> PassStats {
    fn with<S: Sampler + Clone + Sync, const AOVS: bool>(pass: Pass, sampler: S, film: &mut Film) -> PassStats {
        match film.rfilter.is_box() {
            true => render_tiles::<_, _, GeneralKernel, Spectral4, AOVS>(pass, sampler, film, |_| NoSplats),
            false => {
                let (filter, size) = (film.rfilter, (film.width, film.height));
                let splats = |tile| TileSplats::new(filter, tile, size);
                render_tiles::<_, _, GeneralKernel, Spectral4, AOVS>(pass, sampler, film, splats)
            }
        }
    }
    match (sampler, film.aovs.channels() > 0) {
        (SamplerKind::Independent, false) => with::<_, false>(pass, IndependentSampler::new(seed), film),
        (SamplerKind::LowDiscrepancy, false) => with::<_, false>(pass, SobolSampler::new(seed), film),
        (SamplerKind::Independent, true) => with::<_, true>(pass, IndependentSampler::new(seed), film),
        (SamplerKind::LowDiscrepancy, true) => with::<_, true>(pass, SobolSampler::new(seed), film),
    }
}

/// Where a tile's samples go beside their own pixel's statistics.
trait Splats {
    /// A sample of value `value` at film position `position`.
    fn put(&mut self, position: Vec2, value: Rgb);
    /// Adds what the tile splatted to the film.
    fn commit(self, film: &mut Film);
}

/// The box filter: each sample only in its own pixel.
struct NoSplats;

impl Splats for NoSplats {
    #[inline(always)]
    fn put(&mut self, _: Vec2, _: Rgb) {}
    #[inline(always)]
    fn commit(self, _: &mut Film) {}
}

/// A tile's filtered sums over the pixels its samples reach: the tile grown
/// by the filter's reach on each side, clipped to the film. Added to the
/// film's sums when the tile is done (exact integer sums: the film's do not
/// depend on the order of tiles, so neither on the thread count).
struct TileSplats {
    filter: ReconstructionFilter,
    /// The pixels reached, in film coordinates (x0, y0, x1, y1).
    rect: (u32, u32, u32, u32),
    sums: Vec<SplatSums>,
    weights_x: Vec<f32>,
    weights_y: Vec<f32>,
}

impl TileSplats {
    fn new(filter: ReconstructionFilter, (x0, y0, x1, y1): (u32, u32, u32, u32), (width, height): (u32, u32)) -> Self {
        // A sample in pixel x reaches pixels down to ⌈x − ½ − r⌉ ≥ x − ⌊r + ½⌋, up
        // to x + ⌊r + ½⌋; one more for a position rounded up to the next pixel.
        let reach = (filter.radius() + 0.5).floor() as u32 + 1;
        let rect =
            (x0.saturating_sub(reach), y0.saturating_sub(reach), (x1 + reach).min(width), (y1 + reach).min(height));
        let area = ((rect.2 - rect.0) * (rect.3 - rect.1)) as usize;
        let footprint = filter.max_footprint();
        Self {
            filter,
            rect,
            sums: vec![SplatSums::default(); area],
            weights_x: vec![0.0; footprint],
            weights_y: vec![0.0; footprint],
        }
    }
}

impl Splats for TileSplats {
    #[inline]
    fn put(&mut self, position: Vec2, value: Rgb) {
        let (x0, y0, x1, y1) = self.rect;
        let (first_x, weights_x) = self.filter.axis_weights(position.x, x0..x1, &mut self.weights_x);
        let (first_y, weights_y) = self.filter.axis_weights(position.y, y0..y1, &mut self.weights_y);
        let width = (x1 - x0) as usize;
        for (j, &wy) in weights_y.iter().enumerate() {
            let row = (first_y - y0) as usize + j;
            let start = row * width + (first_x - x0) as usize;
            for (sums, &wx) in self.sums[start..start + weights_x.len()].iter_mut().zip(weights_x) {
                sums.add(value, wx * wy);
            }
        }
    }

    fn commit(self, film: &mut Film) {
        let (x0, y0, x1, y1) = self.rect;
        let mut sums = self.sums.iter();
        for y in y0..y1 {
            for x in x0..x1 {
                if let Some(s) = sums.next() {
                    film.splats[(y * film.width + x) as usize].merge(s);
                }
            }
        }
    }
}

/// The tiles of [`render_pass`]; `new_splats` gives each tile the place its
/// samples are splatted to; with `AOVS`, the integrator's extra channels are
/// summed per pixel (box-filtered: the samples taken in the pixel); the
/// radiance is estimated in kernel `K`.
fn render_tiles<S: Sampler + Clone + Sync, P: Splats, K: Kernel, C: RenderColor, const AOVS: bool>(
    pass: Pass,
    sampler: S,
    film: &mut Film,
    new_splats: impl Fn((u32, u32, u32, u32)) -> P + Sync,
) -> PassStats {
    let Pass { scene, integrator, target, control } = pass;
    let start = Instant::now();
    let width = film.width;
    let ([origin_x, origin_y], first_sample) = (film.origin, film.first_sample);
    let tile_list = tiles(film.width, film.height);
    let channels = film.aovs.channels();
    let reuse = if AOVS || C::SPECTRAL { None } else { integrator.path_reuse::<K>() };
    // Adaptive sampling where it fits (the `path` integrator's documentation):
    // the pilot of the whole pass first.
    let adaptive = match (AOVS || !film.rfilter.is_box() || first_sample != 0, integrator.adaptive()) {
        (false, Some(settings)) if adaptive::fits(&film.pixels, target) => {
            let trace = |sampler: &mut S, rays: &mut u64, pixel: UVec2, index: u64| {
                sampler.start_sample(pixel, index);
                let offset = sampler.next_2d();
                let ray = scene.camera.sample_ray(pixel.as_vec2() + offset, sampler);
                match C::SPECTRAL {
                    true => integrator.li_spectral::<S, C>(scene, ray, sampler, rays),
                    false => integrator.li_in::<K, S>(scene, ray, sampler, rays),
                }
            };
            let rect = (origin_x, origin_y, origin_x + film.width, origin_y + film.height);
            let counts: Vec<u64> = film.pixels.iter().map(|p| p.count).collect();
            let sensor = (scene.camera.width(), scene.camera.height());
            let squares = !film.squares.is_empty();
            adaptive::Plan::new(settings, target, rect, sensor, &counts, squares, &sampler, trace)
                .map(|plan| (plan, trace))
        }
        _ => None,
    };
    let shared = std::sync::Mutex::new(std::mem::replace(film, Film::new(0, 0)));
    let counts: Vec<(u64, u64, bool)> = tile_list
        .par_iter()
        .map(|&(x0, y0, x1, y1)| {
            if control.cancel.load(Ordering::Relaxed) {
                return (0, 0, true);
            }
            let tile_pixels = || (y0..y1).flat_map(|y| (x0..x1).map(move |x| (y * width + x) as usize));
            let (mut pixels, mut squares, mut aov_sums): (Vec<PixelStats>, Vec<SquareSums>, Vec<f64>) = {
                let Ok(f) = shared.lock() else { return (0, 0, true) };
                let sums = match AOVS {
                    true => {
                        tile_pixels().flat_map(|i| &f.aovs.sums[i * channels..(i + 1) * channels]).copied().collect()
                    }
                    false => Vec::new(),
                };
                let squares = match f.squares.is_empty() {
                    true => Vec::new(),
                    false => tile_pixels().map(|i| f.squares[i]).collect(),
                };
                (tile_pixels().map(|i| f.pixel_stats(i)).collect(), squares, sums)
            };
            let mut aovs = vec![0.0f32; channels];
            let mut sampler = sampler.clone();
            let mut splats = new_splats((x0, y0, x1, y1));
            let (mut rays, mut paths, mut rejected) = (0u64, 0u64, 0u64);
            // Rounds of about ROUND_SAMPLES samples, each pixel's samples in
            // index order: a cancel is seen after the round in flight, and a
            // cancelled tile keeps its rounds (the pixel counts say how many).
            let per_round = (ROUND_SAMPLES / pixels.len().max(1) as u64).max(1);
            let mut round_end = pixels.iter().map(|p| p.count).min().unwrap_or(target);
            let mut cancelled = false;
            if let Some((plan, trace)) = &adaptive {
                // The tile's later samples; the rounds below find every pixel done.
                let sample = |pixel, index| trace(&mut sampler, &mut rays, pixel, index);
                let tile = (x0, y0, x1, y1);
                let (cancel, progress) = (control.cancel, control.progress);
                (paths, rejected, cancelled) =
                    plan.render_tile(tile, &mut pixels, &mut squares, sample, cancel, progress);
                round_end = target;
            }
            while round_end < target && !cancelled {
                round_end = round_end.saturating_add(per_round).min(target);
                let round_start_paths = paths;
                if let Some(reuse) = reuse {
                    // Path reuse renders the round; the loop below then finds every pixel done.
                    let counts: Vec<u64> = pixels.iter().map(|p| p.count).collect();
                    let place = TilePlace { rect: (x0, y0, x1, y1), origin: [origin_x, origin_y], first_sample };
                    let add = |k: usize, value: Rgb| {
                        let finite = is_finite_rgb(value);
                        rejected += !finite as u64;
                        let value = if finite { value } else { Rgb::ZERO };
                        pixels[k].add(value);
                        if let Some(squares) = squares.get_mut(k) {
                            squares.add_repeated(value, 1);
                        }
                        paths += 1;
                    };
                    rays += reuse.render_round::<K, S>(scene, &mut sampler, place, &counts, round_end, add);
                }
                let mut k = 0;
                for y in y0..y1 {
                    for x in x0..x1 {
                        let pixel = &mut pixels[k];
                        k += 1;
                        let (image_x, image_y) = (origin_x + x, origin_y + y);
                        for index in pixel.count..round_end {
                            sampler.start_sample(UVec2::new(image_x, image_y), first_sample + index);
                            let offset = sampler.next_2d();
                            let ray = scene
                                .camera
                                .sample_ray(Vec2::new(image_x as f32, image_y as f32) + offset, &mut sampler);
                            let mut value = match AOVS {
                                true => {
                                    let value = match C::SPECTRAL {
                                        true => integrator.sample_spectral::<S, C>(
                                            scene,
                                            ray,
                                            &mut sampler,
                                            &mut rays,
                                            &mut aovs,
                                        ),
                                        false => integrator.sample(scene, ray, &mut sampler, &mut rays, &mut aovs),
                                    };
                                    let sums = &mut aov_sums[(k - 1) * channels..k * channels];
                                    for (sum, &v) in sums.iter_mut().zip(&aovs) {
                                        *sum += if v.is_finite() { v as f64 } else { 0.0 };
                                    }
                                    value
                                }
                                false if C::SPECTRAL => {
                                    integrator.li_spectral::<S, C>(scene, ray, &mut sampler, &mut rays)
                                }
                                false => integrator.li_in::<K, S>(scene, ray, &mut sampler, &mut rays),
                            };
                            if !is_finite_rgb(value) {
                                value = Rgb::ZERO;
                                rejected += 1;
                            }
                            pixel.add(value);
                            if let Some(squares) = squares.get_mut(k - 1) {
                                squares.add_repeated(value, 1);
                            }
                            splats.put(Vec2::new(x as f32, y as f32) + offset, value);
                            paths += 1;
                        }
                    }
                }
                control.progress.advance(paths - round_start_paths);
                cancelled = round_end < target && control.cancel.load(Ordering::Relaxed);
            }
            if let Ok(mut f) = shared.lock() {
                if AOVS {
                    for (t, i) in tile_pixels().enumerate() {
                        f.aovs.sums[i * channels..(i + 1) * channels]
                            .copy_from_slice(&aov_sums[t * channels..(t + 1) * channels]);
                    }
                }
                let (mut it, mut squares) = (pixels.into_iter(), squares.into_iter());
                for y in y0..y1 {
                    for x in x0..x1 {
                        let i = (y * width + x) as usize;
                        if let Some(p) = it.next() {
                            f.set_pixel_stats(i, p);
                        }
                        if let Some(q) = squares.next() {
                            f.squares[i] = q;
                        }
                    }
                }
                splats.commit(&mut f);
                f.rejected_samples += rejected;
                if let Some(c) = control.checkpoint {
                    if c.due() {
                        (c.write)(&f);
                    }
                }
            }
            (rays, paths, cancelled)
        })
        .collect();
    *film = shared.into_inner().unwrap_or_else(|poisoned| poisoned.into_inner());
    let mut pass = PassStats::default();
    for (rays, paths, cancelled) in counts {
        pass.rays += rays;
        pass.paths += paths;
        pass.cancelled |= cancelled;
    }
    if let Some((plan, _)) = &adaptive {
        (pass.paths, pass.rays) = (pass.paths + plan.paths, pass.rays + plan.rays);
        film.rejected_samples += plan.rejected;
    }
    pass.time = start.elapsed();
    pass
}

/// Worker threads per core at most: [`thread_pool`] caps a requested count
/// at this many times the cores. Rendering is compute-bound and its tiles
/// are balanced across the threads, so threads beyond the cores add only
/// switching; a few times the cores still lets a user oversubscribe (to
/// hide stalls, or where the reported cores undercount a CPU quota). Every
/// thread costs a stack and its tile buffers and is started before the
/// first sample: `--threads 10000` on a 32² image took over a minute. The
/// image does not depend on the count, so the cap changes only the time.
pub const MAX_THREADS_PER_CORE: usize = 4;

/// The most worker threads a pool gets ([`MAX_THREADS_PER_CORE`] × cores).
pub fn max_threads() -> usize {
    MAX_THREADS_PER_CORE * std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The warning for a requested thread count that [`thread_pool`] caps.
pub fn thread_cap_warning(threads: Option<usize>) -> Option<String> {
    let (requested, max) = (threads?, max_threads());
    (requested > max).then(|| {
        format!(
            "--threads {requested}: using {max} threads ({MAX_THREADS_PER_CORE} per core; more only add overhead, \
             and the image does not depend on the count)"
        )
    })
}

/// A pool of `threads` worker threads (default: one per core; at most
/// [`max_threads`]). Images do not depend on the count.
pub fn thread_pool(threads: Option<usize>) -> crate::diagnostic::Result<rayon::ThreadPool> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n.clamp(1, max_threads()));
    }
    builder.build().map_err(|e| Diagnostic::new(format!("cannot start worker threads: {e}")))
}

/// Checks that a reference image has the render's size.
pub fn check_reference_size(reference: &RgbImage, width: u32, height: u32) -> crate::diagnostic::Result<()> {
    match (reference.width, reference.height) == (width, height) {
        true => Ok(()),
        false => Err(Diagnostic::new(format!(
            "the reference is {}×{}, the render {width}×{height}",
            reference.width, reference.height
        ))),
    }
}

/// Renders `spp` samples per pixel of a loaded scene with `sampler` into a
/// new film of the scene's reconstruction filter ([`LoadedScene::film`]),
/// with its variance ([`Film::with_variance`]).
pub fn render_loaded(loaded: &LoadedScene, sampler: SamplerKind, seed: u64, spp: u32) -> (Film, PassStats) {
    let camera = &loaded.scene.camera;
    let mut film = loaded
        .film(crate::film::PixelRect::full(camera.width(), camera.height()), 0)
        .with_aovs(loaded.integrator.aov_names())
        .with_variance();
    let stats =
        render_pass(&loaded.scene, &loaded.integrator, sampler, seed, &mut film, spp as u64, Control::default());
    (film, stats)
}

/// Renders `spp` samples per pixel into a new box-filtered film
/// ([`Film::new`], with its variance) with the independent sampler (for the
/// scene file's reconstruction filter, see [`render_loaded`]).
pub fn render(scene: &Scene, integrator: &Integrator, seed: u64, spp: u32) -> (Film, PassStats) {
    render_with(scene, integrator, SamplerKind::Independent, seed, spp)
}

/// Renders `spp` samples per pixel into a new box-filtered film with
/// `sampler`, with its variance ([`Film::with_variance`]).
pub fn render_with(
    scene: &Scene,
    integrator: &Integrator,
    sampler: SamplerKind,
    seed: u64,
    spp: u32,
) -> (Film, PassStats) {
    let mut film =
        Film::new(scene.camera.width(), scene.camera.height()).with_aovs(integrator.aov_names()).with_variance();
    let stats = render_pass(scene, integrator, sampler, seed, &mut film, spp as u64, Control::default());
    (film, stats)
}

/// How a progressive render proceeds.
#[derive(Clone, Copy, Debug)]
pub struct ProgressiveOptions {
    /// Stop at this many samples per pixel.
    pub max_spp: u64,
    /// Stop when this much render time is spent (the last pass is sized to fit).
    pub time_budget: Option<Duration>,
    /// Pass boundaries at 1, 2, 4, … spp (for convergence curves); otherwise
    /// one pass, or budget-sized passes.
    pub doubling: bool,
}

/// One point of a convergence curve.
#[derive(Clone, Debug)]
pub struct ConvergencePoint {
    /// Samples per pixel so far.
    pub spp: u64,
    /// Render wall time so far (passes only, not the error computation).
    pub seconds: f64,
    /// Error against the reference, when one is given.
    pub metrics: Option<crate::stats::compare::ImageMetrics>,
}

/// Renders in passes that add samples to `film` (never restarting), and
/// after each pass measures the error of the image so far against
/// `reference`. Returns the accumulated statistics and the curve.
#[allow(clippy::too_many_arguments)]
pub fn render_progressive(
    scene: &Scene,
    integrator: &Integrator,
    sampler: SamplerKind,
    seed: u64,
    film: &mut Film,
    options: ProgressiveOptions,
    reference: Option<&RgbImage>,
    control: Control,
) -> (PassStats, Vec<ConvergencePoint>) {
    let mut total = PassStats::default();
    let mut curve = Vec::new();
    let mut done = film.min_samples();
    while done < options.max_spp && !control.cancel.load(Ordering::Relaxed) {
        let mut next = if options.doubling { (2 * done).max(1) } else { options.max_spp };
        if let Some(budget) = options.time_budget {
            let elapsed = total.time.as_secs_f64();
            let remaining = budget.as_secs_f64() - elapsed;
            if remaining <= 0.0 {
                break;
            }
            if done > 0 {
                let per_spp = elapsed / done as f64;
                let affordable = (remaining / per_spp).floor() as u64;
                if affordable == 0 {
                    break;
                }
                next = next.min(done + affordable);
            } else {
                next = 1;
            }
        }
        let next = next.min(options.max_spp);
        let pass = render_pass(scene, integrator, sampler, seed, film, next, control);
        total += pass;
        if pass.cancelled {
            break;
        }
        done = next;
        let metrics = reference.and_then(|r| crate::stats::compare::metrics(&film.image(), r).ok());
        curve.push(ConvergencePoint { spp: done, seconds: total.time.as_secs_f64(), metrics });
    }
    (total, curve)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small lit box: a diffuse floor, a Phong sphere (`twosided` where
    /// `two_sided`), a diffuse wall seen from behind
    /// (`twosided` too), a rectangular area light, and a constant sky where
    /// `sky`; path reuse off (it runs in the specialized kernels only).
    fn scene(two_sided: bool, sky: bool) -> LoadedScene {
        let wrap = |bsdf: &str| match two_sided {
            true => format!(r#"<bsdf type="twosided">{bsdf}</bsdf>"#),
            false => bsdf.to_owned(),
        };
        let phong = wrap(
            r#"<bsdf type="phong"><rgb name="diffuse_reflectance" value="0.3, 0.4, 0.5"/>
               <rgb name="specular_reflectance" value="0.4"/><float name="exponent" value="30"/></bsdf>"#,
        );
        let wall = wrap(r#"<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.6, 0.5"/></bsdf>"#);
        let sky = if sky { r#"<emitter type="constant"><rgb name="radiance" value="0.2"/></emitter>"# } else { "" };
        let xml = format!(
            r#"<scene version="3.0.0">{sky}
            <integrator type="path"><integer name="reuse" value="1"/></integrator>
            <sensor type="perspective"><float name="fov" value="50"/>
                <transform name="to_world"><lookat origin="0, 1, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="12"/><integer name="height" value="10"/>
                <rfilter type="box"/></film></sensor>
            <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/>
                <translate y="-1"/></transform><bsdf type="diffuse"/></shape>
            <shape type="rectangle"><transform name="to_world"><rotate y="1" angle="150"/><scale value="2"/>
                <translate z="-1.5"/></transform>{wall}</shape>
            <shape type="sphere"><float name="radius" value="0.6"/>{phong}</shape>
            <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="90"/><scale value="0.5"/>
                <translate y="2"/></transform><emitter type="area"><rgb name="radiance" value="8, 7, 6"/></emitter>
            </shape></scene>"#
        );
        crate::loader::load_str(&xml, std::path::Path::new("kernel-test.xml"), &[]).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The pixel statistics (exact sums S₁ and S₂ of every sample) of a
    /// render of `loaded` in `kernel`.
    fn render_in(kernel: KernelChoice, loaded: &LoadedScene, sampler: SamplerKind) -> Vec<PixelStats> {
        let scene = &loaded.scene;
        let mut film = Film::new(scene.camera.width(), scene.camera.height());
        let pass = Pass { scene, integrator: &loaded.integrator, target: 24, control: Control::default() };
        render_pass_in(kernel, pass, sampler, 7, &mut film);
        film.pixels
    }

    /// Each Lambert/Phong kernel (two-sided or not, area lights only or
    /// with a sky) is the scene's choice and renders the general kernel's
    /// image bit for bit, with both samplers; the images are lit and differ
    /// between the scenes (so the kernels' differences were exercised).
    #[test]
    fn specialized_kernels_render_the_general_kernels_images() {
        let mut images = Vec::new();
        for (two_sided, sky) in [(false, false), (false, true), (true, false), (true, true)] {
            let loaded = scene(two_sided, sky);
            let choice = loaded.scene.kernel_choice();
            assert_eq!(choice, KernelChoice::LambertPhong { two_sided, area_lights: !sky });
            for sampler in [SamplerKind::Independent, SamplerKind::LowDiscrepancy] {
                let general = render_in(KernelChoice::General, &loaded, sampler);
                let specialized = render_in(choice, &loaded, sampler);
                assert!(general == specialized, "{choice:?} with {sampler:?} differs from the general kernel");
                images.push(general);
            }
        }
        assert!(images.iter().all(|pixels| pixels.iter().all(|p| p.count == 24)));
        for (i, a) in images.iter().enumerate() {
            assert!(a.iter().any(|p| p.value().max_element() > 0.0), "image {i} is black");
            assert!(images[..i].iter().all(|b| a != b), "image {i} repeats an earlier one");
        }
    }

    /// Scenes with anything beyond constant Lambert/Phong materials take the
    /// general kernel; textured or non-area emitters keep the Lambert/Phong
    /// kernel without its area-light specialization.
    #[test]
    fn kernel_choice_follows_what_the_scene_uses() {
        let with = |body: &str| {
            let xml = format!(
                r#"<scene version="3.0.0"><sensor type="perspective"><film type="hdrfilm">
                <integer name="width" value="4"/><integer name="height" value="4"/></film></sensor>{body}</scene>"#
            );
            crate::loader::load_str(&xml, std::path::Path::new("kernel-test.xml"), &[])
                .unwrap_or_else(|e| panic!("{e}"))
                .scene
                .kernel_choice()
        };
        let light = r#"<shape type="sphere"><emitter type="area"/></shape>"#;
        let general = [
            r#"<bsdf type="roughplastic"/>"#,
            r#"<bsdf type="conductor"/>"#,
            r#"<bsdf type="diffuse"><texture type="checkerboard" name="reflectance"/></bsdf>"#,
            r#"<bsdf type="mask"><float name="opacity" value="0.5"/><bsdf type="diffuse"/></bsdf>"#,
        ];
        for bsdf in general {
            assert_eq!(
                with(&format!(r#"{light}<shape type="sphere">{bsdf}</shape>"#)),
                KernelChoice::General,
                "{bsdf}"
            );
        }
        let lambert = r#"<shape type="sphere"><bsdf type="diffuse"/></shape>"#;
        let choice = |two_sided, area_lights| KernelChoice::LambertPhong { two_sided, area_lights };
        assert_eq!(with(&format!("{light}{lambert}")), choice(false, true));
        assert_eq!(with(&format!(r#"<emitter type="point"/>{lambert}"#)), choice(false, false));
        let textured = r#"<shape type="sphere"><emitter type="area">
            <texture type="checkerboard" name="radiance"/></emitter></shape>"#;
        assert_eq!(with(&format!("{textured}{lambert}")), choice(false, false));
    }
}
