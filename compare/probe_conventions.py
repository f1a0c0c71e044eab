#!/usr/bin/env python3
"""Measures Mitsuba 3 conventions that penumbra must reproduce, on the
installed Mitsuba (scalar_rgb), and prints them. Nothing here is taken from
documentation: every line is a measurement.

    python3 -m compare.probe_conventions
"""
import argparse
import math
import os

import mitsuba as mi
import numpy as np

from compare.common import SHARED

mi.set_variant("scalar_rgb")


def v3(v):
    return np.array([float(v[0]), float(v[1]), float(v[2])])


def fmt(v):
    return "(" + ", ".join(f"{x:+.4f}" for x in v) + ")"


def section(t):
    print("\n== " + t)


def camera():
    section("perspective camera")
    xml = open(os.path.join(SHARED, "scenes", "cornell-box.xml")).read()
    fr = mi.file_resolver()
    fr.prepend(os.path.join(SHARED, "scenes"))  # left in place: later probes load shared assets too
    sc = mi.load_string(xml)
    s = sc.sensors()[0]
    for name, p in (("film (0,0) = top-left", (0.0, 0.0)), ("film (1,0) = top-right", (1.0, 0.0)),
                    ("film (0.5,0.5) = centre", (0.5, 0.5)), ("film (0,1) = bottom-left", (0.0, 1.0))):
        ray, _ = s.sample_ray(0.0, 0.5, mi.Point2f(*p), mi.Point2f(0.5, 0.5))
        print(f"cornell-box {name}: ray d = {fmt(v3(ray.d))}, o = {fmt(v3(ray.o))}")
    print("  -> image x grows towards world -x?  (lookat origin (0,0,3.9) -> 0, up +y): "
          "top-left looks to -x/+y, i.e. NOT mirrored: +x (green wall) appears on the right")
    # fov_axis default = x on a non-square film (bunny: 320x240, fov 35)
    xml = open(os.path.join(SHARED, "scenes", "bunny.xml")).read()
    sc = mi.load_string(xml.replace("../meshes/bunny.ply", os.path.join(SHARED, "meshes", "bunny.ply")))
    s = sc.sensors()[0]
    ray_l, _ = s.sample_ray(0.0, 0.5, mi.Point2f(0.0, 0.5), mi.Point2f(0.5, 0.5))
    ray_r, _ = s.sample_ray(0.0, 0.5, mi.Point2f(1.0, 0.5), mi.Point2f(0.5, 0.5))
    ray_t, _ = s.sample_ray(0.0, 0.5, mi.Point2f(0.5, 0.0), mi.Point2f(0.5, 0.5))
    ray_b, _ = s.sample_ray(0.0, 0.5, mi.Point2f(0.5, 1.0), mi.Point2f(0.5, 0.5))
    h = math.degrees(math.acos(np.dot(v3(ray_l.d), v3(ray_r.d))))
    vv = math.degrees(math.acos(np.dot(v3(ray_t.d), v3(ray_b.d))))
    print(f"bunny (320x240, fov 35, fov_axis default): horizontal {h:.3f} deg, vertical {vv:.3f} deg "
          f"-> default fov_axis is 'x'")


def rectangle_sphere_cube():
    section("shapes")
    rect = mi.load_dict({"type": "rectangle"})
    ray = mi.Ray3f(mi.Point3f(0.3, -0.2, 2.0), mi.Vector3f(0, 0, -1))
    si = rect.ray_intersect(ray)
    print(f"rectangle: hit p = {fmt(v3(si.p))}, n = {fmt(v3(si.n))}, sh n = {fmt(v3(si.sh_frame.n))}, "
          f"uv = ({float(si.uv[0]):.3f}, {float(si.uv[1]):.3f}), area = {rect.surface_area():.4f}")
    ray = mi.Ray3f(mi.Point3f(0.3, -0.2, -2.0), mi.Vector3f(0, 0, 1))
    si = rect.ray_intersect(ray)
    print(f"rectangle hit from below: n = {fmt(v3(si.n))} (normal is NOT flipped towards the ray)")
    ray = mi.Ray3f(mi.Point3f(1.05, 0.0, 1.0), mi.Vector3f(0, 0, -1))
    print(f"rectangle extent: hit at x=1.05? {bool(rect.ray_intersect(ray).is_valid())} -> [-1,1]^2 in z=0")
    sph = mi.load_dict({"type": "sphere"})
    si = sph.ray_intersect(mi.Ray3f(mi.Point3f(0, 0, 5), mi.Vector3f(0, 0, -1)))
    print(f"sphere (default r=1 at 0): outside hit n = {fmt(v3(si.n))}")
    sphf = mi.load_dict({"type": "sphere", "flip_normals": True})
    si = sphf.ray_intersect(mi.Ray3f(mi.Point3f(0, 0, 0), mi.Vector3f(0, 0, 1)))
    print(f"sphere flip_normals, hit from inside at +z: n = {fmt(v3(si.n))}")
    cube = mi.load_dict({"type": "cube"})
    bb = cube.bbox()
    print(f"cube: bbox {fmt(v3(bb.min))}..{fmt(v3(bb.max))}, {cube.face_count()} triangles, "
          f"{cube.vertex_count()} vertices, has vertex normals: {cube.has_vertex_normals()}")
    csc = mi.load_dict({"type": "scene", "c": {"type": "cube"}})
    si = csc.ray_intersect(mi.Ray3f(mi.Point3f(0.2, 0.3, 5), mi.Vector3f(0, 0, -1)))
    print(f"cube +z face: n = {fmt(v3(si.n))}, sh n = {fmt(v3(si.sh_frame.n))}")


