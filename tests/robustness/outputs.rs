//! Outputs never destroy inputs, and numbers are validated where they enter
//! (issue 17, rows 1, 4, 9, 10, 13 and the `compare`-of-NaN, full-disk
//! checkpoint and stale `.OUT.partial-PID-…` parts of row 18). Every test
//! runs the binary on a tiny scene in a scratch directory.

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

use penumbra::film::{read_exr, write_exr, RgbImage};
use penumbra::math::Rgb;

use super::common_cli::{penumbra, scratch};

/// An 8×6 diffuse sphere under `emitter`, 2 samples per pixel.
fn scene_with(emitter: &str, extra: &str) -> String {
    format!(
        r#"<scene version="3.0.0">{emitter}{extra}<shape type="sphere"><bsdf type="diffuse"/></shape>
<sensor type="perspective"><transform name="to_world"><lookat origin="0,0,4" target="0,0,0" up="0,1,0"/></transform>
<sampler type="independent"><integer name="sample_count" value="2"/></sampler><film type="hdrfilm">
<integer name="width" value="8"/><integer name="height" value="6"/><rfilter type="box"/></film></sensor></scene>"#
    )
}

/// The tiny scene written to DIR/s.xml.
fn tiny_scene(dir: &Path) -> PathBuf {
    let path = dir.join("s.xml");
    std::fs::write(&path, scene_with(r#"<emitter type="constant"/>"#, "")).unwrap();
    path
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Runs `penumbra ARGS` in `dir`.
fn run(dir: &Path, args: &[&str]) -> Output {
    penumbra().current_dir(dir).args(args).output().unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// Asserts a clean failure (exit 1, one `error:` naming every needle, no
/// panic).
fn assert_fails(output: &Output, needles: &[&str]) {
    let text = stderr(output);
    assert_eq!(output.status.code(), Some(1), "{text}");
    assert!(text.contains("error: ") && !text.contains("panicked"), "{text}");
    for needle in needles {
        assert!(text.contains(needle), "expected '{needle}' in: {text}");
    }
}

/// The names in `dir`, sorted (hidden ones too: temporaries start with '.').
fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// Asserts that no temporary (`.NAME.partial-…`) or probe file is left.
fn assert_no_temporaries(dir: &Path) {
    let stray: Vec<String> =
        entries(dir).into_iter().filter(|n| n.contains(".partial-") || n.contains("probe")).collect();
    assert!(stray.is_empty(), "temporaries left: {stray:?}");
}

/// A w×h image of one value.
fn flat_image(w: u32, h: u32, value: f32) -> RgbImage {
    let mut image = RgbImage::new(w, h);
    image.pixels.iter_mut().for_each(|p| *p = Rgb::splat(value));
    image
}

/// Row 1: huge finite durations are "no limit in practice" (saturated),
/// never a panic; what is no positive number is refused by name.
#[test]
fn huge_durations_saturate_and_bad_ones_are_named() {
    let dir = scratch();
    let scene = tiny_scene(dir.path());
    for args in [
        &["render", "s.xml", "-o", "a.exr", "--time-budget", "1e20", "--spp", "2", "-q"][..],
        &["render", "s.xml", "-o", "b.exr", "--checkpoint", "1e20", "-q"],
        &["radiosity", "s.xml", "--time-budget", "1e300", "-q"],
    ] {
        let output = run(dir.path(), args);
        assert!(output.status.success(), "{args:?}: {}", stderr(&output));
    }
    let xml = scene_with(
        r#"<emitter type="constant"/>"#,
        r#"<integrator type="radiosity"><float name="time_budget" value="1e300"/></integrator>"#,
    );
    std::fs::write(dir.path().join("r.xml"), xml).unwrap();
    let output = run(dir.path(), &["render", "r.xml", "-o", "r.exr", "-q"]);
    assert!(output.status.success(), "{}", stderr(&output));
    for (flag, value) in
        [("--time-budget", "nan"), ("--time-budget", "inf"), ("--checkpoint", "0"), ("--checkpoint", "-1")]
    {
        let output = run(dir.path(), &["render", s(&scene), "-o", "c.exr", &format!("{flag}={value}"), "-q"]);
        let text = stderr(&output);
        assert!(!output.status.success() && text.contains(flag) && !text.contains("panicked"), "{text}");
    }
}

/// Row 4: a z-test needs at least one sample per pixel on both sides:
/// `--test-spp 0` and `"spp": 0` in the reference's JSON are refused (they
/// made an image with z = 58 "consistent").
#[test]
fn compare_needs_at_least_one_sample_per_pixel() {
    let dir = scratch();
    let d = dir.path();
    write_exr(&d.join("bad.exr"), &flat_image(16, 16, 2.0), &[]).unwrap();
    write_exr(&d.join("v.exr"), &flat_image(16, 16, 0.1), &[]).unwrap();
    write_exr(&d.join("ref.exr"), &flat_image(16, 16, 1.0), &[]).unwrap();
    write_exr(&d.join("ref.var.exr"), &flat_image(16, 16, 0.1), &[]).unwrap();
    std::fs::write(d.join("ref.json"), r#"{"spp": 64}"#).unwrap();
    let compare = |spp: &str| run(d, &["compare", "bad.exr", "ref.exr", "--test-variance", "v.exr", "--test-spp", spp]);
    // The setting is sound: with 16 spp the images are told apart.
    let output = compare("16");
    assert!(stdout(&output).contains("DIFFERENT"), "{}", stdout(&output));
    assert_fails(&compare("0"), &["--test-spp must be at least 1, got 0"]);
    assert_fails(&compare("nan"), &["--test-spp must be at least 1"]);
    std::fs::write(d.join("ref.json"), r#"{"spp": 0}"#).unwrap();
    assert_fails(&compare("16"), &["ref.json", "\"spp\" must be at least 1, got 0"]);
}

/// Row 18: the metrics of an image with NaN or infinite values say so and
/// the comparison fails (it reported "max |Δ| 0, SMAPE 0").
#[test]
fn compare_of_a_non_finite_image_is_not_clean() {
    let dir = scratch();
    let d = dir.path();
    let mut nan = flat_image(4, 4, 1.0);
    nan.pixels[3] = Rgb::new(f32::NAN, f32::INFINITY, 1.0);
    write_exr(&d.join("nan.exr"), &nan, &[]).unwrap();
    write_exr(&d.join("ref.exr"), &flat_image(4, 4, 1.0), &[]).unwrap();
    let output = run(d, &["compare", "nan.exr", "ref.exr"]);
    assert_fails(&output, &["nan.exr holds 2 NaN or infinite values", "not valid"]);
    assert!(stdout(&output).contains("non-finite  test 2, reference 0 of 48 values"), "{}", stdout(&output));
    let output = run(d, &["compare", "ref.exr", "nan.exr"]);
    assert_fails(&output, &["nan.exr holds 2 NaN or infinite values"]);
    assert!(run(d, &["compare", "ref.exr", "ref.exr"]).status.success());
}

/// Row 9: no output is an input or another output; what is written is
/// what the name says.
#[test]
fn outputs_never_overwrite_inputs_or_each_other() {
    let dir = scratch();
    let d = dir.path();
    let scene = tiny_scene(d);
    let scene_bytes = std::fs::read(&scene).unwrap();
    // -o SCENE.xml (the scene was overwritten with EXR data).
    assert_fails(
        &run(d, &["render", "s.xml", "-o", "s.xml", "-q"]),
        &["s.xml: refusing to write over a file the scene reads"],
    );
    // Through a symlink and a hard link.
    std::os::unix::fs::symlink(&scene, d.join("link.exr")).unwrap();
    std::fs::hard_link(&scene, d.join("hard.exr")).unwrap();
    for name in ["link.exr", "hard.exr"] {
        assert_fails(
            &run(d, &["render", "s.xml", "-o", name, "-q"]),
            &["refusing to write over a file the scene reads"],
        );
    }
    std::fs::remove_file(d.join("link.exr")).unwrap();
    std::fs::remove_file(d.join("hard.exr")).unwrap();
    // --side-by-side X.exr -o X.exr (a PNG named X.exr replaced the EXR).
    assert_fails(
        &run(d, &["render", "s.xml", "--side-by-side", "x.exr", "-o", "x.exr", "-q"]),
        &["x.exr (-o) and x.exr (--side-by-side) are the same file"],
    );
    assert_fails(
        &run(d, &["render", "s.xml", "--side-by-side", "y.exr", "-o", "out.exr", "-q"]),
        &["--side-by-side: y.exr a PNG image is written there, so its name must end in .png"],
    );
    // --convergence X -o X.
    write_exr(&d.join("ref.exr"), &flat_image(8, 6, 1.0), &[]).unwrap();
    assert_fails(
        &run(d, &["render", "s.xml", "--reference", "ref.exr", "--convergence", "x", "-o", "x", "-q"]),
        &["x (-o) and x (--convergence) are the same file"],
    );
    // -o of the reference, and an EXR named .xml.
    assert_fails(
        &run(d, &["render", "s.xml", "--reference", "ref.exr", "-o", "ref.exr", "-q"]),
        &["refusing to write over the reference"],
    );
    assert_fails(
        &run(d, &["render", "s.xml", "-o", "other.xml", "-q"]),
        &["-o: other.xml an OpenEXR image is written there"],
    );
    // merge a.exr b.exr -o a.exr (an input part destroyed).
    for (name, samples) in [("a.exr", "0..1"), ("b.exr", "1..2")] {
        assert!(run(d, &["render", "s.xml", "--samples", samples, "-o", name, "-q"]).status.success());
    }
    let part = std::fs::read(d.join("a.exr")).unwrap();
    assert_fails(
        &run(d, &["merge", "a.exr", "b.exr", "-o", "a.exr"]),
        &["a.exr: refusing to write over a part to merge"],
    );
    assert_fails(&run(d, &["merge", "a.exr", "b.exr", "-o", "m.exr", "--part", "m.exr"]), &["are the same file"]);
    assert_eq!(std::fs::read(d.join("a.exr")).unwrap(), part, "the part is unchanged");
    // A merged part may replace an input part: it holds it.
    assert!(run(d, &["merge", "a.exr", "b.exr", "-o", "m.exr", "--part", "a.exr"]).status.success());
    assert_eq!(std::fs::read(&scene).unwrap(), scene_bytes, "the scene is unchanged");
    assert!(!d.join("x.exr").exists() && !d.join("x").exists() && !d.join("other.xml").exists());
    assert_no_temporaries(d);
}

/// Row 9: `-o out.png` writes the 8-bit image alone, as --help says (the
/// summary said "wrote out.png and out.png").
#[test]
fn an_ldr_output_is_the_8_bit_image_alone() {
    let dir = scratch();
    let d = dir.path();
    tiny_scene(d);
    let output = run(d, &["render", "s.xml", "-o", "out.png"]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(stdout(&output).contains("wrote       out.png\n"), "{}", stdout(&output));
    assert!(std::fs::read(d.join("out.png")).unwrap().starts_with(b"\x89PNG"));
    assert_eq!(entries(d), ["out.png", "s.xml"]);
}

/// Row 10: a missing or read-only directory fails in milliseconds, before
/// the render or the solve, naming the flag (the error came after the work,
/// and nothing was kept). The render asked for would take minutes.
#[test]
fn bad_output_directories_fail_before_the_work() {
    let dir = scratch();
    let d = dir.path();
    tiny_scene(d);
    write_exr(&d.join("ref.exr"), &flat_image(8, 6, 1.0), &[]).unwrap();
    let long = ["--spp", "100000000", "-q"];
    let mut cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["render", "s.xml", "-o", "missing/dir/o.exr"],
            "-o missing/dir/o.exr: the directory missing/dir does not exist",
        ),
        (
            vec!["render", "s.xml", "-o", "o.exr", "--reference", "ref.exr", "--convergence", "missing/c.csv"],
            "--convergence missing/c.csv: the directory missing does not exist",
        ),
        (vec!["render", "s.xml", "-o", "s.xml/o.exr"], "s.xml is not a directory"),
    ];
    // A read-only directory: one that refuses a new file even to root
    // (sysfs), and one made read-only (unless root, who may write there).
    let read_only = d.join("ro");
    std::fs::create_dir(&read_only).unwrap();
    std::fs::set_permissions(&read_only, std::os::unix::fs::PermissionsExt::from_mode(0o555)).unwrap();
    let root = std::fs::write(read_only.join("probe"), b"").is_ok();
    if !root {
        cases
            .push((vec!["render", "s.xml", "-o", "ro/o.exr"], "-o ro/o.exr: cannot create a file in the directory ro"));
    } else {
        eprintln!("note: running as root: the chmod-ed read-only directory case is skipped (root writes there)");
    }
    if std::fs::write("/sys/penumbra-probe", b"").is_err() && Path::new("/sys").is_dir() {
        cases.push((
            vec!["render", "s.xml", "-o", "/sys/o.exr"],
            "-o /sys/o.exr: cannot create a file in the directory /sys",
        ));
    }
    for (mut args, message) in cases {
        args.extend(long);
        let start = Instant::now();
        let output = run(d, &args);
        assert!(start.elapsed() < Duration::from_secs(5), "{args:?} took {:?}", start.elapsed());
        assert_fails(&output, &[message]);
    }
    let start = Instant::now();
    let output = run(d, &["radiosity", "s.xml", "--save", "missing/m.ply", "--render", "v.exr", "-q"]);
    assert!(start.elapsed() < Duration::from_secs(5));
    assert_fails(&output, &["--save missing/m.ply: the directory missing does not exist"]);
    assert!(!d.join("v.exr").exists(), "nothing rendered");
    assert_fails(&run(d, &["radiosity", "s.xml", "--summary", "sum.txt"]), &["--summary: sum.txt a JSON summary"]);
    assert_fails(&run(d, &["merge", "ref.exr", "-o", "missing/m.exr"]), &["-o missing/m.exr: the directory missing"]);
    let output = run(d, &["compare", "ref.exr", "ref.exr", "--diff", "missing/d.png"]);
    assert_fails(&output, &["--diff missing/d.png: the directory missing does not exist"]);
    assert!(stdout(&output).is_empty(), "refused before comparing");
    std::fs::set_permissions(&read_only, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    assert_no_temporaries(d);
}

/// Row 18: temporaries of a killed run (`.OUT.partial-PID-…`, PID no
/// longer running) are removed by the next run writing OUT, with a note;
/// one of a running process is reported and left.
#[test]
fn stale_temporaries_are_cleaned_at_the_next_run() {
    let dir = scratch();
    let d = dir.path();
    tiny_scene(d);
    // PIDs above the kernel's largest (2²²) never run; PID 1 always does.
    let stale = [".o.exr.partial-4999999-a1b2c3", ".o.png.partial-4999998-xyz", ".o.exr.state.partial-4999997-q"];
    for name in stale {
        std::fs::write(d.join(name), b"half an image").unwrap();
    }
    std::fs::write(d.join(".o.exr.partial-1-live"), b"x").unwrap();
    let output = run(d, &["render", "s.xml", "-o", "o.exr", "-q"]);
    let text = stderr(&output);
    assert!(output.status.success(), "{text}");
    for name in stale {
        assert!(!d.join(name).exists(), "{name} left");
        assert!(text.contains(&format!("note: removed {name}")) || text.contains(name), "{text}");
    }
    assert!(text.contains("process 4999999 (no longer running)"), "{text}");
    assert!(text.contains("written by process 1, which may still be running"), "{text}");
    assert!(d.join(".o.exr.partial-1-live").exists());
    std::fs::remove_file(d.join(".o.exr.partial-1-live")).unwrap();
    assert_eq!(entries(d), ["o.exr", "o.png", "s.xml"]);
}

/// Row 18: a checkpoint on a full disk. The write of the state fails
/// (simulated by a file size limit, `ulimit -f`, with SIGXFSZ ignored so
/// the write returns EFBIG as on a full disk): the image is written first
/// and kept, the error names the state and the files written, the exit is 1
/// (a file asked for is missing), and no temporary is left.
#[test]
fn a_failed_state_write_keeps_the_image_and_says_so() {
    let dir = scratch();
    let d = dir.path();
    tiny_scene(d);
    // 8 blocks of 512 bytes: the EXR (~800 bytes) and PNG fit, the state
    // (~18 kB) does not.
    let command = format!("trap '' XFSZ; ulimit -f 8; exec '{}' \"$@\"", env!("CARGO_BIN_EXE_penumbra"));
    let output = std::process::Command::new("sh")
        .current_dir(d)
        .args(["-c", &command, "sh", "render", "s.xml", "-o", "o.exr", "--checkpoint", "1000", "-q"])
        .output()
        .unwrap();
    assert_fails(&output, &["cannot write o.exr.state", "(written: o.exr, o.png)"]);
    let image = read_exr(&d.join("o.exr")).unwrap();
    assert!(image.width == 8 && image.all_finite(), "a complete image");
    assert!(!d.join("o.exr.state").exists());
    assert_no_temporaries(d);
}

/// Row 13: an envmap whose pixels are all −1 (it rendered with mean −0.92)
/// and a texture with NaN and negative texels: the values are set to 0 with
/// a warning naming the file and the count; a negative `rgb` radiance stays
/// an error.
#[test]
fn negative_and_non_finite_image_values_are_cleared_with_a_warning() {
    let dir = scratch();
    let d = dir.path();
    write_exr(&d.join("env.exr"), &flat_image(8, 4, -1.0), &[]).unwrap();
    let envmap = r#"<emitter type="envmap"><string name="filename" value="env.exr"/></emitter>"#;
    std::fs::write(d.join("env.xml"), scene_with(envmap, "")).unwrap();
    let output = run(d, &["render", "env.xml", "-o", "env-out.exr", "-q"]);
    let text = stderr(&output);
    assert!(output.status.success(), "{text}");
    assert!(text.contains("warning: ") && text.contains("env.exr") && text.contains("96 negative"), "{text}");
    assert!(text.contains("values of 96 set to 0"), "{text}");
    let image = read_exr(&d.join("env-out.exr")).unwrap();
    assert!(image.pixels.iter().all(|p| p.to_array().iter().all(|&v| v >= 0.0)), "no negative radiance");

    let mut texture = flat_image(4, 4, 0.5);
    texture.pixels[0] = Rgb::new(f32::NAN, -0.25, 0.5);
    write_exr(&d.join("tex.exr"), &texture, &[]).unwrap();
    let textured = r#"<emitter type="constant"/><shape type="rectangle"><bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="tex.exr"/></texture></bsdf></shape>"#;
    std::fs::write(d.join("tex.xml"), scene_with(textured, "")).unwrap();
    let output = run(d, &["render", "tex.xml", "-o", "tex-out.exr", "-q"]);
    let text = stderr(&output);
    assert!(output.status.success(), "{text}");
    assert!(
        text.contains("tex.exr") && text.contains("1 negative and 1 non-finite (NaN, ±inf) values of 48 set to 0"),
        "{text}"
    );

    let negative = r#"<emitter type="constant"><rgb name="radiance" value="-1"/></emitter>"#;
    std::fs::write(d.join("neg.xml"), scene_with(negative, "")).unwrap();
    assert_fails(&run(d, &["render", "neg.xml", "-o", "neg.exr", "-q"]), &["'radiance' must be non-negative"]);
}
