//! Radiosity against exact answers, against its own matrix solution, and
//! against the Mitsuba reference of the Cornell box.
//!
//! Run with `--nocapture` to see the measured errors.

mod common;

use std::path::Path;

use common::{load, project_scene};
use penumbra::film::{read_exr, RgbImage};
use penumbra::integrator::Integrator;
use penumbra::loader::{load_str, LoadedScene};
use penumbra::radiosity::{solve, FormFactorMethod, RadiositySettings, Resolution, SolverKind, StopCriteria};
use penumbra::render::render;
use penumbra::stats::compare::metrics;

/// The white sphere of ../shared/scenes/white-sphere.xml (camera inside a
/// closed sphere of albedo ρ emitting L_e = 1), with a radiosity integrator.
fn white_sphere(rho: f64, params: &str) -> LoadedScene {
    let xml = format!(
        r#"<scene version="3.0.0">
    <integrator type="radiosity">{params}</integrator>
    <sensor type="perspective">
        <float name="fov" value="90"/>
        <transform name="to_world"><lookat origin="0.3, -0.2, 0.1" target="1, 0.5, 0" up="0, 0, 1"/></transform>
        <sampler type="independent"><integer name="sample_count" value="1"/></sampler>
        <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/></film>
    </sensor>
    <shape type="sphere">
        <float name="radius" value="1"/>
        <boolean name="flip_normals" value="true"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="{rho}"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="1, 1, 1"/></emitter>
    </shape>
</scene>"#
    );
    load_str(&xml, Path::new("white-sphere.xml"), &[]).unwrap_or_else(|e| panic!("{e}"))
}

fn solution_of(loaded: &LoadedScene) -> &penumbra::radiosity::Solution {
    match &loaded.integrator {
        Integrator::Radiosity(r) => r.solution(),
        _ => panic!("not a radiosity integrator"),
    }
}

/// Largest relative deviation of the displayed element radiance B/π, and of
/// the rendered pixels, from `expected`.
fn sphere_errors(loaded: &LoadedScene, expected: f64) -> (f64, f64) {
    let solution = solution_of(loaded);
    let mut worst = 0.0f64;
    for e in 0..solution.mesh.elements.len() as u32 {
        let l = solution.element(e) / std::f32::consts::PI;
        for c in 0..3 {
            worst = worst.max((l[c] as f64 - expected).abs() / expected);
        }
    }
    let (film, _) = render(&loaded.scene, &loaded.integrator, 1, 1);
    let mut worst_pixel = 0.0f64;
    for p in film.image().pixels {
        for c in 0..3 {
            worst_pixel = worst_pixel.max((p[c] as f64 - expected).abs() / expected);
        }
    }
    (worst, worst_pixel)
}

fn method_params(method: &str) -> &'static str {
    match method {
        "hemicube" => {
            r#"<string name="form_factors" value="hemicube"/><integer name="hemicube_resolution" value="128"/>"#
        }
        _ => r#"<string name="form_factors" value="rays"/><integer name="rays" value="4"/>"#,
    }
}

#[test]
fn white_sphere_jacobi_sweeps_give_the_depth_limited_sum() {
    // After k sweeps B = π L_e Σ_{g=0}^{k} ρ^g: the flat display at Mitsuba's
    // max_depth D (k = D − 1) shows L_e (1 − ρ^D)/(1 − ρ) on every pixel.
    for method in ["hemicube", "rays"] {
        for rho in [0.5, 0.9] {
            for depth in [1u32, 2, 4] {
                let params = format!(
                    r#"{}<integer name="patch_count" value="320"/><integer name="max_depth" value="{depth}"/><string name="display" value="flat"/>"#,
                    method_params(method)
                );
                let loaded = white_sphere(rho, &params);
                let expected = (1.0 - rho.powi(depth as i32)) / (1.0 - rho);
                let (elements, pixels) = sphere_errors(&loaded, expected);
                eprintln!(
                    "white sphere {method} ρ {rho} max_depth {depth}: expected {expected:.5}, max rel. error elements {elements:.2e}, pixels {pixels:.2e}"
                );
                // Rays: receiver sums Σ_p F_ep are exact (Lambert's formula at
                // fixed quadrature points), so only rounding remains (~1e-6).
                // Hemicube: shooter sums are 1 (to ~1e-4), receiver sums are
                // not (point-sampled F_pe, cell aliasing): measured ≤ 2.1e-3.
                let bound = if method == "hemicube" { 5e-3 } else { 1e-4 };
                assert!(elements < bound && pixels < bound, "{method} ρ {rho} D {depth}: {elements} {pixels}");
            }
        }
    }
}

