//! The images a render study renders, in one fixed order, and where they come from: rendered on
//! demand (one process) or merged from the block ranges of shards.
//!
//! Order: the reference's renders; then for every strategy s and sampler k, for every replicate r the
//! ladder images at spp = 1, 2, ..., `max_spp`, then the grid image; then the Mitsuba comparison
//! image. A study's
//! work units are the blocks of [`crate::render::integrator::blocks::SAMPLE_BLOCK`] samples per
//! pixel of these images, in this order.

use super::{Spec, StudyError};
use crate::render::integrator::{self, Integrator, RenderBlocks, RenderOptions, RenderOutput};
use crate::render::samplers::SamplerName;
use crate::render::scene::SceneDesc;
use crate::render::world::World;
use crate::rng;
use std::collections::BTreeMap;
use std::ops::Range;

/// What an image is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Role {
    /// One of the renders the converged reference averages.
    Reference { replicate: u32 },
    /// Replicate `replicate` of curve `curve`'s image at `spp`.
    Ladder {
        curve: usize,
        spp: u32,
        replicate: u32,
    },
    /// Curve `curve`'s grid image.
    Grid { curve: usize },
    /// The image compared with Mitsuba 3's (rendered at the `[mitsuba]` table's film size).
    Mitsuba,
}

/// One image of the study.
#[derive(Debug, Clone, Copy)]
pub(super) struct Job {
    pub role: Role,
    pub integrator: Integrator,
    pub sampler: SamplerName,
    pub spp: u32,
    pub seed: u64,
}

impl Job {
    /// Its work units (blocks of samples per pixel).
    pub fn units(&self) -> u64 {
        integrator::blocks::BlockTree::new(self.spp).blocks() as u64
    }
}

/// Every image of `spec`, in order. Replicate r of image (s, k, n) of the ladder uses seed
/// `rng::key(seed, "render", r << 52 | s << 48 | k << 32 | n)` (s, k < 16 and r < 4096 keep the
/// fields apart; replicate 0 is the key of a study with one replicate), its grid image r = 0,
/// n = `u32::MAX`; the reference's render r `rng::key(seed, "render-reference", r)`; the Mitsuba
/// image
/// `rng::key(seed, "render-mitsuba", 0)`.
pub(super) fn jobs(spec: &Spec) -> Result<Vec<Job>, StudyError> {
    let reference = spec
        .integrator_for(spec.reference_strategy())
        .map_err(StudyError::Spec)?;
    let mut out: Vec<Job> = (0..spec.reference_replicates)
        .map(|r| Job {
            role: Role::Reference { replicate: r },
            integrator: reference,
            sampler: spec.reference_sampler,
            spp: spec.reference_render_spp(),
            seed: rng::key(spec.seed, "render-reference", r as u64),
        })
        .collect();
    let integrators = spec
        .integrators()
        .map_err(|e| StudyError::Spec(e.to_string()))?;
    for (si, it) in integrators.iter().enumerate() {
        for (ki, sampler) in spec.samplers.iter().enumerate() {
            let curve = si * spec.samplers.len() + ki;
            let seed = |r: u32, n: u32| {
                rng::key(
                    spec.seed,
                    "render",
                    ((r as u64) << 52) | ((si as u64) << 48) | ((ki as u64) << 32) | n as u64,
                )
            };
            for r in 0..spec.replicates {
                for n in (0..=spec.max_spp.trailing_zeros()).map(|k| 1u32 << k) {
                    out.push(Job {
                        role: Role::Ladder {
                            curve,
                            spp: n,
                            replicate: r,
                        },
                        integrator: *it,
                        sampler: *sampler,
                        spp: n,
                        seed: seed(r, n),
                    });
                }
            }
            out.push(Job {
                role: Role::Grid { curve },
                integrator: *it,
                sampler: *sampler,
                spp: spec.grid_spp,
                seed: seed(0, u32::MAX),
            });
        }
    }
    if let Some(m) = &spec.mitsuba {
        out.push(Job {
            role: Role::Mitsuba,
            integrator: spec.integrator_for(m.strategy).map_err(StudyError::Spec)?,
            sampler: SamplerName::INDEPENDENT,
            spp: m.spp,
            seed: rng::key(spec.seed, "render-mitsuba", 0),
        });
    }
    Ok(out)
}

