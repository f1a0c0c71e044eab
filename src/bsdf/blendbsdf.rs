//! Mitsuba's `blendbsdf`: a linear blend of two BSDFs with weight w,
//!
//! f = (1 − w)·f₀ + w·f₁,
//!
//! f₀ the first nested BSDF and f₁ the second, estimated as a
//! [`super::mix`] (one of the two chosen per hit with probabilities 1 − w
//! and w). The weight is the texture's (luminance) value, clamped to
//! [0, 1].
//!
//! | Parameter | Type            | Default  | Meaning                                |
//! |-----------|-----------------|----------|----------------------------------------|
//! | `weight`  | float / texture | required | w ∈ [0, 1], the weight of the second   |
//! | (nested)  | `<bsdf>` × 2    | —        | exactly two: f₀ then f₁                |

use crate::diagnostic::Result;
use crate::params::PluginParams;

use super::mix::{MaterialMix, MixWeight};

/// Reads a `blendbsdf` whose nested BSDFs are the materials `nested`.
pub fn from_props(params: &mut dyn PluginParams, nested: &[u32]) -> Result<MaterialMix> {
    let weight = MixWeight::from_props(params, "weight", None)?;
    match nested {
        [first, second] => Ok(MaterialMix { weight, first: *first, second: *second }),
        _ => Err(params.error(&format!("expected exactly two nested <bsdf>, got {}", nested.len()))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::TestParams;

    #[test]
    fn weight_is_required_and_two_bsdfs_nest() {
        let mut params = TestParams::default();
        let e = from_props(&mut params, &[1, 2]).unwrap_err().to_string();
        assert!(e.contains("missing required parameter 'weight'"), "{e}");
        params.floats.push(("weight", 0.3));
        let mix = from_props(&mut params, &[1, 2]).unwrap();
        assert_eq!(mix, MaterialMix { weight: MixWeight::Constant(0.3), first: 1, second: 2 });
        assert!(from_props(&mut params, &[1]).unwrap_err().to_string().contains("exactly two nested"));
    }
}
