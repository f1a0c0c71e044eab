//! A corpus of malformed scenes and meshes (tests/bad_input/), each with the
//! message its error must give (tests/bad_input/expected.txt): the loader
//! names the file, the line and the problem, the command line exits with a
//! non-zero status and writes no output file, and nothing panics. Plus a
//! deterministic mutation fuzzer over valid scenes and meshes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn corpus() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/bad_input")
}

struct Case {
    file: String,
    line: u32,
    needles: Vec<String>,
}

fn cases() -> Vec<Case> {
    let text = std::fs::read_to_string(corpus().join("expected.txt")).unwrap();
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let parts: Vec<&str> = l.split(" | ").collect();
            assert_eq!(parts.len(), 3, "bad manifest line: {l}");
            Case {
                file: parts[0].trim().to_string(),
                line: parts[1].trim().parse().unwrap(),
                needles: parts[2].split(" && ").map(|s| s.trim().to_string()).collect(),
            }
        })
        .collect()
}

#[test]
fn every_malformed_input_gives_its_message() {
    let cases = cases();
    assert!(cases.len() >= 20, "the corpus must have at least 20 cases");
    // Every corpus scene is listed.
    for entry in std::fs::read_dir(corpus()).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".xml") {
            assert!(cases.iter().any(|c| c.file == name), "{name} has no expected message");
        }
    }
    for case in &cases {
        let path = corpus().join(&case.file);
        let error = match penumbra::loader::load_file(&path, &[]) {
            Ok(_) => panic!("{} loaded without error", case.file),
            Err(e) => e.to_string(),
        };
        let located = format!("{}:{}:", case.file, case.line);
        assert!(error.contains(&located), "{}: expected the location {located} in: {error}", case.file);
        for needle in &case.needles {
            assert!(error.contains(needle.as_str()), "{}: expected '{needle}' in: {error}", case.file);
        }
    }
}

