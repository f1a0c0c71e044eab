//! Path reuse (the `path` integrator's `reuse`, src/integrator/path_reuse.rs):
//! unbiased on the exact scenes and against Mitsuba, and deterministic.
//! These need ../shared/scenes (skipped with a note without it).

mod common;

use common::{load, shared_scene};
use penumbra::film::{Film, PixelRect};
use penumbra::integrator::Integrator;
use penumbra::loader::LoadedScene;
use penumbra::render::{render, render_pass, thread_pool, Control};
use penumbra::sampling::SamplerKind;
use penumbra::scene::SelectionMode;
use penumbra::stats::compare::Reference;

/// `loaded` with path reuse in blocks of `block`×`block` pixels.
fn with_reuse(mut loaded: LoadedScene, block: u32) -> LoadedScene {
    match &mut loaded.integrator {
        Integrator::Path(path) => path.reuse = block,
        other => panic!("the scene's integrator is {}, not path", other.name()),
    }
    loaded
}

/// Inside the white sphere, cos θ_x·cos θ_y/d² = 1/(4R²) for every pair of
/// points, so every technique's density toward any y is the same and each
/// pixel's reuse estimate Σ_q f_p·G·L_r / Σ_k p̃_k is exactly ρ·L_r: with
/// reuse every sample must stay exact (one wrong density, side or
/// visibility term in the balance heuristic breaks it), as without.
#[test]
fn white_sphere_stays_exact_with_reuse() {
    let Some(path) = shared_scene("white-sphere.xml") else { return };
    for block in [2u32, 3] {
        for rho in [0.5f64, 0.9] {
            for depth in [3u32, 16] {
                let (r, d) = (rho.to_string(), depth.to_string());
                let loaded = with_reuse(load(&path, &[("rho", &r), ("max_depth", &d)]), block);
                let (film, _) = render(&loaded.scene, &loaded.integrator, loaded.seed, loaded.spp);
                let expected = (1.0 - rho.powi(depth as i32)) / (1.0 - rho);
                let worst = film.pixels.iter().flat_map(|p| p.mean().map(|m| (m / expected - 1.0).abs()));
                let worst = worst.fold(0.0f64, f64::max);
                let variances = (0..film.pixels.len()).flat_map(|i| film.sample_variance(i).to_array());
                let worst_var = variances.fold(0.0f64, |w, v| w.max(v as f64 / (expected * expected)));
                eprintln!(
                    "reuse {block}, rho {rho}, depth {depth}: max relative error {worst:.2e}, variance {worst_var:.2e}"
                );
                assert!(worst < 1e-4, "reuse {block}, rho {rho}, depth {depth}: max relative error {worst}");
                assert!(worst_var < 1e-6, "reuse {block}, rho {rho}, depth {depth}: relative variance {worst_var}");
            }
        }
    }
}

/// Unlimited depth with Russian roulette from depth 2 (the roulette from y
/// on decides on the whole path's throughput): the image mean is 1/(1 − ρ)
/// within 5 standard errors of the mean of independent seeds (false-failure
/// rate ≈ 1e-4 for a t with 15 degrees of freedom).
#[test]
fn white_sphere_unlimited_depth_with_reuse_and_roulette() {
    let Some(path) = shared_scene("white-sphere.xml") else { return };
    let rho = 0.9f64;
    let r = rho.to_string();
    let loaded = with_reuse(load(&path, &[("rho", &r), ("max_depth", "-1"), ("rr_depth", "2"), ("res", "32")]), 3);
    let means: Vec<f64> = (0..16)
        .map(|seed| {
            let (film, _) = render(&loaded.scene, &loaded.integrator, seed, 4);
            film.pixels.iter().map(|p| p.mean()[0]).sum::<f64>() / film.pixels.len() as f64
        })
        .collect();
    let (mean, se) = mean_and_standard_error(&means);
    let expected = 1.0 / (1.0 - rho);
    eprintln!("white sphere rho {rho} unlimited, reuse 3: mean {mean:.5} (expected {expected}), se {se:.2e}");
    assert!((mean - expected).abs() < 5.0 * se, "mean {mean}, expected {expected}, se {se}");
    assert!(se < 0.01 * expected, "not sensitive: se {se}");
}

