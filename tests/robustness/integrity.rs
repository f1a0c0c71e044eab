//! Integrity (issue 17, rows 2, 3 and 11): render states and parts carry
//! checksums checked on read, a resume checks that it continues the same
//! render (scene content, sampler, integrator, crop, samples), merge
//! refuses parts of other renders, and a corruption fuzzer shows that every
//! damaged state or part is refused naming the file, or changes nothing.

use std::path::{Path, PathBuf};
use std::process::Output;

use super::common_cli::{penumbra, scratch};

/// An 8×8 scene: a diffuse quad read from an OBJ and a sphere under a
/// constant sky, 4 independent samples per pixel, box filter.
const SCENE: &str = r#"<scene version="3.0.0">
    <default name="albedo" value="0.5"/>
    <emitter type="constant"/>
    <shape type="obj"><string name="filename" value="quad.obj"/><bsdf type="diffuse"/></shape>
    <shape type="sphere"><float name="radius" value="0.5"/><bsdf type="diffuse"><rgb name="reflectance" value="$albedo"/></bsdf></shape>
    <sensor type="perspective"><transform name="to_world"><lookat origin="0,1,4" target="0,0,0" up="0,1,0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="4"/></sampler>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><rfilter type="box"/></film>
    </sensor></scene>"#;

const QUAD: &str = "v -2 -0.5 -2\nv 2 -0.5 -2\nv 2 -0.5 2\nv -2 -0.5 2\nf 1 2 3\nf 1 3 4\n";

/// The scene and its mesh in a fresh scratch directory.
struct Fixture {
    dir: tempfile::TempDir,
    scene: PathBuf,
}

