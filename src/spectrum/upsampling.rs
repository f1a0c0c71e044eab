//! RGB → spectrum upsampling at render time: Jakob and Hanika's sigmoid
//! polynomials ("A Low-Dimensional Function Space for Efficient Spectral
//! Upsampling", Eurographics 2019), read from penumbra's own coefficient
//! table ([`srgb_table`], made by [`super::upsampling_fit`]).
//!
//! # The spectrum of an RGB colour
//!
//! A reflectance colour c ∈ [0, 1]³ (linear sRGB) becomes the smooth
//! spectrum ([`SigmoidPolynomial::eval`])
//!
//! ```text
//! s(λ) = S(c₀ λ² + c₁ λ + c₂),    S(x) = 1/2 + x / (2 √(1 + x²)),   λ in nm
//! ```
//!
//! bounded in (0, 1) at every wavelength, whose colour under D65 (the film's
//! projection, [`super::tristimulus`]) is c. The coefficients come from a
//! table over RGB space parameterized as the paper's: the index m of the
//! largest component (3 slabs), its value z = c_m (the "scale", on a
//! non-uniform axis z_k = smoothstep(smoothstep(k/(n−1))) that is dense near
//! 0 and 1, where spectra change fastest) and the two ratios
//! x = c_{m+1}/z, y = c_{m+2}/z ∈ [0, 1] (indices mod 3) on uniform axes of
//! n nodes. [`RgbUpsamplingTable::fetch`] interpolates the coefficients
//! trilinearly between the 8 nodes around (x, y, z), as Mitsuba's
//! `rgb2spec_fetch` does (Mitsuba 3.9.1 `ext/rgb2spec/rgb2spec.c`, used by
//! `srgb_model_fetch` in `src/render/srgb.cpp`).
//!
//! The largest component's index is the last one among ties, as in
//! Mitsuba. The colour is first clamped to [0, 1]³ (Mitsuba extrapolates
//! the table for an unbounded colour above 1, see [`super::SrgbSpectrum`]).
//! A **grey** c = (v, v, v) gets the constant spectrum v exactly (c₀ = c₁ =
//! 0, c₂ = S⁻¹(v), ±∞ for v = 0 or 1), as Mitsuba's lookup gives (checked
//! in `scalar_spectral`: 0.5 → (0, 0, 0), 0.9 → (0, 0, 1.33333)), so that
//! every wavelength sees the same albedo in a furnace; black is 0.
//!
//! # Emission
//!
//! An RGB emission (and the `d65` spectrum with a `color`) is, as in
//! Mitsuba's `d65` plugin, the upsampled *shape* times the D65 illuminant:
//! with f = 2 max(c) (the colour scaled so its largest component is ½, which
//! "generally yields a fairly smooth spectrum"),
//!
//! ```text
//! L(λ) = f · s_{c/f}(λ) · D65(λ)
//! ```
//!
//! ([`upsampled_emission`]); white (1, 1, 1) is exactly D65 (grey ½ is the
//! constant ½), so it renders as RGB white ([`super::tristimulus`]).
//!
//! # The table file
//!
//! `src/spectrum/data/srgb-upsampling.coeff`, little-endian: the 8 bytes
//! `PNSRGB2S`, the resolution n (u32), the n scale nodes z_k (f32), then the
//! coefficients (c₀, c₁, c₂) as f32 for slab m, scale index k, y index j, x
//! index i, in that nesting order (i fastest). Its provenance (command,
//! resolution, iterations, residuals) is `src/spectrum/data/README.md`.

use std::sync::OnceLock;

use super::cie_d65;

/// The 8 bytes a table file starts with.
pub const TABLE_MAGIC: &[u8; 8] = b"PNSRGB2S";

/// penumbra's committed sRGB upsampling table, as bytes (format in the
/// [module documentation](self)).
static SRGB_TABLE_BYTES: &[u8] = include_bytes!("data/srgb-upsampling.coeff");

/// The sigmoid S(x) = 1/2 + x / (2 √(1 + x²)), mapping ℝ onto (0, 1)
/// (S(±∞) = 1 or 0).
#[inline]
pub fn sigmoid(x: f64) -> f64 {
    if x.is_infinite() {
        return if x > 0.0 { 1.0 } else { 0.0 };
    }
    0.5 + x / (2.0 * (1.0 + x * x).sqrt())
}

