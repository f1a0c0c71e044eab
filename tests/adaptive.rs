//! The `path` integrator's adaptive sample allocation (`adaptive`): exact
//! where every sample is, unbiased against Mitsuba's reference (and a
//! deliberately biased variant caught), deterministic across thread counts
//! and crops, and refused where it does not fit.

mod common;

use std::path::PathBuf;

use common::{load, project_scene};
use penumbra::film::{Film, PixelRect};
use penumbra::integrator::{AdaptiveSampling, Integrator, PathIntegrator, PilotWeights};
use penumbra::loader::{load_str, LoadedScene};
use penumbra::render::session::{RenderSession, SessionOptions};
use penumbra::render::{render_pass, thread_pool, Control};
use penumbra::sampling::SamplerKind;
use penumbra::stats::compare::{sidak_z, Reference};

fn with_adaptive(loaded: &mut LoadedScene, settings: AdaptiveSampling) {
    let Integrator::Path(tracer) = &mut loaded.integrator else { panic!("not a path integrator") };
    tracer.adaptive = Some(settings);
}

/// The Cornell box at `res`², adaptive with cells of `cell` (0: the image).
fn small_box(res: u32, cell: u32) -> LoadedScene {
    let mut loaded = load(&project_scene("cornell-box.xml"), &[("res", &res.to_string())]);
    with_adaptive(&mut loaded, AdaptiveSampling { cell, ..AdaptiveSampling::default() });
    loaded
}

fn render_film(loaded: &LoadedScene, mut film: Film, sampler: SamplerKind, spp: u64, threads: usize) -> Film {
    let pool = thread_pool(Some(threads)).unwrap_or_else(|e| panic!("{e}"));
    pool.install(|| render_pass(&loaded.scene, &loaded.integrator, sampler, 3, &mut film, spp, Control::default()));
    film
}

/// Every pixel of an adaptive render holds the budget N as its count, and
/// the image is the same bit for bit on 1 and 2 threads, and in a crop
/// whose edges are off the cell grid (the cell's pilot outside the crop is
/// traced there too), for 16² cells and the whole image, with both
/// samplers; and it differs from the uniform render (adaptive ran).
#[test]
fn adaptive_renders_are_deterministic_across_threads_and_crops() {
    for cell in [16, 0] {
        let loaded = small_box(40, cell);
        let (w, h) = (40, 40);
        for sampler in [SamplerKind::Independent, SamplerKind::LowDiscrepancy] {
            let one = render_film(&loaded, Film::new(w, h).with_variance(), sampler, 16, 1);
            let two = render_film(&loaded, Film::new(w, h).with_variance(), sampler, 16, 2);
            assert!(one.pixels == two.pixels, "cell {cell}, {sampler:?}: threads change the image");
            assert!(one.pixels.iter().all(|p| p.count == 16));
            let rect = PixelRect { x0: 5, y0: 7, x1: 27, y1: 37 };
            let crop = render_film(&loaded, Film::part(rect, 0), sampler, 16, 2);
            for y in rect.y0..rect.y1 {
                for x in rect.x0..rect.x1 {
                    let whole = &one.pixels[(y * w + x) as usize];
                    let part = &crop.pixels[((y - rect.y0) * rect.width() + x - rect.x0) as usize];
                    assert!(whole == part, "cell {cell}, {sampler:?}: crop pixel ({x}, {y}) differs");
                }
            }
            let mut uniform = small_box(w, cell);
            let Integrator::Path(tracer) = &mut uniform.integrator else { panic!() };
            tracer.adaptive = None;
            let plain = render_film(&uniform, Film::new(w, h), sampler, 16, 2);
            assert!(plain.pixels != one.pixels, "adaptive sampling changed nothing");
        }
    }
}

