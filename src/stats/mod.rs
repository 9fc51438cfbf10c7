//! Statistics on samples and point sets.

pub mod discrepancy;
pub mod projection;
pub mod spectrum;
pub mod stratification;
