//! The BSDF adapter: a [`Bsdf`] tested at a sweep of incident directions, each by the exact
//! chi-square test of its sampled `wo` against its own `pdf(wi, .)` and by the consistency checks
//! a renderer relies on (sample pdf = pdf, weight = f |cos| / pdf, no unreachable lobe,
//! reciprocity, the white furnace).
//!
//! Per incident direction `wi`, in this order (the reason is the first failed check, named in
//! its first words, with the `wi` and, where there is one, the first failing `wo`):
//! 1. `input`: `wi` finite, of unit length, off the horizon, and below the surface only for a
//!    model with transmission;
//! 2. on each of the first `checks` samples (keyed uniforms, three per sample): `sample` (`wo`
//!    finite, unit, on a side the model scatters to; its pdf finite and > 0, its weight finite
//!    and >= 0), `values` (`pdf(wi, wo)` and `eval(wi, wo)` finite and >= 0), `sample pdf` (the
//!    sample's pdf equals `pdf(wi, wo)` to a relative `tolerance`), `weight` (the weight equals
//!    `eval(wi, wo) |wo.z| / pdf` to the same tolerance), `reachability` (`eval > 0` implies
//!    `pdf > 0`), `reciprocity` (for reciprocal models, `f(wi, wo) n(wi)^2 = f(wo, wi) n(wo)^2`
//!    to the same tolerance);
//! 3. the same `values`, `reachability` and `reciprocity` checks on a fixed grid of `wo`
//!    (cell centres of `grid` cells in (phi, z)), which finds lobes that sampling never visits,
//!    and `support`: `pdf > 0` only inside the declared [`Bsdf::support`];
//! 4. `normalisation`: the pdf's integral `A` over the sphere (exact cell integrals along the
//!    declared support) is at most 1 (beyond `1 + max(integral_tolerance, cubature bound)` no
//!    sampler has that density) and positive;
//! 5. `distribution`, two statistical tests: the number of the first `checks` samples that
//!    `sample` returned (not `None`) against Binomial(checks, A) (two-sided exact test); and
//!    Pearson's chi-square of `samples` returned directions (a `None` is redrawn, so the
//!    returned directions have density `pdf / A`) against `pdf / A`, with the cells cut along
//!    the support ([`crate::stats::chi2`]). Together they test the sub-probability measure
//!    `pdf d omega` the sampler claims, including the probability of failing;
//! 6. `furnace`: the albedo `a = integral of eval |cos theta_o| d omega` by the same exact cell
//!    integrals is at most 1 (within `integral_tolerance`), equal to 1 for a model that says it
//!    is lossless, and the mean weight of the checked samples (a `None` weighs 0), an unbiased
//!    estimate of `a`, agrees with it within the empirical Bernstein bound at level `alpha`
//!    (plus the same tolerance; see [`mean_weight_bound`]): a normal-theory interval is not
//!    enough, because a good model loses its energy in rare events (grazing, masked directions)
//!    that a few thousand draws may not meet, so the sample's own standard error is too small.
//!
//! False alarms: only the three statistical tests of steps 5 and 6 can reject correct code (the
//! pointwise tolerances sit far above the rounding of correct f64 code). A sweep of `K`
//! directions runs `3 K` of them, each at the Sidak level `alpha = 1 - (1 - family_alpha)^(1 /
//! 3K)`, so the sweep's family-wise false-alarm rate is `family_alpha` for independent tests (at
//! most that, by Bonferroni's bound `3 K alpha`, however they depend on each other).
//!
//! This file is long because the six steps are one pipeline over shared per-direction state (the
//! pointwise pass's sums feed the fraction and furnace tests, the pdf's cell integrals the
//! normalisation and the chi-square test); each step is its own function.

use crate::bsdf::{Bsdf, Lobes, is_direction};
use crate::rng::{self, Counter};
use crate::stats::chi2::{
    Cells, Config, IntegralCache, Outcome, StreamRng, StreamSource, case_key, default_resolution,
    panic_message, run_cached, sidak, test_grid,
};
use crate::stats::domain::{CellIntegrals, Domain, DomainError, DomainPoint, Grid, cell_integrals};
use crate::support::Support;
use glam::{DVec2, DVec3};
use rand::Rng;
use serde::Serialize;

