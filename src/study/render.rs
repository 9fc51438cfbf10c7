//! The render experiment: how fast each (strategy, sampler) pair converges on a scene.
//!
//! For every strategy x sampler, images at `spp = 1, 2, 4, ..., max_spp` are compared with a
//! high-spp reference: RMSE and relative MSE per spp, a least-squares slope of log RMSE against
//! log spp (-1/2 for independent sampling, PBRT 4th ed. §2.1.4; steeper for good stratification
//! where the integrand allows), and an image grid at `grid_spp` like the lecture's "100 samples
//! per pixel, hemisphere vs light source sampling" (slide 54).
//!
//! The reference's own noise: the squared error of an estimate `a` against a noisy reference `b`
//! has expectation `MSE(a) + Var(b)`. The reference records its per-pixel variance (sample
//! variance / spp) and [`crate::render::film::error_stats`] subtracts it, so the curves are
//! unbiased; its spp also defaults to 8x the largest studied spp, so the subtraction is a small
//! correction (1/8 of the MSE at `max_spp`).
//!
//! The reference is cached in the report directory under a hash of everything it depends on (the
//! parsed scene, estimator, spp, seed, crate version) and reused while that hash is unchanged.
//!
//! Random streams: image (strategy s, sampler k, spp n) uses seed `rng::key(seed, "render",
//! (s, k, n))`; the reference uses `rng::key(seed, "render-reference", 0)`.

use crate::render::RenderError;
use crate::render::film::{self, Image};
use crate::render::integrator::{self, Integrator, RenderOptions};
use crate::render::samplers;
use crate::render::scene::SceneDesc;
use crate::render::world::World;
use crate::rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Errors of the render study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A spec field has an invalid value (the message names the field).
    #[error("render spec: {0}")]
    Spec(String),
    /// The scene or an image failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A report could not be written.
    #[error(transparent)]
    Report(#[from] crate::report::ReportError),
}

/// Largest `max_spp` of the ladder (its reference defaults to 8 x this).
pub const MAX_LADDER_SPP: u32 = 1 << 16;
/// Most strategies and samplers.
pub const MAX_LIST: usize = 16;

fn default_samplers() -> Vec<String> {
    vec!["independent".into()]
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
    pub integrator: String,
    /// Strategies to compare (`uniform`, `cosine`, `light`, `mis`, `mis-balance`, ...).
    pub strategies: Vec<String>,
    /// Samplers to compare.
    #[serde(default = "default_samplers")]
    pub samplers: Vec<String>,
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
    pub reference_strategy: Option<String>,
    /// AO distance (default unbounded).
    #[serde(default)]
    pub alpha: Option<f64>,
    /// Master seed.
    pub seed: u64,
    /// Optional agreement check against Mitsuba 3's converged render of the same scene.
    #[serde(default)]
    pub mitsuba: Option<MitsubaSpec>,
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
    pub strategy: String,
}

/// The Mitsuba agreement check of a render study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MitsubaCheck {
    /// Our estimator label.
    pub strategy: String,
    /// Our spp.
    pub spp: u32,
    /// The statistics ([`film::agreement`]: a = ours, b = Mitsuba).
    pub agreement: film::Agreement,
    /// What disagrees (empty: they agree).
    pub failures: Vec<String>,
    /// Whether they agree.
    pub passed: bool,
}

impl Spec {
    /// Check the values serde cannot (errors name the field).
    pub fn validate(&self) -> Result<(), String> {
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
        if let Some(a) = self.alpha
            && !(a > 0.0)
        {
            return Err(format!("field 'alpha': {a} must be positive"));
        }
        let alpha = self.alpha.unwrap_or(f64::INFINITY);
        for s in self.strategies.iter().chain(&self.reference_strategy) {
            Integrator::from_names(&self.integrator, Some(s), alpha)
                .map_err(|e| format!("field 'strategies': {e}"))?;
        }
        for s in &self.samplers {
            samplers::build(s, 1, 0).map_err(|e| format!("field 'samplers': {e}"))?;
        }
        if let Some(m) = &self.mitsuba {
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
            Integrator::from_names(&self.integrator, Some(&m.strategy), alpha)
                .map_err(|e| format!("field 'mitsuba.strategy': {e}"))?;
        }
        if self.grid_spp == 0 || self.reference_spp == Some(0) {
            return Err("fields 'grid_spp' and 'reference_spp' must be positive".into());
        }
        self.check_film(self.res, self.res)
    }