/// S⁻¹(y) = (y − ½) / √(y (1 − y)) for y ∈ [0, 1] (±∞ at the ends).
pub fn inverse_sigmoid(y: f64) -> f64 {
    if y <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if y >= 1.0 {
        return f64::INFINITY;
    }
    (y - 0.5) / (y * (1.0 - y)).sqrt()
}

/// A spectrum S(c₀ λ² + c₁ λ + c₂), λ in nm (see the [module
/// documentation](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SigmoidPolynomial {
    /// (c₀, c₁, c₂): the coefficients of λ², λ, 1.
    pub coefficients: [f32; 3],
}

impl SigmoidPolynomial {
    /// The constant spectrum `value` ∈ [0, 1].
    pub fn constant(value: f64) -> Self {
        Self { coefficients: [0.0, 0.0, inverse_sigmoid(value) as f32] }
    }

    /// s(λ) as Mitsuba's `srgb_model_eval` computes it in `f32`: x =
    /// (c₀ λ + c₁) λ + c₂ with fused multiply-adds, then
    /// max(0, ½ x / √(x² + 1) + ½); an infinite c₂ gives 0 or 1.
    #[inline]
    pub fn eval(&self, wavelength: f32) -> f32 {
        let [c0, c1, c2] = self.coefficients;
        if c2.is_infinite() {
            return if c2 > 0.0 { 1.0 } else { 0.0 };
        }
        let x = c0.mul_add(wavelength, c1).mul_add(wavelength, c2);
        (0.5 * x / x.mul_add(x, 1.0).sqrt() + 0.5).max(0.0)
    }
}

/// A coefficient table over RGB space (format and parameterization in the
/// [module documentation](self)).
#[derive(Clone, Debug, PartialEq)]
pub struct RgbUpsamplingTable {
    resolution: usize,
    scale: Vec<f32>,
    /// 3 · n³ · 3 values: slab, k, j, i, coefficient.
    coefficients: Vec<f32>,
}

/// The scale axis z_k = smoothstep(smoothstep(k / (n − 1))), k = 0 … n−1,
/// smoothstep(t) = t² (3 − 2t).
pub fn scale_axis(resolution: usize) -> Vec<f64> {
    let smoothstep = |t: f64| t * t * (3.0 - 2.0 * t);
    (0..resolution).map(|k| smoothstep(smoothstep(k as f64 / (resolution - 1) as f64))).collect()
}

impl RgbUpsamplingTable {
    /// A table of `resolution` nodes per axis from its coefficients (slab,
    /// k, j, i order, three per node) and [`scale_axis`]. Errors unless
    /// resolution ≥ 2 and the count is 3 · n³ · 3.
    pub fn new(resolution: usize, coefficients: Vec<f32>) -> Result<Self, String> {
        if resolution < 2 {
            return Err(format!("an upsampling table needs at least 2 nodes per axis, got {resolution}"));
        }
        let expected = 9 * resolution.pow(3);
        if coefficients.len() != expected {
            return Err(format!(
                "{} coefficients for resolution {resolution}, expected {expected}",
                coefficients.len()
            ));
        }
        let scale = scale_axis(resolution).into_iter().map(|z| z as f32).collect();
        Ok(Self { resolution, scale, coefficients })
    }

