//! The named conductor materials of Mitsuba 3.9.1 (`material` of
//! `conductor` and `roughconductor`) as spectra: the measured complex index
//! of refraction η(λ) + iκ(λ) per wavelength, for spectral rendering (issue
//! 20). [`super::conductor_materials`] holds the same materials as the RGB
//! values Mitsuba's RGB variants use; this file is their source.
//!
//! # The data and where it comes from
//!
//! `data/ior/NAME.eta.spd` and `NAME.k.spd` (beside this file) are Mitsuba
//! 3.9.1's `data/ior` files, copied unchanged from its Python package (the
//! same bytes as the `ior/` folder of github.com/mitsuba-renderer/mitsuba-data,
//! imported there from Mitsuba 0.5 in 2019): tables of (λ in nm, value)
//! from the luxpop.com optical-constants database, as each file's header
//! says. 132 of the 142 files name their measurements: E. D. Palik (ed.),
//! *Handbook of Optical Constants of Solids*, Academic Press, 1985 (some
//! concatenated with LLNL/CXRO data at short wavelengths, amorphous carbon
//! `a-C` also with Windt 1988); those of Ag, Al, Au, Cu and Be_palik name
//! none. See data/ior/README.md. Mitsuba reads them with `complex_ior_from_file`
//! (include/mitsuba/render/ior.h): in a spectral variant as an `irregular`
//! spectrum (linear interpolation, zero outside the table's range), in an
//! RGB variant as `spectrum_list_to_srgb(λ, v, bounded = false, d65 =
//! false)`, i.e. with no D65 weight and negative components clamped to 0:
//! penumbra's [`SpectrumRole::Emission`] conversion, which reproduces
//! [`super::conductor_materials::CONDUCTOR_MATERIALS`] (tested below).
//!
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | material | string | `none` | a name of [`CONDUCTOR_SPECTRA`]; `none` (a perfect mirror, η = 0, κ = 1) has no table |

use crate::spectrum::SampledSpectrum;
#[cfg(test)]
use crate::spectrum::SpectrumRole;

