"""Triangle meshes of penumbra's analytic surfaces of revolution (issue 19).

Mitsuba 3.9.1 has no torus, cone, paraboloid or hyperboloid, so penumbra's
analytic shapes are checked against Mitsuba renders of fine meshes of the
same surfaces (scenes/revolved-tessellated.xml). This writes binary PLY
meshes (float x y z, nx ny nz, u v; faces `list uchar int`) whose vertices
lie on the exact surface (object space, before `to_world`), with the
analytic unit normals (the shapes' documented orientation: outward, away
from the axis; reversed with `flip`) as vertex normals, the shapes' uv at
each vertex, and faces wound counter-clockwise about those normals (so the
geometric and shading normals agree). The parametrizations follow the doc
comments of src/geometry/{torus,cone,paraboloid,hyperboloid}.rs:

- torus: ((R + r cos θ) cos φ, (R + r cos θ) sin φ, r sin θ),
  n = (cos θ cos φ, cos θ sin φ, sin θ), uv = (φ, θ)/(2π);
- cone: (r(1 − v) cos φ, r(1 − v) sin φ, v h), u = φ/φ_max;
- paraboloid: z = k ρ², k = z_max/r², u = φ/φ_max,
  v = (z − z_min)/(z_max − z_min), rows uniform in ρ (not in z: the apex);
- hyperboloid: R_z(φ)(p1 + v (p2 − p1)), u = φ/φ_max;

with n = normalize(∂p/∂u × ∂p/∂v) for the quadrics. A seam column at
φ = φ_max duplicates φ = 0 (u = 1 there).

For each mesh the script prints the chord error: the largest distance from
the surface, over each triangle's centroid and edge midpoints (first order
|f|/|∇f| of the implicit equation; the torus's exact distance), relative to
the shape's size (its bounding radius).

    python3 -m reference.tessellate_revolved [OUT_DIR]   (default scenes/meshes)
"""

import sys
from pathlib import Path

import numpy as np


def grid_faces(nu, nv, flip):
    """Two triangles per cell of an (nu + 1) × (nv + 1) vertex grid, index
    i·(nv + 1) + j, wound so that (∂/∂u × ∂/∂v) is the front (reversed with
    `flip`)."""
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = (i * (nv + 1) + j).ravel()
    b = a + (nv + 1)  # u + 1
    c = b + 1  # u + 1, v + 1
    d = a + 1  # v + 1
    tris = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    if flip:
        tris = tris[:, ::-1]
    return tris


def drop_degenerate(p, tris):
    """Removes triangles of zero area (a cone's apex, a paraboloid's)."""
    e1 = p[tris[:, 1]] - p[tris[:, 0]]
    e2 = p[tris[:, 2]] - p[tris[:, 0]]
    area = np.linalg.norm(np.cross(e1, e2), axis=1)
    return tris[area > 1e-12 * area.max()]


def torus(major_radius, minor_radius, nphi, ntheta):
    R, r = major_radius, minor_radius
    phi = np.linspace(0, 2 * np.pi, nphi + 1)
    theta = np.linspace(0, 2 * np.pi, ntheta + 1)
    P, T = np.meshgrid(phi, theta, indexing="ij")
    n = np.stack([np.cos(T) * np.cos(P), np.cos(T) * np.sin(P), np.sin(T)], -1)
    p = np.stack([(R + r * np.cos(T)) * np.cos(P), (R + r * np.cos(T)) * np.sin(P), r * np.sin(T)], -1)
    uv = np.stack([P / (2 * np.pi), T / (2 * np.pi)], -1)

    def distance(q):
        rho = np.hypot(q[:, 0], q[:, 1])
        return np.abs(np.hypot(rho - R, q[:, 2]) - r)

    return p, n, uv, distance, R + r


