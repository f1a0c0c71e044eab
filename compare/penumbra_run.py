"""One `penumbra render` process, timed and parsed, for the comparisons.

    run_penumbra(scene, spp, seed, params, out_exr, threads=None, sampler=None)
        -> (H x W x 3 float32 image, timings)

seconds_total is the whole process (time.perf_counter around
subprocess.run: start, XML parse, mesh load, BVH build, render, EXR + PNG
write, exit); seconds_load, seconds_bvh, seconds_render are parsed from its
summary line `time load X s | BVH Y s | render Z s | total T s`, the spp it
really used from its `resolution ... N spp` line. snapshot_penumbra() copies
the binary once per process so that a rebuild by someone else during a
comparison does not change it half-way.
"""
import atexit
import os
import re
import shlex
import shutil
import subprocess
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


def penumbra_cmd(scene, spp, seed, params, out_exr, threads=None, sampler=None):
    """sampler None: the scene's own sampler (no --sampler flag)."""
    cmd = [penumbra_exe(), "render", os.path.abspath(scene), "-o", out_exr, "--spp", str(int(spp)),
           "--seed", str(int(seed))]
    if sampler:
        cmd += ["--sampler", sampler]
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


def run_penumbra(scene, spp, seed, params, out_exr, threads=None, sampler=None):
    """One whole `penumbra render` process. Returns (RGB image, timings)."""
    cmd = penumbra_cmd(scene, spp, seed, params, out_exr, threads, sampler)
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

