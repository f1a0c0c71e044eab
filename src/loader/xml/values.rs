//! Property values: `<integer>`, `<float>`, `<boolean>`, `<string>`,
//! `<rgb>`, `<spectrum>` (uniform, wavelength:value pairs or an `.spd`
//! file), `<point>` and `<vector>`, and the number lists they are written
//! with.

use std::path::PathBuf;

use glam::DVec3;
use roxmltree::Node;

use crate::diagnostic::Result;
use crate::properties::tree::resolve_in;
use crate::spectrum::SampledSpectrum;

use super::document::{require, shorten, Attrs, FileContext};
use super::includes::{list_dirs, read_text_file};
use super::Value;

/// The value of a property element `<tag name=".." value=".."/>` other than
/// `<transform>` (whose attributes are already checked).
pub(super) fn parse_value(file: &FileContext, node: Node<'_, '_>, tag: &str, attrs: &Attrs) -> Result<Value> {
    let value = match tag {
        "integer" => {
            let v = require(file, node, attrs, "value")?;
            match v.trim().parse::<i64>() {
                Ok(i) => Value::Integer(i),
                Err(_) => {
                    return Err(
                        file.err(node, format!("expected an integer for attribute 'value', got '{}'", shorten(v)))
                    )
                }
            }
        }
        "float" => Value::Float(number(file, node, "value", require(file, node, attrs, "value")?)?),
        "boolean" => {
            let v = require(file, node, attrs, "value")?;
            match v.trim().to_ascii_lowercase().as_str() {
                "true" => Value::Boolean(true),
                "false" => Value::Boolean(false),
                _ => {
                    return Err(file
                        .err(node, format!("expected 'true' or 'false' for attribute 'value', got '{}'", shorten(v))))
                }
            }
        }
        "string" => Value::String(require(file, node, attrs, "value")?.to_string()),
        "rgb" => {
            let v = require(file, node, attrs, "value")?;
            let n = numbers(file, node, "value", v)?;
            match n.as_slice() {
                [g] => Value::Rgb([*g; 3]),
                [r, g, b] => Value::Rgb([*r, *g, *b]),
                _ => {
                    return Err(file.err(
                        node,
                        format!("expected 1 or 3 numbers for attribute 'value', got {} ('{}')", n.len(), shorten(v)),
                    ))
                }
            }
        }
        "point" | "vector" => {
            let Some(v) = xyz(file, node, attrs, "value", 0.0)? else {
                return Err(file.err(node, "expected a 'value' attribute or 'x'/'y'/'z' attributes"));
            };
            if tag == "point" {
                Value::Point(v.to_array())
            } else {
                Value::Vector(v.to_array())
            }
        }
        _ => return Err(file.err(node, format!("unknown property tag <{tag}>"))),
    };
    Ok(value)
}

/// Parses a number the way Mitsuba's `stof` does (decimal, exponent,
/// `inf`; surrounding whitespace allowed; trailing garbage rejected). NaN is
/// rejected.
fn parse_f64(s: &str) -> Option<f64> {
    let v: f64 = s.trim().parse().ok()?;
    (!v.is_nan()).then_some(v)
}

pub(super) fn number(file: &FileContext, node: Node<'_, '_>, attr: &str, s: &str) -> Result<f64> {
    parse_f64(s).ok_or_else(|| {
        file.err(node, format!("expected a floating point number for attribute '{attr}', got '{}'", shorten(s)))
    })
}

/// Numbers separated by commas and/or whitespace.
pub(super) fn numbers(file: &FileContext, node: Node<'_, '_>, attr: &str, s: &str) -> Result<Vec<f64>> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| number(file, node, attr, t))
        .collect()
}

pub(super) fn exactly3(file: &FileContext, node: Node<'_, '_>, attrs: &Attrs, attr: &str) -> Result<Option<DVec3>> {
    let Some(s) = attrs.get(attr) else {
        return Ok(None);
    };
    match numbers(file, node, attr, s)?.as_slice() {
        [x, y, z] => Ok(Some(DVec3::new(*x, *y, *z))),
        n => {
            Err(file
                .err(node, format!("expected 3 numbers for attribute '{attr}', got {} ('{}')", n.len(), shorten(s))))
        }
    }
}

