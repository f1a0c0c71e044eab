"""One `path` integrator parameter, value against value: relMSE against the
Mitsuba references at equal spp, and the run's cost, interleaved.

    python3 compare/integrator_option.py --parameter NAME --kind integer|string
        --values A,B,... [--bin PENUMBRA] [--spp 16] [--seeds 3] [--first-seed 0]
        [--samplers independent,ldsampler] [--scenes cornell-box,bunny,veach-mis]
        [--threads N] [--out compare/results/NAME.md]

Examples: `--parameter reuse --kind integer --values 1,2,3,4` (path reuse,
compare/results/path-reuse.md; `compare/path_reuse.py` runs this one),
`--parameter emitter_selection --kind string --values uniform,spatial`
(compare/results/emitter-selection.md).

Each scene is copied with `<KIND name="NAME" value="$NAME"/>` added to its
integrator; for each seed, sampler and value (runs interleaved, so slow
phases of a loaded machine hit every value alike) penumbra renders at the
reference's resolution, and relMSE (ε = 0.01) is taken against
reference/SCENE.exr. Cost is the whole process: wall seconds, and CPU
seconds (user + system of the child, less disturbed by other processes on a
shared machine). Efficiency of a value = (relMSE·CPU s of the first value) /
(relMSE·CPU s of this one), both averaged over the seeds.
"""
import argparse
import os
import resource
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, REPO)
from compare.metrics import relmse  # noqa: E402
from compare.common import read_exr  # noqa: E402


def scene_copy(name, out_dir, parameter, kind, default):
    """The benchmark scene `name` with the integrator parameter `parameter`
    bound to `$parameter` (default `default`), its meshes found from anywhere."""
    src = os.path.join(REPO, "..", "shared", "scenes", name + ".xml")
    if not os.path.exists(src):
        src = os.path.join("/work/shared/scenes", name + ".xml")
    text = open(src).read()
    meshes = os.path.abspath(os.path.join(os.path.dirname(src), "..", "meshes"))
    text = text.replace('"../meshes/', f'"{meshes}/')
    text = text.replace('<integrator type="path">',
                        f'<integrator type="path">\n<{kind} name="{parameter}" value="${parameter}"/>', 1)
    text = text.replace('<default name="spp"', f'<default name="{parameter}" value="{default}"/>\n<default name="spp"', 1)
    path = os.path.join(out_dir, name + ".xml")
    open(path, "w").write(text)
    return path


def render(binary, scene, out, spp, seed, sampler, parameter, value, threads=None):
    """Runs penumbra; returns (wall s, CPU s) of the whole process."""
    cmd = [binary, "render", scene, "-o", out, "--spp", str(spp), "--seed", str(seed), "--sampler", sampler,
           "-D", f"{parameter}={value}", "-q"]
    if threads:
        cmd += ["--threads", str(threads)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv=None, defaults=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--parameter", required=not defaults)
    ap.add_argument("--kind", default="integer", choices=["integer", "string", "boolean", "float"])
    ap.add_argument("--values", "--blocks", required=not defaults, help="comma-separated; the first is the baseline")
    ap.add_argument("--bin", default=os.path.join(os.environ.get("CARGO_TARGET_DIR", "target"), "ci", "penumbra"))
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--samplers", default="independent,ldsampler")
    ap.add_argument("--scenes", default="cornell-box,bunny,veach-mis")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--work", default=None, help="scratch directory (default /tmp/PARAMETER)")
    ap.add_argument("--out", default=None, help="markdown table (default: print only)")
    if defaults:
        ap.set_defaults(**defaults)
    a = ap.parse_args(argv)
    work = a.work or os.path.join("/tmp", a.parameter.replace("_", "-"))
    os.makedirs(work, exist_ok=True)
    values = a.values.split(",")
    samplers = a.samplers.split(",")
    rows = []
    for name in a.scenes.split(","):
        scene = scene_copy(name, work, a.parameter, a.kind, values[0])
        ref = read_exr(os.path.join(REPO, "reference", name + ".exr"))[..., :3]
        err = {(s, v): [] for s in samplers for v in values}
        wall = {(s, v): [] for s in samplers for v in values}
        cpu = {(s, v): [] for s in samplers for v in values}
        for seed in range(a.first_seed, a.first_seed + a.seeds):
            for s in samplers:
                for v in values:
                    out = os.path.join(work, f"{name}-{s}-{v}-{seed}.exr")
                    w, c = render(a.bin, scene, out, a.spp, seed, s, a.parameter, v, a.threads)
                    wall[s, v].append(w)
                    cpu[s, v].append(c)
                    err[s, v].append(relmse(read_exr(out)[..., :3], ref))
        for s in samplers:
            e0, c0 = np.mean(err[s, values[0]]), np.mean(cpu[s, values[0]])
            for v in values:
                e, t, c = np.mean(err[s, v]), np.mean(wall[s, v]), np.mean(cpu[s, v])
                sd = np.std(err[s, v], ddof=1) / np.sqrt(len(err[s, v])) if len(err[s, v]) > 1 else float("nan")
                rows.append((name, s, v, e, sd, t, c, e0 / e, c / c0, (e0 * c0) / (e * c)))
                print(f"{name:12s} {s:12s} {a.parameter}={v:10s} relMSE {e:.4e} ± {sd:.1e}  {t:6.2f} s  "
                      f"CPU {c:6.2f} s  relMSE ratio {e0 / e:5.2f}  CPU ratio {c / c0:5.2f}  "
                      f"efficiency {(e0 * c0) / (e * c):5.2f}", flush=True)
    if a.out:
        first = values[0]
        command = "python3 compare/integrator_option.py " + " ".join(sys.argv[1:] if argv is None else argv)
        stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
        header = [f"# `{a.parameter}`: {', '.join(values)}", "",
                  f"Generated on {stamp} by `{command}` (binary `{a.bin}`; load average before "
                  f"{os.getloadavg()[0]:.2f}). relMSE against reference/SCENE.exr (ε = 0.01) at the "
                  "references' resolution; cost of the whole process; see the script's docstring.", ""]
        lines = header + [f"| scene | sampler | {a.parameter} | relMSE ({a.spp} spp, {a.seeds} seeds, ± s.e.) | wall s | CPU s | "
                 f"relMSE {first}/this | CPU this/{first} | efficiency this/{first} |", "|---|---|---|---|---|---|---|---|---|"]
        for (name, s, v, e, sd, t, c, r, cr, eff) in rows:
            lines.append(f"| {name} | {s} | {v} | {e:.4e} ± {sd:.1e} | {t:.2f} | {c:.2f} | {r:.2f} | {cr:.2f} | "
                         f"**{eff:.2f}** |")
        open(a.out, "w").write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
