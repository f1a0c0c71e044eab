#!/usr/bin/env python3
"""Pools equal_time.py results of several runs and keeps only undisturbed timings.

    python3 -m compare.clean_points compare/results compare/results/first-run [--max-others 0.05]

Each argument is an all.py output directory (with <scene>/results.csv). The
images of a configuration (renderer, sampler, spp, seed) are the same in
every run (fixed seeds), so runs of different all.py invocations are just
more repeats: for each scene, configuration and spp this keeps the fastest
run during which other processes used at most --max-others of the CPUs
(`others_cpu_frac`). A configuration is a series, "penumbra independent",
"penumbra ldsampler", "mitsuba multijitter", ... (column `series`; in CSVs
written before penumbra had --sampler, whose penumbra rows have sampler
"penumbra", those rows are "penumbra independent": that penumbra always used
the scenes' own sampler, independent in all our scenes). For each penumbra
series and each Mitsuba series, at each spp where both have such a clean
run, it prints the efficiency ratio at that point,
(relMSE_mitsuba * t_mitsuba) / (relMSE_penumbra * t_penumbra), for the
whole-run and the render-only time, the time ratio and the relMSE ratio,
and their geometric means over the clean spps. --penumbra-samplers and
--mitsuba-samplers restrict the series. Prints a markdown table.
"""
import argparse
import csv
import math
import os
import sys

from compare.common import is_penumbra, series_of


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
                    cfg = series_of(r)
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
    ap.add_argument("--penumbra-samplers", default=None, help="only these penumbra series (default: all found)")
    ap.add_argument("--mitsuba-samplers", default=None, help="only these Mitsuba series (default: all found)")
    a = ap.parse_args(argv)
    best = load(a.dirs, a.max_others)

    def wanted(cfg):
        sel = a.penumbra_samplers if is_penumbra(cfg) else a.mitsuba_samplers
        return sel is None or cfg.split(" ", 1)[1] in sel.split(",")

    best = {k: v for k, v in best.items() if wanted(k[1])}
    scenes = sorted({k[0] for k in best})
    print(f"Clean points: other processes used <= {a.max_others:.0%} of the CPUs during the run "
          f"(fastest such run over {', '.join(a.dirs)}).")
    print()
    print("| scene | penumbra | vs Mitsuba | clean spps | whole-run ratio | render-only ratio | "
          "time per image, Mitsuba / penumbra | relMSE, Mitsuba / penumbra |")
    print("|---|---|---|---|---|---|---|---|")
    for s in scenes:
        pcfgs = sorted({k[1] for k in best if k[0] == s and is_penumbra(k[1])})
        cfgs = sorted({k[1] for k in best if k[0] == s and not is_penumbra(k[1])})
        for pc in pcfgs:
            for c in cfgs:
                ps, ms = pc.split(" ", 1)[1], c.split(" ", 1)[1]
                spps = sorted(n for (s2, c2, n) in best if s2 == s and c2 == c and (s, pc, n) in best)
                if not spps:
                    print(f"| {s} | {ps} | {ms} | none | | | | |")
                    continue
                w, rr, tt, ee = [], [], [], []
                for n in spps:
                    p, m = best[(s, pc, n)], best[(s, c, n)]
                    ep, em = float(p["rel_mse"]), float(m["rel_mse"])
                    w.append(em * float(m["seconds_total"]) / (ep * float(p["seconds_total"])))
                    rr.append(em * float(m["seconds_render"]) / (ep * float(p["seconds_render"])))
                    tt.append(float(m["seconds_total"]) / float(p["seconds_total"]))
                    ee.append(em / ep)
                print(f"| {s} | {ps} | {ms} | {', '.join(map(str, spps))} | {gm(w):.2f}× "
                      f"({min(w):.2f}–{max(w):.2f}) | {gm(rr):.2f}× | {gm(tt):.2f} | {gm(ee):.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