/// Settings of a BSDF test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BsdfConfig {
    /// Returned samples per incident direction in the chi-square test.
    pub samples: u64,
    /// Samples per incident direction through the pointwise checks, the returned-fraction test
    /// and the furnace's mean weight.
    pub checks: u64,
    /// Master seed: the streams are keyed by (seed, model name, `wi`).
    pub seed: u64,
    /// Chi-square cells `[phi, z]` (`None`: the sphere's default, 101 x 50).
    pub resolution: Option<[u32; 2]>,
    /// The family-wise false-alarm rate of the whole sweep.
    pub family_alpha: f64,
    /// Relative tolerance of the pointwise equalities (sample pdf, weight, reciprocity):
    /// `|a - b| <= tolerance max(|a|, |b|)`. Default 1e-6: correct f64 code agrees to ~1e-12
    /// (the half vector recomputed from `wo` differs from the sampled one by a few ulps, which
    /// a lobe of roughness 1e-3 amplifies at most ~1e4 times), while every planted bug is off by
    /// a factor of order 1. Values below 1e-290 compare equal (see `close`).
    pub tolerance: f64,
    /// Cells `[phi, z]` of the fixed grid of `wo` for the reachability and reciprocity checks.
    pub grid: [u32; 2],
    /// Bias budget of the normalisation and furnace checks (raised to the cubature's own error
    /// bound when that is larger). Default 1e-6.
    pub integral_tolerance: f64,
}

impl Default for BsdfConfig {
    fn default() -> Self {
        BsdfConfig {
            samples: 1_000_000,
            checks: 100_000,
            seed: 0,
            resolution: None,
            family_alpha: 0.01,
            tolerance: 1e-6,
            grid: [96, 48],
            integral_tolerance: 1e-6,
        }
    }
}

/// The checks, in the order they run; [`Check::name`] opens every reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Check {
    /// Bad incident direction.
    Input,
    /// A returned sample is malformed (direction, side, its pdf or weight not usable).
    Sample,
    /// `pdf` or `eval` returned NaN, a negative or an infinite value.
    Values,
    /// The sample's pdf differs from `pdf(wi, wo)`.
    SamplePdf,
    /// The sample's weight differs from `eval |cos| / pdf`.
    Weight,
    /// `eval > 0` where `pdf = 0`.
    Reachability,
    /// `pdf > 0` outside the declared support.
    Support,
    /// `f(wi, wo) n(wi)^2 != f(wo, wi) n(wo)^2` for a reciprocal model.
    Reciprocity,
    /// The pdf integrates to more than 1 (or to 0).
    Normalisation,
    /// The returned fraction or the chi-square test rejects the claimed density.
    Distribution,
    /// Energy gain, a lossless model losing energy, or the mean weight off the albedo.
    Furnace,
    /// The model panicked.
    Panic,
    /// A callback of a model written in another language failed (see
    /// [`crate::check::foreign_bsdf`]).
    Callback,
}

impl Check {
    /// The check's name, as reasons spell it.
    pub fn name(self) -> &'static str {
        match self {
            Check::Input => "input",
            Check::Sample => "sample",
            Check::Values => "values",
            Check::SamplePdf => "sample pdf",
            Check::Weight => "weight",
            Check::Reachability => "reachability",
            Check::Support => "support",
            Check::Reciprocity => "reciprocity",
            Check::Normalisation => "normalisation",
            Check::Distribution => "distribution",
            Check::Furnace => "furnace",
            Check::Panic => "panic",
            Check::Callback => "callback",
        }
    }
}

/// The white furnace at one `wi`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Furnace {
    /// Albedo `integral of eval |cos theta_o|` by exact cell integrals.
    pub cubature: f64,
    /// The cubature's error bound.
    pub cubature_error: f64,
    /// Mean weight of the checked samples (`None` counts 0).
    pub mean_weight: f64,
    /// Its standard error.
    pub standard_error: f64,
    /// The range `[0, weight_range]` the weights are assumed to lie in: `max(1, largest weight
    /// seen)` (see [`mean_weight_bound`]).
    pub weight_range: f64,
}

/// The verdict at one incident direction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IncidentOutcome {
    /// The incident direction.
    pub wi: DVec3,
    /// Its polar angle from +z, degrees (above 90: from below).
    pub theta_deg: f64,
    /// Whether every check passed.
    pub passed: bool,
    /// The first failed check.
    pub check: Option<Check>,
    /// Why it failed, or a summary of what passed.
    pub reason: String,
    /// Integral of `pdf(wi, .)` over the sphere.
    pub pdf_integral: Option<f64>,
    /// Fraction of the checked samples that `sample` returned.
    pub returned_fraction: Option<f64>,
    /// The chi-square test of the returned directions.
    pub chi2: Option<Outcome>,
    /// The furnace.
    pub furnace: Option<Furnace>,
    /// Wall time of this direction's checks (seconds; not reproducible).
    pub seconds: f64,
}