def swept(profile, dprofile, phimax, nphi, nv, v_rows):
    """A surface p(φ, s) = R_z(φ)·profile(s) with the given rows s (v_rows),
    its normal from ∂p/∂φ × ∂p/∂s."""
    phi = np.linspace(0, phimax, nphi + 1)
    P, S = np.meshgrid(phi, v_rows, indexing="ij")
    l = profile(S)  # (.., 3) in the unrotated frame
    dl = dprofile(S)
    c, s = np.cos(P), np.sin(P)

    def rot(a):
        return np.stack([c * a[..., 0] - s * a[..., 1], s * a[..., 0] + c * a[..., 1], a[..., 2]], -1)

    p, dp_ds = rot(l), rot(dl)
    dp_dphi = np.stack([-p[..., 1], p[..., 0], np.zeros_like(P)], -1)
    n = np.cross(dp_dphi, dp_ds)
    return P, S, p, n


def normalize(n, fallback):
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    return np.where(length > 1e-12, n / np.maximum(length, 1e-300), fallback)


def cone(radius, height, phimax_deg, nphi, nv):
    r, h, phimax = radius, height, np.radians(phimax_deg)
    v = np.linspace(0, 1, nv + 1)
    P, V, p, n = swept(
        lambda v: np.stack([r * (1 - v), np.zeros_like(v), h * v], -1),
        lambda v: np.stack([-r * np.ones_like(v), np.zeros_like(v), h * np.ones_like(v)], -1),
        phimax,
        nphi,
        nv,
        v,
    )
    # At the apex ∂p/∂φ = 0: the normal of its generator (constant along it).
    side = np.stack([h * np.cos(P), h * np.sin(P), r * np.ones_like(P)], -1) * np.sign(h)
    n = normalize(n, normalize(side, side))
    uv = np.stack([P / phimax, V], -1)

    def distance(q):
        f = q[:, 0] ** 2 + q[:, 1] ** 2 - (r / h) ** 2 * (q[:, 2] - h) ** 2
        g = np.stack([2 * q[:, 0], 2 * q[:, 1], -2 * (r / h) ** 2 * (q[:, 2] - h)], -1)
        return np.abs(f) / np.maximum(np.linalg.norm(g, axis=1), 1e-300)

    return p, n, uv, distance, np.hypot(r, h)


def paraboloid(radius, zmin, zmax, phimax_deg, nphi, nv):
    r, phimax = radius, np.radians(phimax_deg)
    k = zmax / r**2
    rho = np.linspace(np.sqrt(zmin / k), r, nv + 1)
    P, RHO, p, n = swept(
        lambda s: np.stack([s, np.zeros_like(s), k * s**2], -1),
        lambda s: np.stack([np.ones_like(s), np.zeros_like(s), 2 * k * s], -1),
        phimax,
        nphi,
        nv,
        rho,
    )
    exact = np.stack([2 * k * p[..., 0], 2 * k * p[..., 1], -np.ones_like(P)], -1)
    n = normalize(exact, exact)  # (2kx, 2ky, −1): also at the apex
    uv = np.stack([P / phimax, (k * RHO**2 - zmin) / (zmax - zmin)], -1)

    def distance(q):
        f = k * (q[:, 0] ** 2 + q[:, 1] ** 2) - q[:, 2]
        g = np.stack([2 * k * q[:, 0], 2 * k * q[:, 1], -np.ones(len(q))], -1)
        return np.abs(f) / np.linalg.norm(g, axis=1)

    return p, n, uv, distance, np.hypot(r, zmax)


def hyperboloid(p1, p2, phimax_deg, nphi, nv):
    p1, p2, phimax = np.asarray(p1, float), np.asarray(p2, float), np.radians(phimax_deg)
    delta = p2 - p1
    v = np.linspace(0, 1, nv + 1)
    P, V, p, n = swept(
        lambda v: p1 + v[..., None] * delta,
        lambda v: np.broadcast_to(delta, v.shape + (3,)),
        phimax,
        nphi,
        nv,
        v,
    )
    n = normalize(n, n)
    uv = np.stack([P / phimax, V], -1)
    alpha = delta[0] ** 2 + delta[1] ** 2
    beta = 2 * (p1[0] * delta[0] + p1[1] * delta[1])
    gamma = p1[0] ** 2 + p1[1] ** 2

    def distance(q):
        vv = (q[:, 2] - p1[2]) / delta[2]
        f = q[:, 0] ** 2 + q[:, 1] ** 2 - (alpha * vv**2 + beta * vv + gamma)
        g = np.stack([2 * q[:, 0], 2 * q[:, 1], -(2 * alpha * vv + beta) / delta[2]], -1)
        return np.abs(f) / np.linalg.norm(g, axis=1)

    size = max(np.linalg.norm(p1), np.linalg.norm(p2))
    return p, n, uv, distance, size


