//! The integrands of a convergence study: one enum over the families of
//! [`super::integrands`] (square, disk estimator, hemisphere estimator, high-dimensional), each a
//! function of a point of [0, 1)^d with a closed-form integral, with the ids specs and reports use.

use super::integrands::{
    DISK, DiskEstimator, Hemisphere, HemisphereSampling, HighDim, SQUARE, Smoothness, Square,
    SquareInstance, disk_integral,
};
use glam::DVec2;
use serde::Serialize;

/// An integrand of a study: a function of a point of [0, 1)^d with a known integral. Estimators
/// through a warp (`f(T(u)) / p(T(u))`) are integrands of `u` like any other.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "family")]
pub enum Integrand {
    /// Over the unit square.
    Square {
        /// Which one.
        f: Square,
    },
    /// The lecture's disk integral through a disk warp.
    Disk {
        /// Which estimator.
        estimator: DiskEstimator,
    },
    /// A hemisphere integral with uniform or cosine-weighted directions.
    Hemisphere {
        /// Which integrand.
        f: Hemisphere,
        /// Direction sampling.
        sampling: HemisphereSampling,
    },
    /// A smooth integrand in 6-8 dimensions.
    HighDim {
        /// Which one.
        f: HighDim,
    },
}

/// One replicate's instance of an integrand (families draw their parameters per replicate).
#[derive(Debug, Clone, Copy)]
pub enum Instance {
    /// A square integrand with this replicate's parameters.
    Square(SquareInstance),
    /// A disk estimator.
    Disk(DiskEstimator),
    /// A hemisphere integrand and its direction sampling.
    Hemisphere(Hemisphere, HemisphereSampling),
    /// A high-dimensional integrand.
    HighDim(HighDim),
}

impl Instance {
    /// The estimate from one point `x` (of the integrand's dimensions).
    #[inline]
    pub fn eval(&self, x: &[f64]) -> f64 {
        match self {
            Instance::Square(s) => s.eval(DVec2::new(x[0], x[1])),
            Instance::Disk(e) => e.eval(DVec2::new(x[0], x[1])),
            Instance::Hemisphere(h, s) => h.estimate(*s, DVec2::new(x[0], x[1])),
            Instance::HighDim(h) => h.eval(x),
        }
    }

    /// The exact integral.
    pub fn integral(&self) -> f64 {
        match self {
            Instance::Square(s) => s.integral(),
            Instance::Disk(_) => disk_integral(),
            Instance::Hemisphere(h, _) => h.integral(),
            Instance::HighDim(h) => h.integral(),
        }
    }
}

impl Integrand {
    /// Id used in specs and reports, e.g. `gaussian`, `disk/concentric`, `hemisphere/cos_over_pi/cosine`.
    pub fn id(&self) -> String {
        match self {
            Integrand::Square { f } => f.id().to_string(),
            Integrand::Disk { estimator } => format!("disk/{}", estimator.id()),
            Integrand::Hemisphere { f, sampling } => format!(
                "hemisphere/{}/{}",
                f.id(),
                match sampling {
                    HemisphereSampling::Uniform => "uniform",
                    HemisphereSampling::Cosine => "cosine",
                }
            ),
            Integrand::HighDim { f } => f.id().to_string(),
        }
    }

    /// True for the estimator that is wrong on purpose (naive polar samples weighted as uniform):
    /// the study must detect its bias.
    pub fn biased_by_design(&self) -> bool {
        matches!(
            self,
            Integrand::Disk {
                estimator: DiskEstimator::NaivePolarClaimedUniform
            }
        )
    }

    /// True for the lecture's warped estimators (disk and hemisphere), whose structure as functions
    /// of the sample point (often one coordinate only) sets rates no 2D table predicts; only the
    /// independent sampler's N^-1/2 is held for them.
    pub fn structured(&self) -> bool {
        matches!(self, Integrand::Disk { .. } | Integrand::Hemisphere { .. })
    }

    /// Dimensions of the point set it needs.
    pub fn dims(&self) -> usize {
        match self {
            Integrand::HighDim { f } => f.dims(),
            _ => 2,
        }
    }

    /// Smooth or discontinuous as a function of the sample point (this sets the expected rates).
    pub fn smoothness(&self) -> Smoothness {
        match self {
            Integrand::Square { f } => f.smoothness(),
            Integrand::Disk { estimator } => match estimator {
                DiskEstimator::SquareRejection => Smoothness::Discontinuous,
                _ => Smoothness::Smooth,
            },
            Integrand::Hemisphere { f, .. } => match f {
                Hemisphere::OccludedCosine { .. } => Smoothness::Discontinuous,
                _ => Smoothness::Smooth,
            },
            Integrand::HighDim { .. } => Smoothness::Smooth,
        }
    }

    /// Replicate `replicate`'s instance (the random families draw their parameters from `seed`
    /// and the replicate).
    pub fn instance(&self, seed: u64, replicate: u64) -> Instance {
        match *self {
            Integrand::Square { f } => Instance::Square(f.instance(seed, replicate)),
            Integrand::Disk { estimator } => Instance::Disk(estimator),
            Integrand::Hemisphere { f, sampling } => Instance::Hemisphere(f, sampling),
            Integrand::HighDim { f } => Instance::HighDim(f),
        }
    }

    /// Parse an id (see [`Integrand::id`]); the hemisphere ids accept `cos_over_pi`, `cos^N` and
    /// `occluded_cosine` (occluder half-angle 0.6 rad).
    pub fn parse(id: &str) -> Option<Integrand> {
        if let Some(f) = SQUARE.iter().find(|s| s.id() == id) {
            return Some(Integrand::Square { f: *f });
        }
        if let Some(e) = id.strip_prefix("disk/") {
            return DISK
                .iter()
                .find(|d| d.id() == e)
                .map(|d| Integrand::Disk { estimator: *d });
        }
        if let Some(rest) = id.strip_prefix("hemisphere/") {
            let (name, sampling) = rest.rsplit_once('/')?;
            let sampling = match sampling {
                "uniform" => HemisphereSampling::Uniform,
                "cosine" => HemisphereSampling::Cosine,
                _ => return None,
            };
            let f = match name {
                "cos_over_pi" => Hemisphere::CosineOverPi,
                "occluded_cosine" => Hemisphere::OccludedCosine {
                    theta_occluder: 0.6,
                },
                n => Hemisphere::CosinePower {
                    n: n.strip_prefix("cos^")?.parse().ok()?,
                },
            };
            return Some(Integrand::Hemisphere { f, sampling });
        }
        [HighDim::Exponential6, HighDim::Oscillatory8]
            .into_iter()
            .find(|h| h.id() == id)
            .map(|f| Integrand::HighDim { f })
    }
}

/// Every known integrand id, for error messages.
pub fn integrand_ids() -> Vec<String> {
    let mut v: Vec<String> = SQUARE.iter().map(|s| s.id().to_string()).collect();
    v.extend(DISK.iter().map(|d| format!("disk/{}", d.id())));
    for f in ["cos_over_pi", "cos^N", "occluded_cosine"] {
        for s in ["uniform", "cosine"] {
            v.push(format!("hemisphere/{f}/{s}"));
        }
    }
    v.push(HighDim::Exponential6.id().into());
    v.push(HighDim::Oscillatory8.id().into());
    v
}