/// (name, the text of NAME.eta.spd, of NAME.k.spd), sorted by name (byte
/// order): every name Mitsuba 3.9.1 accepts besides `none`.
pub const CONDUCTOR_SPECTRA: &[(&str, &str, &str)] = &[
    ("Ag", include_str!("data/ior/Ag.eta.spd"), include_str!("data/ior/Ag.k.spd")),
    ("Al", include_str!("data/ior/Al.eta.spd"), include_str!("data/ior/Al.k.spd")),
    ("AlAs", include_str!("data/ior/AlAs.eta.spd"), include_str!("data/ior/AlAs.k.spd")),
    ("AlAs_palik", include_str!("data/ior/AlAs_palik.eta.spd"), include_str!("data/ior/AlAs_palik.k.spd")),
    ("AlSb", include_str!("data/ior/AlSb.eta.spd"), include_str!("data/ior/AlSb.k.spd")),
    ("AlSb_palik", include_str!("data/ior/AlSb_palik.eta.spd"), include_str!("data/ior/AlSb_palik.k.spd")),
    ("Au", include_str!("data/ior/Au.eta.spd"), include_str!("data/ior/Au.k.spd")),
    ("Be", include_str!("data/ior/Be.eta.spd"), include_str!("data/ior/Be.k.spd")),
    ("Be_palik", include_str!("data/ior/Be_palik.eta.spd"), include_str!("data/ior/Be_palik.k.spd")),
    ("Cr", include_str!("data/ior/Cr.eta.spd"), include_str!("data/ior/Cr.k.spd")),
    ("CsI", include_str!("data/ior/CsI.eta.spd"), include_str!("data/ior/CsI.k.spd")),
    ("CsI_palik", include_str!("data/ior/CsI_palik.eta.spd"), include_str!("data/ior/CsI_palik.k.spd")),
    ("Cu", include_str!("data/ior/Cu.eta.spd"), include_str!("data/ior/Cu.k.spd")),
    ("Cu2O", include_str!("data/ior/Cu2O.eta.spd"), include_str!("data/ior/Cu2O.k.spd")),
    ("Cu2O_palik", include_str!("data/ior/Cu2O_palik.eta.spd"), include_str!("data/ior/Cu2O_palik.k.spd")),
    ("CuO", include_str!("data/ior/CuO.eta.spd"), include_str!("data/ior/CuO.k.spd")),
    ("CuO_palik", include_str!("data/ior/CuO_palik.eta.spd"), include_str!("data/ior/CuO_palik.k.spd")),
    ("Cu_palik", include_str!("data/ior/Cu_palik.eta.spd"), include_str!("data/ior/Cu_palik.k.spd")),
    ("Hg", include_str!("data/ior/Hg.eta.spd"), include_str!("data/ior/Hg.k.spd")),
    ("HgTe", include_str!("data/ior/HgTe.eta.spd"), include_str!("data/ior/HgTe.k.spd")),
    ("HgTe_palik", include_str!("data/ior/HgTe_palik.eta.spd"), include_str!("data/ior/HgTe_palik.k.spd")),
    ("Hg_palik", include_str!("data/ior/Hg_palik.eta.spd"), include_str!("data/ior/Hg_palik.k.spd")),
    ("Ir", include_str!("data/ior/Ir.eta.spd"), include_str!("data/ior/Ir.k.spd")),
    ("Ir_palik", include_str!("data/ior/Ir_palik.eta.spd"), include_str!("data/ior/Ir_palik.k.spd")),
    ("K", include_str!("data/ior/K.eta.spd"), include_str!("data/ior/K.k.spd")),
    ("K_palik", include_str!("data/ior/K_palik.eta.spd"), include_str!("data/ior/K_palik.k.spd")),
    ("Li", include_str!("data/ior/Li.eta.spd"), include_str!("data/ior/Li.k.spd")),
    ("Li_palik", include_str!("data/ior/Li_palik.eta.spd"), include_str!("data/ior/Li_palik.k.spd")),
    ("MgO", include_str!("data/ior/MgO.eta.spd"), include_str!("data/ior/MgO.k.spd")),
    ("MgO_palik", include_str!("data/ior/MgO_palik.eta.spd"), include_str!("data/ior/MgO_palik.k.spd")),
    ("Mo", include_str!("data/ior/Mo.eta.spd"), include_str!("data/ior/Mo.k.spd")),
    ("Mo_palik", include_str!("data/ior/Mo_palik.eta.spd"), include_str!("data/ior/Mo_palik.k.spd")),
    ("Na_palik", include_str!("data/ior/Na_palik.eta.spd"), include_str!("data/ior/Na_palik.k.spd")),
    ("Nb", include_str!("data/ior/Nb.eta.spd"), include_str!("data/ior/Nb.k.spd")),
    ("Nb_palik", include_str!("data/ior/Nb_palik.eta.spd"), include_str!("data/ior/Nb_palik.k.spd")),
    ("Ni_palik", include_str!("data/ior/Ni_palik.eta.spd"), include_str!("data/ior/Ni_palik.k.spd")),
    ("Rh", include_str!("data/ior/Rh.eta.spd"), include_str!("data/ior/Rh.k.spd")),
    ("Rh_palik", include_str!("data/ior/Rh_palik.eta.spd"), include_str!("data/ior/Rh_palik.k.spd")),
    ("Se", include_str!("data/ior/Se.eta.spd"), include_str!("data/ior/Se.k.spd")),
    ("Se-e", include_str!("data/ior/Se-e.eta.spd"), include_str!("data/ior/Se-e.k.spd")),
    ("Se-e_palik", include_str!("data/ior/Se-e_palik.eta.spd"), include_str!("data/ior/Se-e_palik.k.spd")),
    ("Se_palik", include_str!("data/ior/Se_palik.eta.spd"), include_str!("data/ior/Se_palik.k.spd")),
    ("SiC", include_str!("data/ior/SiC.eta.spd"), include_str!("data/ior/SiC.k.spd")),
    ("SiC_palik", include_str!("data/ior/SiC_palik.eta.spd"), include_str!("data/ior/SiC_palik.k.spd")),
    ("SnTe", include_str!("data/ior/SnTe.eta.spd"), include_str!("data/ior/SnTe.k.spd")),
    ("SnTe_palik", include_str!("data/ior/SnTe_palik.eta.spd"), include_str!("data/ior/SnTe_palik.k.spd")),
    ("Ta", include_str!("data/ior/Ta.eta.spd"), include_str!("data/ior/Ta.k.spd")),
    ("Ta_palik", include_str!("data/ior/Ta_palik.eta.spd"), include_str!("data/ior/Ta_palik.k.spd")),
    ("Te", include_str!("data/ior/Te.eta.spd"), include_str!("data/ior/Te.k.spd")),
    ("Te-e", include_str!("data/ior/Te-e.eta.spd"), include_str!("data/ior/Te-e.k.spd")),
    ("Te-e_palik", include_str!("data/ior/Te-e_palik.eta.spd"), include_str!("data/ior/Te-e_palik.k.spd")),
    ("Te_palik", include_str!("data/ior/Te_palik.eta.spd"), include_str!("data/ior/Te_palik.k.spd")),
    ("ThF4", include_str!("data/ior/ThF4.eta.spd"), include_str!("data/ior/ThF4.k.spd")),
    ("ThF4_palik", include_str!("data/ior/ThF4_palik.eta.spd"), include_str!("data/ior/ThF4_palik.k.spd")),
    ("TiC", include_str!("data/ior/TiC.eta.spd"), include_str!("data/ior/TiC.k.spd")),
    ("TiC_palik", include_str!("data/ior/TiC_palik.eta.spd"), include_str!("data/ior/TiC_palik.k.spd")),
    ("TiN", include_str!("data/ior/TiN.eta.spd"), include_str!("data/ior/TiN.k.spd")),
    ("TiN_palik", include_str!("data/ior/TiN_palik.eta.spd"), include_str!("data/ior/TiN_palik.k.spd")),
    ("TiO2", include_str!("data/ior/TiO2.eta.spd"), include_str!("data/ior/TiO2.k.spd")),
    ("TiO2-e", include_str!("data/ior/TiO2-e.eta.spd"), include_str!("data/ior/TiO2-e.k.spd")),
    ("TiO2-e_palik", include_str!("data/ior/TiO2-e_palik.eta.spd"), include_str!("data/ior/TiO2-e_palik.k.spd")),
    ("TiO2_palik", include_str!("data/ior/TiO2_palik.eta.spd"), include_str!("data/ior/TiO2_palik.k.spd")),
    ("VC", include_str!("data/ior/VC.eta.spd"), include_str!("data/ior/VC.k.spd")),
    ("VC_palik", include_str!("data/ior/VC_palik.eta.spd"), include_str!("data/ior/VC_palik.k.spd")),
    ("VN", include_str!("data/ior/VN.eta.spd"), include_str!("data/ior/VN.k.spd")),
    ("VN_palik", include_str!("data/ior/VN_palik.eta.spd"), include_str!("data/ior/VN_palik.k.spd")),
    ("V_palik", include_str!("data/ior/V_palik.eta.spd"), include_str!("data/ior/V_palik.k.spd")),
    ("W", include_str!("data/ior/W.eta.spd"), include_str!("data/ior/W.k.spd")),
    ("a-C", include_str!("data/ior/a-C.eta.spd"), include_str!("data/ior/a-C.k.spd")),
    ("d-C", include_str!("data/ior/d-C.eta.spd"), include_str!("data/ior/d-C.k.spd")),
    ("d-C_palik", include_str!("data/ior/d-C_palik.eta.spd"), include_str!("data/ior/d-C_palik.k.spd")),
];

