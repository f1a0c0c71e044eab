//! See tests/robustness.rs.

#[allow(unused_imports)]
use super::common_cli;