def chord_error(p, tris, distance):
    """Largest distance from the surface over the triangles' centroids and
    edge midpoints."""
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    points = np.concatenate([(a + b + c) / 3, (a + b) / 2, (b + c) / 2, (c + a) / 2])
    return distance(points).max()


def write_ply(path, p, n, uv, tris, comment):
    vertex = np.zeros(
        len(p),
        dtype=[(k, "<f4") for k in ("x", "y", "z", "nx", "ny", "nz", "u", "v")],
    )
    for k, col in zip(("x", "y", "z"), p.T):
        vertex[k] = col
    for k, col in zip(("nx", "ny", "nz"), n.T):
        vertex[k] = col
    vertex["u"], vertex["v"] = uv[:, 0], uv[:, 1]
    face = np.zeros(len(tris), dtype=[("count", "u1"), ("i", "<i4", (3,))])
    face["count"] = 3
    face["i"] = tris
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"comment {comment}\n"
        f"element vertex {len(p)}\n"
        + "".join(f"property float {k}\n" for k in ("x", "y", "z", "nx", "ny", "nz", "u", "v"))
        + f"element face {len(tris)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(vertex.tobytes())
        f.write(face.tobytes())


# The meshes of scenes/revolved-tessellated.xml: (file, shape, parameters,
# segments (around, along), flip). Parameters as in scenes/revolved-analytic.xml.
MESHES = [
    ("revolved-torus.ply", torus, dict(major_radius=1.0, minor_radius=0.4), (192, 96), False),
    ("revolved-ring.ply", torus, dict(major_radius=1.0, minor_radius=0.03), (192, 48), False),
    ("revolved-cone.ply", cone, dict(radius=0.6, height=1.4, phimax_deg=360.0), (192, 24), False),
    (
        "revolved-paraboloid.ply",
        paraboloid,
        dict(radius=0.7, zmin=0.0, zmax=1.2, phimax_deg=270.0),
        (144, 48),
        True,
    ),
    (
        "revolved-hyperboloid.ply",
        hyperboloid,
        dict(p1=(0.6, -0.4, 0.0), p2=(-0.2, 0.6, 1.2), phimax_deg=360.0),
        (192, 48),
        False,
    ),
]


def main(out_dir="scenes/meshes"):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    total = 0
    for name, shape, params, (nu, nv), flip in MESHES:
        p, n, uv, distance, size = shape(**params, **{"nphi": nu, ("ntheta" if shape is torus else "nv"): nv})
        p, n, uv = p.reshape(-1, 3), n.reshape(-1, 3), uv.reshape(-1, 2)
        if flip:
            n = -n
        tris = drop_degenerate(p, grid_faces(nu, nv, flip))
        # The winding agrees with the normals: (e1 × e2)·n > 0 at every face.
        e = np.cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]])
        facing = np.einsum("ij,ij->i", e, n[tris].sum(1))
        assert (facing > 0).all(), f"{name}: {np.sum(facing <= 0)} faces wound against their normals"
        err = chord_error(p, tris, distance)
        args = ", ".join(f"{k}={v}" for k, v in params.items())
        comment = f"penumbra reference/tessellate_revolved.py: {shape.__name__}({args}), {nu}x{nv} segments, flip {flip}"
        path = out / name
        write_ply(path, p, n, uv, tris, comment)
        total += path.stat().st_size
        print(
            f"{path}: {len(p)} vertices, {len(tris)} triangles, {path.stat().st_size / 1e6:.2f} MB; "
            f"chord error {err:.2e} = {err / size:.1e} of the size {size:.3g}"
        )
    print(f"total {total / 1e6:.2f} MB")


if __name__ == "__main__":
    main(*sys.argv[1:])