/// Where every sample is exactly 1 (a constant sky of radiance 1 and
/// nothing else), every adaptive pixel is 1 to the f32 rounding of the
/// later samples' weight (N − n_p)/n_i (< 1e-6), at 3, 7 and 64 spp; the
/// pooled (biased) variant is exact too (so this cannot catch it: the
/// z-test below does).
#[test]
fn an_exact_sample_stays_exact() {
    let xml = r#"<scene version="3.0.0"><integrator type="path"><boolean name="adaptive" value="true"/></integrator>
        <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
        <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="20"/>
        <integer name="height" value="18"/><rfilter type="box"/></film></sensor></scene>"#;
    let mut loaded = load_str(xml, std::path::Path::new("furnace.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    for weights in [PilotWeights::Fixed, PilotWeights::Pooled] {
        with_adaptive(&mut loaded, AdaptiveSampling { weights, ..AdaptiveSampling::default() });
        for spp in [3, 7, 64] {
            let film = render_film(&loaded, Film::new(20, 18), SamplerKind::Independent, spp, 2);
            for p in &film.pixels {
                let v = p.mean();
                assert!(v.iter().all(|c| (c - 1.0).abs() < 1e-6), "{weights:?} at {spp} spp: {v:?}");
            }
        }
    }
}

fn reference_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("reference").join(format!("{name}.exr"))
}

/// Block (16×16) and whole-image z-scores of adaptive renders of the
/// Cornell box against Mitsuba's reference: K renders with seeds 1..=K,
/// the variance of each pixel's mean from the spread over seeds (the
/// per-sample variance of an adaptive pixel means nothing: its count and
/// weights depend on its pilot). Returns (max |block z|, block count,
/// whole-image z per channel).
fn adaptive_z(weights: PilotWeights, seeds: u64, spp: u32) -> (f64, usize, [f64; 3]) {
    let reference = Reference::load(&reference_path("cornell-box")).unwrap_or_else(|e| panic!("{e}"));
    let mut loaded = load(&project_scene("cornell-box.xml"), &[]);
    with_adaptive(&mut loaded, AdaptiveSampling { weights, ..AdaptiveSampling::default() });
    let renders: Vec<_> = (1..=seeds)
        .map(|seed| {
            let (w, h) = (loaded.scene.camera.width(), loaded.scene.camera.height());
            let mut film = Film::new(w, h);
            let control = Control::default();
            render_pass(
                &loaded.scene,
                &loaded.integrator,
                SamplerKind::Independent,
                seed,
                &mut film,
                spp as u64,
                control,
            );
            film.image()
        })
        .collect();
    let (w, h) = (renders[0].width, renders[0].height);
    let k = seeds as f64;
    // Per pixel and channel: (mean over seeds, variance of that mean + the reference's, reference).
    let pixel = |x: u32, y: u32, c: usize| -> [f64; 3] {
        let mean = renders.iter().map(|r| r.get(x, y)[c] as f64).sum::<f64>() / k;
        let spread = renders.iter().map(|r| (r.get(x, y)[c] as f64 - mean).powi(2)).sum::<f64>() / (k - 1.0);
        let theirs = reference.mean.get(x, y)[c] as f64;
        [mean, spread / k + reference.variance.get(x, y)[c] as f64 / reference.spp, theirs]
    };
    const BLOCK: u32 = 16;
    let (mut max_z, mut tests, mut image) = (0.0f64, 0usize, [[0.0f64; 3]; 3]);
    let blocks = (0..h.div_ceil(BLOCK)).flat_map(|by| (0..w.div_ceil(BLOCK)).map(move |bx| (bx, by)));
    for (bx, by) in blocks {
        let (xs, ys) = (bx * BLOCK..((bx + 1) * BLOCK).min(w), by * BLOCK..((by + 1) * BLOCK).min(h));
        for (c, image_c) in image.iter_mut().enumerate() {
            let mut sums = [0.0f64; 3];
            for (x, y) in ys.clone().flat_map(|y| xs.clone().map(move |x| (x, y))) {
                let p = pixel(x, y, c);
                sums = [sums[0] + p[0], sums[1] + p[1], sums[2] + p[2]];
            }
            *image_c = [image_c[0] + sums[0], image_c[1] + sums[1], image_c[2] + sums[2]];
            if sums[1] > 0.0 {
                max_z = max_z.max(((sums[0] - sums[2]) / sums[1].sqrt()).abs());
                tests += 1;
            }
        }
    }
    (max_z, tests, image.map(|[ours, variance, theirs]| (ours - theirs) / variance.sqrt()))
}

