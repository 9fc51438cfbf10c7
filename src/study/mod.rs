//! Experiments: one file per kind, each a serde `Spec` plus a pure `run`.

pub mod render;
