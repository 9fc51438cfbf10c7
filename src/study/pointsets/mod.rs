//! The point-set study: discrepancy table, stratification proofs, spectra, discrepancy convergence,
//! worst 2D projections, and the lecture's figures, for every sampler.
//!
//! [`run`] is pure (no printing, no files): spec in, [`PointsetsResult`] out, bit-identical for any
//! `RAYON_NUM_THREADS`. [`write_report`] turns a result into `result.json`, PNG plots and a Markdown
//! summary; plots read the result struct only. [`run_spec_file`] does both for `mcverify`'s `run`.
//!
//! Command line (see `mcverify <command> --help`):
//! - `mcverify pointsets [experiments/pointsets.toml] [--out reports/pointsets]`: this study; exit 1
//!   if a gate fails (a guaranteed stratification property broken, or the Halton high-pair artefact
//!   not measured);
//! - `mcverify points --sampler halton --randomize owen --n 1024 --dims 2 --seed 7 --format csv`:
//!   one point set (replicate `--replicate`), CSV (one point per line) or JSON;
//! - `mcverify discrepancy FILE --method l2-star|cd|wd|md`: the value is the last token;
//! - `mcverify analyze FILE [--out DIR]`: test your own sampler without Rust: discrepancies, the
//!   `(t, m, 2)`-net quality of dimensions 0-1, Latin / strata / Halton-box checks, the worst 2D
//!   projection, and scatter, spectrum and radial-spectrum plots of a CSV point file;
//! - `mcverify bench points [--check]`: generation throughput and discrepancy timings.

use crate::report::plot::{LinePlot, Series, SeriesStyle, viridis};
use crate::report::{self, Envelope, ReportError};
use crate::sampler::{HaltonRandomize, PointSet, SamplerError, SamplerKind, SamplerSpec, points};
use crate::stats::discrepancy::{Method, discrepancy};
use crate::stats::projection::{self, PairDiscrepancy};
use crate::stats::spectrum::{self, Spectrum};
use crate::stats::stratification::{self, BoxCheck};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Errors of the point-set study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The spec file could not be read.
    #[error("cannot read spec {path}: {source}")]
    Read {
        /// Path.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// The spec is not valid TOML for this study (names the field).
    #[error("invalid spec {path}: {msg}")]
    Spec {
        /// Path.
        path: PathBuf,
        /// Parser message (names the bad field and the accepted ones).
        msg: String,
    },
    /// A sampler in the spec cannot be built.
    #[error("spec sampler {index} ({name}): {source}")]
    Sampler {
        /// 0-based position in the list.
        index: usize,
        /// Its name.
        name: String,
        /// Cause.
        source: SamplerError,
    },
    /// A spec value is out of range.
    #[error("spec field {field} = {value}: {why}")]
    Value {
        /// Field.
        field: &'static str,
        /// Value.
        value: String,
        /// Why it is wrong.
        why: &'static str,
    },
    /// Writing the report failed.
    #[error(transparent)]
    Report(#[from] ReportError),
}

fn default_seed() -> u64 {
    7
}
fn default_n() -> u64 {
    1024
}
fn default_replicates() -> u32 {
    8
}
fn default_k() -> u32 {
    48
}
fn default_ladder() -> Vec<u64> {
    vec![64, 256, 1024, 4096]
}
fn default_methods() -> Vec<Method> {
    Method::ALL.to_vec()
}
fn default_scatter() -> usize {
    1024
}

/// Most replicates (discrepancy table and stratification proofs).
pub const MAX_REPLICATES: u32 = 1024;
/// Most points of any set of the study (the discrepancies are O(n^2)).
pub const MAX_POINTS: u64 = 1 << 16;
/// Most entries of each list in the spec.
pub const MAX_LIST: usize = 64;

/// The study spec (`experiments/pointsets.toml`). Every field has a default; unknown fields are
/// errors that name the field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointsetsSpec {
    /// Master seed.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Points per 2D set for the discrepancy table and spectra (a perfect square and a power of 2
    /// suits every sampler: 256, 1024, 4096).
    #[serde(default = "default_n")]
    pub n: u64,
    /// Independent randomisations per sampler (spectra and discrepancies are averaged over them).
    #[serde(default = "default_replicates")]
    pub replicates: u32,
    /// Spectrum frequencies `|k_x|, |k_y| <= spectrum_k`.
    #[serde(default = "default_k")]
    pub spectrum_k: u32,
    /// Discrepancies in the table.
    #[serde(default = "default_methods")]
    pub methods: Vec<Method>,
    /// Points shown in scatter plots (at most `n`).
    #[serde(default = "default_scatter")]
    pub scatter_points: usize,
    /// Samplers (default: every sampler and randomisation).
    #[serde(default)]
    pub samplers: Option<Vec<SamplerSpec>>,
    /// Discrepancy against `n`.
    #[serde(default)]
    pub convergence: ConvergenceSpec,
    /// Worst 2D projection of d-dimensional sets.
    #[serde(default)]
    pub projections: ProjectionSpec,
    /// Stratification proofs.
    #[serde(default)]
    pub stratification: StratificationSpec,
    /// The lecture's figures.
    #[serde(default)]
    pub lecture: LectureSpec,
}

/// Discrepancy convergence settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergenceSpec {
    /// Point counts (each must suit every sampler: squares that are powers of 4 do).
    #[serde(default = "default_ladder")]
    pub ns: Vec<u64>,
    /// Discrepancy used.
    #[serde(default = "l2star")]
    pub method: Method,
}
fn l2star() -> Method {
    Method::L2Star
}
fn cd() -> Method {
    Method::Centered
}
impl Default for ConvergenceSpec {
    fn default() -> Self {
        ConvergenceSpec {
            ns: default_ladder(),
            method: l2star(),
        }
    }
}