/// A 3-vector from `value_key="x, y, z"` (or one number for all three) or
/// from `x`/`y`/`z` attributes (missing or empty ones are `default`).
/// `None` when none of these attributes is present.
pub(super) fn xyz(
    file: &FileContext,
    node: Node<'_, '_>,
    attrs: &Attrs,
    value_key: &str,
    default: f64,
) -> Result<Option<DVec3>> {
    let has_xyz = ["x", "y", "z"].iter().any(|k| attrs.has(k));
    if let Some(s) = attrs.get(value_key) {
        if has_xyz {
            return Err(file.err(node, format!("cannot mix attribute '{value_key}' with 'x'/'y'/'z'")));
        }
        return match numbers(file, node, value_key, s)?.as_slice() {
            [v] => Ok(Some(DVec3::splat(*v))),
            [x, y, z] => Ok(Some(DVec3::new(*x, *y, *z))),
            n => Err(file.err(
                node,
                format!("expected 1 or 3 numbers for attribute '{value_key}', got {} ('{}')", n.len(), shorten(s)),
            )),
        };
    }
    if !has_xyz {
        return Ok(None);
    }
    let mut v = [default; 3];
    for (slot, key) in v.iter_mut().zip(["x", "y", "z"]) {
        if let Some(s) = attrs.get(key) {
            if !s.trim().is_empty() {
                *slot = number(file, node, key, s)?;
            }
        }
    }
    Ok(Some(DVec3::from_array(v)))
}

/// `<spectrum value=".."/>` (one number: uniform; else wavelength:value
/// pairs) or `<spectrum filename="….spd"/>`, the file looked up along
/// `dirs` (Mitsuba's `Properties::Spectrum` constructors).
pub(super) fn parse_spectrum(file: &FileContext, node: Node<'_, '_>, attrs: &Attrs, dirs: &[PathBuf]) -> Result<Value> {
    match (attrs.get("value"), attrs.get("filename")) {
        (Some(_), Some(_)) | (None, None) => {
            Err(file.err(node, "expected exactly one of the attributes 'value' and 'filename'"))
        }
        (None, Some(filename)) => spectrum_file(file, node, filename, dirs),
        (Some(v), None) => {
            if v.contains(':') {
                return SampledSpectrum::parse_pairs(v)
                    .map(Value::Spectrum)
                    .map_err(|msg| file.err(node, format!("attribute 'value': {msg}")));
            }
            match numbers(file, node, "value", v)?.as_slice() {
                [g] => Ok(Value::UniformSpectrum(*g)),
                n => Err(file.err(
                    node,
                    format!(
                        "expected a single number (a uniform spectrum) or wavelength:value pairs for attribute \
                         'value', got {} numbers",
                        n.len()
                    ),
                )),
            }
        }
    }
}

