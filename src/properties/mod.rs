//! A plugin's parameters as the scene file gave them, Mitsuba's
//! `Properties`: the parsed object tree ([`tree`]: objects, their typed
//! values, nested objects, file search paths) and typed, checked access to one
//! object's parameters ([`Props`]). It sits low in the layers, so that every
//! plugin's `from_props` (BSDFs through [`crate::params`], emitters, shapes,
//! sensor, film, sampler, integrators) reads it without depending on the
//! loader; the XML parser ([`crate::loader::xml`]) produces it.
//!
//! Every parameter read is remembered, so that [`Props::finish`] can reject the ones nobody asked for:
//! an unknown or misspelled parameter is an error, never silently ignored.

use std::cell::{Cell, RefCell};
use std::sync::Arc;

use glam::{DMat4, DVec3};

use crate::diagnostic::{Diagnostic, Location, Result};
use crate::math::Rgb;
use crate::spectrum::{uniform_to_srgb, Blackbody, SpectrumRole, D65};

mod spectral;
pub mod tree;

pub use tree::{Child, Property, SceneObject, SceneTree, Value};

/// A plugin's parameters and nested objects, with use tracking.
pub struct Props<'a> {
    object: &'a SceneObject,
    used: Vec<Cell<bool>>,
    children_used: Vec<Cell<bool>>,
    known: RefCell<Vec<&'static str>>,
}

impl<'a> Props<'a> {
    /// Wraps an object.
    pub fn new(object: &'a SceneObject) -> Self {
        Self {
            object,
            used: object.properties.iter().map(|_| Cell::new(false)).collect(),
            children_used: object.children.iter().map(|_| Cell::new(false)).collect(),
            known: RefCell::new(Vec::new()),
        }
    }

    /// Marks every property as used: for an object whose plugin was built
    /// from these very properties before and is reused as built (the
    /// loader's [`crate::loader::SceneCache`]).
    pub fn mark_properties_used(&self) {
        self.used.iter().for_each(|u| u.set(true));
    }

    /// Where the object is declared.
    pub fn location(&self) -> &Location {
        &self.object.location
    }

    /// `<tag type="...">` for messages.
    pub fn describe(&self) -> String {
        describe(self.object)
    }

    /// An error at the object's declaration.
    pub fn error(&self, message: impl AsRef<str>) -> Diagnostic {
        Diagnostic::at(self.object.location.clone(), format!("{}: {}", self.describe(), message.as_ref()))
    }

