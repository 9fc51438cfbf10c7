//! The render experiment: how fast each (strategy, sampler) pair converges on a scene.
//!
//! For every strategy x sampler, images at `spp = 1, 2, 4, ..., max_spp` (each rendered
//! `replicates` times with independent seeds, their MSEs averaged) are compared with a high-spp
//! reference: RMSE and relative MSE per spp, a least-squares slope of log RMSE against log spp
//! (-1/2 for independent sampling, PBRT 4th ed. §2.1.4; steeper for good stratification where
//! the integrand allows), the MSE at the largest spp as a ratio of the independent sampler's,
//! and an image grid at `grid_spp` (rows: strategies; columns: samplers) like the lecture's
//! "100 samples per pixel, hemisphere vs light source sampling" (slide 54).
//!
//! The reference's own noise: the squared error of an estimate `a` against a noisy reference `b`
//! has expectation `MSE(a) + Var(b)`. The reference records its per-pixel variance and
//! [`crate::render::film::error_stats`] subtracts it, so the curves are unbiased. The subtraction
//! must stay a small correction, or it becomes the error: a good sampler's MSE at `max_spp` can
//! be a thousandth of the independent sampler's, far below the noise of an independent reference
//! at 8x the spp (the variance-corrected RMSE then clamps to 0). So the reference is rendered by
//! default with Owen-scrambled Sobol as `reference_replicates` (4) independent renders, whose
//! spread gives an unbiased variance of their mean; its spp defaults to 8x the largest studied
//! spp and a study of strongly converging samplers sets it higher.
//!
//! The reference is cached in the report directory under a hash of everything it depends on (the
//! parsed scene, estimator, spp, seed, crate version) and reused while that hash is unchanged.
//!
//! Random streams: replicate r of image (strategy s, sampler k, spp n) uses seed
//! `rng::key(seed, "render", (r, s, k, n))`; the reference's render r uses
//! `rng::key(seed, "render-reference", r)`.
//!
//! Sharding: the study's work units are the blocks of 16 samples per pixel of its images (the
//! reference, every ladder and grid image, the Mitsuba comparison image; see `jobs`), so a shard
//! renders a range of sample indices of some images, never a tile (no seams). A shard's partial
//! holds, per image, the sums of the block-tree nodes covering its range
//! ([`crate::render::integrator::blocks`]); the merge rebuilds every image with the tree's own
//! additions, so it is bit-identical to the one-process render, and runs the same analysis.
//!
//! Files: `spec` (the spec and its validation), `jobs` (the images and where they come from),
//! `run` (the pure run), `reference` (the cache), `ladder` (one curve), `mitsuba` (the agreement
//! check), `outcome` (the result structs) and `report` (the writer); the [`Kind`](super::Kind)
//! and `Sharded` impls are at the bottom of this file.

mod jobs;
mod ladder;
mod mitsuba;
mod outcome;
mod reference;
pub mod report;
mod run;
mod spec;

pub use outcome::{Curve, Images, MitsubaCheck, Outcome, Point};
pub use run::{RunFacts, run};
pub use spec::{MAX_LADDER_SPP, MAX_LIST, MAX_REPLICATES, MitsubaSpec, Spec};

use crate::render::RenderError;
use std::path::Path;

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
    Report(#[from] crate::output::OutputError),
}

/// Renderer convergence, RMSE against spp per strategy and sampler (`kind = "render"`).
pub struct Render;

