//! `$name` variables: overrides, `<default>` elements and substitution in
//! attribute values.

use roxmltree::Node;

use crate::diagnostic::{Diagnostic, Result};
use crate::properties::tree::DeclaredDefault;

use super::document::{check_allowed, check_leaf, require, shorten, Attrs, FileContext};
use super::MAX_ATTRIBUTE_BYTES;

/// A `$variable`.
struct Variable {
    name: String,
    value: String,
    from_override: bool,
    used: bool,
}

/// The variables defined so far: the overrides, then `<default>`s in
/// document order (an override wins over a `<default>` of the same name).
pub(super) struct Variables {
    defined: Vec<Variable>,
    /// Every `<default>` element seen, overridden or not.
    pub(super) declared: Vec<DeclaredDefault>,
}

impl Variables {
    /// The overrides, `(name, value)` pairs; a later pair wins over an earlier
    /// one of the same name.
    pub(super) fn new(overrides: &[(String, String)]) -> Result<Self> {
        let mut defined: Vec<Variable> = Vec::new();
        for (name, value) in overrides {
            if name.is_empty() {
                return Err(Diagnostic::new(format!(
                    "override with an empty variable name (value '{}')",
                    shorten(value)
                )));
            }
            match defined.iter_mut().find(|p| &p.name == name) {
                Some(p) => p.value = value.clone(),
                None => defined.push(Variable {
                    name: name.clone(),
                    value: value.clone(),
                    from_override: true,
                    used: false,
                }),
            }
        }
        Ok(Variables { defined, declared: Vec::new() })
    }

    /// `<default name=".." value=".."/>`: defines `$name` unless it is
    /// already defined (by an override or an earlier `<default>`).
    pub(super) fn parse_default(&mut self, file: &FileContext, node: Node<'_, '_>, attrs: &Attrs) -> Result<()> {
        check_allowed(file, node, attrs, &["name", "value"])?;
        check_leaf(file, node)?;
        let name = require(file, node, attrs, "name")?;
        let value = require(file, node, attrs, "value")?;
        if name.is_empty() {
            return Err(file.err(node, "attribute 'name' must not be empty"));
        }
        if name.contains(',') {
            return Err(file.err(node, format!("invalid character ',' in variable name '{name}'")));
        }
        self.declared.push(DeclaredDefault {
            name: name.to_string(),
            value: value.to_string(),
            location: file.loc(node),
        });
        if !self.defined.iter().any(|p| p.name == name) {
            self.defined.push(Variable {
                name: name.to_string(),
                value: value.to_string(),
                from_override: false,
                used: true,
            });
        }
        Ok(())
    }

