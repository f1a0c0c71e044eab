"""Renders real Mitsuba 3 scene files as they are, with penumbra and (with
--mitsuba) with Mitsuba 3.9.1, and reports which render, which agree, and
what stops the rest.

    python3 -m compare.gallery [SCENE.xml | DIR ...] [--mitsuba] [--spp 16]
                               [--batches 16] [--film 96]
                               [--out compare/results/gallery.md]

Default input: ../shared/mitsuba-gallery/docs/scenes (Mitsuba's
documentation scenes); `@LIST` reads the inputs from a file, one a line.
A directory means its *.xml files (not its include/ or fragments/
folders). Each file is rendered unchanged, with `-D spp=N`
when the file declares `<default name="spp">` or needs it (an undefined
`$spp`); both renderers get the same definitions.

--film N shrinks a larger film so that its longer side is N pixels (the
aspect ratio kept, each side rounded, at least 1): a width or height given
as `$name` is set with `-D name=...`; a literal one is changed in a copy of
the file written beside it (so that relative paths still resolve) and
removed afterwards. Both renderers render the same shrunk film.

A file whose meshes, textures or includes are missing (a `filename` that
resolves to no file, relative to the scene's folder or a `<path>` folder)
is not rendered: it is listed under "Assets missing" and counted neither as
tried nor as blocked. With --mitsuba, a file that Mitsuba 3.9.1 does not
load either (a plugin it lacks, a property it does not use, an element of
Mitsuba 0.6) is no Mitsuba 3 scene: it is listed under "Not Mitsuba 3
scenes", also uncounted, with Mitsuba's error.

Agreement (--mitsuba): both renderers render K = --batches independent
images of --spp samples (penumbra: seeds 0..K-1; Mitsuba: seeds
1000+k). Per 8x8 block and channel, the K block means give the block's mean
and the variance of that mean, whatever the reconstruction filter (a filter
correlates neighbouring pixels, so per-pixel variances would underestimate a
block's). z = (A - B) / sqrt(s_A^2/K + s_B^2/K); a scene agrees when
max |z| over the m blocks stays below the Sidak critical value for a family
false-failure rate of 1e-3 under a normal approximation. With K = 16 the
variance estimates have 15 degrees of freedom each, so the true per-block
tail is heavier than normal: the family false-failure rate is about 1-2%
per scene for a 96x72 image, not 1e-3 (a survey, not a unit test; a scene
that fails is rendered again with more batches before it is called a
disagreement).

Blockers: the first error penumbra prints, reduced to the feature it names
(unsupported plugin, unknown parameter, ...), counted over the files.
"""
import argparse
import collections
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from compare import common
from compare.metrics import relmse, z_crit

GALLERY = common.SHARED / "mitsuba-gallery" / "docs" / "scenes"
BLOCK = 8


def scene_files(inputs):
    """The scene files of the inputs: files as given, directories' *.xml."""
    out = []
    for item in inputs:
        p = Path(item)
        if p.is_dir():
            out += sorted(q.resolve() for q in p.glob("*.xml") if q.is_file() and not q.name.startswith(".gallery-"))
        elif p.is_file():
            out.append(p.resolve())
        else:
            raise SystemExit(f"error: {item}: no such file or directory")
    return out


def declared_defaults(path):
    return dict(re.findall(r'<default\s+name="([^"]+)"\s+value="([^"]*)"', path.read_text(errors="replace")))


def _resolve(value, defines):
    return re.sub(r"\$(\w+)", lambda m: defines.get(m[1], m[0]), value)


def missing_assets(scene, defines, root=None, seen=None, folders=None):
    """The files the scene names (`filename` values, following `<include>`)
    that do not exist, relative to the scene's folder as Mitsuba resolves
    them, to the folders its `<path value=...>` elements add, or, in an
    included file, to its own folder."""
    root = root or scene
    seen = seen if seen is not None else set()
    if scene in seen:
        return []
    seen.add(scene)
    text = re.sub(r"<!--.*?-->", "", scene.read_text(errors="replace"), flags=re.S)
    defines = {**declared_defaults(scene), **defines}
    folders = (folders or []) + [scene.parent / _resolve(v, defines)
                                 for v in re.findall(r'<path\b[^>]*\bvalue="([^"]*)"', text)]
    bases = [root.parent] + ([scene.parent] if scene.parent != root.parent else []) + folders
    missing = []
    for tag in re.findall(r"<(?:string|include)\b[^>]*>", text):
        if tag.startswith("<string") and 'name="filename"' not in tag:
            continue
        m = re.search(r'\b(?:value|filename)="([^"]*)"', tag.replace('name="filename"', ""))
        if not m:
            continue
        value = _resolve(m[1], defines)
        found = next((b / value for b in bases if (b / value).is_file()), None)
        if found is None:
            missing.append(value)
        elif tag.startswith("<include"):
            missing += missing_assets(found.resolve(), defines, root, seen, folders)
    return missing