/// The verdict on a model over a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BsdfOutcome {
    /// The model's name.
    pub name: String,
    /// Level of each statistical test (Sidak over `tests`).
    pub alpha: f64,
    /// The sweep's family-wise false-alarm rate.
    pub family_alpha: f64,
    /// Number of statistical tests in the sweep (3 per direction).
    pub tests: usize,
    /// Per direction, in sweep order.
    pub incident: Vec<IncidentOutcome>,
    /// Whether every direction passed.
    pub passed: bool,
    /// The first failing direction's check.
    pub check: Option<Check>,
    /// The first failing direction's reason, or a summary.
    pub reason: String,
}

/// The default sweep: polar angles 0, 45 and 80 degrees (normal, oblique, grazing) at azimuth 1
/// rad (off the axes, so an anisotropic model's two roughnesses both matter), and for a model
/// with transmission the same three from below (180, 135 and 100 degrees).
pub fn incident_sweep(lobes: Lobes) -> Vec<DVec3> {
    let mut thetas = vec![0.0, 45.0, 80.0];
    if lobes.transmission {
        thetas.extend([180.0, 135.0, 100.0]);
    }
    thetas.into_iter().map(direction_at).collect()
}

/// The direction of polar angle `theta_deg` at azimuth 1 rad (exactly +z or -z at 0 and 180).
pub fn direction_at(theta_deg: f64) -> DVec3 {
    if theta_deg == 0.0 {
        return DVec3::Z;
    }
    if theta_deg == 180.0 {
        return -DVec3::Z;
    }
    let t = theta_deg.to_radians();
    DVec3::new(t.sin() * 1f64.cos(), t.sin() * 1f64.sin(), t.cos())
}

/// Test `bsdf` over its default sweep ([`incident_sweep`]).
pub fn test_bsdf(bsdf: &dyn Bsdf, cfg: &BsdfConfig) -> Result<BsdfOutcome, DomainError> {
    test_bsdf_at(bsdf, &incident_sweep(bsdf.lobes()), cfg)
}

/// Test `bsdf` at the incident directions `wis`. Errors are bad settings only; whatever the
/// model does wrong is a failed [`BsdfOutcome`] with its reason.
pub fn test_bsdf_at(
    bsdf: &dyn Bsdf,
    wis: &[DVec3],
    cfg: &BsdfConfig,
) -> Result<BsdfOutcome, DomainError> {
    validate(cfg)?;
    let name = guard(|| bsdf.name()).unwrap_or_else(|_| "(unnamed bsdf)".into());
    sweep(name, wis, cfg, |name, wi, alpha| {
        test_incident(bsdf, name, wi, cfg, alpha)
    })
}

/// The settings [`test_bsdf_at`] refuses.
pub(crate) fn validate(cfg: &BsdfConfig) -> Result<(), DomainError> {
    if !(cfg.family_alpha > 0.0 && cfg.family_alpha < 1.0) {
        return Err(DomainError::Config(format!(
            "family_alpha = {} must lie in (0, 1)",
            cfg.family_alpha
        )));
    }
    if !(cfg.tolerance >= 0.0 && cfg.integral_tolerance >= 0.0) || cfg.checks < 2 {
        return Err(DomainError::Config(
            "tolerances must be numbers >= 0 and checks >= 2".into(),
        ));
    }
    Ok(())
}

/// The sweep of [`test_bsdf_at`] (settings already checked) with `incident(name, wi, alpha)`
/// testing one direction; [`crate::check::foreign_bsdf`] runs its replay rounds there.
pub(crate) fn sweep(
    name: String,
    wis: &[DVec3],
    cfg: &BsdfConfig,
    mut incident_at: impl FnMut(&str, DVec3, f64) -> Result<IncidentOutcome, DomainError>,
) -> Result<BsdfOutcome, DomainError> {
    let tests = 3 * wis.len();
    let alpha = sidak(cfg.family_alpha, tests);
    let mut incident = Vec::with_capacity(wis.len());
    for &wi in wis {
        incident.push(incident_at(&name, wi, alpha)?);
    }
    let first = incident.iter().find(|o| !o.passed);
    let (passed, check, reason) = match first {
        Some(o) => (false, o.check, o.reason.clone()),
        None => (
            true,
            None,
            format!(
                "all checks passed at {} incident directions ({tests} statistical tests at alpha = {alpha:.3e} each, family-wise {})",
                wis.len(),
                cfg.family_alpha
            ),
        ),
    };
    Ok(BsdfOutcome {
        name,
        alpha,
        family_alpha: cfg.family_alpha,
        tests,
        incident,
        passed,
        check,
        reason,
    })
}

/// A failed check and its message.
struct Fail(Check, String);

/// Run `f`, turning a panic into its message.
fn guard<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| panic_message(p.as_ref()))
}

