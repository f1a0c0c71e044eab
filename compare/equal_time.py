#!/usr/bin/env python3
"""Equal-time comparison of penumbra against Mitsuba 3.9.1 on one scene.

    python3 -m compare.equal_time SCENE.xml [--reference reference/NAME.exr]
        [--spps 4,16,64,256] [--penumbra-samplers independent,ldsampler]
        [--mitsuba-samplers independent,multijitter,ldsampler]
        [--variant llvm_ad_rgb|scalar_rgb|llvm_ad_spectral] [--penumbra-mode rgb|spectral]
        [--out-dir compare/results/NAME]
        [-D k=v ...] [--repeat R] [--seed S] [--renders-dir /tmp/...]

For each spp it renders the scene once (or R times) with penumbra for each
of its samplers (`penumbra render --sampler S`, overriding the scene's
sampler) and with Mitsuba for each of its samplers, interleaved (the
penumbra samplers, then the Mitsuba samplers; the order is reversed on odd
repeats). Each (renderer, sampler) pair is a separate series ("penumbra
independent", "penumbra ldsampler", "mitsuba multijitter", ...) in the CSV
(column `series`), the fits, the plot and the ratios (each penumbra series
against each Mitsuba series). penumbra's samplers: `independent` (uniform
random numbers per sample) and `ldsampler` (padded Owen-scrambled
(0,2)-sequences, like Mitsuba's ldsampler). It computes relMSE (eps = 0.01),
MSE and SMAPE (compare/metrics.py) against the reference (default
reference/<scene stem>.exr). Writes OUT_DIR/results.csv, OUT_DIR/fit.json and
OUT_DIR/convergence.png, and prints the efficiency ratios. --penumbra-mode M
runs `penumbra render --mode M` (issue 20; without it no --mode flag is
passed: the binary's default, RGB) and stops with a message if the binary
has no such option; pair `spectral` with a spectral Mitsuba variant and a
spectral reference (compare/spectral.py does).

What is timed (time.perf_counter around the call, in this process):
  penumbra  seconds_total = the whole `penumbra render` process, started with
            subprocess.run: process start, XML parse, mesh load, BVH build,
            render, EXR + PNG-preview write, exit (of a copy of the binary
            made at the start, so that a rebuild by someone else during the
            comparison does not change it half-way). seconds_load, seconds_bvh,
            seconds_render are parsed from its summary line `time load X s |
            BVH Y s | render Z s | total T s`; the spp it really used from
            its `resolution ... N spp` line. The same for every sampler.
  Mitsuba   seconds_total = mitsuba_run.render() + writing the EXR
            (common.write_exr, to the renders dir): XML read, sampler
            substitution, mi.load_string (parse, mesh load, Embree BVH build),
            the first mi.render (tracing, JIT codegen + LLVM compile or Dr.Jit
            kernel-cache lookup, execution), conversion to numpy, EXR write.
            seconds_render = mi.render only (incl. JIT; `render_s`),
            seconds_load = mi.load_string, jit_s / kernels_compiled from
            Dr.Jit's kernel history.
            NOT included: Python start-up, `import mitsuba`, mi.set_variant
            and the LLVM back-end initialisation (a tiny warm-up render of a
            built-in scene before the first timed run): a long-running
            Mitsuba user pays those once per session, not per render.
Both renderers use all cores (2 here) and write an EXR. Each run also logs
the 1-minute load average before and after, and the CPU time used by OTHER
processes during the run (/proc/stat busy time minus our own CPU time), as a
measure of how noisy its timing is. With --repeat R each configuration is run
R times (same seed, so the same image) and the minimum time is kept; the
repeats are the outer loop (all spps and configurations, then again), so a
burst of other work on the machine disturbs at most one repeat of a point.
Points whose fastest run was still disturbed (other processes used more than
--disturbed = 25% of all CPUs during it) are re-run up to --retries = 2
more times, after --retry-wait = 30 s.

Seeds: spp index i uses seed S + i (default S = 1000) for every series, so
the points of a curve are independent, and none equals a reference seed
(reference batches use Mitsuba seeds 0..31).

Efficiency = 1/(relMSE * seconds). Unbiased MC has relMSE ~ c/t, so each
configuration is summarised by c (smaller is better) in three ways:
  whole     c = geomean(relMSE * seconds_total) over the points whose time is
            not dominated by fixed overhead (t0 < t/2, t0 from the fit below;
            at least the 2 highest-spp points are always kept);
  render    c = geomean(relMSE * seconds_render) over all points;
  asymptotic  seconds_total = t0 + a*spp (least squares, t0 >= 0) and
            relMSE = b/spp (b = geomean(relMSE*spp)): c = a*b, the
            whole-process efficiency once t >> t0 (fixed overhead removed).
The efficiency ratio of a penumbra series over a Mitsuba series is
c_mitsuba / c_penumbra (> 1: penumbra reaches the same error in less time);
fit.json's ratios_penumbra_over[penumbra series][Mitsuba series].
Bias check: the slope of log relMSE against log spp (-1 if unbiased and the
reference noise is negligible), and relMSE compared with the reference's own
noise floor mean(var_ref/spp_ref/(ref^2+eps)) and with the relMSE expected
of Mitsuba's estimator at that spp, mean(var_ref/spp/(ref^2+eps)) + floor
(var_ref = reference/NAME.var.exr, the per-sample variance).
"""
import argparse
import sys

