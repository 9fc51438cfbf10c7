//! Piecewise-constant distributions in 1D and 2D, sampled by inverting their CDFs: the lecture's
//! marginal/conditional method (slides 29-31), as used for environment maps.

use super::{PlanarPiece, Support, Warp, WarpError};
use glam::DVec2;

/// A piecewise-constant density on [0, 1] with `n` equal bins of non-negative weights `func`:
/// `p(x) = func[floor(n x)] / I` with `I = (1/n) sum func`. Sampled by inverting the piecewise-linear
/// CDF. Reference: PBRT 4th ed. §A.4.5 (`PiecewiseConstant1D`).
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseConstant1D {
    func: Vec<f64>,
    cdf: Vec<f64>,
    integral: f64,
}

impl PiecewiseConstant1D {
    /// Build from weights (finite, >= 0, at least one). A zero sum is allowed and gives the uniform
    /// CDF (such a row of a 2D distribution is never selected by its marginal).
    pub fn new(func: &[f64]) -> Result<PiecewiseConstant1D, WarpError> {
        if func.is_empty() || func.iter().any(|f| !f.is_finite() || *f < 0.0) {
            return Err(WarpError::param(
                "piecewise_constant_1d",
                "weights",
                format!("{} values", func.len()),
                "a non-empty list of finite values >= 0",
            ));
        }
        let n = func.len();
        let mut cdf = Vec::with_capacity(n + 1);
        cdf.push(0.0);
        for (i, f) in func.iter().enumerate() {
            cdf.push(cdf[i] + f / n as f64);
        }
        let integral = cdf[n];
        if integral > 0.0 {
            for c in cdf.iter_mut() {
                *c /= integral;
            }
        } else {
            for (i, c) in cdf.iter_mut().enumerate() {
                *c = i as f64 / n as f64;
            }
        }
        cdf[n] = 1.0;
        Ok(PiecewiseConstant1D {
            func: func.to_vec(),
            cdf,
            integral,
        })
    }

    /// Number of bins.
    pub fn len(&self) -> usize {
        self.func.len()
    }

    /// Always false (construction needs one bin).
    pub fn is_empty(&self) -> bool {
        self.func.is_empty()
    }

    /// `(1/n) sum func`.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// The weights.
    pub fn func(&self) -> &[f64] {
        &self.func
    }

    /// Sample: returns `x` in [0, 1) and its bin.
    #[inline]
    pub fn sample(&self, u: f64) -> (f64, usize) {
        let n = self.func.len();
        // Last bin whose CDF start is <= u (zero-weight bins have zero width and are skipped).
        let o = (self.cdf.partition_point(|&c| c <= u).saturating_sub(1)).min(n - 1);
        let width = self.cdf[o + 1] - self.cdf[o];
        let du = if width > 0.0 {
            (u - self.cdf[o]) / width
        } else {
            0.0
        };
        (
            ((o as f64 + du) / n as f64).min(1.0 - f64::EPSILON / 2.0),
            o,
        )
    }

    /// Density at `x`.
    #[inline]
    pub fn pdf(&self, x: f64) -> f64 {
        if !(0.0..=1.0).contains(&x) || self.integral == 0.0 {
            return 0.0;
        }
        self.func[self.bin(x)] / self.integral
    }

    /// Bin of `x` (clamped).
    #[inline]
    pub fn bin(&self, x: f64) -> usize {
        ((x * self.func.len() as f64) as usize).min(self.func.len() - 1)
    }

    /// The CDF at `x`: the inverse of [`PiecewiseConstant1D::sample`].
    #[inline]
    pub fn invert(&self, x: f64) -> f64 {
        let n = self.func.len() as f64;
        let o = self.bin(x);
        self.cdf[o] + (x * n - o as f64) * (self.cdf[o + 1] - self.cdf[o])
    }
}

/// A piecewise-constant density on [0, 1]^2 (id `piecewise_constant_2d`) from an `nu x nv` grid of
/// weights (row-major, row = v): `p(u, v) = f(u, v) / I`.
///
/// Sampled by the marginal/conditional method: `v` from the marginal `p(v) = int p(u, v) du`
/// (piecewise constant over rows), then `u` from the conditional `p(u | v) = p(u, v) / p(v)` of
/// that row; the Jacobian is triangular, so the density is the product `p(v) p(u | v) = p(u, v)`.
/// Measure area. Reference: lecture slides 29-31; PBRT 4th ed. §A.5.5 (`PiecewiseConstant2D`).
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseConstant2D {
    nu: usize,
    nv: usize,
    conditional: Vec<PiecewiseConstant1D>,
    marginal: PiecewiseConstant1D,
}

impl PiecewiseConstant2D {
    /// Build from `nu * nv` weights, row-major with `nu` values per row.
    pub fn new(weights: &[f64], nu: usize, nv: usize) -> Result<PiecewiseConstant2D, WarpError> {
        if nu == 0 || nv == 0 || weights.len() != nu * nv {
            return Err(WarpError::param(
                "piecewise_constant_2d",
                "weights",
                format!("{} values for {nu} x {nv}", weights.len()),
                "exactly nu * nv values",
            ));
        }
        let conditional = weights
            .chunks(nu)
            .map(PiecewiseConstant1D::new)
            .collect::<Result<Vec<_>, _>>()?;
        let row_integrals: Vec<f64> = conditional.iter().map(|c| c.integral()).collect();
        let marginal = PiecewiseConstant1D::new(&row_integrals)?;
        if marginal.integral() <= 0.0 {
            return Err(WarpError::param(
                "piecewise_constant_2d",
                "weights",
                "all zero",
                "at least one positive weight",
            ));
        }
        Ok(PiecewiseConstant2D {
            nu,
            nv,
            conditional,
            marginal,
        })
    }