/// The name of the test at one `wi`: it keys the random streams of that direction.
pub(crate) fn case_name(name: &str, wi: DVec3) -> String {
    format!("{name} at wi = {}", fmt_dir(wi))
}

pub(crate) fn fmt_dir(w: DVec3) -> String {
    format!("({:.6}, {:.6}, {:.6})", w.x, w.y, w.z)
}

/// `|a - b| <= tol max(|a|, |b|) + 1e-290`: the absolute floor forgives values so small that
/// they are subnormal (below 2.2e-308 a double keeps fewer digits than the tolerance asks for;
/// a grazing Beckmann lobe's `exp(-tan^2 / alpha^2)` gets there).
fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()) + 1e-290
}

/// Everything measured at one `wi`, filled in as the checks run.
struct Measured {
    pdf_integral: Option<f64>,
    returned_fraction: Option<f64>,
    chi2: Option<Outcome>,
    furnace: Option<Furnace>,
}

pub(crate) fn test_incident(
    bsdf: &dyn Bsdf,
    name: &str,
    wi: DVec3,
    cfg: &BsdfConfig,
    alpha: f64,
) -> Result<IncidentOutcome, DomainError> {
    let t0 = std::time::Instant::now();
    let mut m = Measured {
        pdf_integral: None,
        returned_fraction: None,
        chi2: None,
        furnace: None,
    };
    let result = guard(|| checks_at(bsdf, name, wi, cfg, alpha, &mut m));
    let verdict = match result {
        Ok(Ok(v)) => v,
        Ok(Err(e)) => return Err(e),
        Err(msg) => Err(Fail(Check::Panic, format!("the BSDF panicked: {msg}"))),
    };
    let (passed, check, reason) = match verdict {
        Ok(summary) => (true, None, summary),
        Err(Fail(c, msg)) => (
            false,
            Some(c),
            format!("{}: {msg} (wi = {})", c.name(), fmt_dir(wi)),
        ),
    };
    Ok(IncidentOutcome {
        wi,
        theta_deg: if wi.is_finite() {
            wi.z.clamp(-1.0, 1.0).acos().to_degrees()
        } else {
            f64::NAN
        },
        passed,
        check,
        reason,
        pdf_integral: m.pdf_integral,
        returned_fraction: m.returned_fraction,
        chi2: m.chi2,
        furnace: m.furnace,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The checks of the module docs at one `wi`: `Ok(Ok(summary))` when all pass.
fn checks_at(
    bsdf: &dyn Bsdf,
    name: &str,
    wi: DVec3,
    cfg: &BsdfConfig,
    alpha: f64,
    m: &mut Measured,
) -> Result<Result<String, Fail>, DomainError> {
    let lobes = bsdf.lobes();
    if let Err(f) = check_input(wi, lobes) {
        return Ok(Err(f));
    }
    let case = case_name(name, wi);
    let support = bsdf.support(wi);
    let key = case_key(cfg.seed, &case);
    let pass = match pointwise(
        bsdf,
        wi,
        lobes,
        cfg,
        Counter {
            key: rng::derive(key, 1),
        },
    ) {
        Ok(p) => p,
        Err(f) => return Ok(Err(f)),
    };
    if let Err(f) = grid_checks(bsdf, wi, &support, cfg) {
        return Ok(Err(f));
    }
    let chi2_cfg = Config {
        samples: cfg.samples,
        seed: cfg.seed,
        resolution: cfg.resolution,
        alpha,
        inverse_checks: 0,
        jacobian_checks: 0,
        keep_points: 0,
        // Equal areas for every BSDF, a shipped model or a user's: a BSDF's support is declared
        // as the whole (hemi)sphere, but its density is often 0 on part of it (a rough
        // dielectric's transmission where the half-vector would lie below the surface), and the
        // rule's wide cells there let the cubature read 0 for a cell a sample can reach (a false
        // rejection, measured on rough_dielectric(ggx, alpha=0.3, eta=1.5)); the rule's
        // marginals per incident direction also cost the BSDF suite 4x (tests/bsdf.rs 313 s
        // against 70 s).
        cells: Cells::EqualArea,
        ..Config::default()
    };
    chi2_cfg.validate()?;
    let mut integrate =
        |g: &Grid| cell_integrals(g, &support, |c| bsdf.pdf(wi, DVec3::from_param(c)));
    let grid = test_grid(
        &case,
        Domain::Sphere,
        &support,
        &chi2_cfg,
        None,
        &mut integrate,
    )?;
    // 4. Normalisation.
    let pdf_cells = match cell_integrals(&grid, &support, |c| bsdf.pdf(wi, DVec3::from_param(c)))? {
        Ok(c) => c,
        Err(fault) => return Ok(Err(values_fault("pdf", fault.at, fault.value))),
    };
    let a: f64 = pdf_cells.values.iter().sum();
    m.pdf_integral = Some(a);
    let tol = cfg.integral_tolerance.max(pdf_cells.error_bound());
    if !(a <= 1.0 + tol) {
        return Ok(Err(Fail(
            Check::Normalisation,
            format!(
                "pdf(wi, .) integrates to {a:.9} over the sphere, more than 1 (tolerance {tol:.1e}): no sampler has this density"
            ),
        )));
    }
    if !(a > 0.0) {
        return Ok(Err(Fail(
            Check::Normalisation,
            "pdf(wi, .) integrates to 0: the model claims it never scatters".into(),
        )));
    }
    // 5. The distribution: the returned fraction, then the returned directions.
    let n = cfg.checks;
    let frac = pass.returned as f64 / n as f64;
    m.returned_fraction = Some(frac);
    let p_frac = binomial_two_sided(pass.returned, n, a.min(1.0));
    if !(p_frac >= alpha) {
        return Ok(Err(Fail(
            Check::Distribution,
            format!(
                "sample returned a direction for {} of {n} draws (fraction {frac:.6}), but pdf(wi, .) integrates to {a:.6}: two-sided binomial p = {p_frac:.3e} < alpha = {alpha:.3e}",
                pass.returned
            ),
        )));
    }
    let out = chi_square(bsdf, &case, wi, &support, a, &pdf_cells, &grid, &chi2_cfg)?;
    let accepted = out.accepted;
    let chi2_reason = out.reason.clone();
    let worst = worst_cell(&out);
    m.chi2 = Some(out);
    if !accepted {
        return Ok(Err(Fail(
            Check::Distribution,
            format!(
                "the returned directions do not follow pdf(wi, .) / {a:.6}: {chi2_reason}{}",
                worst.map_or(String::new(), |w| format!(
                    "; largest deviation in the cell around wo = {}",
                    fmt_dir(w)
                ))
            ),
        )));
    }
    // 6. The furnace.
    let f_cells = match cell_integrals(&grid, &support, |c| {
        let wo = DVec3::from_param(c);
        bsdf.eval(wi, wo) * wo.z.abs()
    })? {
        Ok(c) => c,
        Err(fault) => return Ok(Err(values_fault("eval |cos|", fault.at, fault.value))),
    };
    let albedo: f64 = f_cells.values.iter().sum();
    let bound = f_cells.error_bound();
    let nf = n as f64;
    let mean = pass.sum_w / nf;
    let var = ((pass.sum_w2 / nf - mean * mean) * nf / (nf - 1.0)).max(0.0);
    let se = (var / nf).sqrt();
    let record = Furnace {
        cubature: albedo,
        cubature_error: bound,
        mean_weight: mean,
        standard_error: se,
        weight_range: pass.max_weight.0.max(1.0),
    };
    let verdict = furnace(bsdf, &record, &pass, cfg, alpha);
    m.furnace = Some(record);
    if let Err(f) = verdict {
        return Ok(Err(f));
    }
    Ok(Ok(format!(
        "passed: {} samples checked ({} returned), pdf integral {a:.6}, chi-square p = {:.3}, albedo {albedo:.6} (mean weight {mean:.6} +- {se:.1e}){}",
        n,
        pass.returned,
        m.chi2.as_ref().and_then(|o| o.p_value).unwrap_or(f64::NAN),
        if chi2_reason.contains("(") && chi2_reason.contains("cells' expected counts") {
            format!("; caveat: {chi2_reason}")
        } else {
            String::new()
        }
    )))
}

/// Whether `wi` passes the `input` check (step 1) for a model with these lobes.
pub(crate) fn input_ok(wi: DVec3, lobes: Lobes) -> bool {
    check_input(wi, lobes).is_ok()
}

fn check_input(wi: DVec3, lobes: Lobes) -> Result<(), Fail> {
    if !is_direction(wi) {
        return Err(Fail(
            Check::Input,
            format!("wi = {wi:?} is not a finite unit direction"),
        ));
    }
    if wi.z == 0.0 {
        return Err(Fail(Check::Input, "wi lies on the horizon".into()));
    }
    if wi.z < 0.0 && !lobes.transmission {
        return Err(Fail(
            Check::Input,
            "wi is below the surface of a model without transmission".into(),
        ));
    }
    Ok(())
}

fn values_fault(what: &str, at: DVec2, value: f64) -> Fail {
    Fail(
        Check::Values,
        format!(
            "{what}(wi, wo) is {value} at wo = {} (found while integrating it)",
            fmt_dir(DVec3::from_param(at))
        ),
    )
}

/// Sums of the pointwise pass.
struct Pass {
    returned: u64,
    sum_w: f64,
    sum_w2: f64,
    /// The largest weight and where.
    max_weight: (f64, DVec3),
}

/// Step 2 on `cfg.checks` samples drawn from `counter` (sample `i` reads values `3i .. 3i + 2`).
fn pointwise(
    bsdf: &dyn Bsdf,
    wi: DVec3,
    lobes: Lobes,
    cfg: &BsdfConfig,
    counter: Counter,
) -> Result<Pass, Fail> {
    let tol = cfg.tolerance;
    let mut pass = Pass {
        returned: 0,
        sum_w: 0.0,
        sum_w2: 0.0,
        max_weight: (0.0, DVec3::ZERO),
    };
    for i in 0..cfg.checks {
        let u = |k: u64| rng::u64_to_unit52(counter.u64_at(3 * i + k));
        let Some(s) = bsdf.sample(wi, u(0), DVec2::new(u(1), u(2))) else {
            continue;
        };
        pass.returned += 1;
        let wo = s.wo;
        let at = |msg: String| format!("sample {i}: {msg} at wo = {}", fmt_dir(wo));
        if !is_direction(wo) {
            return Err(Fail(
                Check::Sample,
                format!("sample {i}: wo = {wo:?} is not a finite unit direction"),
            ));
        }
        let side = wo.z * wi.z;
        if side == 0.0 {
            return Err(Fail(Check::Sample, at("wo lies on the horizon".into())));
        }
        if side < 0.0 && !lobes.transmission {
            return Err(Fail(
                Check::Sample,
                at(
                    "wo is on the other side of the surface, and the model has no transmission"
                        .into(),
                ),
            ));
        }
        if side > 0.0 && !lobes.reflection {
            return Err(Fail(
                Check::Sample,
                at("wo is on the side of wi, and the model has no reflection".into()),
            ));
        }
        if !(s.pdf.is_finite() && s.pdf > 0.0) {
            return Err(Fail(
                Check::Sample,
                at(format!("the sample's pdf is {}", s.pdf)),
            ));
        }
        if !(s.weight.is_finite() && s.weight >= 0.0) {
            return Err(Fail(
                Check::Sample,
                at(format!("the sample's weight is {}", s.weight)),
            ));
        }
        let p = bsdf.pdf(wi, wo);
        let f = bsdf.eval(wi, wo);
        for (what, v) in [("pdf", p), ("eval", f)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Fail(Check::Values, at(format!("{what}(wi, wo) = {v}"))));
            }
        }
        if !close(s.pdf, p, tol) {
            return Err(Fail(
                Check::SamplePdf,
                at(format!(
                    "the sample's pdf {:.9e} differs from pdf(wi, wo) = {p:.9e} (relative {:.2e} > {tol:.0e})",
                    s.pdf,
                    (s.pdf - p).abs() / s.pdf.max(p)
                )),
            ));
        }
        let expect = f * wo.z.abs() / s.pdf;
        if !close(s.weight, expect, tol) {
            return Err(Fail(
                Check::Weight,
                at(format!(
                    "the weight {:.9e} differs from eval |cos theta_o| / pdf = {expect:.9e} (relative {:.2e} > {tol:.0e})",
                    s.weight,
                    (s.weight - expect).abs() / s.weight.max(expect)
                )),
            ));
        }
        if bsdf.reciprocal()
            && let Err(msg) = reciprocity(bsdf, wi, wo, f, tol)
        {
            return Err(Fail(Check::Reciprocity, at(msg)));
        }
        pass.sum_w += s.weight;
        pass.sum_w2 += s.weight * s.weight;
        if s.weight > pass.max_weight.0 {
            pass.max_weight = (s.weight, wo);
        }
    }
    Ok(pass)
}

/// `f(wi, wo) n(wi)^2 = f(wo, wi) n(wo)^2`, with `f = f(wi, wo)` already known.
fn reciprocity(bsdf: &dyn Bsdf, wi: DVec3, wo: DVec3, f: f64, tol: f64) -> Result<(), String> {
    let back = bsdf.eval(wo, wi);
    if !(back.is_finite() && back >= 0.0) {
        return Err(format!("eval(wo, wi) = {back}"));
    }
    let (ni, no) = (bsdf.ior(wi), bsdf.ior(wo));
    let (a, b) = (f * ni * ni, back * no * no);
    if close(a, b, tol) {
        return Ok(());
    }
    Err(format!(
        "f(wi, wo) n(wi)^2 = {a:.9e} but f(wo, wi) n(wo)^2 = {b:.9e} (relative {:.2e} > {tol:.0e})",
        (a - b).abs() / a.max(b)
    ))
}

/// Step 3 on the cell centres of `cfg.grid` (phi-major within each z row, rows from z = -1).
fn grid_checks(
    bsdf: &dyn Bsdf,
    wi: DVec3,
    support: &Support,
    cfg: &BsdfConfig,
) -> Result<(), Fail> {
    let [nphi, nz] = cfg.grid;
    for j in 0..nz {
        for i in 0..nphi {
            let c = DVec2::new(
                (i as f64 + 0.5) / nphi as f64 * std::f64::consts::TAU,
                -1.0 + (j as f64 + 0.5) * 2.0 / nz as f64,
            );
            let wo = DVec3::from_param(c);
            let at = |msg: String| format!("grid direction {msg} at wo = {}", fmt_dir(wo));
            let p = bsdf.pdf(wi, wo);
            let f = bsdf.eval(wi, wo);
            for (what, v) in [("pdf", p), ("eval", f)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(Fail(Check::Values, at(format!("{what}(wi, wo) = {v}"))));
                }
            }
            if f > 0.0 && p == 0.0 {
                return Err(Fail(
                    Check::Reachability,
                    at(format!(
                        "eval(wi, wo) = {f:.6e} > 0 but pdf(wi, wo) = 0: a lobe that sampling never reaches"
                    )),
                ));
            }
            if p > 0.0 && !support.contains_dir(wo) {
                return Err(Fail(
                    Check::Support,
                    at(format!(
                        "pdf(wi, wo) = {p:.6e} > 0 outside the declared support {support:?}"
                    )),
                ));
            }
            if bsdf.reciprocal()
                && let Err(msg) = reciprocity(bsdf, wi, wo, f, cfg.tolerance)
            {
                return Err(Fail(Check::Reciprocity, at(msg)));
            }
        }
    }
    Ok(())
}

