//! Four triangles against one ray at a time: the watertight test of
//! [`crate::geometry::TriangleRay`] (Woop, Benthin & Wald 2013) evaluated in
//! SSE lanes over a BVH leaf's triangles, stored structure-of-arrays in BVH
//! order. Every lane computes exactly what the scalar test computes — the
//! same shear, the same antisymmetric edge products, the same conservative
//! t bound — so the two agree bit for bit and stay watertight; a group with
//! an edge function exactly 0 is handed to the scalar test, which then
//! decides in f64.

use glam::Vec3;

use crate::geometry::{TriangleHit, TriangleRay};
use crate::math::gamma;

/// Triangles in structure-of-arrays layout, padded to a multiple of 4 with
/// degenerate triangles (never hit).
#[derive(Clone, Debug, Default)]
pub struct TriangleSoa {
    /// coords[v][axis][i]: axis (x, y, z) of vertex v (0, 1, 2) of triangle i.
    coords: [[Vec<f32>; 3]; 3],
}

impl TriangleSoa {
    /// The triangles, in order.
    pub fn new(triangles: &[[Vec3; 3]]) -> Self {
        let padded = triangles.len().div_ceil(4) * 4 + 4;
        let mut coords: [[Vec<f32>; 3]; 3] = Default::default();
        for vertex in coords.iter_mut() {
            for axis in vertex.iter_mut() {
                axis.resize(padded, 0.0);
            }
        }
        for (i, t) in triangles.iter().enumerate() {
            for (v, p) in t.iter().enumerate() {
                for axis in 0..3 {
                    coords[v][axis][i] = p[axis];
                }
            }
        }
        Self { coords }
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        9 * self.coords[0][0].len() * 4
    }

    /// Triangle `i`.
    #[inline]
    pub fn triangle(&self, i: usize) -> [Vec3; 3] {
        let c = &self.coords;
        [0, 1, 2].map(|v| Vec3::new(c[v][0][i], c[v][1][i], c[v][2][i]))
    }
}

/// The closest hit among triangles `first..first + count` within
/// (tmin, tmax): (index, hit).
#[inline]
pub fn closest(
    soa: &TriangleSoa,
    ray: &TriangleRay,
    first: usize,
    count: usize,
    tmin: f32,
    tmax: f32,
) -> Option<(usize, TriangleHit)> {
    #[cfg(target_arch = "x86_64")]
    {
        // SSE2 is part of x86_64.
        unsafe { sse::closest(soa, ray, first, count, tmin, tmax, false) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        scalar_closest(soa, ray, first, count, tmin, tmax, false)
    }
}

/// True when any triangle of `first..first + count` is hit within (tmin, tmax).
#[inline]
pub fn any(soa: &TriangleSoa, ray: &TriangleRay, first: usize, count: usize, tmin: f32, tmax: f32) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        unsafe { sse::closest(soa, ray, first, count, tmin, tmax, true).is_some() }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        scalar_closest(soa, ray, first, count, tmin, tmax, true).is_some()
    }
}

/// The scalar reference (and the fallback for lanes on an edge).
#[inline]
fn scalar_closest(
    soa: &TriangleSoa,
    ray: &TriangleRay,
    first: usize,
    count: usize,
    tmin: f32,
    mut tmax: f32,
    any_hit: bool,
) -> Option<(usize, TriangleHit)> {
    let mut best = None;
    for i in first..first + count {
        let [p0, p1, p2] = soa.triangle(i);
        if let Some(h) = ray.intersect(p0, p1, p2, tmax) {
            if h.t > tmin {
                tmax = h.t;
                best = Some((i, h));
                if any_hit {
                    return best;
                }
            }
        }
    }
    best
}

#[cfg(target_arch = "x86_64")]
mod sse {
    use std::arch::x86_64::*;

    use super::*;

    #[inline(always)]
    unsafe fn abs(v: __m128) -> __m128 {
        _mm_andnot_ps(_mm_set1_ps(-0.0), v)
    }