/// Projection settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectionSpec {
    /// Dimensions of the sets.
    #[serde(default = "default_proj_dims")]
    pub dims: u64,
    /// Points.
    #[serde(default = "default_proj_n")]
    pub n: u64,
    /// Discrepancy of each pair.
    #[serde(default = "cd")]
    pub method: Method,
    /// Samplers (default: independent, halton none/permute/owen, sobol owen).
    #[serde(default)]
    pub samplers: Option<Vec<SamplerSpec>>,
}
fn default_proj_dims() -> u64 {
    32
}
fn default_proj_n() -> u64 {
    512
}
impl Default for ProjectionSpec {
    fn default() -> Self {
        ProjectionSpec {
            dims: default_proj_dims(),
            n: default_proj_n(),
            method: cd(),
            samplers: None,
        }
    }
}

/// Stratification proof settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StratificationSpec {
    /// Sobol: elementary intervals for the first `2^m` points, `m = 0..=sobol_m`.
    #[serde(default = "default_sobol_m")]
    pub sobol_m: u32,
    /// Halton(2,3): boxes `2^-i x 3^-j` for `i <= halton_i`.
    #[serde(default = "default_hi")]
    pub halton_i: u32,
    /// ... and `j <= halton_j`.
    #[serde(default = "default_hj")]
    pub halton_j: u32,
    /// Replicates checked per sampler.
    #[serde(default = "default_strat_reps")]
    pub replicates: u32,
}
fn default_sobol_m() -> u32 {
    12
}
fn default_hi() -> u32 {
    6
}
fn default_hj() -> u32 {
    4
}
fn default_strat_reps() -> u32 {
    2
}
impl Default for StratificationSpec {
    fn default() -> Self {
        StratificationSpec {
            sobol_m: default_sobol_m(),
            halton_i: default_hi(),
            halton_j: default_hj(),
            replicates: default_strat_reps(),
        }
    }
}

/// The lecture's figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LectureSpec {
    /// Points in the figures.
    #[serde(default = "default_lecture_n")]
    pub n: u64,
    /// The high Halton pair shown (0-based dimensions; 9 and 10 have bases 29 and 31).
    #[serde(default = "default_pair")]
    pub halton_pair: [usize; 2],
    /// Gate: plain Halton's CD of that pair must exceed the permuted one's by this factor.
    #[serde(default = "default_factor")]
    pub artefact_factor: f64,
}
fn default_lecture_n() -> u64 {
    1024
}
fn default_pair() -> [usize; 2] {
    [9, 10]
}
fn default_factor() -> f64 {
    5.0
}
impl Default for LectureSpec {
    fn default() -> Self {
        LectureSpec {
            n: default_lecture_n(),
            halton_pair: default_pair(),
            artefact_factor: default_factor(),
        }
    }
}

