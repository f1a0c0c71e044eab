//! `penumbra render --frames N -D name=A:B` (issue 21), through the binary:
//! frame k equals the single render with frame k's -D values bit for bit
//! (path and radiosity), a camera-only sequence builds the BVH once and
//! solves radiosity once, a light-only one keeps the BVH and updates the
//! radiosity solution incrementally, in fewer shots than a fresh solve and
//! to its tolerance; bad input gives clear errors and writes nothing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use penumbra::film::read_exr;

fn penumbra(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_penumbra")).args(args).output().unwrap()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("penumbra-sequence-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn scene(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/moving-lights").join(name);
    path.to_str().unwrap().to_string()
}

/// The scenes with a small radiosity solve, gouraud-shaded.
const RADIOSITY: [&str; 10] =
    ["-D", "integrator=radiosity", "-D", "patch_count=120", "-D", "res=16", "-D", "spp=2", "--threads", "2"];

/// The summary's frame lines: (frame's -D values, the rest of the line).
fn frame_lines(output: &Output) -> Vec<(Vec<String>, String)> {
    let stdout = String::from_utf8_lossy(&output.stdout);
    stdout
        .lines()
        .filter(|l| l.starts_with("frame "))
        .map(|l| {
            let words: Vec<&str> = l.split_whitespace().collect();
            let defines: Vec<String> = words.windows(2).filter(|w| w[0] == "-D").map(|w| w[1].to_string()).collect();
            (defines, l.to_string())
        })
        .collect()
}

fn run_ok(args: &[&str]) -> Output {
    let output = penumbra(args);
    assert!(output.status.success(), "{args:?}: {}", String::from_utf8_lossy(&output.stderr));
    output
}

/// Renders `scene` as a sequence and each frame alone with the -D values
/// the summary printed, and checks every frame's pixels bit for bit.
fn frames_equal_single_renders(scene: &str, dir: &Path, sequence_args: &[&str], common: &[&str]) -> Output {
    let out = dir.join("seq.exr");
    let mut args = vec!["render", scene, "-o", out.to_str().unwrap()];
    args.extend_from_slice(sequence_args);
    args.extend_from_slice(common);
    let output = run_ok(&args);
    let lines = frame_lines(&output);
    assert!(!lines.is_empty(), "{}", String::from_utf8_lossy(&output.stdout));
    for (k, (defines, _)) in lines.iter().enumerate() {
        let single = dir.join(format!("single{k}.exr"));
        let mut args = vec!["render", scene, "-o", single.to_str().unwrap(), "-q"];
        for d in defines {
            args.extend(["-D", d.as_str()]);
        }
        args.extend_from_slice(common);
        run_ok(&args);
        let (a, b) = (read_exr(&dir.join(format!("seq.{k:04}.exr"))).unwrap(), read_exr(&single).unwrap());
        assert_eq!(a.pixels.len(), b.pixels.len());
        let same = a
            .pixels
            .iter()
            .zip(&b.pixels)
            .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits));
        assert!(same, "frame {k} ({defines:?}) differs from its single render");
    }
    output
}

/// A path-traced sequence moving the camera and a light: every frame is
/// its single render, the BVH is built once, the preview is written.
#[test]
fn path_frames_are_single_renders_and_keep_the_bvh() {
    let dir = temp_dir("path");
    let output = frames_equal_single_renders(
        &scene("moving.xml"),
        &dir,
        &["--frames", "3", "-D", "light_x=-0.5:0.5", "-D", "cam_x=-0.3:0.3"],
        &["-D", "res=16", "-D", "spp=4", "--threads", "2"],
    );
    let lines = frame_lines(&output);
    assert_eq!(lines.len(), 3);
    assert!(lines[0].1.contains("built 7 shapes, BVH"), "{}", lines[0].1);
    for (_, line) in &lines[1..] {
        assert!(line.contains("built nothing; reused 7 shapes, BVH"), "{line}");
    }
    assert_eq!(lines[1].0[0], "light_x=0");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("BVH built 1× (reused 2×)"), "{stdout}");
    assert!(dir.join("seq.gif").is_file() && dir.join("seq.0002.png").is_file());
}

/// A camera-only radiosity sequence solves once and every frame is its
/// single render (the solution reused is the one a fresh solve gives).
#[test]
fn radiosity_camera_only_solves_once() {
    let dir = temp_dir("radiosity-camera");
    let output = frames_equal_single_renders(
        &scene("stationary.xml"),
        &dir,
        &["--frames", "3", "-D", "cam_x=-0.6:0.6"],
        &RADIOSITY,
    );
    let lines = frame_lines(&output);
    assert!(lines[0].1.contains("radiosity solved ("), "{}", lines[0].1);
    for (_, line) in &lines[1..] {
        assert!(line.contains("reused 8 shapes, BVH; radiosity reused (0 shots)"), "{line}");
    }
}

/// The shots a frame line reports.
fn shots(line: &str) -> u64 {
    let at = line.find(" shots)").unwrap();
    line[..at].rsplit('(').next().unwrap().parse().unwrap()
}