def area_emitter_sides():
    section("area emitters and one-sided diffuse")
    sc = mi.load_dict({"type": "scene", "r": {"type": "rectangle",
                                               "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 1.0}}}})
    r = sc.shapes()[0]
    em = r.emitter()
    for z in (2.0, -2.0):
        ray = mi.Ray3f(mi.Point3f(0.1, 0.1, z), mi.Vector3f(0, 0, -np.sign(z)))
        si = sc.ray_intersect(ray)
        print(f"rectangle area light seen from z={z:+.0f}: L = {float(em.eval(si)[0]):.3f}")
    print("  -> emits only on the side of its normal (+z for the default rectangle)")
    bsdf = mi.load_dict({"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.5}})
    si = mi.SurfaceInteraction3f()
    si.wi = mi.Vector3f(0, 0, -1)
    v = bsdf.eval(mi.BSDFContext(), si, mi.Vector3f(0, 0, -1))
    print(f"diffuse eval with wi, wo below the surface: {float(v[0]):.3f} (one-sided: black from the back)")
    two = mi.load_dict({"type": "twosided", "b": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.5}}})
    v = two.eval(mi.BSDFContext(), si, mi.Vector3f(0, 0, -1))
    print(f"twosided(diffuse) with both below: {float(v[0]):.4f} (= 0.5/pi * cos = {0.5 / math.pi:.4f})")


def point_spot():
    section("point and spot lights")
    pt = mi.load_dict({"type": "point", "position": [0, 0, 0], "intensity": {"type": "rgb", "value": 1.0}})
    it = mi.Interaction3f()
    it.p = mi.Point3f(0, 0, 2)
    ds, w = pt.sample_direction(it, mi.Point2f(0.5, 0.5))
    print(f"point intensity 1 at distance 2: sample weight = {float(w[0]):.4f} (I/r^2 = 0.25), pdf {float(ds.pdf):.1f}")
    spot = mi.load_dict({"type": "spot", "cutoff_angle": 25.0, "beam_width": 18.0,
                         "intensity": {"type": "rgb", "value": 1.0}})
    print("spot (cutoff 25, beam_width 18), points along local +z; falloff at angle from axis:")
    rows = []
    for ang in (0, 10, 17.9, 18.1, 19, 20, 21.5, 23, 24.9, 25.1, 30):
        a = math.radians(ang)
        it.p = mi.Point3f(math.sin(a), 0, math.cos(a))
        ds, w = spot.sample_direction(it, mi.Point2f(0.5, 0.5))
        lin = min(1.0, max(0.0, (25 - ang) / (25 - 18))) if ang < 25 else 0.0
        smooth_t = min(1.0, max(0.0, (math.cos(a) - math.cos(math.radians(25))) /
                                (math.cos(math.radians(18)) - math.cos(math.radians(25)))))
        rows.append((ang, float(w[0]), lin, smooth_t))
    for ang, f, lin, cl in rows:
        print(f"  {ang:5.1f} deg: falloff {f:.4f}   linear-in-angle {lin:.4f}   linear-in-cos {cl:.4f}")
    spot2 = mi.load_dict({"type": "spot", "cutoff_angle": 20.0, "intensity": {"type": "rgb", "value": 1.0}})
    it.p = mi.Point3f(math.sin(math.radians(16)), 0, math.cos(math.radians(16)))
    _, w = spot2.sample_direction(it, mi.Point2f(0.5, 0.5))
    print(f"spot default beam_width = 3/4 cutoff: falloff at 16 deg with cutoff 20 = {float(w[0]):.4f} "
          f"(linear from 15 to 20: {(20 - 16) / 5:.4f})")
    # the lookat in cornell-lights: where does the spot point?
    tr = mi.ScalarTransform4f().look_at(origin=[-0.6, 0.9, 0.9], target=[-0.2, -1, -0.3], up=[0, 0, 1])
    print(f"spot to_world lookat: local +z -> world {fmt(v3(tr @ mi.ScalarVector3f(0, 0, 1)))} "
          f"(towards the target)")


def envmap():
    section("envmap (latitude-longitude)")
    W, H = 8, 5
    img = np.zeros((H, W, 3), dtype=np.float32)
    for y in range(H):
        for x in range(W):
            img[y, x] = (x + 1, y + 1, 0.0)  # R = column+1, G = row+1
    em = mi.load_dict({"type": "envmap", "bitmap": mi.Bitmap(img)})
    def L(d):
        si = mi.SurfaceInteraction3f()
        si.wi = -mi.Vector3f(*d)
        return v3(em.eval(si))
    for name, d in (("+y (up)", (0, 1, 0)), ("-y", (0, -1, 0)), ("-z", (0, 0, -1)), ("+x", (1, 0, 0)),
                    ("+z", (0, 0, 1)), ("-x", (-1, 0, 0))):
        c = L(d)
        print(f"  direction {name:8s}: column+1 = {c[0]:.3f}, row+1 = {c[1]:.3f}")
    print(f"  ({W}x{H} test image, R = column+1, G = row+1; bilinear interpolation)")
    # u of pixel centres: find u where column value equals x+1 exactly
    phis = np.linspace(0, 2 * np.pi, 17)[:-1]
    vals = [L((math.sin(p), 0.0, -math.cos(p)))[0] for p in phis]
    print("  along the equator, u = phi/2pi with d = (sin phi, 0, -cos phi): column value at u = k/16:")
    print("   " + " ".join(f"{v:.2f}" for v in vals))
    thetas = np.linspace(0, np.pi, 9)
    vals = [L((math.sin(t), math.cos(t), 0.0))[1] for t in thetas]
    print("  along a meridian, v = theta/pi at v = k/8: row value:")
    print("   " + " ".join(f"{v:.2f}" for v in vals))


def meshes():
    section("meshes without normals")
    for f in ("bunny.ply", "teapot.ply", "veach-plate1.obj"):
        path = os.path.join(SHARED, "meshes", f)
        m = mi.load_dict({"type": f.split(".")[-1], "filename": path})
        print(f"{f}: {m.vertex_count()} vertices, {m.face_count()} faces, has vertex normals: {m.has_vertex_normals()}")
        if not m.has_vertex_normals():
            continue
        P = np.array(m.vertex_positions_buffer()).reshape(-1, 3).astype(np.float64)
        F = np.array(m.faces_buffer()).reshape(-1, 3)
        N = np.array(m.vertex_normals_buffer()).reshape(-1, 3).astype(np.float64)
        acc_angle = np.zeros_like(P)
        acc_area = np.zeros_like(P)
        acc_plain = np.zeros_like(P)
        for k in range(3):
            a, b, c = F[:, k], F[:, (k + 1) % 3], F[:, (k + 2) % 3]
            e1, e2 = P[b] - P[a], P[c] - P[a]
            cr = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
            ln = np.linalg.norm(cr, axis=1, keepdims=True)
            fn = cr / np.maximum(ln, 1e-300)
            cosang = np.sum(e1 * e2, 1) / np.maximum(np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1), 1e-300)
            ang = np.arccos(np.clip(cosang, -1, 1))
            np.add.at(acc_angle, a, fn * ang[:, None])
            np.add.at(acc_area, a, cr)
            np.add.at(acc_plain, a, fn)
        used = np.zeros(len(P), bool)
        used[F.ravel()] = True
        if (~used).any():
            print(f"  {(~used).sum()} vertices are used by no face (Mitsuba warns 'invalid vertices' "
                  f"and gives them normal {fmt(N[~used][0])}); excluded below")

        def err(acc):
            n = acc / np.maximum(np.linalg.norm(acc, axis=1, keepdims=True), 1e-300)
            return np.degrees(np.arccos(np.clip(np.sum(n * N, 1), -1, 1)))[used].max()
        print(f"  max angle between Mitsuba's normals and: angle-weighted {err(acc_angle):.4f} deg, "
              f"area-weighted {err(acc_area):.3f} deg, unweighted {err(acc_plain):.3f} deg")
        print(f"  faces wound so that cross(p1-p0, p2-p0) points along the vertex normal: "
              f"{np.mean(np.sum(np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]]) * N[F[:, 0]], 1) > 0) * 100:.1f}% of faces")


def path_depth():
    section("path integrator max_depth (white sphere, rho = 0.5, Le = 1)")
    xml = open(os.path.join(SHARED, "scenes", "white-sphere.xml")).read()
    mi.set_variant("scalar_rgb")
    for D in (1, 2, 3):
        sc = mi.load_string(xml, max_depth=str(D), res="8", spp="64")
        img = np.array(mi.render(sc, spp=64))
        exp = (1 - 0.5 ** D) / 0.5
        print(f"  max_depth={D}: mean {img[..., :3].mean():.5f}, expected (1-rho^D)/(1-rho) = {exp:.5f}")


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    print(f"Mitsuba {mi.__version__}, variant {mi.variant()}")
    camera()
    rectangle_sphere_cube()
    area_emitter_sides()
    point_spot()
    envmap()
    meshes()
    path_depth()