#[test]
fn white_sphere_progressive_converges_to_le_over_one_minus_rho() {
    for method in ["hemicube", "rays"] {
        for rho in [0.5, 0.9] {
            let count = 320;
            let params = format!(
                r#"{}<integer name="patch_count" value="{count}"/><float name="tolerance" value="0.02"/><string name="display" value="flat"/>"#,
                method_params(method)
            );
            let loaded = white_sphere(rho, &params);
            let expected = 1.0 / (1.0 - rho);
            let (elements, pixels) = sphere_errors(&loaded, expected);
            let stats = &solution_of(&loaded).stats;
            eprintln!(
                "white sphere progressive {method} ρ {rho}: {} patches, {} shots, unshot {:.2e}; L_e/(1−ρ) = {expected}: max rel. error elements {elements:.2e}, pixels {pixels:.2e}",
                stats.patches, stats.shots, stats.unshot_fraction
            );
            // The ambient term stands in for the unshot 2% (exactly, if it were
            // spread evenly).
            // Measured: hemicube ≤ 2.6e-3, rays ≤ 4.1e-5.
            let bound = if method == "hemicube" { 5e-3 } else { 1e-4 };
            assert!(elements < bound && pixels < bound, "{method} ρ {rho}: {elements} {pixels}");
        }
    }
}

/// Small Cornell box shapes (loaded with the path integrator).
fn cornell() -> LoadedScene {
    load(&project_scene("cornell-box.xml"), &[("res", "64")])
}

#[test]
fn progressive_and_jacobi_converge_to_the_matrix_solution() {
    let loaded = cornell();
    let scene = &loaded.scene;
    for method in [FormFactorMethod::Hemicube { resolution: 64 }, FormFactorMethod::Rays { rays: 4, adaptive: true }] {
        let base = RadiositySettings {
            resolution: Resolution::PatchCount(150),
            form_factors: method,
            ambient: false,
            stop: StopCriteria { tolerance: 1e-7, max_iterations: None, time_budget: None },
            ..RadiositySettings::default()
        };
        let run = |solver| {
            let settings = RadiositySettings { solver, ..base };
            solve(&scene.shapes, &scene.materials, &scene.emitters, &settings, None, &mut |_| {}).unwrap()
        };
        let matrix = run(SolverKind::GaussSeidel);
        let progressive = run(SolverKind::Progressive);
        let jacobi = run(SolverKind::Jacobi);
        let difference = |a: &penumbra::radiosity::Solution| {
            let mut worst = 0.0f64;
            for (x, y) in a.radiosity.iter().zip(&matrix.radiosity) {
                for c in 0..3 {
                    worst = worst.max((x[c] - y[c]).abs() as f64 / (y[c] as f64).max(1e-3));
                }
            }
            worst
        };
        let (dp, dj) = (difference(&progressive), difference(&jacobi));
        eprintln!(
            "{method:?}: {} patches; Gauss–Seidel {} sweeps; progressive {} shots (max rel. diff {dp:.2e}); Jacobi {} sweeps (max rel. diff {dj:.2e})",
            matrix.stats.patches, matrix.stats.sweeps, progressive.stats.shots, jacobi.stats.sweeps
        );
        assert!(dp < 1e-4 && dj < 1e-4, "{dp} {dj}");
        // The unshot energy never increases.
        let history = &progressive.stats.history;
        assert!(history.len() > 100);
        for pair in history.windows(2) {
            assert!(
                pair[1].unshot_fraction <= pair[0].unshot_fraction * (1.0 + 1e-6),
                "unshot rose at shot {}: {} → {}",
                pair[1].shots,
                pair[0].unshot_fraction,
                pair[1].unshot_fraction
            );
        }
    }
}

/// Box-filters a 256² image down by `factor` (the reference's pixels
/// average into the coarser render's pixels: same camera, same footprint).
fn downsample(image: &RgbImage, factor: u32) -> RgbImage {
    let mut out = RgbImage::new(image.width / factor, image.height / factor);
    for y in 0..out.height {
        for x in 0..out.width {
            let mut s = glam::Vec3::ZERO;
            for dy in 0..factor {
                for dx in 0..factor {
                    s += image.get(x * factor + dx, y * factor + dy);
                }
            }
            out.pixels[(y * out.width + x) as usize] = s / (factor * factor) as f32;
        }
    }
    out
}

