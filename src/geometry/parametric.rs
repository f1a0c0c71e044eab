//! The `parametric` shape: the surface x(u, v) = (x(u, v), y(u, v), z(u, v))
//! over a parameter rectangle, three expressions in u and v; intersected
//! through an adaptive tessellation, each hit polished by Newton's method
//! onto the surface itself.
//!
//! | Parameter      | Type      | Default  | Meaning                                                  |
//! |----------------|-----------|----------|----------------------------------------------------------|
//! | `x`, `y`, `z`  | string    | required | the coordinates as expressions in u, v ([`crate::math::expression`]) |
//! | `u_min`, `u_max` | float   | 0, 1     | the range of u (u_min < u_max)                           |
//! | `v_min`, `v_max` | float   | 0, 1     | the range of v (v_min < v_max)                           |
//! | `tolerance`    | float     | 1e-4     | the guaranteed bound of the tessellation's distance to the surface, a fraction of the object-space bounding box diagonal |
//! | `flip_normals` | boolean   | false    | normals point along −∂x/∂u × ∂x/∂v                       |
//! | `to_world`     | transform | identity | object → world (any invertible affine map)               |
//!
//! **Tessellation**, to a guaranteed tolerance. A tensor grid of parameter
//! breaks u₀ < … < u_m, v₀ < … < v_n (no T-junctions, so no cracks), each
//! cell split by its diagonal into two triangles. On a triangle T with
//! vertices aᵢ in a cell of widths h_u × h_v, the linear interpolant L of
//! x satisfies, at p = Σλᵢaᵢ, x(p) − L(p) = −½ Σλᵢ D²x(ξᵢ)[aᵢ − p]²
//! (Taylor about p; the gradient terms cancel as Σλᵢ(aᵢ − p) = 0), and
//! Σλᵢ(aᵢ − p)_u² ≤ h_u²/4 (a variance on an interval of width h_u), so
//! |x − L| ≤ ⅛ (M_uu h_u² + 2 M_uv h_u h_v + M_vv h_v²) with M the
//! maxima of |x_uu|, |x_uv|, |x_vv| over the cell. M comes from interval
//! enclosures of the second partials over the cell (nested dual numbers
//! over [`Interval`]s), so the bound is proved, not sampled: cells are
//! halved (in the direction(s) holding at least a quarter of the bound,
//! the whole grid line) until every cell's bound is ≤ ε, ε = `tolerance`
//! × the diagonal of the object-space box of a 33 × 33 sample of x. (Where
//! `abs`, `min` or `max` switch branch inside a cell the enclosure covers
//! each branch's second derivative but not the kink.) A surface whose
//! bound needs more than 4096 breaks per direction or 40 halvings of a
//! cell (second derivatives
//! unbounded, e.g. √u at u = 0) is an error naming where. The vertices
//! are x rounded to f32, which adds |x|·2⁻²⁴ per axis to ε.
//! Grid points that coincide (a closed seam, a pole where ∂x/∂v = 0) to
//! 10⁻⁹ of the diagonal are welded to one position, so a closed surface
//! gives a watertight mesh.
//!
//! **Intersection.** The world-space triangles are in a BVH of their own.
//! For each triangle a ray crosses at t_Δ, with (u, v) interpolated from
//! its vertices' parameters, Newton's method solves
//! F(u, v, t) = x(u, v) − (o + t d) = 0 in the object frame, the 3 × 3
//! system [x_u x_v −d] (Δu, Δv, Δt)ᵀ = −F (Cramer's rule, x_u, x_v by dual
//! numbers), for at most 8 steps. A converged root whose (u, v) stays
//! within a cell of the triangle's is the hit, at its own t; one that does
//! not converge falls back to the triangle's point (so a ray that enters the
//! closed mesh is never lost). The closest accepted t wins. The hit's error
//! bound includes twice its distance to the triangle's plane: rays spawned
//! there start beyond the tessellation too (from the thin band between
//! the surface and its chords a grazing ray would slip past every
//! triangle). As the tessellation lies within ε of the surface, a ray
//! that meets the surface but not its tessellation passes within ε of
//! both: for a closed surface, every ray that comes deeper than ε inside
//! it crosses the closed tessellation and hits (only a band of width ≤ ε
//! at the silhouettes can be missed, and is).
//!
//! **Normal** (the lecture's formula): n = ∂x/∂u × ∂x/∂v, normalized, with
//! the world tangents L∂x/∂u, L∂x/∂v (L the linear part of `to_world`);
//! −n with `flip_normals`. (The lecture's sphere x = (cos u cos v,
//! cos u sin v, sin u) has ∂x/∂u × ∂x/∂v = −cos u · x: inward.)
//!
//! **uv** are the parameters normalized to [0, 1]²:
//! ((u − u_min)/(u_max − u_min), (v − v_min)/(v_max − v_min)); dp/du and
//! dp/dv are L∂x/∂u·(u_max − u_min) and L∂x/∂v·(v_max − v_min).
//!
//! **Light sampling** (a `parametric` emitter), on the exact surface: a
//! cell chosen with probability P_c ∝ its area (2 × 2 Gauss–Legendre of
//! |L x_u × L x_v| over it), (u, v) uniform in it, the point L x(u, v):
//! density p(u, v) = P_c/(Δu_c Δv_c) in the parameters and
//! p(u, v)/|L x_u × L x_v| per unit area, which any hit evaluates from its
//! (u, v) (the hit's barycentric slot). Exact where x is injective (a
//! point reached from two (u, v), a self-intersection, would need the sum
//! of both; a closed seam or a pole is a set of measure zero). The
//! density per area is near-uniform (within a cell it varies as
//! |x_u × x_v|). The area, for light power and the OpenGL far field, is the
//! cells' Gauss sum: exact to f32 for the sphere (the chords' area is
//! ~1e-4 short).

use glam::{DMat3, DMat4, DVec2, DVec3, Vec2, Vec3, Vec3A};
use obvhs::{aabb::Aabb, bvh2::Bvh2, ray::Ray as BvhRay, BvhBuildParams};