fn mean_and_standard_error(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// The white furnace with reuse on: a convex object's second vertices
/// all lie on the environment, so reuse finds nothing to share, and the
/// image must be the one rendered without reuse bit for bit (whose
/// exactness tests/analytic.rs checks); the sphere is seen (not all 1).
#[test]
fn furnace_with_reuse_is_the_furnace_without() {
    let Some(path) = shared_scene("furnace.xml") else { return };
    let loaded = load(&path, &[("albedo", "0.8"), ("spp", "16")]);
    let (plain, _) = render(&loaded.scene, &loaded.integrator, 1, 16);
    let loaded = with_reuse(loaded, 3);
    let (film, _) = render(&loaded.scene, &loaded.integrator, 1, 16);
    assert!(film.pixels == plain.pixels, "reuse changed the furnace");
    assert!(film.pixels.iter().filter(|p| p.mean()[0] < 0.9).count() > 1000);
}

/// The images with reuse (3×3, and the default block of a scene without
/// `reuse`) do not depend on the thread count.
#[test]
fn reuse_renders_do_not_depend_on_the_thread_count() {
    let Some(path) = shared_scene("cornell-box.xml") else { return };
    for loaded in [with_reuse(load(&path, &[("res", "48")]), 3), load(&path, &[("res", "48")])] {
        let images: Vec<Vec<[f64; 3]>> = [1usize, 2]
            .iter()
            .map(|&threads| {
                let pool = thread_pool(Some(threads)).unwrap();
                let (film, _) = pool.install(|| render(&loaded.scene, &loaded.integrator, 5, 8));
                film.pixels.iter().map(|p| p.mean()).collect()
            })
            .collect();
        assert!(images[0] == images[1], "1 and 2 threads differ");
        assert!(images[0].iter().any(|m| m[0] > 0.0));
    }
}

/// A crop renders its pixels as the whole render does, bit for bit: reuse
/// blocks are fixed in the image, so a crop whose edges cut blocks (odd
/// offsets with 3×3 blocks, which also cross the 16-pixel tiles) traces
/// the partners outside it. `render --crop` parts therefore merge into the
/// one-machine image. Also for the default block (the scene without `reuse`).
#[test]
fn crops_render_the_whole_renders_pixels_with_reuse() {
    let Some(path) = shared_scene("cornell-box.xml") else { return };
    // None: the scene as written (no `reuse`: the default block).
    for block in [None, Some(2u32), Some(3)] {
        let loaded = load(&path, &[("res", "40")]);
        let loaded = match block {
            Some(block) => with_reuse(loaded, block),
            None => loaded,
        };
        let Integrator::Path(tracer) = &loaded.integrator else { panic!("not path") };
        assert!(tracer.reuse > 1, "block {block:?}: reuse {}", tracer.reuse);
        let (scene, integrator) = (&loaded.scene, &loaded.integrator);
        let (width, height) = (scene.camera.width(), scene.camera.height());
        let mut whole = Film::new(width, height);
        render_pass(scene, integrator, SamplerKind::Independent, 9, &mut whole, 6, Control::default());
        let rect = PixelRect { x0: 5, y0: 7, x1: 34, y1: 29 };
        let mut crop = Film::part(rect, 0);
        render_pass(scene, integrator, SamplerKind::Independent, 9, &mut crop, 6, Control::default());
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                let in_crop = crop.pixels[((y - rect.y0) * crop.width + (x - rect.x0)) as usize].mean();
                let in_whole = whole.pixels[(y * width + x) as usize].mean();
                assert!(
                    in_crop == in_whole,
                    "block {block:?}: pixel ({x}, {y}) differs: {in_crop:?} against {in_whole:?}"
                );
            }
        }
        // Reuse ran (the image differs from the one without it).
        let plain = with_reuse(load(&path, &[("res", "40")]), 1);
        let mut without = Film::new(width, height);
        render_pass(&plain.scene, &plain.integrator, SamplerKind::Independent, 9, &mut without, 6, Control::default());
        assert!(without.pixels.iter().zip(&whole.pixels).any(|(a, b)| a.mean() != b.mean()), "block {block:?}");
    }
}

/// Samples per pixel of the Cornell box z-test: one pass of 1 spp each,
/// so the block sums of every sample index are seen separately.
const INDICES: u64 = 64;
/// Šidák critical value for 256 blocks × 3 channels at an overall
/// false-failure rate of 1e-3, for a t statistic with INDICES − 1 = 63
/// degrees of freedom (the block variance is estimated from 64 values;
/// computed by numerical integration of the t density): 5.35 (the normal's
/// would be 4.97).
const T_CRITICAL: f64 = 5.35;