#[test]
fn cornell_box_final_gather_matches_mitsuba() {
    // The reference is Mitsuba's path tracer at max_depth 8, so the solution
    // carries 8 − 2 = 6 bounces (Jacobi). Rendered at 64×64 against the
    // reference averaged 4×4; 64 spp of final gather.
    let reference = downsample(
        &read_exr(&std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("reference/cornell-box.exr")).unwrap(),
        4,
    );
    let mut errors = Vec::new();
    for count in [100, 400, 900] {
        let params = format!(
            r#"<integer name="patch_count" value="{count}"/><integer name="hemicube_resolution" value="128"/><integer name="max_depth" value="8"/>"#
        );
        let xml = std::fs::read_to_string(project_scene("cornell-box.xml"))
            .unwrap()
            .replace(r#"<integrator type="path">"#, &format!(r#"<integrator type="radiosity">{params}<!--"#))
            .replace("</integrator>", "--></integrator>");
        let loaded = load_str(&xml, &project_scene("cornell-box.xml"), &common::defines(&[("res", "64")]))
            .unwrap_or_else(|e| panic!("{e}"));
        let (film, _) = render(&loaded.scene, &loaded.integrator, 7, 64);
        let m = metrics(&film.image(), &reference).unwrap();
        let stats = &solution_of(&loaded).stats;
        eprintln!(
            "cornell box final gather, {} patches ({} shots, {:.2} s): relMSE {:.3e}, SMAPE {:.3e}, mean {:.4?} vs {:.4?}",
            stats.patches,
            stats.shots,
            stats.total.as_secs_f64(),
            m.rel_mse,
            m.smape,
            m.mean_a,
            m.mean_b
        );
        errors.push(m.rel_mse);
    }
    assert!(errors[2] < errors[0], "error decreases as patches get smaller: {errors:?}");
    assert!(errors[2] < 4e-3, "relMSE at 900 patches: {}", errors[2]);
}

#[test]
fn furnace_sphere_shows_rho_times_le() {
    // A convex diffuse sphere (ρ = 0.8) in a uniform environment L_e = 1 (the
    // constant emitter has no patches: its light is gathered at the elements
    // and shot from there; nothing else is visible to the sphere): every
    // sphere pixel is ρ·L_e, the background L_e.
    let xml = r#"<scene version="3.0.0">
    <integrator type="radiosity"><integer name="patch_count" value="200"/><string name="display" value="$display"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="1"/></sampler>
        <film type="hdrfilm"><integer name="width" value="24"/><integer name="height" value="24"/></film>
    </sensor>
    <emitter type="constant"/>
    <shape type="sphere"><bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf></shape>
</scene>"#;
    let mut interior: Vec<bool> = Vec::new();
    for display in ["flat", "gouraud", "final_gather"] {
        let loaded = load_str(xml, Path::new("furnace.xml"), &common::defines(&[("display", display)]))
            .unwrap_or_else(|e| panic!("{e}"));
        let spp = if display == "final_gather" { 256 } else { 1 };
        let (film, _) = render(&loaded.scene, &loaded.integrator, 3, spp);
        let image = film.image();
        if interior.is_empty() {
            // Pixels whose center and 4 neighbors' centers see the sphere.
            let sphere = |x: i64, y: i64| {
                x >= 0 && y >= 0 && x < 24 && y < 24 && (image.get(x as u32, y as u32).x - 1.0).abs() > 1e-6
            };
            interior = (0..24 * 24)
                .map(|i| {
                    let (x, y) = (i % 24, i / 24);
                    sphere(x, y) && sphere(x - 1, y) && sphere(x + 1, y) && sphere(x, y - 1) && sphere(x, y + 1)
                })
                .collect();
        }
        let (mut worst, mut mean, mut count) = (0.0f64, 0.0f64, 0);
        for (p, &inside) in image.pixels.iter().zip(&interior) {
            if !inside {
                continue;
            }
            let v = p.x as f64;
            worst = worst.max((v - 0.8).abs());
            mean += v;
            count += 1;
        }
        mean /= count as f64;
        eprintln!("furnace {display}: {count} sphere pixels, mean {mean:.5} (expected 0.8), max |Δ| {worst:.2e}");
        assert!(count > 100);
        let background = image.pixels[0];
        assert!((background.x - 1.0).abs() < 1e-6, "background {background}");
        match display {
            // Each element's 16 cosine rays all escape: exact.
            "flat" | "gouraud" => assert!(worst < 1e-5, "{display}: {worst}"),
            // Light sampling of the uniform environment is noisy per pixel;
            // the secondary rays all escape (convex), so the mean is unbiased.
            _ => assert!((mean - 0.8).abs() < 0.01, "{display}: mean {mean}"),
        }
    }
}