    /// The largest image of the study (the reference, the grid and the ladder's top) on a
    /// `width x height` film must be within [`crate::render::check_image_size`]'s limits.
    fn check_film(&self, width: u32, height: u32) -> Result<(), String> {
        let spp = self
            .reference_spp()
            .max(self.grid_spp)
            .max(self.max_spp)
            .min(crate::render::MAX_SPP.saturating_add(1));
        crate::render::check_image_size(width, height, spp)
            .map_err(|e| format!("fields 'res', 'max_spp', 'grid_spp', 'reference_spp': {e}"))
    }

    fn reference_spp(&self) -> u32 {
        self.reference_spp.unwrap_or(self.max_spp.saturating_mul(8))
    }
}

/// One (spp, error) point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// Samples per pixel.
    pub spp: u32,
    /// RMSE against the reference (reference variance subtracted).
    pub rmse: f64,
    /// Standard error of `rmse` (over pixels; see [`film::ErrorStats`]).
    pub rmse_se: f64,
    /// Relative MSE (reference variance subtracted).
    pub rel_mse: f64,
    /// Standard error of `rel_mse`.
    pub rel_mse_se: f64,
}

/// The convergence curve of one (strategy, sampler).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curve {
    /// Estimator label, e.g. `direct-light`.
    pub strategy: String,
    /// Sampler name.
    pub sampler: String,
    /// Points, spp ascending.
    pub points: Vec<Point>,
    /// Least-squares slope of ln RMSE on ln spp over spp >= `fit_from_spp`.
    pub slope: f64,
    /// Standard error of the slope (from the fit residuals).
    pub slope_se: f64,
    /// Grid image file (relative to the report directory).
    pub grid_image: String,
}

/// Result of the study (deterministic: no times, no paths outside the report).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// Reference estimator label.
    pub reference_strategy: String,
    /// Reference spp.
    pub reference_spp: u32,
    /// Hash of the reference's inputs (hex).
    pub reference_hash: String,
    /// Mean of the reference image per channel.
    pub reference_mean: [f64; 3],
    /// One curve per (strategy, sampler).
    pub curves: Vec<Curve>,
    /// The image grid file.
    pub grid: String,
    /// Agreement with Mitsuba 3, when the spec asks for it.
    pub mitsuba: Option<MitsubaCheck>,
}

impl Outcome {
    /// Whether every check of the study passed (today: the Mitsuba agreement, if asked for).
    pub fn passed(&self) -> bool {
        self.mitsuba.as_ref().is_none_or(|m| m.passed)
    }
}

/// Render our image for the Mitsuba comparison and compare.
fn mitsuba_check(spec: &Spec, m: &MitsubaSpec) -> Result<MitsubaCheck, StudyError> {
    let desc = SceneDesc::load(&spec.scene, &[("res".into(), m.res.to_string())])?;
    let world = World::new(&desc);
    let alpha = spec.alpha.unwrap_or(f64::INFINITY);
    let it = Integrator::from_names(&spec.integrator, Some(&m.strategy), alpha)
        .map_err(|e| StudyError::Spec(e.to_string()))?;
    let reference = Image::read_exr(&m.reference)?;
    if (reference.width, reference.height) != (world.camera.width, world.camera.height) {
        return Err(StudyError::Spec(format!(
            "field 'mitsuba.reference': {} is {} x {}, but the scene at res = {} renders {} x {}",
            m.reference.display(),
            reference.width,
            reference.height,
            m.res,
            world.camera.width,
            world.camera.height
        )));
    }
    let s = samplers::build(
        "independent",
        m.spp,
        rng::key(spec.seed, "render-mitsuba", 0),
    )
    .expect("known");
    let out = integrator::render(&world, &it, &s, &RenderOptions::default());
    // Mitsuba's image has no variance file: its per-pixel variance is ours scaled by the spp ratio.
    let scale = m.spp as f64 / m.reference_spp as f64;
    let ref_var = Image {
        width: out.variance.width,
        height: out.variance.height,
        data: out.variance.data.iter().map(|v| *v * scale).collect(),
    };
    let agreement = film::agreement(&out.image, &out.variance, &reference, &ref_var);
    let failures = agreement.failures();
    Ok(MitsubaCheck {
        strategy: it.label(),
        spp: m.spp,
        passed: failures.is_empty(),
        failures,
        agreement,
    })
}

