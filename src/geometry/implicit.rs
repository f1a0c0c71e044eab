//! The `implicit` shape: the zero set f(x, y, z) = 0 of an expression
//! inside an object-space box, f < 0 inside; intersected with a guarantee
//! by interval arithmetic (Mitchell 1990, "Robust ray intersection with
//! interval arithmetic").
//!
//! | Parameter      | Type      | Default  | Meaning                                                  |
//! |----------------|-----------|----------|----------------------------------------------------------|
//! | `function`     | string    | required | f(x, y, z) ([`crate::math::expression`]: + − * / ^n, sin cos tan exp log sqrt abs min max, pi) |
//! | `bbox_min`     | point     | required | object-space corner of the box searched                  |
//! | `bbox_max`     | point     | required | the opposite corner (every coordinate larger)            |
//! | `flip_normals` | boolean   | false    | normals point inward (toward f < 0)                      |
//! | `to_world`     | transform | identity | object → world (any invertible affine map)               |
//!
//! **Surface.** S = {x ∈ B : f(x) = 0}, B = [bbox_min, bbox_max]; where S
//! meets the box's faces it is cut open. At load, f must possibly vanish in
//! B: an octree of 8⁴ cells is searched and the shape is an error when the
//! interval value F(cell) excludes 0 in every cell (then f has no zero in B,
//! proved; the test cannot reject a function that has one).
//!
//! **Intersection.** A ray o + t d is moved to the object frame (t is
//! unchanged under an affine map) and clipped to B (slab test, f64), giving
//! T = [t₀, t₁]. On an interval T the enclosures F(T) ⊇ {f(o + t d)} and
//! F'(T) ⊇ {d/dt f(o + t d)} come from one evaluation over
//! [`IntervalDual`]s. Depth first, lower half first (so the first root
//! found is the first one along the ray):
//! - 0 ∉ F(T): no root in T, dropped.
//! - 0 ∉ F'(T): f is strictly monotone on T, so T holds a root iff
//!   f(t₀)·f(t₁) ≤ 0. Interval Newton contracts T to
//!   T ∩ (m − F(m)/F'(T)), m the midpoint (an empty result proves no root;
//!   it converges quadratically), then a safeguarded Newton–bisection on
//!   f64 values refines the root to a few ulps.
//! - otherwise T is bisected, down to a width of 10⁻¹² of the clipped
//!   segment; a leaf that still may hold a root counts one where f changes
//!   sign across it (a tangent touching without a sign change, a set of
//!   measure zero, is missed).
//!
//! No fixed step: a root is missed only by that last rule. Rays spawned from
//! a hit start outside the point's error box, where f has the sign of their
//! side, so the monotone test discards the surface they leave.
//!
//! **Normal** (the lecture's formula): n = ∇f/|∇f| at the hit, ∇f by dual
//! numbers (three partials), moved to the world as M⁻ᵀ∇f (a covector: it
//! keeps pointing toward f > 0, outward, under any invertible M); −n with
//! `flip_normals`. Where ∇f = 0 (a singular point) n = −d.
//!
//! **uv**: spherical angles about the box centre c in the object frame,
//! q = x − c = |q|(sin θ cos φ, sin θ sin φ, cos θ): u = φ/(2π), φ in
//! [0, 2π), v = θ/π (the sphere's convention). **dp/du, dp/dv** are exact
//! for that parametrization where the radial line from c crosses S
//! transversally: with x = r ŝ(φ, θ) and f(r ŝ) = 0,
//! ∂x/∂φ = r (ŝ_φ − ŝ (∇f·ŝ_φ)/(∇f·ŝ)) (and the same with θ), times 2π
//! and π.
//!
//! **Light sampling** (an `implicit` emitter). An implicit surface has no
//! parametrization to warp, so no uniform-area sampler; instead a direction
//! is sampled from the reference point x and the ray cast: ω uniform in the
//! cone of directions x sees the world bounding sphere (centre c, radius ρ)
//! under (all directions when x is inside it), the sample is the surface's
//! first root along x + tω beyond τ = 10⁻³ρ, and its density per steradian
//! is 1/(2π(1 − cos θ_max)), cos θ_max = √(1 − ρ²/|c − x|²) (1/(4π)
//! inside). Exact, and exactly the density of the hit a ray from x finds
//! in direction ω (which is what MIS needs), for every point farther than
//! τ (closer ones have density 0: the sampler skips them so it never
//! returns x's own surface, and rays that hit them count with full weight).
//! Directions that miss the surface give no sample. Why this and not
//! another: uniform area needs the area measure of a surface known only by
//! f; sampling an enclosing parametric shape and projecting needs the
//! projection's Jacobian and every crossing; the cone needs only the ray
//! cast the shape already has. Its cost is one guaranteed root search per
//! light sample, and its variance is that of uniform solid angle (not
//! cosine-weighted).
//!
//! **Area** (only the OpenGL far field and light power use it): a
//! Cauchy–Crofton estimate (4096 random lines, ~1% error):
//! A = 2πR²·E[N], N the crossings of an isotropic random line through the
//! bounding sphere of radius R.