fn binomial_two_sided(k: u64, n: u64, p: f64) -> f64 {
    crate::stats::binomial_two_sided(k, n, p).unwrap_or(0.0)
}

/// The chi-square test of the returned directions against `pdf / a`, with the cell integrals
/// already computed (`cells`, of `pdf`) scaled by `1 / a` and handed to the test through a cache.
#[allow(clippy::too_many_arguments)]
fn chi_square(
    bsdf: &dyn Bsdf,
    case: &str,
    wi: DVec3,
    support: &Support,
    a: f64,
    cells: &CellIntegrals,
    grid: &crate::stats::domain::Grid,
    cfg: &Config,
) -> Result<Outcome, DomainError> {
    let scaled = CellIntegrals {
        values: cells.values.iter().map(|v| v / a).collect(),
        errors: cells.errors.iter().map(|e| e / a).collect(),
        unconverged: cells.unconverged,
    };
    let cache = IntegralCache::default();
    // The rule's grid of pdf / a is pdf's: handed over too, so the test bins into `grid`.
    let res = cfg
        .resolution
        .unwrap_or_else(|| default_resolution(&Domain::Sphere));
    cache.grid_or_compute(case, Domain::Sphere, res, cfg.cubature_tolerance(), || {
        Ok(grid.clone())
    })?;
    cache.get_or_compute(case, grid, || Ok(Ok(scaled)))?;
    // A `None` is redrawn: the returned directions have density pdf / a. The stream's budget
    // stops a sampler that (almost) never returns; the returned-fraction test ran first.
    let src = StreamSource::new(case_key(cfg.seed, case), |r: &mut StreamRng| {
        loop {
            let u0 = rng::u64_to_unit52(r.next_u64());
            let u1 = rng::u64_to_unit52(r.next_u64());
            let u2 = rng::u64_to_unit52(r.next_u64());
            if let Some(s) = bsdf.sample(wi, u0, DVec2::new(u1, u2)) {
                return s.wo;
            }
        }
    });
    run_cached(
        case,
        Domain::Sphere,
        support,
        &src,
        |wo: DVec3| bsdf.pdf(wi, wo) / a,
        None::<fn(DVec3) -> Option<DVec2>>,
        cfg,
        Some(&cache),
    )
}

