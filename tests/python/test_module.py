"""The Python module `penumbra` (python/, `pip install ./python`) against the
CLI: the same images bit for bit, the variance of `--aov variance`, the
CLI's errors with file and line, Ctrl-C, threads, one scene rendered with two
seeds without reloading, progressive renders, parts and merge, compare, EXR.

Skipped (with a message) where the module is not installed, unless
PENUMBRA_PYTHON_REQUIRED is set (.ci/run sets it after installing it): then
a missing module fails. The CLI is $PENUMBRA or the usual builds
(compare.common.penumbra_binary).
"""

import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

from compare import common

if os.environ.get("PENUMBRA_PYTHON_REQUIRED"):
    import penumbra
else:
    penumbra = pytest.importorskip(
        "penumbra", reason="the penumbra Python module is not installed (pip install ./python builds it)")

CORNELL = str(common.REPO / "scenes" / "cornell-box.xml")


@pytest.fixture(scope="module")
def cli():
    """The penumbra binary; skips the CLI comparisons without one."""
    try:
        return common.default_penumbra()
    except common.PenumbraNotFound as e:
        pytest.skip(str(e))


def cli_render(cli, tmp_path, scene, spp, seed, *extra, defines=()):
    """`penumbra render` to an EXR; returns its image and its path."""
    out = tmp_path / f"cli-{spp}-{seed}-{len(extra)}.exr"
    cmd = [cli, "render", scene, "-o", str(out), "-q", "--spp", str(spp), "--seed", str(seed), *extra]
    for name, value in defines:
        cmd += ["-D", f"{name}={value}"]
    subprocess.run(cmd, check=True, capture_output=True)
    return penumbra.read_exr(out), out


def same_bits(a, b):
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a.view(np.uint32), b.view(np.uint32))


@pytest.fixture(scope="module")
def cornell():
    """The Cornell box at 48×48 pixels, loaded once for every test here."""
    return penumbra.load_file(CORNELL, res=48, spp=16)


def test_a_scene_renders_twice_with_different_seeds_each_the_clis_image_bit_for_bit(cli, tmp_path, cornell):
    first = penumbra.render(cornell, spp=16, seed=1)
    second = penumbra.render(cornell, spp=16, seed=2)
    assert first.shape == (48, 48, 3) and first.dtype == np.float32
    assert not np.array_equal(first, second), "another seed gives another image"
    for seed, image in ((1, first), (2, second)):
        expected, exr = cli_render(cli, tmp_path, CORNELL, 16, seed, defines=(("res", 48),))
        assert same_bits(image, expected), f"seed {seed}: not the CLI's image"
        # What compare/ reads with OpenEXR is the same array too.
        assert same_bits(image, common.read_exr(exr)[..., :3].astype(np.float32))
    assert same_bits(penumbra.render(cornell, spp=16, seed=1, threads=1), first), "threads do not change the image"


def test_sampler_and_integrator_overrides_are_the_clis(cli, tmp_path, cornell):
    image = penumbra.render(cornell, spp=4, seed=5, sampler="ldsampler", integrator="direct")
    expected, _ = cli_render(cli, tmp_path, CORNELL, 4, 5, "--sampler", "ldsampler", "--integrator", "direct",
                             defines=(("res", 48),))
    assert same_bits(image, expected)
    assert cornell.integrator == "path", "the scene keeps its own integrator"


def test_variance_is_the_clis_aov_variance(cli, tmp_path, cornell):
    image, variance = penumbra.render(cornell, spp=8, seed=3, variance=True)
    expected, exr = cli_render(cli, tmp_path, CORNELL, 8, 3, "--aov", "variance", defines=(("res", 48),))
    assert same_bits(image, expected)
    expected_variance = penumbra.read_exr(exr.with_name(exr.stem + ".variance.exr"))
    assert same_bits(variance, expected_variance)
    assert variance.min() >= 0 and variance.max() > 0


def test_errors_are_scene_errors_with_the_clis_file_line_and_text(cli, tmp_path):
    scene = tmp_path / "bad.xml"
    scene.write_text('<scene version="3.0.0">\n  <bsdf type="no-such-bsdf"/>\n</scene>\n')
    with pytest.raises(penumbra.SceneError) as error:
        penumbra.load_file(scene)
    e = error.value
    assert e.file == str(scene) and e.line == 2 and e.column > 0
    assert "no-such-bsdf" in e.message
    assert str(e) == f"{scene}:{e.line}:{e.column}: {e.message}"
    run = subprocess.run([cli, "render", str(scene), "-o", str(tmp_path / "x.exr")], capture_output=True, text=True)
    assert run.returncode != 0 and run.stderr.strip() == f"error: {e}", "the CLI prints the same text"
    with pytest.raises(penumbra.SceneError, match="cannot read scene file") as missing:
        penumbra.load_file(tmp_path / "missing.xml")
    assert missing.value.file == str(tmp_path / "missing.xml") and missing.value.line == 0


