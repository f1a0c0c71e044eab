"""Path reuse (`path` integrator's `reuse`): relMSE against the Mitsuba
references at equal spp, and interleaved wall times, reuse off vs on.

    python3 compare/path_reuse.py [--bin PENUMBRA] [--spp 16] [--seeds 3]
        [--blocks 1,2,3,4] [--samplers independent,ldsampler]
        [--scenes cornell-box,bunny,veach-mis] [--out compare/results/path-reuse.md]

Each scene is copied with `<integer name="reuse" value="$reuse"/>` added to
its integrator; for each seed, sampler and block size (runs interleaved, so
slow phases of a loaded machine hit every variant alike) penumbra renders
at the reference's resolution, and relMSE (ε = 0.01) is taken against
reference/NAME.exr. Wall time is the whole process. Efficiency ratio of a
block size = (relMSE·s of reuse 1) / (relMSE·s of that size), both averaged
over the seeds.
"""
import argparse
import os
import re
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, REPO)
from compare.metrics import relmse  # noqa: E402
from compare.common import read_exr  # noqa: E402


def scene_copy(name, out_dir):
    src = os.path.join(REPO, "..", "shared", "scenes", name + ".xml")
    if not os.path.exists(src):
        src = os.path.join("/work/shared/scenes", name + ".xml")
    text = open(src).read()
    meshes = os.path.abspath(os.path.join(os.path.dirname(src), "..", "meshes"))
    text = text.replace('"../meshes/', f'"{meshes}/')
    text = text.replace('<integrator type="path">', '<integrator type="path">\n<integer name="reuse" value="$reuse"/>', 1)
    text = text.replace('<default name="spp"', '<default name="reuse" value="1"/>\n<default name="spp"', 1)
    path = os.path.join(out_dir, name + ".xml")
    open(path, "w").write(text)
    return path


def render(binary, scene, out, spp, seed, sampler, block, threads=None):
    cmd = [binary, "render", scene, "-o", out, "--spp", str(spp), "--seed", str(seed), "--sampler", sampler,
           "-D", f"reuse={block}", "-q"]
    if threads:
        cmd += ["--threads", str(threads)]
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(os.environ.get("CARGO_TARGET_DIR", "target"), "ci", "penumbra"))
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--blocks", default="1,2,3,4")
    ap.add_argument("--samplers", default="independent,ldsampler")
    ap.add_argument("--scenes", default="cornell-box,bunny,veach-mis")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--work", default="/tmp/path-reuse")
    ap.add_argument("--out", default=None, help="markdown table (default: print only)")
    a = ap.parse_args(argv)
    os.makedirs(a.work, exist_ok=True)
    blocks = [int(b) for b in a.blocks.split(",")]
    samplers = a.samplers.split(",")
    rows = []
    for name in a.scenes.split(","):
        scene = scene_copy(name, a.work)
        ref = read_exr(os.path.join(REPO, "reference", name + ".exr"))[..., :3]
        err = {(s, b): [] for s in samplers for b in blocks}
        sec = {(s, b): [] for s in samplers for b in blocks}
        for seed in range(a.first_seed, a.first_seed + a.seeds):
            for s in samplers:
                for b in blocks:
                    out = os.path.join(a.work, f"{name}-{s}-{b}-{seed}.exr")
                    sec[s, b].append(render(a.bin, scene, out, a.spp, seed, s, b, a.threads))
                    err[s, b].append(relmse(read_exr(out)[..., :3], ref))
        for s in samplers:
            e0, t0 = np.mean(err[s, blocks[0]]), np.mean(sec[s, blocks[0]])
            for b in blocks:
                e, t = np.mean(err[s, b]), np.mean(sec[s, b])
                sd = np.std(err[s, b], ddof=1) / np.sqrt(len(err[s, b])) if len(err[s, b]) > 1 else float("nan")
                rows.append((name, s, b, e, sd, t, e0 / e, t / t0, (e0 * t0) / (e * t)))
                print(f"{name:12s} {s:12s} {b}x{b}  relMSE {e:.4e} ± {sd:.1e}  {t:6.2f} s  "
                      f"relMSE ratio {e0 / e:5.2f}  time ratio {t / t0:5.2f}  efficiency {(e0 * t0) / (e * t):5.2f}",
                      flush=True)
    if a.out:
        lines = [f"| scene | sampler | block | relMSE ({a.spp} spp, {a.seeds} seeds, ± s.e.) | s | relMSE off/on | "
                 "time on/off | efficiency on/off |", "|---|---|---|---|---|---|---|---|"]
        for (name, s, b, e, sd, t, r, tr, eff) in rows:
            lines.append(f"| {name} | {s} | {b}×{b} | {e:.4e} ± {sd:.1e} | {t:.2f} | {r:.2f} | {tr:.2f} | {eff:.2f} |")
        open(a.out, "w").write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
