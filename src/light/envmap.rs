//! Mitsuba's `envmap` emitter: radiance arriving from infinity, read from a
//! latitude-longitude image.
//!
//! | Parameter          | Type      | Default  | Meaning                                   |
//! |--------------------|-----------|----------|-------------------------------------------|
//! | `filename`         | string    | —        | EXR or Radiance HDR (linear), PNG or JPEG (sRGB-decoded) |
//! | `scale`            | float     | 1        | factor on the radiance                    |
//! | `to_world`         | transform | identity | rotation from map space to the world      |
//! | `mis_compensation` | boolean   | false    | sample ∝ max(lum − mean lum, 0) (Karlík et al. 2019) |
//!
//! Negative and non-finite values in the file are set to 0 with a warning
//! naming the file and the count (a negative `rgb` radiance is an error; a
//! filtered EXR's tiny negative values are not worth refusing the map).
//!
//! In the OpenGL model the map's mean radiance is the global ambient.
//! Irradiance proxy (for light selection): π · scale · mean radiance, the
//! mean irradiance of a surface.
//!
//! # Orientation and lookup (Mitsuba 3.9.1, measured: compare/README.md)
//! A map-space unit direction d has
//! u = atan2(d.x, −d.z)/(2π) (mod 1), v = acos(d.y)/π,
//! so the image's top row is +y, u = 0 is −z, u = ¼ is +x. World directions
//! are taken to map space by the inverse of `to_world`.
//!
//! The radiance is the **bilinear** interpolation of a vertex grid: column i
//! sits at u = (i + ½)/W (wrapping: Mitsuba pads a copy of column 0 as
//! column W), row j at v = j/(H − 1) (row 0 exactly at +y, row H − 1 exactly
//! at −y). [`EnvMap::lookup`] follows Mitsuba's `eval_spectrum` operation for
//! operation.
//!
//! # Importance sampling
//! The cells of that vertex grid (W × (H − 1); cell (i, j) spans the columns
//! i, i + 1 and the rows j, j + 1) are chosen by a 2D piecewise-constant
//! distribution (marginal over rows, conditional over columns) with weight
//!
//! w_ij = mean luminance of the cell's four corners × Ω_ij,
//!
//! Ω_ij = (2π/W)(cos θ_j − cos θ_{j+1}) being the cell's solid angle, i.e.
//! ∝ luminance × sin θ integrated over the cell. Inside the cell the point
//! (x, t) — x the fraction of the cell in φ, t its fraction in **cos θ** —
//! has the bilinear density q(x, t) of the four corner luminances divided by
//! their mean ([`warp::sample_bilinear`]), and (φ, cos θ) has constant
//! Jacobian, so per steradian
//!
//! pdf(ω) = P(cell) · q(x, t) / Ω_cell ∝ bilerp(corner luminances)(x, t)
//!
//! — the one place where the square's measure becomes solid angle
//! ([`EnvMap::inv_cell_solid_angle`]). The density follows the bilinear
//! radiance itself (up to interpolating in cos θ rather than θ), as
//! Mitsuba's does; Mitsuba samples the bilinear density in (u, v) with θ
//! as the coordinate and divides by the Jacobian 2π² sin θ. With cos θ
//! instead the density stays finite at the poles, and a constant map has
//! exactly the `constant` emitter's 1/(4π) in every direction. (A density
//! constant inside each cell, as this module had first, costs 2.7% more
//! variance than the bilinear one on museum.exr for the unoccluded
//! integral of the radiance, and measured 2.9% more in teapot-museum at
//! max_depth 2 than Mitsuba.) Every cell with a non-zero corner has a
//! non-zero weight and q > 0 inside it, so light sampling covers every
//! direction where the radiance is non-zero.

use std::path::PathBuf;
use std::sync::Arc;

use glam::{DMat3, Mat3, Vec2, Vec3, Vec4};

use crate::diagnostic::Result as LoadResult;
use crate::geometry::{EmitterPoint, Shape, SurfaceInteraction};
use crate::io::image::read_image;
use crate::math::{luminance, safe_acos, Rgb, INV_PI, INV_TWO_PI, PI};
use crate::properties::Props;
use crate::sampling::{warp, Distribution2D};

use super::{channel_mean, EmitterHit, EmitterModel, EmitterSample, IrradianceProxy};

/// `scale`'s default.
const DEFAULT_SCALE: f64 = 1.0;
/// `mis_compensation`'s default.
const DEFAULT_MIS_COMPENSATION: bool = false;

