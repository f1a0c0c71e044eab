"""What every Python tool of the checkout shares: its paths, the penumbra
binary, EXR files, `-D name=value` lists and the names of comparison series.

The penumbra binary (`penumbra_binary`), first that applies:
    1. the path given (a tool's --penumbra option);
    2. $PENUMBRA;
    3. REPO/target/release/penumbra (`cargo build --release`);
    4. REPO/target/ci/penumbra (`cargo build --profile ci`, what CI builds).
A path given in 1 or 2 must exist: it is never silently replaced by 3 or 4.

EXR files are H x W x C float32 arrays; channels R, G, B (and A) come in
that order, then each layer's (m2.R, m2.G, m2.B), then other channels by name. Reading uses the OpenEXR package if it is installed, else
Mitsuba's Bitmap; writing uses Mitsuba's Bitmap if Mitsuba is installed
(lossless PIZ, Mitsuba's header, as the committed references were written),
else OpenEXR (PIZ too).
"""

import functools
import json
import os
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SHARED = REPO.parent / "shared"
SHARED_SCENES = SHARED / "scenes"
BUILDS = (REPO / "target" / "release" / "penumbra", REPO / "target" / "ci" / "penumbra")


class PenumbraNotFound(SystemExit):
    """No penumbra binary: a SystemExit, so a tool that meets it stops with the message alone."""


def _runnable(path):
    return path.is_file() and os.access(path, os.X_OK)


def penumbra_binary(given=None, environ=None, builds=BUILDS):
    """The penumbra binary to run (see the module docstring for the order), as an absolute Path."""
    environ = os.environ if environ is None else environ
    for source, value in (("given", given), ("$PENUMBRA", environ.get("PENUMBRA"))):
        if value:
            path = Path(value)
            if not _runnable(path):
                raise PenumbraNotFound(f"error: no runnable penumbra binary at {path} ({source})")
            return path.resolve()
    for path in builds:
        if _runnable(path):
            return path.resolve()
    raise PenumbraNotFound("error: no penumbra binary: set PENUMBRA, or build one (`cargo build --release` "
                           f"gives {builds[0]}, `cargo build --profile ci` gives {builds[-1]})")


@functools.cache
def default_penumbra():
    """penumbra_binary() as a string, resolved once per process."""
    return str(penumbra_binary())


def parse_defines(defs):
    """['max_depth=3', ...] -> {'max_depth': '3', ...} (the -D options of the tools)."""
    out = {}
    for d in defs or []:
        if "=" not in d:
            raise SystemExit(f"-D expects name=value, got {d!r}")
        k, val = d.split("=", 1)
        out[k] = val
    return out


# ---------------------------------------------------------------- EXR
def _openexr():
    try:
        import OpenEXR
    except ImportError:
        return None
    return OpenEXR


def read_exr(path, backend=None):
    """Reads an EXR into H x W x C float32. backend: 'openexr', 'mitsuba' or None (the first installed)."""
    import numpy as np

    OpenEXR = _openexr() if backend in (None, "openexr") else None
    if OpenEXR is None:
        if backend == "openexr":
            raise ImportError("the OpenEXR package is not installed")
        import mitsuba as mi

        return np.array(mi.Bitmap(str(path)), dtype=np.float32)
    with OpenEXR.File(str(path)) as f:
        # OpenEXR groups R, G, B (and A) into one "RGB"/"RGBA" channel; others stay single, by name
        parts = [c.pixels if c.pixels.ndim == 3 else c.pixels[..., None] for c in f.channels().values()]
        return np.ascontiguousarray(np.concatenate(parts, axis=2), dtype=np.float32)


def write_exr(path, arr, channel_names=None, metadata=None, backend=None):
    """Writes float32 EXR, lossless PIZ compression; 3 channels without names are RGB.
    metadata: header attributes (numbers, strings, booleans; anything else as JSON).
    backend: 'mitsuba', 'openexr' or None (Mitsuba if installed)."""
    import numpy as np

    arr = np.ascontiguousarray(arr, dtype=np.float32)
    names = channel_names or (["R", "G", "B"] if arr.shape[2] == 3 else [f"C{i}" for i in range(arr.shape[2])])
    attrs = {str(k): v if isinstance(v, (int, float, str, bool)) else json.dumps(v)
             for k, v in (metadata or {}).items()}
    mi = None
    if backend in (None, "mitsuba"):
        try:
            import mitsuba as mi
        except ImportError:
            if backend == "mitsuba":
                raise
    if mi is not None:
        if channel_names is None and arr.shape[2] == 3:
            bmp = mi.Bitmap(arr, mi.Bitmap.PixelFormat.RGB)
        else:
            bmp = mi.Bitmap(arr, mi.Bitmap.PixelFormat.MultiChannel, names)
        md = bmp.metadata()
        for k, v in attrs.items():
            md[k] = v
        bmp.write(str(path))
        return
    OpenEXR = _openexr()
    if OpenEXR is None:
        raise ImportError("write_exr needs Mitsuba or the OpenEXR package")
    header = {"compression": OpenEXR.PIZ_COMPRESSION, "type": OpenEXR.scanlineimage}
    header.update({k: int(v) if isinstance(v, bool) else v for k, v in attrs.items()})
    channels = {n: np.ascontiguousarray(arr[..., i]) for i, n in enumerate(names)}
    with OpenEXR.File(header, channels) as f:
        f.write(str(path))


# ---------------------------------------------------------------- series labels
def series_of(row):
    """Series name of a results.csv row: "penumbra independent", "mitsuba ldsampler", ...
    Also for CSVs written before the `series` column existed, whose penumbra
    rows have sampler "penumbra": that penumbra always ran with the scene's
    own sampler, `independent` in all our scenes."""
    if row.get("series"):
        return row["series"]
    s = row["sampler"]
    if row["renderer"] == "penumbra" and s in ("penumbra", ""):
        s = "independent"
    return f"{row['renderer']} {s}"


def is_penumbra(series):
    return series.startswith("penumbra")


def label(series):
    """The series as the summaries print it ("Mitsuba multijitter")."""
    return series.replace("mitsuba ", "Mitsuba ")


def sampler_of(series):
    """The sampler part of a series name ("" for none)."""
    return series.split(" ", 1)[1] if series and " " in series else (series or "")


def sensor_xml(fov, origin, target, width, height):
    """The `<sensor>` of the scenes the compare scripts write: perspective,
    `fov` degrees along x, looking from `origin` at `target` (up +y), the
    independent sampler with `$spp` samples, an hdrfilm of `width` ×
    `height` with the box filter (4-space indented)."""
    return f"""    <sensor type="perspective">
        <float name="fov" value="{fov}"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="{origin}" target="{target}" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="{width}"/>
            <integer name="height" value="{height}"/>
            <rfilter type="box"/>
        </film>
    </sensor>
"""
