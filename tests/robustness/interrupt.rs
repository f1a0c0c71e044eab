//! Issue 17, rows 12, 14 and 15: degenerate geometry is skipped with a
//! warning, the BVH of duplicated triangles stays O(log n) deep, and Ctrl-C
//! is honoured promptly in every phase, keeping what was done.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use super::common_cli::{penumbra, scenes_dir, scratch};

/// A scene of an 8×8 film looking at a sphere under a constant
/// environment, with `shapes` added.
fn scene_with(shapes: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    <sensor type="perspective">
        <transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="1"/></sampler>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
    </sensor>
    {shapes}
    <emitter type="constant"/>
</scene>
"#
    )
}

fn render(dir: &Path, scene: &str) -> (Output, PathBuf) {
    let (xml, exr) = (dir.join("scene.xml"), dir.join("out.exr"));
    std::fs::write(&xml, scene).unwrap();
    let output = penumbra().args(["render", "-q"]).arg(&xml).arg("-o").arg(&exr).output().unwrap();
    (output, exr)
}

fn mean(exr: &Path) -> f64 {
    let image = penumbra::film::read_exr(exr).unwrap();
    let (sum, n) = (0..image.height)
        .flat_map(|y| (0..image.width).map(move |x| (x, y)))
        .map(|(x, y)| image.get(x, y))
        .fold((0.0f64, 0usize), |(s, n), p| (s + p.element_sum() as f64, n + 3));
    sum / n as f64
}

