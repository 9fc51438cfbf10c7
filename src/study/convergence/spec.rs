//! The spec of a convergence study: its fields and defaults, the CI-scale gate, the sampler and
//! integrand names (parsed once, when the spec is read), and the limits `validate` holds it to.

use crate::estimate::integrand::{Integrand, integrand_ids};
use crate::estimate::integrands::SQUARE;
use crate::sampler::{SamplerKind, SamplerSpec};
use crate::study::SpecError;
use serde::{Deserialize, Serialize};

/// A sampler entry of a spec: the entry as written (which `result.json` repeats) and the kind it
/// parses to. It can only be built by parsing, so a spec never holds an unknown sampler.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SamplerSpec", into = "SamplerSpec")]
pub struct SamplerEntry {
    spec: SamplerSpec,
    kind: SamplerKind,
}

impl SamplerEntry {
    /// Parse an entry; the error names the field `samplers`.
    pub fn new(spec: SamplerSpec) -> Result<SamplerEntry, SpecError> {
        let kind = SamplerKind::from_spec(&spec).map_err(|e| {
            SpecError::field("samplers", format!("{spec:?}"), "a known sampler").with_hint(e)
        })?;
        Ok(SamplerEntry { spec, kind })
    }

    /// Shorthand for a sampler name and optional randomisation (strata chosen per N).
    pub fn named(sampler: &str, randomize: Option<&str>) -> Result<SamplerEntry, SpecError> {
        SamplerEntry::new(SamplerSpec {
            sampler: sampler.into(),
            randomize: randomize.map(str::to_string),
            strata: None,
        })
    }

    /// The entry as written.
    pub fn spec(&self) -> &SamplerSpec {
        &self.spec
    }

    /// The sampler it names.
    pub fn kind(&self) -> SamplerKind {
        self.kind
    }
}

impl TryFrom<SamplerSpec> for SamplerEntry {
    type Error = SpecError;
    fn try_from(spec: SamplerSpec) -> Result<SamplerEntry, SpecError> {
        SamplerEntry::new(spec)
    }
}

impl From<SamplerEntry> for SamplerSpec {
    fn from(e: SamplerEntry) -> SamplerSpec {
        e.spec
    }
}

/// An integrand id of a spec: the id as written (which `result.json` repeats; it may differ from
/// [`Integrand::id`], e.g. `hemisphere/occluded_cosine/uniform`) and the integrand it parses to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct IntegrandName {
    name: String,
    integrand: Integrand,
}

impl IntegrandName {
    /// The id as written.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The integrand it names.
    pub fn integrand(&self) -> Integrand {
        self.integrand
    }
}

impl std::str::FromStr for IntegrandName {
    type Err = SpecError;
    /// Parse an id (see [`Integrand::parse`]); the error names the field `integrands` and lists
    /// the known ids.
    fn from_str(id: &str) -> Result<IntegrandName, SpecError> {
        match Integrand::parse(id) {
            Some(integrand) => Ok(IntegrandName {
                name: id.into(),
                integrand,
            }),
            None => Err(SpecError::field("integrands", id, "a known integrand id")
                .with_hint(format!("known: {}", integrand_ids().join(", ")))),
        }
    }
}

impl TryFrom<String> for IntegrandName {
    type Error = SpecError;
    fn try_from(id: String) -> Result<IntegrandName, SpecError> {
        id.parse()
    }
}

impl From<IntegrandName> for String {
    fn from(n: IntegrandName) -> String {
        n.name
    }
}

fn default_samplers() -> Vec<SamplerEntry> {
    [
        ("independent", None),
        ("stratified", None),
        ("lhs", None),
        ("cmj", None),
        ("pmj02", None),
        ("halton", Some("permute")),
        ("halton", Some("owen")),
        ("sobol", Some("xor")),
        ("sobol", Some("owen")),
    ]
    .into_iter()
    .map(|(s, r)| SamplerEntry::named(s, r).expect("the default samplers are known"))
    .collect()
}

fn default_integrands() -> Vec<IntegrandName> {
    SQUARE
        .iter()
        .map(|s| s.id().parse().expect("the square integrands' ids parse"))
        .collect()
}

/// The default ladder: powers of 4 and 1.5 x powers of 4 from 4 to 2^16 (15 values; the
/// non-powers of two show how sequences behave between their nets; every N factors into nearly
/// square strata).
pub fn default_ladder() -> Vec<u64> {
    let mut v = Vec::new();
    let mut p = 4u64;
    while p <= 65536 {
        v.push(p);
        if p * 3 / 2 < 65536 {
            v.push(p * 3 / 2);
        }
        p *= 4;
    }
    v
}