/// The map data and its sampling distribution (shared, immutable).
#[derive(Debug)]
pub struct EnvMap {
    /// W: image columns.
    width: usize,
    /// H: image rows.
    height: usize,
    /// (W + 1) × H vertices, row-major from the top; column W repeats
    /// column 0. xyz: linear RGB; w: the luminance the sampling density
    /// interpolates inside a cell (after the MIS compensation, divided by the
    /// maximum), kept beside the radiance so that sampling a cell touches the
    /// cache lines its radiance lookup reads next.
    texels: Vec<Vec4>,
    to_world: Mat3,
    to_local: Mat3,
    /// Over the W × (H − 1) cells; None if the map is black.
    distribution: Option<Distribution2D>,
    /// cos θ_j = cos(π j/(H − 1)), j = 0..H.
    row_z: Vec<f32>,
    /// 1/Ω of a cell in row j: W / (2π (cos θ_j − cos θ_{j+1})).
    inv_cell_solid_angle: Vec<f32>,
    /// Mean radiance over the sphere.
    mean: Rgb,
}

/// Why a map cannot be used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EnvMapError {
    /// Mitsuba needs at least 2 × 3 pixels.
    TooSmall {
        /// Width.
        width: usize,
        /// Height.
        height: usize,
    },
}

impl std::fmt::Display for EnvMapError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EnvMapError::TooSmall { width, height } => {
                write!(f, "the image is {width}×{height} pixels; an environment map needs at least 2×3 (as in Mitsuba)")
            }
        }
    }
}

impl EnvMap {
    /// A map from `width` × `height` row-major linear texels (row 0 = +y)
    /// and the rotation `to_world` (orthonormal).
    pub fn new(
        width: usize,
        height: usize,
        pixels: &[Rgb],
        to_world: Mat3,
        mis_compensation: bool,
    ) -> Result<Self, EnvMapError> {
        if width < 2 || height < 3 {
            return Err(EnvMapError::TooSmall { width, height });
        }
        assert_eq!(pixels.len(), width * height);
        let stride = width + 1;
        let mut texels = Vec::with_capacity(stride * height);
        for row in pixels.chunks_exact(width) {
            texels.extend_from_slice(row);
            texels.push(row[0]);
        }
        let row_z: Vec<f32> = (0..height)
            .map(|j| {
                if j == height - 1 {
                    -1.0
                } else {
                    (std::f64::consts::PI * j as f64 / (height - 1) as f64).cos() as f32
                }
            })
            .collect();
        let cell_solid_angle: Vec<f64> = (0..height - 1)
            .map(|j| {
                let theta = |k: usize| std::f64::consts::PI * k as f64 / (height - 1) as f64;
                let dz = if j + 1 == height - 1 { theta(j).cos() + 1.0 } else { theta(j).cos() - theta(j + 1).cos() };
                2.0 * std::f64::consts::PI / width as f64 * dz
            })
            .collect();
        let inv_cell_solid_angle = cell_solid_angle.iter().map(|o| (1.0 / o) as f32).collect();

        // Mitsuba's MIS compensation: subtract the mean pixel luminance
        // (disabled when the map is nearly constant).
        let lum: Vec<f32> = texels.iter().map(|&t| luminance(t).max(0.0)).collect();
        let mut offset = 0.0f32;
        if mis_compensation {
            let (mut min, mut sum) = (f32::INFINITY, 0.0f64);
            for &t in pixels {
                let l = luminance(t);
                min = min.min(l);
                sum += l as f64;
            }
            offset = (sum / pixels.len() as f64) as f32;
            if offset - min <= 0.01 * offset {
                offset = 0.0;
            }
        }
        let mut vertex_weight: Vec<f32> = lum.iter().map(|&l| (l - offset).max(0.0)).collect();
        // Scaled to at most 1 (only ratios matter), so that the bilinear
        // warp's squares never overflow.
        let max_weight = vertex_weight.iter().fold(0.0f32, |m, &w| m.max(w));
        if max_weight > 0.0 && max_weight.is_finite() {
            vertex_weight.iter_mut().for_each(|w| *w /= max_weight);
        }
        let mut weights = Vec::with_capacity(width * (height - 1));
        let mut mean = glam::DVec3::ZERO;
        for (j, omega) in cell_solid_angle.iter().enumerate() {
            for i in 0..width {
                let corners = [j * stride + i, j * stride + i + 1, (j + 1) * stride + i, (j + 1) * stride + i + 1];
                let l: f32 = corners.iter().map(|&k| vertex_weight[k]).sum::<f32>() * 0.25;
                weights.push((l as f64 * omega) as f32);
                let rgb: glam::DVec3 = corners.iter().map(|&k| texels[k].as_dvec3()).sum::<glam::DVec3>() * 0.25;
                mean += rgb * *omega;
            }
        }
        let distribution = Distribution2D::new(&weights, width, height - 1);
        Ok(Self {
            width,
            height,
            texels: texels.iter().zip(&vertex_weight).map(|(t, &w)| t.extend(w)).collect(),
            to_world,
            to_local: to_world.transpose(),
            distribution,
            row_z,
            inv_cell_solid_angle,
            mean: (mean / (4.0 * std::f64::consts::PI)).as_vec3(),
        })
    }

