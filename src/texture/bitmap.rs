//! Mitsuba's `bitmap` texture: an image looked up at the surface uv.
//!
//! Conventions (measured on Mitsuba 3.9.1 against `tex.eval`, see
//! compare/probe_textures.py): uv (0, 0) is the **top-left** corner of the
//! image and v grows downward (row y covers v ∈ [y/H, (y+1)/H]; Mitsuba does
//! not flip v here — the OBJ loader flips instead); texel (x, y) has its
//! centre at ((x + ½)/W, (y + ½)/H).
//!
//! * `nearest`: texel (⌊u′W⌋, ⌊v′H⌋), wrapped.
//! * `bilinear` (default): with (s, t) = (u′W − ½, v′H − ½), the four texels
//!   around (s, t) (each index wrapped on its own) weighted by the fractional
//!   parts of s and t.
//! * wrap modes act on integer texel indices: `repeat` (default) i mod n;
//!   `clamp` to [0, n−1]; `mirror` with p = i mod 2n, p < n ? p : 2n − 1 − p.
//!
//! Values are linear RGB: 8- and 16-bit images are sRGB-decoded at load
//! unless `raw`. NaN and ±∞ texels are set to 0, and negative ones unless
//! `raw` (a color is ≥ 0; a `raw` bitmap may hold signed data, a bump
//! map's heights), with a warning naming the file and the count. Mitsuba stores 16-bit images in half precision (`format`
//! `auto`, measured: 8-bit files keep f32) or all images with `fp16`, and so
//! does [`Bitmap::from_props`]. Images narrower or lower than 2 texels are
//! up-sampled to 2 with Mitsuba's tent filter, which for a single row or
//! column is a copy of it.
//!
//! | Parameter     | Type      | Default  | Meaning                                |
//! |---------------|-----------|----------|----------------------------------------|
//! | `filename`    | string    | —        | EXR, PNG, JPEG or Radiance HDR image   |
//! | `filter_type` | string    | bilinear | `bilinear` or `nearest`                |
//! | `wrap_mode`   | string    | repeat   | `repeat`, `mirror` or `clamp`          |
//! | `raw`         | boolean   | false    | no sRGB decoding (linear data)         |
//! | `format`      | string    | auto     | `auto`, `variant` or `fp16` (storage)  |
//! | `accel`       | boolean   | true     | GPU texture units: ignored on the CPU  |
//! | `to_uv`       | transform | identity | uv transform                           |

use glam::Vec2;

use crate::diagnostic::Result;
use crate::io::image::{read_image, SampleFormat};
use crate::math::{round_to_f16, Rgb};
use crate::params::PluginParams;

use super::UvTransform;

/// Defaults of the parameters that only steer loading (the others are the
/// `Default`s of [`FilterType`], [`WrapMode`] and [`UvTransform`]).
const RAW: bool = false;
const FORMAT: &str = "auto";
const ACCEL: bool = true;

/// How texels are interpolated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FilterType {
    /// The texel containing the point.
    Nearest,
    /// Bilinear interpolation between texel centres.
    #[default]
    Bilinear,
}