/// Volatile facts of a run (go to run.json).
#[derive(Debug, Clone, Default, Serialize)]
pub struct RunFacts {
    /// Whether the cached reference was reused.
    pub reference_reused: bool,
    /// Seconds per phase.
    pub timings: BTreeMap<String, f64>,
}

/// Least-squares slope and its standard error of `y` on `x`.
pub fn fit_slope(pts: &[(f64, f64)]) -> (f64, f64) {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return (f64::NAN, f64::NAN);
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let rss: f64 = pts.iter().map(|p| (p.1 - a - b * p.0).powi(2)).sum();
    let se = if pts.len() > 2 {
        (rss / (n - 2.0) / sxx).sqrt()
    } else {
        f64::NAN
    };
    (b, se)
}

fn hash_hex(parts: &[String]) -> String {
    let mut h = rng::hash_str("render-reference");
    for p in parts {
        h = rng::derive(h, rng::hash_str(p));
    }
    format!("{h:016x}")
}

/// Run the study and write `out_dir` (reference, images, plots; the caller writes result.json
/// and run.json). Pure apart from the files it writes: no printing, no exit.
pub fn run(spec: &Spec, out_dir: &Path) -> Result<(Outcome, RunFacts), StudyError> {
    spec.validate().map_err(StudyError::Spec)?;
    let mut facts = RunFacts::default();
    let t0 = std::time::Instant::now();
    let scene_path = spec.scene.clone();
    let desc = SceneDesc::load(&scene_path, &[("res".into(), spec.res.to_string())])?;
    // A scene whose film ignores `$res` brings its own size.
    spec.check_film(desc.film.width, desc.film.height)
        .map_err(|e| StudyError::Spec(format!("{}: {e}", scene_path.display())))?;
    let world = World::new(&desc);
    let alpha = spec.alpha.unwrap_or(f64::INFINITY);
    let integ =
        |s: &str| Integrator::from_names(&spec.integrator, Some(s), alpha).expect("validated");
    if spec.integrator == "direct" {
        world.require_emitter(&scene_path)?;
    }
    crate::report::ensure_dir(out_dir)?;
    facts
        .timings
        .insert("load".into(), t0.elapsed().as_secs_f64());

    // Reference, cached under the hash of its inputs.
    let ref_strategy = spec
        .reference_strategy
        .clone()
        .unwrap_or(spec.strategies[0].clone());
    let ref_integ = integ(&ref_strategy);
    let ref_spp = spec.reference_spp();
    let ref_seed = rng::key(spec.seed, "render-reference", 0);
    let hash = hash_hex(&[
        format!("{desc:?}"),
        format!("{ref_integ:?}"),
        ref_spp.to_string(),
        ref_seed.to_string(),
        env!("CARGO_PKG_VERSION").into(),
    ]);
    let (ref_img, ref_var) = (
        out_dir.join("reference.exr"),
        out_dir.join("reference_variance.exr"),
    );
    let hash_file = out_dir.join("reference.hash");
    let t1 = std::time::Instant::now();
    let cached = std::fs::read_to_string(&hash_file)
        .ok()
        .filter(|h| h.trim() == hash)
        .and_then(|_| {
            Some((
                Image::read_exr(&ref_img).ok()?,
                Image::read_exr(&ref_var).ok()?,
            ))
        })
        // A cache from another film size (an interrupted run of another scale) is not reused.
        .filter(|(a, b)| {
            let size = (world.camera.width, world.camera.height);
            (a.width, a.height) == size && (b.width, b.height) == size
        });
    let (reference, reference_var) = match cached {
        Some(c) => {
            facts.reference_reused = true;
            c
        }
        None => {
            let s = samplers::build("independent", ref_spp, ref_seed).expect("known");
            let out = integrator::render(&world, &ref_integ, &s, &RenderOptions::default());
            // The hash goes first and comes back last: an interruption between the two images
            // leaves no hash, so a half-replaced pair is never taken for a valid cache.
            match std::fs::remove_file(&hash_file) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(crate::report::ReportError::Io {
                        path: hash_file.clone(),
                        source: e,
                    }
                    .into());
                }
                _ => {}
            }
            out.image.write_exr(&ref_img)?;
            out.variance.write_exr(&ref_var)?;
            crate::report::write_text(&hash_file, &format!("{hash}\n"))?;
            // Re-read so that a fresh run and a cached run use the same (f32) values.
            (Image::read_exr(&ref_img)?, Image::read_exr(&ref_var)?)
        }
    };
    facts
        .timings
        .insert("reference".into(), t1.elapsed().as_secs_f64());

    let t2 = std::time::Instant::now();
    let ladder: Vec<u32> = (0..=spec.max_spp.trailing_zeros())
        .map(|k| 1u32 << k)
        .collect();
    let mut curves = Vec::new();
    let mut grid_images = Vec::new();
    for (si, strat) in spec.strategies.iter().enumerate() {
        let it = integ(strat);
        for (ki, sname) in spec.samplers.iter().enumerate() {
            let seed_for = |n: u32| {
                rng::key(
                    spec.seed,
                    "render",
                    ((si as u64) << 48) | ((ki as u64) << 32) | n as u64,
                )
            };
            let mut points = Vec::new();
            for &n in &ladder {
                let s = samplers::build(sname, n, seed_for(n)).expect("validated");
                let out = integrator::render(&world, &it, &s, &RenderOptions::default());
                let e = film::error_stats(&out.image, &reference, Some(&reference_var));
                points.push(Point {
                    spp: n,
                    rmse: e.rmse,
                    rmse_se: e.rmse_se,
                    rel_mse: e.rel_mse,
                    rel_mse_se: e.rel_mse_se,
                });
            }
            let fit: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.spp >= spec.fit_from_spp && p.rmse > 0.0)
                .map(|p| ((p.spp as f64).ln(), p.rmse.ln()))
                .collect();
            let (slope, slope_se) = fit_slope(&fit);
            let s = samplers::build(sname, spec.grid_spp, seed_for(u32::MAX)).expect("validated");
            let img = integrator::render(&world, &it, &s, &RenderOptions::default()).image;
            let file = format!("{}-{}-{}spp.png", it.label(), sname, spec.grid_spp);
            img.write_png(&out_dir.join(&file))?;
            grid_images.push((format!("{} / {sname}", it.label()), img));
            curves.push(Curve {
                strategy: it.label(),
                sampler: sname.clone(),
                points,
                slope,
                slope_se,
                grid_image: file,
            });
        }
    }
    facts
        .timings
        .insert("ladder".into(), t2.elapsed().as_secs_f64());
    reference.write_png(&out_dir.join("reference.png"))?;
    let grid = "grid.png".to_string();
    write_grid(&out_dir.join(&grid), &grid_images, spec.grid_spp)?;
    write_plots(out_dir, &curves, &desc.file)?;
    let t3 = std::time::Instant::now();
    let mitsuba = spec
        .mitsuba
        .as_ref()
        .map(|m| mitsuba_check(spec, m))
        .transpose()?;
    facts
        .timings
        .insert("mitsuba_check".into(), t3.elapsed().as_secs_f64());
    let outcome = Outcome {
        reference_strategy: ref_integ.label(),
        reference_spp: ref_spp,
        reference_hash: hash,
        reference_mean: reference.mean().to_array(),
        curves,
        grid,
        mitsuba,
    };
    Ok((outcome, facts))
}

