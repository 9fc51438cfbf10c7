//! The samplers a scene or a command line can name, mapped onto [`crate::sampler`]'s
//! [`AnySampler`] (an enum whose trait impl is a `match`, so the render loop stays monomorphic).
//!
//! Names: the crate's sampler families with an optional randomisation suffix (`sobol-owen`,
//! `halton-permute`, ...), `pmj02`, and Mitsuba 3's plugin names for the same constructions
//! (`multijitter` -> correlated multi-jittered, `ldsampler` -> Owen-scrambled Sobol). Stratified,
//! grid and CMJ use the most nearly square `nx x ny = spp` strata, so any spp works. `zsobol`
//! (pbrt-v4's `ZSobolSampler`) orders pixels along a fixed 2^16 x 2^16 Morton square, so it needs
//! no image resolution (see [`crate::sampler::ZSobol`]).

pub use crate::sampler::AnySampler;
use crate::sampler::{SamplerKind, square_strata};

/// Sampler names accepted in `<sampler type=..>` and `--sampler`.
pub const NAMES: &[&str] = &[
    "independent",
    "stratified",
    "multijitter",
    "cmj",
    "pmj02",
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
    "zsobol",
    "ldsampler",
];

/// A sampler name of [`NAMES`], parsed once (specs deserialise into it, so an unknown name is
/// rejected where it is read); it serialises back as the name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SamplerName {
    name: &'static str,
    /// The family and randomisation; the strata of stratified, grid and CMJ follow the spp.
    kind: SamplerKind,
}

impl SamplerName {
    /// The independent sampler.
    pub const INDEPENDENT: SamplerName = SamplerName {
        name: "independent",
        kind: SamplerKind::Independent,
    };

    /// The name as written.
    pub fn as_str(&self) -> &'static str {
        self.name
    }

    /// The sampler with `spp` samples per pixel and `seed`; `Err` names the problem (an spp the
    /// construction cannot take).
    pub fn build(&self, spp: u32, seed: u64) -> Result<AnySampler, String> {
        let strata = Some(square_strata(spp as u64));
        let kind = match self.kind {
            SamplerKind::Stratified { .. } => SamplerKind::Stratified { strata },
            SamplerKind::Grid { .. } => SamplerKind::Grid { strata },
            SamplerKind::Cmj { .. } => SamplerKind::Cmj { strata },
            k => k,
        };
        kind.build(spp as u64, seed).map_err(|e| e.to_string())
    }
}

impl std::str::FromStr for SamplerName {
    type Err = String;
    fn from_str(name: &str) -> Result<SamplerName, String> {
        let Some(&name) = NAMES.iter().find(|n| **n == name) else {
            return Err(format!(
                "unknown sampler '{name}' (known: {})",
                NAMES.join(", ")
            ));
        };
        let (family, randomize) = match name {
            "multijitter" => ("cmj", None),
            "ldsampler" => ("sobol", Some("owen")),
            n => match n.split_once('-') {
                Some((f, r)) => (f, Some(r)),
                None => (n, None),
            },
        };
        let kind = SamplerKind::parse(family, randomize, None).map_err(|e| e.to_string())?;
        Ok(SamplerName { name, kind })
    }
}

// By hand rather than derived: a derive would make the `&'static str` borrow from the input.
impl serde::Serialize for SamplerName {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name)
    }
}

impl<'de> serde::Deserialize<'de> for SamplerName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<SamplerName, D::Error> {
        <String as serde::Deserialize>::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

impl From<SamplerName> for String {
    fn from(n: SamplerName) -> String {
        n.name.into()
    }
}

/// Build sampler `name` with `spp` samples per pixel and `seed`; `Err` names the problem.
pub fn build(name: &str, spp: u32, seed: u64) -> Result<AnySampler, String> {
    name.parse::<SamplerName>()?.build(spp, seed)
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
        let n: SamplerName = "sobol-owen".parse().unwrap();
        assert_eq!(String::from(n), "sobol-owen");
    }
}