impl FilterType {
    /// The values of `filter_type`, in the order messages list them.
    const NAMES: [(&'static str, Self); 2] = [("bilinear", Self::Bilinear), ("nearest", Self::Nearest)];
}

/// What lies outside [0, 1]².
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WrapMode {
    /// Tiles.
    #[default]
    Repeat,
    /// Tiles mirrored at every edge.
    Mirror,
    /// The edge texels extend forever.
    Clamp,
}

impl WrapMode {
    /// The values of `wrap_mode`, in the order messages list them.
    const NAMES: [(&'static str, Self); 3] =
        [("repeat", Self::Repeat), ("mirror", Self::Mirror), ("clamp", Self::Clamp)];

    /// A texel index folded into [0, n).
    #[inline]
    fn wrap(self, i: i32, n: i32) -> usize {
        (match self {
            WrapMode::Repeat => i.rem_euclid(n),
            WrapMode::Clamp => i.clamp(0, n - 1),
            WrapMode::Mirror => {
                let p = i.rem_euclid(2 * n);
                if p < n {
                    p
                } else {
                    2 * n - 1 - p
                }
            }
        }) as usize
    }
}

/// The texel cell of a bilinear lookup (Mitsuba's `bilinear_weights`):
/// with (s, t) = (u′W − ½, v′H − ½), the lower texel (x, y) = (⌊s⌋, ⌊t⌋)
/// and the weights w₁ = (s − ⌊s⌋, t − ⌊t⌋) toward the upper texels, w₀ = 1 − w₁.
struct BilinearCell {
    x: i32,
    y: i32,
    w0x: f32,
    w1x: f32,
    w0y: f32,
    w1y: f32,
}

impl BilinearCell {
    #[inline(always)]
    fn at(p: Vec2, w: f32, h: f32) -> Self {
        let s = p.x * w - 0.5;
        let t = p.y * h - 0.5;
        let (s0, t0) = (s.floor(), t.floor());
        let (w1x, w1y) = (s - s0, t - t0);
        Self { x: s0 as i32, y: t0 as i32, w0x: 1.0 - w1x, w1x, w0y: 1.0 - w1y, w1y }
    }
}

/// An image texture (linear RGB texels, row 0 at the top).
#[derive(Clone, Debug)]
pub struct Bitmap {
    width: u32,
    height: u32,
    texels: Vec<Rgb>,
    /// Interpolation.
    pub filter: FilterType,
    /// Wrapping.
    pub wrap: WrapMode,
    /// `to_uv`.
    pub to_uv: UvTransform,
}

/// A string parameter whose values name the variants in `table`.
fn named<T: Copy + PartialEq>(
    params: &dyn PluginParams,
    name: &'static str,
    default: T,
    table: &[(&'static str, T)],
) -> Result<T> {
    let names: Vec<&'static str> = table.iter().map(|(n, _)| *n).collect();
    let default_name = table.iter().find(|(_, v)| *v == default).map_or(names[0], |(n, _)| *n);
    let chosen = params.choice(name, default_name, &names)?;
    Ok(table.iter().find(|(n, _)| *n == chosen).map_or(default, |(_, v)| *v))
}

impl Bitmap {
    /// Reads the parameters of the table above and loads the image.
    pub fn from_props(params: &mut dyn PluginParams) -> Result<Self> {
        let to_uv = UvTransform::from_props(params)?;
        let filter = named(params, "filter_type", FilterType::default(), &FilterType::NAMES)?;
        let wrap = named(params, "wrap_mode", WrapMode::default(), &WrapMode::NAMES)?;
        let raw = params.boolean("raw", RAW)?;
        let format = params.choice("format", FORMAT, &["auto", "variant", "fp16"])?;
        params.boolean("accel", ACCEL)?;
        let (path, filename) = params.image_file()?;
        let mut image = read_image(&path, !raw)
            .map_err(|e| params.error(&format!("texture file '{filename}' ({}): {e}", path.display())))?;
        if let Some(found) = image.clamp_invalid(!raw).describe() {
            let kind = if raw { "" } else { " (a color is ≥ 0; signed data needs raw=true)" };
            params.warn(&format!("texture file '{filename}' ({}): {found}{kind}", path.display()));
        }
        let half = format == "fp16" || (format == "auto" && image.format == SampleFormat::U16);
        let mut texels: Vec<Rgb> = image
            .pixels
            .iter()
            .map(|p| {
                if half {
                    Rgb::new(round_to_f16(p[0]), round_to_f16(p[1]), round_to_f16(p[2]))
                } else {
                    Rgb::new(p[0] as f32, p[1] as f32, p[2] as f32)
                }
            })
            .collect();
        let (mut width, mut height) = (image.width, image.height);
        if width < 2 || height < 2 {
            params.warn(&format!("the image is {width}×{height}: up-sampled to at least 2×2 (as Mitsuba does)"));
            let (w2, h2) = (width.max(2), height.max(2));
            texels = (0..w2 * h2).map(|k| texels[(k / w2).min(height - 1) * width + (k % w2).min(width - 1)]).collect();
            (width, height) = (w2, h2);
        }
        let mut bitmap = Bitmap::new(width as u32, height as u32, texels, filter, wrap);
        bitmap.to_uv = to_uv;
        Ok(bitmap)
    }

    /// A texture from `width`·`height` row-major texels (row 0 at the top).
    /// Panics unless the sizes agree and both are at least 1.
    pub fn new(width: u32, height: u32, texels: Vec<Rgb>, filter: FilterType, wrap: WrapMode) -> Self {
        assert!(width >= 1 && height >= 1 && texels.len() == width as usize * height as usize);
        Self { width, height, texels, filter, wrap, to_uv: UvTransform::IDENTITY }
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texel at column `x`, row `y`.
    pub fn texel(&self, x: u32, y: u32) -> Rgb {
        self.texels[(y * self.width + x) as usize]
    }

    #[inline]
    fn fetch(&self, x: i32, y: i32) -> Rgb {
        let (w, h) = (self.width as i32, self.height as i32);
        self.texels[self.wrap.wrap(y, h) * self.width as usize + self.wrap.wrap(x, w)]
    }

    /// The value at surface coordinates `uv` (before `to_uv`).
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Rgb {
        let p = self.to_uv.apply(uv);
        let (w, h) = (self.width as f32, self.height as f32);
        match self.filter {
            FilterType::Nearest => self.fetch((p.x * w).floor() as i32, (p.y * h).floor() as i32),
            FilterType::Bilinear => {
                let BilinearCell { x, y, w0x, w1x, w0y, w1y } = BilinearCell::at(p, w, h);
                let v0 = self.fetch(x, y) * w0x + self.fetch(x.wrapping_add(1), y) * w1x;
                let v1 =
                    self.fetch(x, y.wrapping_add(1)) * w0x + self.fetch(x.wrapping_add(1), y.wrapping_add(1)) * w1x;
                v0 * w0y + v1 * w1y
            }
        }
    }

    /// Mitsuba's `eval_1_grad`: the gradient (∂f/∂u, ∂f/∂v) of the scalar
    /// texture f (each texel a grey value as it is, else its luminance) at
    /// surface coordinates `uv`, of the bilinear interpolant: with (s, t) =
    /// (u′W − ½, v′H − ½), weights w₁ = frac(s, t), w₀ = 1 − w₁ and the four
    /// texels f₀₀, f₁₀, f₀₁, f₁₁ around (s, t),
    ///
    /// ∂f/∂s = w₀ᵧ(f₁₀ − f₀₀) + w₁ᵧ(f₁₁ − f₀₁), ∂f/∂t = w₀ₓ(f₀₁ − f₀₀) + w₁ₓ(f₁₁ − f₁₀),
    ///
    /// then through `to_uv` (uv′ = A·uv + b) by the transpose, (W, H)·Aᵀ(∂f/∂s, ∂f/∂t).
    /// A `nearest` lookup has gradient 0 (Mitsuba's convention).
    pub fn eval_1_grad(&self, uv: Vec2) -> Vec2 {
        if self.filter == FilterType::Nearest {
            return Vec2::ZERO;
        }
        let p = self.to_uv.apply(uv);
        let (w, h) = (self.width as f32, self.height as f32);
        let BilinearCell { x, y, w0x, w1x, w0y, w1y } = BilinearCell::at(p, w, h);
        let f = |dx: i32, dy: i32| super::scalar_of(self.fetch(x.wrapping_add(dx), y.wrapping_add(dy)));
        let (f00, f10, f01, f11) = (f(0, 0), f(1, 0), f(0, 1), f(1, 1));
        let df_s = w0y * (f10 - f00) + w1y * (f11 - f01);
        let df_t = w0x * (f01 - f00) + w1x * (f11 - f10);
        let [a, b] = self.to_uv.rows;
        Vec2::new(w * (a[0] * df_s + b[0] * df_t), h * (a[1] * df_s + b[1] * df_t))
    }

    /// Largest texel value per channel.
    pub fn max_value(&self) -> Rgb {
        self.texels.iter().fold(Rgb::splat(f32::NEG_INFINITY), |m, t| m.max(*t))
    }

    /// Smallest texel value per channel.
    pub fn min_value(&self) -> Rgb {
        self.texels.iter().fold(Rgb::splat(f32::INFINITY), |m, t| m.min(*t))
    }

    /// Mean texel value.
    pub fn mean(&self) -> Rgb {
        let sum = self.texels.iter().fold(glam::DVec3::ZERO, |s, t| s + t.as_dvec3());
        (sum / self.texels.len() as f64).as_vec3()
    }
}

#[cfg(test)]
impl Bitmap {
    /// The 4×3 grey height field of compare/probe_bumpmap.py (rows top to
    /// bottom), for tests against Mitsuba's values.
    pub(crate) fn probe_heights() -> Self {
        let rows = [[0.1, 0.5, 0.2, 0.9], [0.3, 0.0, 0.7, 0.4], [0.8, 0.6, 0.1, 0.2]];
        let texels = rows.iter().flatten().map(|&h| Rgb::splat(h)).collect();
        Bitmap::new(4, 3, texels, FilterType::Bilinear, WrapMode::Repeat)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(filter: FilterType, wrap: WrapMode) -> Bitmap {
        // 4 × 2: red = column, green = row.
        let texels = (0..8).map(|i| Rgb::new((i % 4) as f32, (i / 4) as f32, 0.0)).collect();
        Bitmap::new(4, 2, texels, filter, wrap)
    }

    #[test]
    fn texel_centres_and_top_row_at_v_zero() {
        let b = ramp(FilterType::Bilinear, WrapMode::Repeat);
        assert_eq!(b.eval(Vec2::new(0.125, 0.25)), Rgb::new(0.0, 0.0, 0.0));
        assert_eq!(b.eval(Vec2::new(0.375, 0.75)), Rgb::new(1.0, 1.0, 0.0));
        // Halfway between texel centres.
        assert_eq!(b.eval(Vec2::new(0.25, 0.5)), Rgb::new(0.5, 0.5, 0.0));
        // u = 0 with repeat: halfway between the last and first columns.
        assert_eq!(b.eval(Vec2::new(0.0, 0.25)).x, 1.5);
        let n = ramp(FilterType::Nearest, WrapMode::Repeat);
        assert_eq!(n.eval(Vec2::new(0.49, 0.51)), Rgb::new(1.0, 1.0, 0.0));
    }

    fn heights() -> Bitmap {
        Bitmap::probe_heights()
    }

    /// Mitsuba 3.9.1's `eval_1_grad` and `eval_1` of the same texture
    /// (compare/probe_bumpmap.py), including wrapped texels at the edges.
    #[test]
    fn gradient_matches_mitsuba() {
        let b = heights();
        for (uv, grad, value) in [
            ((0.3, 0.4), (-0.36, -0.87), 0.177),
            ((0.9, 0.1), (-2.08, 1.68), 0.708),
            ((0.05, 0.95), (0.440001, -0.84), 0.522),
        ] {
            let uv = Vec2::new(uv.0, uv.1);
            let g = b.eval_1_grad(uv);
            assert!((g - Vec2::new(grad.0, grad.1)).abs().max_element() < 1e-5, "{uv}: {g}");
            assert!((b.eval(uv).x - value).abs() < 1e-6);
        }
        // Nearest lookups have no gradient (Mitsuba's convention).
        let nearest = Bitmap { filter: FilterType::Nearest, ..heights() };
        assert_eq!(nearest.eval_1_grad(Vec2::new(0.3, 0.4)), Vec2::ZERO);
    }

    /// The gradient is the derivative of the bilinear interpolant, through
    /// `to_uv` too (central differences inside a texel cell).
    #[test]
    fn gradient_is_the_derivative_of_eval() {
        let mut b = heights();
        b.to_uv = UvTransform { rows: [[2.0, 0.5, 0.1], [-0.3, 1.5, 0.0]] };
        let b = Bitmap { width: 4, height: 4, texels: [b.texels.clone(), b.texels[..4].to_vec()].concat(), ..b };
        for uv in [Vec2::new(0.21, 0.33), Vec2::new(0.61, 0.12)] {
            let h = 1e-3;
            let fd = Vec2::new(
                (b.eval(uv + Vec2::new(h, 0.0)).x - b.eval(uv - Vec2::new(h, 0.0)).x) / (2.0 * h),
                (b.eval(uv + Vec2::new(0.0, h)).x - b.eval(uv - Vec2::new(0.0, h)).x) / (2.0 * h),
            );
            assert!((b.eval_1_grad(uv) - fd).abs().max_element() < 2e-2, "{uv}: {} vs {fd}", b.eval_1_grad(uv));
        }
    }

    #[test]
    fn wrap_modes() {
        for (wrap, expect) in
            [(WrapMode::Repeat, [3, 0, 0, 1]), (WrapMode::Clamp, [0, 0, 3, 3]), (WrapMode::Mirror, [0, 0, 3, 2])]
        {
            let n = ramp(FilterType::Nearest, wrap);
            for (k, u) in [-0.2f32, 0.1, 1.1, 1.3].iter().enumerate() {
                // u·4 = −0.8, 0.4, 4.4, 5.2 → texel −1, 0, 4, 5
                assert_eq!(n.eval(Vec2::new(*u, 0.25)).x, expect[k] as f32, "{wrap:?} u = {u}");
            }
        }
    }
}