use crate::diagnostic::Result;
use crate::math::dual::Dual;
use crate::math::expression::Expression;
use crate::math::interval::Interval;
use crate::math::{gamma, Ray};
use crate::properties::Props;
use crate::sampling::Distribution1D;

use super::{area_to_solid_angle, EmitterPoint, PositionSample, TriangleRay};

/// The most breaks per parameter direction.
const MAX_BREAKS: usize = 4096;
/// The most halvings of a parameter interval.
const MAX_ROUNDS: usize = 40;
/// Newton steps per polished hit.
const NEWTON_STEPS: usize = 8;

/// A tessellated parametric surface.
pub struct ParametricSurface {
    coordinates: [Expression; 3],
    /// (u_min, v_min) and the extents (u_max − u_min, v_max − v_min).
    origin: DVec2,
    extent: DVec2,
    to_world: DMat4,
    /// The linear part of `to_world`.
    linear: DMat3,
    flip_normals: bool,
    /// The grid's breaks.
    us: Vec<f64>,
    vs: Vec<f64>,
    /// World vertices, row-major over (u index, v index).
    vertices: Vec<Vec3>,
    /// Triangles in BVH order: (cell u index, cell v index, upper half).
    triangles: Vec<(u32, u32, bool)>,
    bvh: Bvh2,
    /// The grid's cells (row-major over (u index, v index)) by area.
    cells: Distribution1D,
    /// Σ of the cells' quadrature areas.
    area: f32,
    /// World tolerance pad of the bounds.
    pad: f32,
}

impl ParametricSurface {
    /// The `parametric` shape from its parameters, placed by `to_world`.
    pub fn from_props(props: &Props, to_world: DMat4, flip_normals: bool) -> Result<Self> {
        let mut coordinates = Vec::new();
        for name in ["x", "y", "z"] {
            let Some(text) = props.string_opt(name)? else {
                return Err(props.error(format!("needs <string name=\"{name}\"> as an expression in u, v")));
            };
            coordinates.push(Expression::parse(&text, &["u", "v"]).map_err(|e| {
                props.parameter_error(name, format!("at column {}: {} in \"{text}\"", e.column, e.message))
            })?);
        }
        let (u0, u1) = (props.float("u_min", 0.0)?, props.float("u_max", 1.0)?);
        let (v0, v1) = (props.float("v_min", 0.0)?, props.float("v_max", 1.0)?);
        if !(u0 < u1 && v0 < v1) {
            return Err(props.error(format!("the parameter range u in [{u0}, {u1}], v in [{v0}, {v1}] is empty")));
        }
        let tolerance = props.float("tolerance", 1e-4)?;
        if !(tolerance > 0.0) {
            return Err(props.parameter_error("tolerance", format!("must be positive, got {tolerance}")));
        }
        if to_world.determinant() == 0.0 || !to_world.is_finite() {
            return Err(props.error("'to_world' must be invertible"));
        }
        let coordinates: [Expression; 3] = [coordinates.remove(0), coordinates.remove(0), coordinates.remove(0)];
        Self::new(coordinates, (DVec2::new(u0, v0), DVec2::new(u1, v1)), tolerance, to_world, flip_normals)
            .map_err(|m| props.error(m))
    }

