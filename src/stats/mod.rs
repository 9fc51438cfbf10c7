//! Statistics. These modules know nothing of warps: they take closures (a sampler, a density) and
//! geometric descriptions ([`crate::support::Support`]).

pub mod chi2;
pub mod domain;
pub mod fit;
pub mod quadrature;
