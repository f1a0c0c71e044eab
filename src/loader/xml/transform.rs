//! `<transform>` elements: `translate`, `rotate`, `scale`, `matrix` and
//! `lookat` operations, composed in document order (`M = op * M`), built by
//! [`crate::math::transform`].

use glam::{DMat4, DVec3};
use roxmltree::{Node, NodeType};

use crate::diagnostic::Result;
use crate::math::transform;

use super::document::{check_allowed, check_leaf, require, Attrs, FileContext};
use super::values::{exactly3, number, numbers, xyz};
use super::variables::Variables;

pub(super) const TRANSFORM_OPS: [&str; 5] = ["translate", "rotate", "scale", "matrix", "lookat"];

/// The matrix of a `<transform>` element: its operations applied in document
/// order, each multiplying from the left (`M = op * M`).
pub(super) fn parse_transform(variables: &mut Variables, file: &FileContext, node: Node<'_, '_>) -> Result<DMat4> {
    let mut matrix = DMat4::IDENTITY;
    for op in node.children() {
        match op.node_type() {
            NodeType::Element => {}
            _ => continue, // text is ignored, as in Mitsuba
        }
        let tag = file.tag(op);
        if !TRANSFORM_OPS.contains(&tag.as_str()) {
            return Err(file.err(
                op,
                format!("<{tag}> cannot occur inside a <transform>; expected one of: {}", TRANSFORM_OPS.join(", ")),
            ));
        }
        let attrs = variables.attrs(file, op)?;
        check_leaf(file, op)?;
        let m = transform_op(file, op, &tag, &attrs)?;
        matrix = m * matrix;
    }
    if !matrix.is_finite() {
        return Err(file.err(node, "the resulting matrix is not finite"));
    }
    Ok(matrix)
}

