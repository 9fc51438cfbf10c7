//! The pure run of the render study: load the scene, take the reference from its cache (or
//! render it), run the ladder of every (strategy, sampler), then the Mitsuba check. Nothing is
//! written here but the reference cache; the images go back in [`Outcome::images`].
//!
//! The images come from a [`Source`]: rendered here, or merged from shards' block ranges
//! ([`super::Render`]'s `Sharded` impl), so one process and `n` shards compute the same numbers.

use super::jobs::{self, Job, Role, Source, Worlds};
use super::ladder::{self, Target};
use super::outcome::{Images, Outcome};
use super::reference::{self, Reference};
use super::{Spec, StudyError, mitsuba};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// Volatile facts of a run (they go to `run.json`).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RunFacts {
    /// Whether the cached reference was reused.
    pub reference_reused: bool,
    /// Seconds per phase.
    pub timings: BTreeMap<String, f64>,
}

/// Run the study; `cache_dir` holds the reference cache (the only files it touches).
pub fn run(spec: &Spec, cache_dir: &Path) -> Result<(Outcome, RunFacts), StudyError> {
    spec.validate().map_err(StudyError::Spec)?;
    let t0 = Instant::now();
    let mut source = Source {
        worlds: Worlds::new(spec),
        merged: None,
    };
    source.worlds.study()?;
    let load = t0.elapsed().as_secs_f64();
    let (outcome, mut facts) = run_from(spec, cache_dir, &mut source)?;
    facts.timings.insert("load".into(), load);
    Ok((outcome, facts))
}

/// The study from the images of `source`.
pub(super) fn run_from(
    spec: &Spec,
    cache_dir: &Path,
    source: &mut Source,
) -> Result<(Outcome, RunFacts), StudyError> {
    let mut facts = RunFacts::default();
    let jobs = jobs::jobs(spec)?;
    let t1 = Instant::now();
    let (reference, ref_label, hash) = reference_of(spec, &jobs, cache_dir, source)?;
    facts.reference_reused = reference.reused;
    facts
        .timings
        .insert("reference".into(), t1.elapsed().as_secs_f64());

    let t2 = Instant::now();
    let target = Target {
        reference: &reference.image,
        variance: &reference.variance,
    };
    let (mut curves, mut grid) = (Vec::new(), Vec::new());
    let integrators = spec
        .integrators()
        .map_err(|e| StudyError::Spec(e.to_string()))?;
    for (si, it) in integrators.iter().enumerate() {
        for (ki, sampler) in spec.samplers.iter().enumerate() {
            let curve = si * spec.samplers.len() + ki;
            let (c, img) = ladder::curve(spec, &target, it, *sampler, &mut |at| {
                let want = match at {
                    Some((spp, replicate)) => Role::Ladder {
                        curve,
                        spp,
                        replicate,
                    },
                    None => Role::Grid { curve },
                };
                let i = jobs
                    .iter()
                    .position(|j| j.role == want)
                    .expect("every ladder and grid image has its job");
                Ok(source.image(&jobs, i)?.image)
            })?;
            curves.push(c);
            grid.push(img);
        }
    }
    ladder::set_mse_ratios(&mut curves, spec.samplers.len());
    facts
        .timings
        .insert("ladder".into(), t2.elapsed().as_secs_f64());
    let t3 = Instant::now();
    let mitsuba = match &spec.mitsuba {
        Some(m) => {
            let i = jobs
                .iter()
                .position(|j| j.role == Role::Mitsuba)
                .expect("a [mitsuba] table has its job");
            Some(mitsuba::check(spec, m, || source.image(&jobs, i))?)
        }
        None => None,
    };
    facts
        .timings
        .insert("mitsuba_check".into(), t3.elapsed().as_secs_f64());
    let outcome = Outcome {
        reference_strategy: ref_label,
        reference_spp: spec.reference_spp(),
        reference_hash: hash,
        reference_mean: reference.image.mean().to_array(),
        curves,
        grid: "grid.png".into(),
        mitsuba,
        images: Images {
            reference: reference.image,
            grid,
            scene_name: source
                .worlds
                .desc()?
                .file
                .file_name()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default(),
        },
    };
    Ok((outcome, facts))
}

/// The reference (cached under the hash of the parsed scene, estimator, sampler, spp,
/// replicates, seed, summation order, crate version and planted bug), its estimator label and
/// the hash.
fn reference_of(
    spec: &Spec,
    jobs: &[Job],
    cache_dir: &Path,
    source: &mut Source,
) -> Result<(Reference, String, String), StudyError> {
    let count = jobs
        .iter()
        .take_while(|j| matches!(j.role, Role::Reference { .. }))
        .count();
    let job = &jobs[0];
    let desc = source.worlds.desc()?;
    let mut parts = vec![
        format!("{desc:?}"),
        format!("{:?}", job.integrator),
        job.spp.to_string(),
        job.seed.to_string(),
        format!(
            "block-tree-{}",
            crate::render::integrator::blocks::SAMPLE_BLOCK
        ),
        env!("CARGO_PKG_VERSION").into(),
        format!("sampler-{}-replicates-{count}", job.sampler.as_str()),
    ];
    // A planted bug changes the reference (only then: the correct renderer's hashes stay).
    if let Some(p) = &spec.planted {
        parts.push(format!("planted-{p}"));
    }
    let hash = reference::hash_hex(&parts);
    let size = (desc.film.width, desc.film.height);
    let r = reference::cached_or_render(cache_dir, &hash, size, || {
        let renders = (0..count)
            .map(|i| source.image(jobs, i))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(reference::combine(&renders))
    })?;
    Ok((r, job.integrator.label(), hash))
}