    /// A warning for each override no attribute referred to.
    pub(super) fn unused_override_warnings(&self) -> impl Iterator<Item = Diagnostic> + '_ {
        self.defined.iter().filter(|p| p.from_override && !p.used).map(|p| {
            Diagnostic::new(format!(
                "override '{}' is never used: no attribute of the scene refers to ${}",
                p.name, p.name
            ))
        })
    }

    /// The element's attributes, with `$variables` substituted.
    pub(super) fn attrs(&mut self, file: &FileContext, node: Node<'_, '_>) -> Result<Attrs> {
        let mut list = Vec::new();
        for a in node.attributes() {
            let value = self.substitute(file, node, a.name(), a.value())?;
            list.push((a.name().to_string(), value));
        }
        Ok(Attrs(list))
    }

    /// `raw` with each `$name` replaced by the longest defined name's value
    /// (substituted text is not substituted again).
    pub(super) fn substitute(
        &mut self,
        file: &FileContext,
        node: Node<'_, '_>,
        attr: &str,
        raw: &str,
    ) -> Result<String> {
        if !raw.contains('$') {
            return Ok(raw.to_string());
        }
        let mut out = String::new();
        let mut rest = raw;
        while let Some(pos) = rest.find('$') {
            out.push_str(&rest[..pos]);
            let after = &rest[pos + 1..];
            let best = self
                .defined
                .iter()
                .enumerate()
                .filter(|(_, p)| after.starts_with(p.name.as_str()))
                .max_by_key(|(_, p)| p.name.len())
                .map(|(i, _)| i);
            let Some(param) = best.and_then(|i| self.defined.get_mut(i)) else {
                let ident: String = after.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                let msg = if ident.is_empty() {
                    format!("stray '$' in attribute '{attr}' ('{}'): '$' starts a variable reference", shorten(raw))
                } else {
                    format!(
                        "undefined variable '${ident}' in attribute '{attr}' (declare it with \
                         <default name=\"{ident}\" value=\"...\"/> before its first use, or \
                         pass an override)"
                    )
                };
                return Err(file.err(node, msg));
            };
            param.used = true;
            out.push_str(&param.value);
            rest = &after[param.name.len()..];
            if out.len() > MAX_ATTRIBUTE_BYTES {
                return Err(file.err(
                    node,
                    format!(
                        "attribute '{attr}' is longer than {MAX_ATTRIBUTE_BYTES} bytes after \
                         variable substitution"
                    ),
                ));
            }
        }
        out.push_str(rest);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;

    #[test]
    fn defaults_and_overrides() {
        let text = scene(
            r#"<default name="spp" value="16"/>
<default name="spp2" value="99"/>
<default name="res" value="$spp0"/>
<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
<film type="hdrfilm"><integer name="a" value="$spp2"/><integer name="b" value="$res"/>
<string name="c" value="x$spp-$spp2$spp"/><string name="d" value="$free"/></film>"#,
        );
        let t = ok_with(&text, &[("free", "yes")]);
        assert!(t.warnings.is_empty(), "{:?}", t.warnings);
        let sampler = &t.root.children[0].object;
        assert_eq!(prop(sampler, "sample_count"), &Value::Integer(16));
        let film = &t.root.children[1].object;
        assert_eq!(prop(film, "a"), &Value::Integer(99));
        assert_eq!(prop(film, "b"), &Value::Integer(160));
        assert_eq!(prop(film, "c"), &Value::String("x16-9916".into()));
        assert_eq!(prop(film, "d"), &Value::String("yes".into()));

        // An override wins over the <default>.
        let t = ok_with(&text, &[("spp", "64"), ("free", "no")]);
        assert_eq!(prop(&t.root.children[0].object, "sample_count"), &Value::Integer(64));
        assert_eq!(prop(&t.root.children[1].object, "c"), &Value::String("x64-9964".into()));
    }

    #[test]
    fn substitution_applies_to_every_attribute() {
        let text = scene(
            r#"<default name="kind" value="sphere"/>
<default name="ang" value="90"/>
<shape type="$kind" id="s_$kind"><transform name="to_world"><rotate z="1" angle="$ang"/></transform></shape>
<shape type="x"><ref id="s_sphere" name="$kind"/></shape>"#,
        );
        let t = ok(&text);
        let s = &t.root.children[0].object;
        assert_eq!(s.plugin_type, "sphere");
        assert_eq!(s.id.as_deref(), Some("s_sphere"));
        let Value::Transform(m) = prop(s, "to_world") else { panic!("no transform") };
        assert!(close(m.transform_point3(DVec3::X), DVec3::Y));
        assert_eq!(t.root.children[1].object.children[0].name.as_deref(), Some("sphere"));
    }

    #[test]
    fn unused_override_warns() {
        let t = ok_with(&scene(""), &[("nope", "1")]);
        assert_eq!(t.warnings.len(), 1);
        assert!(t.warnings[0].message.contains("'nope' is never used"));
    }

    #[test]
    fn error_undefined_variable() {
        let e = scene_fails_at(
            r#"<default name="sppx" value="1"/>
<sampler type="independent">
    <integer name="sample_count" value="$spp"/>
</sampler>"#,
            4,
            &["undefined variable '$spp'", "'value'"],
        );
        assert!(e.to_string().starts_with("mem/test.xml:4:5: "), "{e}");
    }

    #[test]
    fn error_default_after_use() {
        scene_fails_at(
            r#"<integer name="x" value="$n"/>
<default name="n" value="1"/>"#,
            2,
            &["undefined variable '$n'"],
        );
    }

    #[test]
    fn error_stray_dollar() {
        scene_fails_at(r#"<string name="x" value="5$"/>"#, 2, &["stray '$'"]);
    }

    #[test]
    fn substitution_blowup_is_limited() {
        let big = "x".repeat(100_000);
        let text = scene(&format!(
            "<default name=\"a\" value=\"{big}\"/>\n<string name=\"s\" value=\"{}\"/>",
            "$a".repeat(20)
        ));
        fails_at(&text, 3, &["longer than"]);
    }

    #[test]
    fn empty_override_name_is_rejected() {
        let e = parse_with(&scene(""), &[("", "1")]).expect_err("empty name");
        assert!(e.message.contains("empty variable name"), "{e}");
    }
}