impl PointsetsSpec {
    /// Parse TOML text; `path` only names the source in errors.
    /// A `kind = "pointsets"` field (as `mcverify run` files carry) is accepted.
    pub fn from_toml(text: &str, path: &Path) -> Result<PointsetsSpec, StudyError> {
        let err = |msg: String| StudyError::Spec {
            path: path.to_path_buf(),
            msg,
        };
        let mut table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| err(e.to_string()))?;
        match table.remove("kind") {
            None => {}
            Some(toml::Value::String(k)) if k == "pointsets" => {}
            Some(v) => return Err(err(format!("field `kind` = {v} is not \"pointsets\""))),
        }
        // The quick scale, as `mcverify run` and `report` read the same file by default.
        crate::study::apply_scale(
            &path.display().to_string(),
            &mut table,
            crate::study::Scale::Quick,
        )
        .map_err(|e| err(e.to_string()))?;
        PointsetsSpec::deserialize(toml::Value::Table(table)).map_err(|e| err(e.to_string()))
    }

    /// Read and parse a spec file.
    pub fn load(path: &Path) -> Result<PointsetsSpec, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|source| StudyError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// Check the values serde cannot, before anything is allocated (each message gives the
    /// limit): replicate counts in 1..=1024, point counts at most 2^16 (the discrepancies are
    /// O(n^2)), `spectrum_k` in 1..=256, projections of 2..=64 dimensions and at most 2^14 points,
    /// `sobol_m` at most 16, `2^halton_i x 3^halton_j` at most 2^16, the lecture's Halton pair
    /// `a < b < 1024`, a finite positive `artefact_factor`, and lists of at most 64 entries.
    pub fn validate(&self) -> Result<(), StudyError> {
        let bad = |field: &'static str, value: String, why: &'static str| {
            Err(StudyError::Value { field, value, why })
        };
        if self.replicates == 0 || self.replicates > MAX_REPLICATES {
            return bad(
                "replicates",
                self.replicates.to_string(),
                "must be in 1..=1024",
            );
        }
        if self.spectrum_k == 0 || self.spectrum_k > 256 {
            return bad(
                "spectrum_k",
                self.spectrum_k.to_string(),
                "must be in 1..=256",
            );
        }
        if self.n > MAX_POINTS {
            return bad(
                "n",
                self.n.to_string(),
                "at most 65536 (O(n^2) discrepancies)",
            );
        }
        if self.methods.is_empty() {
            return bad("methods", "[]".into(), "need at least one method");
        }
        for (field, len) in [
            ("methods", self.methods.len()),
            ("samplers", self.samplers.as_ref().map_or(0, Vec::len)),
            ("convergence.ns", self.convergence.ns.len()),
            (
                "projections.samplers",
                self.projections.samplers.as_ref().map_or(0, Vec::len),
            ),
        ] {
            if len > MAX_LIST {
                return bad(field, format!("a list of {len}"), "at most 64 entries");
            }
        }
        if let Some(&n) = self.convergence.ns.iter().find(|&&n| n > MAX_POINTS) {
            return bad(
                "convergence.ns",
                n.to_string(),
                "every value at most 65536 (O(n^2) discrepancies)",
            );
        }
        let pr = &self.projections;
        if !(2..=64).contains(&pr.dims) {
            return bad("projections.dims", pr.dims.to_string(), "must be in 2..=64");
        }
        if pr.n == 0 || pr.n > 1 << 14 {
            return bad(
                "projections.n",
                pr.n.to_string(),
                "must be in 1..=16384 (O(dims^2 n^2) pair discrepancies)",
            );
        }
        let st = &self.stratification;
        if st.sobol_m > 16 {
            return bad(
                "stratification.sobol_m",
                st.sobol_m.to_string(),
                "at most 16 (2^16 points)",
            );
        }
        let halton_n = 2u64
            .checked_pow(st.halton_i)
            .zip(3u64.checked_pow(st.halton_j))
            .and_then(|(a, b)| a.checked_mul(b));
        if halton_n.is_none_or(|n| n > MAX_POINTS) {
            return bad(
                "stratification.halton_i",
                format!("{} (halton_j = {})", st.halton_i, st.halton_j),
                "2^halton_i x 3^halton_j must be at most 65536",
            );
        }
        if st.replicates > MAX_REPLICATES {
            return bad(
                "stratification.replicates",
                st.replicates.to_string(),
                "at most 1024",
            );
        }
        let lec = &self.lecture;
        if lec.n == 0 || lec.n > MAX_POINTS {
            return bad("lecture.n", lec.n.to_string(), "must be in 1..=65536");
        }
        let [a, b] = lec.halton_pair;
        if a >= b || b >= 1024 {
            return bad(
                "lecture.halton_pair",
                format!("[{a}, {b}]"),
                "need a < b < 1024",
            );
        }
        if !(lec.artefact_factor.is_finite() && lec.artefact_factor > 0.0) {
            return bad(
                "lecture.artefact_factor",
                lec.artefact_factor.to_string(),
                "must be finite and positive",
            );
        }
        Ok(())
    }

    fn kinds(
        list: &Option<Vec<SamplerSpec>>,
        default: Vec<SamplerKind>,
    ) -> Result<Vec<SamplerKind>, StudyError> {
        match list {
            None => Ok(default),
            Some(v) => v
                .iter()
                .enumerate()
                .map(|(index, s)| {
                    SamplerKind::from_spec(s).map_err(|source| StudyError::Sampler {
                        index,
                        name: s.sampler.clone(),
                        source,
                    })
                })
                .collect(),
        }
    }
}

/// Mean and sample standard deviation of one discrepancy over replicates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanSd {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one replicate).
    pub sd: f64,
}

fn mean_sd(v: &[f64]) -> MeanSd {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    } else {
        0.0
    };
    MeanSd { mean: m, sd }
}

/// Everything measured for one sampler's 2D sets.
#[derive(Debug, Clone, Serialize)]
pub struct SamplerResult {
    /// Identifier (file names).
    pub id: String,
    /// The spec that builds it.
    pub spec: SamplerSpec,
    /// Discrepancy per method name, over replicates.
    pub discrepancy: std::collections::BTreeMap<String, MeanSd>,
    /// Mean periodogram over `0 < |k| <= 8` (1 for independent points).
    pub low_frequency_power: f64,
    /// Largest periodogram value at `k != 0` and its frequency.
    pub peak_power: (f64, i32, i32),
    /// Radial average of the mean periodogram: (|k|, power).
    pub radial: Vec<(f64, f64)>,
    /// Mean periodogram (for the spectrum image; not written to JSON).
    #[serde(skip)]
    pub spectrum: Spectrum,
    /// The first points of replicate 0 (for the scatter plot; not written to JSON).
    #[serde(skip)]
    pub scatter: Vec<(f64, f64)>,
}

/// One row of the stratification table.
#[derive(Debug, Clone, Serialize)]
pub struct StratRow {
    /// Sampler id.
    pub sampler: String,
    /// Replicate.
    pub replicate: u32,
    /// Property name.
    pub property: String,
    /// Whether the construction guarantees it (a failure is then a bug); `false` rows are contrasts.
    pub guaranteed: bool,
    /// The box count.
    pub result: BoxCheck,
}

/// Discrepancy against `n` for one sampler.
#[derive(Debug, Clone, Serialize)]
pub struct ConvergenceRow {
    /// Sampler id.
    pub sampler: String,
    /// (n, mean discrepancy over replicates).
    pub points: Vec<(u64, f64)>,
    /// Least-squares slope of log discrepancy against log n.
    pub slope: f64,
}

/// Worst 2D projection of a d-dimensional set.
#[derive(Debug, Clone, Serialize)]
pub struct ProjectionResult {
    /// Sampler id.
    pub sampler: String,
    /// Dimensions.
    pub dims: usize,
    /// Points.
    pub n: usize,
    /// The worst pair.
    pub worst: PairDiscrepancy,
    /// Median over pairs.
    pub median: f64,
    /// Every pair in lexicographic order.
    pub pairs: Vec<PairDiscrepancy>,
    /// Points of the worst projection (for its scatter; not written to JSON).
    #[serde(skip)]
    pub worst_points: Vec<(f64, f64)>,
}

