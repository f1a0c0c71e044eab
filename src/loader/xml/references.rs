//! Ids, `<ref>` and `<alias>`, and resolving references into the finished
//! tree of shared [`SceneObject`]s.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use roxmltree::Node;

use crate::diagnostic::{Diagnostic, Location, Result};

use super::document::{check_allowed, check_leaf, require, Attrs, FileContext};
use super::includes::search_order;
use super::parser::Parser;
use super::{Child, Property, SceneObject, MAX_OBJECT_DEPTH};

/// An object as parsed, before references are resolved.
pub(super) struct RawObject {
    pub(super) tag: String,
    pub(super) plugin_type: String,
    pub(super) id: Option<String>,
    pub(super) name: Option<String>,
    pub(super) location: Location,
    pub(super) properties: Vec<Property>,
    pub(super) children: Vec<RawChild>,
    /// The declaring file's directory, then the including files' ones.
    pub(super) dirs: Arc<Vec<PathBuf>>,
}

/// What a child slot holds before references are resolved.
pub(super) enum Target {
    /// The object at this index, declared inline.
    Inline(usize),
    /// The object with this id, declared anywhere.
    Ref(String),
}

/// A child of a [`RawObject`].
pub(super) struct RawChild {
    pub(super) name: Option<String>,
    pub(super) target: Target,
    pub(super) location: Location,
}

/// The object an id names, and where the id is declared.
pub(super) struct IdEntry {
    object: usize,
    location: Location,
}

impl Parser {
    /// Declares `id` for the object at index `object`; ids are unique.
    pub(super) fn register_id(
        &mut self,
        file: &FileContext,
        node: Node<'_, '_>,
        id: &str,
        object: usize,
    ) -> Result<()> {
        if let Some(previous) = self.ids.get(id) {
            return Err(file.err(node, format!("duplicate id '{id}' (first declared at {})", previous.location)));
        }
        self.ids.insert(id.to_string(), IdEntry { object, location: file.loc(node) });
        Ok(())
    }

    /// The `id` attribute, checked (and renamed for pre-2.0 files).
    pub(super) fn id_attr(&mut self, file: &FileContext, node: Node<'_, '_>, attrs: &Attrs) -> Result<Option<String>> {
        let Some(id) = attrs.get("id") else {
            return Ok(None);
        };
        if id.is_empty() {
            return Err(file.err(node, "attribute 'id' must not be empty"));
        }
        if id.starts_with('_') {
            if file.upgrade {
                let new_id = format!("ID{id}__UPGR");
                self.warnings.push(Diagnostic::at(
                    file.loc(node),
                    format!("changing identifier '{id}' to '{new_id}' (leading underscores are reserved)"),
                ));
                return Ok(Some(new_id));
            }
            return Err(
                file.err(node, format!("invalid id '{id}': leading underscores are reserved for internal identifiers"))
            );
        }
        Ok(Some(id.to_string()))
    }

    /// `<ref id=".." name=".."/>`, a child slot filled by the object `id`:
    /// checks the element and returns the id.
    pub(super) fn parse_ref(&mut self, file: &FileContext, node: Node<'_, '_>, attrs: &Attrs) -> Result<String> {
        check_allowed(file, node, attrs, &["id", "name"])?;
        check_leaf(file, node)?;
        self.id_attr(file, node, attrs)?.ok_or_else(|| file.err(node, "missing required attribute 'id'"))
    }

    /// `<alias id="a" as="b"/>`: `b` names the (already declared) object `a`.
    pub(super) fn parse_alias(&mut self, file: &FileContext, node: Node<'_, '_>, attrs: &Attrs) -> Result<()> {
        check_allowed(file, node, attrs, &["id", "as"])?;
        check_leaf(file, node)?;
        require(file, node, attrs, "id")?;
        let as_id = require(file, node, attrs, "as")?.to_string();
        let id = self.id_attr(file, node, attrs)?.unwrap_or_default();
        let Some(object) = self.ids.get(&id).map(|e| e.object) else {
            return Err(
                file.err(node, format!("unknown id '{id}' (an <alias> must refer to an object declared before it)"))
            );
        };
        if as_id.is_empty() {
            return Err(file.err(node, "attribute 'as' must not be empty"));
        }
        self.register_id(file, node, &as_id, object)
    }
}

/// A shared list of directories.
type Dirs = Arc<Vec<PathBuf>>;

/// Turns the parsed [`RawObject`]s into the tree of [`SceneObject`]s:
/// follows `<ref>`s (an object referenced twice is one `Arc`), rejects
/// unknown ids, cycles and graphs deeper than [`MAX_OBJECT_DEPTH`], and
/// computes each object's search paths.
pub(super) struct ReferenceResolver {
    objects: Vec<Option<RawObject>>,
    ids: HashMap<String, IdEntry>,
    path_dirs: Vec<PathBuf>,
    /// Finished objects and their height (longest chain of objects below).
    memo: Vec<Option<(Arc<SceneObject>, usize)>>,
    /// Search paths per file-directory chain, keyed by the chain's address
    /// (the chain is kept alive in the value so the address stays unique).
    search_paths: HashMap<usize, (Dirs, Dirs)>,
}

impl ReferenceResolver {
    /// A resolver for the parsed `objects` (every slot filled), their `ids`
    /// and the document's `<path>` directories.
    pub(super) fn new(objects: Vec<Option<RawObject>>, ids: HashMap<String, IdEntry>, path_dirs: Vec<PathBuf>) -> Self {
        let mut memo = Vec::new();
        memo.resize_with(objects.len(), || None);
        ReferenceResolver { objects, ids, path_dirs, memo, search_paths: HashMap::new() }
    }