    /// Image width W.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Image height H.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Mean radiance over the sphere (before `scale`).
    pub fn mean(&self) -> Rgb {
        self.mean
    }

    /// The density weights of cell (i, j)'s corners: [(i, j), (i + 1, j),
    /// (i, j + 1), (i + 1, j + 1)].
    #[inline]
    fn corner_weights(&self, i: usize, j: usize) -> [f32; 4] {
        let stride = self.width + 1;
        let k = j * stride + i;
        let t = &self.texels;
        [t[k].w, t[k + 1].w, t[k + stride].w, t[k + stride + 1].w]
    }

    /// ½ texel in u: the vertex columns sit at u = (i + ½)/W.
    #[inline]
    fn half_texel(&self) -> f32 {
        0.5 / self.width as f32
    }

    /// Mitsuba's `direction_to_uv` of a map-space unit direction. (−z is
    /// formed as 0 − z, so that z = ±0 gives +0 and the poles read u = 0, as
    /// Mitsuba's atan2 does; IEEE atan2(0, −0) would be π.)
    #[inline]
    pub fn direction_to_uv(d: Vec3) -> Vec2 {
        Vec2::new(d.x.atan2(0.0 - d.z) * INV_TWO_PI, safe_acos(d.y) * INV_PI)
    }

    /// Bilinear lookup at (u, v), as Mitsuba's `eval_spectrum`.
    #[inline]
    pub fn lookup(&self, uv: Vec2) -> Rgb {
        // Mitsuba also takes v − ⌊v⌋, but its acos never reaches π in f32
        // (−y reads the bottom row, measured); clamping gives that here.
        let mut u = uv.x - self.half_texel();
        u -= u.floor();
        let mut v = uv.y.clamp(0.0, 1.0);
        u *= self.width as f32;
        v *= (self.height - 1) as f32;
        let px = (u as usize).min(self.width - 1);
        let py = (v as usize).min(self.height - 2);
        let (w1x, w1y) = (u - px as f32, v - py as f32);
        let (w0x, w0y) = (1.0 - w1x, 1.0 - w1y);
        let stride = self.width + 1;
        let index = py * stride + px;
        let t = &self.texels;
        let v0 = t[index] * w0x + t[index + 1] * w1x;
        let v1 = t[index + stride] * w0x + t[index + stride + 1] * w1x;
        (v0 * w0y + v1 * w1y).truncate()
    }

    /// World direction → unit map-space direction.
    #[inline]
    fn local(&self, d: Vec3) -> Vec3 {
        (self.to_local * d).normalize_or_zero()
    }

    /// Radiance arriving from world direction `d` (before `scale`).
    #[inline]
    pub fn eval(&self, d: Vec3) -> Rgb {
        self.lookup(Self::direction_to_uv(self.local(d)))
    }

