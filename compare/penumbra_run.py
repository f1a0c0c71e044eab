"""One `penumbra render` process, timed and parsed, for the comparisons.

    run_penumbra(scene, spp, seed, params, out_exr, threads=None, sampler=None, mode=None)
        -> (H x W x 3 float32 image, timings)

seconds_total is the whole process (time.perf_counter around
subprocess.run: start, XML parse, mesh load, BVH build, render, EXR + PNG
write, exit); seconds_load, seconds_bvh, seconds_render are parsed from its
summary line `time load X s | BVH Y s | render Z s | total T s`, the spp it
really used from its `resolution ... N spp` line. snapshot_penumbra() copies
the binary once per process so that a rebuild by someone else during a
comparison does not change it half-way. The equal-time comparisons time
these whole processes, so they always run the binary. mode: penumbra's
`render --mode` (`rgb`, `spectral`; issue 20), None for no flag (the
binary's default, RGB); require_mode(mode) stops with a message when the
binary has no `--mode` option.

    render_penumbra(scene, spp, seed=None, params=None, threads=None, sampler=None, variance=False, mode=None)
        -> H x W x 3 float32 image (with variance: (image, variance))

is the image alone, for scripts that do not time penumbra: in this process
through the `penumbra` Python module where it is installed (python/: no
process, no EXR files, each scene loaded once; the binary's image bit for bit,
tests/python/test_module.py), else one `penumbra render` process.
PENUMBRA_IN_PROCESS=0 makes it run the binary anyway (e.g. when the installed
module is older than the binary).
"""
import atexit
import os
import re
import shlex
import shutil
import subprocess
import tempfile
import time

from compare import common

_SPP_RE = re.compile(r"^resolution\s.*?\b(\d+)\s+spp\b", re.M)
TIME_RE = re.compile(r"time\s+load\s+([\d.eE+-]+)\s*s\s*\|\s*BVH\s+([\d.eE+-]+)\s*s.*?\|\s*render\s+"
                     r"([\d.eE+-]+)\s*s\s*\|\s*total\s+([\d.eE+-]+)\s*s")


class PenumbraError(RuntimeError):
    """penumbra exited with an error, or printed no timing line."""


_snapshot = {}


def snapshot_penumbra(dest_dir="/tmp/penumbra-equal-time"):
    """Copies the penumbra binary (common.default_penumbra()) to dest_dir once per process and uses
    the copy from then on: other engineers rebuild the binary while a
    comparison runs, and every run of a comparison must use the same one."""
    if "exe" not in _snapshot:
        info = penumbra_version()
        os.makedirs(dest_dir, exist_ok=True)
        exe = os.path.join(dest_dir, f"penumbra-{os.getpid()}")
        shutil.copy2(common.default_penumbra(), exe)
        _snapshot.update(exe=exe, info=info)
        atexit.register(lambda: os.path.exists(exe) and os.remove(exe))
    return _snapshot["exe"]


def penumbra_exe():
    return _snapshot.get("exe") or common.default_penumbra()


def penumbra_cmd(scene, spp, seed, params, out_exr, threads=None, sampler=None, mode=None):
    """sampler None: the scene's own sampler (no --sampler flag); seed None: the scene's seed;
    mode None: no --mode flag (the binary's default, RGB)."""
    cmd = [penumbra_exe(), "render", os.path.abspath(scene), "-o", out_exr, "--spp", str(int(spp))]
    if seed is not None:
        cmd += ["--seed", str(int(seed))]
    if sampler:
        cmd += ["--sampler", sampler]
    if mode:
        cmd += ["--mode", mode]
    for k, v in (params or {}).items():
        cmd += ["-D", f"{k}={v}"]
    if threads:
        cmd += ["--threads", str(int(threads))]
    return cmd


def penumbra_version():
    """mtime, size and git HEAD of the penumbra binary and checkout (of the
    snapshot in use, if snapshot_penumbra() was called)."""
    if "info" in _snapshot:
        return dict(_snapshot["info"], snapshot=_snapshot["exe"])
    binary = common.default_penumbra()
    st = os.stat(binary)
    try:
        head = subprocess.run(["git", "-C", str(common.REPO), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True).stdout.strip()
    except OSError:
        head = ""
    return {"path": os.path.relpath(binary, common.REPO), "mtime": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(
        st.st_mtime)) + " UTC", "size": st.st_size, "git_head": head}