FILM_SIDE = r'<integer\b[^>]*\bname="({})"[^>]*>'


def shrink_film(scene, defines, side):
    """(defines, path to render) with the film's longer side at most `side`
    pixels; the path is a copy beside the scene when a literal size had to
    change (the caller removes it), else the scene itself."""
    text = scene.read_text(errors="replace")
    uncommented = re.sub(r"<!--.*?-->", lambda m: " " * len(m[0]), text, flags=re.S)
    film = re.search(r"<film\b[^>]*?/>|<film\b.*?</film>", uncommented, re.S)
    all_defines = {**declared_defaults(scene), **defines}
    if film is None:
        # The film of an included file (Mitsuba's cbox: fragments/base.xml)
        # can be shrunk only through its `$name` sizes.
        for inc in re.findall(r'<include\b[^>]*\bfilename="([^"]*)"', uncommented):
            part = scene.parent / _resolve(inc, all_defines)
            if part.is_file():
                all_defines = {**declared_defaults(part), **all_defines}
                film = re.search(r"<film\b.*?</film>", part.read_text(errors="replace"), re.S)
                if film:
                    break
        if film is None:
            return defines, scene
        text = None
    if film[0].endswith("/>"):
        return defines, scene
    block = film[0]
    tags = {}
    for name in ("width", "height"):
        m = re.search(FILM_SIDE.format(name), block)
        if m:
            v = re.search(r'value="([^"]*)"', m[0])
            tags[name] = (m, v[1] if v else None)
    try:
        size = {n: int(_resolve(tags[n][1], all_defines)) if n in tags else d for n, d in (("width", 768), ("height", 576))}
    except (TypeError, ValueError):
        return defines, scene
    longer = max(size.values())
    if longer <= side:
        return defines, scene
    new = {n: max(1, round(v * side / longer)) for n, v in size.items()}
    defines = dict(defines)
    edits = []
    for n in ("width", "height"):
        raw = tags[n][1] if n in tags else None
        var = re.fullmatch(r"\$(\w+)", raw or "")
        if var:
            defines[var[1]] = str(new[n])
        elif n in tags:
            m = tags[n][0]
            tag = re.sub(r'value="[^"]*"', f'value="{new[n]}"', m[0])
            edits.append((film.start() + m.start(), film.start() + m.end(), tag))
        else:
            at = film.start() + block.index(">") + 1
            edits.append((at, at, f'<integer name="{n}" value="{new[n]}"/>'))
    if not edits:
        return defines, scene
    if text is None:  # a literal size in an included file: left as it is
        return defines, scene
    for start, end, tag in sorted(edits, reverse=True):
        text = text[:start] + tag + text[end:]
    copy = scene.with_name(f".gallery-film-{scene.name}")
    copy.write_text(text)
    return defines, copy


def first_error(stderr):
    for line in stderr.splitlines():
        line = re.sub(r"\x1b\[[0-9;]*m", "", line).strip()
        if line.startswith("error"):
            return line
    lines = [l for l in stderr.splitlines() if l.strip()]
    return lines[-1] if lines else "failed without a message"


def blocker_of(message):
    """The feature an error message names, for counting."""
    patterns = [
        (r'<(\w+) type="([^"]+)">: unsupported \w+ type', lambda m: f'{m[1]} type="{m[2]}"'),
        (r'<(integrator|sampler) type="([^"]+)">: unsupported (?:integrator|sampler)', lambda m: f'{m[1]} type="{m[2]}"'),
        (r'<spectrum name="[^"]*" type="([^"]+)">: unsupported spectrum plugin', lambda m: f'spectrum type="{m[1]}"'),
        (r'unsupported object <(\w+) type="([^"]+)">', lambda m: f'<{m[1]} type="{m[2]}"> (top level)'),
        (r'<(\w+) type="([^"]+)">: unknown parameter \'([^\']+)\'', lambda m: f'{m[2]}: parameter {m[3]}'),
        (r"only uniform spectra", lambda m: "spectra (wavelength:value)"),
        (r"<(\w+) type=\"([^\"]+)\">: (.{0,60})", lambda m: f'{m[2]}: {m[3]}'),
    ]
    for pattern, name in patterns:
        m = re.search(pattern, message)
        if m:
            return name(m)
    return re.sub(r"^error: [^:]*:\d+:\d+: ", "", message)[:80]


