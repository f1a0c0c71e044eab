"""compare.common: where the penumbra binary is found, EXR files written and
read back bit for bit by each installed backend, -D lists, series labels."""

import stat
import subprocess
from pathlib import Path

import numpy as np
import pytest

from compare import common


def executable(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("#!/bin/sh\n")
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return path


@pytest.fixture
def builds(tmp_path):
    return (tmp_path / "target" / "release" / "penumbra", tmp_path / "target" / "ci" / "penumbra")


def test_binary_given_wins_over_the_environment_and_the_builds(tmp_path, builds):
    given = executable(tmp_path / "given")
    env = executable(tmp_path / "env")
    executable(builds[0])
    assert common.penumbra_binary(str(given), {"PENUMBRA": str(env)}, builds) == given.resolve()


def test_binary_from_the_environment_wins_over_the_builds(tmp_path, builds):
    env = executable(tmp_path / "env")
    executable(builds[0])
    assert common.penumbra_binary(None, {"PENUMBRA": str(env)}, builds) == env.resolve()


def test_binary_release_build_before_ci_build(builds):
    executable(builds[1])
    assert common.penumbra_binary(None, {}, builds) == builds[1].resolve()
    executable(builds[0])
    assert common.penumbra_binary(None, {}, builds) == builds[0].resolve()


def test_binary_named_but_missing_is_an_error_not_a_fallback(tmp_path, builds):
    executable(builds[0])
    with pytest.raises(common.PenumbraNotFound, match="no runnable penumbra binary at .*nothing.*PENUMBRA"):
        common.penumbra_binary(None, {"PENUMBRA": str(tmp_path / "nothing")}, builds)
    not_executable = tmp_path / "plain"
    not_executable.write_text("")
    with pytest.raises(common.PenumbraNotFound, match="given"):
        common.penumbra_binary(str(not_executable), {}, builds)


def test_binary_none_at_all_says_how_to_get_one(builds):
    with pytest.raises(common.PenumbraNotFound, match="set PENUMBRA, or build one") as error:
        common.penumbra_binary(None, {}, builds)
    assert isinstance(error.value, SystemExit)
    assert str(builds[0]) in str(error.value) and str(builds[1]) in str(error.value)


def test_binary_default_builds_are_this_checkouts():
    target = common.REPO / "target"
    assert common.BUILDS == (target / "release" / "penumbra", target / "ci" / "penumbra")
    assert (common.REPO / "compare" / "common.py").is_file()


def test_parse_defines():
    assert common.parse_defines(["max_depth=3", "name=a=b"]) == {"max_depth": "3", "name": "a=b"}
    assert common.parse_defines(None) == {}
    with pytest.raises(SystemExit, match="name=value"):
        common.parse_defines(["max_depth"])


def test_series_labels():
    assert common.series_of({"series": "mitsuba ldsampler", "renderer": "x", "sampler": "y"}) == "mitsuba ldsampler"
    # CSVs from before the series column: penumbra ran with the scenes' own (independent) sampler
    assert common.series_of({"renderer": "penumbra", "sampler": "penumbra"}) == "penumbra independent"
    assert common.series_of({"renderer": "mitsuba", "sampler": "multijitter"}) == "mitsuba multijitter"
    assert common.is_penumbra("penumbra ldsampler") and not common.is_penumbra("mitsuba independent")
    assert common.label("mitsuba multijitter") == "Mitsuba multijitter"
    assert common.sampler_of("penumbra ldsampler") == "ldsampler"
    assert common.sampler_of(None) == "" and common.sampler_of("x") == "x"


# ---------------------------------------------------------------- EXR
def backend_available(name):
    module = "OpenEXR" if name == "openexr" else "mitsuba"
    try:
        __import__(module)
    except ImportError:
        return False
    return True


BACKENDS = [pytest.param(b, marks=pytest.mark.skipif(not backend_available(b), reason=f"{b} not installed"))
            for b in ("openexr", "mitsuba")]


@pytest.mark.parametrize("reader", BACKENDS)
@pytest.mark.parametrize("writer", BACKENDS)
@pytest.mark.parametrize("channels", [3, 5])
def test_exr_round_trip_is_bit_exact(tmp_path, writer, reader, channels):
    image = np.random.default_rng(channels).random((5, 7, channels)).astype(np.float32)
    image[0, 0, 0], image[1, 0, 0] = 1e-30, 3e38  # a denormal-ish and a huge value survive too
    path = tmp_path / "image.exr"
    common.write_exr(path, image, metadata={"spp": 4, "note": "x", "params": {"a": 1}}, backend=writer)
    back = common.read_exr(path, backend=reader)
    assert back.dtype == np.float32 and back.shape == image.shape
    assert np.array_equal(back, image)


@pytest.mark.parametrize("reader", BACKENDS)
@pytest.mark.parametrize("writer", BACKENDS)
def test_exr_named_layers_read_back_in_rgba_order(tmp_path, writer, reader):
    """R, G, B, A, then the layer m2's R, G, B (what the rgb_moment film holds): the files store
    channels sorted by name (A, B, G, R, m2.B, ...), both readers give them back as written."""
    image = np.random.default_rng(7).random((3, 4, 7)).astype(np.float32)
    path = tmp_path / "layers.exr"
    common.write_exr(path, image, channel_names=["R", "G", "B", "A", "m2.R", "m2.G", "m2.B"], backend=writer)
    assert np.array_equal(common.read_exr(path, backend=reader), image)


@pytest.mark.skipif(not backend_available("openexr"), reason="OpenEXR not installed")
def test_exr_openexr_writes_piz_and_the_metadata(tmp_path):
    import OpenEXR

    path = tmp_path / "image.exr"
    common.write_exr(path, np.zeros((2, 3, 3)), metadata={"spp": 4, "params": {"a": 1}, "flag": True},
                     backend="openexr")
    with OpenEXR.File(str(path)) as f:
        header = dict(f.header())  # the File's own dict is emptied when it closes
    assert header["compression"] == OpenEXR.PIZ_COMPRESSION
    assert header["spp"] == 4 and header["params"] == '{"a": 1}' and header["flag"] == 1


def test_exr_reference_reads_as_rgb():
    """A committed Mitsuba reference: 3 channels, the size its JSON says, finite, positive mean."""
    if not (backend_available("openexr") or backend_available("mitsuba")):
        pytest.skip("no EXR backend installed")
    image = common.read_exr(common.REPO / "reference" / "cornell-box.exr")
    assert image.shape == (256, 256, 3) and np.isfinite(image).all() and image.mean() > 0


@pytest.mark.skipif(not (backend_available("openexr") and backend_available("mitsuba")),
                    reason="needs both OpenEXR and Mitsuba")
def test_exr_backends_read_the_references_alike():
    for name in ("cornell-box.exr", "cornell-box.var.exr", "bunny.exr"):
        path = common.REPO / "reference" / name
        assert np.array_equal(common.read_exr(path, "openexr"), common.read_exr(path, "mitsuba")), name


def test_exr_penumbra_output_reads_as_rgb(tmp_path):
    """An image penumbra wrote reads as its RGB (also what compare.penumbra_run reads)."""
    if not (backend_available("openexr") or backend_available("mitsuba")):
        pytest.skip("no EXR backend installed")
    try:
        binary = common.penumbra_binary()
    except common.PenumbraNotFound:
        pytest.skip("no penumbra binary")
    out = tmp_path / "cornell.exr"
    rendered = subprocess.run([str(binary), "render", str(common.REPO / "scenes" / "cornell-box.xml"), "-D", "res=8",
                               "--spp", "2", "-o", str(out), "--quiet"], capture_output=True, text=True)
    assert rendered.returncode == 0, rendered.stderr
    image = common.read_exr(out)
    assert image.shape == (8, 8, 3) and np.isfinite(image).all() and image.max() > 0