/// A light-only radiosity sequence keeps the BVH; incrementally, every
/// frame after the first takes fewer shots than the first's fresh solve;
/// with --radiosity-update fresh every frame is its single render.
#[test]
fn radiosity_moving_light_updates_incrementally() {
    let dir = temp_dir("radiosity-light");
    let scene = scene("moving.xml");
    let common = RADIOSITY;
    let out = dir.join("inc.exr");
    let mut args = vec!["render", &scene, "-o", out.to_str().unwrap(), "--frames", "3", "-D", "light_x=-0.5:0.5"];
    args.extend_from_slice(&common);
    let lines = frame_lines(&run_ok(&args));
    let fresh = shots(&lines[0].1);
    for (_, line) in &lines[1..] {
        assert!(line.contains("reused 7 shapes, BVH; radiosity updated ("), "{line}");
        assert!(shots(line) < fresh, "{line}: not fewer shots than the fresh solve's {fresh}");
    }
    let output = frames_equal_single_renders(
        &scene,
        &dir,
        &["--frames", "3", "-D", "light_x=-0.5:0.5", "--radiosity-update", "fresh"],
        &common,
    );
    for (_, line) in &frame_lines(&output)[1..] {
        assert!(line.contains("reused 7 shapes, BVH; radiosity solved ("), "{line}");
    }
}

/// Bad input: clear errors, exit status 1, nothing written.
#[test]
fn bad_sequences_are_refused_with_clear_messages() {
    let dir = temp_dir("bad");
    let out = dir.join("bad.exr");
    let moving = scene("moving.xml");
    let cases: &[(&[&str], &str)] = &[
        (
            &["--frames", "3", "-D", "nowhere=0:1"],
            "animates $nowhere, but the scene declares no <default name=\"nowhere\"",
        ),
        (&["--frames", "0"], "--frames must be at least 1, got 0"),
        (&["--frames", "-2"], "--frames must be at least 1, got -2"),
        (&["--frames", "3", "-D", "light_x=left:right"], "-D light_x=left:right: with --frames, a value A:B"),
        (&["--frames", "3", "--frame-range", "2..5"], "--frame-range 2..5 must be a non-empty range of the 3 frames"),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["render", &moving, "-o", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let output = penumbra(&args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{extra:?} succeeded");
        assert!(stderr.contains(needle), "{extra:?}: expected '{needle}' in: {stderr}");
    }
    // A non-numeric default, named at its line.
    let text = std::fs::read_to_string(&moving)
        .unwrap()
        .replace("<default name=\"light_x\" value=\"0\"/>", "<default name=\"light_x\" value=\"zero\"/>");
    for file in ["box.xml", "integrator-path.xml"] {
        std::fs::copy(scene(file), dir.join(file)).unwrap();
    }
    let bad = dir.join("named.xml");
    std::fs::write(&bad, text).unwrap();
    let output =
        penumbra(&["render", bad.to_str().unwrap(), "-o", out.to_str().unwrap(), "--frames", "2", "-D", "light_x=0:1"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("named.xml:") && stderr.contains("its value 'zero' is not a number"), "{stderr}");
    // An output directory that does not exist fails before any frame.
    let missing = dir.join("no/such/dir/a.exr");
    let output = penumbra(&["render", &moving, "-o", missing.to_str().unwrap(), "--frames", "2", "-D", "res=8"]);
    assert!(String::from_utf8_lossy(&output.stderr).contains("does not exist"));
    let written: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(written.iter().all(|n| !n.to_string_lossy().starts_with("bad.")), "{written:?}");
}

/// Ctrl-C in the middle of a sequence keeps the frames done (EXR and PNG),
/// writes the current frame as far as it got with its state, writes no
/// later frame and no preview, says how to go on, and exits with 130.
#[test]
fn ctrl_c_keeps_the_frames_done_and_the_current_one() {
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    let dir = temp_dir("interrupt");
    let out = dir.join("run.exr");
    let args = [
        "render",
        &scene("moving.xml"),
        "-o",
        out.to_str().unwrap(),
        "--frames",
        "40",
        "-D",
        "light_x=-0.5:0.5",
        "-D",
        "res=16",
        "--time-budget",
        "0.3",
        "--threads",
        "1",
    ];
    let mut child = Command::new(env!("CARGO_BIN_EXE_penumbra"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Until two frames are written (a loaded machine may be slow).
    let start = Instant::now();
    while !dir.join("run.0001.png").exists() && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(100));
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    let sent = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(sent.elapsed() < Duration::from_secs(10), "no exit 10 s after SIGINT");
        std::thread::sleep(Duration::from_millis(10));
    }
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    let at = stderr.find("interrupted in frame ").unwrap_or_else(|| panic!("{stderr}"));
    let k: u32 = stderr[at + 21..].split_whitespace().next().unwrap().parse().unwrap();
    assert!((1..40).contains(&k), "{stderr}");
    assert!(stderr.contains(&format!("--frame-range {k}..40 --resume")), "{stderr}");
    for done in 0..k {
        assert!(dir.join(format!("run.{done:04}.exr")).is_file() && dir.join(format!("run.{done:04}.png")).is_file());
    }
    assert!(dir.join(format!("run.{k:04}.exr")).is_file(), "the current frame is written");
    assert!(dir.join(format!("run.{k:04}.exr.state")).is_file(), "with its state");
    assert!(!dir.join(format!("run.{:04}.exr", k + 1)).exists() && !dir.join("run.gif").exists());
}