/// Adaptive sampling is unbiased: 16 seeds × 8 spp of the Cornell box agree
/// with Mitsuba (every 16×16 block's |z| below Šidák's critical value for a
/// 1e-3 false-failure rate over all blocks, whole-image |z| < 4.5, a
/// two-sided 7e-6 rate per channel; measured −1.7, −2.0, −2.1). The pooled
/// variant (all n_p + n_i samples averaged: weights that depend on the
/// pilot) is only marginally visible at this cost: whole-image z −4.7,
/// −3.1, −2.7 (a bias of about 1%), so the test asserts only that the mean
/// of its channels' z is below −3 (the fixed weights' is −1.9): it is not a
/// sensitive test of a bias this small.
#[test]
fn adaptive_matches_mitsuba_and_the_pooled_bias_is_caught() {
    let (max_z, tests, image) = adaptive_z(PilotWeights::Fixed, 16, 8);
    let critical = sidak_z(1e-3, tests);
    eprintln!("adaptive: max |block z| {max_z:.2} (critical {critical:.2}), image z {image:?}");
    assert!(max_z < critical, "a block differs from the reference: |z| = {max_z}");
    assert!(image.iter().all(|z| z.abs() < 4.5), "whole-image bias: {image:?}");
    let (_, _, pooled) = adaptive_z(PilotWeights::Pooled, 16, 8);
    eprintln!("pooled (biased) variant: image z {pooled:?}");
    assert!(pooled.iter().sum::<f64>() / 3.0 < -3.0, "the pooled variant's bias must show: {pooled:?}");
}

/// The command line refuses what adaptive sampling cannot give.
#[test]
fn sessions_refuse_what_adaptive_sampling_cannot_give() {
    let options = |f: &dyn Fn(&mut SessionOptions)| {
        let mut o = SessionOptions::default();
        f(&mut o);
        o
    };
    let cases: [(&str, SessionOptions); 3] = [
        ("--aov variance", options(&|o| o.variance = true)),
        ("--samples", options(&|o| o.samples = Some(0..4))),
        ("--time or --convergence", options(&|o| o.time_budget = Some(std::time::Duration::from_secs(1)))),
    ];
    for (what, o) in cases {
        let e = RenderSession::new(small_box(8, 0), o).err().unwrap_or_else(|| panic!("{what} accepted"));
        assert!(e.to_string().contains(&format!("'adaptive' sampling cannot be combined with {what}")), "{e}");
    }
    assert!(RenderSession::new(small_box(8, 0), SessionOptions::default()).is_ok());
    // A uniform render's film is continued uniformly (counts other than 0 or N).
    let mut loaded = small_box(8, 0);
    let mut film = Film::new(8, 8);
    let Integrator::Path(tracer) = &mut loaded.integrator else { panic!() };
    let settings = tracer.adaptive.take();
    render_pass(&loaded.scene, &loaded.integrator, SamplerKind::Independent, 3, &mut film, 4, Control::default());
    with_adaptive(&mut loaded, settings.unwrap_or_default());
    render_pass(&loaded.scene, &loaded.integrator, SamplerKind::Independent, 3, &mut film, 16, Control::default());
    let mut uniform = small_box(8, 0);
    let Integrator::Path(tracer) = &mut uniform.integrator else { panic!() };
    *tracer = PathIntegrator { adaptive: None, ..*tracer };
    let plain = render_film(&uniform, Film::new(8, 8), SamplerKind::Independent, 16, 1);
    assert!(film.pixels == plain.pixels, "a film with 4 samples per pixel must continue uniformly");
}
