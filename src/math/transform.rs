//! Mitsuba 3's affine transforms (`Transform4f::translate`, `scale`, `rotate`,
//! `look_at`, and a matrix given row by row), in f64.
//!
//! Matrices act on column vectors, `p' = M p`; composing `A` after `B` is
//! `A * B`. The scene loader builds `<transform>` elements from these; the
//! orthonormal basis `lookat` needs is [`orthonormal_basis`], the one
//! [`super::Frame`] uses.

use std::fmt;

use glam::{DMat3, DMat4, DVec3, DVec4};

use super::frame::orthonormal_basis;

/// Translation by `v`: `p' = p + v`.
pub fn translate(v: DVec3) -> DMat4 {
    DMat4::from_translation(v)
}

/// Non-uniform scale: `p' = (v_x p_x, v_y p_y, v_z p_z)`.
pub fn scale(v: DVec3) -> DMat4 {
    DMat4::from_scale(v)
}

/// Mitsuba's `Transform::rotate`: right-handed rotation by `angle_deg`
/// degrees about `axis`. With `c = cos θ`, `s = sin θ`, the 3×3 part is
/// Rodrigues' formula `R = c I + s [a]ₓ + (1 - c) a aᵀ`, written element by
/// element with the diagonal as `a_i² + (1 - a_i²) c` (equal to drjit's
/// `a_i² (1 - c) + c`, and exactly 1 for a unit axis's unit component).
///
/// The axis is used **as given, not normalised**, exactly as Mitsuba 3.9.1
/// does: a unit axis gives a rotation, any other a rotation combined with a
/// scale and shear (`<rotate x="0" y="1" z="1" angle="15"/>` stretches y
/// and z by about 3%), and a scene file written against Mitsuba relies on
/// that matrix. The caller refuses a zero axis.
pub fn rotate(a: DVec3, angle_deg: f64) -> DMat4 {
    let (s, c) = angle_deg.to_radians().sin_cos();
    let omc = 1.0 - c;
    // Rows of the 3x3 matrix.
    let r0 = DVec3::new(a.x * a.x + (1.0 - a.x * a.x) * c, a.x * a.y * omc - a.z * s, a.x * a.z * omc + a.y * s);
    let r1 = DVec3::new(a.x * a.y * omc + a.z * s, a.y * a.y + (1.0 - a.y * a.y) * c, a.y * a.z * omc - a.x * s);
    let r2 = DVec3::new(a.x * a.z * omc - a.y * s, a.y * a.z * omc + a.x * s, a.z * a.z + (1.0 - a.z * a.z) * c);
    DMat4::from_mat3(DMat3::from_cols(r0, r1, r2).transpose())
}

/// A matrix from its entries in row-major order: 16 numbers give the 4×4
/// matrix, 9 numbers the linear 3×3 part (no translation). `None` for any
/// other count.
pub fn matrix_from_rows(values: &[f64]) -> Option<DMat4> {
    if let Ok(rows) = <[f64; 16]>::try_from(values) {
        Some(DMat4::from_cols_array(&rows).transpose())
    } else if let Ok(rows) = <[f64; 9]>::try_from(values) {
        Some(DMat4::from_mat3(DMat3::from_cols_array(&rows).transpose()))
    } else {
        None
    }
}

/// Why [`look_at`] has no answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DegenerateLookAt {
    /// `origin == target` (or their distance is not finite).
    Coincide,
    /// `up` is parallel to the viewing direction.
    UpParallel,
}

impl fmt::Display for DegenerateLookAt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DegenerateLookAt::Coincide => "origin and target coincide",
            DegenerateLookAt::UpParallel => "'up' is parallel to the viewing direction",
        })
    }
}