class PenumbraModeMissing(SystemExit):
    """The binary has no `render --mode` option: a SystemExit, so a tool stops with the message alone."""


_HAS_MODE_RE = re.compile(r"^\s*--mode\b", re.M)


def require_mode(mode, exe=None):
    """Stops (PenumbraModeMissing) unless `penumbra render --help` of exe (default: the binary in
    use) lists a `--mode` option; mode None or "" needs nothing. Returns the help text or None."""
    if not mode:
        return None
    exe = exe or penumbra_exe()
    p = subprocess.run([exe, "render", "--help"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if p.returncode != 0 or not _HAS_MODE_RE.search(p.stdout):
        raise PenumbraModeMissing(
            f"error: penumbra at {exe} has no `render --mode` option, so it cannot render with "
            f"`--mode {mode}` (spectral rendering, issue 20, is not in this binary): build a penumbra "
            f"that has it, or point PENUMBRA at one")
    return p.stdout


def run_penumbra(scene, spp, seed, params, out_exr, threads=None, sampler=None, mode=None):
    """One whole `penumbra render` process. Returns (RGB image, timings)."""
    cmd = penumbra_cmd(scene, spp, seed, params, out_exr, threads, sampler, mode)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        raise PenumbraError(f"penumbra failed (exit {p.returncode}): {(p.stderr or p.stdout).strip()}")
    m = TIME_RE.search(p.stdout + p.stderr)
    if m is None:
        raise PenumbraError(f"no `time load ... total` line in penumbra's output:\n{p.stdout}\n{p.stderr}")
    load_s, bvh_s, render_s, total_s = (float(x) for x in m.groups())
    ms = _SPP_RE.search(p.stdout + p.stderr)
    img = common.read_exr(out_exr)[..., :3]
    return img, {"seconds_total": dt, "seconds_render": render_s, "seconds_load": load_s,
                 "seconds_bvh": bvh_s, "seconds_internal_total": total_s,
                 "spp": int(ms.group(1)) if ms else int(spp),
                 "jit_s": "", "kernels_compiled": "", "command": shlex.join(cmd)}



def penumbra_module():
    """The `penumbra` Python module, or None where it is not installed or
    PENUMBRA_IN_PROCESS=0."""
    if os.environ.get("PENUMBRA_IN_PROCESS") == "0":
        return None
    try:
        import penumbra
    except ImportError:
        return None
    return penumbra


_scenes = {}


def _loaded(module, scene, params):
    """The scene loaded once per process with `params` (as -D text)."""
    defines = {k: str(v) for k, v in (params or {}).items()}
    key = (os.path.abspath(scene), tuple(sorted(defines.items())))
    if key not in _scenes:
        _scenes[key] = module.load_file(key[0], **defines)
    return _scenes[key]


def render_penumbra(scene, spp, seed=None, params=None, threads=None, sampler=None, variance=False, in_process=None,
                    mode=None):
    """The image `penumbra render` makes (with variance: (image, the per-pixel
    variance of one sample as --aov variance writes it)), not timed.
    in_process None: through the module where it is installed, else the
    binary; True: the module (ImportError without it); False: the binary.
    mode: `render --mode` (always the binary, which must have the option)."""
    if mode:
        require_mode(mode)
        in_process = False
    module = penumbra_module() if in_process is None else (__import__("penumbra") if in_process else None)
    if module is not None:
        try:
            return module.render(_loaded(module, scene, params), spp=int(spp), seed=None if seed is None else int(seed),
                                 sampler=sampler or None, threads=threads or None, variance=variance)
        except module.SceneError as e:
            raise PenumbraError(f"penumbra failed: {e}") from e
    with tempfile.TemporaryDirectory(prefix="penumbra-render-") as tmp:
        out = os.path.join(tmp, "render.exr")
        cmd = penumbra_cmd(scene, spp, seed, params, out, threads, sampler, mode) + ["-q"]
        if variance:
            cmd += ["--aov", "variance"]
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if p.returncode != 0:
            raise PenumbraError(f"penumbra failed (exit {p.returncode}): {(p.stderr or p.stdout).strip()}")
        image = common.read_exr(out)[..., :3]
        if not variance:
            return image
        return image, common.read_exr(os.path.join(tmp, "render.variance.exr"))[..., :3]
