//! The benchmark's spec: the top-level fields, one struct per part (`[chi2]`, `[samplers]`, ...),
//! their defaults (the full benchmark) and their validation, one check per sub-spec.

use super::PARTS;
use super::harness::{MAX_RUNS, Repeat};
use crate::sampler::points;
use crate::study::{SpecError, catalog};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

fn default_repeats() -> u32 {
    3
}
fn default_min_seconds() -> f64 {
    0.15
}
fn default_parts() -> Vec<String> {
    PARTS.iter().map(|s| s.to_string()).collect()
}

/// Spec of the benchmark (`kind = "bench"`); every field has a default, and the defaults are the
/// full benchmark (`experiments/bench.toml` spells them out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Timed runs per measurement (the fastest is reported, the median kept).
    #[serde(default = "default_repeats")]
    pub repeats: u32,
    /// Short measurements are repeated beyond `repeats` until their runs add up to this many
    /// seconds (at most [`MAX_RUNS`] runs): the fastest of many runs of a few milliseconds is far
    /// steadier than the fastest of three when other work shares the machine.
    #[serde(default = "default_min_seconds")]
    pub min_seconds: f64,
    /// Which parts to run (see [`PARTS`]).
    #[serde(default = "default_parts")]
    pub parts: Vec<String>,
    /// The per-warp chi-square throughput.
    #[serde(default)]
    pub chi2: Chi2Spec,
    /// Chi-square time against N and against the number of cells.
    #[serde(default)]
    pub chi2_scaling: Chi2ScalingSpec,
    /// Sampler generation rates.
    #[serde(default)]
    pub samplers: SamplersSpec,
    /// Convergence study times.
    #[serde(default)]
    pub convergence: ConvergenceSpec,
    /// Render throughput on a scene.
    #[serde(default)]
    pub render: RenderSpec,
    /// Render and BVH build time against the triangle count.
    #[serde(default)]
    pub render_scaling: RenderScalingSpec,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            repeats: default_repeats(),
            min_seconds: default_min_seconds(),
            parts: default_parts(),
            chi2: Chi2Spec::default(),
            chi2_scaling: Chi2ScalingSpec::default(),
            samplers: SamplersSpec::default(),
            convergence: ConvergenceSpec::default(),
            render: RenderSpec::default(),
            render_scaling: RenderScalingSpec::default(),
        }
    }
}

/// `[chi2]`: the per-warp chi-square throughput.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Chi2Spec {
    /// Samples per test.
    pub samples: u64,
    /// Which correct cases: ids, names or globs (`*` = every registered correct warp, at every
    /// parameter setting).
    pub warps: Vec<String>,
}

impl Default for Chi2Spec {
    fn default() -> Self {
        Chi2Spec {
            samples: 1_000_000,
            warps: vec!["*".into()],
        }
    }
}

/// `[chi2_scaling]`: one warp's test time against N and against the number of cells.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Chi2ScalingSpec {
    /// The warp (id or name of one correct case).
    pub warp: String,
    /// The ladder of sample counts (at the warp's default resolution).
    pub n: Vec<u64>,
    /// The ladder of cell counts (the grid nearest each, keeping the default aspect).
    pub cells: Vec<u64>,
    /// Samples per test on the cell ladder.
    pub cells_samples: u64,
}

impl Default for Chi2ScalingSpec {
    fn default() -> Self {
        Chi2ScalingSpec {
            warp: "cosine_hemisphere".into(),
            n: vec![100_000, 1_000_000, 10_000_000, 100_000_000],
            cells: vec![100, 1_000, 10_000, 100_000],
            cells_samples: 1_000_000,
        }
    }
}

/// `[samplers]`: values generated per second by every sampler of [`SamplerKind::catalog`]
/// (except `grid`, which is `stratified` without jitter).
///
/// [`SamplerKind::catalog`]: crate::sampler::SamplerKind::catalog
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SamplersSpec {
    /// Values per measurement (points = values / dims).
    pub values: u64,
    /// Dimensions of the generated sets.
    pub dims: Vec<u64>,
    /// Also time writing the whole set into one buffer (adds the memory bus).
    pub materialised: bool,
}

impl Default for SamplersSpec {
    fn default() -> Self {
        SamplersSpec {
            values: 1 << 21,
            dims: vec![2, 16],
            materialised: true,
        }
    }
}