/// Mitsuba's `Transform::look_at`: the camera-to-world matrix with columns
/// `(left, up', dir, origin)`, where `dir = (target - origin) / |target -
/// origin|`, `left = normalize(up × dir)` and `up' = dir × left`. When `up`
/// is missing or zero it is the first tangent of [`coordinate_system`]`(dir)`.
pub fn look_at(origin: DVec3, target: DVec3, up: Option<DVec3>) -> Result<DMat4, DegenerateLookAt> {
    let d = target - origin;
    let len = d.length();
    if !(len > 0.0 && len.is_finite()) {
        return Err(DegenerateLookAt::Coincide);
    }
    let dir = d / len;
    let up = match up {
        Some(u) if u.length_squared() > 0.0 => u,
        _ => coordinate_system(dir).0,
    };
    let left = up.cross(dir);
    let left_len = left.length();
    if left_len.is_nan() || left_len <= 1e-9 * up.length() {
        return Err(DegenerateLookAt::UpParallel);
    }
    let left = left / left_len;
    let new_up = dir.cross(left);
    Ok(DMat4::from_cols(
        left.extend(0.0),
        new_up.extend(0.0),
        dir.extend(0.0),
        DVec4::new(origin.x, origin.y, origin.z, 1.0),
    ))
}

/// Mitsuba's `coordinate_system`: two unit vectors completing the unit vector
/// `n` to a right-handed orthonormal basis, by [`orthonormal_basis`] with the
/// sign σ = +1 when `n.z >= 0` (so also at `n.z = -0`), else -1.
pub fn coordinate_system(n: DVec3) -> (DVec3, DVec3) {
    let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let (s, t) = orthonormal_basis(n.to_array(), sign);
    (DVec3::from_array(s), DVec3::from_array(t))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_rows(m: DMat4, rows: [[f64; 4]; 4]) {
        let expected = DMat4::from_cols_array_2d(&rows).transpose();
        assert!(m.abs_diff_eq(expected, 1e-12), "got {m:?}\nexpected {expected:?}");
    }

    fn assert_maps(m: DMat4, from: DVec3, to: DVec3) {
        let got = m.transform_point3(from);
        assert!((got - to).length() < 1e-12, "{from} -> {got}, expected {to}");
    }

    const IDENTITY_ROWS: [[f64; 4]; 4] =
        [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

    #[test]
    fn translate_and_scale() {
        let mut rows = IDENTITY_ROWS;
        rows[1][3] = 5.0;
        assert_rows(translate(DVec3::new(0.0, 5.0, 0.0)), rows);
        let mut rows = IDENTITY_ROWS;
        (rows[0][0], rows[1][1], rows[2][2]) = (1.0, 2.0, 3.0);
        assert_rows(scale(DVec3::new(1.0, 2.0, 3.0)), rows);
    }

    #[test]
    fn rotation_is_right_handed() {
        // About +z by 90 degrees: x -> y; about +y: x -> -z.
        assert_maps(rotate(DVec3::Z, 90.0), DVec3::X, DVec3::Y);
        assert_maps(rotate(DVec3::Y, 90.0), DVec3::X, -DVec3::Z);
        // 120 degrees about the unit (1, 1, 1) permutes the axes.
        assert_maps(rotate(DVec3::ONE / 3f64.sqrt(), 120.0), DVec3::X, DVec3::Y);
        let r = rotate(DVec3::new(0.3, -0.5, 0.8).normalize(), 37.0);
        assert!((r * r.transpose()).abs_diff_eq(DMat4::IDENTITY, 1e-12), "orthogonal");
        assert!((r.determinant() - 1.0).abs() < 1e-12, "proper");
    }

    #[test]
    fn rotation_keeps_a_non_unit_axis_as_mitsuba_does() {
        // Mitsuba 3.9.1, `mi.ScalarTransform4d().rotate([0, 1, 1], 15).matrix`
        // (the rotation of its `hello.xml` scene's teapot).
        let mut rows = IDENTITY_ROWS;
        rows[0][..3].copy_from_slice(&[0.965925826, -0.258819045, 0.258819045]);
        rows[1][..3].copy_from_slice(&[0.258819045, 1.0, 0.034074174]);
        rows[2][..3].copy_from_slice(&[-0.258819045, 0.034074174, 1.0]);
        let m = rotate(DVec3::new(0.0, 1.0, 1.0), 15.0);
        for (r, row) in rows.iter().enumerate() {
            for (c, &want) in row.iter().enumerate() {
                assert!((m.row(r)[c] - want).abs() < 1e-9, "({r}, {c}): {} != {want}", m.row(r)[c]);
            }
        }
        // `rotate([0, 0, 5], 180)`: x -> -x, and z stretched by 1 + 2·24 = 49.
        let m = rotate(DVec3::new(0.0, 0.0, 5.0), 180.0);
        assert!((m.transform_point3(DVec3::Z) - 49.0 * DVec3::Z).length() < 1e-12);
        assert!((m.transform_point3(DVec3::X) + DVec3::X).length() < 1e-12);
    }

    #[test]
    fn matrix_rows_are_row_major() {
        let m = matrix_from_rows(&[1.0, 0.0, 0.0, 5.0, 0.0, 1.0, 0.0, 6.0, 0.0, 0.0, 1.0, 7.0, 0.0, 0.0, 0.0, 1.0]);
        let mut rows = IDENTITY_ROWS;
        (rows[0][3], rows[1][3], rows[2][3]) = (5.0, 6.0, 7.0);
        assert_rows(m.expect("16 numbers"), rows);
        let m = matrix_from_rows(&[0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]).expect("9 numbers");
        assert_maps(m, DVec3::X, DVec3::Y);
        assert_eq!(matrix_from_rows(&[1.0, 2.0, 3.0]), None);
    }

    #[test]
    fn look_at_matches_mitsuba() {
        let m = look_at(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, Some(DVec3::Y));
        // Columns (left, up, dir, origin).
        assert_rows(
            m.expect("valid"),
            [[-1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 5.0], [0.0, 0.0, 0.0, 1.0]],
        );
        // Without up, coordinate_system picks up = (1, 0, 0) for dir = +z.
        let m = look_at(DVec3::new(1.0, 2.0, 3.0), DVec3::new(1.0, 2.0, 4.0), None);
        assert_rows(
            m.expect("valid"),
            [[0.0, 1.0, 0.0, 1.0], [-1.0, 0.0, 0.0, 2.0], [0.0, 0.0, 1.0, 3.0], [0.0, 0.0, 0.0, 1.0]],
        );
        assert_eq!(look_at(DVec3::ONE, DVec3::ONE, None), Err(DegenerateLookAt::Coincide));
        assert_eq!(look_at(DVec3::ZERO, DVec3::Y, Some(DVec3::Y)), Err(DegenerateLookAt::UpParallel));
        assert_eq!(DegenerateLookAt::Coincide.to_string(), "origin and target coincide");
    }

    #[test]
    fn coordinate_system_is_orthonormal_and_treats_negative_zero_as_positive() {
        for n in [DVec3::Z, -DVec3::Z, DVec3::X, DVec3::new(0.3, -0.5, 0.8).normalize()] {
            let (s, t) = coordinate_system(n);
            assert!((s.length() - 1.0).abs() < 1e-12 && (t.length() - 1.0).abs() < 1e-12);
            assert!(s.dot(t).abs() < 1e-12 && s.dot(n).abs() < 1e-12 && t.dot(n).abs() < 1e-12);
            assert!((s.cross(t) - n).length() < 1e-12, "right-handed");
        }
        // n.z = -0 takes the branch of +0 (Frame::from_normal takes the other).
        assert_eq!(coordinate_system(DVec3::new(1.0, 0.0, -0.0)), coordinate_system(DVec3::X));
    }

    /// The loader's former formula, `mulsign` spelled out, against the shared
    /// basis: the same bits (multiplying by ±1 is exact and commutes with
    /// rounding, and `+` is commutative).
    #[test]
    fn coordinate_system_keeps_the_former_loader_bits() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..10_000 {
            let n = DVec3::new(next(), next(), next()).normalize();
            let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
            let a = -1.0 / (sign + n.z);
            let b = n.x * n.y * a;
            let former = (
                DVec3::new(n.x * n.x * a * sign + 1.0, b * sign, -n.x * sign),
                DVec3::new(b, n.y * n.y * a + sign, -n.y),
            );
            let (s, t) = coordinate_system(n);
            assert_eq!(s.to_array().map(f64::to_bits), former.0.to_array().map(f64::to_bits), "n = {n}");
            assert_eq!(t.to_array().map(f64::to_bits), former.1.to_array().map(f64::to_bits), "n = {n}");
        }
    }
}
