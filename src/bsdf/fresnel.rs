//! Fresnel equations and the mirror and refraction directions, as Mitsuba 3
//! computes them (include/mitsuba/render/fresnel.h), in the local shading
//! frame (z the normal).
//!
//! # Dielectric interface (real relative index η = η_int / η_ext)
//! With cos θi signed (negative from inside), η_it = η outside and 1/η
//! inside, η_ti = 1/η_it, Snell's law gives cos²θt = 1 − (1 − cos²θi)·η_ti²
//! (negative: total internal reflection), and the unpolarised reflectance is
//!
//! F = ½(a_s² + a_p²),  a_s = (|cos θi| − η_it|cos θt|) / (|cos θi| + η_it|cos θt|),
//!                      a_p = (η_it|cos θi| − |cos θt|) / (η_it|cos θi| + |cos θt|),
//!
//! F = 1 under total internal reflection, F = 0 for η = 1 (index matched)
//! and F = 1 at cos θi = 0 otherwise.
//!
//! # Conductor interface (complex index η + iκ, from outside)
//! Moeller's form ("Optics", 1988) of the unpolarised reflectance, with
//! t = η² − κ² − sin²θi, a²+b² = √(t² + 4η²κ²), a = √(½(a²+b² + t)):
//!
//! R_s = (a²+b² + cos²θi − 2a cos θi) / (a²+b² + cos²θi + 2a cos θi),
//! R_p = R_s · (a²+b²·cos²θi + sin⁴θi − 2a cos θi sin²θi) / (… + …),
//! F = ½(R_s + R_p).

use glam::Vec3;

use crate::math::Rgb;

/// The result of [`fresnel_dielectric`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DielectricFresnel {
    /// Unpolarised reflectance F ∈ [0, 1].
    pub reflectance: f32,
    /// cos θt of the transmitted direction, signed opposite to cos θi (0
    /// under total internal reflection).
    pub cos_theta_t: f32,
    /// Relative index in the direction of travel (η outside, 1/η inside).
    pub eta_it: f32,
    /// 1 / `eta_it`: the factor on the x and y of the refracted direction.
    pub eta_ti: f32,
}

/// Fresnel reflectance of a dielectric interface of relative index `eta`
/// (η > 1: the normal points to the less dense side) for a direction with
/// signed cosine `cos_theta_i` (module docs).
#[inline]
pub fn fresnel_dielectric(cos_theta_i: f32, eta: f32) -> DielectricFresnel {
    let outside = cos_theta_i >= 0.0;
    let (eta_it, eta_ti) = if outside { (eta, 1.0 / eta) } else { (1.0 / eta, eta) };
    let cos_theta_t_sqr = 1.0 - (1.0 - cos_theta_i * cos_theta_i) * (eta_ti * eta_ti);
    let cos_i = cos_theta_i.abs();
    let cos_t = cos_theta_t_sqr.max(0.0).sqrt();
    let reflectance = if eta == 1.0 {
        0.0
    } else if cos_i == 0.0 {
        1.0
    } else {
        let a_s = (cos_i - eta_it * cos_t) / (cos_i + eta_it * cos_t);
        let a_p = (eta_it * cos_i - cos_t) / (eta_it * cos_i + cos_t);
        0.5 * (a_s * a_s + a_p * a_p)
    };
    // The transmitted direction lies on the other side.
    let cos_theta_t = if cos_theta_i >= 0.0 { -cos_t } else { cos_t };
    DielectricFresnel { reflectance, cos_theta_t, eta_it, eta_ti }
}

/// Unpolarised Fresnel reflectance of a conductor of complex index
/// `eta` + i·`k` per channel, for `cos_theta_i` ≥ 0 (module docs).
#[inline]
pub fn fresnel_conductor(cos_theta_i: f32, eta: Rgb, k: Rgb) -> Rgb {
    let c2 = cos_theta_i * cos_theta_i;
    let s2 = 1.0 - c2;
    let s4 = s2 * s2;
    let t = eta * eta - k * k - Rgb::splat(s2);
    let a2b2 = (t * t + 4.0 * k * k * eta * eta).max(Rgb::ZERO).powf(0.5);
    let a = (0.5 * (a2b2 + t)).max(Rgb::ZERO).powf(0.5);
    let term1 = a2b2 + Rgb::splat(c2);
    let term2 = 2.0 * cos_theta_i * a;
    let r_s = (term1 - term2) / (term1 + term2);
    let term3 = a2b2 * c2 + Rgb::splat(s4);
    let term4 = term2 * s2;
    let r_p = r_s * (term3 - term4) / (term3 + term4);
    0.5 * (r_s + r_p)
}

/// The mirror direction of `wi` about the normal z: (−x, −y, z).
#[inline]
pub fn reflect(wi: Vec3) -> Vec3 {
    Vec3::new(-wi.x, -wi.y, wi.z)
}

/// The mirror direction of `wi` about the unit normal `m`: 2(wi·m)m − wi.
#[inline]
pub fn reflect_about(wi: Vec3, m: Vec3) -> Vec3 {
    m * (2.0 * wi.dot(m)) - wi
}

/// The refracted direction of `wi` through the interface with normal z,
/// from [`fresnel_dielectric`]'s `cos_theta_t` and `eta_ti`:
/// (−η_ti·x, −η_ti·y, cos θt).
#[inline]
pub fn refract(wi: Vec3, cos_theta_t: f32, eta_ti: f32) -> Vec3 {
    Vec3::new(-eta_ti * wi.x, -eta_ti * wi.y, cos_theta_t)
}