/// One panel of a lecture figure.
#[derive(Debug, Clone, Serialize)]
pub struct LecturePanel {
    /// Title.
    pub label: String,
    /// Centered discrepancy (squared, SciPy `CD`) of the 2D set.
    pub cd: f64,
    /// L2-star discrepancy.
    pub l2_star: f64,
    /// Largest periodogram value at `0 < |k| <= 16` (lattice spikes; about 1-10 for random sets).
    pub peak_power: f64,
    /// The points (not written to JSON).
    #[serde(skip)]
    pub points: Vec<(f64, f64)>,
}

/// The lecture's figures with the numbers that make their point.
#[derive(Debug, Clone, Serialize)]
pub struct Lecture {
    /// Default RNG (independent) vs plain Halton(2, 3).
    pub rng_vs_halton23: Vec<LecturePanel>,
    /// Halton dimensions with bases 29 and 31: plain, offset, permuted, Owen.
    pub halton_high_pair: Vec<LecturePanel>,
    /// Bases of the pair.
    pub bases: [u32; 2],
    /// CD(plain) / CD(permuted) for the high pair: the size of the artefact.
    pub artefact_ratio: f64,
}

/// A pass/fail check of the study.
#[derive(Debug, Clone, Serialize)]
pub struct Gate {
    /// Name.
    pub name: String,
    /// Outcome.
    pub pass: bool,
    /// What was compared.
    pub detail: String,
}

/// The study's result.
#[derive(Debug, Clone, Serialize)]
pub struct PointsetsResult {
    /// Per sampler, in spec order.
    pub samplers: Vec<SamplerResult>,
    /// Stratification table.
    pub stratification: Vec<StratRow>,
    /// Discrepancy against n.
    pub convergence: Vec<ConvergenceRow>,
    /// Worst projections.
    pub projections: Vec<ProjectionResult>,
    /// Lecture figures.
    pub lecture: Lecture,
    /// Gates.
    pub gates: Vec<Gate>,
}

impl PointsetsResult {
    /// All gates passed.
    pub fn passed(&self) -> bool {
        self.gates.iter().all(|g| g.pass)
    }
}

fn sampler_err(kind: &SamplerKind) -> impl Fn(SamplerError) -> StudyError + '_ {
    move |source| StudyError::Sampler {
        index: 0,
        name: kind.id(),
        source,
    }
}

fn to_pairs(ps: &PointSet, m: usize) -> Vec<(f64, f64)> {
    ps.iter().take(m).map(|p| (p[0], p[1])).collect()
}

fn slope(points: &[(u64, f64)]) -> f64 {
    let xs: Vec<f64> = points.iter().map(|p| (p.0 as f64).ln()).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.1.ln()).collect();
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

fn peak_within(s: &Spectrum, r: f64) -> f64 {
    let k = s.k_max as i32;
    let mut best = 0.0f64;
    for ky in -k..=k {
        for kx in -k..=k {
            let d = ((kx * kx + ky * ky) as f64).sqrt();
            if d > 0.0 && d <= r {
                best = best.max(s.at(kx, ky));
            }
        }
    }
    best
}

fn panel(label: String, ps: &PointSet) -> LecturePanel {
    let s = spectrum::periodogram(ps, 16);
    LecturePanel {
        label,
        cd: discrepancy(ps, Method::Centered),
        l2_star: discrepancy(ps, Method::L2Star),
        peak_power: peak_within(&s, 16.0),
        points: to_pairs(ps, ps.n),
    }
}

/// Stratification properties guaranteed by a sampler's construction, plus contrasts.
fn strat_rows(
    kind: &SamplerKind,
    spec: &PointsetsSpec,
    rep: u32,
) -> Result<Vec<StratRow>, StudyError> {
    let st = &spec.stratification;
    let id = kind.id();
    let row = |property: String, guaranteed: bool, result: BoxCheck| StratRow {
        sampler: id.clone(),
        replicate: rep,
        property,
        guaranteed,
        result,
    };
    let mut rows = Vec::new();
    match kind {
        SamplerKind::Sobol { .. } => {
            let ps = points(kind, 1 << st.sobol_m, 2, spec.seed, rep).map_err(sampler_err(kind))?;
            for m in 0..=st.sobol_m {
                let checks = stratification::elementary_intervals(&ps.prefix(1 << m), 0, 1, m);
                let worst = checks
                    .iter()
                    .find(|c| !c.pass)
                    .unwrap_or(&checks[0])
                    .clone();
                let mut all = worst;
                all.check = format!("all {} splits of 2^{m}, first 2^{m} points", m + 1);
                all.pass = checks.iter().all(|c| c.pass);
                rows.push(row(format!("(0,{m},2)-net, dims 0-1"), true, all));
            }
        }
        SamplerKind::Halton { .. } => {
            let n = (1u64 << st.halton_i) * 3u64.pow(st.halton_j);
            let ps = points(kind, n, 2, spec.seed, rep).map_err(sampler_err(kind))?;
            for i in 0..=st.halton_i {
                for j in 0..=st.halton_j {
                    if i + j > 0 {
                        rows.push(row(
                            format!("Halton(2,3) 2^{i} x 3^{j} boxes"),
                            true,
                            stratification::halton_boxes(&ps, 0, 1, i, j),
                        ));
                    }
                }
            }
        }
        _ => {
            let n = spec.n;
            let side = n.isqrt();
            let ps = points(kind, n, 4, spec.seed, rep).map_err(sampler_err(kind))?;
            let (jittered, latin) = match kind {
                SamplerKind::Stratified { .. } | SamplerKind::Grid { .. } => (true, false),
                SamplerKind::Cmj { .. } => (true, true),
                SamplerKind::Lhs => (false, true),
                _ => (false, false),
            };
            if side * side == n {
                for (a, b) in [(0, 1), (2, 3)] {
                    rows.push(row(
                        format!("one per stratum {side}x{side}, dims {a}-{b}"),
                        jittered,
                        stratification::strata(&ps, a, b, side, side),
                    ));
                }
            }
            for k in 0..2 {
                rows.push(row(
                    format!("Latin (one per 1/{n}), dim {k}"),
                    latin,
                    stratification::latin(&ps, k),
                ));
            }
        }
    }
    Ok(rows)
}