/// One operation of a `<transform>`.
fn transform_op(file: &FileContext, node: Node<'_, '_>, tag: &str, attrs: &Attrs) -> Result<DMat4> {
    let missing = || file.err(node, "expected a 'value' attribute or 'x'/'y'/'z' attributes");
    match tag {
        "translate" => {
            check_allowed(file, node, attrs, &["value", "x", "y", "z"])?;
            let v = xyz(file, node, attrs, "value", 0.0)?.ok_or_else(missing)?;
            Ok(transform::translate(v))
        }
        "scale" => {
            check_allowed(file, node, attrs, &["value", "x", "y", "z"])?;
            let v = xyz(file, node, attrs, "value", 1.0)?.ok_or_else(missing)?;
            Ok(transform::scale(v))
        }
        "rotate" => {
            check_allowed(file, node, attrs, &["angle", "axis", "value", "x", "y", "z"])?;
            let angle = number(file, node, "angle", require(file, node, attrs, "angle")?)?;
            let key = if attrs.has("axis") {
                if attrs.has("value") {
                    return Err(file.err(node, "cannot mix attributes 'axis' and 'value'"));
                }
                "axis"
            } else {
                "value"
            };
            let axis = xyz(file, node, attrs, key, 0.0)?.unwrap_or(DVec3::ZERO);
            if axis.length_squared() == 0.0 {
                return Err(file.err(node, "rotation axis is zero"));
            }
            Ok(transform::rotate(axis, angle))
        }
        "matrix" => {
            check_allowed(file, node, attrs, &["value"])?;
            let s = require(file, node, attrs, "value")?;
            let n = numbers(file, node, "value", s)?;
            transform::matrix_from_rows(&n).ok_or_else(|| {
                file.err(node, format!("expected 16 (4x4) or 9 (3x3) numbers for attribute 'value', got {}", n.len()))
            })
        }
        "lookat" => {
            check_allowed(file, node, attrs, &["origin", "target", "up"])?;
            require(file, node, attrs, "origin")?;
            require(file, node, attrs, "target")?;
            let origin = exactly3(file, node, attrs, "origin")?.unwrap_or_default();
            let target = exactly3(file, node, attrs, "target")?.unwrap_or_default();
            let up = exactly3(file, node, attrs, "up")?;
            transform::look_at(origin, target, up).map_err(|why| file.err(node, format!("degenerate lookat: {why}")))
        }
        _ => Err(file.err(node, format!("unknown transform operation <{tag}>"))),
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;

    #[test]
    fn transform_composition_scale_rotate_translate() {
        let m = mat(r#"<scale value="2"/><rotate z="1" angle="90"/><translate x="1" y="2" z="3"/>"#);
        // T * R * S, hand computed.
        assert_mat_rows(m, [[0.0, -2.0, 0.0, 1.0], [2.0, 0.0, 0.0, 2.0], [0.0, 0.0, 2.0, 3.0], [0.0, 0.0, 0.0, 1.0]]);
        // (1,0,0) -> scale (2,0,0) -> rotate (0,2,0) -> translate (1,4,3).
        assert!(close(m.transform_point3(DVec3::X), DVec3::new(1.0, 4.0, 3.0)));
        // The other order: translate first, then rotate, then scale.
        let m = mat(r#"<translate value="1 2 3"/><rotate axis="0 0 1" angle="90"/><scale x="2" y="3"/>"#);
        // (1,0,0) -> (2,2,3) -> (-2,2,3) -> (-4,6,3)
        assert!(close(m.transform_point3(DVec3::X), DVec3::new(-4.0, 6.0, 3.0)));
    }

    #[test]
    fn transform_ops() {
        assert_mat_rows(
            mat(r#"<translate y="5"/>"#),
            [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 5.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]],
        );
        assert_mat_rows(
            mat(r#"<scale z="4"/>"#),
            [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 4.0, 0.0], [0.0, 0.0, 0.0, 1.0]],
        );
        assert_mat_rows(
            mat(r#"<scale value="1, 2, 3"/>"#),
            [[1.0, 0.0, 0.0, 0.0], [0.0, 2.0, 0.0, 0.0], [0.0, 0.0, 3.0, 0.0], [0.0, 0.0, 0.0, 1.0]],
        );
        // Rotation about +y by 90 degrees takes +x to -z (right-handed).
        let m = mat(r#"<rotate y="1" angle="90"/>"#);
        assert!(close(m.transform_point3(DVec3::X), DVec3::new(0.0, 0.0, -1.0)));
        // value= works like x/y/z; the axis is used as given, as Mitsuba
        // does (z stretched by 49 here, see `math::transform::rotate`).
        let m = mat(r#"<rotate value="0, 0, 5" angle="180"/>"#);
        assert!(close(m.transform_point3(DVec3::X), DVec3::new(-1.0, 0.0, 0.0)));
        assert!(close(m.transform_point3(DVec3::Z), DVec3::new(0.0, 0.0, 49.0)));
        // 120 degrees about the unit (1,1,1) permutes the axes: x -> y.
        let m = mat(r#"<rotate x="0.5773502691896258" y="0.5773502691896258" z="0.5773502691896258" angle="120"/>"#);
        assert!(close(m.transform_point3(DVec3::X), DVec3::Y));

        assert_mat_rows(
            mat(r#"<matrix value="1 0 0 5  0 1 0 6  0 0 1 7  0 0 0 1"/>"#),
            [[1.0, 0.0, 0.0, 5.0], [0.0, 1.0, 0.0, 6.0], [0.0, 0.0, 1.0, 7.0], [0.0, 0.0, 0.0, 1.0]],
        );
        assert_mat_rows(
            mat(r#"<matrix value="0,-1,0, 1,0,0, 0,0,1"/>"#),
            [[0.0, -1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]],
        );
    }

    #[test]
    fn lookat_matches_mitsuba() {
        let m = mat(r#"<lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/>"#);
        // Columns (left, up, dir, origin).
        assert_mat_rows(m, [[-1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 5.0], [0.0, 0.0, 0.0, 1.0]]);
        // Without up: Mitsuba's coordinate_system picks up = (1, 0, 0) here.
        let m = mat(r#"<lookat origin="1 2 3" target="1 2 4"/>"#);
        assert_mat_rows(m, [[0.0, 1.0, 0.0, 1.0], [-1.0, 0.0, 0.0, 2.0], [0.0, 0.0, 1.0, 3.0], [0.0, 0.0, 0.0, 1.0]]);
        // A lookat after a scale is applied on the left.
        let m = mat(r#"<scale value="2"/><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/>"#);
        assert!(close(m.transform_point3(DVec3::Z), DVec3::new(0.0, 0.0, 3.0)));
    }

    #[test]
    fn error_zero_rotation_axis() {
        transform_fails_at(
            "\n<rotate x=\"0\" y=\"0\" z=\"0\" angle=\"30\"/>",
            3,
            &["<rotate>", "rotation axis is zero"],
        );
        transform_fails_at(r#"<rotate angle="30"/>"#, 2, &["rotation axis is zero"]);
    }

    #[test]
    fn error_degenerate_lookat() {
        transform_fails_at("\n\n<lookat origin=\"1,1,1\" target=\"1,1,1\"/>", 4, &["degenerate lookat", "coincide"]);
        transform_fails_at(
            r#"<lookat origin="0,0,0" target="0,5,0" up="0,1,0"/>"#,
            2,
            &["degenerate lookat", "parallel"],
        );
    }

    #[test]
    fn error_bad_transform_ops() {
        transform_fails_at(r#"<matrix value="1 2 3"/>"#, 2, &["<matrix>", "16 (4x4) or 9 (3x3)", "got 3"]);
        transform_fails_at(r#"<translate x="1" y="q"/>"#, 2, &["<translate>", "attribute 'y'", "got 'q'"]);
        transform_fails_at(r#"<translate value="1 2"/>"#, 2, &["expected 1 or 3 numbers", "got 2"]);
        transform_fails_at(r#"<translate value="1" x="2"/>"#, 2, &["cannot mix"]);
        transform_fails_at(
            r#"<lookat origin="0 0" target="0 0 1"/>"#,
            2,
            &["expected 3 numbers for attribute 'origin'"],
        );
        transform_fails_at(
            "\n<shear value=\"1\"/>",
            3,
            &["<shear> cannot occur inside a <transform>", "translate, rotate"],
        );
        transform_fails_at(r#"<rotate z="1"/>"#, 2, &["missing required attribute 'angle'"]);
        scene_fails_at("<shape type=\"s\">\n<translate x=\"1\"/></shape>", 3, &["can only occur inside a <transform>"]);
        scene_fails_at(
            "<shape type=\"s\">\n<transform><scale value=\"2\"/></transform></shape>",
            3,
            &["missing required attribute 'name'"],
        );
    }
}
