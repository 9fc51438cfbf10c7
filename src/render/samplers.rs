//! The samplers a scene or a command line can name, mapped onto [`crate::sampler`]'s
//! [`AnySampler`] (an enum whose trait impl is a `match`, so the render loop stays monomorphic).
//!
//! Names: the crate's sampler families with an optional randomisation suffix (`sobol-owen`,
//! `halton-permute`, ...) and Mitsuba 3's plugin names for the same constructions
//! (`multijitter` -> correlated multi-jittered, `ldsampler` -> Owen-scrambled Sobol). Stratified,
//! grid and CMJ use the most nearly square `nx x ny = spp` strata, so any spp works.

pub use crate::sampler::AnySampler;
use crate::sampler::{SamplerKind, square_strata};

/// Sampler names accepted in `<sampler type=..>` and `--sampler`.
pub const NAMES: &[&str] = &[
    "independent",
    "stratified",
    "multijitter",
    "cmj",
    "lhs",
    "grid",
    "naive",
    "halton",
    "halton-none",
    "halton-offset",
    "halton-permute",
    "halton-owen",
    "sobol",
    "sobol-none",
    "sobol-xor",
    "sobol-owen",
    "ldsampler",
];

/// Build sampler `name` with `spp` samples per pixel and `seed`; `Err` names the problem.
pub fn build(name: &str, spp: u32, seed: u64) -> Result<AnySampler, String> {
    if !NAMES.contains(&name) {
        return Err(format!(
            "unknown sampler '{name}' (known: {})",
            NAMES.join(", ")
        ));
    }
    let (family, randomize) = match name {
        "multijitter" => ("cmj", None),
        "ldsampler" => ("sobol", Some("owen")),
        n => match n.split_once('-') {
            Some((f, r)) => (f, Some(r)),
            None => (n, None),
        },
    };
    let strata = matches!(family, "stratified" | "grid" | "cmj").then(|| square_strata(spp as u64));
    SamplerKind::parse(family, randomize, strata)
        .and_then(|k| k.build(spp as u64, seed))
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Sampler;

    #[test]
    fn every_name_builds_for_any_spp() {
        for name in NAMES {
            for spp in [1, 2, 8, 12, 64] {
                let s = build(name, spp, 3).unwrap_or_else(|e| panic!("{name} at {spp}: {e}"));
                assert_eq!(s.samples_per_pixel(), spp);
            }
        }
        assert!(build("nope", 4, 0).unwrap_err().contains("nope"));
    }
}