/// Row 12: meshes whose triangles are all degenerate (zero area), all NaN,
/// or none at all (an OBJ with vertices only, a PLY with 0 faces), and a
/// rectangle scaled by 0, each with a nested BSDF and area emitter, are
/// skipped with a warning naming the file and the shape; the rest of the
/// scene (a sphere) renders and the exit status is 0.
#[test]
fn degenerate_and_empty_meshes_are_skipped_with_a_warning() {
    let dir = scratch();
    let files = [
        ("zero-area.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 2 3\n".to_string()),
        ("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_string()),
        ("no-faces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n".to_string()),
        (
            "no-faces.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
             element face 0\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                .to_string(),
        ),
    ];
    let mut shapes = String::new();
    for (name, text) in &files {
        std::fs::write(dir.path().join(name), text).unwrap();
        let kind = &name[name.len() - 3..];
        shapes += &format!(
            r#"<shape type="{kind}"><string name="filename" value="{name}"/><bsdf type="diffuse"/><emitter type="area"/></shape>
    "#
        );
    }
    shapes += r#"<shape type="rectangle"><transform name="to_world"><scale value="0"/></transform><bsdf type="diffuse"/><emitter type="area"/></shape>
    <shape type="sphere"><bsdf type="diffuse"/></shape>"#;
    let (output, exr) = render(dir.path(), &scene_with(&shapes));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    for (name, why) in [
        ("zero-area.obj", "no valid triangles left"),
        ("nan.obj", "no valid triangles left"),
        ("no-faces.obj", "the mesh has no faces"),
        ("no-faces.ply", "the mesh has no faces"),
    ] {
        let kind = &name[name.len() - 3..];
        let needle =
            format!("<shape type=\"{kind}\">: {}: {why}: the shape is ignored", dir.path().join(name).display());
        assert!(stderr.contains(&needle), "no warning '{needle}' in:\n{stderr}");
    }
    assert!(stderr.contains("<shape type=\"rectangle\">: no valid triangles left: the shape is ignored"), "{stderr}");
    assert!(mean(&exr) > 0.1, "the sphere under the environment renders");
}

/// Row 12: a scene in which nothing is left renders an empty (black) image
/// with exit status 0, as Mitsuba 3.9.1 does (`mi.render` of a scene with
/// no shapes and no emitters gives zeros).
#[test]
fn a_scene_with_nothing_left_renders_black() {
    let dir = scratch();
    std::fs::write(dir.path().join("flat.obj"), "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    let scene =
        scene_with(r#"<shape type="obj"><string name="filename" value="flat.obj"/><bsdf type="diffuse"/></shape>"#)
            .replace(r#"<emitter type="constant"/>"#, "");
    let (output, exr) = render(dir.path(), &scene);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("no valid triangles left: the shape is ignored"), "{stderr}");
    assert!(stderr.contains("no emitters"), "{stderr}");
    assert_eq!(mean(&exr), 0.0);
}

/// Row 15: 20000 copies of one triangle (PLOC's worst case: every union of
/// neighbours costs the same; before, a chain about n deep built in O(n²))
/// give a BVH of depth O(log n) with leaves of at most 8 triangles, and a
/// ray still hits them.
#[test]
fn duplicated_triangles_build_a_shallow_bvh() {
    let dir = scratch();
    let copies = 20_000;
    let obj = format!("v -1 -1 0\nv 1 -1 0\nv 0 1 0\n{}", "f 1 2 3\n".repeat(copies));
    std::fs::write(dir.path().join("copies.obj"), obj).unwrap();
    let xml = dir.path().join("scene.xml");
    std::fs::write(&xml, scene_with(r#"<shape type="obj"><string name="filename" value="copies.obj"/></shape>"#))
        .unwrap();
    let loaded = penumbra::loader::load_file(&xml, &[]).unwrap();
    let stats = loaded.scene.accel.stats;
    assert_eq!(stats.triangles, copies);
    let log2 = (copies as f64).log2();
    assert!((stats.triangle_depth as f64) <= log2, "depth {} for {copies} copies", stats.triangle_depth);
    assert!(stats.largest_leaf <= 8, "a leaf of {} triangles", stats.largest_leaf);
    let ray = penumbra::math::Ray::new(glam::Vec3::new(0.0, 0.0, 4.0), glam::Vec3::new(0.0, 0.0, -1.0));
    assert!(loaded.scene.intersect(&ray).is_some());
}

/// Sends SIGINT to `child`, then waits at most `bound` for it to exit.
fn interrupt_and_wait(child: Child, bound: Duration) -> (Output, Duration) {
    let sent = Instant::now();
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let mut child = child;
    while child.try_wait().unwrap().is_none() {
        if sent.elapsed() > bound {
            let _ = child.kill();
            let output = child.wait_with_output().unwrap();
            panic!("no exit {bound:?} after SIGINT; stderr:\n{}", String::from_utf8_lossy(&output.stderr));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let waited = sent.elapsed();
    (child.wait_with_output().unwrap(), waited)
}

/// Runs penumbra with `args`, interrupts it `delay` after it started and returns what
/// it said. Until the command has got past loading (which a loaded machine
/// may slow down: "interrupted before anything was rendered"), retries with
/// twice the delay, up to 4 times.
fn interrupted(args: &[&str], mut delay: Duration) -> (Output, Duration) {
    for _ in 0..4 {
        let child = penumbra().args(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        std::thread::sleep(delay);
        let (output, waited) = interrupt_and_wait(child, Duration::from_secs(5));
        if !String::from_utf8_lossy(&output.stderr).contains("before anything was rendered") {
            return (output, waited);
        }
        delay *= 2;
    }
    panic!("the command was still loading after {delay:?}");
}

/// A string attribute of an EXR header.
fn exr_attribute(path: &Path, name: &str) -> Option<String> {
    let bytes = std::fs::read(path).ok()?;
    let key = [name.as_bytes(), b"\0string\0"].concat();
    let at = bytes.windows(key.len()).position(|w| w == key.as_slice())? + key.len();
    let size = u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?) as usize;
    String::from_utf8(bytes.get(at + 4..at + 4 + size)?.to_vec()).ok()
}

/// Runs `penumbra COMMAND scenes/SCENE OUTPUT_FLAG DIR/OUTPUT REST…`,
/// interrupts it after `delay` ([`interrupted`]) and checks that it ended
/// with status 130; returns its stderr, the output path and how long it
/// took to exit after SIGINT.
fn interrupted_with_130(
    dir: &Path,
    [command, scene, output_flag, output]: [&str; 4],
    rest: &[&str],
    delay: Duration,
) -> (String, PathBuf, Duration) {
    let (scene, output) = (scenes_dir().join(scene), dir.join(output));
    let head = [command, scene.to_str().unwrap(), output_flag, output.to_str().unwrap()];
    let (out, waited) = interrupted(&[head.as_slice(), rest].concat(), delay);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    (stderr, output, waited)
}

/// Row 14: SIGINT 0.5 s into a 65536-spp render of 16² (one tile; before,
/// the tile ran to its end, 27.7 s) ends it within 5 s with status 130; the
/// image written has the samples done (penumbra:spp > 0, not black) and a
/// state to resume from.
#[test]
fn ctrl_c_stops_a_long_render_promptly_and_keeps_its_samples() {
    let dir = scratch();
    let what = ["render", "cornell-box.xml", "-o", "long.exr"];
    let rest = ["-D", "res=16", "--spp", "65536", "--quiet"];
    let (stderr, exr, waited) = interrupted_with_130(dir.path(), what, &rest, Duration::from_millis(500));
    assert!(stderr.contains("pixel samples done"), "{stderr}");
    let spp: u64 = exr_attribute(&exr, "penumbra:spp").expect("penumbra:spp").parse().unwrap();
    assert!((1..65536).contains(&spp), "spp {spp}");
    assert!(mean(&exr) > 0.0);
    assert!(dir.path().join("long.exr.state").exists());
    eprintln!("render: exited {waited:?} after SIGINT with {spp} spp");
}

/// Row 14: SIGINT during a radiosity solve (3000 patches, tolerance 0:
/// it would shoot until its 60 s budget) stops the solve within 5 s; the
/// views show the solution so far (not black), and the status is 130.
#[test]
fn ctrl_c_stops_a_radiosity_solve_and_displays_the_solution_so_far() {
    let dir = scratch();
    let what = ["radiosity", "cornell-box-radiosity.xml", "--render", "view.exr"];
    let rest = ["-D", "res=16", "--patch-count", "3000", "--tolerance", "0", "--time-budget", "60", "--spp", "1", "-q"];
    let (stderr, exr, waited) = interrupted_with_130(dir.path(), what, &rest, Duration::from_millis(1500));
    assert!(stderr.contains("the radiosity solve stopped after"), "{stderr}");
    assert!(mean(&exr) > 0.0, "a black view");
    eprintln!("radiosity: exited {waited:?} after SIGINT");
}

/// Row 14: SIGINT while loading (here: parsing a 4-million-face OBJ) exits
/// at once with status 130 and says that nothing was written.
#[test]
fn ctrl_c_while_loading_exits_at_once() {
    let dir = scratch();
    let obj = format!("v -1 -1 0\nv 1 -1 0\nv 0 1 0\n{}", "f 1 2 3\n".repeat(4_000_000));
    std::fs::write(dir.path().join("big.obj"), obj).unwrap();
    let xml = dir.path().join("scene.xml");
    std::fs::write(&xml, scene_with(r#"<shape type="obj"><string name="filename" value="big.obj"/></shape>"#)).unwrap();
    let exr = dir.path().join("out.exr");
    let child = penumbra()
        .args(["render", "-q", "--spp", "65536"])
        .arg(&xml)
        .arg("-o")
        .arg(&exr)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(100));
    let (output, waited) = interrupt_and_wait(child, Duration::from_secs(5));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    // On a fast machine the load may be over: then the render keeps its samples.
    let while_loading = stderr.contains("before anything was rendered");
    if while_loading {
        assert!(!exr.exists());
    } else {
        assert!(stderr.contains("pixel samples done"), "{stderr}");
    }
    eprintln!("loading: exited {waited:?} after SIGINT (while loading: {while_loading})");
}
