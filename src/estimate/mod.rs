//! Estimators and the integrands they are measured on: every integrand has a closed-form integral,
//! so the error of an estimate is known exactly.

pub mod integrand;
pub mod integrands;
