//! Mitsuba's `shapegroup` and `instance` shapes (src/shapes/shapegroup.cpp,
//! src/shapes/instance.cpp, src/render/shapegroup.cpp of 3.9.1), by
//! flattening: each instance adds a copy of its group's shapes to the scene.
//!
//! A `shapegroup` holds shapes and is not rendered itself; an `instance`
//! places one. A member shape with its own `to_world` C, instanced with
//! `to_world` I, is built as that shape with `to_world` I·C: points
//! p ↦ I·C·p, normals by (I·C)⁻ᵀ, renormalized (what every shape does with its
//! `to_world`), so the instance is exactly the member moved by I. Each
//! member keeps its own BSDF (Mitsuba: "the material assignment specified
//! within the shape group is the one that matters"); a BSDF object shared by
//! several copies is built once.
//!
//! **Memory and load time**: penumbra has one BVH over world-space shapes,
//! with no level for a shared group, so every instance is a full copy: its
//! meshes are read, transformed and stored again, and enter the BVH as
//! their own triangles. Memory (~200 bytes per triangle with the BVH) and
//! load time grow as (number of instances) × (size of the group): a
//! 1-million-triangle group placed 100 times costs what 100 million
//! triangles do (≈ 20 GB), where Mitsuba keeps one copy and one BVH per
//! group. Each copy's mesh is checked against the memory available, as any
//! mesh is.
//!
//! `shapegroup`:
//!
//! | Parameter      | Type  | Default | Meaning                                   |
//! |----------------|-------|---------|-------------------------------------------|
//! | (nested shape) | shape | —       | one or more shapes made available for instancing |
//!
//! `instance`:
//!
//! | Parameter           | Type       | Default  | Meaning                          |
//! |---------------------|------------|----------|----------------------------------|
//! | (nested shapegroup) | shapegroup | —        | the group placed (a `<ref>` to it, or inline); exactly one |
//! | `to_world`          | transform  | identity | group space → world              |
//!
//! As in Mitsuba, a shapegroup may hold only shapes, and no shapegroup, no
//! instance and no shape with an emitter; an instance holds exactly one
//! shapegroup and nothing else (no BSDF, no emitter).

use std::sync::Arc;

use glam::DMat4;

use crate::diagnostic::{Diagnostic, Result};
use crate::properties::{describe, Props, SceneObject};

/// The members of a `shapegroup`, checked as Mitsuba checks them.
pub(super) fn shapegroup_members<'o>(props: &Props<'o>, group: &'o SceneObject) -> Result<Vec<&'o Arc<SceneObject>>> {
    for child in &group.children {
        let member = &child.object;
        let refused = if member.tag != "shape" {
            format!("only shapes can be placed in a shapegroup, got {}", describe(member))
        } else if member.plugin_type == "shapegroup" {
            "a shapegroup cannot hold another shapegroup (Mitsuba: nested ShapeGroup is not permitted)".to_string()
        } else if member.plugin_type == "instance" {
            "a shapegroup cannot hold an instance (Mitsuba: nested instancing is not permitted)".to_string()
        } else if let Some(emitter) = member.children.iter().find(|c| c.object.tag == "emitter") {
            return Err(Diagnostic::at(
                emitter.location.clone(),
                format!(
                    "{}: a shape in a shapegroup cannot carry an emitter (Mitsuba: instancing of emitters is \
                     not supported)",
                    describe(member)
                ),
            ));
        } else {
            continue;
        };
        return Err(Diagnostic::at(child.location.clone(), format!("{}: {refused}", props.describe())));
    }
    Ok(props.children("shape"))
}

/// An `instance`: the group it places and where.
pub(super) struct Instance<'o> {
    /// The `shapegroup` placed.
    pub group: &'o Arc<SceneObject>,
    /// Group space → world.
    pub to_world: DMat4,
}

impl<'o> Instance<'o> {
    /// Reads `to_world` and the one nested `shapegroup`.
    pub(super) fn from_props(props: &Props<'o>, instance: &'o SceneObject) -> Result<Self> {
        let to_world = props.transform("to_world")?;
        let mut group = None;
        for child in &instance.children {
            let object = &child.object;
            if object.tag != "shape" || object.plugin_type != "shapegroup" {
                return Err(Diagnostic::at(
                    child.location.clone(),
                    format!(
                        "{}: only a shapegroup can be specified in an instance, got {}",
                        props.describe(),
                        describe(object)
                    ),
                ));
            }
            if group.is_some() {
                return Err(Diagnostic::at(
                    child.location.clone(),
                    format!("{}: only a single shapegroup can be specified per instance", props.describe()),
                ));
            }
            group = Some(object);
        }
        let group = group.ok_or_else(|| props.error("a reference to a 'shapegroup' must be specified"))?;
        props.children("shape");
        Ok(Instance { group, to_world })
    }
}