/// The centre of the cell with the largest `(O - E)^2 / E` (for the reason).
fn worst_cell(out: &Outcome) -> Option<DVec3> {
    let h = out.histogram.as_ref()?;
    let (mut best, mut at) = (f64::NEG_INFINITY, None);
    for (i, (&o, &e)) in h.observed.iter().zip(&h.expected).enumerate() {
        let t = if e > 0.0 {
            (o as f64 - e).powi(2) / e
        } else if o > 0 {
            f64::INFINITY
        } else {
            continue;
        };
        if t > best {
            best = t;
            at = Some(i);
        }
    }
    let i = at? as u32;
    let (ix, iy) = (i % h.nx, i / h.nx);
    let c = DVec2::new(
        (ix as f64 + 0.5) / h.nx as f64 * std::f64::consts::TAU,
        -1.0 + (iy as f64 + 0.5) * 2.0 / h.ny as f64,
    );
    Some(DVec3::from_param(c))
}

/// Step 6 (see the module docs) on the furnace's record.
fn furnace(
    bsdf: &dyn Bsdf,
    f: &Furnace,
    pass: &Pass,
    cfg: &BsdfConfig,
    alpha: f64,
) -> Result<(), Fail> {
    let (albedo, mean, se, range) = (f.cubature, f.mean_weight, f.standard_error, f.weight_range);
    let tol = cfg.integral_tolerance.max(f.cubature_error);
    let (wmax, wmax_at) = pass.max_weight;
    if !(albedo <= 1.0 + tol) {
        return Err(Fail(
            Check::Furnace,
            format!(
                "the albedo integral of eval |cos theta_o| is {albedo:.9} > 1 (tolerance {tol:.1e}): the model creates energy (largest weight {wmax:.6} at wo = {})",
                fmt_dir(wmax_at)
            ),
        ));
    }
    if bsdf.lossless() && !((albedo - 1.0).abs() <= tol) {
        return Err(Fail(
            Check::Furnace,
            format!(
                "the model says it is lossless, but its albedo is {albedo:.9}, not 1 (tolerance {tol:.1e})"
            ),
        ));
    }
    let spread = mean_weight_bound(se, cfg.checks, range, alpha);
    if !((mean - albedo).abs() <= spread + tol) {
        return Err(Fail(
            Check::Furnace,
            format!(
                "the mean weight {mean:.9} (standard error {se:.2e}) differs from the albedo {albedo:.9} by more than the empirical Bernstein bound {spread:.2e} (weights in [0, {range:.3}], alpha = {alpha:.1e}) + {tol:.1e}: the weights do not average to the integral of eval |cos|"
            ),
        ));
    }
    Ok(())
}

