//! Planted renderer bugs: deliberate mistakes, never active by default, that the agreement check
//! against Mitsuba 3 ([`super::agreement`]) must reject through the same code path users run.
//!
//! A planted bug lives in the [`super::world::World`] (set by [`super::world::World::with_planted`]),
//! because one of them acts when the BVH is built and the others where the world's light sampling
//! and the direct integrator read it; `World::new` never plants one.

/// A deliberate renderer bug.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Planted {
    /// Light sampling reports a solid-angle density 5 % too high for the first triangle of the
    /// first mesh emitter (the contributions it samples come out 5 % dark; MIS weights shift too).
    LightPdf,
    /// The area-to-solid-angle conversion of mesh emitters forgets the cosine at the light:
    /// `p_w = p_A r^2` instead of `p_A r^2 / |cos theta_y|`, in sampling and in the MIS density.
    LightCosine,
    /// MIS weights that do not sum to one: the balance heuristic for the light sample, the power
    /// heuristic for the BSDF sample.
    MisWeights,
    /// The BVH drops one triangle: the largest-area non-emitting one is built as a point (its
    /// index stays, so nothing else moves), so rays pass through it.
    BvhDrop,
}

/// Every planted bug with its name (as `--planted` spells it).
pub const PLANTED: &[(&str, Planted)] = &[
    ("light-pdf", Planted::LightPdf),
    ("light-cosine", Planted::LightCosine),
    ("mis-weights", Planted::MisWeights),
    ("bvh-drop", Planted::BvhDrop),
];

impl Planted {
    /// Its name.
    pub fn name(self) -> &'static str {
        PLANTED
            .iter()
            .find(|(_, p)| *p == self)
            .map(|(n, _)| *n)
            .expect("every variant is listed")
    }
}

impl std::str::FromStr for Planted {
    type Err = String;
    fn from_str(s: &str) -> Result<Planted, String> {
        PLANTED
            .iter()
            .find(|(n, _)| *n == s)
            .map(|&(_, p)| p)
            .ok_or_else(|| {
                let known: Vec<&str> = PLANTED.iter().map(|(n, _)| *n).collect();
                format!("unknown planted bug '{s}' (known: {})", known.join(", "))
            })
    }
}