    /// A direction by importance: (world direction, radiance before `scale`,
    /// density per steradian). None for a black map.
    #[inline]
    pub fn sample(&self, u: Vec2) -> Option<(Vec3, Rgb, f32)> {
        let cell = self.distribution.as_ref()?.sample(u);
        let j = cell.row;
        let w = self.corner_weights(cell.column, j);
        let (offset, q) = if w[0] == w[1] && w[1] == w[2] && w[2] == w[3] {
            (cell.offset, 1.0)
        } else {
            warp::sample_bilinear(cell.offset, w)
        };
        let pdf = cell.probability * q * self.inv_cell_solid_angle[j];
        if !(pdf > 0.0) {
            return None;
        }
        let x = (cell.column as f32 + offset.x) / self.width as f32;
        let u_map = x + self.half_texel();
        let (z0, z1) = (self.row_z[j], self.row_z[j + 1]);
        let z = (z0 - (z0 - z1) * offset.y).clamp(-1.0, 1.0);
        let sin_theta = ((1.0 - z) * (1.0 + z)).max(0.0).sqrt();
        let (sin_phi, cos_phi) = (2.0 * PI * u_map).sin_cos();
        let local = Vec3::new(sin_phi * sin_theta, z, -cos_phi * sin_theta);
        let radiance = self.lookup(Vec2::new(u_map, safe_acos(z) * INV_PI));
        Some((self.to_world * local, radiance, pdf))
    }

    /// Density per steradian with which [`Self::sample`] returns world
    /// direction `d`: P(cell) · q(x, t) / Ω_cell.
    #[inline]
    pub fn pdf(&self, d: Vec3) -> f32 {
        let Some(distribution) = &self.distribution else { return 0.0 };
        let l = self.local(d);
        let mut x = l.x.atan2(0.0 - l.z) * INV_TWO_PI - self.half_texel();
        x -= x.floor();
        let xw = x * self.width as f32;
        let i = (xw as usize).min(self.width - 1);
        let z = l.y.clamp(-1.0, 1.0);
        let rows = self.height - 1;
        let mut j = ((safe_acos(z) * INV_PI * rows as f32) as usize).min(rows - 1);
        // Agree with the cos θ intervals the sampler uses, also at rounding.
        while j > 0 && z > self.row_z[j] {
            j -= 1;
        }
        while j + 1 < rows && z < self.row_z[j + 1] {
            j += 1;
        }
        let w = self.corner_weights(i, j);
        let q = if w[0] == w[1] && w[1] == w[2] && w[2] == w[3] {
            1.0
        } else {
            let (z0, z1) = (self.row_z[j], self.row_z[j + 1]);
            let offset = Vec2::new((xw - i as f32).clamp(0.0, 1.0), ((z0 - z) / (z0 - z1)).clamp(0.0, 1.0));
            warp::bilinear_pdf(offset, w)
        };
        distribution.probability(i, j) * q * self.inv_cell_solid_angle[j]
    }
}

/// The emitter: shared map data and the `scale` factor.
#[derive(Clone, Debug)]
pub struct EnvMapLight {
    /// The map.
    pub map: Arc<EnvMap>,
    /// Factor on the radiance.
    pub scale: f32,
}

impl EnvMapLight {
    /// Reads the parameters and the map. `image_file` resolves the required
    /// `filename` parameter to (path, filename as given), with the loader's
    /// search paths and messages. Negative and non-finite values of the map
    /// are radiance no emitter has (a negative `rgb` radiance is refused):
    /// they are set to 0, with the warning returned, naming the file and
    /// the count (filtered EXRs hold tiny negative values).
    pub fn from_props(
        props: &Props,
        image_file: impl FnOnce(&Props) -> LoadResult<(PathBuf, String)>,
    ) -> LoadResult<(Self, Option<crate::diagnostic::Diagnostic>)> {
        let scale = props.float("scale", DEFAULT_SCALE)?;
        if !(scale >= 0.0) {
            return Err(props.error(format!("'scale' must be non-negative, got {scale}")));
        }
        let m3 = DMat3::from_mat4(props.transform("to_world")?);
        let gram = m3.transpose() * m3;
        if !gram.abs_diff_eq(DMat3::IDENTITY, 1e-5) {
            return Err(props.error(
                "'to_world' of an envmap must be a rotation (no scale or shear: directions are not renormalised)",
            ));
        }
        let mis_compensation = props.boolean("mis_compensation", DEFAULT_MIS_COMPENSATION)?;
        let (path, filename) = image_file(props)?;
        let mut image = read_image(&path, true)
            .map_err(|e| props.error(format!("environment map '{filename}' ({}): {e}", path.display())))?;
        let warning = image.clamp_invalid(true).describe().map(|found| {
            props.error(format!("environment map '{filename}' ({}): {found} (radiance is ≥ 0)", path.display()))
        });
        let map = EnvMap::new(image.width, image.height, &image.to_rgb(), m3.as_mat3(), mis_compensation)
            .map_err(|e| props.error(format!("environment map '{filename}': {e}")))?;
        Ok((Self { map: Arc::new(map), scale: scale as f32 }, warning))
    }
}