    /// Reads the file format of the [module documentation](self).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        let header = TABLE_MAGIC.len() + 4;
        if bytes.len() < header || &bytes[..TABLE_MAGIC.len()] != TABLE_MAGIC {
            return Err("not a penumbra upsampling table (no PNSRGB2S header)".into());
        }
        let mut word = [0u8; 4];
        word.copy_from_slice(&bytes[TABLE_MAGIC.len()..header]);
        let resolution = u32::from_le_bytes(word) as usize;
        let floats: Vec<f32> =
            bytes[header..].chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        if floats.len() < resolution || !(bytes.len() - header).is_multiple_of(4) {
            return Err(format!("truncated upsampling table ({} bytes)", bytes.len()));
        }
        let (scale, coefficients) = floats.split_at(resolution);
        let table = Self::new(resolution, coefficients.to_vec())?;
        if table.scale != scale {
            return Err("the table's scale axis is not smoothstep(smoothstep(k/(n-1)))".into());
        }
        Ok(table)
    }

    /// The file format of the [module documentation](self).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut bytes = TABLE_MAGIC.to_vec();
        bytes.extend_from_slice(&(self.resolution as u32).to_le_bytes());
        for v in self.scale.iter().chain(&self.coefficients) {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes
    }

    /// Nodes per axis.
    pub fn resolution(&self) -> usize {
        self.resolution
    }

    /// The coefficients stored at node (slab `m`, scale `k`, ratio indices
    /// `j` (y), `i` (x)).
    pub fn node(&self, m: usize, k: usize, j: usize, i: usize) -> [f32; 3] {
        let n = self.resolution;
        let at = 3 * (((m * n + k) * n + j) * n + i);
        [self.coefficients[at], self.coefficients[at + 1], self.coefficients[at + 2]]
    }

    /// The spectrum of the reflectance colour `rgb` (see the [module
    /// documentation](self)): clamped to [0, 1]³, greys exact, otherwise the
    /// trilinear interpolation of the table's coefficients.
    pub fn fetch(&self, rgb: [f32; 3]) -> SigmoidPolynomial {
        let c = rgb.map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) });
        if c[0] == c[1] && c[1] == c[2] {
            return SigmoidPolynomial::constant(f64::from(c[0]));
        }
        let mut m = 0;
        for k in 1..3 {
            if c[k] >= c[m] {
                m = k;
            }
        }
        let n = self.resolution;
        let last = (n - 1) as f32;
        let z = c[m];
        let to_ratio = last / z;
        let x = c[(m + 1) % 3] * to_ratio;
        let y = c[(m + 2) % 3] * to_ratio;
        let xi = (x as usize).min(n - 2);
        let yi = (y as usize).min(n - 2);
        let zi = self.scale.partition_point(|&s| s <= z).saturating_sub(1).min(n - 2);
        let dx = x - xi as f32;
        let dy = y - yi as f32;
        let dz = (z - self.scale[zi]) / (self.scale[zi + 1] - self.scale[zi]);
        let lerp = |a: [f32; 3], b: [f32; 3], t: f32| std::array::from_fn(|q| (1.0 - t) * a[q] + t * b[q]);
        let corner = |dk: usize, dj: usize, di: usize| self.node(m, zi + dk, yi + dj, xi + di);
        let mix_x = |dk, dj| lerp(corner(dk, dj, 0), corner(dk, dj, 1), dx);
        let mix_y = |dk| lerp(mix_x(dk, 0), mix_x(dk, 1), dy);
        SigmoidPolynomial { coefficients: lerp(mix_y(0), mix_y(1), dz) }
    }
}

/// penumbra's sRGB table, read once from the committed file.
pub fn srgb_table() -> &'static RgbUpsamplingTable {
    static TABLE: OnceLock<RgbUpsamplingTable> = OnceLock::new();
    TABLE.get_or_init(|| match RgbUpsamplingTable::from_bytes(SRGB_TABLE_BYTES) {
        Ok(table) => table,
        // The committed file is checked by the tests below; a broken build
        // artefact is not input.
        Err(message) => unreachable!("the committed upsampling table is invalid: {message}"),
    })
}

/// An upsampled RGB emission (see the [module documentation](self)): the
/// factor f = 2 max(c) and the shape of c / f; L(λ) = f · shape(λ) · D65(λ)
/// ([`UpsampledEmission::eval`]). Black has f = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpsampledEmission {
    /// f = 2 max(c).
    pub factor: f32,
    /// The spectrum of c / f (largest component ½).
    pub shape: SigmoidPolynomial,
}

/// The emission spectrum of the linear sRGB radiance `rgb` (components ≥ 0):
/// Mitsuba's `d65` plugin with a `color`.
pub fn upsampled_emission(rgb: [f32; 3]) -> UpsampledEmission {
    let factor = 2.0 * rgb[0].max(rgb[1]).max(rgb[2]);
    if !(factor > 0.0) {
        return UpsampledEmission { factor: 0.0, shape: SigmoidPolynomial::constant(0.0) };
    }
    UpsampledEmission { factor, shape: srgb_table().fetch(rgb.map(|v| v / factor)) }
}

