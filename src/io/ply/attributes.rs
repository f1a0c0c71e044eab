//! Mitsuba's mesh attributes from the extra properties of a PLY element
//! (Mitsuba 3.9.1 `src/shapes/ply.h`, `find_other_fields`), and the value
//! an attribute field takes.
//!
//! Of an element's properties that Mitsuba does not reserve (positions,
//! normals, uvs, vertex indices), it groups:
//!
//! * `r, g, b` (or `red, green, blue`, which it renames), with `a` (`alpha`)
//!   if present, anywhere in the element: `{vertex|face}_color` (3 or 4
//!   channels);
//! * consecutive properties `{prefix}_{postfix}` whose postfixes run through
//!   one of the sequences `x y z w`, `r g b a`, `0 1 2 3`, `1 2 3 4`: one
//!   attribute `{vertex|face}_{prefix}` (`…_{prefix}_color` for `r g b`),
//!   kept only with 1 or 3 channels.
//!
//! Everything else is ignored with Mitsuba's warning. The scan below is a
//! transliteration of Mitsuba's, quirks included (after an invalid postfix
//! sequence it skips one property more than the attribute's own).

use std::collections::HashSet;

use super::header::Scalar;

/// The postfix sequences: `POSTFIXES[k][j]` is the k-th postfix of category
/// j (x y z w, r g b a, 0 1 2 3, 1 2 3 4).
const POSTFIXES: [&[u8; 4]; 4] = [b"xr01", b"yg12", b"zb23", b"wa34"];
/// The category of `r g b a`, whose attributes are named `…_color`.
const COLOR_CATEGORY: usize = 1;

/// One attribute found in an element: its Mitsuba name and the indices (in
/// the element's property list) of its channels, in order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct AttributeGroup {
    pub name: String,
    pub fields: Vec<usize>,
}

/// The attributes of an element whose properties have Mitsuba's field
/// `names` (after its renames; a list property is named `NAME.count`), as
/// Mitsuba's `find_other_fields` finds them; `kind` is `vertex_` or
/// `face_`. Warnings (Mitsuba's) go to `warnings`.
pub(super) fn group_attributes(
    kind: &str,
    names: &[String],
    reserved: &[&str],
    warnings: &mut Vec<String>,
) -> Vec<AttributeGroup> {
    let find = |name: &str| names.iter().position(|n| n == name);
    let mut groups = Vec::new();
    if let [Some(r), Some(g), Some(b)] = ["r", "g", "b"].map(find) {
        let mut fields = vec![r, g, b];
        fields.extend(find("a"));
        groups.push(AttributeGroup { name: format!("{kind}color"), fields });
    }
    let reserved: HashSet<&str> = reserved.iter().copied().chain(["r", "g", "b", "a"]).collect();

    let mut encountered: HashSet<&str> = HashSet::new();
    let mut prefix: &str = "";
    let mut category = 0usize;
    let mut level = 0usize;
    let mut reading = false;
    let count = names.len();
    let mut i = 0usize;
    while i < count {
        let name = names[i].as_str();
        if reserved.contains(name) {
            i += 1;
            continue;
        }
        let (this_prefix, ch) = match name.rfind('_') {
            Some(pos) if name.len() == pos + 2 => (&name[..pos], name.as_bytes()[pos + 1]),
            found => {
                let why = match found {
                    None => "attributes without postfix are not handled for now",
                    Some(_) => "attribute postfix can only be one letter long",
                };
                warnings.push(format!("{why}: attribute \"{name}\" ignored"));
                if reading {
                    flush(kind, names, (prefix, category, level), &mut encountered, &mut groups, warnings);
                    (reading, level) = (false, 0);
                }
                i += 1;
                continue;
            }
        };
        if reading && this_prefix != prefix {
            flush(kind, names, (prefix, category, level), &mut encountered, &mut groups, warnings);
            (reading, level) = (false, 0);
        }
        if !reading && encountered.contains(this_prefix) {
            warnings.push(format!("attribute prefix has already been encountered: attribute \"{name}\" ignored"));
            while i < count && names[i].starts_with(this_prefix) {
                i += 1;
            }
            // Mitsuba's loop then steps past one more property.
            i += 1;
            continue;
        }
        if !reading {
            let Some(j) = POSTFIXES[0].iter().position(|&c| c == ch) else {
                warnings.push(format!("attribute can't start with postfix {}", ch as char));
                i += 1;
                continue;
            };
            (reading, category, prefix) = (true, j, this_prefix);
        } else if level >= POSTFIXES.len() || ch != POSTFIXES[level][category] {
            warnings.push(format!("attribute postfix sequence is invalid: attribute \"{kind}{prefix}\" ignored"));
            (reading, level) = (false, 0);
            prefix = "";
            while i < count && names[i].starts_with(this_prefix) {
                i += 1;
            }
            if i == count {
                break;
            }
        }
        level += 1;
        i += 1;
    }
    if reading {
        flush(kind, names, (prefix, category, level), &mut encountered, &mut groups, warnings);
    }
    groups
}

/// Mitsuba's `flush_attribute`: the attribute being read, `prefix` with
/// `level` channels of postfix `category`, kept if it has 1 or 3 channels
/// (its channels found by name, `{prefix}_{postfix}`), its prefix then
/// marked as encountered.
fn flush<'a>(
    kind: &str,
    names: &[String],
    (prefix, category, level): (&'a str, usize, usize),
    encountered: &mut HashSet<&'a str>,
    groups: &mut Vec<AttributeGroup>,
    warnings: &mut Vec<String>,
) {
    if level != 1 && level != 3 {
        warnings.push(format!(
            "attribute must have either 1 or 3 fields (had {level}): attribute \"{kind}{prefix}\" ignored"
        ));
        return;
    }
    let find = |name: &str| names.iter().position(|n| n == name);
    let fields: Option<Vec<usize>> =
        (0..level).map(|k| find(&format!("{prefix}_{}", POSTFIXES[k][category] as char))).collect();
    if let Some(fields) = fields {
        let color = if category == COLOR_CATEGORY { "_color" } else { "" };
        groups.push(AttributeGroup { name: format!("{kind}{prefix}{color}"), fields });
    }
    encountered.insert(prefix);
}