/// The scenes a study renders: at the spec's `res`, and at the `[mitsuba]` table's, loaded when
/// first needed.
pub(super) struct Worlds<'a> {
    spec: &'a Spec,
    desc: Option<SceneDesc>,
    study: Option<World>,
    mitsuba: Option<World>,
}

impl<'a> Worlds<'a> {
    pub fn new(spec: &'a Spec) -> Worlds<'a> {
        Worlds {
            spec,
            desc: None,
            study: None,
            mitsuba: None,
        }
    }

    /// The parsed scene at the spec's film size, its film checked.
    pub fn desc(&mut self) -> Result<&SceneDesc, StudyError> {
        if self.desc.is_none() {
            let spec = self.spec;
            let desc = SceneDesc::load(&spec.scene, &[("res".into(), spec.res.to_string())])?;
            // A scene whose film ignores `$res` brings its own size.
            spec.check_film(desc.film.width, desc.film.height)
                .map_err(|e| StudyError::Spec(format!("{}: {e}", spec.scene.display())))?;
            self.desc = Some(desc);
        }
        Ok(self.desc.as_ref().expect("just loaded"))
    }

    /// The scene at the spec's film size, ready to render (an emitter required for direct
    /// light).
    pub fn study(&mut self) -> Result<&World, StudyError> {
        if self.study.is_none() {
            let planted = self.spec.planted_bug().map_err(StudyError::Spec)?;
            let world = World::with_planted(self.desc()?, planted);
            if self.spec.integrator == crate::render::integrator::IntegratorName::Direct {
                world.require_emitter(&self.spec.scene)?;
            }
            self.study = Some(world);
        }
        Ok(self.study.as_ref().expect("just loaded"))
    }

    /// The scene `job` is rendered in.
    pub fn of(&mut self, job: &Job) -> Result<&World, StudyError> {
        match (job.role, &self.spec.mitsuba) {
            (Role::Mitsuba, Some(m)) => {
                if self.mitsuba.is_none() {
                    let desc =
                        SceneDesc::load(&self.spec.scene, &[("res".into(), m.res.to_string())])?;
                    let planted = self.spec.planted_bug().map_err(StudyError::Spec)?;
                    self.mitsuba = Some(World::with_planted(&desc, planted));
                }
                Ok(self.mitsuba.as_ref().expect("just loaded"))
            }
            _ => self.study(),
        }
    }
}

/// Render the blocks `blocks` of `job` in `world`.
pub(super) fn render(
    world: &World,
    job: &Job,
    blocks: Range<u32>,
) -> Result<RenderBlocks, StudyError> {
    let s = job
        .sampler
        .build(job.spp, job.seed)
        .map_err(|e| StudyError::Spec(format!("field 'samplers': {e}")))?;
    Ok(integrator::render_blocks(
        world,
        &job.integrator,
        &s,
        blocks,
        &RenderOptions::default(),
    ))
}

/// Where the study's images come from: rendered when asked for, or merged from shards (each
/// job's image, taken once); the scenes are loaded only when needed.
pub(super) struct Source<'a> {
    pub worlds: Worlds<'a>,
    pub merged: Option<BTreeMap<usize, RenderOutput>>,
}

impl Source<'_> {
    /// The image of job `i` of `jobs`.
    pub fn image(&mut self, jobs: &[Job], i: usize) -> Result<RenderOutput, StudyError> {
        match &mut self.merged {
            None => {
                let job = &jobs[i];
                let world = self.worlds.of(job)?;
                let blocks = render(world, job, 0..job.units() as u32)?;
                blocks.finish().map_err(StudyError::Spec)
            }
            Some(images) => images.remove(&i).ok_or_else(|| {
                StudyError::Spec(format!("the shards hold no image {i} ({:?})", jobs[i].role))
            }),
        }
    }
}
