//! Reconstruction filters in whole renders: the film's exactness guarantees
//! with splatting (bit-identical for any thread count, parts and resumed
//! states equal to the whole render), normalisation at the image border,
//! and that `box` stays the plain per-pixel mean. (Agreement with Mitsuba:
//! tests/reference.rs, `*_filter_matches_mitsuba`.)

mod common;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use common::{load, project_scene};
use penumbra::film::{merge_parts, read_part, write_part, write_state, Film, LoadedPart};
use penumbra::loader::{load_str, LoadedScene};
use penumbra::render::session::{RenderSession, SessionOptions};
use penumbra::render::{render, render_loaded};
use penumbra::sampling::SamplerKind;

const FILTERS: [&str; 6] = ["box", "tent", "gaussian", "mitchell", "catmullrom", "lanczos"];

/// The image of `film`, as bits.
fn bits(film: &Film) -> Vec<[u32; 3]> {
    film.image().pixels.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
}

/// `scenes/filter-edges.xml` at 40×24 (tiles of 16 pixels: 3×2 tiles, the
/// last ones partial) with `filter`.
fn edges(filter: &str) -> LoadedScene {
    let text = std::fs::read_to_string(project_scene("filter-edges.xml")).unwrap();
    let text = text
        .replace(r#"name="width" value="64""#, r#"name="width" value="40""#)
        .replace(r#"name="height" value="64""#, r#"name="height" value="24""#);
    load_str(&text, &project_scene("filter-edges.xml"), &[("filter".into(), filter.into())])
        .unwrap_or_else(|e| panic!("{e}"))
}

fn session(loaded: LoadedScene, options: SessionOptions) -> (Film, RenderSession) {
    let options = SessionOptions { scene_file: "filter-edges.xml".into(), seed: Some(3), ..options };
    let session = RenderSession::new(loaded, options).unwrap_or_else(|e| panic!("{e}"));
    let outcome = session.run(None, &(), &AtomicBool::new(false)).unwrap();
    assert!(!outcome.interrupted);
    (outcome.film, session)
}

#[test]
fn filtered_images_do_not_depend_on_the_thread_count() {
    for filter in ["gaussian", "lanczos"] {
        let images: Vec<_> = [1, 2, 3]
            .into_iter()
            .map(|threads| {
                bits(
                    &session(
                        edges(filter),
                        SessionOptions { threads: Some(threads), spp: Some(4), ..Default::default() },
                    )
                    .0,
                )
            })
            .collect();
        assert_eq!(images[0], images[1], "{filter}: 1 vs 2 threads");
        assert_eq!(images[0], images[2], "{filter}: 1 vs 3 threads");
        // A filter other than box changes the image (the test is not vacuous).
        let boxed =
            bits(&session(edges("box"), SessionOptions { threads: Some(1), spp: Some(4), ..Default::default() }).0);
        assert_ne!(images[0], boxed, "{filter}");
    }
}

/// Parts with sample ranges 0..3 and 3..7, written to part files and read
/// back, merge into the whole 7-sample render bit for bit; a render resumed
/// from a 3-sample state too.
#[test]
fn filtered_parts_and_states_equal_the_whole_render() {
    let whole = session(edges("gaussian"), SessionOptions { spp: Some(7), ..Default::default() }).0;
    let dir = std::env::temp_dir().join(format!("penumbra-filters-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut parts = Vec::new();
    for (i, samples) in [(3..7), (0..3)].into_iter().enumerate() {
        let (film, session) =
            session(edges("gaussian"), SessionOptions { samples: Some(samples), ..Default::default() });
        let path = dir.join(format!("part{i}.exr"));
        write_part(&path, &film, &session.part_info(&film)).unwrap();
        let (film, info) = read_part(&path).unwrap();
        assert!(film.is_filtered());
        parts.push(LoadedPart { path, film, info });
    }
    let merged = merge_parts(&parts, Some(7)).unwrap();
    assert!(merged.gaps.is_empty(), "{:?}", merged.gaps);
    assert_eq!(bits(&merged.film), bits(&whole));
    // The same filtered sums; the counts are the merged film's PixelStats'
    // (parts keep S₂) and the plain whole film's splats'.
    let sums = |film: &penumbra::film::Film| {
        let without_count = |s: &penumbra::film::SplatSums| {
            let mut s = s.clone();
            s.count = 0;
            s
        };
        film.splats.iter().map(without_count).collect::<Vec<_>>()
    };
    assert_eq!(sums(&merged.film), sums(&whole));
    assert_eq!(merged.film.counts().collect::<Vec<_>>(), whole.counts().collect::<Vec<_>>());
    assert!(whole.pixels.is_empty() && whole.counts().all(|n| n == 7));

    let (first, first_session) = session(edges("gaussian"), SessionOptions { spp: Some(3), ..Default::default() });
    let state = dir.join("render.exr.state");
    write_state(&state, &first, first_session.key()).unwrap();
    let resumed =
        session(edges("gaussian"), SessionOptions { spp: Some(7), resume: Some(state), ..Default::default() }).0;
    assert_eq!(bits(&resumed), bits(&whole));
    // A box-filtered part does not merge with filtered ones.
    let (boxed, boxed_session) = session(edges("box"), SessionOptions { samples: Some(7..8), ..Default::default() });
    let info = boxed_session.part_info(&boxed);
    parts.push(LoadedPart {
        path: dir.join("box.exr"),
        film: boxed,
        info: penumbra::film::PartInfo { scene_hash: parts[0].info.scene_hash, ..info },
    });
    let error = merge_parts(&parts, None).unwrap_err().to_string();
    assert!(error.contains("reconstruction filter"), "{error}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Under a constant environment every sample is the same radiance, so with
/// any filter every pixel, the borders and corners included, is that
/// radiance: the weights are normalised by each pixel's own sum (a pixel at
/// the border gathers fewer samples): exactly for 0.5 (w·L and A / W are
/// exact), within f32 rounding (10⁻⁶) for the others.
#[test]
fn a_constant_image_stays_constant_at_the_border_with_every_filter() {
    for filter in FILTERS {
        let scene = format!(
            r#"<scene version="3.0.0"><emitter type="constant"><rgb name="radiance" value="0.5, 0.3, 2.1"/></emitter>
            <sensor type="perspective"><sampler type="independent"><integer name="sample_count" value="3"/></sampler>
            <film type="hdrfilm"><integer name="width" value="19"/><integer name="height" value="17"/>
            <rfilter type="{filter}"/></film></sensor></scene>"#
        );
        let loaded = load_str(&scene, Path::new("constant.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(loaded.rfilter.is_box(), filter == "box");
        let image = render_loaded(&loaded, SamplerKind::Independent, 5, 3).0.image();
        for (i, p) in image.pixels.iter().enumerate() {
            assert_eq!(p.x, 0.5, "{filter}: pixel {i}");
            for (value, expected) in [(p.y, 0.3f32), (p.z, 2.1)] {
                assert!((value - expected).abs() <= 1e-6 * expected, "{filter}: pixel {i}: {p}");
            }
        }
    }
}

/// The box filter is the plain per-pixel mean: a box film has no splats and
/// equals `render` (the mean of each pixel's samples).
#[test]
fn the_box_filter_is_the_per_pixel_mean() {
    let loaded = edges("box");
    let (film, _) = render_loaded(&loaded, SamplerKind::Independent, 9, 5);
    assert!(!film.is_filtered());
    assert_eq!(bits(&film), bits(&render(&loaded.scene, &loaded.integrator, 9, 5).0));
}

/// A film without `<rfilter>` is Mitsuba's gaussian (stddev 0.5).
#[test]
fn the_default_filter_is_mitsubas_gaussian() {
    let text = std::fs::read_to_string(project_scene("filter-edges.xml")).unwrap();
    let without = text.replace(r#"<rfilter type="$filter"/>"#, "");
    assert_ne!(without, text);
    let default = load_str(&without, &project_scene("filter-edges.xml"), &[]).unwrap();
    assert_eq!(default.rfilter, load(&project_scene("filter-edges.xml"), &[("filter", "gaussian")]).rfilter);
}

#[test]
fn crops_need_the_box_filter() {
    let crop = Some(penumbra::film::PixelRect { x0: 0, y0: 0, x1: 8, y1: 8 });
    let error = RenderSession::new(edges("tent"), SessionOptions { crop, ..Default::default() }).err().unwrap();
    assert!(error.to_string().contains("--crop needs the box filter"), "{error}");
}