impl EmitterModel for EnvMapLight {
    const DELTA: bool = false;
    const ENVIRONMENT: bool = true;

    /// Samples a direction from `si` by importance ([`EnvMap::sample`]).
    #[inline]
    fn sample(&self, _shapes: &[Shape], si: &SurfaceInteraction, u: Vec2) -> Option<EmitterSample> {
        let (wi, radiance, pdf) = self.map.sample(u)?;
        Some(EmitterSample {
            wi,
            radiance: radiance * self.scale,
            pdf,
            delta: false,
            shadow_ray: si.spawn_ray_infinite(wi),
        })
    }

    fn scale(&mut self, k: f32) {
        self.scale *= k;
    }

    /// Density per steradian of sampling `point.direction` ([`EnvMap::pdf`]).
    #[inline]
    fn pdf(&self, _shapes: &[Shape], _reference: Vec3, point: &EmitterPoint) -> f32 {
        self.map.pdf(point.direction)
    }

    /// Radiance arriving along an escaping ray, times `scale`.
    #[inline]
    fn eval(&self, _shapes: &[Shape], hit: &EmitterHit) -> Rgb {
        match hit {
            EmitterHit::Escaped(d) => self.map.eval(*d) * self.scale,
            EmitterHit::Surface(_) => Rgb::ZERO,
        }
    }

