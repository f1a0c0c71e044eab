//! Mitsuba's `mask`: a surface that is there with probability α, the
//! opacity, and absent (a [`super::null`] pass-through) otherwise, e.g. a
//! leaf cut out of a rectangle by an opacity texture:
//!
//! f = α·f_nested + (1 − α)·δ(wo + wi),
//!
//! a [`super::mix`] of the null material (first) and the nested one
//! (second, with weight α); see there for how it is estimated. As in
//! Mitsuba, α is the texture's (luminance) value clamped to [0, 1], and the
//! masked-out part still blocks shadow rays (Mitsuba's `path` integrator
//! traces binary shadow rays too).
//!
//! | Parameter | Type            | Default | Meaning                               |
//! |-----------|-----------------|---------|---------------------------------------|
//! | `opacity` | float / texture | 0.5     | α ∈ [0, 1]                            |
//! | (nested)  | `<bsdf>`        | —       | exactly one: the surface where it is  |

use crate::diagnostic::Result;
use crate::params::PluginParams;

use super::mix::{MaterialMix, MixWeight};

/// Mitsuba's default opacity.
pub const DEFAULT_OPACITY: f32 = 0.5;

/// Reads a `mask` whose nested BSDF is material `nested`, with `null` the
/// scene's null material.
pub fn from_props(params: &mut dyn PluginParams, nested: &[u32], null: u32) -> Result<MaterialMix> {
    let weight = MixWeight::from_props(params, "opacity", Some(DEFAULT_OPACITY))?;
    match nested {
        [second] => Ok(MaterialMix { weight, first: null, second: *second }),
        _ => Err(params.error(&format!("expected exactly one nested <bsdf>, got {}", nested.len()))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::TestParams;

    #[test]
    fn opacity_default_range_and_nesting() {
        let mut params = TestParams::default();
        let mix = from_props(&mut params, &[4], 9).unwrap();
        assert_eq!(mix, MaterialMix { weight: MixWeight::Constant(0.5), first: 9, second: 4 });
        assert!(from_props(&mut params, &[], 9).unwrap_err().to_string().contains("exactly one nested"));
        assert!(from_props(&mut params, &[1, 2], 9).is_err());
        params.floats.push(("opacity", 1.5));
        assert!(from_props(&mut params, &[4], 9).unwrap_err().to_string().contains("in [0, 1]"));
    }
}