    /// Assemble from parts (used by the planted bug whose marginal is computed over the wrong axis).
    pub(crate) fn from_parts(
        nu: usize,
        nv: usize,
        conditional: Vec<PiecewiseConstant1D>,
        marginal: PiecewiseConstant1D,
    ) -> Self {
        PiecewiseConstant2D {
            nu,
            nv,
            conditional,
            marginal,
        }
    }

    /// Grid size (nu, nv).
    pub fn size(&self) -> (usize, usize) {
        (self.nu, self.nv)
    }

    /// Integral of the weight function over the square.
    pub fn integral(&self) -> f64 {
        self.marginal.integral()
    }

    /// Weight of cell (iu, iv).
    pub fn weight(&self, iu: usize, iv: usize) -> f64 {
        self.conditional[iv].func()[iu]
    }

    /// Sample a point.
    #[inline]
    pub fn sample(&self, u: DVec2) -> DVec2 {
        let (v, row) = self.marginal.sample(u.y);
        let (x, _) = self.conditional[row].sample(u.x);
        DVec2::new(x, v)
    }

    /// Density (the true normalised weight function, independent of how it is sampled).
    #[inline]
    pub fn pdf(&self, p: DVec2) -> f64 {
        if !(0.0..=1.0).contains(&p.x) || !(0.0..=1.0).contains(&p.y) {
            return 0.0;
        }
        let iv = ((p.y * self.nv as f64) as usize).min(self.nv - 1);
        let iu = ((p.x * self.nu as f64) as usize).min(self.nu - 1);
        self.weight(iu, iv) / self.integral()
    }

    /// Inverse: `(F_{u|v}(u), F_v(v))`.
    #[inline]
    pub fn invert(&self, p: DVec2) -> DVec2 {
        let row = self.marginal.bin(p.y);
        DVec2::new(self.conditional[row].invert(p.x), self.marginal.invert(p.y))
    }
}

impl Warp for PiecewiseConstant2D {
    type Point = DVec2;
    fn name(&self) -> String {
        format!("piecewise_constant_2d({}x{})", self.nu, self.nv)
    }
    fn sample(&self, u: DVec2) -> DVec2 {
        PiecewiseConstant2D::sample(self, u)
    }
    fn pdf(&self, p: DVec2) -> f64 {
        PiecewiseConstant2D::pdf(self, p)
    }
    fn inverse(&self, p: DVec2) -> Option<DVec2> {
        Some(self.invert(p))
    }
    fn support(&self) -> Support {
        Support::Plane(vec![PlanarPiece::Grid {
            min: DVec2::ZERO,
            max: DVec2::ONE,
            nx: self.nu as u32,
            ny: self.nv as u32,
        }])
    }
    fn bounds(&self) -> (DVec2, DVec2) {
        (DVec2::ZERO, DVec2::ONE)
    }
}

/// [`Warp`] for a 1D piecewise-constant distribution on [0, 1] (id `piecewise_constant_1d`).
impl Warp for PiecewiseConstant1D {
    type Point = f64;
    fn name(&self) -> String {
        format!("piecewise_constant_1d({})", self.func.len())
    }
    fn sample(&self, u: DVec2) -> f64 {
        PiecewiseConstant1D::sample(self, u.x).0
    }
    fn pdf(&self, x: f64) -> f64 {
        PiecewiseConstant1D::pdf(self, x)
    }
    fn inverse(&self, x: f64) -> Option<DVec2> {
        Some(DVec2::new(self.invert(x), 0.5))
    }
    fn support(&self) -> Support {
        let n = self.func.len();
        Support::Line(
            (0..n)
                .map(|i| [i as f64 / n as f64, (i + 1) as f64 / n as f64])
                .collect(),
        )
    }
}

/// A deterministic environment-map-like weight grid (`nu x nv`, row-major, row = v): a sky gradient,
/// a bright sun and a black ground below v = 7/8. Asymmetric in u and v on purpose, so that
/// transposition bugs show. Used by the test suite.
pub fn environment_weights(nu: usize, nv: usize) -> Vec<f64> {
    let mut w = Vec::with_capacity(nu * nv);
    for iv in 0..nv {
        for iu in 0..nu {
            let (x, y) = ((iu as f64 + 0.5) / nu as f64, (iv as f64 + 0.5) / nv as f64);
            let sky = 0.05
                + 0.5
                    * (std::f64::consts::PI * y).sin()
                    * (1.0 + 0.5 * (std::f64::consts::TAU * x).cos());
            let sun = 8.0 * (-((x - 0.7).powi(2) + (y - 0.3).powi(2)) / 0.005).exp();
            w.push(if y > 0.875 { 0.0 } else { sky + sun });
        }
    }
    w
}