fn write_plots(dir: &Path, curves: &[Curve], scene: &Path) -> Result<(), StudyError> {
    use crate::report::plot::{LinePlot, Series, SeriesStyle};
    let name = scene
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    for (metric, file) in [("RMSE", "rmse"), ("relative MSE", "relmse")] {
        let mut p = LinePlot::new(
            format!("{name}: {metric} against the reference"),
            "samples per pixel",
            metric,
        );
        p.log_x = true;
        p.log_y = true;
        for c in curves {
            let pts = c
                .points
                .iter()
                .map(|q| {
                    (
                        q.spp as f64,
                        if file == "rmse" { q.rmse } else { q.rel_mse },
                    )
                })
                .collect();
            let label = if file == "rmse" {
                format!(
                    "{} / {} (slope {:.3} ± {:.3})",
                    c.strategy, c.sampler, c.slope, c.slope_se
                )
            } else {
                format!("{} / {}", c.strategy, c.sampler)
            };
            // Error bars: one standard error (over pixels) of each point.
            let err = c
                .points
                .iter()
                .map(|q| {
                    if file == "rmse" {
                        q.rmse_se
                    } else {
                        q.rel_mse_se
                    }
                })
                .collect();
            p.series.push(Series {
                label,
                points: pts,
                y_err: Some(err),
                style: SeriesStyle::Line,
            });
        }
        // Guide: the N^-1/2 (RMSE) or N^-1 (MSE) rate through the first curve's last point.
        if let Some(c) = curves.first()
            && let Some(last) = c.points.last()
        {
            let (k, y) = if file == "rmse" {
                (-0.5, last.rmse)
            } else {
                (-1.0, last.rel_mse)
            };
            let pts = c
                .points
                .iter()
                .map(|q| (q.spp as f64, y * (q.spp as f64 / last.spp as f64).powf(k)))
                .collect();
            p.series.push(Series {
                label: format!("N^{k}"),
                points: pts,
                y_err: None,
                style: SeriesStyle::Guide,
            });
        }
        p.write_png(&dir.join(format!("{file}.png")))?;
        p.write_svg(&dir.join(format!("{file}.svg")))?;
    }
    Ok(())
}