    /// Tessellates x(u, v) over [lo, hi] to `tolerance` × the bounding box
    /// diagonal.
    fn new(
        coordinates: [Expression; 3],
        (lo, hi): (DVec2, DVec2),
        tolerance: f64,
        to_world: DMat4,
        flip_normals: bool,
    ) -> std::result::Result<Self, String> {
        let point = |u: f64, v: f64| DVec3::from_array([0, 1, 2].map(|i| coordinates[i].eval(&[u, v])));
        // The diagonal of a 33 × 33 sample's box sets the absolute tolerance.
        let (mut bmin, mut bmax) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for i in 0..=32 {
            for j in 0..=32 {
                let p = point(lo.x + (hi.x - lo.x) * i as f64 / 32.0, lo.y + (hi.y - lo.y) * j as f64 / 32.0);
                if !p.is_finite() {
                    return Err(format!("the surface is not finite at some (u, v) (e.g. {p})"));
                }
                bmin = bmin.min(p);
                bmax = bmax.max(p);
            }
        }
        let diagonal = (bmax - bmin).length();
        if !(diagonal > 0.0) {
            return Err("the surface is a single point".into());
        }
        let eps = tolerance * diagonal;
        let mut us: Vec<f64> = (0..=8).map(|i| lo.x + (hi.x - lo.x) * i as f64 / 8.0).collect();
        let mut vs: Vec<f64> = (0..=8).map(|j| lo.y + (hi.y - lo.y) * j as f64 / 8.0).collect();
        // Per cell: proved within ε, and the second-derivative bounds of the
        // cell it was split from (valid for its parts: their enclosures are
        // subsets), tried before evaluating its own.
        let mut proved = vec![false; (us.len() - 1) * (vs.len() - 1)];
        let mut inherited = vec![[f64::INFINITY; 3]; proved.len()];
        for round in 0.. {
            let (mut split_u, mut split_v) = (vec![false; us.len() - 1], vec![false; vs.len() - 1]);
            let mut worst: Option<(f64, DVec2)> = None;
            let columns = vs.len() - 1;
            for (i, wu) in us.windows(2).enumerate() {
                for (j, wv) in vs.windows(2).enumerate() {
                    let cell = i * columns + j;
                    if proved[cell] {
                        continue;
                    }
                    let (hu, hv) = (wu[1] - wu[0], wv[1] - wv[0]);
                    let terms = |[muu, muv, mvv]: [f64; 3]| (muu * hu * hu, 2.0 * muv * hu * hv, mvv * hv * hv);
                    let (a, b, c) = terms(inherited[cell]);
                    if (a + b + c) / 8.0 <= eps {
                        proved[cell] = true;
                        continue;
                    }
                    inherited[cell] = second_derivative_bounds(
                        &coordinates,
                        Interval::new(wu[0], wu[1]),
                        Interval::new(wv[0], wv[1]),
                    );
                    let (a, b, c) = terms(inherited[cell]);
                    let (total, cell_bound) = (a + b + c, (a + b + c) / 8.0);
                    if cell_bound <= eps {
                        proved[cell] = true;
                        continue;
                    }
                    // Halve the direction(s) holding at least a quarter of the bound.
                    let finite = total.is_finite();
                    split_u[i] |= !finite || a + 0.5 * b >= 0.25 * total;
                    split_v[j] |= !finite || c + 0.5 * b >= 0.25 * total;
                    if worst.is_none_or(|(w, _)| !(cell_bound <= w)) {
                        worst = Some((cell_bound, DVec2::new(0.5 * (wu[0] + wu[1]), 0.5 * (wv[0] + wv[1]))));
                    }
                }
            }
            let Some((bound, at)) = worst else { break };
            // The refined breaks and, for each new interval, the old one holding it.
            let refine = |breaks: &[f64], split: &[bool]| -> (Vec<f64>, Vec<usize>) {
                let (mut out, mut parent) = (vec![breaks[0]], Vec::new());
                for (k, w) in breaks.windows(2).enumerate() {
                    if split[k] {
                        out.push(0.5 * (w[0] + w[1]));
                        parent.push(k);
                    }
                    out.push(w[1]);
                    parent.push(k);
                }
                (out, parent)
            };
            let ((nu, u_parent), (nv, v_parent)) = (refine(&us, &split_u), refine(&vs, &split_v));
            if nu.len() > MAX_BREAKS || nv.len() > MAX_BREAKS || round >= MAX_ROUNDS {
                return Err(format!(
                    "the tolerance {eps:e} cannot be guaranteed with {MAX_BREAKS} parameter breaks per direction \
                     and {MAX_ROUNDS} halvings: \
                     near (u, v) = ({}, {}) the bound of the second derivatives gives {bound:e} (raise 'tolerance', \
                     or give the surface bounded second derivatives)",
                    at.x, at.y
                ));
            }
            let parents = || u_parent.iter().flat_map(|&pi| v_parent.iter().map(move |&pj| pi * columns + pj));
            inherited = parents().map(|k| inherited[k]).collect();
            proved = parents().map(|k| proved[k]).collect();
            us = nu;
            vs = nv;
        }
        // World vertices, welded where grid points coincide.
        let nv = vs.len();
        let mut world: Vec<DVec3> = us
            .iter()
            .flat_map(|&u| vs.iter().map(move |&v| (u, v)))
            .map(|(u, v)| to_world.transform_point3(point(u, v)))
            .collect();
        weld(
            &mut world,
            us.len(),
            nv,
            1e-9 * diagonal * to_world.abs().to_cols_array().iter().fold(1.0f64, |m, x| m.max(*x)),
        );
        let vertices: Vec<Vec3> = world.iter().map(|p| p.as_vec3()).collect();
        let mut triangles = Vec::new();
        let mut boxes = Vec::new();
        for i in 0..us.len() - 1 {
            for j in 0..nv - 1 {
                for upper in [false, true] {
                    let [a, b, c] = corner_indices(i, j, nv, upper).map(|k| vertices[k]);
                    let pad = Vec3A::splat(a.abs().max(b.abs()).max(c.abs()).max_element() * gamma(8));
                    let (a, b, c) = (Vec3A::from(a), Vec3A::from(b), Vec3A::from(c));
                    boxes.push(Aabb::new(a.min(b).min(c) - pad, a.max(b).max(c) + pad));
                    triangles.push((i as u32, j as u32, upper));
                }
            }
        }
        // Each cell's world area by the 2 × 2 Gauss–Legendre rule on
        // |L x_u × L x_v| (exact for bicubic integrands): the sampling
        // weights, and their sum the area.
        let linear = DMat3::from_mat4(to_world);
        let gauss = [0.5 - 0.5 / 3f64.sqrt(), 0.5 + 0.5 / 3f64.sqrt()];
        let jacobian = |u: f64, v: f64| {
            let args = [Dual::<f64, 2>::variable(u, 0), Dual::variable(v, 1)];
            let [x, y, z] = [0, 1, 2].map(|k| coordinates[k].eval(&args));
            (linear * DVec3::new(x.d[0], y.d[0], z.d[0])).cross(linear * DVec3::new(x.d[1], y.d[1], z.d[1])).length()
        };
        let cell_areas: Vec<f64> = us
            .windows(2)
            .flat_map(|wu| vs.windows(2).map(move |wv| (wu, wv)))
            .map(|(wu, wv)| {
                let (hu, hv) = (wu[1] - wu[0], wv[1] - wv[0]);
                let nodes = gauss.iter().flat_map(|&a| gauss.iter().map(move |&b| (a, b)));
                nodes.map(|(a, b)| jacobian(wu[0] + a * hu, wv[0] + b * hv)).sum::<f64>() * 0.25 * hu * hv
            })
            .collect();
        let area: f64 = cell_areas.iter().filter(|a| a.is_finite()).sum();
        let weights: Vec<f32> = cell_areas.iter().map(|&a| a as f32).collect();
        let cells = Distribution1D::new(&weights).ok_or("the surface has no area")?;
        let bvh = obvhs::bvh2::builder::build_bvh2(&boxes, BvhBuildParams::medium_build(), &mut Default::default());
        let triangles = bvh.primitive_indices.iter().map(|&k| triangles[k as usize]).collect();
        let pad = (eps * linear.to_cols_array().iter().fold(0.0f64, |m, x| m.max(x.abs())) * 3.0) as f32;
        Ok(Self {
            coordinates,
            origin: lo,
            extent: hi - lo,
            to_world,
            linear,
            flip_normals,
            us,
            vs,
            vertices,
            triangles,
            bvh,
            cells,
            area: area as f32,
            pad,
        })
    }