impl Fixture {
    fn new() -> Self {
        let dir = scratch();
        let scene = dir.path().join("tiny.xml");
        std::fs::write(&scene, SCENE).unwrap();
        std::fs::write(dir.path().join("quad.obj"), QUAD).unwrap();
        Fixture { dir, scene }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// `penumbra render SCENE -o OUT --quiet --threads 1 ARGS`.
    fn render(&self, out: &Path, args: &[&str]) -> Output {
        let mut command = penumbra();
        command.args(["render", s(&self.scene), "-o", s(out), "--quiet", "--threads", "1"]).args(args);
        checked(command.output().unwrap())
    }

    /// Parts a.exr (samples 0..2) and b.exr (2..4), and their merged image.
    fn two_parts(&self) -> (PathBuf, PathBuf, Vec<[u32; 3]>) {
        let (a, b) = (self.path("a.exr"), self.path("b.exr"));
        self.render_ok(&a, &["--samples", "0..2"]);
        self.render_ok(&b, &["--samples", "2..4"]);
        let intact = self.path("intact.exr");
        assert!(merge(&[&a, &b], &intact).status.success());
        (a, b, pixel_bits(&intact))
    }

    /// The state of a render to `spp` samples (written by `--checkpoint`),
    /// moved to saved.state.
    fn state(&self, spp: &str) -> PathBuf {
        self.render_ok(&self.path("out.exr"), &["--spp", spp, "--checkpoint", "1000"]);
        let state = self.path("saved.state");
        std::fs::rename(self.path("out.exr.state"), &state).unwrap();
        state
    }

    /// Like [`Self::render`], asserting success.
    fn render_ok(&self, out: &Path, args: &[&str]) {
        let output = self.render(out, args);
        assert!(output.status.success(), "render {args:?}: {}", stderr(&output));
    }
}

/// `penumbra merge PARTS -o OUT --quiet`.
fn merge(parts: &[&Path], out: &Path) -> Output {
    let mut command = penumbra();
    command.arg("merge").args(parts).args(["-o", s(out), "--quiet"]);
    checked(command.output().unwrap())
}

/// `output`, after checking that the process did not panic.
fn checked(output: Output) -> Output {
    assert!(!stderr(&output).contains("panicked"), "{}", stderr(&output));
    output
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// The pixels of an EXR as bits.
fn pixel_bits(path: &Path) -> Vec<[u32; 3]> {
    let image = penumbra::film::read_exr(path).unwrap();
    image.pixels.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
}

/// Asserts that `output` failed with a message containing `file` and `what`.
fn assert_refused(output: &Output, file: &Path, what: &str) {
    let message = stderr(output);
    assert_eq!(output.status.code(), Some(1), "{message}");
    assert!(message.contains(s(file)), "the message does not name {}: {message}", file.display());
    assert!(message.contains(what), "expected '{what}' in: {message}");
}

/// Checks that `output` is a refusal naming `target` (then true) or a
/// success that wrote the image `expected` to `result`.
fn refused_or_harmless(output: &Output, target: &Path, result: &Path, expected: &[[u32; 3]], change: &str) -> bool {
    let message = stderr(output);
    if output.status.success() {
        assert_eq!(pixel_bits(result), expected, "{change}: accepted, and the image differs");
        return false;
    }
    assert_eq!(output.status.code(), Some(1), "{change}: {message}");
    assert!(message.contains(s(target)), "{change}: the message does not name the file: {message}");
    true
}

/// Row 2: a state with one flipped bit is refused as damaged, not resumed
/// into an image with a wrong (infinite) pixel.
#[test]
fn row_2_a_state_with_a_flipped_bit_is_refused() {
    let fixture = Fixture::new();
    let state = fixture.state("2");
    let mut bytes = std::fs::read(&state).unwrap();
    let last = bytes.len() - 40; // a sum word of the last pixel
    bytes[last] ^= 0x40;
    std::fs::write(&state, &bytes).unwrap();
    let output = fixture.render(&fixture.path("resumed.exr"), &["--spp", "4", "--resume", s(&state)]);
    assert_refused(&output, &state, "its pixel data fails its checksum: the render state is damaged");
    assert!(!fixture.path("resumed.exr").exists());
}

/// Row 3: a part with one changed byte is refused, naming it, not merged
/// into a wrong image. (A change no reader sees, such as a high byte of an
/// EXR chunk's declared size beyond the data, may merge: into the intact
/// image, bit for bit.)
#[test]
fn row_3_a_part_with_a_changed_byte_is_refused() {
    let fixture = Fixture::new();
    let (a, b, expected) = fixture.two_parts();
    let good = std::fs::read(&b).unwrap();
    // Sixteen bytes spread over the second half of the file (the pixel data).
    let merged = fixture.path("merged.exr");
    let mut refused = 0;
    for offset in (0..16).map(|k| good.len() / 2 + k * (good.len() / 2 - 1) / 15) {
        let mut bytes = good.clone();
        bytes[offset] = bytes[offset].wrapping_add(1);
        std::fs::write(&b, &bytes).unwrap();
        let output = merge(&[&a, &b], &merged);
        refused += refused_or_harmless(&output, &b, &merged, &expected, &format!("byte {offset}")) as usize;
    }
    assert!(refused >= 14, "{refused} of 16 refused");
    // Changes the EXR decoder accepts are found by the checksums, which name the statistic.
    let mut bytes = good.clone();
    bytes[good.len() * 3 / 4] ^= 0x10;
    std::fs::write(&b, &bytes).unwrap();
    let message = stderr(&merge(&[&a, &b], &merged));
    assert!(message.contains("fails its checksum: the file is damaged"), "{message}");
}

/// Row 11: a state resumes only the render that wrote it: another sampler,
/// integrator, crop, sample range, fewer samples than it holds, another
/// scene content (the mesh), -D value or seed is refused saying which; the
/// same render continued to more samples equals the uninterrupted one.
#[test]
fn row_11_a_resume_must_continue_the_same_render() {
    let fixture = Fixture::new();
    let state = fixture.state("4");
    let resumed = fixture.path("resumed.exr");
    let refusals: &[(&[&str], &str)] = &[
        (&["--sampler", "ldsampler"], "the state was rendered with sampler independent, not ldsampler"),
        (&["--integrator", "direct"], "the state was rendered with integrator path, not direct"),
        (&["--spp", "2"], "the state already holds 4 samples per pixel (samples 0..4), more than the 2 of --spp 2"),
        (&["--samples", "0..3"], "more than the 3 of --samples 0..3"),
        (&["--samples", "4..8"], "give the same --crop and --samples"),
        (&["--crop", "0,0,4,8"], "give the same --crop and --samples"),
        (&["--seed", "1"], "seed 0, not 1"),
        (&["-D", "albedo=0.6"], "different scene or different -D parameters"),
    ];
    for (args, message) in refusals {
        let output = fixture.render(&resumed, &[&["--resume", s(&state)], *args].concat());
        assert_refused(&output, &state, message);
        assert!(!resumed.exists(), "{args:?}");
    }
    // Continued to 6 samples: the uninterrupted 6-sample render.
    fixture.render_ok(&resumed, &["--resume", s(&state), "--spp", "6"]);
    let whole = fixture.path("whole.exr");
    fixture.render_ok(&whole, &["--spp", "6"]);
    assert_eq!(pixel_bits(&resumed), pixel_bits(&whole));
    // The scene hash covers the mesh's content, not only the XML.
    std::fs::write(fixture.path("quad.obj"), QUAD.replace("-0.5", "-0.4")).unwrap();
    let output = fixture.render(&resumed, &["--resume", s(&state), "--spp", "6"]);
    assert_refused(&output, &state, "the state belongs to a different scene");
    // A part's state: another sample range is refused.
    let out = fixture.path("out.exr");
    fixture.render_ok(&out, &["--samples", "4..8", "--checkpoint", "1000"]);
    let output = fixture.render(&resumed, &["--samples", "8..12", "--resume", s(&fixture.path("out.exr.state"))]);
    assert_refused(&output, &fixture.path("out.exr.state"), "give the same --crop and --samples");
}

/// Merge refuses parts of another sampler, integrator or scene content
/// (a changed mesh), naming the part; parts of copies of the scene in
/// another directory (as on another machine) merge.
#[test]
fn merge_refuses_parts_of_other_renders() {
    let fixture = Fixture::new();
    let a = fixture.path("a.exr");
    fixture.render_ok(&a, &["--samples", "0..2"]);
    let other = fixture.path("other.exr");
    let merged = fixture.path("merged.exr");
    for (args, message) in [
        (&["--sampler", "ldsampler"][..], "rendered with sampler ldsampler, but"),
        (&["--integrator", "direct"][..], "rendered with integrator direct, but"),
        (&["-D", "albedo=0.7"][..], "rendered from a different scene"),
    ] {
        fixture.render_ok(&other, &[&["--samples", "2..4"], args].concat());
        assert_refused(&merge(&[&a, &other], &merged), &other, message);
    }
    std::fs::write(fixture.path("quad.obj"), QUAD.replace("2 -0.5 2", "2 -0.5 3")).unwrap();
    fixture.render_ok(&other, &["--samples", "2..4"]);
    assert_refused(&merge(&[&a, &other], &merged), &other, "rendered from a different scene");
    let copy = Fixture::new();
    let moved = copy.path("b.exr");
    copy.render_ok(&moved, &["--samples", "2..4"]);
    let output = merge(&[&a, &moved], &merged);
    assert!(output.status.success(), "{}", stderr(&output));
}

/// A xorshift64 generator (Marsaglia 2003), for reproducible mutations.
struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Mutation `i` of `good`: a flipped bit (even `i`) or a byte changed to
/// another value (odd `i`), at a random offset; and what it was.
fn mutate(good: &[u8], i: usize, rng: &mut XorShift) -> (Vec<u8>, String) {
    let mut bytes = good.to_vec();
    let offset = rng.below(bytes.len());
    let description = if i.is_multiple_of(2) {
        let bit = rng.below(8);
        bytes[offset] ^= 1 << bit;
        format!("bit {bit} of byte {offset} flipped")
    } else {
        bytes[offset] ^= 1 + rng.below(255) as u8;
        format!("byte {offset} changed from {:#04x} to {:#04x}", good[offset], bytes[offset])
    };
    (bytes, description)
}

/// Mutations per file.
const MUTATIONS: usize = 80;

/// Runs `attempt` on every mutation of the file `target` and checks that
/// each is refused naming `target` or gives the image `expected`; returns
/// how many were refused.
fn fuzz(target: &Path, seed: u64, expected: &[[u32; 3]], attempt: impl Fn(&Path) -> Output) -> usize {
    let good = std::fs::read(target).unwrap();
    let mut rng = XorShift(seed);
    let mut refused = 0;
    let result = target.with_extension("result.exr");
    for i in 0..MUTATIONS {
        let (bytes, description) = mutate(&good, i, &mut rng);
        std::fs::write(target, &bytes).unwrap();
        let _ = std::fs::remove_file(&result);
        let output = attempt(&result);
        refused += refused_or_harmless(&output, target, &result, expected, &description) as usize;
    }
    std::fs::write(target, &good).unwrap();
    refused
}

/// The corruption fuzzer on a render state: 80 random bit flips and byte
/// changes (fixed seed), each refused naming the state or resumed into the
/// image of the intact state.
#[test]
fn fuzzed_states_are_refused_or_harmless() {
    let fixture = Fixture::new();
    let state = fixture.state("2");
    let resume = |out: &Path| fixture.render(out, &["--resume", s(&state), "--spp", "3"]);
    let intact = fixture.path("intact.exr");
    assert!(resume(&intact).status.success());
    let refused = fuzz(&state, 0x5eed_0017, &pixel_bits(&intact), resume);
    // Every byte of a state is covered by a checksum.
    assert_eq!(refused, MUTATIONS);
}

/// The corruption fuzzer on a part: 80 random bit flips and byte changes
/// (fixed seed) of the second of two parts, each refused naming it or
/// merged into the image of the intact parts (74 of the 80 are refused).
#[test]
fn fuzzed_parts_are_refused_or_harmless() {
    let fixture = Fixture::new();
    let (a, b, expected) = fixture.two_parts();
    let refused = fuzz(&b, 0x5eed_0003, &expected, |out| merge(&[&a, &b], out));
    // Only bytes no reader looks at (some of the EXR header's) may change harmlessly.
    assert!(refused >= MUTATIONS * 3 / 4, "{refused} of {MUTATIONS} refused");
}
