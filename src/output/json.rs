//! JSON files: [`write_json`] (pretty, final newline, atomic) and the [`Envelope`] every
//! `result.json` is wrapped in.
//!
//! Byte-stability: result structs contain only `Vec`s, `BTreeMap`s and numbers computed in a fixed
//! order; `serde_json` prints floats with the shortest round-trip representation, so equal values
//! give equal bytes.

use super::{OutputError, write_text};
use serde::Serialize;
use std::path::Path;

/// The envelope of every `result.json`: what was run and with which seed, by which version.
#[derive(Debug, Clone, Serialize)]
pub struct Envelope<'a, S: Serialize, R: Serialize> {
    /// Always `"mcverify"`.
    pub tool: &'static str,
    /// Crate version that produced the file.
    pub version: &'static str,
    /// Experiment kind (the name its spec file gives).
    pub kind: &'a str,
    /// Master seed.
    pub seed: u64,
    /// The spec that was run, after defaults were filled in.
    pub spec: &'a S,
    /// The result.
    pub result: &'a R,
}

impl<'a, S: Serialize, R: Serialize> Envelope<'a, S, R> {
    /// Envelope for `kind` with the current crate version.
    pub fn new(kind: &'a str, seed: u64, spec: &'a S, result: &'a R) -> Self {
        Envelope {
            tool: "mcverify",
            version: env!("CARGO_PKG_VERSION"),
            kind,
            seed,
            spec,
            result,
        }
    }
}

/// Serialise `value` as pretty JSON (with a final newline) to `path` atomically (see
/// [`super::write_atomic`]), creating parent directories.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), OutputError> {
    let mut text = serde_json::to_string_pretty(value).expect("result structs always serialise");
    text.push('\n');
    write_text(path, &text)
}