/// The measured η(λ) and κ(λ) of the named conductor `name` (Mitsuba's
/// `material` names, case-sensitive), or None for `none` and unknown names.
pub fn conductor_spectra(name: &str) -> Option<(SampledSpectrum, SampledSpectrum)> {
    let i = CONDUCTOR_SPECTRA.binary_search_by(|(n, _, _)| (*n).cmp(name)).ok()?;
    let (_, eta, k) = CONDUCTOR_SPECTRA[i];
    // The committed files parse (tested below); a failure would be a broken checkout.
    Some((SampledSpectrum::parse_spd(eta).ok()?, SampledSpectrum::parse_spd(k).ok()?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::conductor_materials::CONDUCTOR_MATERIALS;

    /// Every file parses, and the names are those of the RGB table, in its
    /// order (which its own test checks is sorted, as `binary_search` needs).
    #[test]
    fn names_are_those_of_the_rgb_table() {
        let names: Vec<&str> = CONDUCTOR_SPECTRA.iter().map(|(n, _, _)| *n).collect();
        let rgb_names: Vec<&str> = CONDUCTOR_MATERIALS.iter().map(|(n, _, _)| *n).collect();
        assert_eq!(names, rgb_names);
        for (name, eta, k) in CONDUCTOR_SPECTRA {
            assert!(SampledSpectrum::parse_spd(eta).is_ok() && SampledSpectrum::parse_spd(k).is_ok(), "{name}");
        }
        assert!(conductor_spectra("none").is_none() && conductor_spectra("au").is_none());
    }

    /// The spectra's RGB conversion as Mitsuba's RGB variants do it (no D65
    /// weight, negative components clamped to 0) gives the RGB table, which
    /// Mitsuba itself made (compare/conductor_materials.py): within 1e-5 of
    /// the channel's value (f32 rounding of a sum in f64), or 1e-6 absolute
    /// where a channel is clamped to 0 or nearly 0 (measured: all identical).
    #[test]
    fn rgb_conversion_reproduces_mitsubas_rgb_table() {
        let mut worst = 0.0f32;
        for (name, eta_rgb, k_rgb) in CONDUCTOR_MATERIALS {
            let (eta, k) = conductor_spectra(name).unwrap_or_else(|| panic!("{name}"));
            for (what, ours, mitsuba) in [
                ("eta", eta.to_srgb(SpectrumRole::Emission), *eta_rgb),
                ("k", k.to_srgb(SpectrumRole::Emission), *k_rgb),
            ] {
                for c in 0..3 {
                    let err = (ours[c] - mitsuba[c]).abs();
                    worst = worst.max(err / mitsuba[c].max(1e-6));
                    assert!(
                        err <= 1e-5 * mitsuba[c] + 1e-6,
                        "{name} {what} channel {c}: {} vs Mitsuba {}",
                        ours[c],
                        mitsuba[c]
                    );
                }
            }
        }
        eprintln!("worst relative difference from Mitsuba's RGB table: {worst:.2e}");
    }

    /// Gold as tabulated: η = 0.3455, κ = 2.7306 at 551.04 nm (a line of
    /// Au.eta.spd / Au.k.spd), and the table covers 360–830 nm.
    #[test]
    fn gold_has_its_measured_index() {
        let (eta, k) = conductor_spectra("Au").unwrap();
        assert!(eta.wavelengths()[0] < 360.0 && *eta.wavelengths().last().unwrap() > 830.0);
        let (e, kk) = (eta.eval_in_range(551.040771).unwrap(), k.eval_in_range(551.040771).unwrap());
        assert!((e - 0.3455).abs() < 1e-12 && (kk - 2.730625).abs() < 1e-12, "Au at 551 nm: {e} + {kk}i");
    }
}