    /// x(u, v) and its partial derivatives (object frame).
    #[inline]
    fn point_and_tangents(&self, u: f64, v: f64) -> (DVec3, DVec3, DVec3) {
        let args = [Dual::<f64, 2>::variable(u, 0), Dual::variable(v, 1)];
        let [x, y, z] = [0, 1, 2].map(|i| self.coordinates[i].eval(&args));
        (DVec3::new(x.v, y.v, z.v), DVec3::new(x.d[0], y.d[0], z.d[0]), DVec3::new(x.d[1], y.d[1], z.d[1]))
    }

    /// The vertices' parameters of triangle `k` (BVH order).
    fn triangle_params(&self, k: usize) -> [DVec2; 3] {
        let (i, j, upper) = self.triangles[k];
        let (i, j) = (i as usize, j as usize);
        let at = |a: usize, b: usize| DVec2::new(self.us[a], self.vs[b]);
        if upper {
            [at(i, j), at(i + 1, j + 1), at(i, j + 1)]
        } else {
            [at(i, j), at(i + 1, j), at(i + 1, j + 1)]
        }
    }

    /// The hit of triangle `k` polished onto the surface: (t, u, v).
    fn polish(&self, k: usize, ray: &Ray, tri_ray: &TriangleRay, tmax: f32) -> Option<PolishedHit> {
        let (i, j, upper) = self.triangles[k];
        let [a, b, c] = corner_indices(i as usize, j as usize, self.vs.len(), upper).map(|q| self.vertices[q]);
        let hit = tri_ray.intersect(a, b, c, tmax)?;
        let [pa, pb, pc] = self.triangle_params(k);
        let mut uv = pa * hit.b0 as f64 + pb * hit.b1 as f64 + pc * hit.b2 as f64;
        let fallback = PolishedHit { t: hit.t as f64, uv, gap: 0.0 };
        // Newton on x(u, v) − (o + t d) in the world frame (L x_u, L x_v).
        let (o, d) = (ray.o.as_dvec3(), ray.d.as_dvec3());
        let mut t = hit.t as f64;
        let (du, dv) = (self.us[i as usize + 1] - self.us[i as usize], self.vs[j as usize + 1] - self.vs[j as usize]);
        let scale = o.abs().max_element() + (self.vertices[0].abs().max_element() as f64) + 1.0;
        for _ in 0..NEWTON_STEPS {
            let (x, xu, xv) = self.point_and_tangents(uv.x, uv.y);
            let (p, wu, wv) = (self.to_world.transform_point3(x), self.linear * xu, self.linear * xv);
            let f = p - (o + d * t);
            let m = DMat3::from_cols(wu, wv, -d);
            let det = m.determinant();
            if !(det.abs() > 0.0) || !det.is_finite() {
                break;
            }
            let step = m.inverse() * -f;
            uv += DVec2::new(step.x, step.y);
            t += step.z;
            if f.length() <= 1e-13 * scale && step.length() <= 1e-12 * (1.0 + t.abs()) {
                break;
            }
        }
        let (x, _, _) = self.point_and_tangents(uv.x, uv.y);
        let residual = (self.to_world.transform_point3(x) - (o + d * t)).length();
        let [pa, pb, pc] = self.triangle_params(k);
        let near = |q: DVec2| {
            let lo = pa.min(pb).min(pc) - DVec2::new(du, dv);
            let hi = pa.max(pb).max(pc) + DVec2::new(du, dv);
            q.cmpge(lo).all() && q.cmple(hi).all()
        };
        let inside = uv.cmpge(self.origin).all() && uv.cmple(self.origin + self.extent).all();
        if residual <= 1e-9 * scale && near(uv) && inside && t.is_finite() {
            let normal = (b - a).cross(c - a).normalize_or_zero().as_dvec3();
            let gap = normal.dot(o + d * t - a.as_dvec3()).abs();
            (t > ray.tmin as f64 && t < ray.tmax as f64).then_some(PolishedHit { t, uv, gap })
        } else {
            (fallback.t > ray.tmin as f64).then_some(fallback)
        }
    }

    /// The closest polished hit.
    fn hit(&self, ray: &Ray) -> Option<PolishedHit> {
        let tri_ray = TriangleRay::new(ray.o, ray.d);
        let mut best: Option<PolishedHit> = None;
        let mut hit = obvhs::ray::RayHit::none();
        let bvh_ray = BvhRay::new(Vec3A::from(ray.o), Vec3A::from(ray.d), ray.tmin, ray.tmax);
        self.bvh.ray_traverse(bvh_ray, &mut hit, |r, k| {
            // The traversal's tmax may have shrunk to a polished t closer than
            // a triangle: triangles up to the pad beyond still compete.
            match self.polish(k, ray, &tri_ray, (r.tmax + self.pad).min(ray.tmax)) {
                Some(h) if best.is_none_or(|b| h.t < b.t) => {
                    best = Some(h);
                    h.t as f32
                }
                _ => f32::INFINITY,
            }
        });
        best
    }

    /// Nearest t in (tmin, tmax) where the ray meets the surface.
    pub fn intersect(&self, ray: &Ray) -> Option<f32> {
        self.hit(ray).map(|h| h.t as f32)
    }

    /// The hit again in f64: (p, error bound, oriented normal) and the
    /// normalized uv.
    pub fn surface_point(&self, ray: &Ray) -> ((Vec3, Vec3, Vec3), Vec2) {
        let Some(PolishedHit { t, uv, gap }) = self.hit(ray) else {
            let p = ray.o + ray.d * ray.tmax;
            return ((p, p.abs() * gamma(4), -ray.d.normalize()), Vec2::ZERO);
        };
        let (x, xu, xv) = self.point_and_tangents(uv.x, uv.y);
        let p = self.to_world.transform_point3(x).as_vec3();
        let n = (self.linear * xu).cross(self.linear * xv);
        let n = if n.length_squared() > 0.0 && n.is_finite() { n.normalize().as_vec3() } else { -ray.d.normalize() };
        // Spawned rays must also clear the tessellation, which lies `gap` off
        // the surface here: from the band between them a ray could slip
        // past every triangle.
        let p_error =
            p.abs() * gamma(4) + (ray.o.abs() + (ray.d * t as f32).abs()) * gamma(4) + Vec3::splat(2.0 * gap as f32);
        let uv_normalized = ((uv - self.origin) / self.extent).as_vec2();
        ((p, p_error, if self.flip_normals { -n } else { n }), uv_normalized)
    }