/// `[convergence]`: convergence study wall times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConvergenceSpec {
    /// Time the CI-scale gate study ([`crate::study::convergence::Spec::gate`]).
    pub gate: bool,
    /// Also time the default study ([`crate::study::convergence::Spec::default`]) with this many replicates
    /// instead of its 256 (absent: skip it).
    pub default_replicates: Option<u32>,
    /// Timed runs of each study (they take seconds; overrides the top-level `repeats`).
    pub repeats: u32,
}

impl Default for ConvergenceSpec {
    fn default() -> Self {
        ConvergenceSpec {
            gate: true,
            default_replicates: Some(64),
            repeats: 1,
        }
    }
}

/// `[render]`: camera samples and rays per second, ao (cosine) and direct (MIS), on a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderSpec {
    /// The scene (its `$res` and `$spp` defaults are set from the fields below).
    pub scene: PathBuf,
    /// Film width and height.
    pub res: u32,
    /// Samples per pixel of each timed render.
    pub spp: u32,
}

impl Default for RenderSpec {
    fn default() -> Self {
        RenderSpec {
            scene: PathBuf::from("experiments/scenes/cornell-box/cornell_box.xml"),
            res: 256,
            spp: 16,
        }
    }
}

/// `[render_scaling]`: BVH build and ao render time against the triangle count of a procedural
/// height field ([`super::heightfield_mesh`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderScalingSpec {
    /// The ladder of triangle counts (each rounded to the nearest 2 n^2).
    pub triangles: Vec<u64>,
    /// Film width and height of the timed renders.
    pub res: u32,
    /// Samples per pixel of the timed renders.
    pub spp: u32,
}

impl Default for RenderScalingSpec {
    fn default() -> Self {
        RenderScalingSpec {
            triangles: vec![100, 1_000, 10_000, 100_000, 1_000_000],
            res: 128,
            spp: 8,
        }
    }
}

fn check_range(
    field: &'static str,
    v: u64,
    lo: u64,
    hi: u64,
    expected: &'static str,
) -> Result<(), SpecError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(SpecError::field(field, v, expected))
    }
}

fn check_ladder(
    field: &'static str,
    v: &[u64],
    lo: u64,
    hi: u64,
    expected: &'static str,
) -> Result<(), SpecError> {
    let mut distinct = v.to_vec();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct.len() < 2 {
        return Err(SpecError::field(field, format!("{v:?}"), expected)
            .with_hint("a slope needs at least two distinct values"));
    }
    for &x in v {
        check_range(field, x, lo, hi, expected)?;
    }
    Ok(())
}

impl Spec {
    /// Whether part `name` runs.
    pub fn runs(&self, name: &str) -> bool {
        self.parts.iter().any(|p| p == name)
    }

    /// How often the short measurements repeat.
    pub(super) fn repeat(&self) -> Repeat {
        Repeat {
            repeats: self.repeats,
            min_seconds: self.min_seconds,
        }
    }

    /// Check the values serde cannot; errors name the field.
    pub fn validate(&self) -> Result<(), SpecError> {
        self.validate_top()?;
        self.chi2.validate()?;
        self.chi2_scaling.validate()?;
        self.samplers.validate()?;
        self.convergence.validate(self.runs("convergence"))?;
        self.render.validate()?;
        self.render_scaling.validate()
    }

    fn validate_top(&self) -> Result<(), SpecError> {
        check_range(
            "repeats",
            self.repeats.into(),
            1,
            MAX_RUNS.into(),
            "in 1..=100",
        )?;
        if !(0.0..=60.0).contains(&self.min_seconds) {
            return Err(SpecError::field(
                "min_seconds",
                self.min_seconds,
                "in 0..=60 (seconds)",
            ));
        }
        if self.parts.is_empty() {
            return Err(SpecError::field("parts", "[]", "a non-empty list")
                .with_hint(format!("parts: {}", PARTS.join(", "))));
        }
        for (i, p) in self.parts.iter().enumerate() {
            if !PARTS.contains(&p.as_str()) {
                return Err(SpecError::field("parts", format!("{p:?}"), "a known part")
                    .with_hint(format!("parts: {}", PARTS.join(", "))));
            }
            if self.parts[..i].contains(p) {
                return Err(SpecError::field("parts", format!("{p:?}"), "listed once"));
            }
        }
        Ok(())
    }
}

