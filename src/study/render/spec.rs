//! The render spec (`experiments/render-*.toml`) and its validation. Integrator, strategy and
//! sampler names are parsed into their types when the spec is read (an unknown name is an error
//! naming its field there); [`Spec::validate`] checks the ranges and how the fields fit together.

use crate::render::integrator::{Integrator, IntegratorName, StrategyName};
use crate::render::planted::Planted;
use crate::render::samplers::SamplerName;
use crate::study::SpecError;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Largest `max_spp` of the ladder (its reference defaults to 8 x this).
pub const MAX_LADDER_SPP: u32 = 1 << 16;
/// Most strategies and samplers.
pub const MAX_LIST: usize = 16;
/// Most independent renders per ladder image.
pub const MAX_REPLICATES: u32 = 64;

fn default_samplers() -> Vec<SamplerName> {
    vec![SamplerName::INDEPENDENT]
}
fn default_max_spp() -> u32 {
    1024
}
fn default_grid_spp() -> u32 {
    100
}
fn default_res() -> u32 {
    48
}
fn default_fit_from() -> u32 {
    4
}
fn default_replicates() -> u32 {
    1
}
fn default_reference_sampler() -> SamplerName {
    "sobol-owen".parse().expect("a sampler name")
}
fn default_reference_replicates() -> u32 {
    4
}

/// `experiments/render-<name>.toml` (with `kind = "render"`, which [`crate::study::parse`]
/// consumes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Name: the report goes to `reports/render-<name>/`.
    pub name: String,
    /// Scene file (relative paths are relative to the working directory, like every path on
    /// the command line; run from the repository root).
    pub scene: PathBuf,
    /// `ao` or `direct`.
    pub integrator: IntegratorName,
    /// Strategies to compare (`uniform`, `cosine`, `light`, `mis`, `mis-balance`, ...).
    pub strategies: Vec<StrategyName>,
    /// Samplers to compare.
    #[serde(default = "default_samplers")]
    pub samplers: Vec<SamplerName>,
    /// Independent renders of every ladder image; each point's MSE is their mean, so the curves
    /// are smooth enough to compare samplers whose errors differ by tens of percent.
    #[serde(default = "default_replicates")]
    pub replicates: u32,
    /// Film width and height (fills the scene's `$res`).
    #[serde(default = "default_res")]
    pub res: u32,
    /// Largest spp of the ladder 1, 2, 4, ... (a power of two, >= 1024 for the full study).
    #[serde(default = "default_max_spp")]
    pub max_spp: u32,
    /// Slopes are fitted over spp >= this.
    #[serde(default = "default_fit_from")]
    pub fit_from_spp: u32,
    /// spp of the image grid.
    #[serde(default = "default_grid_spp")]
    pub grid_spp: u32,
    /// Reference spp (default 8 x max_spp).
    #[serde(default)]
    pub reference_spp: Option<u32>,
    /// Reference strategy (default: the first of `strategies`).
    #[serde(default)]
    pub reference_strategy: Option<StrategyName>,
    /// The reference's sampler (default `sobol-owen`: the error of the samplers a study compares
    /// can fall far below an independent reference's noise at any affordable spp, and then the
    /// subtraction of that noise is itself the error).
    #[serde(default = "default_reference_sampler")]
    pub reference_sampler: SamplerName,
    /// Independent renders the reference averages (`reference_spp / reference_replicates` spp
    /// each; default 4). The reference's variance is their spread: `s^2 / R` per pixel, unbiased
    /// for any randomised sampler because the renders are independent. With 1 the render's own
    /// sample variance over spp is used, which is right only for the independent sampler.
    #[serde(default = "default_reference_replicates")]
    pub reference_replicates: u32,
    /// AO distance (default unbounded).
    #[serde(default)]
    pub alpha: Option<f64>,
    /// Master seed.
    pub seed: u64,
    /// Optional agreement check against Mitsuba 3's converged render of the same scene.
    #[serde(default)]
    pub mitsuba: Option<MitsubaSpec>,
    /// A planted renderer bug built into every scene the study renders (one of
    /// [`crate::render::planted::PLANTED`]: `light-pdf`, `light-cosine`, `mis-weights`,
    /// `bvh-drop`), to see the `[mitsuba]` check reject it as `mcverify render --planted` does;
    /// absent (the default) for the correct renderer. The study's own reference carries the bug
    /// too, so only an independent reference (`[mitsuba]`) can see it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planted: Option<String>,
}