    /// dp/du and dp/dv at normalized parameters `uv` (world space).
    pub fn dp_duv(&self, uv: Vec2) -> (Vec3, Vec3) {
        let q = self.origin + uv.as_dvec2() * self.extent;
        let (_, xu, xv) = self.point_and_tangents(q.x, q.y);
        ((self.linear * xu * self.extent.x).as_vec3(), (self.linear * xv * self.extent.y).as_vec3())
    }

    /// A point of the exact surface for light sampling: a cell chosen by
    /// its area (`u.x`, reused), (u, v) uniform in it, x(u, v) placed by
    /// `to_world`; its density converted to solid angle at `reference`. The
    /// sample's `triangle` is the cell's index, where
    /// [`Self::uv_of_sample`] starts.
    pub fn sample_direction(&self, reference: Vec3, u: Vec2) -> Option<PositionSample> {
        let (cell, _, ux) = self.cells.sample(u.x);
        let (i, j) = (cell / (self.vs.len() - 1), cell % (self.vs.len() - 1));
        let q = DVec2::new(
            self.us[i] + (self.us[i + 1] - self.us[i]) * ux as f64,
            self.vs[j] + (self.vs[j + 1] - self.vs[j]) * u.y as f64,
        );
        let (x, xu, xv) = self.point_and_tangents(q.x, q.y);
        let normal = (self.linear * xu).cross(self.linear * xv);
        let jacobian = normal.length();
        let pdf_area = self.cell_density(i, j) / jacobian;
        let p = self.to_world.transform_point3(x).as_vec3();
        let n = (normal / jacobian).as_vec3();
        let n = if self.flip_normals { -n } else { n };
        let pdf = area_to_solid_angle(pdf_area as f32, &EmitterPoint::between(reference, p, n));
        (pdf > 0.0 && pdf.is_finite()).then_some(PositionSample {
            p,
            p_error: p.abs() * gamma(2),
            n,
            pdf_solid_angle: pdf,
            triangle: cell as u32,
        })
    }

    /// Density per steradian of [`Self::sample_direction`] choosing `point`,
    /// a hit whose `barycentric` holds its normalized (u, v):
    /// p_cell/(Δu Δv |L x_u × L x_v|) per unit area at (u, v).
    pub fn pdf_direction(&self, point: &EmitterPoint) -> f32 {
        let q = self.origin + point.barycentric.as_dvec2() * self.extent;
        let locate = |breaks: &[f64], x: f64| breaks.partition_point(|&b| b <= x).clamp(1, breaks.len() - 1) - 1;
        let (i, j) = (locate(&self.us, q.x), locate(&self.vs, q.y));
        let (_, xu, xv) = self.point_and_tangents(q.x, q.y);
        let jacobian = (self.linear * xu).cross(self.linear * xv).length();
        let pdf_area = self.cell_density(i, j) / jacobian;
        if !pdf_area.is_finite() {
            return 0.0;
        }
        area_to_solid_angle(pdf_area as f32, point)
    }

    /// The density in (u, v) of the sampler on cell (i, j): its probability
    /// over its parameter area.
    fn cell_density(&self, i: usize, j: usize) -> f64 {
        let probability = self.cells.pmf(i * (self.vs.len() - 1) + j) as f64;
        probability / ((self.us[i + 1] - self.us[i]) * (self.vs[j + 1] - self.vs[j]))
    }

    /// The normalized (u, v) of a point that [`Self::sample_direction`]
    /// chose in cell `sample.triangle`: Gauss–Newton on |x(u, v) − p|² from
    /// the cell's centre, kept in the cell (p is x(u, v) rounded to f32).
    pub fn uv_of_sample(&self, sample: &PositionSample) -> Vec2 {
        let cell = sample.triangle as usize;
        let (i, j) = (cell / (self.vs.len() - 1), cell % (self.vs.len() - 1));
        let (lo, hi) = (DVec2::new(self.us[i], self.vs[j]), DVec2::new(self.us[i + 1], self.vs[j + 1]));
        let mut q = (lo + hi) * 0.5;
        for _ in 0..NEWTON_STEPS {
            let (x, xu, xv) = self.point_and_tangents(q.x, q.y);
            let f = self.to_world.transform_point3(x) - sample.p.as_dvec3();
            let (wu, wv) = (self.linear * xu, self.linear * xv);
            let (a, b, c) = (wu.dot(wu), wu.dot(wv), wv.dot(wv));
            let det = a * c - b * b;
            if !(det > 0.0) {
                break;
            }
            let (gu, gv) = (wu.dot(f), wv.dot(f));
            q = (q - DVec2::new(c * gu - b * gv, a * gv - b * gu) / det).clamp(lo, hi);
        }
        ((q - self.origin) / self.extent).as_vec2()
    }

    /// World bounds of the tessellation, padded by three tolerances.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for p in &self.vertices {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        (lo - Vec3::splat(self.pad), hi + Vec3::splat(self.pad))
    }

    /// The surface's area (the cells' Gauss–Legendre sum).
    pub fn area(&self) -> f32 {
        self.area
    }

    /// Triangles in the tessellation.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }
}

impl std::fmt::Debug for ParametricSurface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParametricSurface").field("triangles", &self.triangles.len()).finish_non_exhaustive()
    }
}

/// A triangle's hit polished onto the surface: its t, its (u, v) and the
/// distance from the surface point to the triangle's plane.
#[derive(Clone, Copy, Debug)]
struct PolishedHit {
    t: f64,
    uv: DVec2,
    gap: f64,
}

