//! The samplers a convergence study runs: how to build the N-point set of a sampler randomised by
//! a seed (with strata chosen per N), and custom ones for tests of the gate.

use super::spec::SamplerEntry;
use crate::sampler::{Sampler, SamplerKind, SamplerSpec, square_strata};
use crate::study::SpecError;
use glam::UVec2;

/// Builds the N-point set of a sampler randomised by a seed.
type MakeSet = Box<dyn Fn(u64, u64) -> Result<Box<dyn SampleSet>, SpecError> + Send + Sync>;

/// A sampler the study can run: how to build an N-point set randomised by a seed.
pub struct StudySampler {
    /// Id in reports.
    pub id: String,
    /// What the expected rates are looked up by.
    pub kind: SamplerKind,
    make: MakeSet,
}

/// Object-safe view of a sampler for the study: fill a point set.
pub trait SampleSet: Send + Sync {
    /// Write `n` points of `dims` dimensions for replicate `r` into `out` (`n * dims` values).
    fn fill_set(&mut self, replicate: u32, dims: u32, out: &mut [f64]);
    /// A copy (each worker thread fills from its own).
    fn box_clone(&self) -> Box<dyn SampleSet>;
}

impl<S: Sampler + 'static> SampleSet for S {
    fn fill_set(&mut self, replicate: u32, dims: u32, out: &mut [f64]) {
        self.fill(UVec2::new(replicate, 0), 0, dims, out);
    }
    fn box_clone(&self) -> Box<dyn SampleSet> {
        Box::new(self.clone())
    }
}

impl StudySampler {
    /// From a parsed spec entry.
    pub fn from_entry(entry: &SamplerEntry) -> StudySampler {
        let kind = entry.kind();
        let fixed_strata = entry.spec().strata;
        let stratified = matches!(
            kind,
            SamplerKind::Stratified { .. } | SamplerKind::Grid { .. } | SamplerKind::Cmj { .. }
        );
        StudySampler {
            id: kind.id(),
            kind,
            make: Box::new(move |n, seed| {
                let k = match (stratified, fixed_strata, kind) {
                    (true, None, SamplerKind::Stratified { .. }) => SamplerKind::Stratified {
                        strata: Some(square_strata(n)),
                    },
                    (true, None, SamplerKind::Grid { .. }) => SamplerKind::Grid {
                        strata: Some(square_strata(n)),
                    },
                    (true, None, SamplerKind::Cmj { .. }) => SamplerKind::Cmj {
                        strata: Some(square_strata(n)),
                    },
                    _ => kind,
                };
                let s = k.build(n, seed).map_err(|e| {
                    SpecError::field("n", n, "valid for every sampler").with_hint(e)
                })?;
                Ok(Box::new(s) as Box<dyn SampleSet>)
            }),
        }
    }

    /// From a spec entry as written (the error names the field `samplers`).
    pub fn from_spec(spec: &SamplerSpec) -> Result<StudySampler, SpecError> {
        SamplerEntry::new(spec.clone()).map(|e| StudySampler::from_entry(&e))
    }

    /// A custom sampler (tests use this for deliberately broken ones): `kind` selects the bands.
    pub fn custom<S: Sampler + 'static>(
        id: &str,
        kind: SamplerKind,
        make: impl Fn(u64, u64) -> S + Send + Sync + 'static,
    ) -> StudySampler {
        StudySampler {
            id: id.into(),
            kind,
            make: Box::new(move |n, seed| Ok(Box::new(make(n, seed)) as Box<dyn SampleSet>)),
        }
    }

    /// The N-point set randomised by `seed`.
    pub(super) fn build(&self, n: u64, seed: u64) -> Result<Box<dyn SampleSet>, SpecError> {
        (self.make)(n, seed)
    }

    /// Whether replicates are meant to be different randomisations (everything but the regular
    /// grid and unrandomised Halton and Sobol).
    pub(super) fn randomized(&self) -> bool {
        use crate::sampler::{HaltonRandomize, SobolRandomize};
        !matches!(
            self.kind,
            SamplerKind::Grid { .. }
                | SamplerKind::Halton {
                    randomize: HaltonRandomize::None
                }
                | SamplerKind::Sobol {
                    randomize: SobolRandomize::None
                }
        )
    }

    /// Sobol and PMJ02 fits use powers of two only (between them a net is incomplete).
    pub(super) fn is_sobol(&self) -> bool {
        matches!(self.kind, SamplerKind::Sobol { .. } | SamplerKind::Pmj02)
    }
}
