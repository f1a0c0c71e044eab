//! Bounded resources (issue 17, rows 5–8, 16, 17 and the non-regular files
//! of row 18): every size from a file, flag or parameter is checked against
//! the memory budget before allocating, non-regular files are refused by
//! name, thread counts are capped.
//!
//! Every run here is under an address-space limit the test sets itself
//! (`ulimit -v`, [`GUARD_KIB`]): an allocation the checks missed would
//! abort the process (a signal, no exit code) instead of failing the
//! assertions quietly, and the machine's memory size does not matter (the
//! budgets are `--memory-limit` or the `ulimit` itself).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use super::common_cli::{penumbra, scenes_dir, scratch};

/// The address-space limit every run gets (KiB): the binary with its
/// threads and a small scene fits in it with room to spare.
const GUARD_KIB: u64 = 1_500_000;

/// `penumbra ARGS` under `ulimit -v kib` (set by bash before exec).
fn run_limited(kib: u64, args: &[&str]) -> Output {
    let bin = penumbra().get_program().to_owned();
    let mut cmd = Command::new("bash");
    cmd.arg("-c").arg(format!("ulimit -v {kib} && exec \"$0\" \"$@\"")).arg(bin).args(args);
    cmd.output().expect("bash runs")
}

/// `penumbra ARGS` under the guard limit.
fn run(args: &[&str]) -> Output {
    run_limited(GUARD_KIB, args)
}

/// Asserts a clean failure (exit 1, one error, no panic, no abort) whose
/// message contains every one of `needles`; returns stderr.
#[track_caller]
fn assert_refused(output: &Output, needles: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(1), "expected exit 1 (not an abort or success): {stderr}");
    assert!(stderr.contains("error: ") && !stderr.contains("panicked"), "{stderr}");
    for needle in needles {
        assert!(stderr.contains(needle), "expected '{needle}' in: {stderr}");
    }
    stderr
}

/// A scene with a `width`×`height` film, a sphere and a light, and
/// `extra` XML inside the scene.
fn scene(dir: &Path, name: &str, width: u32, height: u32, extra: &str) -> PathBuf {
    let path = dir.join(name);
    let xml = format!(
        r#"<scene version="3.0.0">
<sensor type="perspective"><transform name="to_world"><lookat origin="0,0,4" target="0,0,0" up="0,1,0"/></transform>
<film type="hdrfilm"><integer name="width" value="{width}"/><integer name="height" value="{height}"/></film>
<sampler type="independent"><integer name="sample_count" value="2"/></sampler></sensor>
<emitter type="constant"/>
<shape type="sphere"/>
{extra}
</scene>"#
    );
    std::fs::write(&path, xml).unwrap();
    path
}

/// Renders a [`scene`] of `size`² pixels with `extra` to DIR/o.exr, quietly,
/// with the further `args`, under the guard limit.
fn render(dir: &Path, size: u32, extra: &str, args: &[&str]) -> Output {
    let file = scene(dir, "s.xml", size, size, extra);
    let out = dir.join("o.exr");
    run(&[&["render", s(&file), "-o", s(&out), "--quiet"][..], args].concat())
}