from compare import common
from compare import comparison as cmp


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("scene")
    ap.add_argument("--reference", default=None, help="default: reference/<scene stem>.exr (teapot-museum: teapot-envmap.exr)")
    ap.add_argument("--spps", default="4,16,64,256")
    ap.add_argument("--penumbra-samplers", default=",".join(cmp.PENUMBRA_SAMPLERS),
                    help="penumbra `render --sampler` values, each a series (default %(default)s)")
    ap.add_argument("--mitsuba-samplers", default=",".join(cmp.MITSUBA_SAMPLERS),
                    help="Mitsuba samplers, each a series (default %(default)s)")
    ap.add_argument("--variant", default=None, help="default: llvm_ad_rgb if libLLVM 19 loads, else scalar_rgb")
    ap.add_argument("--penumbra-mode", default=None, help="penumbra `render --mode` (rgb, spectral); default: no flag")
    ap.add_argument("--out-dir", default=None, help="default: compare/results/<scene stem>")
    ap.add_argument("--renders-dir", default=None, help="where the EXRs go (default /tmp/penumbra-equal-time/NAME)")
    ap.add_argument("-D", dest="defines", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--repeat", type=int, default=1, help="runs per configuration; the minimum time is kept")
    ap.add_argument("--seed", type=int, default=1000, help="spp index i uses seed+i")
    ap.add_argument("--threads", type=int, default=None, help="penumbra --threads (default: all cores)")
    ap.add_argument("--retries", type=int, default=2,
                    help="re-run points whose fastest run was disturbed (see --disturbed) up to N more times")
    ap.add_argument("--disturbed", type=float, default=0.25,
                    help="a run is disturbed if other processes used more than this share of all CPUs")
    ap.add_argument("--retry-wait", type=float, default=30.0, help="seconds to wait before each retry round")
    ap.add_argument("-v", "--verbose", action="store_true", help="log every single run")
    a = ap.parse_args(argv)
    common.default_penumbra()  # stops with a message if there is no binary
    res = cmp.run(a.scene, a.reference, cmp.parse_spps(a.spps), [s for s in a.mitsuba_samplers.split(",") if s],
              a.variant, a.out_dir, common.parse_defines(a.defines), a.repeat, a.seed, a.renders_dir, a.threads,
              print, a.retries, a.disturbed, a.retry_wait, a.verbose,
              [s for s in a.penumbra_samplers.split(",") if s], a.penumbra_mode)
    return 0 if res is not None else 2


if __name__ == "__main__":
    sys.exit(main())
