//! Mitsuba's `rawconstant` texture (`src/spectra/rawconstant.cpp`): the same
//! value everywhere, used as it is (no color conversion, no range check),
//! e.g. a normal map's (0.5, 0.5, 1).
//!
//! | Parameter | Type             | Default | Meaning                                    |
//! |-----------|------------------|---------|--------------------------------------------|
//! | `value`   | float / `vector` | —       | required: one value (repeated) or three    |

use crate::diagnostic::Result;
use crate::math::Rgb;
use crate::properties::Props;

/// A constant texture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RawConstant {
    /// The value (a float repeated in all three channels).
    pub value: Rgb,
}

impl RawConstant {
    /// Reads `value`: a `<vector>` or a `<float>`.
    pub fn from_props(props: &Props) -> Result<Self> {
        if !props.has("value") {
            return Err(props.error("missing required parameter 'value' (<float> or <vector>)"));
        }
        let value = match props.vector_opt("value") {
            Ok(Some(v)) => v.as_vec3(),
            _ => match props.float_opt("value") {
                Ok(Some(v)) => Rgb::splat(v as f32),
                _ => return Err(props.error("parameter 'value' must be a <float> or a <vector>")),
            },
        };
        Ok(Self { value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::properties::with_props;

    #[test]
    fn reads_a_vector_or_a_float() {
        let read =
            |xml: &str| with_props(&format!(r#"<texture type="rawconstant">{xml}</texture>"#), RawConstant::from_props);
        assert_eq!(read(r#"<vector name="value" value="0.5, 0.5, 1"/>"#).unwrap().value, Rgb::new(0.5, 0.5, 1.0));
        assert_eq!(read(r#"<float name="value" value="-2"/>"#).unwrap().value, Rgb::splat(-2.0));
        assert!(read("").unwrap_err().to_string().contains("missing required parameter 'value'"));
        assert!(read(r#"<string name="value" value="x"/>"#).unwrap_err().to_string().contains("<float> or a <vector>"));
    }
}