/// `[mitsuba]` table of a render spec: compare one image with Mitsuba 3's converged render of
/// the same XML (made by `scripts/mitsuba_reference.py` and committed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MitsubaSpec {
    /// Mitsuba's EXR (relative to the working directory).
    pub reference: PathBuf,
    /// The spp it was rendered with (its variance is ours scaled by spp / reference_spp).
    pub reference_spp: u32,
    /// Film size of the reference.
    pub res: u32,
    /// Our spp for the comparison.
    pub spp: u32,
    /// Our strategy for the comparison.
    pub strategy: StrategyName,
}

impl Spec {
    /// Check the values serde cannot (errors name the field).
    pub fn validate(&self) -> Result<(), String> {
        self.check_sizes()?;
        self.planted_bug()?;
        if let Some(a) = self.alpha
            && !(a > 0.0)
        {
            return Err(format!("field 'alpha': {a} must be positive"));
        }
        for s in self.strategies.iter().chain(&self.reference_strategy) {
            self.integrator_for(*s)
                .map_err(|e| format!("field 'strategies': {e}"))?;
        }
        if let Some(m) = &self.mitsuba {
            check_mitsuba(self, m)?;
        }
        if self.grid_spp == 0 || self.reference_spp == Some(0) {
            return Err("fields 'grid_spp' and 'reference_spp' must be positive".into());
        }
        self.check_reference()?;
        self.check_film(self.res, self.res)
    }