/// Run the study (pure: no printing, no files).
pub fn run(spec: &PointsetsSpec) -> Result<PointsetsResult, StudyError> {
    spec.validate()?;
    let kinds = PointsetsSpec::kinds(&spec.samplers, SamplerKind::catalog())?;
    for (index, k) in kinds.iter().enumerate() {
        k.validate_n(spec.n).map_err(|source| StudyError::Sampler {
            index,
            name: k.id(),
            source,
        })?;
        for &n in &spec.convergence.ns {
            k.validate_n(n).map_err(|source| StudyError::Sampler {
                index,
                name: k.id(),
                source,
            })?;
        }
    }

    // Discrepancy table and spectra.
    let mut samplers = Vec::new();
    for kind in &kinds {
        let mut disc: Vec<Vec<f64>> = vec![Vec::new(); spec.methods.len()];
        let mut spectra = Vec::new();
        let mut scatter = Vec::new();
        for r in 0..spec.replicates {
            let ps = points(kind, spec.n, 2, spec.seed, r).map_err(sampler_err(kind))?;
            for (v, &m) in disc.iter_mut().zip(&spec.methods) {
                v.push(discrepancy(&ps, m));
            }
            spectra.push(spectrum::periodogram(&ps, spec.spectrum_k));
            if r == 0 {
                scatter = to_pairs(&ps, spec.scatter_points);
            }
        }
        let mean = spectrum::mean(&spectra);
        samplers.push(SamplerResult {
            id: kind.id(),
            spec: kind.to_spec(),
            discrepancy: spec
                .methods
                .iter()
                .zip(&disc)
                .map(|(m, v)| (m.name().to_string(), mean_sd(v)))
                .collect(),
            low_frequency_power: spectrum::low_frequency_mean(&mean, 8.0),
            peak_power: spectrum::peak(&mean),
            radial: spectrum::radial(&mean),
            spectrum: mean,
            scatter,
        });
    }

    // Stratification proofs.
    let mut strat = Vec::new();
    for kind in &kinds {
        for rep in 0..spec.stratification.replicates {
            strat.extend(strat_rows(kind, spec, rep)?);
        }
    }

    // Convergence of the discrepancy.
    let mut convergence = Vec::new();
    for kind in &kinds {
        let mut pts = Vec::new();
        for &n in &spec.convergence.ns {
            let mut v = Vec::new();
            for r in 0..spec.replicates {
                let ps = points(kind, n, 2, spec.seed, r).map_err(sampler_err(kind))?;
                v.push(discrepancy(&ps, spec.convergence.method));
            }
            pts.push((n, mean_sd(&v).mean));
        }
        convergence.push(ConvergenceRow {
            sampler: kind.id(),
            slope: slope(&pts),
            points: pts,
        });
    }

    // Worst projections.
    let proj_default = vec![
        SamplerKind::Independent,
        SamplerKind::Halton {
            randomize: HaltonRandomize::None,
        },
        SamplerKind::Halton {
            randomize: HaltonRandomize::Offset,
        },
        SamplerKind::Halton {
            randomize: HaltonRandomize::Permute,
        },
        SamplerKind::Halton {
            randomize: HaltonRandomize::Owen,
        },
        SamplerKind::Sobol {
            randomize: crate::sampler::SobolRandomize::Owen,
        },
    ];
    let pspec = &spec.projections;
    let mut projections = Vec::new();
    for kind in PointsetsSpec::kinds(&pspec.samplers, proj_default)? {
        let ps = points(&kind, pspec.n, pspec.dims, spec.seed, 0).map_err(sampler_err(&kind))?;
        let pairs = projection::pairwise(&ps, pspec.method);
        let Some(worst) = projection::worst(&pairs) else {
            return Err(StudyError::Value {
                field: "projections.dims",
                value: pspec.dims.to_string(),
                why: "need at least 2 dimensions",
            });
        };
        let mut values: Vec<f64> = pairs.iter().map(|p| p.value).collect();
        values.sort_by(f64::total_cmp);
        projections.push(ProjectionResult {
            sampler: kind.id(),
            dims: ps.dims,
            n: ps.n,
            worst,
            median: values[values.len() / 2],
            worst_points: to_pairs(&ps.project2(worst.a, worst.b), ps.n),
            pairs,
        });
    }

    // Lecture figures.
    let lec = &spec.lecture;
    let [a, b] = lec.halton_pair;
    let indep = points(&SamplerKind::Independent, lec.n, 2, spec.seed, 0)
        .map_err(sampler_err(&SamplerKind::Independent))?;
    let h23k = SamplerKind::Halton {
        randomize: HaltonRandomize::None,
    };
    let h23 = points(&h23k, lec.n, 2, spec.seed, 0).map_err(sampler_err(&h23k))?;
    let rng_vs_halton23 = vec![
        panel(format!("independent (default RNG), n={}", lec.n), &indep),
        panel(format!("Halton(2,3) plain, n={}", lec.n), &h23),
    ];
    let bases = [
        crate::sampler::radical_inverse::PRIMES[a],
        crate::sampler::radical_inverse::PRIMES[b],
    ];
    let mut halton_high_pair = Vec::new();
    for r in HaltonRandomize::ALL {
        let k = SamplerKind::Halton { randomize: r };
        let ps = points(&k, lec.n, b as u64 + 1, spec.seed, 0).map_err(sampler_err(&k))?;
        halton_high_pair.push(panel(
            format!("Halton({},{}) {}", bases[0], bases[1], r.name()),
            &ps.project2(a, b),
        ));
    }
    let artefact_ratio = halton_high_pair[0].cd / halton_high_pair[2].cd;
    let lecture = Lecture {
        rng_vs_halton23,
        halton_high_pair,
        bases,
        artefact_ratio,
    };

    // Gates.
    let mut gates = Vec::new();
    let broken: Vec<String> = strat
        .iter()
        .filter(|r| r.guaranteed && !r.result.pass)
        .map(|r| {
            format!(
                "{} rep {}: {} ({})",
                r.sampler, r.replicate, r.property, r.result.check
            )
        })
        .collect();
    gates.push(Gate {
        name: "guaranteed stratification holds".into(),
        pass: broken.is_empty(),
        detail: if broken.is_empty() {
            format!(
                "{} guaranteed checks pass",
                strat.iter().filter(|r| r.guaranteed).count()
            )
        } else {
            broken.join("; ")
        },
    });
    gates.push(Gate {
        name: format!(
            "Halton({},{}) artefact is measured and removed by digit permutation",
            bases[0], bases[1]
        ),
        pass: artefact_ratio > lec.artefact_factor,
        detail: format!(
            "CD plain / CD permuted = {:.3} (gate > {}); plain {:.3e}, permuted {:.3e}",
            artefact_ratio,
            lec.artefact_factor,
            lecture.halton_high_pair[0].cd,
            lecture.halton_high_pair[2].cd
        ),
    });
    Ok(PointsetsResult {
        samplers,
        stratification: strat,
        convergence,
        projections,
        lecture,
        gates,
    })
}

