#!/usr/bin/env python3
"""Measures Mitsuba 3.9.1's texture, envmap and uv conventions point by point
and writes them as a table that penumbra's tests replay (tests/textures.rs):

    python3 -m compare.probe_textures          # writes tests/data/mitsuba-probes.txt
                                               # and tests/data/envmap-7x5.exr

Every value is Mitsuba's own answer (scalar_rgb): `Texture.eval` at given
uvs, `Emitter.eval` of the envmap along given directions, and the `si.uv` of
rays hitting analytic shapes. The objects are written as one-line XML in the
file, so the Rust test builds exactly the same objects through penumbra's
loader. File names in the XML are relative to tests/data (the shared
textures are ../../../shared/textures/..., i.e. /work/shared beside the
checkout).

Format, one record per line (numbers separated by spaces):
    object <xml>                 a new object; the lines below refer to it
    eval u v r g b               texture value at (u, v)
    env dx dy dz r g b           envmap radiance arriving from direction d
    hit ox oy oz dx dy dz u v    uv where the ray o + t d first hits the shape
"""
import argparse
import math
import os
import sys

import numpy as np

import mitsuba as mi

from compare import common

DATA = os.path.join(common.REPO, "tests", "data")
SHARED_REL = "../../../shared/textures"  # relative to tests/data

mi.set_variant("scalar_rgb")


def fnum(x):
    return repr(float(x))


def load_string(xml):
    """mi.load_string with tests/data first on the file resolver (restored
    afterwards: the resolver also finds Mitsuba's plugins)."""
    fr = mi.file_resolver()
    saved = [str(fr[i]) for i in range(len(fr))]
    fr.prepend(DATA)
    try:
        return mi.load_string(xml)
    finally:
        fr.clear()
        for p in saved:
            fr.append(p)


def texture_records(xml, uvs):
    tex = load_string(xml.replace("<texture ", '<texture version="3.0.0" ', 1))
    out = [f"object {xml}"]
    for u, v in uvs:
        si = mi.SurfaceInteraction3f()
        si.uv = mi.Point2f(float(u), float(v))
        c = np.array(tex.eval(si), dtype=np.float64).ravel()
        if c.size == 1:
            c = np.repeat(c, 3)
        out.append("eval " + " ".join(fnum(x) for x in (u, v, *c[:3])))
    return out


def envmap_records(xml, dirs):
    em = load_string(xml.replace("<emitter ", '<emitter version="3.0.0" ', 1))
    out = [f"object {xml}"]
    for d in dirs:
        si = mi.SurfaceInteraction3f()
        si.wi = -mi.Vector3f(*[float(x) for x in d])
        c = np.array(em.eval(si), dtype=np.float64).ravel()
        out.append("env " + " ".join(fnum(x) for x in (*d, *c[:3])))
    return out


def shape_records(xml, rays):
    scene = load_string(f'<scene version="3.0.0">{xml}</scene>')
    out = [f"object {xml}"]
    for o, d in rays:
        si = scene.ray_intersect(mi.Ray3f(mi.Point3f(*map(float, o)), mi.Vector3f(*map(float, d))))
        if not si.is_valid():
            continue
        uv = np.array(si.uv, dtype=np.float64)
        out.append("hit " + " ".join(fnum(x) for x in (*o, *d, *uv)))
    return out


def unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def main():
    os.makedirs(DATA, exist_ok=True)
    rng = np.random.default_rng(20261214)
    lines = ["# Mitsuba " + mi.__version__ + " (scalar_rgb) answers, written by compare/probe_textures.py; see its docstring."]

    # A small odd-sized HDR environment map with one bright pixel, written by Mitsuba itself.
    env = rng.uniform(0.05, 2.0, size=(5, 7, 3)).astype(np.float32)
    env[2, 4] = (40.0, 25.0, 10.0)
    mi.Bitmap(env).write(os.path.join(DATA, "envmap-7x5.exr"))

    uvs = [tuple(x) for x in rng.uniform(-1.5, 2.5, size=(40, 2))]
    uvs += [(0.0, 0.0), (0.0625, 0.0625), (1.0, 1.0), (0.5, 0.0), (0.999, 0.001)]
    noise = f"{SHARED_REL}/noise_8x8.png"
    carrot = f"{SHARED_REL}/carrot.png"
    for ft in ("nearest", "bilinear"):
        for wm in ("repeat", "mirror", "clamp"):
            lines += texture_records(
                f'<texture type="bitmap"><string name="filename" value="{noise}"/>'
                f'<string name="filter_type" value="{ft}"/><string name="wrap_mode" value="{wm}"/></texture>', uvs)
    lines += texture_records(
        f'<texture type="bitmap"><string name="filename" value="{noise}"/><boolean name="raw" value="true"/>'
        f'<string name="filter_type" value="nearest"/></texture>', uvs[:20])
    lines += texture_records(f'<texture type="bitmap"><string name="filename" value="{carrot}"/></texture>', uvs)
    lines += texture_records(
        f'<texture type="bitmap"><string name="filename" value="{carrot}"/><string name="wrap_mode" value="clamp"/>'
        '<transform name="to_uv"><scale x="2" y="1.5"/><rotate z="1" angle="30"/><translate x="0.1" y="-0.2"/>'
        '</transform></texture>', uvs)
    lines += texture_records(
        '<texture type="checkerboard"><rgb name="color0" value="0.9, 0.5, 0.1"/>'
        '<rgb name="color1" value="0.05, 0.2, 0.7"/><transform name="to_uv"><scale x="3" y="2"/>'
        '<rotate z="1" angle="20"/></transform></texture>', uvs)

    dirs = [tuple(unit(x)) for x in rng.normal(size=(120, 3))]
    dirs += [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    # Directions through the vertex columns and rows of the 7x5 map.
    for i in range(7):
        for j in (1, 2, 3):
            phi = 2 * math.pi * (i + 0.5) / 7
            theta = math.pi * j / 4
            dirs.append((math.sin(phi) * math.sin(theta), math.cos(theta), -math.cos(phi) * math.sin(theta)))
    lines += envmap_records('<emitter type="envmap"><string name="filename" value="envmap-7x5.exr"/></emitter>', dirs)
    lines += envmap_records(
        '<emitter type="envmap"><string name="filename" value="envmap-7x5.exr"/><float name="scale" value="2.5"/>'
        '<transform name="to_world"><rotate x="1" angle="35"/><rotate y="1" angle="-70"/></transform>'
        '</emitter>', dirs)
    lines += envmap_records(
        f'<emitter type="envmap"><string name="filename" value="{SHARED_REL}/museum.exr"/></emitter>', dirs)

    def rays_at(center, radius, n):
        out = []
        for _ in range(n):
            target = np.asarray(center) + unit(rng.normal(size=3)) * radius * 0.999
            origin = target + unit(rng.normal(size=3)) * radius * 3.0
            out.append((tuple(origin), tuple(unit(target - origin))))
        return out

    lines += shape_records(
        '<shape type="sphere"><point name="center" x="0.5" y="-1" z="2"/><float name="radius" value="1.5"/></shape>',
        rays_at((0.5, -1, 2), 1.5, 30))
    lines += shape_records(
        '<shape type="sphere"><transform name="to_world"><scale value="0.7"/><rotate x="1" angle="50"/>'
        '<rotate z="1" angle="30"/><translate x="1" y="2" z="-1"/></transform></shape>', rays_at((1, 2, -1), 0.7, 30))
    disk_rays = []
    for _ in range(30):
        r, a = math.sqrt(rng.uniform()) * 0.99, rng.uniform(0, 2 * math.pi)
        local = np.array([r * math.cos(a), r * math.sin(a), 0.0])
        # to_world below: scale 2, rotate about z by 40 degrees, translate (0, 1, 0)
        c, s = math.cos(math.radians(40)), math.sin(math.radians(40))
        p = np.array([2 * (c * local[0] - s * local[1]), 2 * (s * local[0] + c * local[1]) + 1.0, 0.0])
        o = p + np.array([0.3, -0.2, 4.0])
        disk_rays.append((tuple(o), tuple(unit(p - o))))
    lines += shape_records(
        '<shape type="disk"><transform name="to_world"><scale value="2"/><rotate z="1" angle="40"/>'
        '<translate y="1"/></transform></shape>', disk_rays)

    quad = "../../scenes/meshes/textured-quad.obj"
    quad_rays = []
    for _ in range(20):
        p = np.array([rng.uniform(-0.99, 0.99), rng.uniform(-0.99, 0.99), 0.0])
        o = p + np.array([0.2, 0.1, 3.0])
        quad_rays.append((tuple(o), tuple(unit(p - o))))
    for flip in ("true", "false"):
        lines += shape_records(
            f'<shape type="obj"><string name="filename" value="{quad}"/>'
            f'<boolean name="flip_tex_coords" value="{flip}"/></shape>', quad_rays)
    lines += shape_records('<shape type="rectangle"/>', quad_rays)
    cube_rays = []
    for _ in range(40):
        target = rng.uniform(-0.8, 0.8, size=3)
        origin = unit(rng.normal(size=3)) * 4.0
        cube_rays.append((tuple(origin), tuple(unit(target - origin))))
    lines += shape_records(
        '<shape type="cube"><transform name="to_world"><rotate y="1" angle="25"/><translate z="0.5"/></transform>'
        '</shape>', cube_rays)

    # A mesh without texture coordinates: uv = barycentrics (b1, b2).
    teapot_rays = [((float(x), 6.0, float(z)), (0.0, -1.0, 0.0)) for x, z in rng.uniform(-1.2, 1.2, size=(30, 2))]
    lines += shape_records(
        '<shape type="ply"><string name="filename" value="../../../shared/meshes/teapot.ply"/></shape>', teapot_rays)

    path = os.path.join(DATA, "mitsuba-probes.txt")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"wrote {path} ({len(lines)} lines) and {os.path.join(DATA, 'envmap-7x5.exr')}")


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    sys.exit(main())
