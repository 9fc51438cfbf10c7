//! Experiments: a serde spec in, a result struct out (pure), plus report writing.

pub mod pointsets;