    /// The name, ladder, film size, list lengths and spp limits.
    fn check_sizes(&self) -> Result<(), String> {
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(format!(
                "field 'name': {:?} must be non-empty letters, digits, '-' or '_'",
                self.name
            ));
        }
        if !self.max_spp.is_power_of_two() {
            return Err(format!(
                "field 'max_spp': {} is not a power of two",
                self.max_spp
            ));
        }
        if self.max_spp > MAX_LADDER_SPP {
            return Err(format!(
                "field 'max_spp': {} is above the limit {MAX_LADDER_SPP}",
                self.max_spp
            ));
        }
        if self.replicates == 0 || self.replicates > MAX_REPLICATES {
            return Err(format!(
                "field 'replicates': {} out of range 1..={MAX_REPLICATES}",
                self.replicates
            ));
        }
        if self.res == 0 || self.res > 4096 {
            return Err(format!("field 'res': {} out of range 1..=4096", self.res));
        }
        if self.strategies.is_empty() {
            return Err("field 'strategies': empty".into());
        }
        if self.samplers.is_empty() {
            return Err("field 'samplers': empty".into());
        }
        if self.strategies.len() > MAX_LIST || self.samplers.len() > MAX_LIST {
            return Err(format!(
                "fields 'strategies' and 'samplers': at most {MAX_LIST} entries each"
            ));
        }
        if self.grid_spp > crate::render::MAX_SPP
            || self
                .reference_spp
                .is_some_and(|r| r > crate::render::MAX_SPP)
        {
            return Err(format!(
                "fields 'grid_spp' and 'reference_spp': at most {} samples per pixel",
                crate::render::MAX_SPP
            ));
        }
        Ok(())
    }

    /// The planted bug, parsed (`None` for the correct renderer); an unknown name is an error
    /// naming the field and listing the planted bugs.
    pub fn planted_bug(&self) -> Result<Option<Planted>, String> {
        self.planted
            .as_deref()
            .map(|s| {
                s.parse::<Planted>()
                    .map_err(|e| format!("field 'planted': {e}"))
            })
            .transpose()
    }

    /// The estimator of strategy `s` (the spec's integrator and AO distance).
    pub fn integrator_for(&self, s: StrategyName) -> Result<Integrator, String> {
        Integrator::new(
            self.integrator,
            Some(s),
            self.alpha.unwrap_or(f64::INFINITY),
        )
    }

    /// The estimators of `strategies`, in order (an error only for a spec that fails
    /// [`Spec::validate`]).
    pub(super) fn integrators(&self) -> Result<Vec<Integrator>, SpecError> {
        self.strategies
            .iter()
            .map(|s| {
                self.integrator_for(*s)
                    .map_err(|e| SpecError::Invalid(format!("field 'strategies': {e}")))
            })
            .collect()
    }

    /// The reference's strategy: `reference_strategy`, else the first of `strategies`.
    pub(super) fn reference_strategy(&self) -> StrategyName {
        self.reference_strategy.unwrap_or(self.strategies[0])
    }

    /// The largest image of the study (the reference, the grid and the ladder's top) on a
    /// `width x height` film must be within [`crate::render::check_image_size`]'s limits.
    pub(super) fn check_film(&self, width: u32, height: u32) -> Result<(), String> {
        let spp = self
            .reference_spp()
            .max(self.grid_spp)
            .max(self.max_spp)
            .min(crate::render::MAX_SPP.saturating_add(1));
        crate::render::check_image_size(width, height, spp)
            .map_err(|e| format!("fields 'res', 'max_spp', 'grid_spp', 'reference_spp': {e}"))
    }

    /// The reference's replicates: a count that divides its spp, and more than one unless its
    /// sampler is independent.
    fn check_reference(&self) -> Result<(), String> {
        let r = self.reference_replicates;
        if r == 0 || r > MAX_REPLICATES {
            return Err(format!(
                "field 'reference_replicates': {r} out of range 1..={MAX_REPLICATES}"
            ));
        }
        if !self.reference_spp().is_multiple_of(r) {
            return Err(format!(
                "fields 'reference_spp' and 'reference_replicates': {} spp do not split into {r} equal renders",
                self.reference_spp()
            ));
        }
        if r == 1 && self.reference_sampler != SamplerName::INDEPENDENT {
            return Err(format!(
                "field 'reference_replicates': 1 estimates the reference's variance from its own samples, which is right only for the independent sampler, not '{}'; use at least 2",
                self.reference_sampler.as_str()
            ));
        }
        Ok(())
    }

    /// The spp of each of the reference's renders.
    pub(super) fn reference_render_spp(&self) -> u32 {
        self.reference_spp() / self.reference_replicates.max(1)
    }

    /// The reference's spp: `reference_spp`, else 8 x `max_spp`.
    pub(super) fn reference_spp(&self) -> u32 {
        self.reference_spp.unwrap_or(self.max_spp.saturating_mul(8))
    }
}

/// The `[mitsuba]` table: film size, spp, and a strategy the integrator has.
fn check_mitsuba(spec: &Spec, m: &MitsubaSpec) -> Result<(), String> {
    if m.res == 0 || m.res > 4096 {
        return Err(format!(
            "field 'mitsuba.res': {} out of range 1..=4096",
            m.res
        ));
    }
    if m.spp == 0 || m.spp > 1 << 20 || m.reference_spp == 0 {
        return Err(format!(
            "fields 'mitsuba.spp' ({}) and 'mitsuba.reference_spp' ({}) must be positive (spp at most 2^20)",
            m.spp, m.reference_spp
        ));
    }
    crate::render::check_image_size(m.res, m.res, m.spp)
        .map_err(|e| format!("fields 'mitsuba.res' and 'mitsuba.spp': {e}"))?;
    spec.integrator_for(m.strategy)
        .map_err(|e| format!("field 'mitsuba.strategy': {e}"))?;
    Ok(())
}