// ---------------------------------------------------------------------------------------------
// Report.

/// Titled scatter panels of unit-square points into one PNG (see [`plot::scatter_panels`]).
pub fn scatter_panels(
    path: &Path,
    panels: &[(String, &[(f64, f64)])],
    cols: usize,
    cell: u32,
) -> Result<(), ReportError> {
    crate::report::plot::scatter_panels(path, panels, [0.0, 1.0, 0.0, 1.0], cols, cell)
}

/// The periodogram as an image: `log10 P` mapped through viridis over `[-2, 1]` (0.01 to 10 times
/// the white-noise level), DC at the centre, `k_y` up.
pub fn spectrum_image(path: &Path, s: &Spectrum, scale: u32) -> Result<(), ReportError> {
    let side = s.side();
    let scale = scale.max(1) as usize;
    let mut canvas =
        crate::report::plot::Canvas::new((side * scale) as u32, (side * scale) as u32, [0, 0, 0]);
    let grid: Vec<f64> = s
        .power
        .iter()
        .map(|&p| ((p.max(1e-3).log10() + 2.0) / 3.0).clamp(0.0, 1.0))
        .collect();
    let w = (side * scale) as i64;
    canvas.draw_grid(&grid, side, [0, 0, w, w], viridis);
    canvas.write_png(path)
}

/// A d x d heat map of pairwise projection discrepancies (diagonal black), `scale` pixels per cell,
/// colour = value / max.
fn projection_image(path: &Path, p: &ProjectionResult, scale: u32) -> Result<(), ReportError> {
    let d = p.dims;
    let max = p.worst.value.max(f64::MIN_POSITIVE);
    let mut grid = vec![f64::NAN; d * d];
    for q in &p.pairs {
        let v = q.value / max;
        grid[(d - 1 - q.a) * d + q.b] = v;
        grid[(d - 1 - q.b) * d + q.a] = v;
    }
    let w = (d as u32 * scale) as i64;
    let mut canvas = crate::report::plot::Canvas::new(w as u32, w as u32, [0, 0, 0]);
    canvas.draw_grid(&grid, d, [0, 0, w, w], |v| {
        if v.is_nan() { [0, 0, 0] } else { viridis(v) }
    });
    canvas.write_png(path)
}

fn fmt(v: f64) -> String {
    format!("{v:.4e}")
}