impl super::Kind for Render {
    const NAME: &'static str = "render";
    type Spec = Spec;
    type Result = Outcome;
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
        opts: super::WriteOptions,
    ) -> Result<(), super::Error> {
        report::write(dir, spec, r, opts).map_err(super::Error::other)
    }
    fn verdict(spec: &Spec, outcome: &Outcome) -> super::Verdict {
        let curves: Vec<String> = outcome
            .curves
            .iter()
            .filter_map(|c| {
                let last = c.points.last()?;
                let ratio = c
                    .mse_ratio
                    .map_or(String::new(), |q| format!(" MSE x{q:.3} of independent's"));
                Some(format!(
                    "{}/{} RMSE {:.4} @{} slope {:.3}±{:.3}{ratio}",
                    c.strategy, c.sampler, last.rmse, last.spp, c.slope, c.slope_se
                ))
            })
            .collect();
        let mitsuba = outcome.mitsuba.as_ref().map_or(String::new(), |m| {
            let a = &m.agreement;
            format!(
                "; vs Mitsuba 3 ({} {} spp, {} pixels, false-alarm rate {:.0e}): channel mean diffs {:+.2e} {:+.2e} {:+.2e}, mean z^2 {:.4} in [{:.4}, {:.4}], bias z {:+.2}, worst tile p {:.1e}, {} |z| > 4: {}",
                m.strategy,
                m.spp,
                a.n,
                a.alpha,
                a.mean_rel_diff[0],
                a.mean_rel_diff[1],
                a.mean_rel_diff[2],
                a.z2_mean,
                a.z2_bounds[0],
                a.z2_bounds[1],
                a.bias_z,
                a.worst_tile.as_ref().map_or(f64::NAN, |t| t.p()),
                a.outliers,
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

/// The blocks of one image that a shard rendered.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct ImagePart {
    /// The image's position in the study's order (reference, ladders and grids, Mitsuba's).
    pub image: usize,
    /// Its node sums and counts.
    pub blocks: crate::render::integrator::RenderBlocks,
}

impl super::shard::Sharded for Render {
    type Partial = Vec<ImagePart>;
    fn units(spec: &Spec) -> Result<u64, super::Error> {
        let jobs = jobs::jobs(spec).map_err(super::Error::other)?;
        Ok(jobs.iter().map(jobs::Job::units).sum())
    }
    fn run_units(
        spec: &Spec,
        range: std::ops::Range<u64>,
        env: &mut super::Env,
    ) -> Result<Vec<ImagePart>, super::Error> {
        let jobs = jobs::jobs(spec).map_err(super::Error::other)?;
        let mut worlds = jobs::Worlds::new(spec);
        let (mut out, mut start) = (Vec::new(), 0u64);
        for (i, job) in jobs.iter().enumerate() {
            let end = start + job.units();
            let (a, b) = (range.start.max(start), range.end.min(end));
            if a < b {
                (env.progress)(&format!(
                    "image {}/{} ({:?}, {} spp): blocks {}..{} of {}",
                    i + 1,
                    jobs.len(),
                    job.role,
                    job.spp,
                    a - start,
                    b - start,
                    job.units()
                ));
                let world = worlds.of(job).map_err(super::Error::other)?;
                let blocks = jobs::render(world, job, (a - start) as u32..(b - start) as u32)
                    .map_err(super::Error::other)?;
                out.push(ImagePart { image: i, blocks });
            }
            start = end;
        }
        Ok(out)
    }
    fn assemble(
        spec: &Spec,
        parts: &mut dyn Iterator<Item = Result<Vec<ImagePart>, super::Error>>,
        env: &mut super::Env,
    ) -> Result<Outcome, super::Error> {
        use crate::render::integrator::blocks::Merger;
        let bad = |i: usize, e: String| {
            super::Error::other(StudyError::Spec(format!("shards of image {i}: {e}")))
        };
        // Each image's ranges are folded as the partials arrive (in shard order).
        let mut by_image: std::collections::BTreeMap<usize, Merger> = Default::default();
        for part in parts {
            for p in part? {
                by_image
                    .entry(p.image)
                    .or_insert_with(|| Merger::new(&p.blocks))
                    .add(p.blocks)
                    .map_err(|e| bad(p.image, e))?;
            }
        }
        let mut merged = std::collections::BTreeMap::new();
        for (i, m) in by_image {
            merged.insert(i, m.finish().map_err(|e| bad(i, e))?);
        }
        let mut source = jobs::Source {
            worlds: jobs::Worlds::new(spec),
            merged: Some(merged),
        };
        let (outcome, facts) =
            run::run_from(spec, env.cache_dir, &mut source).map_err(super::Error::other)?;
        env.facts.extend(facts.timings);
        Ok(outcome)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planted_names_a_bug_or_the_error_lists_them() {
        let base = "kind = \"render\"\nname = \"x\"\nscene = \"s.xml\"\nintegrator = \"direct\"\nstrategies = [\"mis\"]\nseed = 1\n";
        let spec = |text: &str| {
            crate::study::parse("x.toml", text)
                .map_err(|e| e.to_string())
                .map(|e| e.spec::<Render>().expect("a render spec").clone())
        };
        // Absent: the correct renderer.
        assert_eq!(spec(base).unwrap().planted_bug(), Ok(None));
        for (name, bug) in crate::render::planted::PLANTED {
            let s = spec(&format!("{base}planted = \"{name}\"\n")).unwrap();
            assert!(s.validate().is_ok(), "{name}");
            assert_eq!(s.planted_bug(), Ok(Some(*bug)));
        }
        // Whether parsing or validation reports it, the message is the same.
        let e = spec(&format!("{base}planted = \"leaky-bsdf\"\n"))
            .and_then(|s| s.validate())
            .unwrap_err();
        assert!(
            e.contains("field 'planted'") && e.contains("leaky-bsdf"),
            "{e}"
        );
        for (name, _) in crate::render::planted::PLANTED {
            assert!(e.contains(name), "{e} does not list {name}");
        }
        // Not a string: serde's error names the field.
        let e = spec(&format!("{base}planted = 3\n")).unwrap_err();
        assert!(e.contains("planted"), "{e}");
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
            ("replicates = 0\n", "replicates"),
            ("replicates = 65\n", "replicates"),
            ("reference_replicates = 1\n", "reference_replicates"),
            ("reference_spp = 10\n", "reference_replicates"),
        ] {
            let e = spec(&format!("{base}{extra}")).unwrap_err();
            assert!(e.contains(needle), "{e}");
        }
        // One independent reference render is fine: its own sample variance is right.
        assert!(
            spec(&format!(
                "{base}reference_replicates = 1\nreference_sampler = \"independent\"\n"
            ))
            .is_ok()
        );
        assert!(
            spec(&base.replace("[\"mis\"]", "[\"magic\"]"))
                .unwrap_err()
                .contains("strategies")
        );
    }
}