fn default_replicates() -> u32 {
    256
}
fn default_fit_min() -> u64 {
    256
}
fn default_bootstrap() -> u32 {
    2000
}

/// Spec of a convergence study (`kind = "convergence"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Samplers (with their randomisation); stratified/grid/CMJ strata are chosen per N as the most
    /// nearly square factorisation unless given.
    #[serde(default = "default_samplers")]
    pub samplers: Vec<SamplerEntry>,
    /// Integrand ids (see [`integrand_ids`]).
    #[serde(default = "default_integrands")]
    pub integrands: Vec<IntegrandName>,
    /// The ladder of sample counts.
    #[serde(default = "default_ladder")]
    pub n: Vec<u64>,
    /// Independent randomisations per (sampler, integrand, N).
    #[serde(default = "default_replicates")]
    pub replicates: u32,
    /// Master seed.
    #[serde(default)]
    pub seed: u64,
    /// Fits use the ladder's N >= this (the asymptotic part).
    #[serde(default = "default_fit_min")]
    pub fit_min_n: u64,
    /// Bootstrap resamples for the slope intervals.
    #[serde(default = "default_bootstrap")]
    pub bootstrap: u32,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            samplers: default_samplers(),
            integrands: default_integrands(),
            n: default_ladder(),
            replicates: default_replicates(),
            seed: 0,
            fit_min_n: default_fit_min(),
            bootstrap: default_bootstrap(),
        }
    }
}

impl Spec {
    /// The CI-scale gate: every default sampler on every kind of integrand the theory gives it a
    /// rate for (smooth, discontinuous, the axis-aligned and the diagonal step, 6D and 8D), 96
    /// replicates, N from 16 to 16384. Series without a theory band (e.g. XOR-Sobol on the
    /// diagonal step, Halton in 6D) are measured and reported, not held.
    pub fn gate() -> Spec {
        Spec {
            integrands: [
                "gaussian",
                "quarter_disk",
                "step",
                "triangle",
                "exponential_6d",
                "oscillatory_8d",
            ]
            .iter()
            .map(|id| id.parse().expect("the gate's integrands are known"))
            .collect(),
            n: vec![16, 64, 256, 1024, 4096, 16384],
            replicates: 96,
            fit_min_n: 64,
            bootstrap: 2000,
            ..Spec::default()
        }
    }

    /// The integrands, parsed.
    pub fn parsed_integrands(&self) -> Vec<Integrand> {
        self.integrands
            .iter()
            .map(IntegrandName::integrand)
            .collect()
    }
}

/// Most replicates per (sampler, integrand, N).
pub const MAX_REPLICATES: u32 = 1 << 16;
/// Most bootstrap resamples.
pub const MAX_BOOTSTRAP: u32 = 1 << 16;
/// Most entries in each of the lists `n`, `samplers` and `integrands`.
pub const MAX_LIST: usize = 64;
/// Most values (points x dimensions) of one point set: 2^26 f64, 512 MiB, per worker thread.
pub const MAX_SET_VALUES: u64 = 1 << 26;
/// Most replicate errors kept (samplers x integrands x N x replicates): 2^26 f64, 512 MiB.
pub const MAX_ERRORS: u64 = 1 << 26;
/// Most points drawn over the whole study (samplers x replicates x the sum of the ladder).
pub const MAX_TOTAL_POINTS: u64 = 1 << 40;

impl Spec {
    /// Check the values serde cannot, before anything is allocated (the messages give the
    /// limits): `replicates` in 2..=65536, `bootstrap` at most 65536, 1..=64 values of `n` each in
    /// 1..=2^24, 1..=64 samplers and integrands, point sets of at most 2^26 values, at most 2^26
    /// stored errors and 2^40 points in all. (Unknown sampler and integrand names are already
    /// refused when the spec is read.)
    pub fn validate(&self) -> Result<(), SpecError> {
        self.validate_fields()?;
        self.validate_lists()?;
        self.validate_sizes()
    }

