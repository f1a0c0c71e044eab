//! What a scene's `<film>` says: its plugin (`hdrfilm` or `ldrfilm`, a
//! closed enum: the loader's table maps the name to `from_props`) with its
//! parameters. Rendering is the same for both; they differ in the file
//! written ([`FilmSettings::ldr`]).

use crate::diagnostic::{Diagnostic, Result};
use crate::properties::Props;

use super::{HdrFilm, LdrFilm};

/// The film plugins: name → `from_props` (warnings go to the vector).
type FilmConstructor = fn(&Props, &mut Vec<Diagnostic>) -> Result<FilmSettings>;
const FILMS: &[(&str, FilmConstructor)] = &[
    ("hdrfilm", |p, w| HdrFilm::from_props(p, w).map(FilmSettings::Hdr)),
    ("ldrfilm", |p, w| LdrFilm::from_props(p, w).map(FilmSettings::Ldr)),
];

/// A scene's film.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilmSettings {
    /// `hdrfilm`: linear OpenEXR.
    Hdr(HdrFilm),
    /// `ldrfilm`: tonemapped 8-bit PNG or JPEG.
    Ldr(LdrFilm),
}

impl Default for FilmSettings {
    /// Mitsuba's default film: `hdrfilm` with its defaults.
    fn default() -> Self {
        FilmSettings::Hdr(HdrFilm::default())
    }
}

impl FilmSettings {
    /// Reads film plugin `plugin`'s parameters; the caller finishes `props`.
    pub fn from_props(plugin: &str, props: &Props, warnings: &mut Vec<Diagnostic>) -> Result<Self> {
        let Some((_, from_props)) = FILMS.iter().find(|(name, _)| *name == plugin) else {
            let names: Vec<&str> = FILMS.iter().map(|(name, _)| *name).collect();
            return Err(props.error(format!("unsupported film type; supported: {}", names.join(", "))));
        };
        from_props(props, warnings)
    }

    /// The parameters every film has (resolution, reconstruction filter).
    pub fn base(&self) -> &HdrFilm {
        match self {
            FilmSettings::Hdr(film) => film,
            FilmSettings::Ldr(film) => &film.base,
        }
    }

    /// The `ldrfilm`'s settings, if the film is one.
    pub fn ldr(&self) -> Option<&LdrFilm> {
        match self {
            FilmSettings::Ldr(film) => Some(film),
            FilmSettings::Hdr(_) => None,
        }
    }
}
