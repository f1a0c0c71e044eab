//! Indices of refraction given by name, Mitsuba's table
//! (include/mitsuba/render/ior.h: Hecht, *Optics*, 4th ed., measured at
//! 0–20 °C near 589 nm). A dielectric's `int_ior` / `ext_ior` is a `<float>`
//! or one of these names (case-insensitive).

use crate::diagnostic::Result;
use crate::params::PluginParams;

/// (name, index of refraction), in Mitsuba's order.
pub const NAMED_IORS: &[(&str, f32)] = &[
    ("vacuum", 1.0),
    ("helium", 1.000036),
    ("hydrogen", 1.000132),
    ("air", 1.000277),
    ("carbon dioxide", 1.00045),
    ("water", 1.3330),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.52045),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.470),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.5750),
    ("diamond", 2.419),
];

/// The index of refraction `name` of a plugin: a positive `<float>`, or a
/// `<string>` naming an entry of [`NAMED_IORS`]; `default` (a name of the
/// table) when absent. An unknown name is an error listing the table.
pub fn ior_from_props(params: &dyn PluginParams, name: &'static str, default: &'static str) -> Result<f32> {
    if params.has(name) && !params.is_string(name) {
        let value = params.float(name, 1.0)?;
        if !(value > 0.0) {
            return Err(params.error(&format!("'{name}' must be a positive index of refraction, got {value}")));
        }
        return Ok(value as f32);
    }
    let names: Vec<&'static str> = NAMED_IORS.iter().map(|(n, _)| *n).collect();
    let chosen = params.choice(name, default, &names)?;
    Ok(NAMED_IORS.iter().find(|(n, _)| *n == chosen).map_or(1.0, |(_, v)| *v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::TestParams;

    #[test]
    fn names_floats_and_errors() {
        let mut params = TestParams::default();
        assert_eq!(ior_from_props(&params, "int_ior", "bk7").unwrap(), 1.5046);
        params.strings.push(("int_ior", "Diamond"));
        params.floats.push(("ext_ior", 1.25));
        assert_eq!(ior_from_props(&params, "int_ior", "bk7").unwrap(), 2.419);
        assert_eq!(ior_from_props(&params, "ext_ior", "air").unwrap(), 1.25);
        params.strings.push(("eta", "unobtainium"));
        let e = ior_from_props(&params, "eta", "air").unwrap_err().to_string();
        assert!(e.contains("must be one of vacuum, helium") && e.contains("unobtainium"), "{e}");
        params.floats.push(("bad", -1.0));
        assert!(ior_from_props(&params, "bad", "air").is_err());
    }
}