    fn irradiance_proxy(&self, _shapes: &[Shape]) -> IrradianceProxy {
        IrradianceProxy::Infinite { irradiance: PI * self.scale * channel_mean(self.map.mean()), direction: None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::chi2::{chi2_test_directions, sidak};

    /// W × H texels with value `f(column, row)`.
    fn map(w: usize, h: usize, f: impl Fn(usize, usize) -> Rgb) -> EnvMap {
        let pixels: Vec<Rgb> = (0..w * h).map(|k| f(k % w, k / w)).collect();
        EnvMap::new(w, h, &pixels, Mat3::IDENTITY, false).unwrap()
    }

    fn direction(theta: f32, phi: f32) -> Vec3 {
        Vec3::new(phi.sin() * theta.sin(), theta.cos(), -phi.cos() * theta.sin())
    }

    #[test]
    fn orientation_and_vertex_grid() {
        // R = column + 1, G = row + 1.
        let (w, h) = (8, 5);
        let m = map(w, h, |x, y| Rgb::new(x as f32 + 1.0, y as f32 + 1.0, 0.0));
        let close = |a: Rgb, b: Rgb| (a - b).abs().max_element() < 1e-4;
        assert!(close(m.eval(Vec3::Y), Rgb::new(m.eval(Vec3::Y).x, 1.0, 0.0)), "top row is +y");
        assert!((m.eval(-Vec3::Y).y - 5.0).abs() < 1e-4, "bottom row is −y");
        // Column i at u = (i + ½)/W, rows at v = j/(H − 1).
        for i in 0..w {
            for j in 0..h {
                let d = direction(PI * j as f32 / (h - 1) as f32, 2.0 * PI * (i as f32 + 0.5) / w as f32);
                if j == 0 || j == h - 1 {
                    continue; // the poles: every column meets there
                }
                assert!(close(m.eval(d), Rgb::new(i as f32 + 1.0, j as f32 + 1.0, 0.0)), "{i} {j}: {}", m.eval(d));
            }
        }
        // u = 0 (−z): halfway between the last and the first column.
        assert!((m.eval(-Vec3::Z).x - 4.5).abs() < 1e-4);
        assert!((m.eval(Vec3::X).x - (0.25 * w as f32 - 0.5 + 1.0)).abs() < 1e-4, "+x is u = ¼");
    }

    #[test]
    fn constant_map_has_the_constant_emitters_density() {
        let m = map(16, 9, |_, _| Rgb::splat(2.0));
        let uniform = crate::sampling::warp::uniform_sphere_pdf();
        for k in 0..500 {
            let u = Vec2::new((k as f32 * 0.618034) % 1.0, (k as f32 * 0.414214 + 0.01) % 1.0);
            let (d, radiance, pdf) = m.sample(u).unwrap();
            assert!((pdf / uniform - 1.0).abs() < 1e-4, "{pdf}");
            assert!((m.pdf(d) / uniform - 1.0).abs() < 1e-4, "{}", m.pdf(d));
            assert!((radiance - Rgb::splat(2.0)).abs().max_element() < 1e-6);
            assert!((m.eval(d) - Rgb::splat(2.0)).abs().max_element() < 1e-6);
        }
        assert!((m.mean() - Rgb::splat(2.0)).abs().max_element() < 1e-5);
    }

    #[test]
    fn sampling_matches_its_density() {
        // A dim map with one bright pixel, and a smooth gradient, both rotated.
        let bright =
            |x: usize, y: usize| if (x, y) == (5, 3) { Rgb::new(500.0, 200.0, 50.0) } else { Rgb::splat(0.05) };
        let rotation = Mat3::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalize(), 0.7);
        let maps = [
            EnvMap::new(12, 7, &(0..84).map(|k| bright(k % 12, k / 12)).collect::<Vec<_>>(), rotation, false).unwrap(),
            map(32, 17, |x, y| Rgb::splat(0.1 + (x * y) as f32 + if y == 0 { 50.0 } else { 0.0 })),
            EnvMap::new(12, 7, &(0..84).map(|k| bright(k % 12, k / 12)).collect::<Vec<_>>(), Mat3::IDENTITY, true)
                .unwrap(),
        ];
        let alpha = sidak(1e-3, maps.len());
        for (n, m) in maps.iter().enumerate() {
            let r = chi2_test_directions(|u| m.sample(u).map(|s| s.0), |d| m.pdf(d) as f64, 500_000, (51, 101), 24, 7);
            eprintln!("map {n}: p = {:.3}, ∫ pdf = {:.6}", r.p_value, r.pdf_integral);
            assert!(r.p_value > alpha, "map {n}: {r:?}");
            assert!((r.pdf_integral - 1.0).abs() < 2e-3, "map {n}: ∫pdf = {}", r.pdf_integral);
            // (k = 0 would give u.x = 0, a cell edge, where the pdf may
            // legitimately read the neighbouring cell.)
            for k in 1..200 {
                let u = Vec2::new((k as f32 * 0.7548777) % 1.0, (k as f32 * 0.5698403 + 0.003) % 1.0);
                let (d, radiance, pdf) = m.sample(u).unwrap();
                assert!((d.length() - 1.0).abs() < 1e-5);
                assert!((m.pdf(d) / pdf - 1.0).abs() < 1e-3, "map {n}: {} vs {pdf}", m.pdf(d));
                assert!((radiance - m.eval(d)).abs().max_element() <= 1e-3 * radiance.max_element().max(1.0));
            }
        }
    }

    #[test]
    fn too_small_and_black_maps() {
        assert_eq!(
            EnvMap::new(1, 3, &[Rgb::ONE; 3], Mat3::IDENTITY, false).unwrap_err(),
            EnvMapError::TooSmall { width: 1, height: 3 }
        );
        let black = map(4, 3, |_, _| Rgb::ZERO);
        assert!(black.sample(Vec2::splat(0.5)).is_none());
        assert_eq!(black.pdf(Vec3::Y), 0.0);
    }

    #[test]
    fn light_scales_the_map_and_its_parameters_are_checked() {
        let light = EnvMapLight { map: Arc::new(map(4, 3, |_, _| Rgb::splat(2.0))), scale: 0.5 };
        assert!((light.eval(&[], &EmitterHit::Escaped(Vec3::X)) - Rgb::ONE).abs().max_element() < 1e-6);
        let s = light.sample(&[], &crate::light::tests::interaction_at(Vec3::ZERO, Vec3::Z), Vec2::splat(0.3)).unwrap();
        assert!((s.radiance - Rgb::ONE).abs().max_element() < 1e-6);
        let point = EmitterPoint::escaped(s.wi);
        assert!((light.pdf(&[], Vec3::ZERO, &point) / s.pdf - 1.0).abs() < 1e-4);
        let unreachable = |_: &Props| -> LoadResult<(PathBuf, String)> { panic!("read after the checks") };
        for (xml, message) in [
            (r#"<float name="scale" value="-1"/>"#, "'scale' must be non-negative, got -1"),
            (r#"<transform name="to_world"><scale value="2"/></transform>"#, "must be a rotation"),
        ] {
            let text = format!(r#"<emitter type="envmap">{xml}</emitter>"#);
            let e = crate::properties::with_props(&text, |p| EnvMapLight::from_props(p, unreachable).map(|_| ()))
                .unwrap_err();
            assert!(e.to_string().contains(message), "{e}");
        }
    }
}
