//! A two-lobe mixture chosen by the lobe uniform.

use super::{Bsdf, BsdfSample, Lobes};
use crate::support::{SphericalPiece, Support};
use glam::{DVec2, DVec3};

/// The mixture `f = w f_a + (1 - w) f_b` of two BSDFs (id `mixture`), sampled by choosing lobe
/// `a` when `u_lobe < w` (then `u_lobe / w` is again uniform and goes on to the lobe) and `b`
/// otherwise (`(u_lobe - w) / (1 - w)`): three uniforms in all.
///
/// The density of the sampled `wo` is the mixture of the lobes' densities, whichever lobe drew
/// it: `pdf = w pdf_a + (1 - w) pdf_b` (the "one-sample model", Veach's thesis §9.2.4), and the
/// weight `f |cos theta_o| / pdf` uses the whole `f`. A lobe that returns no sample makes the
/// mixture return none, so the density integrates to `w A_a + (1 - w) A_b` with `A_x` the
/// lobes' integrals. Reciprocal and lossless when both lobes are; the albedo is `w a_a + (1 -
/// w) a_b`.
pub struct Mixture {
    /// Lobe chosen with probability `weight`.
    pub a: Box<dyn Bsdf>,
    /// Lobe chosen with probability `1 - weight`.
    pub b: Box<dyn Bsdf>,
    /// Probability of lobe `a`, in (0, 1).
    pub weight: f64,
}

impl Mixture {
    /// Validated constructor: `weight` in (0, 1).
    pub fn new(a: Box<dyn Bsdf>, b: Box<dyn Bsdf>, weight: f64) -> Result<Mixture, String> {
        if !(weight > 0.0 && weight < 1.0) {
            return Err(format!("mixture: weight {weight} must be in (0, 1)"));
        }
        Ok(Mixture { a, b, weight })
    }
}

impl Bsdf for Mixture {
    fn name(&self) -> String {
        format!(
            "mixture({} x {}, {} x {})",
            self.weight,
            self.a.name(),
            1.0 - self.weight,
            self.b.name()
        )
    }
    fn sample(&self, wi: DVec3, u_lobe: f64, u: DVec2) -> Option<BsdfSample> {
        let w = self.weight;
        let (s, pdf) = if u_lobe < w {
            let s = self.a.sample(wi, u_lobe / w, u)?;
            (s, w * s.pdf + (1.0 - w) * self.b.pdf(wi, s.wo))
        } else {
            let s = self.b.sample(wi, (u_lobe - w) / (1.0 - w), u)?;
            (s, w * self.a.pdf(wi, s.wo) + (1.0 - w) * s.pdf)
        };
        Some(BsdfSample {
            wo: s.wo,
            pdf,
            weight: self.eval(wi, s.wo) * s.wo.z.abs() / pdf,
        })
    }
    fn eval(&self, wi: DVec3, wo: DVec3) -> f64 {
        self.weight * self.a.eval(wi, wo) + (1.0 - self.weight) * self.b.eval(wi, wo)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3) -> f64 {
        self.weight * self.a.pdf(wi, wo) + (1.0 - self.weight) * self.b.pdf(wi, wo)
    }
    fn lobes(&self) -> Lobes {
        let (a, b) = (self.a.lobes(), self.b.lobes());
        Lobes {
            reflection: a.reflection || b.reflection,
            transmission: a.transmission || b.transmission,
        }
    }
    fn reciprocal(&self) -> bool {
        self.a.reciprocal() && self.b.reciprocal()
    }
    fn lossless(&self) -> bool {
        self.a.lossless() && self.b.lossless()
    }
    fn ior(&self, w: DVec3) -> f64 {
        self.a.ior(w)
    }
    /// The union of the lobes' supports, as disjoint bands cut wherever either lobe's bands end.
    fn support(&self, wi: DVec3) -> Support {
        union_of_bands(&self.a.support(wi), &self.b.support(wi))
    }
}

/// The union of two supports made of z-bands, as disjoint bands (a band covered by both would be
/// integrated twice); anything else gives the whole sphere cut at the horizon.
pub fn union_of_bands(a: &Support, b: &Support) -> Support {
    let mut bands = Vec::new();
    for s in [a, b] {
        let Support::Sphere(pieces) = s else {
            return fallback();
        };
        for p in pieces {
            match p {
                SphericalPiece::Band { z0, z1 } => bands.push((*z0, *z1)),
                SphericalPiece::Polygon { .. } | SphericalPiece::LatLong { .. } => {
                    return fallback();
                }
            }
        }
    }
    let mut cuts: Vec<f64> = bands.iter().flat_map(|&(a, b)| [a, b]).collect();
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let pieces = cuts
        .windows(2)
        .filter(|w| {
            let mid = 0.5 * (w[0] + w[1]);
            bands.iter().any(|&(a, b)| a <= mid && mid <= b)
        })
        .map(|w| SphericalPiece::Band { z0: w[0], z1: w[1] })
        .collect();
    Support::Sphere(pieces)
}

fn fallback() -> Support {
    Support::Sphere(vec![
        SphericalPiece::Band { z0: -1.0, z1: 0.0 },
        SphericalPiece::Band { z0: 0.0, z1: 1.0 },
    ])
}