/// An uncompressed scan-line EXR header declaring a `width`×`height` RGB
/// half data window, and no pixels: about 300 bytes.
fn huge_exr(path: &Path, width: i32, height: i32) {
    fn attribute(out: &mut Vec<u8>, name: &str, kind: &str, data: &[u8]) {
        for s in [name, kind] {
            out.extend_from_slice(s.as_bytes());
            out.push(0);
        }
        out.extend_from_slice(&(data.len() as i32).to_le_bytes());
        out.extend_from_slice(data);
    }
    let window: Vec<u8> = [0, 0, width - 1, height - 1].iter().flat_map(|v: &i32| v.to_le_bytes()).collect();
    let mut channels = Vec::new();
    for c in ["B", "G", "R"] {
        channels.extend_from_slice(c.as_bytes());
        channels.push(0);
        channels.extend_from_slice(&1i32.to_le_bytes()); // half
        channels.extend_from_slice(&[0; 4]);
        channels.extend_from_slice(&1i32.to_le_bytes());
        channels.extend_from_slice(&1i32.to_le_bytes());
    }
    channels.push(0);
    let mut out = Vec::new();
    out.extend_from_slice(&20000630i32.to_le_bytes());
    out.extend_from_slice(&2i32.to_le_bytes());
    attribute(&mut out, "channels", "chlist", &channels);
    attribute(&mut out, "compression", "compression", &[0]);
    attribute(&mut out, "dataWindow", "box2i", &window);
    attribute(&mut out, "displayWindow", "box2i", &window);
    attribute(&mut out, "lineOrder", "lineOrder", &[0]);
    attribute(&mut out, "pixelAspectRatio", "float", &1f32.to_le_bytes());
    attribute(&mut out, "screenWindowCenter", "v2f", &[0; 8]);
    attribute(&mut out, "screenWindowWidth", "float", &1f32.to_le_bytes());
    out.push(0);
    std::fs::write(path, out).unwrap();
}

/// A PNG of one IHDR chunk declaring `width`×`height` 8-bit RGB pixels, and
/// an IEND.
fn huge_png(path: &Path, width: u32, height: u32) {
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8], data: &[u8]| {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut crc = flate2::Crc::new();
        crc.update(kind);
        crc.update(data);
        out.extend_from_slice(kind);
        out.extend_from_slice(data);
        out.extend_from_slice(&crc.sum().to_be_bytes());
    };
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&width.to_be_bytes());
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    chunk(b"IHDR", &ihdr);
    // The decoder reads the header up to the first image data.
    chunk(b"IDAT", &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]);
    chunk(b"IEND", &[]);
    std::fs::write(path, out).unwrap();
}

