//! Orthonormal frames: the local shading frame in which BSDFs work (z = normal),
//! and the one orthonormal-basis construction that both [`Frame`] (f32, on the
//! render path) and the scene loader's `lookat` (f64) use.

use std::ops::{Add, Div, Mul, Neg};

use glam::Vec3;

/// The scalar arithmetic [`orthonormal_basis`] needs: `f32` and `f64`.
pub trait BasisScalar:
    Copy + Add<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// 1.
    const ONE: Self;
}

impl BasisScalar for f32 {
    const ONE: Self = 1.0;
}

impl BasisScalar for f64 {
    const ONE: Self = 1.0;
}

/// Two unit tangents `(s, t)` completing the unit vector `n` to a
/// right-handed orthonormal basis `(s, t, n)` (Duff et al. 2017, "Building an
/// orthonormal basis, revisited"; Mitsuba's `coordinate_system`):
///
/// ```text
/// a = -1 / (σ + n_z),  b = n_x n_y a
/// s = (1 + σ n_x² a,  σ b,  -σ n_x)
/// t = (b,  σ + n_y² a,  -n_y)
/// ```
///
/// `sign` is σ = ±1, the sign given to `n_z`. Callers choose it, because the
/// two users differ exactly at `n_z = -0`: [`Frame::from_normal`] takes the
/// sign bit (`copysign`, so -0 gives -1) and the loader's `lookat` takes
/// `n_z >= 0` (so -0 gives +1). Everything else is the same computation, to the
/// bit, for both precisions.
#[inline(always)]
pub fn orthonormal_basis<T: BasisScalar>(n: [T; 3], sign: T) -> ([T; 3], [T; 3]) {
    let [x, y, z] = n;
    let a = -T::ONE / (sign + z);
    let b = x * y * a;
    ([T::ONE + sign * x * x * a, sign * b, -sign * x], [b, sign + y * y * a, -y])
}

/// An orthonormal basis (s, t, n). Local coordinates: x along `s`, y along `t`,
/// z along `n`; `cos θ` of a local direction is its z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// First tangent.
    pub s: Vec3,
    /// Second tangent.
    pub t: Vec3,
    /// Normal.
    pub n: Vec3,
}

impl Frame {
    /// A frame around the unit vector `n` by [`orthonormal_basis`] with the
    /// sign of `n.z` taken from its sign bit: branchless and continuous except
    /// at n.z = 0⁻.
    #[inline]
    pub fn from_normal(n: Vec3) -> Self {
        let (s, t) = orthonormal_basis(n.to_array(), 1.0f32.copysign(n.z));
        Self { s: Vec3::from_array(s), t: Vec3::from_array(t), n }
    }

    /// Mitsuba's shading frame (`SurfaceInteraction::initialize_sh_frame`):
    /// the unit normal `n` with s = normalize(dp/du − n (n·dp/du)), the
    /// tangent dp/du made orthogonal to `n` (Gram–Schmidt), and t = n × s;
    /// where dp/du is zero, s is the first tangent of Mitsuba's
    /// `coordinate_system(n)` (σ = +1 for n_z ≥ 0). Anisotropic BSDFs (x
    /// along s) and the normal and bump maps depend on it.
    #[inline]
    pub fn from_normal_tangent(n: Vec3, dp_du: Vec3) -> Self {
        let s = if dp_du == Vec3::ZERO {
            let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
            Vec3::from_array(orthonormal_basis(n.to_array(), sign).0)
        } else {
            (dp_du - n * n.dot(dp_du)).normalize()
        };
        Self { s, t: n.cross(s), n }
    }

    /// World direction → local coordinates.
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// Local coordinates → world direction.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_orthonormal_and_round_trip() {
        let normals =
            [Vec3::Z, -Vec3::Z, Vec3::X, Vec3::new(0.3, -0.5, 0.8).normalize(), Vec3::new(1e-8, 0.0, -1.0).normalize()];
        for n in normals {
            let f = Frame::from_normal(n);
            assert!((f.s.length() - 1.0).abs() < 1e-6);
            assert!((f.t.length() - 1.0).abs() < 1e-6);
            assert!(f.s.dot(f.t).abs() < 1e-6 && f.s.dot(n).abs() < 1e-6 && f.t.dot(n).abs() < 1e-6);
            assert!((f.s.cross(f.t) - n).length() < 1e-5, "right-handed");
            let v = Vec3::new(0.2, 0.7, -0.1);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-6);
        }
    }

    #[test]
    fn tangent_frames_follow_dp_du_and_are_orthonormal() {
        let n = Vec3::new(0.3, -0.5, 0.8).normalize();
        for dp_du in [Vec3::new(2.0, 0.5, -1.0), Vec3::new(0.0, 3.0, 0.1), Vec3::ZERO] {
            let f = Frame::from_normal_tangent(n, dp_du);
            assert!((f.s.length() - 1.0).abs() < 1e-6 && (f.t.length() - 1.0).abs() < 1e-6);
            assert!(f.s.dot(n).abs() < 1e-6 && f.t.dot(n).abs() < 1e-6 && f.s.dot(f.t).abs() < 1e-6);
            assert!((f.s.cross(f.t) - n).length() < 1e-5, "right-handed");
            if dp_du != Vec3::ZERO {
                // s lies in the plane of n and dp/du, on dp/du's side.
                assert!(f.s.dot(dp_du) > 0.0 && f.s.dot(n.cross(dp_du)).abs() < 1e-6);
            } else {
                assert_eq!(f.s, Frame::from_normal(n).s, "Mitsuba's coordinate_system for n_z > 0");
            }
        }
    }

    #[test]
    fn negative_zero_takes_the_sign_bit() {
        // n.z = -0 builds the frame of σ = -1 (coordinate_system takes +1).
        let minus = Frame::from_normal(Vec3::new(1.0, 0.0, -0.0));
        let plus = Frame::from_normal(Vec3::X);
        assert_eq!((minus.t.y, plus.t.y), (-1.0, 1.0));
        assert!((minus.s.cross(minus.t) - Vec3::X).length() < 1e-6, "still right-handed");
    }
}