    fn find(&self, name: &'static str) -> Option<&'a Property> {
        {
            let mut known = self.known.borrow_mut();
            if !known.contains(&name) {
                known.push(name);
            }
        }
        let i = self.object.properties.iter().position(|p| p.name == name)?;
        self.used[i].set(true);
        Some(&self.object.properties[i])
    }

    /// True when the parameter is given as a `<string>`.
    pub fn is_string(&self, name: &'static str) -> bool {
        self.object.properties.iter().any(|p| p.name == name && matches!(p.value, Value::String(_)))
    }

    /// True when the parameter is given (marks it as known, not as used).
    pub fn has(&self, name: &'static str) -> bool {
        self.object.properties.iter().any(|p| p.name == name)
    }

    fn type_error(&self, p: &Property, expected: &str) -> Diagnostic {
        Diagnostic::at(
            p.location.clone(),
            format!("{}: parameter '{}' must be {expected}, got <{}>", self.describe(), p.name, p.value.type_name()),
        )
    }

    fn value_error(&self, p: &Property, message: impl AsRef<str>) -> Diagnostic {
        Diagnostic::at(p.location.clone(), format!("{}: parameter '{}' {}", self.describe(), p.name, message.as_ref()))
    }

    /// An error at the value of parameter `name` ("parameter 'name'
    /// message"), or at the object when it has none.
    pub fn parameter_error(&self, name: &'static str, message: impl AsRef<str>) -> Diagnostic {
        match self.find(name) {
            Some(p) => self.value_error(p, message),
            None => self.error(format!("parameter '{name}' {}", message.as_ref())),
        }
    }

    /// A float (integers accepted); must be finite.
    pub fn float_opt(&self, name: &'static str) -> Result<Option<f64>> {
        let Some(p) = self.find(name) else { return Ok(None) };
        let v = match &p.value {
            Value::Float(v) => *v,
            Value::Integer(v) => *v as f64,
            _ => return Err(self.type_error(p, "a <float>")),
        };
        if !v.is_finite() {
            return Err(self.value_error(p, format!("must be finite, got {v}")));
        }
        Ok(Some(v))
    }

    /// A float with a default.
    pub fn float(&self, name: &'static str, default: f64) -> Result<f64> {
        Ok(self.float_opt(name)?.unwrap_or(default))
    }

    /// An integer.
    pub fn integer(&self, name: &'static str, default: i64) -> Result<i64> {
        let Some(p) = self.find(name) else { return Ok(default) };
        match &p.value {
            Value::Integer(v) => Ok(*v),
            _ => Err(self.type_error(p, "an <integer>")),
        }
    }

    /// An integer in [lo, hi].
    pub fn integer_in(&self, name: &'static str, default: i64, lo: i64, hi: i64) -> Result<i64> {
        let v = self.integer(name, default)?;
        if !(lo..=hi).contains(&v) {
            let loc = self.find(name).map(|p| p.location.clone()).unwrap_or_else(|| self.location().clone());
            return Err(Diagnostic::at(
                loc,
                format!("{}: parameter '{name}' must be in [{lo}, {hi}], got {v}", self.describe()),
            ));
        }
        Ok(v)
    }

    /// A boolean.
    pub fn boolean(&self, name: &'static str, default: bool) -> Result<bool> {
        let Some(p) = self.find(name) else { return Ok(default) };
        match &p.value {
            Value::Boolean(v) => Ok(*v),
            _ => Err(self.type_error(p, "a <boolean>")),
        }
    }

    /// A string.
    pub fn string_opt(&self, name: &'static str) -> Result<Option<String>> {
        let Some(p) = self.find(name) else { return Ok(None) };
        match &p.value {
            Value::String(v) => Ok(Some(v.clone())),
            _ => Err(self.type_error(p, "a <string>")),
        }
    }

    /// A string with a default.
    pub fn string(&self, name: &'static str, default: &str) -> Result<String> {
        Ok(self.string_opt(name)?.unwrap_or_else(|| default.to_string()))
    }

    /// A string that must be one of `choices`.
    pub fn choice(&self, name: &'static str, default: &'static str, choices: &[&'static str]) -> Result<String> {
        let v = self.string(name, default)?;
        let lower = v.to_ascii_lowercase();
        if choices.contains(&lower.as_str()) {
            return Ok(lower);
        }
        let loc = self.find(name).map(|p| p.location.clone()).unwrap_or_else(|| self.location().clone());
        Err(Diagnostic::at(
            loc,
            format!("{}: parameter '{name}' must be one of {}, got '{v}'", self.describe(), choices.join(", ")),
        ))
    }

    /// A color: `<rgb>`, `<spectrum>` or a `<float>`/`<integer>` gray
    /// value, a spectrum converted as a reflectance (Mitsuba's default
    /// texture: seen under D65, clamped to [0, 1]). Channels must be finite.
    pub fn color_opt(&self, name: &'static str) -> Result<Option<Rgb>> {
        self.color_as_opt(name, SpectrumRole::Reflectance)
    }

    /// A color whose spectrum may exceed 1 (Mitsuba's unbounded textures,
    /// such as a conductor's `eta` and `k`): seen under D65, clamped to ≥ 0.
    pub fn unbounded_color_opt(&self, name: &'static str) -> Result<Option<Rgb>> {
        self.color_as_opt(name, SpectrumRole::Unbounded)
    }

    /// An emitted color (radiance, intensity, irradiance) with a default:
    /// `<rgb>`, a gray `<float>`, a `<spectrum>` integrated as emission
    /// (a uniform one is an equal-energy light, not gray), or a nested
    /// `<spectrum type="blackbody">` or `<spectrum type="d65">` (see
    /// [`crate::spectrum`]). Must be
    /// finite and non-negative.
    pub fn emission(&self, name: &'static str, default: Rgb) -> Result<Rgb> {
        let color = match self.object.child(name) {
            Some(child) if child.object.tag == "spectrum" && !self.has(name) => {
                self.named_child(name);
                let props = Props::new(&child.object);
                Some(match child.object.plugin_type.as_str() {
                    "d65" => d65_from_props(props)?,
                    _ => blackbody_from_props(props)?,
                })
            }
            _ => self.color_as_opt(name, SpectrumRole::Emission)?,
        };
        self.check_nonnegative(name, color.unwrap_or(default))
    }

    /// A color given as a value, its spectrum (if it is one) converted for
    /// `role`; channels must be finite.
    pub fn color_as_opt(&self, name: &'static str, role: SpectrumRole) -> Result<Option<Rgb>> {
        let Some(p) = self.find(name) else {
            if role != SpectrumRole::Emission {
                if let Some(child) = self.object.child(name).filter(|c| c.object.tag == "spectrum") {
                    return Err(Diagnostic::at(
                        child.location.clone(),
                        format!(
                            "{}: '{name}' is not emitted light, and a <spectrum type=\"{}\"> is supported only \
                             as an emitter's radiance (Mitsuba's RGB variants cannot evaluate it)",
                            self.describe(),
                            child.object.plugin_type
                        ),
                    ));
                }
            }
            return Ok(None);
        };
        let color = match &p.value {
            Value::Rgb(c) => Rgb::new(c[0] as f32, c[1] as f32, c[2] as f32),
            Value::Float(v) => Rgb::splat(*v as f32),
            Value::Integer(v) => Rgb::splat(*v as f32),
            Value::UniformSpectrum(v) if v.is_finite() => uniform_to_srgb(*v, role),
            Value::UniformSpectrum(_) => Rgb::splat(f32::INFINITY),
            Value::Spectrum(s) => s.to_srgb(role),
            _ => return Err(self.type_error(p, "an <rgb>, <spectrum> or <float>")),
        };
        if !crate::math::is_finite_rgb(color) {
            return Err(self.value_error(p, "must be finite"));
        }
        Ok(Some(color))
    }

    /// A non-negative color with a default.
    pub fn color_nonnegative(&self, name: &'static str, default: Rgb) -> Result<Rgb> {
        let c = self.color_opt(name)?.unwrap_or(default);
        self.check_nonnegative(name, c)
    }

    /// `c` if no channel is negative; else an error at parameter `name`.
    fn check_nonnegative(&self, name: &'static str, c: Rgb) -> Result<Rgb> {
        if c.min_element() < 0.0 {
            let p = self.find(name);
            let loc = p.map(|p| p.location.clone()).unwrap_or_else(|| self.location().clone());
            return Err(Diagnostic::at(
                loc,
                format!("{}: parameter '{name}' must be non-negative, got {c}", self.describe()),
            ));
        }
        Ok(c)
    }

    /// A reflectance in [0, 1] per channel.
    pub fn reflectance(&self, name: &'static str, default: Rgb) -> Result<Rgb> {
        let c = self.color_nonnegative(name, default)?;
        if c.max_element() > 1.0 {
            let loc = self.find(name).map(|p| p.location.clone()).unwrap_or_else(|| self.location().clone());
            return Err(Diagnostic::at(
                loc,
                format!("{}: parameter '{name}' is a reflectance and must be in [0, 1], got {c}", self.describe()),
            ));
        }
        Ok(c)
    }

    /// A `<point>`.
    pub fn point_opt(&self, name: &'static str) -> Result<Option<DVec3>> {
        let Some(p) = self.find(name) else { return Ok(None) };
        match &p.value {
            Value::Point(v) | Value::Vector(v) => finite_vec(self, p, *v).map(Some),
            _ => Err(self.type_error(p, "a <point>")),
        }
    }

    /// A `<vector>`.
    pub fn vector_opt(&self, name: &'static str) -> Result<Option<DVec3>> {
        self.point_opt(name)
    }

    /// A `<transform>` (identity when absent).
    pub fn transform(&self, name: &'static str) -> Result<DMat4> {
        Ok(self.transform_opt(name)?.unwrap_or(DMat4::IDENTITY))
    }

    /// A `<transform>` if given.
    pub fn transform_opt(&self, name: &'static str) -> Result<Option<DMat4>> {
        let Some(p) = self.find(name) else { return Ok(None) };
        match &p.value {
            Value::Transform(m) => {
                if !m.is_finite() {
                    return Err(self.value_error(p, "has non-finite entries"));
                }
                Ok(Some(*m))
            }
            _ => Err(self.type_error(p, "a <transform>")),
        }
    }

    /// Nested objects with tag `tag`, marked as used.
    pub fn children(&self, tag: &str) -> Vec<&'a Arc<SceneObject>> {
        self.nested(tag).into_iter().map(|c| &c.object).collect()
    }

    /// Nested objects with tag `tag` with their slots (name, location),
    /// marked as used.
    pub fn nested(&self, tag: &str) -> Vec<&'a Child> {
        let mut out = Vec::new();
        for (i, c) in self.object.children.iter().enumerate() {
            if c.object.tag == tag {
                self.children_used[i].set(true);
                out.push(c);
            }
        }
        out
    }