/// Half-width of a two-sided confidence interval of level `1 - alpha` for the mean of `n`
/// independent weights in `[0, range]`, from their standard error `se` (sample standard
/// deviation over `sqrt(n)`): the empirical Bernstein bound (Maurer and Pontil 2009, "Empirical
/// Bernstein bounds and sample variance penalization", Theorem 4, applied to both tails with
/// `alpha / 2` each), `sqrt(2 V ln(4 / alpha) / n) + 7 range ln(4 / alpha) / (3 (n - 1))` with
/// `V = n se^2` the sample variance.
///
/// Why not `z se`: a correct model's weights are nearly constant except on rare outcomes (a
/// masked grazing direction, a failed draw weighing 0). Until a run meets them the sample
/// variance misses them and the mean sits above the albedo by more than `z se` (the rough
/// Beckmann dielectric at normal incidence: mean 0.999987, se 8.2e-6 over 2000 draws, albedo
/// 0.999854 by cubature, by a 16000 x 2000 midpoint rule and by 1.6e7 stratified draws alike).
/// The second term bounds what such unseen outcomes can move the mean; it holds for every
/// distribution on `[0, range]`. The range is `max(1, largest weight seen)`: at most 1 for
/// every shipped model (visible-normal weights are `G2 / G1 <= 1`, a mixture's weight is at
/// most its lobes' largest), an assumption for a user's model.
pub fn mean_weight_bound(se: f64, n: u64, range: f64, alpha: f64) -> f64 {
    if n < 2 {
        return f64::INFINITY;
    }
    let nf = n as f64;
    let l = (4.0 / alpha).ln();
    (2.0 * l).sqrt() * se + 7.0 * range * l / (3.0 * (nf - 1.0))
}

/// The p-value that goes with [`mean_weight_bound`]: the smallest `alpha` at which a mean
/// `excess` away from the albedo (after any tolerance) lies outside the bound, so the furnace
/// rejects iff this is below its level. With `x = sqrt(ln(4 / alpha))` the bound is
/// `A x^2 + B x`, `A = 7 range / (3 (n - 1))`, `B = sqrt(2) se`; solving `A x^2 + B x = excess`
/// gives `p = min(1, 4 exp(-x^2))`.
pub fn mean_weight_p_value(excess: f64, se: f64, n: u64, range: f64) -> f64 {
    if !(excess > 0.0) || n < 2 {
        return 1.0;
    }
    let a = 7.0 * range / (3.0 * (n as f64 - 1.0));
    let b = std::f64::consts::SQRT_2 * se;
    let x = (-b + (b * b + 4.0 * a * excess).sqrt()) / (2.0 * a);
    (4.0 * (-x * x).exp()).min(1.0)
}
