//! Statistics. These modules know nothing of warps: they take closures (a sampler, a density),
//! point sets and geometric descriptions ([`crate::support::Support`]).

pub mod chi2;
pub mod digital_nets;
pub mod discrepancy;
pub mod domain;
pub mod fit;
pub mod nets;
pub mod projection;
pub mod quadrature;
pub mod spectrum;
pub mod stratification;