    /// The nested object in the slot called `name` (`<texture name=...>` or
    /// `<ref name=... id=...>`), marked as used. Property names and slot
    /// names are unique within an object (the parser checks), so a slot and
    /// a property of the same name cannot both exist.
    pub fn named_child(&self, name: &'static str) -> Option<&'a Child> {
        {
            let mut known = self.known.borrow_mut();
            if !known.contains(&name) {
                known.push(name);
            }
        }
        let i = self.object.children.iter().position(|c| c.name.as_deref() == Some(name))?;
        self.children_used[i].set(true);
        Some(&self.object.children[i])
    }

    /// The `<texture>` (nested or referenced) in the slot called `name`,
    /// marked as used; None (nothing marked) when the slot holds anything
    /// else or is empty.
    pub fn texture_child(&self, name: &'static str) -> Option<&'a Child> {
        let is_texture =
            self.object.children.iter().any(|c| c.name.as_deref() == Some(name) && c.object.tag == "texture");
        if is_texture {
            self.named_child(name)
        } else {
            None
        }
    }

    /// At most one nested object with tag `tag`.
    pub fn child(&self, tag: &str) -> Result<Option<&'a Arc<SceneObject>>> {
        let all = self.children(tag);
        if all.len() > 1 {
            return Err(Diagnostic::at(
                all[1].location.clone(),
                format!("{}: more than one nested <{tag}>; expected at most one", self.describe()),
            ));
        }
        Ok(all.first().copied())
    }

    /// Refuses up front what would not fit in the memory budget (`bytes`
    /// for `what`; [`crate::io::limits::check_memory`]), instead of
    /// aborting later.
    pub fn check_memory(&self, what: &str, bytes: u64) -> Result<()> {
        crate::io::limits::check_memory(what, bytes).map_err(|m| self.error(m))
    }

    /// Fails on any parameter or nested object that was never asked for.
    pub fn finish(self) -> Result<()> {
        for (i, p) in self.object.properties.iter().enumerate() {
            if !self.used[i].get() {
                let known = self.known.borrow();
                let supported = if known.is_empty() { "none".to_string() } else { known.join(", ") };
                return Err(Diagnostic::at(
                    p.location.clone(),
                    format!(
                        "{}: unknown parameter '{}' (<{}>); supported parameters: {supported}",
                        self.describe(),
                        p.name,
                        p.value.type_name()
                    ),
                ));
            }
        }
        for (i, c) in self.object.children.iter().enumerate() {
            if !self.children_used[i].get() {
                return Err(Diagnostic::at(
                    c.location.clone(),
                    format!("{}: unexpected nested {}", self.describe(), describe(&c.object)),
                ));
            }
        }
        Ok(())
    }
}

/// The value of a `<spectrum type="d65">` object as linear sRGB: its
/// parameters (Mitsuba's `d65` plugin, table in [`crate::spectrum::D65`])
/// read, expanded as Mitsuba's RGB variants do.
fn d65_from_props(props: Props<'_>) -> Result<Rgb> {
    let d65 = D65 {
        color: props.unbounded_color_opt("color")?.unwrap_or(Rgb::ONE),
        scale: props.float("scale", 1.0)? as f32,
    };
    props.finish()?;
    Ok(d65.to_srgb())
}

/// The radiance of a `<spectrum type="blackbody">` object as linear sRGB:
/// its parameters (Mitsuba's `blackbody` plugin, table in
/// [`crate::spectrum::Blackbody`]) read and checked, converted as Mitsuba's
/// spectral variants render it.
fn blackbody_from_props(props: Props<'_>) -> Result<Rgb> {
    let Some(temperature) = props.float_opt("temperature")? else {
        return Err(props.error("missing required parameter 'temperature' (kelvin)"));
    };
    let wavelength_min = props.float("wavelength_min", crate::spectrum::cie::CIE_MIN)?;
    let wavelength_max = props.float("wavelength_max", crate::spectrum::cie::CIE_MAX)?;
    let blackbody = Blackbody::new(temperature, wavelength_min, wavelength_max).map_err(|msg| props.error(msg))?;
    props.finish()?;
    Ok(blackbody.to_srgb())
}

/// For plugins' unit tests: `f` applied to the parameters of the first
/// object in `xml` (parsed inside a `<scene>`; a parse error panics).
#[cfg(test)]
pub(crate) fn with_props<T>(xml: &str, f: impl FnOnce(&Props) -> Result<T>) -> Result<T> {
    let text = format!(r#"<scene version="3.0.0">{xml}</scene>"#);
    let tree =
        crate::loader::xml::parse_str(&text, std::path::Path::new("test.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    let object = &tree.root.children[0].object;
    f(&Props::new(object))
}

fn finite_vec(props: &Props, p: &Property, v: [f64; 3]) -> Result<DVec3> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(DVec3::from_array(v))
    } else {
        Err(props.value_error(p, "must be finite"))
    }
}

/// `<tag type="...">` of an object, for messages.
pub fn describe(object: &SceneObject) -> String {
    if object.plugin_type.is_empty() {
        format!("<{}>", object.tag)
    } else {
        format!("<{} type=\"{}\">", object.tag, object.plugin_type)
    }
}
