#!/usr/bin/env python3
"""Pools equal_time.py results of several runs and keeps only undisturbed timings.

    python3 compare/clean_points.py compare/results compare/results/first-run [--max-others 0.05]

Each argument is an all.py output directory (with <scene>/results.csv). The
images of a configuration (renderer, sampler, spp, seed) are the same in
every run (fixed seeds), so runs of different all.py invocations are just
more repeats: for each scene, configuration and spp this keeps the fastest
run during which other processes used at most --max-others of the CPUs
(`others_cpu_frac`). At each spp where penumbra and a Mitsuba configuration
both have such a clean run, it prints the efficiency ratio at that point,
(relMSE_mitsuba * t_mitsuba) / (relMSE_penumbra * t_penumbra), for the
whole-run and the render-only time, the time ratio and the relMSE ratio,
and their geometric means over the clean spps. Prints a markdown table.
"""
import argparse
import csv
import math
import os
import sys


def load(dirs, max_others):
    best = {}  # (scene, config, spp) -> row
    for d in dirs:
        for scene in sorted(os.listdir(d)):
            p = os.path.join(d, scene, "results.csv")
            if not os.path.exists(p):
                continue
            with open(p) as f:
                for r in csv.DictReader(f):
                    if float(r["others_cpu_frac"]) > max_others:
                        continue
                    cfg = "penumbra" if r["renderer"] == "penumbra" else f"mitsuba {r['sampler']}"
                    k = (scene, cfg, int(r["spp"]))
                    r = dict(r, source=d)
                    if k not in best or float(r["seconds_total"]) < float(best[k]["seconds_total"]):
                        best[k] = r
    return best


def gm(xs):
    return math.exp(sum(math.log(x) for x in xs) / len(xs)) if xs else float("nan")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--max-others", type=float, default=0.05)
    a = ap.parse_args(argv)
    best = load(a.dirs, a.max_others)
    scenes = sorted({k[0] for k in best})
    print(f"Clean points: other processes used <= {a.max_others:.0%} of the CPUs during the run "
          f"(fastest such run over {', '.join(a.dirs)}).")
    print()
    print("| scene | vs | clean spps | whole-run ratio | render-only ratio | time per image, Mitsuba / penumbra | "
          "relMSE, Mitsuba / penumbra |")
    print("|---|---|---|---|---|---|---|")
    for s in scenes:
        cfgs = sorted({k[1] for k in best if k[0] == s and k[1] != "penumbra"})
        for c in cfgs:
            spps = sorted(n for (s2, c2, n) in best if s2 == s and c2 == c and (s, "penumbra", n) in best)
            if not spps:
                print(f"| {s} | {c} | none | | | | |")
                continue
            w, rr, tt, ee = [], [], [], []
            for n in spps:
                p, m = best[(s, "penumbra", n)], best[(s, c, n)]
                ep, em = float(p["rel_mse"]), float(m["rel_mse"])
                w.append(em * float(m["seconds_total"]) / (ep * float(p["seconds_total"])))
                rr.append(em * float(m["seconds_render"]) / (ep * float(p["seconds_render"])))
                tt.append(float(m["seconds_total"]) / float(p["seconds_total"]))
                ee.append(em / ep)
            print(f"| {s} | {c} | {', '.join(map(str, spps))} | {gm(w):.2f}× ({min(w):.2f}–{max(w):.2f}) | "
                  f"{gm(rr):.2f}× | {gm(tt):.2f} | {gm(ee):.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