/// Upper bounds of |x_uu|, |x_uv| and |x_vv| (Euclidean norms, object
/// frame) over the cell U × V: interval enclosures of the second partials by
/// nested dual numbers (the outer derivative of the inner one), ∞ where an
/// enclosure is empty or unbounded.
fn second_derivative_bounds(coordinates: &[Expression; 3], u: Interval, v: Interval) -> [f64; 3] {
    type Second = Dual<Dual<Interval, 2>, 2>;
    let variable = |x: Interval, i: usize| {
        let mut d = [Dual::constant(Interval::point(0.0)); 2];
        d[i] = Dual::constant(Interval::point(1.0));
        Second { v: Dual::variable(x, i), d }
    };
    let args = [variable(u, 0), variable(v, 1)];
    let mut squares = [0.0f64; 3];
    for coordinate in coordinates {
        let r = coordinate.eval(&args);
        for (square, (i, j)) in squares.iter_mut().zip([(0, 0), (0, 1), (1, 1)]) {
            let m = r.d[i].d[j].magnitude();
            *square += m * m;
        }
    }
    squares.map(|q| if q.is_nan() { f64::INFINITY } else { q.sqrt() })
}

/// Vertex indices of the lower (i, j)–(i+1, j)–(i+1, j+1) or upper
/// (i, j)–(i+1, j+1)–(i, j+1) triangle of cell (i, j), `nv` v breaks.
#[inline]
fn corner_indices(i: usize, j: usize, nv: usize, upper: bool) -> [usize; 3] {
    let at = |a: usize, b: usize| a * nv + b;
    if upper {
        [at(i, j), at(i + 1, j + 1), at(i, j + 1)]
    } else {
        [at(i, j), at(i + 1, j), at(i + 1, j + 1)]
    }
}