use std::sync::OnceLock;

use glam::{DMat3, DMat4, DVec3, Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::dual::{Dual, IntervalDual};
use crate::math::expression::Expression;
use crate::math::interval::Interval;
use crate::math::quartic::{bracketed_root, Evaluation};
use crate::math::{gamma, Ray};
use crate::properties::Props;

use super::{EmitterPoint, PositionSample};

/// Bisection stops at this fraction of the clipped segment's length.
const MIN_WIDTH: f64 = 1e-12;
/// The deepest bisection (2⁻⁴⁵ < 10⁻¹²·margin) and the size of its stack.
const MAX_DEPTH: usize = 48;
/// Octree depth of the load-time search for a possible zero.
const CHECK_DEPTH: u32 = 4;

/// The zero set of `function` in an object-space box, placed by `to_world`.
#[derive(Debug)]
pub struct ImplicitSurface {
    function: Expression,
    /// Object-space box.
    lo: DVec3,
    hi: DVec3,
    /// Object → world and back.
    to_world: DMat4,
    to_object: DMat4,
    flip_normals: bool,
    /// The Crofton estimate of the area, computed when first asked.
    area: OnceLock<f32>,
    /// The world box's bounding sphere: centre and radius.
    center: DVec3,
    radius: f64,
}

/// A point value of f and its derivative along the ray, in f64.
type PointDual = Dual<f64, 1>;

impl ImplicitSurface {
    /// The `implicit` shape from its parameters, placed by `to_world`.
    pub fn from_props(props: &Props, to_world: DMat4, flip_normals: bool) -> Result<Self> {
        let Some(text) = props.string_opt("function")? else {
            return Err(props.error("needs a <string name=\"function\"> f(x, y, z) whose zeros are the surface"));
        };
        let function = Expression::parse(&text, &["x", "y", "z"]).map_err(|e| {
            props.parameter_error("function", format!("at column {}: {} in \"{text}\"", e.column, e.message))
        })?;
        let corner = |name: &'static str| {
            props.point_opt(name)?.ok_or_else(|| props.error(format!("needs <point name=\"{name}\">")))
        };
        let (lo, hi) = (corner("bbox_min")?, corner("bbox_max")?);
        if !(lo.cmplt(hi).all()) {
            return Err(props.error(format!(
                "the box from 'bbox_min' {lo} to 'bbox_max' {hi} is empty (every coordinate of bbox_max must be larger)"
            )));
        }
        if to_world.determinant() == 0.0 || !to_world.is_finite() {
            return Err(props.error("'to_world' must be invertible"));
        }
        let mut surface = Self {
            function,
            lo,
            hi,
            to_world,
            to_object: to_world.inverse(),
            flip_normals,
            area: OnceLock::new(),
            center: DVec3::ZERO,
            radius: 0.0,
        };
        let (world_lo, world_hi) = surface.world_box();
        (surface.center, surface.radius) = ((world_lo + world_hi) * 0.5, (world_hi - world_lo).length() * 0.5);
        if !surface.may_vanish(lo, hi, CHECK_DEPTH) {
            return Err(props.parameter_error(
                "function",
                format!(
                    "\"{text}\" has no zero in the box from {lo} to {hi} (interval arithmetic excludes 0 everywhere)"
                ),
            ));
        }
        Ok(surface)
    }

    /// F over the box [lo, hi].
    fn enclose(&self, lo: DVec3, hi: DVec3) -> Interval {
        self.function.eval(&[0, 1, 2].map(|i| Interval::new(lo[i], hi[i])))
    }

    /// False when interval arithmetic proves f ≠ 0 in every octree cell of
    /// depth `depth` under [lo, hi].
    fn may_vanish(&self, lo: DVec3, hi: DVec3, depth: u32) -> bool {
        if !self.enclose(lo, hi).contains(0.0) {
            return false;
        }
        if depth == 0 {
            return true;
        }
        let mid = (lo + hi) * 0.5;
        (0..8).any(|k| {
            let pick = |bit: usize, i: usize| if k >> bit & 1 == 0 { (lo[i], mid[i]) } else { (mid[i], hi[i]) };
            let (x, y, z) = (pick(0, 0), pick(1, 1), pick(2, 2));
            self.may_vanish(DVec3::new(x.0, y.0, z.0), DVec3::new(x.1, y.1, z.1), depth - 1)
        })
    }

    /// f and df/dt at o + t d.
    #[inline]
    fn along(&self, o: DVec3, d: DVec3, t: f64) -> PointDual {
        let p = o + d * t;
        self.function.eval(&[0, 1, 2].map(|i| Dual { v: p[i], d: [d[i]] }))
    }

    /// F(T) and F'(T) along o + t d over T.
    #[inline]
    fn enclose_along(&self, o: DVec3, d: DVec3, t: Interval) -> IntervalDual {
        self.function.eval(
            &[0, 1, 2]
                .map(|i| Dual { v: Interval::point(o[i]) + t * Interval::point(d[i]), d: [Interval::point(d[i])] }),
        )
    }

    /// The part [t₀, t₁] of (tmin, tmax) where o + t d lies in the box.
    fn clip(&self, o: DVec3, d: DVec3, tmin: f64, tmax: f64) -> Option<(f64, f64)> {
        let (mut t0, mut t1) = (tmin, tmax);
        for i in 0..3 {
            if d[i] == 0.0 {
                if o[i] < self.lo[i] || o[i] > self.hi[i] {
                    return None;
                }
                continue;
            }
            let (a, b) = ((self.lo[i] - o[i]) / d[i], (self.hi[i] - o[i]) / d[i]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        (t0 <= t1).then_some((t0, t1))
    }

    /// The first root of f(o + t d) in [t₀, t₁] (object frame), by the
    /// search of the module's documentation.
    fn first_root(&self, o: DVec3, d: DVec3, t0: f64, t1: f64) -> Option<f64> {
        let min_width = MIN_WIDTH * (t1 - t0).max(1e-300);
        let mut stack = [Interval::EMPTY; MAX_DEPTH + 1];
        stack[0] = Interval::new(t0, t1);
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let mut t = stack[top];
            let enclosure = self.enclose_along(o, d, t);
            if !enclosure.v.contains(0.0) {
                continue;
            }
            let mut slope = enclosure.d[0];
            if !slope.contains(0.0) && !slope.is_empty() {
                let (fa, fb) = (self.along(o, d, t.lo).v, self.along(o, d, t.hi).v);
                if fa * fb > 0.0 || fa.is_nan() || fb.is_nan() {
                    continue;
                }
                // Interval Newton: T ∩ (m − F(m)/F'(T)) while it shrinks T.
                for _ in 0..8 {
                    let m = t.mid();
                    let fm = self.enclose_along(o, d, Interval::point(m)).v;
                    let next = t.intersect(Interval::point(m) - fm / slope);
                    if next.is_empty() {
                        break;
                    }
                    let shrunk = next.width() < 0.5 * t.width();
                    t = next;
                    if !shrunk || t.width() <= min_width {
                        break;
                    }
                    slope = self.enclose_along(o, d, t).d[0];
                    if slope.contains(0.0) {
                        break;
                    }
                }
                return Some(self.polish(o, d, t.lo, t.hi, fa));
            }
            if t.width() <= min_width || top >= MAX_DEPTH - 1 {
                let (fa, fb) = (self.along(o, d, t.lo).v, self.along(o, d, t.hi).v);
                if fa * fb <= 0.0 {
                    return Some(self.polish(o, d, t.lo, t.hi, fa));
                }
                continue;
            }
            let m = t.mid();
            stack[top] = Interval::new(m, t.hi);
            stack[top + 1] = Interval::new(t.lo, m);
            top += 2;
        }
        None
    }

    /// The root of f(o + t d) in [a, b], where f(a) has the sign of `fa` and
    /// f(b) the other (or 0): the safeguarded Newton–bisection of
    /// [`bracketed_root`] on f and its derivative along the ray.
    fn polish(&self, o: DVec3, d: DVec3, a: f64, b: f64, fa: f64) -> f64 {
        let along = |t: f64| {
            let g = self.along(o, d, t);
            Evaluation { value: g.v, slope: g.d[0], error: 0.0 }
        };
        bracketed_root(&along, a, b, fa < 0.0)
    }

    /// The object-space ray of a world ray.
    #[inline]
    fn object_ray(&self, ray: &Ray) -> (DVec3, DVec3) {
        (self.to_object.transform_point3(ray.o.as_dvec3()), self.to_object.transform_vector3(ray.d.as_dvec3()))
    }

    /// The first t in (tmin, tmax) where the ray meets the surface, in f64.
    fn hit(&self, ray: &Ray) -> Option<f64> {
        let (o, d) = self.object_ray(ray);
        let (t0, t1) = self.clip(o, d, ray.tmin as f64, ray.tmax as f64)?;
        self.first_root(o, d, t0, t1).filter(|&t| t > ray.tmin as f64 && t < ray.tmax as f64)
    }

    /// Nearest t in (tmin, tmax) where the ray meets the surface.
    pub fn intersect(&self, ray: &Ray) -> Option<f32> {
        self.hit(ray).map(|t| t as f32)
    }

    /// The surface point of a hit at ray parameter t: the root refined
    /// again in f64 near t (t is only f32), with its error bound and
    /// oriented normal.
    pub fn surface_point(&self, ray: &Ray, t: f32) -> (Vec3, Vec3, Vec3) {
        let (o, d) = self.object_ray(ray);
        let t = t as f64;
        let step = 4.0 * f32::EPSILON as f64 * t.abs().max(1e-30);
        let (a, b) = (t - step, t + step);
        let (fa, fb) = (self.along(o, d, a).v, self.along(o, d, b).v);
        let t = if fa * fb <= 0.0 { self.polish(o, d, a, b, fa) } else { t };
        let local = o + d * t;
        let p = self.to_world.transform_point3(local);
        let gradient = self.gradient(local);
        let world_n = self.to_object.transpose().transform_vector3(gradient);
        let n = if world_n.length_squared() > 0.0 && world_n.is_finite() {
            world_n.normalize().as_vec3()
        } else {
            -ray.d.normalize()
        };
        let p32 = p.as_vec3();
        let p_error = p32.abs() * gamma(4) + (ray.o.abs() + (ray.d * t as f32).abs()) * gamma(4);
        (p32, p_error, if self.flip_normals { -n } else { n })
    }

    /// ∇f at an object-space point, by dual numbers.
    fn gradient(&self, x: DVec3) -> DVec3 {
        let g = self.function.eval(&[0, 1, 2].map(|i| Dual::<f64, 3>::variable(x[i], i)));
        DVec3::from_array(g.d)
    }

    /// Object-space point, its offset q from the box centre and the
    /// spherical frame (ŝ, ŝ_φ, ŝ_θ) of q.
    fn spherical(&self, p: Vec3) -> (DVec3, DVec3, f64, f64) {
        let x = self.to_object.transform_point3(p.as_dvec3());
        let q = x - (self.lo + self.hi) * 0.5;
        let mut phi = q.y.atan2(q.x);
        if phi < 0.0 {
            phi += std::f64::consts::TAU;
        }
        let theta = (q.z / q.length().max(f64::MIN_POSITIVE)).clamp(-1.0, 1.0).acos();
        (x, q, phi, theta)
    }

    /// uv = (φ/(2π), θ/π) of the point about the box centre.
    pub fn uv(&self, p: Vec3) -> Vec2 {
        let (_, _, phi, theta) = self.spherical(p);
        Vec2::new((phi / std::f64::consts::TAU) as f32, (theta / std::f64::consts::PI) as f32)
    }

    /// dp/du and dp/dv of the spherical parametrization (world space).
    pub fn dp_duv(&self, p: Vec3) -> (Vec3, Vec3) {
        let (x, q, phi, theta) = self.spherical(p);
        let r = q.length();
        let (sp, cp, st, ct) = (phi.sin(), phi.cos(), theta.sin(), theta.cos());
        let s = DVec3::new(st * cp, st * sp, ct);
        let s_phi = DVec3::new(-st * sp, st * cp, 0.0);
        let s_theta = DVec3::new(ct * cp, ct * sp, -st);
        let g = self.gradient(x);
        let radial = g.dot(s);
        let along = |s_k: DVec3| {
            if radial.abs() > 1e-12 * g.length() {
                (s_k - s * (g.dot(s_k) / radial)) * r
            } else {
                s_k * r
            }
        };
        let m = DMat3::from_mat4(self.to_world);
        ((m * along(s_phi) * std::f64::consts::TAU).as_vec3(), (m * along(s_theta) * std::f64::consts::PI).as_vec3())
    }

    /// World bounds: the box of the transformed object box's corners.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let (lo, hi) = self.world_box();
        (lo.as_vec3(), hi.as_vec3())
    }

    /// [`Self::bounds`] in f64.
    fn world_box(&self) -> (DVec3, DVec3) {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for k in 0..8 {
            let c = DVec3::new(
                if k & 1 == 0 { self.lo.x } else { self.hi.x },
                if k & 2 == 0 { self.lo.y } else { self.hi.y },
                if k & 4 == 0 { self.lo.z } else { self.hi.z },
            );
            let w = self.to_world.transform_point3(c);
            lo = lo.min(w);
            hi = hi.max(w);
        }
        (lo, hi)
    }

    /// 1 − cos θ_max of the cone in which `reference` sees the bounding
    /// sphere (2, the whole sphere of directions, from inside) and the
    /// cone's axis.
    fn cone(&self, reference: Vec3) -> (f64, DVec3) {
        let to_center = self.center - reference.as_dvec3();
        let d2 = to_center.length_squared();
        let r2 = self.radius * self.radius;
        if d2 <= r2 {
            return (2.0, DVec3::Z);
        }
        // 1 − √(1 − s) = s/(1 + √(1 − s)), s = ρ²/d², accurate for small cones.
        let s = r2 / d2;
        (s / (1.0 + (1.0 - s).sqrt()), to_center / d2.sqrt())
    }

    /// A light sample seen from `reference` (module documentation): a
    /// direction uniform in the bounding sphere's cone and the surface's
    /// first root along it beyond τ; density per steradian.
    pub fn sample_direction(&self, reference: Vec3, u: Vec2) -> Option<PositionSample> {
        let (one_minus_cos, axis) = self.cone(reference);
        let local = crate::sampling::warp::sample_uniform_cone(u, one_minus_cos as f32);
        let (a, b) = crate::math::orthonormal_basis(axis.to_array(), 1.0);
        let d = DVec3::from(a) * local.x as f64 + DVec3::from(b) * local.y as f64 + axis * local.z as f64;
        let ray = Ray { tmin: self.skip_distance(), ..Ray::new(reference, d.normalize().as_vec3()) };
        let t = self.intersect(&ray)?;
        let (p, p_error, n) = self.surface_point(&ray, t);
        // t > tmin = τ: the density of pdf_direction.
        let pdf = crate::sampling::warp::uniform_cone_pdf(one_minus_cos as f32);
        (pdf.is_finite()).then_some(PositionSample { p, p_error, n, pdf_solid_angle: pdf, triangle: 0 })
    }

    /// Density per steradian of [`Self::sample_direction`] from `reference`
    /// choosing `point` (0 nearer than τ).
    pub fn pdf_direction(&self, reference: Vec3, point: &EmitterPoint) -> f32 {
        if !(point.distance > self.skip_distance()) {
            return 0.0;
        }
        crate::sampling::warp::uniform_cone_pdf(self.cone(reference).0 as f32)
    }

    /// τ = 10⁻³ of the bounding sphere's radius.
    fn skip_distance(&self) -> f32 {
        (1e-3 * self.radius) as f32
    }

    /// Estimated world-space area (see the module documentation).
    pub fn area(&self) -> f32 {
        *self.area.get_or_init(|| self.crofton_area(4096))
    }

    /// A = 2πR²·(mean crossings) over `lines` isotropic random lines through
    /// the world bounding sphere (fixed seed).
    fn crofton_area(&self, lines: usize) -> f32 {
        let (lo, hi) = self.bounds();
        let (center, radius) = (((lo + hi) * 0.5).as_dvec3(), ((hi - lo) * 0.5).length() as f64);
        let mut rng = crate::sampling::Pcg32::new(19, 7);
        let mut crossings = 0usize;
        for _ in 0..lines {
            let d = crate::sampling::warp::sample_uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32())).as_dvec3();
            let (a, b) = crate::math::orthonormal_basis(d.to_array(), 1.0);
            let disk = crate::sampling::warp::sample_concentric_disk(Vec2::new(rng.next_f32(), rng.next_f32()));
            let start =
                center + (DVec3::from(a) * disk.x as f64 + DVec3::from(b) * disk.y as f64) * radius - d * radius;
            let (o, dl) = (self.to_object.transform_point3(start), self.to_object.transform_vector3(d));
            let Some((mut t0, t1)) = self.clip(o, dl, 0.0, 2.0 * radius) else { continue };
            while let Some(t) = self.first_root(o, dl, t0, t1) {
                crossings += 1;
                let next = t + 1e-9 * radius;
                if next >= t1 || crossings > 64 * lines {
                    break;
                }
                t0 = next;
            }
        }
        (2.0 * std::f64::consts::PI * radius * radius * crossings as f64 / lines as f64) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::properties::with_props;
    use crate::sampling::Pcg32;

    fn read(function: &str, lo: f64, hi: f64, to_world: DMat4) -> Result<ImplicitSurface> {
        let xml = format!(
            r#"<shape type="implicit"><string name="function" value="{function}"/>
               <point name="bbox_min" value="{lo}, {lo}, {lo}"/><point name="bbox_max" value="{hi}, {hi}, {hi}"/></shape>"#
        );
        with_props(&xml, |p| ImplicitSurface::from_props(p, to_world, false))
    }

    fn sphere() -> ImplicitSurface {
        read("x^2 + y^2 + z^2 - 1", -1.5, 1.5, DMat4::IDENTITY).unwrap()
    }

    /// Rays from outside and inside against the sphere's closed form: the
    /// root to 1e-12, the normal ∇f/|∇f| = p, from outside and from inside.
    #[test]
    fn sphere_roots_and_normals_match_the_closed_form() {
        let s = sphere();
        let mut rng = Pcg32::new(5, 5);
        let mut hits = 0;
        for k in 0..2000 {
            let inside = k % 2 == 0;
            let o = if inside {
                DVec3::new(0.3, -0.2, 0.1) * rng.next_f32() as f64
            } else {
                DVec3::new(3.0, 1.0 * rng.next_f32() as f64, -0.5)
            };
            let target = DVec3::new(rng.next_f32() as f64, rng.next_f32() as f64, rng.next_f32() as f64) * 2.0 - 1.0;
            let d = (target - o).normalize();
            let ray = Ray::new(o.as_vec3(), d.as_vec3());
            let (o, d) = (ray.o.as_dvec3(), ray.d.as_dvec3());
            let (a, b) = (d.dot(d), o.dot(d));
            let disc = b * b - a * (o.length_squared() - 1.0);
            let expected = if disc < 0.0 {
                None
            } else {
                [(-b - disc.sqrt()) / a, (-b + disc.sqrt()) / a].into_iter().find(|&t| t > 0.0)
            };
            let got = s.hit(&ray);
            match (got, expected) {
                (Some(g), Some(e)) => {
                    assert!((g - e).abs() < 1e-12 * (1.0 + e), "ray {k}: {g} vs {e}");
                    let (p, _, n) = s.surface_point(&ray, g as f32);
                    assert!((n - p.normalize()).length() < 1e-5, "normal {n} at {p}");
                    hits += 1;
                }
                (None, None) => {}
                _ => {
                    // Only grazing rays may disagree (the tangent case).
                    assert!(disc.abs() < 1e-9, "ray {k}: {got:?} vs {expected:?} (disc {disc})");
                }
            }
        }
        assert!(hits > 1200, "{hits}");
    }

    /// The first root of a surface with several sheets along the ray, and
    /// a double root touched tangentially by a sign-changing odd function.
    #[test]
    fn first_of_several_roots_and_clipping() {
        // Two nested spheres (f < 0 in the shell between radii 0.5 and 1).
        let shell = read("(x^2 + y^2 + z^2 - 1) * (x^2 + y^2 + z^2 - 0.25)", -2.0, 2.0, DMat4::IDENTITY).unwrap();
        let ray = Ray::new(Vec3::new(-3.0, 0.0, 0.0), Vec3::X);
        assert!((shell.hit(&ray).unwrap() - 2.0).abs() < 1e-12);
        let inner = Ray { tmin: 2.1, ..ray };
        assert!((shell.hit(&inner).unwrap() - 2.5).abs() < 1e-12);
        // A cubic with a triple root at x = 0.3: a sign change, found.
        let cubic = read("(x - 0.3)^3", -1.0, 1.0, DMat4::IDENTITY).unwrap();
        let t = cubic.hit(&ray).unwrap();
        assert!((t - 3.3).abs() < 1e-4, "{t}");
        // Outside the box nothing is searched: the plane x = 0.3 clipped to
        // |y| ≤ 1 is missed by a ray at y = 1.5.
        let plane = read("x - 0.3", -1.0, 1.0, DMat4::IDENTITY).unwrap();
        assert!(plane.hit(&Ray::new(Vec3::new(-3.0, 1.5, 0.0), Vec3::X)).is_none());
        assert!((plane.hit(&ray).unwrap() - 3.3).abs() < 1e-12);
    }

    /// Under a rotation, non-uniform scale and offset, the ellipsoid's root
    /// and normal (M⁻ᵀ∇f) match the closed form; spawned rays leave it.
    #[test]
    fn transformed_sphere_and_spawned_rays() {
        let m = DMat4::from_translation(DVec3::new(10.0, -2.0, 3.0))
            * DMat4::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), 0.8)
            * DMat4::from_scale(DVec3::new(2.0, 0.5, 1.0));
        let s = read("x^2 + y^2 + z^2 - 1", -1.2, 1.2, m).unwrap();
        let inverse = m.inverse();
        let mut rng = Pcg32::new(2, 9);
        for _ in 0..300 {
            let o = m.transform_point3(DVec3::new(0.2, -0.1, 0.3)).as_vec3();
            let d = crate::sampling::warp::sample_uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
            let ray = Ray::new(o, d);
            let t = s.intersect(&ray).expect("from inside every ray hits");
            let (p, p_error, n) = s.surface_point(&ray, t);
            let local = inverse.transform_point3(p.as_dvec3());
            assert!((local.length() - 1.0).abs() < 1e-5, "{local}");
            let expected = inverse.transpose().transform_vector3(local).normalize().as_vec3();
            assert!((n - expected).length() < 1e-5);
            let leaving = Ray::new(crate::math::offset_ray_origin(p, p_error, n, d), d);
            assert!(s.intersect(&leaving).is_none(), "the ray leaving the ellipsoid hits it again");
            let back = Ray::new(crate::math::offset_ray_origin(p, p_error, n, -d), -d);
            let t2 = s.intersect(&back).expect("back inside: hits the far side");
            assert!(t2 > 1e-3, "self-intersection at {t2}");
        }
    }

    /// uv and dp/du, dp/dv of the unit sphere: (φ/2π, θ/π) and the sphere's
    /// own derivatives 2π(−y, x, 0), π(z cos φ, z sin φ, −sin θ).
    #[test]
    fn uv_and_surface_derivatives() {
        let s = sphere();
        for (theta, phi) in [(0.7f64, 0.3f64), (2.0, 4.0), (1.2, 5.9)] {
            let p = DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
            let uv = s.uv(p.as_vec3());
            assert!((uv.x as f64 - phi / std::f64::consts::TAU).abs() < 1e-6);
            assert!((uv.y as f64 - theta / std::f64::consts::PI).abs() < 1e-6);
            let (du, dv) = s.dp_duv(p.as_vec3());
            let eu = DVec3::new(-p.y, p.x, 0.0) * std::f64::consts::TAU;
            let ev = DVec3::new(theta.cos() * phi.cos(), theta.cos() * phi.sin(), -theta.sin()) * std::f64::consts::PI;
            assert!((du.as_dvec3() - eu).length() < 1e-5 && (dv.as_dvec3() - ev).length() < 1e-5);
        }
    }

    /// Light sampling of a transformed tangle cube (a quartic of genus 5,
    /// non-convex: directions meet it up to 8 times) from inside its solid
    /// (all directions, each meets it) and from outside its bounding sphere
    /// (the cone, where 0 and the cone's density alternate): the sampled
    /// directions' histogram against `pdf_direction` of the hit a ray
    /// beyond τ finds (0 where it finds none), chi-square at α = 1e-3
    /// overall (Šidák over 2 tests: a correct sampler fails with
    /// probability 0.1%; 16² points per cell integrate the expected counts
    /// where the density jumps); each sample is that hit and its density
    /// is `pdf_direction`'s.
    #[test]
    fn light_sampling_chi_square_and_density() {
        let m = DMat4::from_translation(DVec3::new(3.0, 1.0, -2.0))
            * DMat4::from_axis_angle(DVec3::new(0.2, 1.0, 0.4).normalize(), 0.6)
            * DMat4::from_scale(DVec3::new(0.5, 0.4, 0.6));
        let tangle = read("x^4 + y^4 + z^4 - 5*(x^2 + y^2 + z^2) + 11.8", -2.5, 2.5, m).unwrap();
        let alpha = crate::stats::chi2::sidak(1e-3, 2);
        for (k, reference) in [DVec3::splat(1.6), DVec3::new(4.0, 3.0, -1.0)].into_iter().enumerate() {
            let reference = m.transform_point3(reference).as_vec3();
            let hit_density = |w: Vec3| {
                let ray = Ray { tmin: tangle.skip_distance(), ..Ray::new(reference, w) };
                let Some(t) = tangle.intersect(&ray) else { return 0.0 };
                let (p, _, n) = tangle.surface_point(&ray, t);
                tangle.pdf_direction(reference, &EmitterPoint::between(reference, p, n)) as f64
            };
            let result = crate::stats::chi2::chi2_test_directions(
                |u| tangle.sample_direction(reference, u).map(|ps| (ps.p - reference).normalize()),
                hit_density,
                100_000,
                (20, 40),
                16,
                29 + k as u64,
            );
            assert!(result.p_value > alpha, "from {reference}: {result:?}");
            let mut rng = Pcg32::new(3, k as u64);
            let mut samples = 0;
            for _ in 0..400 {
                let Some(ps) = tangle.sample_direction(reference, Vec2::new(rng.next_f32(), rng.next_f32())) else {
                    continue;
                };
                samples += 1;
                let w = (ps.p - reference).normalize();
                let ray = Ray { tmin: tangle.skip_distance(), ..Ray::new(reference, w) };
                let t = tangle.intersect(&ray).expect("the sampled point's direction hits");
                let (p, _, n) = tangle.surface_point(&ray, t);
                assert!((p - ps.p).length() < 1e-4 && (n - ps.n).length() < 1e-4, "{p} {n} vs {} {}", ps.p, ps.n);
                let pdf = tangle.pdf_direction(reference, &EmitterPoint::between(reference, ps.p, ps.n));
                assert_eq!(pdf, ps.pdf_solid_angle);
            }
            assert!(samples > 20, "{samples}");
        }
    }

    #[test]
    fn crofton_area_of_the_unit_sphere() {
        let area = sphere().area() as f64;
        let exact = 4.0 * std::f64::consts::PI;
        // 4096 lines: the count's relative standard deviation is ~1.3%.
        assert!((area / exact - 1.0).abs() < 0.05, "{area} vs {exact}");
    }

    #[test]
    fn parameter_errors() {
        let e = read("x^2 + w", -1.0, 1.0, DMat4::IDENTITY).unwrap_err().to_string();
        assert!(e.contains("at column 7: unknown name 'w'") && e.contains("\"x^2 + w\""), "{e}");
        let e = read("x^2 - 1", 1.0, 1.0, DMat4::IDENTITY).unwrap_err().to_string();
        assert!(e.contains("is empty"), "{e}");
        let e = read("x^2 + y^2 + z^2 + 1", -1.0, 1.0, DMat4::IDENTITY).unwrap_err().to_string();
        assert!(e.contains("has no zero in the box"), "{e}");
        let e = read("x^2 + y^2 + z^2 - 10", -1.0, 1.0, DMat4::IDENTITY).unwrap_err().to_string();
        assert!(e.contains("has no zero in the box"), "{e}");
    }
}
