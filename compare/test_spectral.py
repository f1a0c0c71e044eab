"""Checks of compare/spectral.py's and compare/penumbra_run.py's `--mode`
handling (no renderer needed): python3 -m pytest compare/test_spectral.py"""
import pytest

from compare import common
from compare import penumbra_run
from compare.penumbra_run import PenumbraModeMissing, penumbra_cmd, require_mode
from compare.spectral import all_argv


def fake_penumbra(tmp_path, help_text):
    exe = tmp_path / "penumbra"
    exe.write_text(f"#!/bin/sh\ncat <<'EOF'\n{help_text}\nEOF\n")
    exe.chmod(0o755)
    return str(exe)


HELP = """Usage: penumbra render [OPTIONS] <SCENE>
      --spp <SPP>
          Samples per pixel
      --sampler <SAMPLER>
          Sampler: independent or ldsampler ({mode})"""


def test_require_mode_stops_a_binary_without_mode(tmp_path):
    exe = fake_penumbra(tmp_path, HELP.format(mode="a --mode-like word in prose"))
    with pytest.raises(PenumbraModeMissing) as e:
        require_mode("spectral", exe)
    assert "has no `render --mode` option" in str(e.value) and exe in str(e.value)
    assert require_mode(None, exe) is None and require_mode("", exe) is None


def test_require_mode_accepts_a_binary_with_mode(tmp_path):
    exe = fake_penumbra(tmp_path, HELP.format(mode="x") + "\n      --mode <MODE>\n          rgb or spectral")
    assert "--mode <MODE>" in require_mode("spectral", exe)


def test_penumbra_cmd_passes_the_mode_only_when_given(monkeypatch):
    monkeypatch.setitem(penumbra_run._snapshot, "exe", "/opt/penumbra")  # no binary needed
    plain = penumbra_cmd("s.xml", 4, 1, {"max_depth": 3}, "o.exr", sampler="ldsampler")
    assert plain[0] == "/opt/penumbra" and "--mode" not in plain
    cmd = penumbra_cmd("s.xml", 4, 1, {"max_depth": 3}, "o.exr", sampler="ldsampler", mode="spectral")
    i = cmd.index("--mode")
    assert cmd[i + 1] == "spectral" and cmd[:i] + cmd[i + 2:] == plain


def test_spectral_runs_compare_all_in_spectral_mode():
    argv = all_argv(["cornell-box-spectral", "cornell-box-narrowband"], None, False, ["--spps", "4,16"])
    scenes = argv[argv.index("--scenes") + 1].split(",")
    assert scenes == [str(common.REPO / "scenes" / f"{s}.xml") for s in ("cornell-box-spectral",
                                                                       "cornell-box-narrowband")]
    assert argv[argv.index("--penumbra-mode") + 1] == "spectral"
    assert argv[argv.index("--variant") + 1] == "llvm_ad_spectral"
    assert argv[argv.index("--out-dir") + 1] == str(common.REPO / "compare" / "results" / "spectral")
    assert argv[-2:] == ["--spps", "4,16"]
    quick = all_argv(["cornell-box-spectral"], None, True, [])
    assert "--quick" in quick and "--out-dir" not in quick  # compare.all's quick output folder
    with pytest.raises(SystemExit):
        all_argv(["no-such-scene"], None, False, [])