/// Block sums of a render with reuse, one sample index per pass, against a
/// Mitsuba reference. Reuse correlates the pixels of a block, so the
/// per-pixel sample variances do not give a block sum's variance. The sum
/// over a 16×16 block aligned with a render tile is, per sample index, a
/// function of that index's random numbers only (every pixel sample's
/// sampler is positioned on (pixel, index); a reuse block across the 16×16
/// block's edge brings in partners' paths of the same index), so the block
/// sums of different indices are independent and identically distributed:
/// each block's variance comes from its INDICES per-index sums (independent
/// seeds would serve alike).
struct ReuseBlocks {
    /// Per block and channel: Σ over indices of the block sum, and of its square.
    s1: Vec<[f64; 3]>,
    s2: Vec<[f64; 3]>,
    reference: Reference,
    width: u32,
    blocks_across: u32,
}

const REUSE_TEST_BLOCK: u32 = 16;

impl ReuseBlocks {
    fn render(loaded: &LoadedScene, reference: &str, seed: u64) -> Self {
        let reference = Reference::load(
            &std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("reference").join(format!("{reference}.exr")),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let (w, h) = (loaded.scene.camera.width(), loaded.scene.camera.height());
        assert_eq!((w, h), (reference.mean.width, reference.mean.height));
        let (bw, bh) = (w.div_ceil(REUSE_TEST_BLOCK), h.div_ceil(REUSE_TEST_BLOCK));
        let mut blocks =
            Self { s1: vec![[0.0; 3]; (bw * bh) as usize], s2: Vec::new(), reference, width: w, blocks_across: bw };
        blocks.s2 = blocks.s1.clone();
        let mut film = Film::new(w, h);
        let mut previous = vec![[0.0f64; 3]; (w * h) as usize];
        for index in 1..=INDICES {
            render_pass(
                &loaded.scene,
                &loaded.integrator,
                SamplerKind::Independent,
                seed,
                &mut film,
                index,
                Control::default(),
            );
            let mut sums = vec![[0.0f64; 3]; blocks.s1.len()];
            for (i, p) in film.pixels.iter().enumerate() {
                let m = p.mean();
                for c in 0..3 {
                    let total = m[c] * p.count as f64;
                    sums[blocks.block_of(i)][c] += total - previous[i][c];
                    previous[i][c] = total;
                }
            }
            for ((sum, s1), s2) in sums.iter().zip(&mut blocks.s1).zip(&mut blocks.s2) {
                for (c, value) in sum.iter().enumerate() {
                    s1[c] += value;
                    s2[c] += value * value;
                }
            }
        }
        blocks
    }

    fn block_of(&self, pixel: usize) -> usize {
        let (x, y) = (pixel as u32 % self.width, pixel as u32 / self.width);
        (x / REUSE_TEST_BLOCK + y / REUSE_TEST_BLOCK * self.blocks_across) as usize
    }

    /// z = (mean − reference·scale) / √(s²/INDICES + reference variance) per
    /// block and channel.
    fn z_scores(&self, scale: f64) -> Vec<f64> {
        let blocks = self.s1.len();
        let mut zs = Vec::new();
        let (mut ref_sum, mut ref_var) = (vec![[0.0f64; 3]; blocks], vec![[0.0f64; 3]; blocks]);
        let mut pixels = vec![0usize; blocks];
        let reference = &self.reference;
        for (i, (m, v)) in reference.mean.pixels.iter().zip(&reference.variance.pixels).enumerate() {
            pixels[self.block_of(i)] += 1;
            for c in 0..3 {
                ref_sum[self.block_of(i)][c] += m[c] as f64 * scale;
                ref_var[self.block_of(i)][c] += v[c] as f64 * scale * scale / reference.spp;
            }
        }
        let n = INDICES as f64;
        for b in 0..blocks {
            for c in 0..3 {
                let mean = self.s1[b][c] / n;
                let var = (self.s2[b][c] - self.s1[b][c] * mean) / (n - 1.0);
                // A block whose INDICES sums are all equal (up to rounding)
                // may have missed a rare feature the reference resolves (the
                // bunny's ear tip covers 3% of one pixel of an otherwise
                // all-sky block: 64 samples miss it with probability 15%):
                // its per-index variance is then the reference's, Σ of the
                // block's per-sample pixel variances.
                let var = if var > 1e-9 * mean * mean { var } else { ref_var[b][c] * reference.spp };
                let se2 = var / n + ref_var[b][c];
                if se2 > 0.0 {
                    zs.push((mean - ref_sum[b][c]) / se2.sqrt());
                } else {
                    assert!(mean == ref_sum[b][c], "block {b} channel {c}: exact {} vs {mean}", ref_sum[b][c]);
                }
            }
            assert!(pixels[b] > 0);
        }
        zs
    }

    /// Checks the z's: max |z| < T_CRITICAL, var(z) in [0.6, 1.4], |mean| <
    /// 0.2, and that a reference 3% brighter fails.
    fn assert_matches(&self, name: &str, min_tests: usize) {
        let zs = self.z_scores(1.0);
        let max = zs.iter().fold(0.0f64, |m, z| m.max(z.abs()));
        let n = zs.len() as f64;
        let mean = zs.iter().sum::<f64>() / n;
        let var = zs.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / (n - 1.0);
        eprintln!("{name}: max |z| {max:.2} (critical {T_CRITICAL}), var(z) {var:.3}, mean(z) {mean:.3}");
        assert!(zs.len() >= min_tests, "{} z's", zs.len());
        assert!(max < T_CRITICAL, "{name}: a block differs from the reference: |z| = {max}");
        assert!((0.6..=1.4).contains(&var), "{name}: var(z) = {var}");
        assert!(mean.abs() < 0.2, "{name}: mean z = {mean}");
        let brighter = self.z_scores(1.03);
        let max_biased = brighter.iter().fold(0.0f64, |m, z| m.max(z.abs()));
        eprintln!("{name}, against a reference 3% brighter: max |z| {max_biased:.2}");
        assert!(max_biased > T_CRITICAL, "{name}: a 3% bias is not caught: max |z| {max_biased}");
    }
}

/// The Cornell box with reuse (3×3) against the Mitsuba reference
/// ([`ReuseBlocks`]; 256 blocks × 3 channels).
#[test]
fn cornell_box_with_reuse_matches_mitsuba() {
    let Some(path) = shared_scene("cornell-box.xml") else { return };
    let loaded = with_reuse(load(&path, &[]), 3);
    ReuseBlocks::render(&loaded, "cornell-box", 1).assert_matches("Cornell box, reuse 3", 700);
}

/// veach-mis with the defaults a user gets, 2×2 reuse and spatial emitter
/// selection among its five lights, against the Mitsuba reference
/// ([`ReuseBlocks`]; 384 blocks × 3 channels, so T_CRITICAL's overall
/// false-failure rate is about 1.5e-3 here). Seeds 2–11
/// (`calibrate_reuse_blocks`): max |z| 2.49–5.10, var(z) 0.955–1.133,
/// mean(z) −0.104 … 0.005, no failure. The bunny is not tested this way:
/// over the same seeds its max |z| reaches 5.48–7.19 in 6 of 10 and its
/// mean(z) is −0.12 … −0.25 on every seed (heavy tails, and penumbra reads
/// darker than that reference, as it did before reuse and emitter
/// selection; the note of stop 22).
#[test]
fn veach_mis_with_reuse_and_emitter_selection_matches_mitsuba() {
    let Some(path) = shared_scene("veach-mis.xml") else { return };
    let loaded = load(&path, &[]);
    match &loaded.integrator {
        Integrator::Path(path) => assert_eq!((path.reuse, path.emitter_selection), (2, SelectionMode::Spatial)),
        other => panic!("the scene's integrator is {}, not path", other.name()),
    }
    ReuseBlocks::render(&loaded, "veach-mis", 1).assert_matches("veach-mis, defaults", 1100);
}

/// The per-index test over seeds 2–11 (`cargo test --profile ci --test
/// path_reuse -- --ignored calibrate_reuse_blocks --nocapture`): prints
/// max |z|, var(z) and mean(z) per scene and seed.
#[test]
#[ignore]
fn calibrate_reuse_blocks() {
    for (file, name) in [("bunny.xml", "bunny"), ("veach-mis.xml", "veach-mis")] {
        let Some(path) = shared_scene(file) else { return };
        let loaded = load(&path, &[]);
        for seed in 2..=11 {
            let zs = ReuseBlocks::render(&loaded, name, seed).z_scores(1.0);
            let max = zs.iter().fold(0.0f64, |m, z| m.max(z.abs()));
            let n = zs.len() as f64;
            let mean = zs.iter().sum::<f64>() / n;
            let var = zs.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / (n - 1.0);
            eprintln!("{name} seed {seed}: max |z| {max:.2}, var(z) {var:.3}, mean(z) {mean:.3}");
        }
    }
}
