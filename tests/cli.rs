//! The command line: bad input gives a clear error naming the problem and a
//! non-zero exit, never a panic; a good scene writes its EXR and PNG.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn penumbra() -> Command {
    Command::new(env!("CARGO_BIN_EXE_penumbra"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("penumbra-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `xml` as a scene file and renders it; returns (exit ok, stderr).
fn render_text(name: &str, xml: &str, extra: &[&str]) -> (bool, String, PathBuf) {
    let dir = temp_dir(name);
    let scene = dir.join(format!("{name}.xml"));
    std::fs::write(&scene, xml).unwrap();
    let out = dir.join("out.exr");
    let output = penumbra()
        .args(["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--quiet"])
        .args(extra)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{name} panicked: {stderr}");
    (output.status.success(), stderr, out)
}

fn small_scene() -> String {
    format!(
        r#"<scene version="3.0.0">
    <default name="spp" value="2"/>
    {sensor}
    <emitter type="constant"/>
    <shape type="sphere"/>
</scene>"#,
        sensor = common::sensor_xml("45", r#"origin="0,0,4" target="0,0,0" up="0,1,0""#, "$spp", 16, 12)
    )
}

fn expect_error(name: &str, xml: &str, needles: &[&str]) {
    let (ok, stderr, out) = render_text(name, xml, &[]);
    assert!(!ok, "{name}: expected failure");
    for needle in needles {
        assert!(stderr.contains(needle), "{name}: error should mention '{needle}', got: {stderr}");
    }
    assert!(!Path::new(&out).exists(), "{name}: no output may be written");
}

#[test]
fn renders_a_small_scene() {
    let (ok, stderr, out) = render_text("ok", &small_scene(), &[]);
    assert!(ok, "{stderr}");
    assert!(out.exists() && out.with_extension("png").exists());
}

#[test]
fn malformed_xml() {
    expect_error("badxml", "<scene version=\"3.0.0\"><shape type=\"sphere\"></scene>", &["badxml.xml", ":1:"]);
}

#[test]
fn unknown_plugin() {
    let xml = small_scene().replace("<shape type=\"sphere\"/>", "<shape type=\"teapot\"/>");
    expect_error("plugin", &xml, &["plugin.xml:10", "teapot", "supported"]);
}

#[test]
fn unknown_parameter() {
    let xml = small_scene()
        .replace("<shape type=\"sphere\"/>", "<shape type=\"sphere\"><float name=\"radiuss\" value=\"2\"/></shape>");
    expect_error("param", &xml, &["param.xml:10", "radiuss", "radius"]);
}

#[test]
fn missing_mesh_file() {
    let xml = small_scene().replace(
        "<shape type=\"sphere\"/>",
        "<shape type=\"ply\"><string name=\"filename\" value=\"nowhere.ply\"/></shape>",
    );
    expect_error("mesh", &xml, &["mesh.xml:10", "nowhere.ply", "not found"]);
}

#[test]
fn bad_number() {
    let xml = small_scene().replace("value=\"45\"", "value=\"forty-five\"");
    expect_error("number", &xml, &["number.xml:4", "forty-five"]);
}

#[test]
fn undefined_variable() {
    let xml = small_scene().replace("value=\"$spp\"", "value=\"$samples\"");
    expect_error("variable", &xml, &["variable.xml:6", "samples"]);
}

#[test]
fn bad_define_and_missing_scene() {
    let (ok, stderr, _) = render_text("define", &small_scene(), &["-D", "spp"]);
    assert!(!ok && stderr.contains("NAME=VALUE"), "{stderr}");
    let output = penumbra().args(["render", "/nonexistent/scene.xml", "--quiet"]).output().unwrap();
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("/nonexistent/scene.xml"));
}

#[test]
fn help_documents_every_flag() {
    let output = penumbra().args(["render", "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&output.stdout);
    for flag in ["--output", "--spp", "--seed", "--threads", "-D", "--aov", "--quiet"] {
        assert!(text.contains(flag), "--help lacks {flag}:\n{text}");
    }
}

/// Ctrl-C stops the render, writes the image and the exact state; --resume
/// continues it to the same image as an uninterrupted render, bit for bit.
#[test]
fn interrupted_render_resumes_to_the_same_image() {
    let dir = temp_dir("resume");
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.xml");
    let full = dir.join("full.exr");
    let part = dir.join("part.exr");
    let common = ["-D", "res=32", "--spp", "2000", "--seed", "3", "--quiet"];
    let status = penumbra()
        .args(["render", scene.to_str().unwrap(), "-o", full.to_str().unwrap()])
        .args(common)
        .status()
        .unwrap();
    assert!(status.success());
    let state = dir.join("part.exr.state");
    let child = penumbra()
        .args(["render", scene.to_str().unwrap(), "-o", part.to_str().unwrap(), "--checkpoint", "0.01"])
        .args(common)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Interrupt once the render is under way (its first checkpoint exists).
    let started = std::time::Instant::now();
    while !state.exists() && started.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let _ = Command::new("kill").args(["-INT", &child.id().to_string()]).status();
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("pixel samples done"), "{stderr}");
    assert!(part.exists() && state.exists(), "{stderr}");
    let partial = penumbra::film::read_exr(&part).unwrap();
    assert!(partial.all_finite());
    let status = penumbra()
        .args(["render", scene.to_str().unwrap(), "-o", part.to_str().unwrap(), "--resume", state.to_str().unwrap()])
        .args(common)
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(penumbra::film::read_exr(&part).unwrap(), penumbra::film::read_exr(&full).unwrap());
    assert!(!state.exists(), "a finished render removes its state");
    // A state cannot resume another scene or seed.
    let other = penumbra()
        .args(["render", scene.to_str().unwrap(), "-o", part.to_str().unwrap(), "--resume", full.to_str().unwrap()])
        .args(common)
        .output()
        .unwrap();
    assert!(!other.status.success());
}

#[test]
fn checkpoints_are_written_during_the_render() {
    let dir = temp_dir("checkpoint");
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.xml");
    let out = dir.join("cp.exr");
    let status = penumbra()
        .args(["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "-D", "res=64", "--spp", "256"])
        .args(["--checkpoint", "0.05", "--quiet"])
        .status()
        .unwrap();
    assert!(status.success());
    assert!(dir.join("cp.exr.state").exists() && out.exists());
}

#[test]
fn radiosity_saves_a_ply_mesh_and_renders() {
    let dir = temp_dir("radiosity");
    let scene = dir.join("small.xml");
    std::fs::write(&scene, small_scene()).unwrap();
    let (ply, exr) = (dir.join("mesh.ply"), dir.join("view.exr"));
    let output = penumbra()
        .args(["radiosity", scene.to_str().unwrap(), "--patch-count", "100", "--save", ply.to_str().unwrap()])
        .args(["--render", exr.to_str().unwrap(), "--display", "gouraud", "--display", "flat", "--quiet"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    let bytes = std::fs::read(&ply).unwrap();
    let end = bytes.windows(11).position(|w| w == b"end_header\n").expect("PLY header") + 11;
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    let count = |element: &str| -> usize {
        header.split(&format!("element {element} ")).nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap()
    };
    let (vertices, faces) = (count("vertex"), count("face"));
    assert!(header.contains("property uchar red") && header.contains("property float radiosity_r"));
    assert_eq!(bytes.len() - end, vertices * 27 + faces * 13, "binary body size");
    assert!(faces >= 100);
    for display in ["gouraud", "flat"] {
        assert!(dir.join(format!("view.{display}.exr")).exists(), "{display}");
    }

    // --gather-spp repeated: one final-gather render per value, each named by its spp.
    let (fg, summary) = (dir.join("fg.exr"), dir.join("fg.json"));
    let output = penumbra()
        .args(["radiosity", scene.to_str().unwrap(), "--patch-count", "50", "--render", fg.to_str().unwrap()])
        .args(["--display", "final_gather", "--gather-spp", "1", "--gather-spp", "2", "--quiet"])
        .args(["--summary", summary.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    for n in [1, 2] {
        assert!(dir.join(format!("fg.final_gather.spp{n}.exr")).exists(), "spp {n}");
    }
    let json = std::fs::read_to_string(&summary).unwrap();
    assert!(json.contains("\"spp\": 1,") && json.contains("\"spp\": 2,"), "{json}");
}

/// `penumbra compare a b | head -0`: stdout closed before anything is
/// written. The command still finishes normally, with no panic.
#[test]
fn closed_stdout_is_not_a_panic() {
    let (ok, stderr, out) = render_text("pipe", &small_scene(), &[]);
    assert!(ok, "{stderr}");
    let mut child = penumbra()
        .args(["compare", out.to_str().unwrap(), out.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(output.status.success(), "{:?}: {stderr}", output.status);
}

/// A scene with an `ldrfilm` and no `-o` writes SCENE.png (or SCENE.jpg)
/// in the current directory and no EXR; `-o` naming the scene file itself
/// is refused, and the scene is left as it was.
#[test]
fn an_ldrfilm_scene_writes_its_png_and_never_overwrites_an_input() {
    let dir = temp_dir("ldrfilm");
    let xml = small_scene().replace(r#"<film type="hdrfilm">"#, r#"<film type="ldrfilm">"#);
    assert!(xml.contains("ldrfilm"));
    let scene = dir.join("ldr.xml");
    std::fs::write(&scene, &xml).unwrap();
    let output = penumbra().current_dir(&dir).args(["render", "ldr.xml"]).output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    assert!(dir.join("ldr.png").exists() && !dir.join("ldr.exr").exists(), "{stdout}");
    assert!(stdout.contains("wrote       ldr.png"), "{stdout}");
    let jpeg =
        xml.replace(r#"<film type="ldrfilm">"#, r#"<film type="ldrfilm"><string name="file_format" value="jpeg"/>"#);
    std::fs::write(dir.join("jpeg.xml"), &jpeg).unwrap();
    let output = penumbra().current_dir(&dir).args(["render", "jpeg.xml", "--quiet"]).output().unwrap();
    assert!(output.status.success() && dir.join("jpeg.jpg").exists());
    let output = penumbra().current_dir(&dir).args(["render", "ldr.xml", "-o", "ldr.xml", "--quiet"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success() && stderr.contains("refusing to write over a file the scene reads"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), xml);
    std::fs::remove_dir_all(&dir).ok();
}