def test_bad_options_are_errors_before_rendering(cornell):
    with pytest.raises(penumbra.SceneError, match="--spp must be at least 1"):
        penumbra.render(cornell, spp=0)
    with pytest.raises(ValueError, match="sampler must be 'independent' or 'ldsampler'"):
        penumbra.render(cornell, sampler="stratified")
    with pytest.raises(ValueError, match="time_budget must be a positive number of seconds"):
        penumbra.render(cornell, time_budget=-1)
    with pytest.raises(penumbra.SceneError, match="for this 48×48 image"):
        penumbra.render(cornell, spp=1, crop=(0, 0, 49, 8))
    with pytest.raises(ValueError, match="samples=\\(a, b\\) needs a < b"):
        penumbra.render(cornell, samples=(4, 4))


def interrupt_after(seconds):
    """SIGINT to this process after `seconds`, as Ctrl-C."""
    timer = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


@pytest.fixture
def ctrl_c_raises():
    """Python's own Ctrl-C handler for the test: a process started in the
    background by a non-interactive shell (as CI may run) inherits SIGINT
    ignored, and Python then installs no handler, so the signal would be
    lost before the module could see it."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_ctrl_c_stops_the_render_within_a_second_and_keeps_the_samples_done(ctrl_c_raises):
    # 1024 tiles of 16×16 pixels at 256 spp: a tile (the work left after
    # Ctrl-C, per thread) takes a few hundredths of a second, the whole
    # render tens of seconds.
    scene = penumbra.load_file(CORNELL, res=512, max_depth=4)
    spp = 256
    timer = interrupt_after(1.0)
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt) as caught:
        penumbra.render(scene, spp=spp, seed=7)
    stopped = time.perf_counter()
    timer.join()
    assert isinstance(caught.value, penumbra.RenderInterrupted)
    assert stopped - start < 2.0, f"the render went on {stopped - start - 1.0:.2f} s after Ctrl-C"
    e = caught.value
    counts = e.spp
    assert e.image.shape == (512, 512, 3) and counts.shape == (512, 512) and e.part is None
    done = counts == spp
    assert done.any(), "some tiles were finished"
    assert counts.min() < spp, "the render stopped early"
    assert np.all(e.image[counts == 0] == 0)
    # A finished tile is the uninterrupted render's tile bit for bit; a
    # pixel with k samples holds the render's first k samples.
    y, x = np.argwhere(done)[0]
    x0, y0 = x - x % 16, y - y % 16
    tile = penumbra.render(scene, spp=spp, seed=7, crop=(x0, y0, x0 + 16, y0 + 16))
    assert same_bits(e.image[y0:y0 + 16, x0:x0 + 16][done[y0:y0 + 16, x0:x0 + 16]],
                     tile.image[done[y0:y0 + 16, x0:x0 + 16]])
    for k in sorted(set(np.unique(counts)) - {0, spp})[:3]:
        y, x = np.argwhere(counts == k)[0]
        pixel = penumbra.render(scene, spp=int(k), seed=7, crop=(x, y, x + 1, y + 1))
        assert same_bits(e.image[y, x], pixel.image[0, 0])


def test_two_renders_in_two_threads_run_at_the_same_time(cornell):
    """Both renders start before either ends, and a third Python thread keeps
    running while they do (the GIL is released)."""
    scene = penumbra.load_file(CORNELL, res=96, max_depth=4)
    spans, results = {}, {}
    barrier = threading.Barrier(2)
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.005)

    def one(seed):
        barrier.wait()
        start = time.perf_counter()
        results[seed] = penumbra.render(scene, spp=128, seed=seed, threads=1)
        spans[seed] = (start, time.perf_counter())

    ticker = threading.Thread(target=tick)
    ticker.start()
    workers = [threading.Thread(target=one, args=(seed,)) for seed in (1, 2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    stop.set()
    ticker.join()
    (a0, a1), (b0, b1) = spans[1], spans[2]
    assert max(a0, b0) < min(a1, b1), f"the renders did not overlap: {spans}"
    during = [t for t in ticks if max(a0, b0) <= t <= min(a1, b1)]
    longest_gap = max(np.diff([max(a0, b0), *during, min(a1, b1)]))
    assert longest_gap < 0.25 * (min(a1, b1) - max(a0, b0)), "Python was blocked while the renders ran"
    assert not np.array_equal(results[1], results[2])


def test_progressive_steps_are_the_renders_of_their_spp(cornell):
    steps = list(penumbra.render_progressive(cornell, spp=8, seed=4))
    assert [spp for _, spp, _ in steps] == [1, 2, 4, 8]
    seconds = [s for _, _, s in steps]
    assert seconds == sorted(seconds) and seconds[0] > 0
    for image, spp, _ in steps:
        assert same_bits(image, penumbra.render(cornell, spp=spp, seed=4)), f"step {spp}"
    (image, variance), spp, _ = next(iter(penumbra.render_progressive(cornell, spp=3, seed=4, variance=True)))
    assert spp == 1 and np.all(variance == 0), "one sample has no variance"


def test_parts_merge_into_the_whole_render(tmp_path, cornell):
    whole, whole_variance = penumbra.render(cornell, spp=8, seed=9, variance=True)
    first = penumbra.render(cornell, spp=8, seed=9, samples=(0, 3))
    left = penumbra.render(cornell, seed=9, samples=(3, 8), crop=(0, 0, 20, 48))
    right = penumbra.render(cornell, seed=9, samples=(3, 8), crop=(20, 0, 48, 48))
    assert first.samples == "0..3" and left.crop == (0, 0, 20, 48) and np.all(left.spp == 5)
    assert same_bits(first.image, penumbra.render(cornell, spp=3, seed=9))
    right.write(tmp_path / "right.exr")
    merged = penumbra.merge([first, left, tmp_path / "right.exr"])
    assert same_bits(merged.image, whole) and np.allclose(merged.variance, whole_variance, rtol=1e-6, atol=0)
    assert np.all(merged.spp == 8)
    with pytest.raises(penumbra.SceneError, match="do not hold every sample"):
        penumbra.merge([first, left])
    gappy = penumbra.merge([first, left], allow_gaps=True)
    assert np.all(gappy.spp[:, 20:] == 3)


def test_compare_gives_the_metrics_and_the_z_test_verdict(cornell):
    a, var_a = penumbra.render(cornell, spp=16, seed=1, variance=True)
    b, var_b = penumbra.render(cornell, spp=64, seed=2, variance=True)
    result = penumbra.compare(a, b, test_variance=var_a, test_spp=16, reference_variance=var_b, reference_spp=64)
    d = a.astype(np.float64) - b
    assert result["mse"] == pytest.approx(np.mean(d * d), rel=1e-9)
    assert result["rel_mse"] == pytest.approx(np.mean(d * d / (b.astype(np.float64) ** 2 + 0.01)), rel=1e-9)
    assert result["identical"] is False and result["differing_values"] > 0
    assert result["consistent"] is True, result
    assert result["block_z"]["tests"] == 3 * 3 * 3 and result["block_z"]["max_abs_z"] < result["block_z"]["critical"]
    brighter = penumbra.compare(a * 1.5, b, test_variance=var_a, test_spp=16, reference_variance=var_b,
                                reference_spp=64)
    assert brighter["consistent"] is False
    same = penumbra.compare(a, a)
    assert same["identical"] is True and same["mse"] == 0 and same["consistent"] is None


def test_exr_files_round_trip_bit_for_bit_and_read_as_openexr_does(tmp_path):
    rng = np.random.default_rng(1)
    image = rng.standard_normal((5, 7, 3)).astype(np.float32)
    image[0, 0] = [0.0, -0.0, 1e-40]
    path = tmp_path / "round.exr"
    penumbra.write_exr(path, image, {"note": "test"})
    assert same_bits(penumbra.read_exr(path), image)
    assert same_bits(common.read_exr(path)[..., :3].astype(np.float32), image)
    with pytest.raises(ValueError, match="expected an \\(H, W, 3\\) image array"):
        penumbra.write_exr(path, np.zeros((4, 4)))
    with pytest.raises(penumbra.SceneError, match="cannot read EXR"):
        penumbra.read_exr(tmp_path / "missing.exr")


def test_compare_renders_in_process_with_the_binarys_images(cli):
    """compare.penumbra_run.render_penumbra: the module's image and variance
    are what the binary path (a `penumbra render` process) gives."""
    from compare.penumbra_run import render_penumbra

    params = {"res": 24, "max_depth": 3}
    ours = render_penumbra(CORNELL, 4, 6, params, sampler="ldsampler", variance=True, in_process=True)
    theirs = render_penumbra(CORNELL, 4, 6, params, sampler="ldsampler", variance=True, in_process=False)
    for a, b in zip(ours, theirs):
        assert same_bits(a, np.ascontiguousarray(b, dtype=np.float32))
    assert same_bits(render_penumbra(CORNELL, 2, None, params, in_process=True),
                     np.ascontiguousarray(render_penumbra(CORNELL, 2, None, params, in_process=False)))