/// The refracted direction of `wi` through a microfacet of unit normal `m`:
/// m·((wi·m)·η_ti + cos θt) − η_ti·wi.
#[inline]
pub fn refract_about(wi: Vec3, m: Vec3, cos_theta_t: f32, eta_ti: f32) -> Vec3 {
    m * (wi.dot(m) * eta_ti + cos_theta_t) - wi * eta_ti
}

/// Mitsuba's fit of the diffuse Fresnel reflectance F_dr(η), the fraction
/// of uniform diffuse illumination a dielectric boundary reflects: Egan and
/// Hilgeman (1973) for η < 1, d'Eon and Irving (2011) in 1/η otherwise
/// (relative error below 0.2% for η in [1, 10]).
#[inline]
pub fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    let inv_eta = 1.0 / eta;
    if eta < 1.0 {
        0.0636 * inv_eta + eta * (eta * -1.4399 + 0.7099) + 0.6681
    } else {
        // Horner's scheme in 1/η of 0.919317 − 3.4793/η + 6.75335/η² − …
        let coefficients = [0.919317f32, -3.4793, 6.75335, -7.80989, 4.98554, -1.36881];
        coefficients.iter().rev().fold(0.0, |acc, &c| acc * inv_eta + c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dielectric reflectance at normal incidence is ((η−1)/(η+1))²,
    /// the same from both sides, and 1 beyond the critical angle inside.
    #[test]
    fn dielectric_normal_incidence_and_total_internal_reflection() {
        let eta = 1.5f32;
        let f0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
        let out = fresnel_dielectric(1.0, eta);
        assert!((out.reflectance - f0).abs() < 1e-7);
        assert_eq!((out.cos_theta_t, out.eta_it, out.eta_ti), (-1.0, eta, 1.0 / eta));
        let inside = fresnel_dielectric(-1.0, eta);
        assert!((inside.reflectance - f0).abs() < 1e-7);
        assert_eq!(inside.cos_theta_t, 1.0);
        // Critical angle: sin θc = 1/η.
        let critical = (1.0 - 1.0 / (eta * eta)).sqrt();
        assert_eq!(fresnel_dielectric(-(critical - 1e-3), eta).reflectance, 1.0);
        assert!(fresnel_dielectric(-(critical + 1e-3), eta).reflectance < 1.0);
        assert_eq!(fresnel_dielectric(0.3, 1.0).reflectance, 0.0);
        assert_eq!(fresnel_dielectric(0.0, 1.5).reflectance, 1.0);
    }

    /// Snell's law: the refracted direction is a unit vector with
    /// η_i sin θi = η_t sin θt, on the other side; reflect/refract about
    /// the normal z equal the general forms with m = z.
    #[test]
    fn refraction_obeys_snell() {
        for (cos_i, eta) in [(0.8f32, 1.5f32), (-0.9, 1.5), (0.3, 1.33), (-0.95, 2.4)] {
            let sin_i = (1.0 - cos_i * cos_i).sqrt();
            let wi = Vec3::new(sin_i * 0.6, sin_i * 0.8, cos_i);
            let f = fresnel_dielectric(cos_i, eta);
            let wt = refract(wi, f.cos_theta_t, f.eta_ti);
            assert!((wt.length() - 1.0).abs() < 1e-6);
            assert!(wt.z * wi.z < 0.0);
            let sin_t = (1.0 - wt.z * wt.z).sqrt();
            assert!((sin_i - f.eta_it * sin_t).abs() < 1e-6, "{cos_i} {eta}");
            assert!((refract_about(wi, Vec3::Z, f.cos_theta_t, f.eta_ti) - wt).length() < 1e-6);
            assert!((reflect_about(wi, Vec3::Z) - reflect(wi)).length() < 1e-6);
        }
    }

    /// A conductor with κ = 0 is a dielectric; κ → ∞ is a perfect mirror;
    /// grazing incidence reflects everything.
    #[test]
    fn conductor_limits() {
        for cos in [1.0f32, 0.7, 0.2] {
            let dielectric = fresnel_dielectric(cos, 1.7).reflectance;
            let conductor = fresnel_conductor(cos, Rgb::splat(1.7), Rgb::ZERO);
            assert!((conductor.x - dielectric).abs() < 1e-5, "{cos}: {conductor} {dielectric}");
            assert!(fresnel_conductor(cos, Rgb::splat(0.2), Rgb::splat(1e4)).x > 0.999);
        }
        assert!((fresnel_conductor(0.0, Rgb::splat(0.2), Rgb::splat(3.0)).x - 1.0).abs() < 1e-6);
        // Gold at normal incidence: ((η−1)² + κ²) / ((η+1)² + κ²).
        let (eta, k) = (0.18f32, 3.4f32);
        let f0 = ((eta - 1.0).powi(2) + k * k) / ((eta + 1.0).powi(2) + k * k);
        assert!((fresnel_conductor(1.0, Rgb::splat(eta), Rgb::splat(k)).x - f0).abs() < 1e-6);
    }

    /// F_dr against a numerical integral 2∫F(cos θ) cos θ sin θ dθ.
    #[test]
    fn diffuse_reflectance_matches_the_integral() {
        for eta in [1.2f32, 1.5, 2.0, 1.0 / 1.5] {
            let n = 20000;
            let integral: f64 = (0..n)
                .map(|i| {
                    let cos = (i as f64 + 0.5) / n as f64;
                    2.0 * fresnel_dielectric(cos as f32, eta).reflectance as f64 * cos / n as f64
                })
                .sum();
            let fit = fresnel_diffuse_reflectance(eta) as f64;
            assert!((fit - integral).abs() < 0.01 * integral.max(0.05), "{eta}: {fit} vs {integral}");
        }
    }
}