/// The value Mitsuba 3.9.1 gives an attribute field of type `s` holding `v`:
/// floats as they are, `uchar` by value, other integers normalized by their
/// type's largest value and decoded from sRGB (its header marks integer
/// fields `Normalized | Gamma`, which its converter applies to all but
/// 8-bit unsigned fields; measured with Mitsuba 3.9.1).
#[inline]
pub(super) fn attribute_value(v: f64, s: Scalar) -> f32 {
    let max = match s {
        Scalar::F32 | Scalar::F64 | Scalar::U8 => return v as f32,
        Scalar::I8 => i8::MAX as f64,
        Scalar::I16 => i16::MAX as f64,
        Scalar::U16 => u16::MAX as f64,
        Scalar::I32 => i32::MAX as f64,
        Scalar::U32 => u32::MAX as f64,
    };
    let x = (v / max) as f32;
    if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The attributes (name, field indices) of properties `names`, with
    /// Mitsuba's vertex reservations.
    fn groups(names: &[&str]) -> Vec<(String, Vec<usize>)> {
        let names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
        let reserved = ["x", "y", "z", "nx", "ny", "nz", "u", "v"];
        group_attributes("vertex_", &names, &reserved, &mut Vec::new())
            .into_iter()
            .map(|g| (g.name, g.fields))
            .collect()
    }

    fn named(list: &[(&str, &[usize])]) -> Vec<(String, Vec<usize>)> {
        list.iter().map(|(n, f)| (n.to_string(), f.to_vec())).collect()
    }

    /// Each case was loaded by Mitsuba 3.9.1 (`mi.load_dict` of a `ply`,
    /// then `mi.traverse`): the same attributes come out.
    #[test]
    fn groups_properties_as_mitsuba_does() {
        let xyz = ["x", "y", "z"];
        let with =
            |rest: &[&'static str]| -> Vec<&'static str> { xyz.iter().copied().chain(rest.iter().copied()).collect() };
        assert_eq!(groups(&with(&["r", "g", "b"])), named(&[("vertex_color", &[3, 4, 5])]));
        assert_eq!(groups(&with(&["r", "g", "b", "a"])), named(&[("vertex_color", &[3, 4, 5, 6])]));
        assert_eq!(groups(&with(&["foo_r", "foo_g", "foo_b"])), named(&[("vertex_foo_color", &[3, 4, 5])]));
        assert_eq!(groups(&with(&["color_0", "color_1", "color_2"])), named(&[("vertex_color", &[3, 4, 5])]));
        assert_eq!(groups(&with(&["c_1", "c_2", "c_3"])), named(&[("vertex_c", &[3, 4, 5])]));
        assert_eq!(groups(&with(&["w_x", "bar"])), named(&[("vertex_w", &[3])]));
        // 2 or 4 channels: ignored.
        assert_eq!(groups(&with(&["c_x", "c_y"])), named(&[]));
        assert_eq!(groups(&with(&["c_x", "c_y", "c_z", "c_w"])), named(&[]));
        // A sequence must start at its first postfix.
        assert_eq!(groups(&with(&["c_y", "c_z", "c_w"])), named(&[]));
        // A prefix seen before is ignored (and so is what follows it).
        assert_eq!(groups(&with(&["c_x", "d_x", "c_y"])), named(&[("vertex_c", &[3]), ("vertex_d", &[4])]));
        // An invalid sequence drops the attribute and the next property.
        assert_eq!(groups(&with(&["c_x", "c_z", "e_x"])), named(&[]));
        // Colors first, then the others in order.
        assert_eq!(
            groups(&with(&["r", "g", "b", "foo_r", "foo_g", "foo_b"])),
            named(&[("vertex_color", &[3, 4, 5]), ("vertex_foo_color", &[6, 7, 8])])
        );
        // Mitsuba's own test mesh (mitsuba-data tests/scenes/mesh_attributes).
        let names = with(&["nx", "ny", "nz", "u", "v", "color_0", "color_1", "color_2"]);
        assert_eq!(groups(&names), named(&[("vertex_color", &[8, 9, 10])]));
    }

    /// Field values as Mitsuba 3.9.1 stores them (measured: `uchar` 200 is
    /// 200; `char` 100 is 0.5826935; `short` 1 is 2.3621137e-6; `int` 200 is
    /// 7.208379e-9; `char` −100 is −0.060944393).
    #[test]
    fn integer_fields_are_converted_as_mitsuba_converts_them() {
        assert_eq!(attribute_value(200.0, Scalar::U8), 200.0);
        assert_eq!(attribute_value(0.25, Scalar::F32), 0.25);
        for (v, s, want) in [
            (100.0, Scalar::I8, 0.582_693_5f32),
            (1.0, Scalar::I16, 2.362_113_7e-6),
            (1.0, Scalar::U16, 1.181_038_9e-6),
            (200.0, Scalar::I32, 7.208_379e-9),
            (1.0, Scalar::U32, 1.802_094_8e-11),
            (-100.0, Scalar::I8, -0.060_944_393),
            (127.0, Scalar::I8, 1.0),
        ] {
            let got = attribute_value(v, s);
            assert!((got - want).abs() <= 4e-7 * want.abs(), "{v} {s:?}: {got} vs Mitsuba's {want}");
        }
    }
}