/// A FIFO at `path`, or None where `mkfifo` is missing.
fn fifo(path: &Path) -> Option<PathBuf> {
    let made = Command::new("mkfifo").arg(path).status().map(|s| s.success()).unwrap_or(false);
    if !made {
        eprintln!("note: mkfifo unavailable; skipping the FIFO case");
    }
    made.then(|| path.to_path_buf())
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Row 5 and 18: the scene itself as /dev/zero, a directory or a FIFO is
/// refused by kind, at once (a FIFO is not even opened: that would block).
#[test]
fn a_scene_that_is_not_a_regular_file_is_refused_by_kind() {
    let dir = scratch();
    let out = dir.path().join("o.exr");
    let output = run(&["render", "/dev/zero", "-o", s(&out)]);
    assert_refused(&output, &["/dev/zero", "character device", "not a regular file"]);
    let output = run(&["render", s(dir.path()), "-o", s(&out)]);
    assert_refused(&output, &[s(dir.path()), "a directory"]);
    if let Some(pipe) = fifo(&dir.path().join("pipe.xml")) {
        let start = Instant::now();
        let output = run(&["render", s(&pipe), "-o", s(&out)]);
        assert_refused(&output, &["pipe.xml", "named pipe (FIFO)"]);
        assert!(start.elapsed() < Duration::from_secs(5));
    }
    assert!(!out.exists());
}

/// Row 18: `<include>`, a mesh, a texture, an envmap and a spectrum file
/// that are a directory, /dev/zero or a FIFO: refused, naming the file.
/// (Directory and /dev/zero cases are also in tests/bad_input.)
#[test]
fn inputs_named_by_the_scene_that_are_not_regular_files_are_refused() {
    let dir = scratch();
    let pipe = fifo(&dir.path().join("pipe"));
    let mut targets = vec![("/dev/zero".to_string(), "character device"), (s(dir.path()).to_string(), "a directory")];
    if let Some(p) = &pipe {
        targets.push((s(p).to_string(), "named pipe (FIFO)"));
    }
    for (target, kind) in &targets {
        let cases = [
            (format!(r#"<include filename="{target}"/>"#), "cannot read included file"),
            (format!(r#"<shape type="obj"><string name="filename" value="{target}"/></shape>"#), "mesh file"),
            (
                format!(
                    r#"<shape type="sphere"><bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="{target}"/></texture></bsdf></shape>"#
                ),
                "texture file",
            ),
            (
                format!(r#"<emitter type="envmap"><string name="filename" value="{target}"/></emitter>"#),
                "environment map",
            ),
            (
                format!(
                    r#"<shape type="sphere"><bsdf type="diffuse"><spectrum name="reflectance" filename="{target}"/></bsdf></shape>"#
                ),
                "spectrum file",
            ),
        ];
        for (extra, what) in cases {
            let start = Instant::now();
            let output = render(dir.path(), 8, &extra, &[]);
            assert_refused(&output, &[what, target, kind, "not a regular file"]);
            assert!(start.elapsed() < Duration::from_secs(5), "{extra}");
        }
    }
}

/// Row 18: a render state and a reference that are not regular files.
#[test]
fn a_state_or_reference_that_is_not_a_regular_file_is_refused() {
    let dir = scratch();
    let output = render(dir.path(), 8, "", &["--resume", "/dev/zero"]);
    assert_refused(&output, &["/dev/zero", "not a regular file"]);
    let output = render(dir.path(), 8, "", &["--reference", s(dir.path())]);
    assert_refused(&output, &["a directory"]);
    let output = run(&["compare", "/dev/zero", "/dev/zero"]);
    assert_refused(&output, &["/dev/zero", "not a regular file"]);
}

/// Row 8: a 4096² film (16 GiB of sample statistics) under `ulimit -v 2000000`
/// is refused naming the film and the address-space limit; and under
/// `--memory-limit`, naming the flag.
#[test]
fn a_film_beyond_the_address_space_limit_is_refused() {
    let dir = scratch();
    let file = scene(dir.path(), "big.xml", 4096, 4096, "");
    let out = dir.path().join("o.exr");
    let output = run_limited(2_000_000, &["render", s(&file), "-o", s(&out), "--quiet"]);
    assert_refused(&output, &["big.xml:3:", "4096×4096 film", "memory budget", "ulimit -v"]);
    let output = run(&["render", s(&file), "-o", s(&out), "--quiet", "--memory-limit", "1G"]);
    assert_refused(&output, &["4096×4096 film", "1.0 GiB (--memory-limit)"]);
    assert!(!out.exists());
}

/// `--memory-limit` on every allocating subcommand, its SIZE parsed (bad
/// sizes refused by the flag's parser), and a budget that fits renders.
#[test]
fn memory_limit_is_a_size_and_a_small_scene_fits_a_small_budget() {
    let dir = scratch();
    let output = render(dir.path(), 16, "", &["--memory-limit", "64M"]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    for bad in ["0", "2X", "-1G", "lots"] {
        let output = render(dir.path(), 16, "", &[&format!("--memory-limit={bad}")]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{bad}: {stderr}");
        assert!(stderr.contains("--memory-limit"), "{bad}: {stderr}");
    }
    for sub in ["render", "radiosity", "compare", "merge"] {
        let output = penumbra().args([sub, "--help"]).output().unwrap();
        assert!(String::from_utf8_lossy(&output.stdout).contains("--memory-limit"), "{sub} --help");
    }
}

/// Row 6: a 300-byte EXR declaring 100000×100000 pixels as a texture, an
/// envmap, a `--reference`, to `compare` and to `merge`: refused from its
/// header, naming the file and the size, under a small budget (the guard
/// limit would abort the run if the pixels were allocated).
#[test]
fn an_exr_declaring_a_huge_data_window_is_refused_from_its_header() {
    let dir = scratch();
    let huge = dir.path().join("huge.exr");
    huge_exr(&huge, 100_000, 100_000);
    assert!(std::fs::metadata(&huge).unwrap().len() < 400);
    let out = dir.path().join("o.exr");
    let limit = ["--memory-limit", "512M"];
    let texture = format!(
        r#"<shape type="sphere"><bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="{}"/></texture></bsdf></shape>"#,
        s(&huge)
    );
    let envmap = format!(r#"<emitter type="envmap"><string name="filename" value="{}"/></emitter>"#, s(&huge));
    for (extra, what) in [(texture, "texture file"), (envmap, "environment map")] {
        let output = render(dir.path(), 8, &extra, &limit);
        assert_refused(&output, &[what, "huge.exr", "100000×100000 image", "memory budget is 512.0 MiB"]);
    }
    let output = render(dir.path(), 8, "", &[&["--reference", s(&huge)][..], &limit].concat());
    assert_refused(&output, &["huge.exr", "100000×100000 image"]);
    let output = run(&[&["compare", s(&huge), s(&huge)][..], &limit].concat());
    assert_refused(&output, &["huge.exr", "100000×100000 image"]);
    let output = run(&[&["merge", s(&huge), "-o", s(&out)][..], &limit].concat());
    assert_refused(&output, &["huge.exr", "100000×100000 image"]);
    // And without the flag: the guard limit itself is the budget.
    let output = run(&["compare", s(&huge), s(&huge)]);
    assert_refused(&output, &["huge.exr", "100000×100000 image", "ulimit -v"]);
    assert!(!out.exists());
}

/// PNG dimensions go through the same budget (the decoder's own limit is it too).
#[test]
fn a_png_declaring_a_huge_image_is_refused_by_the_budget() {
    let dir = scratch();
    let png = dir.path().join("huge.png");
    huge_png(&png, 60_000, 60_000);
    let texture = format!(
        r#"<shape type="sphere"><bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="{}"/></texture></bsdf></shape>"#,
        s(&png)
    );
    let output = render(dir.path(), 8, &texture, &["--memory-limit", "256M"]);
    assert_refused(&output, &["huge.png", "60000×60000 image", "256.0 MiB (--memory-limit)"]);
}

/// Row 17: radiosity flags that make no sense are refused naming the flag
/// and its valid range (`--rays 0` gave a solution 22% too bright).
#[test]
fn senseless_radiosity_flags_are_refused_naming_flag_and_range() {
    let cornell = scenes_dir().join("cornell-box-radiosity.xml");
    for (flags, needles) in [
        (&["--form-factors", "rays", "--rays", "0"][..], &["--rays must be in [1, 65536], got 0"][..]),
        (&["--tolerance", "nan"], &["--tolerance must be ≥ 0, got NaN"]),
        (&["--tolerance=-1"], &["--tolerance must be ≥ 0, got -1"]),
        (&["--patch-size", "0"], &["--patch-size must be a positive, finite length, got 0"]),
        (&["--patch-size", "inf"], &["--patch-size must be a positive, finite length"]),
        (&["--subdivision", "0"], &["--subdivision must be in [1, 64], got 0"]),
        (&["--hemicube-resolution", "0"], &["--hemicube-resolution must be in [2, 8192], got 0"]),
    ] {
        let start = Instant::now();
        let output = run(&[&["radiosity", s(&cornell), "--quiet"][..], flags].concat());
        assert_refused(&output, needles);
        assert!(start.elapsed() < Duration::from_secs(5), "{flags:?}");
    }
}

/// Row 7: flags implying gigabytes (`--patch-count 1000000000`,
/// `--patch-size 1e-6`, `--subdivision 1000000`, `--hemicube-resolution
/// 1000000`) are refused before meshing, naming the flag and, for sizes
/// within the ranges, the memory needed against the budget.
#[test]
fn radiosity_flags_implying_huge_allocations_are_refused_before_meshing() {
    let cornell = scenes_dir().join("cornell-box-radiosity.xml");
    for (flags, needles) in [
        (&["--patch-count", "1000000000"][..], &["--patch-count must be in [1, 50000000]"][..]),
        (&["--subdivision", "1000000"], &["--subdivision must be in [1, 64]"]),
        (&["--hemicube-resolution", "1000000"], &["--hemicube-resolution must be in [2, 8192]"]),
        (
            &["--patch-size", "1e-6", "--memory-limit", "1G"],
            &["--patch-size 0.000001 (", "patches) needs about", "GiB of memory", "1.0 GiB (--memory-limit)"],
        ),
        (&["--patch-count", "50000000", "--memory-limit", "1G"], &["--patch-count 50000000", "needs about"]),
        (
            &["--patch-count", "1000", "--subdivision", "64", "--memory-limit", "1G"],
            &["--patch-count 1000 with --subdivision 64", "elements) needs about"],
        ),
        (
            &["--hemicube-resolution", "8192", "--memory-limit", "512M"],
            &["--hemicube-resolution 8192", "hemicubes) needs about", "512.0 MiB (--memory-limit)"],
        ),
    ] {
        let start = Instant::now();
        let output = run(&[&["radiosity", s(&cornell), "--quiet"][..], flags].concat());
        assert_refused(&output, needles);
        assert!(start.elapsed() < Duration::from_secs(5), "{flags:?}");
    }
    // Without the flag, the guard's address-space limit is the budget.
    let output = run(&["radiosity", s(&cornell), "--quiet", "--patch-size", "1e-6"]);
    assert_refused(&output, &["--patch-size 0.000001", "ulimit -v"]);
}

/// Row 17: Gauss–Seidel with 20000 patches was refused after 38 s of form
/// factors; now before any.
#[test]
fn gauss_seidel_beyond_its_matrix_is_refused_before_work() {
    let cornell = scenes_dir().join("cornell-box-radiosity.xml");
    let start = Instant::now();
    let output = run(&["radiosity", s(&cornell), "--quiet", "--solver", "gauss_seidel", "--patch-count", "20000"]);
    assert_refused(&output, &["--solver gauss_seidel", "--patch-count 20000", "form factors", "progressive or jacobi"]);
    assert!(start.elapsed() < Duration::from_secs(3), "took {:?}", start.elapsed());
}

/// The XML parameters are validated as the flags are (one table): the
/// scene's values are named as the scene's parameters.
#[test]
fn the_scenes_radiosity_parameters_are_checked_like_the_flags() {
    let dir = scratch();
    let radiosity = |params: &str| format!(r#"<integrator type="radiosity">{params}</integrator>"#);
    let output = render(dir.path(), 8, &radiosity(r#"<integer name="hemicube_resolution" value="0"/>"#), &[]);
    assert_refused(&output, &["s.xml:7:", "parameter 'hemicube_resolution' must be in [2, 8192], got 0"]);
    let tiny = radiosity(r#"<float name="patch_size" value="1e-6"/>"#);
    let output = render(dir.path(), 8, &tiny, &["--memory-limit", "1G"]);
    assert_refused(&output, &["radiosity: 'patch_size' 0.000001", "needs about"]);
    let output = run(&["radiosity", s(&dir.path().join("s.xml")), "--quiet", "--memory-limit", "1G"]);
    assert_refused(&output, &["the scene's 'patch_size' 0.000001", "needs about"]);
}

/// Row 16: `--threads 10000` on 32², 2 spp took over 60 s; capped with a
/// warning, it takes a moment and gives the same image.
#[test]
fn thread_counts_are_capped_with_a_warning_and_the_image_unchanged() {
    let dir = scratch();
    let file = scene(dir.path(), "s.xml", 32, 32, "");
    let (many, one) = (dir.path().join("many.exr"), dir.path().join("one.exr"));
    let start = Instant::now();
    let output = run(&["render", s(&file), "-o", s(&many), "--quiet", "--threads", "10000", "--spp", "2"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(start.elapsed() < Duration::from_secs(10), "took {:?}", start.elapsed());
    assert!(stderr.contains("warning: --threads 10000: using") && stderr.contains("per core"), "{stderr}");
    let output = run(&["render", s(&file), "-o", s(&one), "--quiet", "--threads", "1", "--spp", "2"]);
    assert!(output.status.success());
    assert!(!String::from_utf8_lossy(&output.stderr).contains("--threads"));
    let (a, b) = (penumbra::film::read_exr(&many).unwrap(), penumbra::film::read_exr(&one).unwrap());
    assert_eq!(a, b, "the image depends on the thread count");
}