impl UpsampledEmission {
    /// L(λ) = f · shape(λ) · D65(λ), D65 normalized to luminance 1.
    pub fn eval(&self, wavelength: f32) -> f32 {
        self.factor * self.shape.eval(wavelength) * cie_d65(f64::from(wavelength)) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sigmoid_and_its_inverse() {
        assert_eq!(sigmoid(0.0), 0.5);
        assert_eq!(sigmoid(f64::INFINITY), 1.0);
        assert_eq!(sigmoid(f64::NEG_INFINITY), 0.0);
        for y in [0.01, 0.2, 0.5, 0.9, 0.999] {
            assert!((sigmoid(inverse_sigmoid(y)) - y).abs() < 1e-15, "{y}");
        }
        // f32 evaluation of a constant: exact to f32 rounding.
        for v in [0.0, 0.05, 0.5, 0.8, 0.9, 1.0] {
            let s = SigmoidPolynomial::constant(v);
            for lambda in [360.0, 555.0, 830.0] {
                assert!((f64::from(s.eval(lambda)) - v).abs() < 1e-7, "{v} at {lambda}");
            }
        }
    }

    #[test]
    fn the_committed_table_reads_and_writes_back() {
        let table = srgb_table();
        assert_eq!(table.to_bytes(), SRGB_TABLE_BYTES);
        assert!(RgbUpsamplingTable::from_bytes(b"PNSRGB2S\x02\0\0\0").is_err());
        assert!(RgbUpsamplingTable::from_bytes(b"XXXXXXXX\x02\0\0\0").is_err());
        assert!(RgbUpsamplingTable::new(4, vec![0.0; 10]).is_err());
        let axis = scale_axis(table.resolution());
        assert_eq!((axis[0], axis[axis.len() - 1]), (0.0, 1.0));
        assert!(axis.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn greys_are_constant_and_clamped() {
        let table = srgb_table();
        for v in [0.0f32, 0.18, 0.5, 0.9, 1.0] {
            assert_eq!(table.fetch([v; 3]), SigmoidPolynomial::constant(f64::from(v)));
        }
        assert_eq!(table.fetch([2.0, 3.0, 1.5]), SigmoidPolynomial::constant(1.0));
        assert_eq!(table.fetch([-1.0, 0.0, f32::NAN]), SigmoidPolynomial::constant(0.0));
        assert_eq!(table.fetch([1.5, 0.2, 0.3]), table.fetch([1.0, 0.2, 0.3]));
    }

    #[test]
    fn fetch_at_a_node_is_the_node() {
        let table = srgb_table();
        let n = table.resolution();
        let axis = scale_axis(n);
        let (k, j, i) = (n / 2, n / 3, n / 4);
        let z = axis[k] as f32;
        // slab 1 (green largest): c = (y z, z, x z) with x = c_2 / z, y = c_0 / z
        let last = (n - 1) as f32;
        let rgb = [j as f32 / last * z, z, i as f32 / last * z];
        let fetched = table.fetch(rgb).coefficients;
        let node = table.node(1, k, j, i);
        for q in 0..3 {
            assert!((fetched[q] - node[q]).abs() <= 1e-5 * node[q].abs().max(1.0), "{fetched:?} {node:?}");
        }
    }

    #[test]
    fn white_emission_is_d65() {
        let white = upsampled_emission([1.0; 3]);
        assert_eq!(white.factor, 2.0);
        for lambda in [360.0f32, 450.0, 560.0, 700.0, 830.0] {
            let d65 = cie_d65(f64::from(lambda)) as f32;
            assert!((white.eval(lambda) - d65).abs() <= 1e-6 * d65, "{lambda}");
        }
        assert_eq!(upsampled_emission([0.0; 3]).eval(500.0), 0.0);
        // scaling the colour scales the spectrum
        let a = upsampled_emission([0.3, 0.6, 0.9]);
        let b = upsampled_emission([3.0, 6.0, 9.0]);
        assert_eq!(a.shape, b.shape);
        assert!((b.eval(600.0) / a.eval(600.0) - 10.0).abs() < 1e-5);
    }
}
