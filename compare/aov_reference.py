"""Mitsuba 3.9.1 renders of a scene with an `aov` (or `moment`) integrator,
written as Mitsuba's film holds them (all channels, Mitsuba's names), with
provenance: reference/NAME.exr and reference/NAME.json.

    python3 -m compare.aov_reference scenes/aov-shapes.xml --spp 1024

`reference.render` cannot make these: it wraps the scene's integrator in its
own moment estimator and keeps RGB only. The variant is `scalar_rgb`
because `shape_index` is a shape's index there (the JIT variants write the
shape pointer's bits). Box filter (the scene's), so each pixel holds the mean
of its samples' values.
"""

import argparse
import json
import platform
import time
from pathlib import Path

from compare.common import REPO, parse_defines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--spp", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--variant", default="scalar_rgb")
    ap.add_argument("--out", help="name in reference/ (default: the scene's stem)")
    ap.add_argument("-D", action="append", default=[], metavar="NAME=VALUE")
    args = ap.parse_args(argv)

    import mitsuba as mi

    mi.set_variant(args.variant)
    scene_path = Path(args.scene).resolve()
    name = args.out or scene_path.stem
    params = parse_defines(args.D)
    start = time.time()
    scene = mi.load_file(str(scene_path), **params)
    loaded = time.time()
    mi.render(scene, spp=args.spp, seed=args.seed)
    rendered = time.time()
    film = scene.sensors()[0].film()
    bitmap = film.bitmap()
    channels = [f.name for f in bitmap.struct_()]
    meta = bitmap.metadata()
    for key, value in (("mitsuba_version", mi.__version__), ("variant", args.variant), ("spp", str(args.spp)),
                       ("seed", str(args.seed)), ("scene", str(scene_path.relative_to(REPO)))):
        meta[key] = value
    out = REPO / "reference" / f"{name}.exr"
    bitmap.write(str(out))
    info = {
        "name": name,
        "scene": str(scene_path.relative_to(REPO)),
        "mitsuba": mi.__version__,
        "variant": args.variant,
        "integrator": scene.integrator().class_().name() if hasattr(scene.integrator(), "class_") else str(type(scene.integrator())),
        "spp": args.spp,
        "seed": args.seed,
        "params": params,
        "resolution": list(film.size()),
        "channels": channels,
        "command": "python3 -m compare.aov_reference " + " ".join(argv if argv is not None else __import__("sys").argv[1:]),
        "timings": {"load_s": round(loaded - start, 2), "render_s": round(rendered - loaded, 2)},
        "machine": platform.node(),
    }
    (REPO / "reference" / f"{name}.json").write_text(json.dumps(info, indent=1) + "\n")
    print(f"{out}: {len(channels)} channels {channels}, {info['timings']}")


if __name__ == "__main__":
    main()