def run_penumbra(scene, out_exr, spp, seed, defines, timeout):
    cmd = [common.default_penumbra(), "render", str(scene), "-o", str(out_exr), "-q", "--seed", str(seed)]
    cmd += ["--spp", str(spp)]
    for k, v in defines.items():
        cmd += ["-D", f"{k}={v}"]
    t0 = time.perf_counter()
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=scene.parent)
    except subprocess.TimeoutExpired:
        return None, f"timeout after {timeout} s", timeout
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        return None, first_error(r.stderr), dt
    return common.read_exr(out_exr)[..., :3].astype(np.float64), None, dt


def block_means(img):
    h, w = img.shape[:2]
    hb, wb = h // BLOCK, w // BLOCK
    c = img[: hb * BLOCK, : wb * BLOCK].reshape(hb, BLOCK, wb, BLOCK, -1)
    return c.mean(axis=(1, 3))


def batch_stats(images):
    """(mean image, block means' mean, variance of one batch's block mean)."""
    stack = np.stack(images)
    blocks = np.stack([block_means(i) for i in images])
    return stack.mean(axis=0), blocks.mean(axis=0), blocks.var(axis=0, ddof=1)


def agreement(pen, mit, k_pen, k_mit):
    _, a, va = pen
    _, b, vb = mit
    # Blocks without noise on either side (a constant background) agree when
    # they are equal to float rounding (1e-5 relative).
    rounding = 1e-5 * np.maximum(np.abs(a), np.abs(b))
    den = np.sqrt(va / k_pen + vb / k_mit + rounding * rounding)
    diff = a - b
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(den > 0, diff / np.where(den > 0, den, 1), np.where(diff == 0, 0, np.inf))
    m = z.size
    return float(np.max(np.abs(z))), z_crit(m, 1e-3), m


def mitsuba_batches(scene, spp, batches, defines):
    from compare import mitsuba_run as mr
    mr.setup_variant(None)
    params = dict(defines)
    loaded, _ = mr.load_scene(str(scene), params=params)
    t0 = time.perf_counter()
    images = [mr.render_loaded(loaded, spp, 1000 + k)[0][..., :3].astype(np.float64) for k in range(batches)]
    return images, time.perf_counter() - t0


def mitsuba_loads(scene, defines):
    """None when Mitsuba loads the file, else the first line of its error."""
    from compare import mitsuba_run as mr
    mr.setup_variant(None)
    try:
        mr.load_scene(str(scene), params=dict(defines))
    except Exception as e:
        return str(e).splitlines()[0][:100]
    return None