/// Images side by side with a caption strip above each (drawn with plotters' embedded font).
fn write_grid(path: &Path, images: &[(String, Image)], spp: u32) -> Result<(), StudyError> {
    use plotters::prelude::*;
    let Some((_, first)) = images.first() else {
        return Ok(());
    };
    let (iw, ih) = (first.width.max(240), first.height.max(240));
    let cap = 40u32;
    let (w, h) = (iw * images.len() as u32, ih + cap);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    for (k, (_, img)) in images.iter().enumerate() {
        // Nearest-neighbour upscale of small images so captions fit.
        let rgb = img.to_srgb8();
        for y in 0..ih {
            for x in 0..iw {
                let (sx, sy) = (x * img.width / iw, y * img.height / ih);
                let s = ((sy * img.width + sx) * 3) as usize;
                let d = (((y + cap) * w + k as u32 * iw + x) * 3) as usize;
                buf[d..d + 3].copy_from_slice(&rgb[s..s + 3]);
            }
        }
    }
    crate::report::plot::ensure_fonts();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| crate::report::ReportError::Plot {
            path: path.into(),
            msg: e.to_string(),
        };
        for (k, (label, _)) in images.iter().enumerate() {
            let style = TextStyle::from(("sans-serif", 14).into_font()).color(&BLACK);
            let (strategy, sampler) = label.split_once(" / ").unwrap_or((label, ""));
            let x = k as i32 * iw as i32 + 6;
            root.draw(&Text::new(strategy.to_string(), (x, 4), style.clone()))
                .map_err(err)?;
            root.draw(&Text::new(format!("{sampler}, {spp} spp"), (x, 21), style))
                .map_err(err)?;
        }
        root.present()
            .map_err(|e| crate::report::ReportError::Plot {
                path: path.into(),
                msg: e.to_string(),
            })?;
    }
    crate::report::write_png_rgb(path, w, h, &buf)?;
    Ok(())
}

