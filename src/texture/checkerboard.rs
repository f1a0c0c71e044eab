//! Mitsuba's `checkerboard` texture: with (u′, v′) = `to_uv`(uv) and the
//! fractional parts f_u, f_v, the value is `color0` where (f_u > ½) equals
//! (f_v > ½), else `color1` — so the unit square holds 2×2 squares, `color0`
//! at the bottom-left (u, v < ½) and top-right.
//!
//! As a scalar ([`Checkerboard::eval_1`]: a mask's opacity, a blend weight,
//! a roughness) Mitsuba 3.9.1 swaps the two colours: its `eval_1` gives
//! `color0` where (f_u > ½) differs from (f_v > ½) (src/textures/
//! checkerboard.cpp tests `mask.x() != mask.y()` there and `==` in `eval`;
//! measured: at uv = (0.25, 0.25) `eval` gives color0, `eval_1` color1).
//! penumbra does the same, so Mitsuba's scenes render as in Mitsuba.
//!
//! | Parameter | Type        | Default  | Meaning                  |
//! |-----------|-------------|----------|--------------------------|
//! | `color0`  | rgb / float | 0.4      | first color              |
//! | `color1`  | rgb / float | 0.2      | second color             |
//! | `to_uv`   | transform   | identity | uv transform             |

use glam::Vec2;

use crate::diagnostic::Result;
use crate::math::Rgb;
use crate::params::PluginParams;

use super::UvTransform;

/// A checkerboard.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checkerboard {
    /// Color where both fractional parts are on the same side of ½.
    pub color0: Rgb,
    /// The other color.
    pub color1: Rgb,
    /// `to_uv`.
    pub to_uv: UvTransform,
}

impl Default for Checkerboard {
    /// The defaults of the parameter table.
    fn default() -> Self {
        Self { color0: Rgb::splat(0.4), color1: Rgb::splat(0.2), to_uv: UvTransform::default() }
    }
}

impl Checkerboard {
    /// Reads the parameters of the table above.
    pub fn from_props(params: &dyn PluginParams) -> Result<Self> {
        let defaults = Self::default();
        let to_uv = UvTransform::from_props(params)?;
        let color0 = params.color_opt("color0")?.unwrap_or(defaults.color0);
        let color1 = params.color_opt("color1")?.unwrap_or(defaults.color1);
        Ok(Self { color0, color1, to_uv })
    }

    /// The scalar value at `uv`, as Mitsuba 3.9.1's `eval_1` gives it: the
    /// colour of the *other* parity (module docs), a grey value as it is,
    /// else its channel mean (Mitsuba's `srgb` constants answer `eval_1`
    /// with their mean).
    #[inline]
    pub fn eval_1(&self, uv: Vec2) -> f32 {
        let p = self.to_uv.apply(uv);
        let f = p - p.floor();
        let c = if (f.x > 0.5) == (f.y > 0.5) { self.color1 } else { self.color0 };
        if c.x == c.y && c.y == c.z {
            c.x
        } else {
            c.element_sum() / 3.0
        }
    }

    /// The value at `uv`.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Rgb {
        let p = self.to_uv.apply(uv);
        let f = p - p.floor();
        if (f.x > 0.5) == (f.y > 0.5) {
            self.color0
        } else {
            self.color1
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::TestParams;

    /// Mitsuba 3.9.1 (scalar_rgb), checkerboard color0 = 0.9, color1 = 0.15,
    /// to_uv = scale(8, 4): at uv (0.03, 0.05) `eval` gives 0.9 and `eval_1`
    /// 0.15; at (0.1, 0.05), (0.03, 0.2) and (0.6, 0.1) `eval` 0.15 and
    /// `eval_1` 0.9.
    #[test]
    fn scalar_lookup_swaps_colours_as_mitsuba() {
        let params = TestParams {
            colors: vec![("color0", Rgb::splat(0.9)), ("color1", Rgb::splat(0.15))],
            ..Default::default()
        };
        let mut c = Checkerboard::from_props(&params).unwrap();
        c.to_uv = UvTransform { rows: [[8.0, 0.0, 0.0], [0.0, 4.0, 0.0]] };
        assert_eq!((c.eval(Vec2::new(0.03, 0.05)).x, c.eval_1(Vec2::new(0.03, 0.05))), (0.9, 0.15));
        for uv in [Vec2::new(0.1, 0.05), Vec2::new(0.03, 0.2), Vec2::new(0.6, 0.1)] {
            assert_eq!((c.eval(uv).x, c.eval_1(uv)), (0.15, 0.9), "{uv}");
        }
    }

    #[test]
    fn from_props_defaults_and_colors() {
        assert_eq!(Checkerboard::from_props(&TestParams::default()).unwrap(), Checkerboard::default());
        let params = TestParams { colors: vec![("color1", Rgb::new(1.0, 0.0, 2.0))], ..Default::default() };
        let c = Checkerboard::from_props(&params).unwrap();
        assert_eq!((c.color0, c.color1), (Rgb::splat(0.4), Rgb::new(1.0, 0.0, 2.0)));
    }

    #[test]
    fn squares_as_mitsuba_measures_them() {
        let c = Checkerboard::default();
        for (u, v, first) in [
            (0.25, 0.25, true),
            (0.75, 0.25, false),
            (0.25, 0.75, false),
            (0.75, 0.75, true),
            (1.25, 0.25, true),
            (-0.25, 0.25, false),
            (0.5, 0.5, true),
        ] {
            assert_eq!(c.eval(Vec2::new(u, v)), if first { c.color0 } else { c.color1 }, "{u} {v}");
        }
    }
}