#[test]
fn the_command_line_fails_cleanly_on_every_malformed_input() {
    let out_dir = std::env::temp_dir().join(format!("penumbra-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).unwrap();
    for case in cases() {
        let out = out_dir.join(case.file.replace(".xml", ".exr"));
        let output = Command::new(env!("CARGO_BIN_EXE_penumbra"))
            .args(["render", corpus().join(&case.file).to_str().unwrap(), "-o", out.to_str().unwrap(), "--quiet"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{}: {stderr}", case.file);
        assert!(stderr.starts_with("error: ") && !stderr.contains("panicked"), "{}: {stderr}", case.file);
        assert!(!out.exists() && !out.with_extension("png").exists(), "{}: wrote output", case.file);
    }
}

/// A small deterministic mutation fuzzer: flip, insert, delete, duplicate
/// and truncate bytes of valid inputs, load each mutant, and require an Ok
/// or an Err — never a panic. `PENUMBRA_FUZZ_ITERATIONS` (default 300 per
/// seed file) and `PENUMBRA_FUZZ_SEED` run it longer and differently;
/// `scripts/fuzz.sh SECONDS` does so for a fixed time.
#[test]
fn mutated_scenes_and_meshes_never_panic() {
    let iterations: usize = std::env::var("PENUMBRA_FUZZ_ITERATIONS").ok().and_then(|v| v.parse().ok()).unwrap_or(300);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut seeds: Vec<(PathBuf, Vec<u8>)> =
        vec![(root.join("scenes/cornell-box.xml"), std::fs::read(root.join("scenes/cornell-box.xml")).unwrap())];
    let shared = root.join("../shared");
    for f in ["scenes/veach-mis.xml", "scenes/bunny.xml", "meshes/veach-plate1.obj", "meshes/sphere.ply"] {
        if let Ok(bytes) = std::fs::read(shared.join(f)) {
            seeds.push((shared.join(f), bytes));
        }
    }
    let dir = std::env::temp_dir().join(format!("penumbra-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let seed: u64 = std::env::var("PENUMBRA_FUZZ_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    let mut rng = penumbra::sampling::Pcg32::new(2026 + seed, 12);
    let mut outcomes = [0usize; 2];
    for (path, bytes) in &seeds {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("xml").to_string();
        for i in 0..iterations {
            let mutant = mutate(bytes, &mut rng);
            let file = dir.join(format!("mutant.{ext}"));
            std::fs::write(&file, &mutant).unwrap();
            let result = std::panic::catch_unwind(|| match ext.as_str() {
                "ply" => penumbra::io::ply::load_ply(&file).is_ok(),
                "obj" => penumbra::io::obj::load_obj(&file).is_ok(),
                _ => {
                    let text = String::from_utf8_lossy(&mutant).into_owned();
                    // Resolve relative mesh paths against the seed's folder.
                    let virtual_path = path.parent().unwrap_or(Path::new(".")).join("mutant.xml");
                    penumbra::loader::load_str(&text, &virtual_path, &[]).is_ok()
                }
            });
            match result {
                Ok(ok) => outcomes[ok as usize] += 1,
                Err(_) => {
                    let keep = dir.join(format!("panic-{i}.{ext}"));
                    std::fs::write(&keep, &mutant).unwrap();
                    panic!("{} mutant {i} panicked; kept as {}", path.display(), keep.display());
                }
            }
        }
    }
    eprintln!("fuzz: {} mutants rejected, {} accepted", outcomes[0], outcomes[1]);
}

fn mutate(bytes: &[u8], rng: &mut penumbra::sampling::Pcg32) -> Vec<u8> {
    let mut out = bytes.to_vec();
    let edits = 1 + (rng.next_u32() % 4) as usize;
    for _ in 0..edits {
        if out.is_empty() {
            out.push(b'<');
        }
        let at = rng.next_u32() as usize % out.len();
        match rng.next_u32() % 6 {
            0 => out[at] ^= 1 << (rng.next_u32() % 8),
            1 => out.insert(at, b"<>\"=/$.-e9 \n\0x"[rng.next_u32() as usize % 14]),
            2 => {
                let n = (rng.next_u32() as usize % 16).min(out.len() - at);
                out.drain(at..at + n);
            }
            3 => {
                let n = (rng.next_u32() as usize % 64).min(out.len() - at);
                let chunk: Vec<u8> = out[at..at + n].to_vec();
                let to = rng.next_u32() as usize % out.len();
                out.splice(to..to, chunk);
            }
            4 => out.truncate(at),
            _ => {
                // Replace a number-like byte run by an extreme value.
                let extreme: &[u8] = [&b"1e39"[..], b"-0", b"nan", b"99999999999", b"-1"][rng.next_u32() as usize % 5];
                let end = (at + 1 + rng.next_u32() as usize % 4).min(out.len());
                out.splice(at..end, extreme.iter().copied());
            }
        }
    }
    out
}

/// A mesh too large for this machine's memory is refused before loading (a
/// sparse 1 TiB file stands in for it), with a message, not an abort.
#[test]
fn meshes_too_large_for_memory_are_refused_up_front() {
    let dir = std::env::temp_dir().join(format!("penumbra-huge-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = std::fs::File::create(dir.join("huge.ply")).unwrap();
    if file.set_len(1 << 40).is_err() {
        eprintln!("note: no sparse files here; skipping");
        return;
    }
    let xml = r#"<scene version="3.0.0"><shape type="ply"><string name="filename" value="huge.ply"/></shape></scene>"#;
    let error = match penumbra::loader::load_str(xml, &dir.join("huge.xml"), &[]) {
        Ok(_) => panic!("a 1 TiB mesh was accepted"),
        Err(e) => e.to_string(),
    };
    std::fs::remove_file(dir.join("huge.ply")).ok();
    assert!(
        error.contains("huge.xml:1:") && error.contains("mesh 'huge.ply' needs about") && error.contains("GiB"),
        "{error}"
    );
}