/// A spectrum read from the `.spd` file `filename`; an error is at the
/// element and names the file and its line.
fn spectrum_file(file: &FileContext, node: Node<'_, '_>, filename: &str, dirs: &[PathBuf]) -> Result<Value> {
    let Some(path) = resolve_in(filename, dirs, |p| p.exists()) else {
        return Err(
            file.err(node, format!("spectrum file '{}' not found (searched: {})", shorten(filename), list_dirs(dirs)))
        );
    };
    let text = read_text_file(&path)
        .map_err(|msg| file.err(node, format!("cannot read spectrum file '{}': {msg}", path.display())))?;
    SampledSpectrum::parse_spd(&text).map(Value::Spectrum).map_err(|e| {
        let place = match e.line {
            0 => path.display().to_string(),
            line => format!("{}:{line}", path.display()),
        };
        file.err(node, format!("spectrum file {place}: {}", e.message))
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;

    #[test]
    fn value_kinds_and_type_names() {
        let t = ok(&scene(
            r#"<shape type="s">
<float name="f1" value="1e-3"/>
<float name="f2" value=" 7 "/>
<float name="f3" value="-inf"/>
<float name="f4" value="+.5"/>
<integer name="i" value="-42"/>
<boolean name="b" value="False"/>
<string name="s" value="a b, c"/>
<rgb name="c1" value="0.5"/>
<rgb name="c3" value="1,2,3"/>
<spectrum name="sp" value="0.25"/>
<point name="p1" x="1" z="3"/>
<point name="p2" value="4, 5, 6"/>
<vector name="v1" y="2"/>
<vector name="v2" value="7"/>
</shape>"#,
        ));
        let s = &t.root.children[0].object;
        assert_eq!(prop(s, "f1"), &Value::Float(1e-3));
        assert_eq!(prop(s, "f2"), &Value::Float(7.0));
        assert_eq!(prop(s, "f3"), &Value::Float(f64::NEG_INFINITY));
        assert_eq!(prop(s, "f4"), &Value::Float(0.5));
        assert_eq!(prop(s, "i"), &Value::Integer(-42));
        assert_eq!(prop(s, "b"), &Value::Boolean(false));
        assert_eq!(prop(s, "s"), &Value::String("a b, c".into()));
        assert_eq!(prop(s, "c1"), &Value::Rgb([0.5; 3]));
        assert_eq!(prop(s, "c3"), &Value::Rgb([1.0, 2.0, 3.0]));
        assert_eq!(prop(s, "sp"), &Value::UniformSpectrum(0.25));
        assert_eq!(prop(s, "p1"), &Value::Point([1.0, 0.0, 3.0]));
        assert_eq!(prop(s, "p2"), &Value::Point([4.0, 5.0, 6.0]));
        assert_eq!(prop(s, "v1"), &Value::Vector([0.0, 2.0, 0.0]));
        assert_eq!(prop(s, "v2"), &Value::Vector([7.0; 3]));

        let names: Vec<&str> = s.properties.iter().map(|p| p.value.type_name()).collect();
        assert_eq!(
            names,
            [
                "float", "float", "float", "float", "integer", "boolean", "string", "rgb", "rgb", "spectrum", "point",
                "point", "vector", "vector"
            ]
        );
        assert_eq!(Value::Transform(DMat4::IDENTITY).type_name(), "transform");
    }

    #[test]
    fn property_order_is_document_order() {
        let t = ok(&scene(
            r#"<shape type="s"><float name="b" value="1"/><float name="a" value="2"/><integer name="c" value="3"/></shape>"#,
        ));
        let names: Vec<&str> = t.root.children[0].object.properties.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["b", "a", "c"]);
    }

    #[test]
    fn error_bad_float() {
        let e = scene_fails_at(
            "<sensor type=\"perspective\">\n  <float name=\"fov\" value=\"abc\"/>\n</sensor>",
            3,
            &["<float name=\"fov\">", "expected a floating point number for attribute 'value', got 'abc'"],
        );
        assert_eq!(e.location.as_ref().map(|l| l.column), Some(3));
        scene_fails_at("<float name=\"x\" value=\"1.5f\"/>", 2, &["got '1.5f'"]);
        scene_fails_at("<float name=\"x\" value=\"nan\"/>", 2, &["got 'nan'"]);
    }

    #[test]
    fn error_bad_integer() {
        scene_fails_at(
            "\n<integer name=\"max_depth\" value=\"3.5\"/>",
            3,
            &["<integer name=\"max_depth\">", "expected an integer", "'3.5'"],
        );
    }

    #[test]
    fn error_bad_boolean() {
        scene_fails_at("<boolean name=\"b\" value=\"yes\"/>", 2, &["expected 'true' or 'false'", "'yes'"]);
    }

    #[test]
    fn error_bad_rgb_count() {
        scene_fails_at(
            "<bsdf type=\"diffuse\">\n<rgb name=\"reflectance\" value=\"0.1, 0.2\"/>\n</bsdf>",
            3,
            &["<rgb name=\"reflectance\">", "expected 1 or 3 numbers", "got 2"],
        );
        scene_fails_at("<rgb name=\"c\" value=\"0.1 x 0.3\"/>", 2, &["got 'x'"]);
    }

    #[test]
    fn spectrum_pairs_are_kept_for_the_plugin_to_convert() {
        let t = ok(&scene(r#"<bsdf type="diffuse"><spectrum name="r" value="400:0.1, 500:0.2 600:0.3"/></bsdf>"#));
        let Value::Spectrum(s) = prop(&t.root.children[0].object, "r") else { panic!("not a sampled spectrum") };
        assert_eq!(s.wavelengths(), [400.0, 500.0, 600.0]);
        assert_eq!(s.values(), [0.1, 0.2, 0.3]);
    }

    #[test]
    fn error_bad_spectrum_pairs() {
        scene_fails_at(
            "<bsdf type=\"diffuse\">\n<spectrum name=\"r\" value=\"400:0.1, 500\"/></bsdf>",
            3,
            &["<spectrum name=\"r\">", "expected wavelength:value pairs, got '500'"],
        );
        scene_fails_at("<spectrum name=\"r\" value=\"400:0.1, 500:x\"/>", 2, &["'500:x' as two numbers"]);
        scene_fails_at("<spectrum name=\"r\" value=\"400:1:2, 500:1\"/>", 2, &["got '400:1:2'"]);
        scene_fails_at(
            "<spectrum name=\"r\" value=\"500:0.1, 400:0.2\"/>",
            2,
            &["wavelengths must increase strictly, but 400 (pair 2) follows 500"],
        );
        scene_fails_at("<spectrum name=\"r\" value=\"500:0.1\"/>", 2, &["at least two", "got 1"]);
        scene_fails_at("<spectrum name=\"r\" value=\"400:0.1, 500:inf\"/>", 2, &["'500:inf' as two numbers"]);
        scene_fails_at("<spectrum name=\"r\" value=\"0.1 0.2\"/>", 2, &["a single number", "got 2"]);
        scene_fails_at("<spectrum name=\"r\" filename=\"x.spd\"/>", 2, &["spectrum file 'x.spd' not found"]);
        scene_fails_at("<spectrum name=\"r\" value=\"1\" filename=\"x.spd\"/>", 2, &["exactly one of"]);
        scene_fails_at(
            "<spectrum name=\"r\" type=\"srgb\"/>",
            2,
            &["unsupported spectrum plugin 'srgb'", "blackbody, d65"],
        );
    }

    #[test]
    fn error_point_mixing_and_missing() {
        scene_fails_at("<point name=\"p\" value=\"1 2 3\" x=\"1\"/>", 2, &["cannot mix"]);
        scene_fails_at("<vector name=\"v\"/>", 2, &["expected a 'value' attribute or 'x'/'y'/'z'"]);
    }
}