/// Gives the grid points on the boundary of the parameter rectangle that
/// lie within `eps` of each other one position (the first's), so closed
/// seams and poles get identical f32 vertices.
fn weld(points: &mut [DVec3], nu: usize, nv: usize, eps: f64) {
    let mut boundary: Vec<usize> = (0..nu)
        .flat_map(|i| (0..nv).map(move |j| (i, j)))
        .filter(|&(i, j)| i == 0 || j == 0 || i == nu - 1 || j == nv - 1)
        .map(|(i, j)| i * nv + j)
        .collect();
    boundary.sort_by(|&a, &b| points[a].x.total_cmp(&points[b].x).then(a.cmp(&b)));
    let mut representative: Vec<usize> = boundary.clone();
    for a in 0..boundary.len() {
        if representative[a] != boundary[a] {
            continue;
        }
        let pa = points[boundary[a]];
        for b in a + 1..boundary.len() {
            let pb = points[boundary[b]];
            if pb.x - pa.x > eps {
                break;
            }
            if (pb - pa).abs().max_element() <= eps {
                representative[b] = boundary[a];
            }
        }
    }
    for (k, &r) in boundary.iter().zip(&representative) {
        points[*k] = points[r];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::properties::with_props;
    use crate::sampling::Pcg32;

    fn sphere(extra: &str, to_world: DMat4) -> Result<ParametricSurface> {
        let xml = format!(
            r#"<shape type="parametric">
            <string name="x" value="cos(u)*cos(v)"/><string name="y" value="cos(u)*sin(v)"/><string name="z" value="sin(u)"/>
            <float name="u_min" value="-pi/2"/><float name="u_max" value="{}"/>
            <float name="v_min" value="0"/><float name="v_max" value="{}"/>{extra}</shape>"#,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::TAU
        )
        .replace("-pi/2", &(-std::f64::consts::FRAC_PI_2).to_string());
        with_props(&xml, |p| ParametricSurface::from_props(p, to_world, false))
    }

    /// Rays from inside and outside the parametric unit sphere against the
    /// closed form: roots to 1e-9, normals −p (the parametrization's
    /// orientation), uv the normalized angles; from inside none is lost.
    #[test]
    fn sphere_hits_match_the_closed_form() {
        let start = std::time::Instant::now();
        let s = sphere("", DMat4::IDENTITY).unwrap();
        eprintln!("{} triangles, {} x {} breaks in {:?}", s.triangle_count(), s.us.len(), s.vs.len(), start.elapsed());
        let mut rng = Pcg32::new(3, 3);
        for k in 0..3000 {
            let inside = k % 2 == 0;
            let o = if inside { Vec3::new(0.3, -0.2, 0.1) } else { Vec3::new(2.5, 0.4, -0.3) };
            let target = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 0.9 - 0.45;
            let ray = Ray::new(o, (target - o).normalize());
            let (od, dd) = (ray.o.as_dvec3(), ray.d.as_dvec3());
            let (a, b) = (dd.dot(dd), od.dot(dd));
            let disc = b * b - a * (od.length_squared() - 1.0);
            let exact = (disc >= 0.0)
                .then(|| (-b - disc.sqrt()) / a)
                .filter(|&t| t > 0.0)
                .or_else(|| Some((-b + disc.sqrt()) / a));
            let got = s.hit(&ray).expect("every such ray meets the sphere");
            let e = exact.unwrap();
            assert!((got.t - e).abs() < 1e-9, "ray {k}: {} vs {e}", got.t);
            let ((p, _, n), uv) = s.surface_point(&ray);
            assert!((n + p.normalize()).length() < 1e-5, "n {n} at {p}");
            let (lat, lon) = ((p.z as f64).asin(), (p.y as f64).atan2(p.x as f64).rem_euclid(std::f64::consts::TAU));
            assert!((uv.x as f64 - (lat / std::f64::consts::PI + 0.5)).abs() < 1e-5, "{uv} {p}");
            if p.x.abs() + p.y.abs() > 1e-3 && lon > 1e-3 && lon < std::f64::consts::TAU - 1e-3 {
                assert!((uv.y as f64 - lon / std::f64::consts::TAU).abs() < 1e-5, "{uv} {p}");
            }
        }
        let (lo, hi) = s.bounds();
        assert!(lo.cmple(Vec3::splat(-1.0)).all() && hi.cmpge(Vec3::splat(1.0)).all());
        // The cells' Gauss–Legendre areas: exact to f32 (the tessellation's
        // chords alone would be ~1e-4 short).
        assert!((s.area() as f64 / (4.0 * std::f64::consts::PI) - 1.0).abs() < 1e-6, "area {}", s.area());
    }

    /// The tessellation meets its tolerance: the surface at random (u, v) is
    /// within 2ε of the triangle containing (u, v) in parameter space
    /// (measured along the normal), ε = 1e-4 of the diagonal; and a coarser
    /// tolerance gives fewer triangles.
    #[test]
    fn tessellation_meets_the_tolerance() {
        let fine = sphere("", DMat4::IDENTITY).unwrap();
        let coarse = sphere(r#"<float name="tolerance" value="1e-2"/>"#, DMat4::IDENTITY).unwrap();
        assert!(
            coarse.triangle_count() * 10 < fine.triangle_count(),
            "{} vs {}",
            coarse.triangle_count(),
            fine.triangle_count()
        );
        let eps = 1e-4 * 2.0 * 3f64.sqrt();
        let mut rng = Pcg32::new(8, 1);
        for _ in 0..2000 {
            // A ray from the centre: it meets the tessellation at a chord.
            let d = crate::sampling::warp::sample_uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
            let ray = Ray::new(Vec3::ZERO, d);
            let tri_ray = TriangleRay::new(ray.o, ray.d);
            let mut nearest = f32::INFINITY;
            for k in 0..fine.triangles.len() {
                let (i, j, upper) = fine.triangles[k];
                let [a, b, c] = corner_indices(i as usize, j as usize, fine.vs.len(), upper).map(|q| fine.vertices[q]);
                if let Some(h) = tri_ray.intersect(a, b, c, f32::INFINITY) {
                    nearest = nearest.min(h.t);
                }
            }
            assert!(nearest.is_finite(), "the tessellation is closed");
            assert!((1.0 - nearest as f64) <= 2.0 * eps, "chord gap {}", 1.0 - nearest as f64);
        }
    }

    /// The guarantee on a wavy sheet z = 0.3 sin(5u) cos(4v): at 20000
    /// random (u, v) the tessellation's piecewise-linear interpolant (its
    /// f32 vertices, the triangle holding (u, v) in parameter space) lies
    /// within ε of x(u, v) (plus f32 rounding), for ε = 1e-3 and 1e-4 of
    /// the diagonal; a bound that was not a bound fails here.
    #[test]
    fn tolerance_is_guaranteed_on_a_wavy_sheet() {
        for tolerance in [1e-3, 1e-4] {
            let xml = format!(
                r#"<shape type="parametric"><string name="x" value="u"/><string name="y" value="v"/>
                <string name="z" value="0.3*sin(5*u)*cos(4*v)"/><float name="u_max" value="2"/><float name="v_max" value="2"/>
                <float name="tolerance" value="{tolerance}"/></shape>"#
            );
            let s = with_props(&xml, |p| ParametricSurface::from_props(p, DMat4::IDENTITY, false)).unwrap();
            let (lo, hi) = s.bounds();
            let eps = tolerance * ((hi - lo).length() as f64);
            let mut rng = Pcg32::new(12, 7);
            let mut worst = 0.0f64;
            for _ in 0..20000 {
                let q = DVec2::new(2.0 * rng.next_f32() as f64, 2.0 * rng.next_f32() as f64);
                let i = s.us.partition_point(|&b| b <= q.x).clamp(1, s.us.len() - 1) - 1;
                let j = s.vs.partition_point(|&b| b <= q.y).clamp(1, s.vs.len() - 1) - 1;
                let a = (q.x - s.us[i]) / (s.us[i + 1] - s.us[i]);
                let b = (q.y - s.vs[j]) / (s.vs[j + 1] - s.vs[j]);
                let vertex = |di: usize, dj: usize| s.vertices[(i + di) * s.vs.len() + j + dj].as_dvec3();
                // Lower (i, j)–(i+1, j)–(i+1, j+1) where b ≤ a, else upper.
                let interpolant = if b <= a {
                    vertex(0, 0) * (1.0 - a) + vertex(1, 0) * (a - b) + vertex(1, 1) * b
                } else {
                    vertex(0, 0) * (1.0 - b) + vertex(0, 1) * (b - a) + vertex(1, 1) * a
                };
                let (x, _, _) = s.point_and_tangents(q.x, q.y);
                worst = worst.max((interpolant - x).length());
            }
            eprintln!(
                "tolerance {tolerance}: worst deviation {worst:e} of eps {eps:e}, {} triangles",
                s.triangle_count()
            );
            assert!(worst <= eps + 4.0 * f32::EPSILON as f64, "{worst} > {eps}");
        }
    }

    /// Near the silhouettes of the parametric unit sphere (ε = 1e-2 and
    /// 1e-4 of the diagonal 2√3): every ray whose distance b to the centre
    /// is at most 1 − ε, which crosses the shell [1 − ε, 1 + ε] holding the
    /// closed (welded) tessellation, hits it, at a point within ε of the
    /// sphere; no ray with b > 1 hits (the triangles lie inside the ball).
    #[test]
    fn rays_through_the_surface_are_never_missed_near_silhouettes() {
        for tolerance in [1e-2, 1e-4] {
            let s = sphere(&format!(r#"<float name="tolerance" value="{tolerance}"/>"#), DMat4::IDENTITY).unwrap();
            let eps = tolerance * 2.0 * 3f64.sqrt();
            let mut rng = Pcg32::new(21, 4);
            for k in 0..20000 {
                let d =
                    crate::sampling::warp::sample_uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32())).as_dvec3();
                let (a, c) = crate::math::orthonormal_basis(d.to_array(), 1.0);
                let phi = std::f64::consts::TAU * rng.next_f32() as f64;
                let offset = DVec3::from(a) * phi.cos() + DVec3::from(c) * phi.sin();
                // b in [1 − 3ε, 1 − ε) for even k, in (1, 1 + ε] for odd k.
                let x = rng.next_f32() as f64;
                let b = if k % 2 == 0 { 1.0 - eps * (1.0 + 2.0 * x) } else { 1.0 + eps * x.max(1e-3) };
                let ray = Ray::new((offset * b - d * 3.0).as_vec3(), d.as_vec3());
                match s.hit(&ray) {
                    Some(_) if k % 2 == 1 => panic!("tolerance {tolerance}: a ray at b = {b} > 1 hits"),
                    Some(_) => {
                        let ((p, _, _), _) = s.surface_point(&ray);
                        let r = p.as_dvec3().length();
                        assert!((r - 1.0).abs() <= eps + 1e-6, "tolerance {tolerance}: hit at radius {r}");
                    }
                    None if k % 2 == 0 => panic!("tolerance {tolerance}: a ray at b = {b} < 1 − ε is missed"),
                    None => {}
                }
            }
        }
    }

    #[test]
    fn newton_polish_under_a_transform_and_spawned_rays() {
        let m = DMat4::from_translation(DVec3::new(3.0, -1.0, 2.0)) * DMat4::from_scale(DVec3::new(2.0, 1.0, 0.5));
        let s = sphere("", m).unwrap();
        let inverse = m.inverse();
        let mut rng = Pcg32::new(4, 4);
        for _ in 0..500 {
            let o = m.transform_point3(DVec3::new(0.1, 0.2, -0.1)).as_vec3();
            let d = crate::sampling::warp::sample_uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
            let ray = Ray::new(o, d);
            let t = s.intersect(&ray).expect("from inside");
            let ((p, p_error, n), _) = s.surface_point(&ray);
            assert!((p - (ray.o + ray.d * t)).length() < 1e-5);
            let local = inverse.transform_point3(p.as_dvec3());
            assert!((local.length() - 1.0).abs() < 1e-6, "{local}");
            // n ∝ M⁻ᵀ(−local): the inward normal of the ellipsoid.
            let expected = inverse.transpose().transform_vector3(-local).normalize().as_vec3();
            assert!((n - expected).length() < 1e-4, "{n} vs {expected}");
            let back = Ray::new(crate::math::offset_ray_origin(p, p_error, n, -d), -d);
            assert!(s.intersect(&back).unwrap() > 1e-3, "self-intersection");
        }
    }

    /// Light sampling of an ellipsoid (the parametric sphere under a
    /// rotation, non-uniform scale and offset) from a point inside, where
    /// each direction meets the surface once: the sampled directions'
    /// histogram against `pdf_direction` of the hit a ray finds (its uv),
    /// chi-square at α = 1e-3 (a correct sampler fails with probability
    /// 0.1%) and the density's integral 1 to 1%; the sample's own density
    /// equals `pdf_direction` there, and `uv_of_sample` recovers its (u, v).
    #[test]
    fn light_sampling_chi_square_and_density() {
        let m = DMat4::from_translation(DVec3::new(1.0, -2.0, 0.5))
            * DMat4::from_axis_angle(DVec3::new(1.0, 0.3, -0.4).normalize(), 0.7)
            * DMat4::from_scale(DVec3::new(1.5, 0.8, 1.1));
        let s = sphere(r#"<float name="tolerance" value="1e-3"/>"#, m).unwrap();
        let reference = m.transform_point3(DVec3::new(0.3, -0.2, 0.4)).as_vec3();
        let hit_density = |w: Vec3| {
            let ray = Ray::new(reference, w);
            let Some(_) = s.hit(&ray) else { return 0.0 };
            let ((p, _, n), uv) = s.surface_point(&ray);
            s.pdf_direction(&EmitterPoint { barycentric: uv, ..EmitterPoint::between(reference, p, n) }) as f64
        };
        let result = crate::stats::chi2::chi2_test_directions(
            |u| s.sample_direction(reference, u).map(|ps| (ps.p - reference).normalize()),
            hit_density,
            200_000,
            (40, 80),
            8,
            23,
        );
        assert!(result.p_value > 1e-3, "{result:?}");
        assert!((result.pdf_integral - 1.0).abs() < 0.01, "{result:?}");
        let mut rng = Pcg32::new(6, 2);
        for _ in 0..500 {
            let ps = s.sample_direction(reference, Vec2::new(rng.next_f32(), rng.next_f32())).unwrap();
            let w = (ps.p - reference).normalize();
            let density = hit_density(w);
            assert!((density / ps.pdf_solid_angle as f64 - 1.0).abs() < 1e-3, "{density} vs {}", ps.pdf_solid_angle);
            let uv = s.uv_of_sample(&ps);
            let q = s.origin + uv.as_dvec2() * s.extent;
            let (x, _, _) = s.point_and_tangents(q.x, q.y);
            assert!((m.transform_point3(x) - ps.p.as_dvec3()).length() < 1e-5, "uv {uv} of {}", ps.p);
            // The normal is the surface's, oriented as hits see it.
            let ray = Ray::new(reference, w);
            let ((_, _, n), _) = s.surface_point(&ray);
            assert!((n - ps.n).length() < 1e-4, "{n} vs {}", ps.n);
        }
    }

    #[test]
    fn parameter_errors() {
        let read = |xml: &str| {
            with_props(&format!(r#"<shape type="parametric">{xml}</shape>"#), |p| {
                ParametricSurface::from_props(p, DMat4::IDENTITY, false)
            })
            .unwrap_err()
            .to_string()
        };
        let e = read(r#"<string name="x" value="u"/><string name="y" value="v + w"/><string name="z" value="0"/>"#);
        assert!(e.contains("parameter 'y' at column 5: unknown name 'w'"), "{e}");
        let e = read(r#"<string name="x" value="u"/><string name="y" value="v"/>"#);
        assert!(e.contains("needs <string name=\"z\">"), "{e}");
        let e = read(
            r#"<string name="x" value="u"/><string name="y" value="v"/><string name="z" value="0"/><float name="u_max" value="0"/>"#,
        );
        assert!(e.contains("is empty"), "{e}");
        let e = read(r#"<string name="x" value="0"/><string name="y" value="0"/><string name="z" value="0"/>"#);
        assert!(e.contains("a single point"), "{e}");
    }
}