impl Chi2Spec {
    fn validate(&self) -> Result<(), SpecError> {
        check_range(
            "chi2.samples",
            self.samples,
            1_000,
            1_000_000_000,
            "in 1000..=10^9",
        )?;
        if self.warps.is_empty() {
            return Err(SpecError::field(
                "chi2.warps",
                "[]",
                "a non-empty list of ids, names or globs",
            ));
        }
        let cases = catalog::correct_cases();
        for w in &self.warps {
            if !cases.iter().any(|k| catalog::matches(w, k)) {
                return Err(SpecError::field(
                    "chi2.warps",
                    format!("{w:?}"),
                    "an id, name or glob matching a registered correct warp",
                ));
            }
        }
        Ok(())
    }
}

impl Chi2ScalingSpec {
    fn validate(&self) -> Result<(), SpecError> {
        scaling_case(&self.warp)?;
        check_ladder(
            "chi2_scaling.n",
            &self.n,
            1_000,
            1_000_000_000,
            "a list of sample counts in 1000..=10^9",
        )?;
        check_ladder(
            "chi2_scaling.cells",
            &self.cells,
            4,
            10_000_000,
            "a list of cell counts in 4..=10^7",
        )?;
        check_range(
            "chi2_scaling.cells_samples",
            self.cells_samples,
            1_000,
            1_000_000_000,
            "in 1000..=10^9",
        )
    }
}

impl SamplersSpec {
    fn validate(&self) -> Result<(), SpecError> {
        check_range(
            "samplers.values",
            self.values,
            1_024,
            points::MAX_VALUES,
            "in 1024..=2^26",
        )?;
        if self.dims.is_empty() {
            return Err(SpecError::field(
                "samplers.dims",
                "[]",
                "a non-empty list of dimensions",
            ));
        }
        for &d in &self.dims {
            check_range("samplers.dims", d, 1, 256, "dimensions in 1..=256")?;
        }
        Ok(())
    }
}

impl ConvergenceSpec {
    /// `runs`: whether the convergence part is among the parts (then it must time something).
    fn validate(&self, runs: bool) -> Result<(), SpecError> {
        if let Some(r) = self.default_replicates {
            check_range(
                "convergence.default_replicates",
                r.into(),
                2,
                4096,
                "in 2..=4096",
            )?;
        }
        check_range(
            "convergence.repeats",
            self.repeats.into(),
            1,
            100,
            "in 1..=100",
        )?;
        if runs && !self.gate && self.default_replicates.is_none() {
            return Err(SpecError::field(
                "convergence.gate",
                "false",
                "true when the convergence part runs",
            )
            .with_hint(
                "or set convergence.default_replicates, or drop \"convergence\" from parts",
            ));
        }
        Ok(())
    }
}

impl RenderSpec {
    fn validate(&self) -> Result<(), SpecError> {
        check_range("render.res", self.res.into(), 1, 4096, "in 1..=4096")?;
        check_range("render.spp", self.spp.into(), 1, 65_536, "in 1..=65536")?;
        crate::render::check_image_size(self.res, self.res, self.spp).map_err(|e| {
            SpecError::field("render.res", self.res, "small enough for render.spp").with_hint(e)
        })
    }
}

impl RenderScalingSpec {
    fn validate(&self) -> Result<(), SpecError> {
        check_ladder(
            "render_scaling.triangles",
            &self.triangles,
            2,
            20_000_000,
            "a list of triangle counts in 2..=2 x 10^7",
        )?;
        check_range(
            "render_scaling.res",
            self.res.into(),
            1,
            4096,
            "in 1..=4096",
        )?;
        check_range(
            "render_scaling.spp",
            self.spp.into(),
            1,
            65_536,
            "in 1..=65536",
        )?;
        crate::render::check_image_size(self.res, self.res, self.spp).map_err(|e| {
            SpecError::field(
                "render_scaling.res",
                self.res,
                "small enough for render_scaling.spp",
            )
            .with_hint(e)
        })
    }
}

/// Index in [`catalog::correct_cases`] of the scaling warp.
pub(super) fn scaling_case(warp: &str) -> Result<usize, SpecError> {
    let cases = catalog::correct_cases();
    let found: Vec<usize> = cases
        .iter()
        .enumerate()
        .filter(|(_, c)| c.id == warp || c.name == warp)
        .map(|(i, _)| i)
        .collect();
    let Some(&i) = found.first() else {
        return Err(SpecError::field(
            "chi2_scaling.warp",
            format!("{warp:?}"),
            "the id or name of a registered correct warp",
        ));
    };
    Ok(i)
}