    /// The finished object at `index` (at depth `depth` of the graph) and its
    /// height (the longest chain of objects below it).
    pub(super) fn build(&mut self, index: usize, depth: usize) -> Result<(Arc<SceneObject>, usize)> {
        if let Some(Some(done)) = self.memo.get(index) {
            return Ok(done.clone());
        }
        let Some(raw) = self.objects.get_mut(index).and_then(Option::take) else {
            return Err(Diagnostic::new("internal error: object graph is inconsistent"));
        };
        let too_deep = || {
            Diagnostic::at(
                raw.location.clone(),
                format!("objects are nested too deeply (limit {MAX_OBJECT_DEPTH} levels, counting <ref>s)"),
            )
        };
        if depth > MAX_OBJECT_DEPTH {
            return Err(too_deep());
        }
        let mut height = 0;
        let mut children = Vec::with_capacity(raw.children.len());
        for child in raw.children.iter() {
            let target = match &child.target {
                Target::Inline(i) => *i,
                Target::Ref(id) => match self.ids.get(id) {
                    Some(entry) => entry.object,
                    None => {
                        return Err(Diagnostic::at(
                            child.location.clone(),
                            format!("<ref id=\"{id}\">: unknown id '{id}'"),
                        ))
                    }
                },
            };
            let finished = matches!(self.memo.get(target), Some(Some(_)));
            let pending = matches!(self.objects.get(target), Some(Some(_)));
            if !finished && !pending {
                let id = match &child.target {
                    Target::Ref(id) => id.as_str(),
                    Target::Inline(_) => "",
                };
                return Err(Diagnostic::at(
                    child.location.clone(),
                    format!(
                        "<ref id=\"{id}\">: reference cycle: the object with id '{id}' contains \
                         this reference"
                    ),
                ));
            }
            let (object, h) = self.build(target, depth + 1)?;
            height = height.max(h + 1);
            children.push(Child { name: child.name.clone(), object, location: child.location.clone() });
        }
        if height > MAX_OBJECT_DEPTH {
            return Err(too_deep());
        }
        let search_paths = self.search_paths_for(&raw.dirs);
        let object = Arc::new(SceneObject {
            tag: raw.tag,
            plugin_type: raw.plugin_type,
            id: raw.id,
            name: raw.name,
            location: raw.location,
            properties: raw.properties,
            children,
            search_paths,
        });
        if let Some(slot) = self.memo.get_mut(index) {
            *slot = Some((object.clone(), height));
        }
        Ok((object, height))
    }

    /// The search paths of an object whose file-directory chain is `dirs`.
    fn search_paths_for(&mut self, dirs: &Arc<Vec<PathBuf>>) -> Arc<Vec<PathBuf>> {
        let key = Arc::as_ptr(dirs) as usize;
        if let Some((_, paths)) = self.search_paths.get(&key) {
            return paths.clone();
        }
        let paths = Arc::new(search_order(dirs, &self.path_dirs));
        self.search_paths.insert(key, (dirs.clone(), paths.clone()));
        paths
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;

    #[test]
    fn refs_share_objects_and_allow_forward_references() {
        let t = ok(&scene(
            r#"<bsdf type="diffuse" id="white"/>
<shape type="a"><ref id="white"/></shape>
<shape type="b">
  <ref name="interior" id="glass"/>
</shape>
<shape type="c"><bsdf type="dielectric" id="glass"/></shape>
<alias id="white" as="blanc"/>
<shape type="d"><ref id="blanc"/></shape>"#,
        ));
        let c = &t.root.children;
        assert_eq!(c.len(), 5);
        let white = &c[0].object;
        assert!(Arc::ptr_eq(white, &c[1].object.children[0].object));
        assert!(Arc::ptr_eq(white, &c[4].object.children[0].object));
        let r = &c[2].object.children[0];
        assert_eq!(r.name.as_deref(), Some("interior"));
        assert_eq!(r.location.line, 5);
        assert_eq!(r.object.plugin_type, "dielectric");
        assert!(Arc::ptr_eq(&r.object, &c[3].object.children[0].object));
    }

    #[test]
    fn error_unknown_ref() {
        scene_fails_at(
            r#"<shape type="a">

  <ref id="nothing"/>
</shape>"#,
            4,
            &["unknown id 'nothing'"],
        );
    }

    #[test]
    fn error_duplicate_id() {
        scene_fails_at(
            r#"<bsdf type="diffuse" id="m"/>
<shape type="a">
  <bsdf type="conductor" id="m"/>
</shape>"#,
            4,
            &["duplicate id 'm'", "mem/test.xml:2:1"],
        );
    }

    #[test]
    fn error_reference_cycle() {
        scene_fails_at(
            r#"<bsdf type="blend" id="a">
  <bsdf type="twosided" id="b"><ref id="a"/></bsdf>
</bsdf>"#,
            3,
            &["reference cycle"],
        );
    }

    #[test]
    fn error_alias_unknown() {
        scene_fails_at("\n<alias id=\"x\" as=\"y\"/>", 3, &["unknown id 'x'"]);
    }

    #[test]
    fn long_reference_chains_are_limited() {
        let mut body = String::from("<bsdf type=\"b\" id=\"b0\"/>\n");
        for i in 1..400 {
            body.push_str(&format!("<bsdf type=\"b\" id=\"b{i}\"><ref id=\"b{}\"/></bsdf>\n", i - 1));
        }
        let e = fails(&scene(&body));
        assert!(e.message.contains("nested too deeply"), "{e}");
        // A short chain is fine.
        let t = ok(&scene("<bsdf type=\"b\" id=\"b0\"/><bsdf type=\"b\" id=\"b1\"><ref id=\"b0\"/></bsdf>"));
        assert_eq!(t.root.children.len(), 2);
    }
}