/// Renderer convergence, RMSE against spp per strategy and sampler (`kind = "render"`).
pub struct Render;

impl super::Kind for Render {
    const NAME: &'static str = "render";
    type Spec = Spec;
    type Result = Outcome;
    fn seed(spec: &Spec) -> u64 {
        spec.seed
    }
    fn validate(spec: &Spec) -> Result<(), super::SpecError> {
        spec.validate().map_err(super::SpecError::Invalid)
    }
    fn run(spec: &Spec, env: &mut super::Env) -> Result<Outcome, super::Error> {
        let (outcome, facts) = run(spec, env.cache_dir).map_err(super::Error::other)?;
        env.facts.extend(facts.timings);
        env.facts.insert(
            "reference_reused".into(),
            if facts.reference_reused { 1.0 } else { 0.0 },
        );
        Ok(outcome)
    }
    fn write(
        dir: &Path,
        spec: &Spec,
        r: &Outcome,
        _: super::WriteOptions,
    ) -> Result<(), super::Error> {
        let env = crate::report::Envelope::new("render", spec.seed, spec, r);
        Ok(crate::report::write_json(&dir.join("result.json"), &env)?)
    }
    fn verdict(spec: &Spec, outcome: &Outcome) -> super::Verdict {
        let curves: Vec<String> = outcome
            .curves
            .iter()
            .filter_map(|c| {
                let last = c.points.last()?;
                Some(format!(
                    "{}/{} RMSE {:.4} @{} slope {:.3}±{:.3}",
                    c.strategy, c.sampler, last.rmse, last.spp, c.slope, c.slope_se
                ))
            })
            .collect();
        let mitsuba = outcome.mitsuba.as_ref().map_or(String::new(), |m| {
            let a = &m.agreement;
            format!(
                "; vs Mitsuba 3 ({} {} spp): channel mean diffs {:+.2e} {:+.2e} {:+.2e}, mean z^2 {:.3}, median |z| {:.3}: {}",
                m.strategy,
                m.spp,
                a.mean_rel_diff[0],
                a.mean_rel_diff[1],
                a.mean_rel_diff[2],
                a.z2_mean,
                a.median_abs_z,
                if m.passed {
                    "AGREE".to_string()
                } else {
                    format!("DISAGREE: {}", m.failures.join(", "))
                }
            )
        });
        super::Verdict {
            passed: outcome.passed(),
            summary: format!(
                "render {} ({} reference {} spp): {}{mitsuba}",
                spec.name,
                outcome.reference_strategy,
                outcome.reference_spp,
                curves.join("; ")
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_power_law() {
        let pts: Vec<(f64, f64)> = (0..8)
            .map(|k| ((1u32 << k) as f64).ln())
            .map(|x| (x, 0.3 - 0.5 * x))
            .collect();
        let (b, se) = fit_slope(&pts);
        assert!((b + 0.5).abs() < 1e-12 && se < 1e-12);
    }

    #[test]
    fn spec_errors_name_the_field() {
        let base = "kind = \"render\"\nname = \"x\"\nscene = \"s.xml\"\nintegrator = \"direct\"\nstrategies = [\"mis\"]\nseed = 1\n";
        let spec = |text: &str| match crate::study::parse("x.toml", text) {
            Ok(e) => e.spec::<Render>().expect("a render spec").validate(),
            Err(e) => Err(e.to_string()),
        };
        assert!(spec(base).is_ok());
        for (extra, needle) in [
            ("colour = 1\n", "colour"),
            ("max_spp = 1000\n", "max_spp"),
            ("samplers = [\"magic\"]\n", "samplers"),
        ] {
            let e = spec(&format!("{base}{extra}")).unwrap_err();
            assert!(e.contains(needle), "{e}");
        }
        assert!(
            spec(&base.replace("[\"mis\"]", "[\"magic\"]"))
                .unwrap_err()
                .contains("strategies")
        );
    }
}