    #[inline(always)]
    unsafe fn max3(a: __m128, b: __m128, c: __m128) -> __m128 {
        _mm_max_ps(_mm_max_ps(abs(a), abs(b)), abs(c))
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn closest(
        soa: &TriangleSoa,
        ray: &TriangleRay,
        first: usize,
        count: usize,
        tmin: f32,
        mut tmax: f32,
        any_hit: bool,
    ) -> Option<(usize, TriangleHit)> {
        let s = ray.parts();
        let origin = [_mm_set1_ps(s.origin.x), _mm_set1_ps(s.origin.y), _mm_set1_ps(s.origin.z)];
        let (sx, sy, sz) = (_mm_set1_ps(s.shear_x), _mm_set1_ps(s.shear_y), _mm_set1_ps(s.shear_z));
        let zero = _mm_setzero_ps();
        let mut best: Option<(usize, TriangleHit)> = None;
        let end = first + count;
        let mut i = first;
        while i < end {
            let lanes = (end - i).min(4);
            let live = _mm_castsi128_ps(_mm_cmplt_epi32(_mm_set_epi32(3, 2, 1, 0), _mm_set1_epi32(lanes as i32)));
            // Vertices relative to the origin, permuted and sheared.
            let mut px = [zero; 3];
            let mut py = [zero; 3];
            let mut pz = [zero; 3];
            for v in 0..3 {
                let c = &soa.coords[v];
                let rel = [
                    _mm_sub_ps(_mm_loadu_ps(c[0].as_ptr().add(i)), origin[0]),
                    _mm_sub_ps(_mm_loadu_ps(c[1].as_ptr().add(i)), origin[1]),
                    _mm_sub_ps(_mm_loadu_ps(c[2].as_ptr().add(i)), origin[2]),
                ];
                let (ax, ay, az) = (rel[s.kx], rel[s.ky], rel[s.kz]);
                // The scalar test computes 1·a[kx] + 0·a[·] + Sx·a[kz] with a
                // matrix; both round the same single product and sum.
                px[v] = _mm_add_ps(ax, _mm_mul_ps(sx, az));
                py[v] = _mm_add_ps(ay, _mm_mul_ps(sy, az));
                pz[v] = az;
            }
            let e0 = _mm_sub_ps(_mm_mul_ps(px[1], py[2]), _mm_mul_ps(py[1], px[2]));
            let e1 = _mm_sub_ps(_mm_mul_ps(px[2], py[0]), _mm_mul_ps(py[2], px[0]));
            let e2 = _mm_sub_ps(_mm_mul_ps(px[0], py[1]), _mm_mul_ps(py[0], px[1]));
            let any_zero = _mm_or_ps(_mm_or_ps(_mm_cmpeq_ps(e0, zero), _mm_cmpeq_ps(e1, zero)), _mm_cmpeq_ps(e2, zero));
            if _mm_movemask_ps(_mm_and_ps(any_zero, live)) != 0 {
                // On an edge in f32: let the scalar test decide in f64.
                if let Some((j, h)) = scalar_closest(soa, ray, i, lanes, tmin, tmax, any_hit) {
                    tmax = h.t;
                    best = Some((j, h));
                    if any_hit {
                        return best;
                    }
                }
                i += 4;
                continue;
            }
            let neg = _mm_or_ps(_mm_or_ps(_mm_cmplt_ps(e0, zero), _mm_cmplt_ps(e1, zero)), _mm_cmplt_ps(e2, zero));
            let pos = _mm_or_ps(_mm_or_ps(_mm_cmpgt_ps(e0, zero), _mm_cmpgt_ps(e1, zero)), _mm_cmpgt_ps(e2, zero));
            let mut valid = _mm_andnot_ps(_mm_and_ps(neg, pos), live);
            // Most triangles of a hit leaf are missed by now.
            if _mm_movemask_ps(valid) == 0 {
                i += 4;
                continue;
            }
            let det = _mm_add_ps(_mm_add_ps(e0, e1), e2);
            valid = _mm_and_ps(valid, _mm_cmpneq_ps(det, zero));
            let (z0, z1, z2) = (_mm_mul_ps(pz[0], sz), _mm_mul_ps(pz[1], sz), _mm_mul_ps(pz[2], sz));
            let t_scaled = _mm_add_ps(_mm_add_ps(_mm_mul_ps(e0, z0), _mm_mul_ps(e1, z1)), _mm_mul_ps(e2, z2));
            // t_scaled and det of one sign, t_scaled ≠ 0, |t_scaled| ≤ tmax·|det|.
            let sign_bits = _mm_castps_si128(_mm_xor_ps(t_scaled, det));
            let same_sign = _mm_castsi128_ps(_mm_cmpgt_epi32(sign_bits, _mm_set1_epi32(-1))); // sign bit clear
            valid = _mm_and_ps(valid, _mm_and_ps(same_sign, _mm_cmpneq_ps(t_scaled, zero)));
            valid = _mm_and_ps(valid, _mm_cmple_ps(abs(t_scaled), _mm_mul_ps(_mm_set1_ps(tmax), abs(det))));
            if _mm_movemask_ps(valid) == 0 {
                i += 4;
                continue;
            }
            let inv_det = _mm_div_ps(_mm_set1_ps(1.0), det);
            let t = _mm_mul_ps(t_scaled, inv_det);
            valid =
                _mm_and_ps(valid, _mm_and_ps(_mm_cmplt_ps(t, _mm_set1_ps(tmax)), _mm_cmpgt_ps(t, _mm_set1_ps(tmin))));
            // Conservative t > 0 (pbrt-v4 §6.8.7), as in the scalar test.
            let max_zt = max3(z0, z1, z2);
            let max_xt = max3(px[0], px[1], px[2]);
            let max_yt = max3(py[0], py[1], py[2]);
            let delta_z = _mm_mul_ps(_mm_set1_ps(gamma(3)), max_zt);
            let delta_x = _mm_mul_ps(_mm_set1_ps(gamma(5)), _mm_add_ps(max_xt, max_zt));
            let delta_y = _mm_mul_ps(_mm_set1_ps(gamma(5)), _mm_add_ps(max_yt, max_zt));
            let delta_e = _mm_mul_ps(
                _mm_set1_ps(2.0),
                _mm_add_ps(
                    _mm_add_ps(
                        _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(gamma(2)), max_xt), max_yt),
                        _mm_mul_ps(delta_y, max_xt),
                    ),
                    _mm_mul_ps(delta_x, max_yt),
                ),
            );
            let max_e = max3(e0, e1, e2);
            let delta_t = _mm_mul_ps(
                _mm_mul_ps(
                    _mm_set1_ps(3.0),
                    _mm_add_ps(
                        _mm_add_ps(
                            _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(gamma(3)), max_e), max_zt),
                            _mm_mul_ps(delta_e, max_zt),
                        ),
                        _mm_mul_ps(delta_z, max_e),
                    ),
                ),
                abs(inv_det),
            );
            valid = _mm_and_ps(valid, _mm_cmpgt_ps(t, delta_t));
            let mask = _mm_movemask_ps(valid);
            if mask != 0 {
                let mut ts = [0.0f32; 4];
                _mm_storeu_ps(ts.as_mut_ptr(), t);
                let mut lane = 4;
                for l in 0..4 {
                    if mask & (1 << l) != 0 && (lane == 4 || ts[l] < ts[lane]) {
                        lane = l;
                    }
                }
                let mut es = [[0.0f32; 4]; 3];
                _mm_storeu_ps(es[0].as_mut_ptr(), _mm_mul_ps(e0, inv_det));
                _mm_storeu_ps(es[1].as_mut_ptr(), _mm_mul_ps(e1, inv_det));
                _mm_storeu_ps(es[2].as_mut_ptr(), _mm_mul_ps(e2, inv_det));
                tmax = ts[lane];
                best = Some((i + lane, TriangleHit { t: ts[lane], b0: es[0][lane], b1: es[1][lane], b2: es[2][lane] }));
                if any_hit {
                    return best;
                }
            }
            i += 4;
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pcg32;

    /// The SIMD test agrees with the scalar test on random rays and
    /// triangles, including rays through shared vertices.
    #[test]
    fn agrees_with_the_scalar_test() {
        let mut rng = Pcg32::new(1, 2);
        let mut r = || rng.next_f32() * 2.0 - 1.0;
        let tris: Vec<[Vec3; 3]> =
            (0..23).map(|_| [Vec3::new(r(), r(), r()), Vec3::new(r(), r(), r()), Vec3::new(r(), r(), r())]).collect();
        let soa = TriangleSoa::new(&tris);
        let mut hits = 0;
        for k in 0..5000 {
            let o = Vec3::new(r(), r(), r()) * 3.0;
            let target = if k % 7 == 0 { tris[k % tris.len()][k % 3] } else { Vec3::new(r(), r(), r()) * 0.5 };
            let d = (target - o).normalize();
            let ray = TriangleRay::new(o, d);
            let tmax = if k % 3 == 0 { 2.0 } else { f32::INFINITY };
            let a = closest(&soa, &ray, 0, tris.len(), 0.0, tmax);
            let b = scalar_closest(&soa, &ray, 0, tris.len(), 0.0, tmax, false);
            assert_eq!(a.map(|x| x.0), b.map(|x| x.0), "ray {k}");
            if let (Some((_, x)), Some((_, y))) = (a, b) {
                assert_eq!((x.t, x.b0, x.b1, x.b2), (y.t, y.b0, y.b1, y.b2));
                hits += 1;
            }
            assert_eq!(any(&soa, &ray, 3, 11, 0.0, tmax), scalar_closest(&soa, &ray, 3, 11, 0.0, tmax, true).is_some());
        }
        assert!(hits > 1000);
    }

    /// The SIMD test (with its early exit on edge signs) agrees bit for bit
    /// with the scalar test at scales 1e-6 … 1e6, at 1e5 from the origin,
    /// and with degenerate triangles in the leaves: slivers (a vertex on the
    /// opposite edge), repeated vertices and points; rays aimed at vertices
    /// and edge midpoints as well as into the interiors.
    #[test]
    fn agrees_with_the_scalar_test_at_every_scale_and_on_degenerate_triangles() {
        let mut rng = Pcg32::new(7, 3);
        let mut r = || rng.next_f32() * 2.0 - 1.0;
        for (scale, offset) in [(1e-6f32, 0.0f32), (1.0, 0.0), (1e6, 0.0), (1.0, 1e5), (1e-2, 1e3)] {
            let at = |v: Vec3| v * scale + Vec3::splat(offset);
            let mut tris: Vec<[Vec3; 3]> = Vec::new();
            for k in 0..40 {
                let (a, b) = (Vec3::new(r(), r(), r()), Vec3::new(r(), r(), r()));
                let c = match k % 5 {
                    0 => (a + b) * 0.5, // sliver: c on the edge ab
                    1 => a,             // repeated vertex
                    _ => Vec3::new(r(), r(), r()),
                };
                let b = if k % 10 == 9 { a } else { b }; // k ≡ 9: a point
                tris.push([at(a), at(b), at(c)]);
            }
            let soa = TriangleSoa::new(&tris);
            let mut hits = 0;
            for k in 0..4000 {
                let o = at(Vec3::new(r(), r(), r()) * 3.0);
                let [a, b, c] = tris[k % tris.len()];
                let target = match k % 4 {
                    0 => a,
                    1 => (a + b) * 0.5,
                    2 => (a + b + c) / 3.0,
                    _ => at(Vec3::new(r(), r(), r()) * 0.5),
                };
                let d = (target - o).normalize();
                if !d.is_finite() {
                    continue;
                }
                let ray = TriangleRay::new(o, d);
                for (first, count) in [(0, tris.len()), (k % 37, 1 + k % 3), (5, 8)] {
                    let a = closest(&soa, &ray, first, count, 0.0, f32::INFINITY);
                    let b = scalar_closest(&soa, &ray, first, count, 0.0, f32::INFINITY, false);
                    assert_eq!(a.map(|x| x.0), b.map(|x| x.0), "scale {scale}, offset {offset}, ray {k}");
                    if let (Some((_, x)), Some((_, y))) = (a, b) {
                        let bits = |h: TriangleHit| [h.t, h.b0, h.b1, h.b2].map(f32::to_bits);
                        assert_eq!(bits(x), bits(y), "scale {scale}, offset {offset}, ray {k}");
                        hits += 1;
                    }
                    let blocked = scalar_closest(&soa, &ray, first, count, 0.0, f32::INFINITY, true).is_some();
                    assert_eq!(any(&soa, &ray, first, count, 0.0, f32::INFINITY), blocked);
                }
            }
            assert!(hits > 1500, "scale {scale}: {hits} hits");
        }
    }
}