    fn validate_fields(&self) -> Result<(), SpecError> {
        if self.replicates < 2 || self.replicates > MAX_REPLICATES {
            return Err(SpecError::field(
                "replicates",
                self.replicates,
                "in 2..=65536",
            ));
        }
        if self.bootstrap > MAX_BOOTSTRAP {
            return Err(SpecError::field(
                "bootstrap",
                self.bootstrap,
                "at most 65536",
            ));
        }
        if self.n.is_empty()
            || self.n.len() > MAX_LIST
            || self.n.iter().any(|&n| n == 0 || n > 1 << 24)
        {
            return Err(SpecError::field(
                "n",
                format!("{:?}", self.n),
                "a list of 1..=64 values, each in 1..=2^24",
            ));
        }
        Ok(())
    }

    fn validate_lists(&self) -> Result<(), SpecError> {
        if self.samplers.is_empty() {
            return Err(SpecError::field("samplers", "[]", "a non-empty list"));
        }
        if self.samplers.len() > MAX_LIST {
            return Err(SpecError::field(
                "samplers",
                format!("a list of {}", self.samplers.len()),
                "at most 64 samplers",
            ));
        }
        if self.integrands.len() > MAX_LIST {
            return Err(SpecError::field(
                "integrands",
                format!("a list of {}", self.integrands.len()),
                "at most 64 integrands",
            ));
        }
        if self.integrands.is_empty() {
            return Err(SpecError::field("integrands", "[]", "a non-empty list"));
        }
        Ok(())
    }

    /// The limits on memory and work, which depend on several fields together.
    fn validate_sizes(&self) -> Result<(), SpecError> {
        let dims = self
            .integrands
            .iter()
            .map(|f| f.integrand().dims())
            .max()
            .unwrap_or(2) as u64;
        let n_max = self.n.iter().copied().max().unwrap_or(0);
        if n_max.saturating_mul(dims) > MAX_SET_VALUES {
            return Err(SpecError::field(
                "n",
                n_max,
                "at most 2^26 / dims (the values of one point set)",
            )
            .with_hint(format!("the integrands need {dims} dimensions")));
        }
        let errors = (self.samplers.len() as u64)
            .saturating_mul(self.integrands.len() as u64)
            .saturating_mul(self.n.len() as u64)
            .saturating_mul(self.replicates as u64);
        if errors > MAX_ERRORS {
            return Err(SpecError::field(
                "replicates",
                self.replicates,
                "small enough that samplers x integrands x N x replicates <= 2^26 (the stored errors)",
            )
            .with_hint(format!("that product is {errors}")));
        }
        let points = self
            .n
            .iter()
            .fold(0u64, |a, &n| a.saturating_add(n))
            .saturating_mul(self.replicates as u64)
            .saturating_mul(self.samplers.len() as u64);
        if points > MAX_TOTAL_POINTS {
            return Err(SpecError::field(
                "n",
                format!("{:?}", self.n),
                "a ladder whose sum x replicates x samplers is at most 2^40 points",
            )
            .with_hint(format!("that product is {points}")));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Names are kept as written (`result.json` repeats the spec), even where the integrand's own
    /// id differs, and unknown names are refused when the spec is read, naming the field.
    #[test]
    fn names_parse_once_and_serialize_as_written() {
        let text = "integrands = [\"hemisphere/occluded_cosine/uniform\", \"gaussian\"]\nsamplers = [{ sampler = \"halton\", randomize = \"owen\" }, { sampler = \"cmj\", strata = [4, 4] }]\n";
        let spec: Spec = toml::from_str(text).unwrap();
        assert_eq!(
            spec.integrands[0].integrand().id(),
            "hemisphere/occluded_cosine(theta=0.600)/uniform"
        );
        let json = serde_json::to_value(&spec).unwrap();
        assert_eq!(
            json["integrands"],
            serde_json::json!(["hemisphere/occluded_cosine/uniform", "gaussian"])
        );
        assert_eq!(
            json["samplers"],
            serde_json::json!([
                { "sampler": "halton", "randomize": "owen" },
                { "sampler": "cmj", "strata": [4, 4] }
            ])
        );
        let e = toml::from_str::<Spec>("integrands = [\"gausian\"]\n").unwrap_err();
        assert!(e.to_string().contains("`integrands` = gausian"), "{e}");
        let e = toml::from_str::<Spec>("samplers = [{ sampler = \"sobel\" }]\n").unwrap_err();
        assert!(e.to_string().contains("`samplers`"), "{e}");
    }

    #[test]
    fn the_default_and_the_gate_validate() {
        Spec::default().validate().unwrap();
        Spec::gate().validate().unwrap();
        let empty = Spec {
            integrands: Vec::new(),
            ..Spec::gate()
        };
        assert!(
            empty
                .validate()
                .unwrap_err()
                .to_string()
                .contains("integrands")
        );
    }
}