#[cfg(test)]
mod tests {
    use crate::loader::load_str;
    use std::path::Path;

    /// Loads `body` inside a scene with a camera and a light; the error text.
    fn load(body: &str) -> std::result::Result<crate::loader::LoadedScene, String> {
        let xml = format!(
            r#"<scene version="3.0.0">
<sensor type="perspective"><transform name="to_world"><lookat origin="0,0,10" target="0,0,0" up="0,1,0"/></transform>
<film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
<emitter type="constant"/>
{body}
</scene>"#
        );
        load_str(&xml, Path::new("instances.xml"), &[]).map_err(|e| e.to_string())
    }

    const GROUP: &str = r#"<shape type="shapegroup" id="g">
  <shape type="rectangle"><transform name="to_world"><translate x="1"/></transform></shape>
  <shape type="sphere"><float name="radius" value="0.5"/></shape>
</shape>"#;

    #[test]
    fn a_group_alone_is_not_rendered() {
        let scene = load(GROUP).unwrap().scene;
        assert!(scene.shapes.is_empty());
    }

    #[test]
    fn each_instance_places_the_members_with_the_composed_transform() {
        let body = format!(
            r#"{GROUP}
<shape type="instance"><ref id="g"/></shape>
<shape type="instance"><ref id="g"/><transform name="to_world"><scale value="2"/><translate y="3"/></transform></shape>"#
        );
        let loaded = load(&body).unwrap();
        let shapes = &loaded.scene.shapes;
        assert_eq!(shapes.len(), 4);
        // Render space is world translated by −camera = (0, 0, −10).
        let offset = glam::Vec3::new(0.0, 0.0, 10.0);
        let (crate::geometry::ShapeGeometry::Mesh(a), crate::geometry::ShapeGeometry::Mesh(b)) =
            (&shapes[0].geometry, &shapes[2].geometry)
        else {
            panic!("the rectangles come first");
        };
        for (p, q) in a.positions.iter().zip(&b.positions) {
            // q = translate(0, 3, 0) · scale(2) · p (p in world = a + offset).
            let expected = (*p + offset) * 2.0 + glam::Vec3::new(0.0, 3.0, 0.0) - offset;
            assert!((*q - expected).abs().max_element() < 1e-5, "{q} vs {expected}");
        }
        assert!((b.area() - 4.0 * a.area()).abs() < 1e-4);
        let crate::geometry::ShapeGeometry::Sphere(s) = &shapes[3].geometry else { panic!("a sphere") };
        assert!((s.radius - 1.0).abs() < 1e-6 && (s.center - glam::Vec3::new(0.0, 3.0, -10.0)).length() < 1e-5);
        // Both copies wear one material (the default diffuse).
        assert_eq!(shapes[0].material, shapes[2].material);
    }

    #[test]
    fn an_inline_group_works_too() {
        let body = r#"<shape type="instance"><shape type="shapegroup"><shape type="cube"/></shape></shape>"#;
        assert_eq!(load(body).unwrap().scene.shapes.len(), 1);
    }

    #[test]
    fn what_mitsuba_forbids_is_refused() {
        let cases = [
            (
                r#"<shape type="shapegroup"><shape type="rectangle"><emitter type="area"/></shape></shape>"#,
                "instances.xml:5:",
                "cannot carry an emitter",
            ),
            (
                r#"<shape type="shapegroup"><shape type="shapegroup"/></shape>"#,
                "instances.xml:5:",
                "cannot hold another shapegroup",
            ),
            (
                &format!(
                    "{GROUP}\n<shape type=\"shapegroup\"><shape type=\"instance\"><ref id=\"g\"/></shape></shape>"
                ),
                "instances.xml:9:",
                "cannot hold an instance",
            ),
            (r#"<shape type="shapegroup"><bsdf type="diffuse"/></shape>"#, "instances.xml:5:", "only shapes"),
            (r#"<shape type="instance"/>"#, "instances.xml:5:", "a reference to a 'shapegroup' must be specified"),
            (
                &format!("{GROUP}\n<shape type=\"instance\"><ref id=\"g\"/><bsdf type=\"diffuse\"/></shape>"),
                "instances.xml:9:",
                "only a shapegroup can be specified in an instance, got <bsdf type=\"diffuse\">",
            ),
            (
                &format!("{GROUP}\n<shape type=\"instance\"><ref id=\"g\"/><ref id=\"g\"/></shape>"),
                "instances.xml:9:",
                "only a single shapegroup",
            ),
            (r#"<shape type="instance"><shape type="cube"/></shape>"#, "instances.xml:5:", "got <shape type=\"cube\">"),
        ];
        for (body, location, message) in cases {
            let e = match load(body) {
                Ok(_) => panic!("{body} loaded"),
                Err(e) => e,
            };
            assert!(e.contains(location) && e.contains(message), "{body}: {e}");
        }
    }
}