/// Write `result.json`, the plots and `README.md` into `dir`; returns the files written.
pub fn write_report(
    dir: &Path,
    spec: &PointsetsSpec,
    result: &PointsetsResult,
) -> Result<Vec<PathBuf>, StudyError> {
    report::ensure_dir(dir)?;
    let mut files = Vec::new();
    let mut out = |name: &str| {
        let p = dir.join(name);
        files.push(p.clone());
        p
    };
    report::write_json(
        &out("result.json"),
        &Envelope::new("pointsets", spec.seed, spec, result),
    )?;

    // Scatter gallery and spectra.
    let panels: Vec<(String, &[(f64, f64)])> = result
        .samplers
        .iter()
        .map(|s| {
            let cd = s
                .discrepancy
                .get("cd")
                .map(|m| format!(", CD={:.2e}", m.mean))
                .unwrap_or_default();
            (format!("{}{cd}", s.id), s.scatter.as_slice())
        })
        .collect();
    scatter_panels(&out("scatter_all.png"), &panels, 5, 240)?;
    for s in &result.samplers {
        spectrum_image(&out(&format!("spectrum_{}.png", s.id)), &s.spectrum, 3)?;
    }
    // Two plots (pattern samplers, low-discrepancy sequences) so each has distinct colours; values
    // are floored at 1e-3 for display (a grid's zeros would otherwise squash the axis).
    let qmc = |id: &str| id.starts_with("halton") || id.starts_with("sobol");
    for (file, title, want_qmc) in [
        (
            "radial_spectra.png",
            "Radial power spectrum: random and stratified patterns",
            false,
        ),
        (
            "radial_spectra_qmc.png",
            "Radial power spectrum: Halton and Sobol",
            true,
        ),
    ] {
        let mut radial = LinePlot::new(title, "|k|", "mean periodogram (1 = white noise)");
        radial.log_y = true;
        radial.size = (1000, 600);
        for s in result.samplers.iter().filter(|s| qmc(&s.id) == want_qmc) {
            radial.series.push(Series {
                label: s.id.clone(),
                points: s.radial.iter().map(|&(k, p)| (k, p.max(1e-3))).collect(),
                y_err: None,
                style: SeriesStyle::Line,
            });
        }
        if !radial.series.is_empty() {
            radial.write_png(&out(file))?;
        }
    }

    // Convergence, split the same way, with N^-1/2 and N^-1 guides through the first point.
    for (file, want_qmc) in [
        ("discrepancy_convergence.png", false),
        ("discrepancy_convergence_qmc.png", true),
    ] {
        let mut conv = LinePlot::new(
            format!(
                "{} vs n (mean over {} replicates)",
                spec.convergence.method.label(),
                spec.replicates
            ),
            "n",
            spec.convergence.method.label(),
        );
        conv.log_x = true;
        conv.log_y = true;
        conv.size = (1000, 600);
        for c in result
            .convergence
            .iter()
            .filter(|c| qmc(&c.sampler) == want_qmc)
        {
            conv.series.push(Series {
                label: format!("{} (slope {:.2})", c.sampler, c.slope),
                points: c.points.iter().map(|&(n, v)| (n as f64, v)).collect(),
                y_err: None,
                style: SeriesStyle::Line,
            });
        }
        if let Some(&(n0, v0)) = result.convergence.first().and_then(|c| c.points.first()) {
            let n1 = result.convergence[0].points.last().map_or(n0, |p| p.0) as f64;
            for (label, e) in [("n^-1/2", -0.5), ("n^-1", -1.0)] {
                conv.series.push(Series {
                    label: label.into(),
                    points: vec![(n0 as f64, v0), (n1, v0 * (n1 / n0 as f64).powf(e))],
                    y_err: None,
                    style: SeriesStyle::Guide,
                });
            }
        }
        if !conv.series.is_empty() {
            conv.write_png(&out(file))?;
        }
    }

    // Projections.
    for p in &result.projections {
        projection_image(&out(&format!("projections_{}.png", p.sampler)), p, 12)?;
    }
    let worst: Vec<(String, &[(f64, f64)])> = result
        .projections
        .iter()
        .map(|p| {
            (
                format!(
                    "{}: dims ({},{}) {:.2e}",
                    p.sampler, p.worst.a, p.worst.b, p.worst.value
                ),
                p.worst_points.as_slice(),
            )
        })
        .collect();
    scatter_panels(&out("worst_projections.png"), &worst, 3, 300)?;

    // Lecture figures.
    let lec = &result.lecture;
    let p1: Vec<(String, &[(f64, f64)])> = lec
        .rng_vs_halton23
        .iter()
        .map(|p| (format!("{}: CD={:.2e}", p.label, p.cd), p.points.as_slice()))
        .collect();
    scatter_panels(&out("lecture_rng_vs_halton23.png"), &p1, 2, 380)?;
    let p2: Vec<(String, &[(f64, f64)])> = lec
        .halton_high_pair
        .iter()
        .map(|p| (format!("{}: CD={:.2e}", p.label, p.cd), p.points.as_slice()))
        .collect();
    scatter_panels(
        &out(&format!(
            "lecture_halton_{}_{}.png",
            lec.bases[0], lec.bases[1]
        )),
        &p2,
        2,
        380,
    )?;

    report::write_text(&out("README.md"), &summary_markdown(spec, result))?;
    Ok(files)
}

