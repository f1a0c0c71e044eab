#!/usr/bin/env python3
"""Ray throughput, penumbra's BVH against Mitsuba's (Embree, `llvm_ad_rgb`),
on the same rays, one thread each.

`cargo run --release --example raybench` (best of 7 passes) generates camera rays (uniform
over the film) and diffuse bounce rays (cosine-distributed from the camera
rays' hits) for a scene, times penumbra's closest-hit and occlusion
queries, and with RAYS_OUT writes the rays. This script then loads the
scene in Mitsuba with Dr.Jit limited to one thread and times
`scene.ray_intersect_preliminary` (closest hit: t, primitive, barycentrics,
what penumbra's query returns) and `scene.ray_test` (occlusion) on the same
rays: one kernel over all of them, minimum of REPEAT runs after a warm-up
that compiles it. Hit counts are printed for both as a check that the same
rays were traced (penumbra's rays are in its render space, the world
translated to put the camera at the origin; they are moved back, so origins
differ from penumbra's by one f32 rounding).

    python3 -m compare.ray_throughput [--scenes bunny,cornell-box] [--rays 400000]

Writes compare/results/ray-throughput.md.
"""
import argparse
import os
import re
import subprocess
import tempfile
import time

import drjit as dr
import mitsuba as mi
import numpy as np

from compare import common

REPO = str(common.REPO)
SCENES = str(common.SHARED_SCENES)

REPEAT = 7
LINE = re.compile(r"^(\w+)\s+rays: closest hit\s+([\d.]+) Mrays/s, occlusion\s+([\d.]+) Mrays/s \((\d+) (\d+)\)")


def penumbra(scene_xml, rays, prefix):
    out = subprocess.run(
        ["cargo", "run", "--release", "--quiet", "--example", "raybench", "--", scene_xml],
        cwd=REPO, check=True, capture_output=True, text=True,
        env={**os.environ, "RAYS": str(rays), "RAYS_OUT": prefix},
    ).stdout
    result = {}
    for line in out.splitlines():
        m = LINE.match(line.strip())
        if m:
            n = len(np.fromfile(f"{prefix}.{m.group(1)}.f32", dtype="<f4")) // 6
            result[m.group(1)] = {"closest": float(m.group(2)), "shadow": float(m.group(3)),
                                  "hits": int(m.group(4)), "blocked": int(m.group(5)), "n": n}
    return result


def timed(fn):
    best = float("inf")
    value = None
    for i in range(REPEAT + 1):
        start = time.perf_counter()
        value = fn()
        elapsed = time.perf_counter() - start
        if i > 0:  # the first call traces and compiles the kernel
            best = min(best, elapsed)
    return best, value


def mitsuba(scene_xml, prefix, names):
    scene = mi.load_file(scene_xml)
    # penumbra works in render space, the world translated so that the camera
    # is at the origin: move the rays back to world space.
    camera = np.array(scene.sensors()[0].world_transform().translation(), dtype=np.float64).ravel()[:3]
    result = {}
    for name in names:
        a = np.fromfile(f"{prefix}.{name}.f32", dtype="<f4").reshape(-1, 6).astype(np.float64)
        a[:, :3] += camera
        a = a.astype(np.float32)
        ray = mi.Ray3f(mi.Point3f(a[:, 0], a[:, 1], a[:, 2]), mi.Vector3f(a[:, 3], a[:, 4], a[:, 5]))

        # Each query returns its evaluated mask; counting it is outside the timing.
        def closest():
            pi = scene.ray_intersect_preliminary(ray)
            hit = pi.is_valid()
            dr.eval(pi.t, hit)
            dr.sync_thread()
            return hit

        def shadow():
            blocked = scene.ray_test(ray)
            dr.eval(blocked)
            dr.sync_thread()
            return blocked

        t_closest, hit = timed(closest)
        t_shadow, blocked = timed(shadow)
        hits, blocked = (int(np.count_nonzero(np.array(m))) for m in (hit, blocked))
        n = len(a)
        result[name] = {"closest": n / t_closest / 1e6, "shadow": n / t_shadow / 1e6, "hits": hits,
                        "blocked": blocked, "n": n}
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", default="bunny,cornell-box")
    ap.add_argument("--rays", type=int, default=400_000)
    ap.add_argument("--out", default=os.path.join(REPO, "compare", "results", "ray-throughput.md"))
    args = ap.parse_args()
    mi.set_variant("llvm_ad_rgb")
    dr.set_thread_count(1)
    rows = []
    with tempfile.TemporaryDirectory(prefix="penumbra-rays-") as tmp:
        for scene in args.scenes.split(","):
            xml = os.path.join(SCENES, scene + ".xml")
            prefix = os.path.join(tmp, scene)
            pb = penumbra(xml, args.rays, prefix)
            mt = mitsuba(xml, prefix, list(pb))
            for name in pb:
                rows.append((scene, name, pb[name], mt[name]))
                print(scene, name, "penumbra", pb[name], "mitsuba", mt[name], flush=True)
    lines = [
        "# Ray throughput: penumbra's BVH vs Mitsuba 3.9.1 (Embree, llvm_ad_rgb), same rays, one thread",
        "",
        f"Command: `python3 -m compare.ray_throughput --scenes {args.scenes} --rays {args.rays}`"
        f" ({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}). Mrays/s; Mitsuba: one kernel over all rays,"
        f" min of {REPEAT} runs after the compiling one. Hits: rays with a closest hit / rays blocked.",
        "",
        "| scene | rays | penumbra closest | Mitsuba closest | ratio | penumbra occlusion | Mitsuba occlusion | ratio"
        " | hits penumbra / Mitsuba | blocked penumbra / Mitsuba |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for scene, name, p, m in rows:
        lines.append(
            f"| {scene} | {name} ({p['n']}) | {p['closest']:.2f} | {m['closest']:.2f} | {m['closest'] / p['closest']:.2f}×"
            f" | {p['shadow']:.2f} | {m['shadow']:.2f} | {m['shadow'] / p['shadow']:.2f}×"
            f" | {p['hits']} / {m['hits']} | {p['blocked']} / {m['blocked']} |"
        )
    with open(args.out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("wrote", os.path.relpath(args.out, REPO))


if __name__ == "__main__":
    main()
