#!/usr/bin/env python3
"""Render a Mitsuba 3 XML scene the way penumbra's comparisons need it.

Library:
    from compare import mitsuba_run as mr
    img, t = mr.render("/work/shared/scenes/cornell-box.xml", spp=64, seed=0,
                       sampler="independent", variant=None, params={"max_depth": 8})
    # img: H x W x 3 float32 (RGB, alpha dropped)
    # t:   {"load_s", "render_s", "total_s", "jit_s", "kernels_compiled", ...}

CLI:
    python3 -m compare.mitsuba_run SCENE.xml --spp 64 --seed 0 [--sampler independent]
        [--variant llvm_ad_rgb] [-D name=value ...] [--repeat 2] [--out img.exr]
    prints the timings as JSON.

What the timings include:
  load_s    mi.load_string of the (sampler-substituted) XML: parsing, mesh
            loading, Embree BVH build (Mitsuba builds the BVH at load).
  render_s  the first mi.render call, from the Python call until the image is
            a numpy array (dr.eval + copy): kernel tracing, JIT compilation
            (or a Dr.Jit kernel-cache lookup) and execution.
  jit_s     the part of render_s spent generating and compiling kernels, as
            reported by Dr.Jit's kernel history (codegen + backend time). Dr.Jit
            caches compiled kernels on disk (~/.drjit), so a kernel compiled by
            an earlier process costs only codegen here; kernels_compiled counts
            the kernels that were really compiled in this call.
  render_warm_s  (repeat > 1) min over repeated renders of the same loaded
            scene with the same spp: execution only, the kernel is in memory.
  total_s   the whole render() call: variant setup, XML read, load, render,
            conversion.
The variant defaults to llvm_ad_rgb when libLLVM.so.19.1 can be loaded, else
scalar_rgb. The Phong plugin (compare/phong.py) is registered automatically.
"""

import argparse
import ctypes
import json
import os
import re
import time

import drjit as dr
import mitsuba as mi
import numpy as np

from compare import phong
from compare.common import parse_defines, write_exr

SAMPLERS = ("independent", "stratified", "multijitter", "orthogonal", "ldsampler")
_registered_moment = set()


def default_variant():
    """llvm_ad_rgb if Dr.Jit's LLVM backend can use LLVM 19, else scalar_rgb."""
    if "llvm_ad_rgb" in mi.variants():
        try:
            ctypes.CDLL(os.environ.get("DRJIT_LIBLLVM_PATH", "libLLVM.so.19.1"))
            return "llvm_ad_rgb"
        except OSError:
            pass
    return "scalar_rgb"


def setup_variant(variant=None):
    """Selects the variant (default: default_variant()) and registers plugins."""
    v = variant or default_variant()
    if mi.variant() != v:
        mi.set_variant(v)
    phong.register()
    register_rgb_moment()
    return v


# --------------------------------------------------------------------------
# RGB second-moment integrator. Mitsuba's own `moment` integrator stores the
# mean and the second moment in XYZ (3.9.1: channels R,G,B, then <aov>.X/Y/Z
# mean, then m2_<aov>.X/Y/Z), and per-channel XYZ second moments cannot be
# turned into RGB variances (that needs the XYZ cross moments). This wrapper
# does the same thing in RGB: it returns the nested integrator's radiance L
# unchanged and adds AOVs L.r^2, L.g^2, L.b^2. With a box reconstruction
# filter each sample lands in exactly one pixel with weight 1, so the
# developed film holds per pixel mean(L) and mean(L^2) over that pixel's
# samples. The samples (and so the image) are identical to the plain render.
# --------------------------------------------------------------------------
def register_rgb_moment():
    v = mi.variant()
    if v in _registered_moment:
        return

    spectral = "spectral" in v

    class RGBMoment(mi.SamplingIntegrator):
        def __init__(self, props):
            mi.SamplingIntegrator.__init__(self, props)
            self.inner = None
            for k in props.keys():
                obj = props.get(k)
                if isinstance(obj, mi.Integrator):
                    self.inner = obj
            if self.inner is None:
                raise ValueError("rgb_moment: needs a nested integrator")

        def sample(self, scene, sampler, ray, medium=None, active=True):
            L, valid, aovs = self.inner.sample(scene, sampler, ray, medium, active)
            rgb = spectral_sample_srgb(L, ray.wavelengths) if spectral else L
            return L, valid, list(aovs) + [rgb[0] * rgb[0], rgb[1] * rgb[1], rgb[2] * rgb[2]]

        def aov_names(self):
            return list(self.inner.aov_names()) + ["m2.R", "m2.G", "m2.B"]

        def to_string(self):
            return f"RGBMoment[\n  inner = {self.inner}\n]"

    mi.register_integrator("rgb_moment", lambda props: RGBMoment(props))
    _registered_moment.add(v)


def spectral_sample_srgb(L, wavelengths):
    """The linear sRGB value a spectral variant's film accumulates for one
    sample of radiance L at the sample's wavelengths: Mitsuba's
    `ImageBlock::put` converts `spec = L * ray_weight` with
    `spectrum_to_srgb(spec, wavelengths)`, and a sensor without a
    `srf` has the ray weight of `sample_rgb_spectrum`, 253.82 cosh^2(0.0072
    (lambda - 538)) (include/mitsuba/core/spectrum.h), recomputed here."""
    tmp = dr.cosh(0.0072 * (wavelengths - 538.0))
    return mi.spectrum_to_srgb(L * (253.82 * tmp * tmp), wavelengths)