/// The Markdown summary of a result (tables and links to the plots).
pub fn summary_markdown(spec: &PointsetsSpec, r: &PointsetsResult) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "# Point sets\n");
    let _ = writeln!(
        s,
        "seed {}, n = {} points in 2D, {} replicates. Written by `mcverify pointsets`; every number is in \
         `result.json`.\n",
        spec.seed, spec.n, spec.replicates
    );
    let _ = writeln!(s, "## Gates\n");
    for g in &r.gates {
        let _ = writeln!(
            s,
            "- **{}** {}: {}",
            if g.pass { "PASS" } else { "FAIL" },
            g.name,
            g.detail
        );
    }
    let _ = writeln!(
        s,
        "\n## Discrepancy (mean ± sd over replicates)\n\nL2-star is the discrepancy; CD, WD, MD are squared \
         (SciPy's conventions). Lower is better.\n"
    );
    let _ = write!(s, "| sampler |");
    for m in &spec.methods {
        let _ = write!(s, " {} |", m.label());
    }
    let _ = writeln!(s, " low-freq power | peak power (k) |");
    let _ = writeln!(s, "|---|{}---|---|", "---|".repeat(spec.methods.len()));
    for x in &r.samplers {
        let _ = write!(s, "| {} |", x.id);
        for m in &spec.methods {
            let v = x.discrepancy[m.name()];
            let _ = write!(s, " {} ± {:.1e} |", fmt(v.mean), v.sd);
        }
        let _ = writeln!(
            s,
            " {:.3} | {:.1} ({},{}) |",
            x.low_frequency_power, x.peak_power.0, x.peak_power.1, x.peak_power.2
        );
    }
    let _ = writeln!(
        s,
        "\nLow-frequency power: mean periodogram over 0 < |k| <= 8 (1 for independent points). \
         ![scatter](scatter_all.png)\n\n![radial](radial_spectra.png)\n\n![radial qmc](radial_spectra_qmc.png)\n"
    );
    for x in &r.samplers {
        let _ = write!(s, "[{}](spectrum_{}.png) ", x.id, x.id);
    }
    let _ = writeln!(
        s,
        "\n\n## Discrepancy vs n\n\n![convergence](discrepancy_convergence.png)\n\n![convergence qmc](discrepancy_convergence_qmc.png)\n"
    );
    let _ = writeln!(
        s,
        "| sampler | slope of log {} vs log n |\n|---|---|",
        spec.convergence.method.label()
    );
    for c in &r.convergence {
        let _ = writeln!(s, "| {} | {:.3} |", c.sampler, c.slope);
    }
    let _ = writeln!(
        s,
        "\n## Stratification\n\nExact box counts (every row of `result.json` names the boxes and the \
         min/max count). Guaranteed properties must all hold; contrasts show what a sampler does not \
         guarantee.\n\n| sampler | guaranteed checks | passed | contrasts (not guaranteed), replicate 0 |\n|---|---|---|---|"
    );
    let mut ids: Vec<&str> = r
        .stratification
        .iter()
        .map(|x| x.sampler.as_str())
        .collect();
    ids.dedup();
    for id in ids {
        let rows: Vec<&StratRow> = r
            .stratification
            .iter()
            .filter(|x| x.sampler == id)
            .collect();
        let guaranteed: Vec<&&StratRow> = rows.iter().filter(|x| x.guaranteed).collect();
        let contrasts: Vec<String> = rows
            .iter()
            .filter(|x| !x.guaranteed && x.replicate == 0)
            .map(|x| {
                format!(
                    "{}: {}",
                    x.property,
                    if x.result.pass { "holds" } else { "fails" }
                )
            })
            .collect();
        let what = guaranteed
            .first()
            .map(|x| x.property.clone())
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "| {id} | {} (e.g. {what}) | {} | {} |",
            guaranteed.len(),
            guaranteed.iter().filter(|x| x.result.pass).count(),
            if contrasts.is_empty() {
                "-".to_string()
            } else {
                contrasts.join("; ")
            }
        );
    }
    let _ = writeln!(
        s,
        "\n## Worst 2D projection ({} dims, n = {}, {})\n\n| sampler | worst pair | value | median pair |\n|---|---|---|---|",
        spec.projections.dims,
        spec.projections.n,
        spec.projections.method.label()
    );
    for p in &r.projections {
        let _ = writeln!(
            s,
            "| {} | ({}, {}) | {} | {} | ",
            p.sampler,
            p.worst.a,
            p.worst.b,
            fmt(p.worst.value),
            fmt(p.median)
        );
    }
    let _ = writeln!(s, "\n![worst](worst_projections.png)\n");
    let lec = &r.lecture;
    let _ = writeln!(
        s,
        "## Lecture figures\n\n![rng vs halton](lecture_rng_vs_halton23.png)\n"
    );
    let _ = writeln!(
        s,
        "| set | CD^2 | L2-star | peak power 0<\\|k\\|<=16 |\n|---|---|---|---|"
    );
    for p in lec.rng_vs_halton23.iter().chain(&lec.halton_high_pair) {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.1} |",
            p.label,
            fmt(p.cd),
            fmt(p.l2_star),
            p.peak_power
        );
    }
    let _ = writeln!(
        s,
        "\n![halton high pair](lecture_halton_{}_{}.png)\n\nThe plain pair of bases {} and {} is {:.1}x worse \
         (CD) than the digit-permuted one: its points lie on a few lines.",
        lec.bases[0], lec.bases[1], lec.bases[0], lec.bases[1], lec.artefact_ratio
    );
    s
}

/// The point-set study (`kind = "pointsets"`).
pub struct Pointsets;

impl super::Kind for Pointsets {
    const NAME: &'static str = "pointsets";
    type Spec = Box<PointsetsSpec>;
    type Result = PointsetsResult;
    fn seed(spec: &Box<PointsetsSpec>) -> u64 {
        spec.seed
    }
    fn validate(spec: &Box<PointsetsSpec>) -> Result<(), super::SpecError> {
        spec.validate()
            .map_err(|e| super::SpecError::Invalid(e.to_string()))
    }
    fn run(spec: &Box<PointsetsSpec>, _: &mut super::Env) -> Result<PointsetsResult, super::Error> {
        run(spec).map_err(super::Error::other)
    }
    fn write(
        dir: &Path,
        spec: &Box<PointsetsSpec>,
        r: &PointsetsResult,
        _: super::WriteOptions,
    ) -> Result<(), super::Error> {
        write_report(dir, spec, r).map_err(super::Error::other)?;
        Ok(())
    }
    fn verdict(_: &Box<PointsetsSpec>, r: &PointsetsResult) -> super::Verdict {
        let failed: Vec<&str> = r
            .gates
            .iter()
            .filter(|g| !g.pass)
            .map(|g| g.name.as_str())
            .collect();
        super::Verdict {
            passed: r.passed(),
            summary: format!(
                "point sets: {} gates, {}",
                r.gates.len(),
                super::experiment::verdict_text(failed.is_empty(), &failed, ", ")
            ),
        }
    }
}