def survey_scene(scene, name, defines, args, tmp):
    """One file's row: penumbra's first error, or (with --mitsuba) the
    agreement with Mitsuba. A file penumbra cannot render and Mitsuba cannot
    load either is no Mitsuba 3 scene: its row has `refused`."""
    img, err, dt = run_penumbra(scene, tmp / "probe.exr", 1, 0, defines, args.timeout)
    if err and "undefined variable '$spp'" in err:
        # The file expects `-D spp=N` on the command line (Mitsuba needs it too).
        defines["spp"] = str(args.spp)
        img, err, dt = run_penumbra(scene, tmp / "probe.exr", 1, 0, defines, args.timeout)
    row = {"scene": name, "error": err, "agree": None}
    if err:
        if args.mitsuba:
            why = mitsuba_loads(scene, defines)
            if why:
                row["refused"] = why
        return row
    if not args.mitsuba:
        return row
    try:
        mit_images, mit_s = mitsuba_batches(scene, args.spp, args.batches, defines)
    except Exception as e:  # Mitsuba refuses the file: no Mitsuba 3 scene, though penumbra renders it
        row["refused"] = f"{str(e).splitlines()[0][:100]} (penumbra renders it)"
        return row
    pen_images = []
    t0 = time.perf_counter()
    for k in range(args.batches):
        im, err2, _ = run_penumbra(scene, tmp / f"b{k}.exr", args.spp, k, defines, args.timeout)
        if err2:
            row["error"] = err2
            return row
        pen_images.append(im)
    pen_s = time.perf_counter() - t0
    if pen_images[0].shape != mit_images[0].shape:
        row["agree"] = f"size {pen_images[0].shape} vs Mitsuba {mit_images[0].shape}"
        return row
    pen, mit = batch_stats(pen_images), batch_stats(mit_images)
    zmax, zc, m = agreement(pen, mit, args.batches, args.batches)
    nonfinite = int((~np.isfinite(pen[0])).sum())
    row.update(zmax=zmax, zcrit=zc, blocks=m, nonfinite=nonfinite,
               relmse=float(relmse(pen[0], mit[0])), pen_s=pen_s, mit_s=mit_s,
               size=f"{pen_images[0].shape[1]}x{pen_images[0].shape[0]}")
    row["agree"] = bool(zmax <= zc and nonfinite == 0)
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], fromfile_prefix_chars="@")
    ap.add_argument("inputs", nargs="*", default=[str(GALLERY)],
                    help="scene files or folders (@LIST reads them from a file, one a line)")
    ap.add_argument("--mitsuba", action="store_true", help="also render with Mitsuba and test agreement")
    ap.add_argument("--spp", type=int, default=16, help="samples per pixel of each batch")
    ap.add_argument("--batches", type=int, default=16)
    ap.add_argument("--timeout", type=float, default=300)
    ap.add_argument("--film", type=int, default=None, metavar="N",
                    help="shrink larger films to a longer side of N pixels")
    ap.add_argument("--out", default=None, help="markdown report (default: print only)")
    args = ap.parse_args(argv)

    rows = []
    blockers = collections.Counter()
    missing, refused = [], []
    scenes = scene_files(args.inputs)
    names = collections.Counter(q.name for q in scenes)
    with tempfile.TemporaryDirectory() as tmp:
        for scene in scenes:
            name = scene.name if names[scene.name] == 1 else f"{scene.parent.name}/{scene.name}"
            lacking = missing_assets(scene, {})
            if lacking:
                missing.append((name, lacking))
                print({"scene": name, "missing": lacking[:3]}, flush=True)
                continue
            defines = {k: str(args.spp) for k in declared_defaults(scene) if k == "spp"}
            render = scene
            if args.film:
                defines, render = shrink_film(scene, defines, args.film)
            try:
                row = survey_scene(render, name, defines, args, Path(tmp))
            finally:
                if render != scene:
                    render.unlink()
            if row.get("refused"):
                refused.append((name, row["refused"]))
                continue
            if row["error"]:
                blockers[blocker_of(row["error"])] += 1
            rows.append(row)
            print(row, flush=True)

    rendered = [r for r in rows if not r["error"]]
    lines = [f"# penumbra on {len(rows)} Mitsuba 3 scene files, as they are", "",
             f"Command: `python3 -m compare.gallery {' '.join(argv if argv is not None else sys.argv[1:])}`", "",
             f"Rendered: {len(rendered)} of {len(rows)}."]
    if args.mitsuba:
        agree = [r for r in rendered if r["agree"] is True]
        lines.append(f"Agree with Mitsuba 3.9.1 (block z-test, {args.batches} batches of {args.spp} spp each): "
                     f"{len(agree)} of {len(rendered)} rendered.")
    lines += ["", "| scene | penumbra | agreement (max abs z / critical) | relMSE |", "|---|---|---|---|"]
    for r in rows:
        if r["error"]:
            lines.append(f"| {r['scene']} | {blocker_of(r['error'])} | | |")
        elif "zmax" in r:
            verdict = "agrees" if r["agree"] else "DIFFERS"
            lines.append(f"| {r['scene']} | renders | {verdict} ({r['zmax']:.2f} / {r['zcrit']:.2f}) | {r['relmse']:.2e} |")
        else:
            lines.append(f"| {r['scene']} | renders | {r['agree'] or ''} | |")
    lines += ["", "## What stops the rest", "", "| feature | files |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in blockers.most_common()]
    if missing:
        lines += ["", f"## Assets missing ({len(missing)} files, not rendered)", "",
                  "| scene | missing files (first three) |", "|---|---|"]
        lines += [f"| {n} | {', '.join(f'`{x}`' for x in m[:3])}{' ...' if len(m) > 3 else ''} |" for n, m in missing]
    if refused:
        lines += ["", f"## Not Mitsuba 3 scenes ({len(refused)} files: Mitsuba 3.9.1 does not load them either)", "",
                  "| scene | Mitsuba's error |", "|---|---|"]
        lines += [f"| {n} | {why.replace('|', '/')} |" for n, why in refused]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