def scene_xml(scene_path, sampler=None, wrap_integrator=None):
    """The scene's XML text, with every <sampler type="..."> replaced by
    `sampler` (if given) and the top-level integrator wrapped in
    <integrator type="wrap_integrator"> (if given)."""
    with open(scene_path, "r", encoding="utf-8") as f:
        xml = f.read()
    if sampler:
        xml, nsub = re.subn(r'<sampler\s+type="[^"]*"', f'<sampler type="{sampler}"', xml)
        if nsub == 0:
            raise ValueError(f"{scene_path}: no <sampler> element to override")
    if wrap_integrator:
        m = re.search(r"<integrator\b.*?</integrator>", xml, flags=re.S)
        if m is None:
            raise ValueError(f"{scene_path}: no <integrator> element to wrap")
        inner = m.group(0)
        if inner.count("<integrator") != 1:
            raise ValueError(f"{scene_path}: nested integrators not supported for wrapping")
        xml = xml[:m.start()] + f'<integrator type="{wrap_integrator}">' + inner + "</integrator>" + xml[m.end():]
    return xml


def load_scene(scene_path, sampler=None, params=None, wrap_integrator=None):
    """Loads the scene (relative asset paths resolve against the scene's
    folder). Returns (scene, load seconds)."""
    scene_path = os.path.abspath(scene_path)
    xml = scene_xml(scene_path, sampler, wrap_integrator)
    fr = mi.file_resolver()
    scene_dir = os.path.dirname(scene_path)
    fr.prepend(scene_dir)
    try:
        t0 = time.perf_counter()
        scene = mi.load_string(xml, **{k: str(v) for k, v in (params or {}).items()})
        load_s = time.perf_counter() - t0
    finally:
        # remove the folder again so later loads do not see this scene's assets
        paths = [str(fr[i]) for i in range(len(fr))]
        fr.clear()
        removed = False
        for p in paths:
            if not removed and os.path.normpath(p) == os.path.normpath(scene_dir):
                removed = True
                continue
            fr.append(p)
    return scene, load_s


def film_channels(scene):
    """Channel names of the developed film, e.g. ['R','G','B','A','m2.R',...]."""
    bmp = scene.sensors()[0].film().bitmap()
    return [f.name for f in bmp.struct_()]


def render_loaded(scene, spp, seed):
    """One mi.render call. Returns (H x W x C float32 array, seconds, jit info)."""
    jit_ok = dr.is_jit_v(mi.Float)
    if jit_ok:
        dr.kernel_history_clear()
        dr.set_flag(dr.JitFlag.KernelHistory, True)
    t0 = time.perf_counter()
    out = mi.render(scene, spp=int(spp), seed=int(seed))
    arr = np.array(out, dtype=np.float32)  # forces dr.eval and the copy
    dt = time.perf_counter() - t0
    info = {"jit_s": 0.0, "kernels": 0, "kernels_compiled": 0, "exec_s": None}
    if jit_ok:
        hist = dr.kernel_history()
        dr.set_flag(dr.JitFlag.KernelHistory, False)
        jit = [h for h in hist if h.get("type") == dr.KernelType.JIT]
        info["kernels"] = len(jit)
        info["kernels_compiled"] = sum(1 for h in jit if not h.get("cache_hit") and not h.get("cache_disk"))
        info["jit_s"] = sum(h.get("codegen_time", 0.0) + h.get("backend_time", 0.0) for h in jit) / 1e3
        info["exec_s"] = sum(h.get("execution_time", 0.0) for h in hist) / 1e3
    return arr, dt, info


def render(scene_path, spp, seed=0, sampler="independent", variant=None, params=None, repeat=1):
    """Renders scene_path. Returns (H x W x 3 float32 RGB image, timings dict).

    sampler: Mitsuba sampler plugin name substituted for the scene's one
    (None keeps the scene's). params: the XML's <default> parameters (e.g.
    max_depth); 'spp' is always set to `spp`. Samplers that need special
    counts (ldsampler: power of 4; orthogonal: prime squared) round it:
    timings['spp'] is the count that was really used."""
    t_all = time.perf_counter()
    v = setup_variant(variant)
    p = dict(params or {})
    p["spp"] = int(spp)
    scene, load_s = load_scene(scene_path, sampler, p)
    arr, render_s, info = render_loaded(scene, spp, seed)
    warm = []
    for _ in range(max(0, int(repeat) - 1)):
        warm.append(render_loaded(scene, spp, seed)[1])
    img = np.ascontiguousarray(arr[..., :3])
    timings = {
        "variant": v,
        "sampler": sampler or "scene",
        "spp": int(scene.sensors()[0].sampler().sample_count()),
        "seed": int(seed),
        "load_s": load_s,
        "render_s": render_s,
        "jit_s": info["jit_s"],
        "kernels": info["kernels"],
        "kernels_compiled": info["kernels_compiled"],
        "render_warm_s": min(warm) if warm else None,
        "total_s": time.perf_counter() - t_all,
    }
    return img, timings


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sampler", default="independent",
                    help=f"one of {', '.join(SAMPLERS)}, or 'scene' to keep the scene's")
    ap.add_argument("--variant", default=None)
    ap.add_argument("-D", dest="defines", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--repeat", type=int, default=1, help="also time N-1 warm re-renders")
    ap.add_argument("--out", default=None, help="write the image as EXR")
    a = ap.parse_args(argv)
    img, t = render(a.scene, a.spp, a.seed, None if a.sampler == "scene" else a.sampler,
                    a.variant, parse_defines(a.defines), a.repeat)
    t["shape"] = list(img.shape)
    t["mean_rgb"] = [float(x) for x in img.reshape(-1, 3).mean(axis=0)]
    if a.out:
        write_exr(a.out, img, metadata={"mitsuba": mi.__version__, "spp": t["spp"], "seed": a.seed})
        t["out"] = a.out
    print(json.dumps(t, indent=1))


if __name__ == "__main__":
    main()
