//! Statistics for testing renderers and comparing images: chi-square tests of
//! sampling routines, image error metrics, block z-tests.

pub mod chi2;
pub mod compare;
