//! Whether two independent estimates of one image agree, as a family of tests with a stated
//! false-alarm rate: per-pixel z-scores on luminance against the Student-t reference their
//! estimated variances imply, a global bias, a regional (per-tile) chi-square, an outlier count and
//! the image means per channel.
//!
//! The model. Pixel `i` of image a is the mean of `spp` samples; its luminance
//! `Y = 0.2126 R + 0.7152 G + 0.0722 B` ([`luminance`]) has variance `v_a` estimated from the
//! samples' own luminances (so the channels' covariance is in it) with `nu_a` degrees of freedom
//! (`spp - 1` for independent samples; `R - 1` for a reference that is the spread of `R` renders).
//! The other image b either has its own estimate `v_b` (`nu_b` degrees of freedom) or, like
//! Mitsuba's EXR, none: then its variance is taken as ours times a known factor (the spp ratio,
//! the same estimator), so `v_a + v_b = (1 + c) v_a` has exactly `nu_a` degrees of freedom. With
//! two estimates, Welch-Satterthwaite gives `nu = (v_a + v_b)^2 / (v_a^2 / nu_a + v_b^2 / nu_b)`.
//! Then `z = (Y_a - Y_b) / sqrt(v_a + v_b)` is Student-t with `nu` degrees of freedom for Gaussian
//! pixel means, so `E[z^2] = nu / (nu - 2)` and `Var(z^2) = 2 nu^2 (nu - 1) / ((nu - 2)^2 (nu - 4))`
//! (`nu > 4`): computed per pixel, not assumed to be 1 and 2. (For heavy-tailed samples the sample
//! variance is noisier than a Gaussian's, which the t reference does not model; at thousands of spp
//! the difference is below the gates' resolution, see the Cornell check.) One z per pixel: a grey
//! image is not counted three times. Pixels whose own variance is zero (every sample equal) have no
//! z and are checked against a tolerance instead.
//!
//! The gates, each at level `alpha_g = 1 - (1 - alpha)^(1/5)` so that the five together have the
//! family-wise false-alarm rate `alpha` ([`FAMILY_ALPHA`] = 1e-3 per image check; Sidak, exact for
//! independent gates and conservative here, where they are positively dependent):
//! - (a) `mean z^2`, two-sided, against the scaled chi-square `g chi^2_h` matching the mean and
//!   variance of `sum z^2` (Satterthwaite): a variance estimate that is off, or noise not like noise;
//! - (b) the global bias `sum (Y_a - Y_b) / sqrt(sum (v_a + v_b))`, two-sided normal (not the
//!   sum of z, whose mean is not zero for skewed samples);
//! - (c) per tile of an 8 x 8 grid of tiles: `sum z^2` over the tile (upper tail, scaled chi-square)
//!   and its bias `sum (Y_a - Y_b) / sqrt(sum (v_a + v_b))` (two-sided normal), Sidak over the `2 T` tests, so that
//!   a bias in one region fails even when it is diluted over the image; the reason names the tile;
//! - (d) the count of pixels with `|z| > 4` against Poisson with mean `sum P(|t_nu| > 4)` (upper
//!   tail): a few pixels far off (a missing triangle) that (a) would average away;
//! - (e) the image mean of each channel, `(mean_a - mean_b) / sqrt(sum (v_a + v_b) / n^2)`,
//!   two-sided normal (its degrees of freedom are those of thousands of pixels), Sidak over the
//!   three channels: a colour shift that keeps the luminance. This replaces the former fixed 0.5 %
//!   bound on the relative mean difference, which was a coin toss at low spp and blind at high spp.
//!
//! Not a statistical test: the pixels with zero own variance must agree to within
//! [`ZERO_VARIANCE_TOLERANCE`] (they are deterministic in ours; the reference's noise there is its
//! own, at most a few percent of the value at the spp ratios used).

use super::film::Image;
use super::integrator::blocks::luminance;
use crate::stats::chi2::sidak;
use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF, DiscreteCDF, Normal, Poisson, StudentsT};

/// Family-wise false-alarm rate of one image check (all five gates together).
pub const FAMILY_ALPHA: f64 = 1e-3;
/// Number of gates sharing [`FAMILY_ALPHA`].
pub const GATES: usize = 5;
/// Tiles across and down (fewer when the image is narrower).
pub const TILES: u32 = 8;
/// |z| beyond which a pixel counts as an outlier (gate d).
pub const OUTLIER_Z: f64 = 4.0;
/// Largest `|a - b|` (any channel) allowed at pixels whose own variance is zero.
pub const ZERO_VARIANCE_TOLERANCE: f64 = 0.02;
/// Relative round-off floor added to the variance: f32 accumulation over many samples (Mitsuba's
/// films are f32) differs from an f64 sum by ~1e-6 relative.
pub const AGREEMENT_REL_FLOOR: f64 = 1e-5;
/// Absolute floor (f32 round-off of values near zero).
pub const AGREEMENT_ABS_FLOOR: f64 = 1e-6;

/// One estimate of an image: the per-pixel means, the variances of those means (per channel and of
/// the luminance, row-major) and the degrees of freedom of the variance estimates.
#[derive(Debug, Clone, Copy)]
pub struct Estimate<'a> {
    /// Pixel means.
    pub image: &'a Image,
    /// Variance of each channel of each pixel mean.
    pub variance: &'a Image,
    /// Variance of each pixel's mean luminance.
    pub luminance_variance: &'a [f64],
    /// Degrees of freedom of every variance estimate (`spp - 1` for independent samples).
    pub dof: f64,
}

/// The image compared with ours, and where its variance comes from.
#[derive(Debug, Clone, Copy)]
pub enum Other<'a> {
    /// An independent estimate with its own variances.
    Own(Estimate<'a>),
    /// An image without variances (e.g. Mitsuba's EXR) made by the same estimator: its variances
    /// are ours times `factor` (our spp over its spp), so they add no degrees of freedom.
    Scaled {
        /// The image.
        image: &'a Image,
        /// Its variance over ours.
        factor: f64,
    },
}

impl<'a> Other<'a> {
    fn image(&self) -> &'a Image {
        match self {
            Other::Own(e) => e.image,
            Other::Scaled { image, .. } => image,
        }
    }
}

/// One tile's running sums (gate c): pixels with a z, `sum z^2`, `sum E[z^2]`, `sum Var(z^2)`,
/// `sum (Y_a - Y_b)` and `sum (v_a + v_b)`.
#[derive(Debug, Clone, Copy, Default)]
struct TileSums {
    n: usize,
    z2: f64,
    e: f64,
    v: f64,
    d: f64,
    var: f64,
}

/// The statistics of one tile (gate c).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TileStat {
    /// Tile column and row in the grid.
    pub tile: [u32; 2],
    /// Its pixels: `x0, x1, y0, y1` (half-open).
    pub pixels: [u32; 4],
    /// Pixels with a z-score in it.
    pub n: usize,
    /// `sum z^2` over the tile.
    pub z2_sum: f64,
    /// Its expectation `sum nu / (nu - 2)`.
    pub z2_expected: f64,
    /// Upper-tail p-value of `z2_sum` (scaled chi-square).
    pub z2_p: f64,
    /// `sum (Y_a - Y_b) / sqrt(sum (v_a + v_b))` over the tile.
    pub bias_z: f64,
    /// Its two-sided normal p-value.
    pub bias_p: f64,
}

impl TileStat {
    /// The smaller of its two p-values.
    pub fn p(&self) -> f64 {
        self.z2_p.min(self.bias_p)
    }
}

/// How two independent estimates of one image agree (see the module documentation for the model
/// and the gates).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Agreement {
    /// Family-wise false-alarm rate of the check.
    pub alpha: f64,
    /// Level of each of the five gates.
    pub gate_alpha: f64,
    /// Pixels with a z-score (positive own variance).
    pub n: usize,
    /// Smallest and largest degrees of freedom of a pixel's z.
    pub dof: [f64; 2],
    /// Pixels with at most 4 degrees of freedom (no finite `Var(z^2)`: the check cannot judge).
    pub low_dof_pixels: usize,
    /// Per-channel mean of image a.
    pub mean_a: [f64; 3],
    /// Per-channel mean of image b.
    pub mean_b: [f64; 3],
    /// Per-channel `mean_a / mean_b - 1`.
    pub mean_rel_diff: [f64; 3],
    /// Per-channel image-mean difference in units of its standard error (gate e).
    pub mean_z: [f64; 3],
    /// Bound on `|mean_z|`.
    pub mean_z_bound: f64,
    /// Mean of z.
    pub z_mean: f64,
    /// `sum (Y_a - Y_b) / sqrt(sum (v_a + v_b))`, the global bias in units of its null sd (gate b).
    pub bias_z: f64,
    /// Bound on `|bias_z|`.
    pub bias_z_bound: f64,
    /// Mean of z^2 (gate a).
    pub z2_mean: f64,
    /// Its expectation under the t reference.
    pub z2_expected: f64,
    /// Its null standard deviation.
    pub z2_sd: f64,
    /// Its acceptance interval.
    pub z2_bounds: [f64; 2],
    /// Its two-sided p-value.
    pub z2_p: f64,
    /// Tiles across and down (gate c).
    pub tiles: [u32; 2],
    /// Level of each of the `2 T` tile tests.
    pub tile_alpha: f64,
    /// The tile with the smallest p-value.
    pub worst_tile: Option<TileStat>,
    /// Pixels with `|z| > 4` (gate d).
    pub outliers: usize,
    /// Their expected number under the t reference.
    pub outliers_expected: f64,
    /// `P(count >= outliers)` under Poisson(outliers_expected).
    pub outliers_p: f64,
    /// Median of |z| (information: 0.674 for Gaussian noise).
    pub median_abs_z: f64,
    /// Fraction with |z| > 3 (information: 0.0027 for Gaussian noise).
    pub frac_abs_z_gt_3: f64,
    /// Pixels left out because image a's own variance is zero.
    pub zero_variance_pixels: usize,
    /// Largest |a - b| (any channel) among them.
    pub zero_variance_max_abs_diff: f64,
}

/// `E[t^2]` and `Var(t^2)` of Student's t with `nu` degrees of freedom (`nu > 4`; the normal's
/// 1 and 2 for an infinite `nu`).
fn t2_moments(nu: f64) -> (f64, f64) {
    if nu.is_infinite() {
        return (1.0, 2.0);
    }
    let e = nu / (nu - 2.0);
    (
        e,
        2.0 * nu * nu * (nu - 1.0) / ((nu - 2.0) * (nu - 2.0) * (nu - 4.0)),
    )
}

/// `P(|t_nu| > x)`.
fn t_two_sided_tail(nu: f64, x: f64) -> f64 {
    let normal = Normal::standard();
    if nu.is_infinite() || nu > 1e7 {
        return 2.0 * normal.sf(x);
    }
    StudentsT::new(0.0, 1.0, nu).map_or(f64::NAN, |t| 2.0 * t.sf(x))
}

/// The scaled chi-square `g chi^2_h` with mean `m` and variance `v` (Satterthwaite).
fn scaled_chi2(m: f64, v: f64) -> Option<(f64, ChiSquared)> {
    let g = v / (2.0 * m);
    let h = 2.0 * m * m / v;
    ChiSquared::new(h).ok().map(|c| (g, c))
}

/// Two-sided normal p-value of `z`.
fn normal_p(z: f64) -> f64 {
    (2.0 * Normal::standard().sf(z.abs())).min(1.0)
}

/// Compare our estimate `a` with `b`. Panics if the images differ in size (callers check the
/// sizes of files against the scene first and name the file).
pub fn agreement(a: &Estimate, b: &Other) -> Agreement {
    let (ia, ib) = (a.image, b.image());
    assert_eq!((ia.width, ia.height), (ib.width, ib.height), "image sizes");
    let (w, h) = (ia.width, ia.height);
    let npix = ia.data.len();
    let gate_alpha = sidak(FAMILY_ALPHA, GATES);
    let (tx, ty) = (TILES.min(w).max(1), TILES.min(h).max(1));
    let ntiles = (tx * ty) as usize;
    let mut tiles = vec![TileSums::default(); ntiles];
    let (mut sum_d, mut sum_var) = (0.0, 0.0);
    let mut zs = Vec::with_capacity(npix);
    let (mut sum_e, mut sum_v, mut outliers_expected) = (0.0, 0.0, 0.0);
    let (mut dof_min, mut dof_max) = (f64::INFINITY, 0.0f64);
    let (mut low_dof, mut zv0, mut zmax0) = (0usize, 0usize, 0.0f64);
    let mut mean_var = glam::DVec3::ZERO;
    let mut tail_cache = (f64::NAN, 0.0);
    for i in 0..npix {
        let (pa, pb) = (ia.data[i], ib.data[i]);
        let (va_c, vb_c) = match b {
            Other::Own(e) => (a.variance.data[i], e.variance.data[i]),
            Other::Scaled { factor, .. } => (a.variance.data[i], a.variance.data[i] * *factor),
        };
        let fl_c = (AGREEMENT_REL_FLOOR * pa.abs().max(pb.abs())).powf(2.0)
            + glam::DVec3::splat(AGREEMENT_ABS_FLOOR * AGREEMENT_ABS_FLOOR);
        mean_var += va_c + vb_c + fl_c;
        let va = a.luminance_variance[i];
        if !(va > 0.0) {
            zv0 += 1;
            zmax0 = zmax0.max((pa - pb).abs().max_element());
            continue;
        }
        let (ya, yb) = (luminance(pa), luminance(pb));
        let (vb, nu) = match b {
            Other::Own(e) => {
                let vb = e.luminance_variance[i];
                let nu = if vb > 0.0 {
                    (va + vb).powi(2) / (va * va / a.dof + vb * vb / e.dof)
                } else {
                    a.dof
                };
                (vb, nu)
            }
            Other::Scaled { factor, .. } => (va * factor, a.dof),
        };
        let fl = (AGREEMENT_REL_FLOOR * ya.abs().max(yb.abs())).powi(2)
            + AGREEMENT_ABS_FLOOR * AGREEMENT_ABS_FLOOR;
        let z = (ya - yb) / (va + vb + fl).sqrt();
        dof_min = dof_min.min(nu);
        dof_max = dof_max.max(nu);
        if !(nu > 4.0) {
            low_dof += 1;
            continue;
        }
        let (e, v) = t2_moments(nu);
        if tail_cache.0 != nu {
            tail_cache = (nu, t_two_sided_tail(nu, OUTLIER_Z));
        }
        outliers_expected += tail_cache.1;
        sum_e += e;
        sum_v += v;
        let (x, y) = ((i as u32) % w, (i as u32) / w);
        let t = &mut tiles[((y * ty / h) * tx + x * tx / w) as usize];
        t.n += 1;
        t.z2 += z * z;
        t.e += e;
        t.v += v;
        t.d += ya - yb;
        t.var += va + vb + fl;
        sum_d += ya - yb;
        sum_var += va + vb + fl;
        zs.push(z);
    }
    let n = zs.len();
    let nf = n.max(1) as f64;
    let (ma, mb) = (ia.mean(), ib.mean());
    let npf = npix.max(1) as f64;
    let mean_se = (mean_var / (npf * npf)).powf(0.5);
    let mean_z = ((ma - mb) / mean_se).to_array();
    let normal = Normal::standard();
    let q = |alpha: f64| normal.inverse_cdf(1.0 - alpha / 2.0);
    let sum_z: f64 = zs.iter().sum();
    let sum_z2: f64 = zs.iter().map(|z| z * z).sum();
    // The bias is the summed difference over its summed variance, not the sum of z: with skewed
    // samples a pixel's mean and sample variance are correlated, so E[z] != 0 (about
    // -skewness / (2 sqrt(spp))), which adds up over thousands of pixels; sum d has mean 0 whatever
    // the samples' shape, and sum v, a sum over many pixels, is nearly exact.
    let bias_z = if sum_var > 0.0 {
        sum_d / sum_var.sqrt()
    } else {
        0.0
    };
    let (z2_bounds, z2_p) = match scaled_chi2(sum_e, sum_v) {
        Some((g, c)) if n > 0 => (
            [
                g * c.inverse_cdf(gate_alpha / 2.0) / nf,
                g * c.inverse_cdf(1.0 - gate_alpha / 2.0) / nf,
            ],
            (2.0 * c.cdf(sum_z2 / g).min(c.sf(sum_z2 / g))).min(1.0),
        ),
        _ => ([f64::NAN, f64::NAN], f64::NAN),
    };
    let tile_alpha = sidak(gate_alpha, 2 * ntiles);
    let worst_tile = tiles
        .iter()
        .enumerate()
        .filter(|(_, t)| t.n > 0)
        .map(|(k, t)| {
            let (cx, cy) = (k as u32 % tx, k as u32 / tx);
            // The tile's pixels: the x with x * tx / w == cx, i.e. x in [ceil(cx w / tx), ...).
            let lo = |c: u32, size: u32, t: u32| (c * size).div_ceil(t);
            let z2_p = scaled_chi2(t.e, t.v).map_or(f64::NAN, |(g, c)| c.sf(t.z2 / g));
            let bz = t.d / t.var.sqrt();
            TileStat {
                tile: [cx, cy],
                pixels: [
                    lo(cx, w, tx),
                    lo(cx + 1, w, tx),
                    lo(cy, h, ty),
                    lo(cy + 1, h, ty),
                ],
                n: t.n,
                z2_sum: t.z2,
                z2_expected: t.e,
                z2_p,
                bias_z: bz,
                bias_p: normal_p(bz),
            }
        })
        .min_by(|a, b| a.p().total_cmp(&b.p()));
    let outliers = zs.iter().filter(|z| z.abs() > OUTLIER_Z).count();
    let outliers_p = if outliers == 0 {
        1.0
    } else {
        Poisson::new(outliers_expected.max(1e-300)).map_or(f64::NAN, |p| p.sf(outliers as u64 - 1))
    };
    let mut abs: Vec<f64> = zs.iter().map(|z| z.abs()).collect();
    abs.sort_by(f64::total_cmp);
    let median = abs.get(abs.len() / 2).copied().unwrap_or(0.0);
    Agreement {
        alpha: FAMILY_ALPHA,
        gate_alpha,
        n,
        dof: if n > 0 || low_dof > 0 {
            [dof_min, dof_max]
        } else {
            [0.0, 0.0]
        },
        low_dof_pixels: low_dof,
        mean_a: ma.to_array(),
        mean_b: mb.to_array(),
        mean_rel_diff: (ma / mb - glam::DVec3::ONE).to_array(),
        mean_z,
        mean_z_bound: q(sidak(gate_alpha, 3)),
        z_mean: sum_z / nf,
        bias_z,
        bias_z_bound: q(gate_alpha),
        z2_mean: sum_z2 / nf,
        z2_expected: sum_e / nf,
        z2_sd: sum_v.sqrt() / nf,
        z2_bounds,
        z2_p,
        tiles: [tx, ty],
        tile_alpha,
        worst_tile,
        outliers,
        outliers_expected,
        outliers_p,
        median_abs_z: median,
        frac_abs_z_gt_3: abs.iter().filter(|&&z| z > 3.0).count() as f64 / nf,
        zero_variance_pixels: zv0,
        zero_variance_max_abs_diff: zmax0,
    }
}

impl Agreement {
    /// What disagrees, one string per failed gate naming the statistic, its value and the bound
    /// (empty when the images agree). The family-wise false-alarm rate is [`FAMILY_ALPHA`].
    pub fn failures(&self) -> Vec<String> {
        let mut f = Vec::new();
        if self.n == 0 {
            f.push("no pixel has a positive own variance: nothing to compare by z".into());
        }
        if self.low_dof_pixels > 0 {
            f.push(format!(
                "{} pixels have <= 4 degrees of freedom (need spp >= 6): Var(z^2) is not finite",
                self.low_dof_pixels
            ));
        }
        let [lo, hi] = self.z2_bounds;
        if self.n > 0 && !(self.z2_mean >= lo && self.z2_mean <= hi) {
            f.push(format!(
                "(a) mean z^2 {:.4} outside [{lo:.4}, {hi:.4}] (expected {:.4}, sd {:.4}, level {:.1e})",
                self.z2_mean, self.z2_expected, self.z2_sd, self.gate_alpha
            ));
        }
        if !(self.bias_z.abs() <= self.bias_z_bound) {
            f.push(format!(
                "(b) global bias: sum dY / sqrt(sum var) = {:.2} outside +-{:.2} (mean z {:+.4}, level {:.1e})",
                self.bias_z, self.bias_z_bound, self.z_mean, self.gate_alpha
            ));
        }
        if let Some(t) = &self.worst_tile
            && !(t.p() >= self.tile_alpha)
        {
            f.push(format!(
                "(c) tile ({}, {}) of {}x{} (pixels x {}..{}, y {}..{}): sum z^2 {:.1} against {:.1} expected (p = {:.1e}), bias z {:+.2} (p = {:.1e}); bound p >= {:.1e}",
                t.tile[0],
                t.tile[1],
                self.tiles[0],
                self.tiles[1],
                t.pixels[0],
                t.pixels[1],
                t.pixels[2],
                t.pixels[3],
                t.z2_sum,
                t.z2_expected,
                t.z2_p,
                t.bias_z,
                t.bias_p,
                self.tile_alpha
            ));
        }
        if !(self.outliers_p >= self.gate_alpha) {
            f.push(format!(
                "(d) {} pixels with |z| > {OUTLIER_Z} against {:.2} expected (p = {:.1e} < {:.1e})",
                self.outliers, self.outliers_expected, self.outliers_p, self.gate_alpha
            ));
        }
        for (c, z) in self.mean_z.iter().enumerate() {
            if !(z.abs() <= self.mean_z_bound) {
                f.push(format!(
                    "(e) channel {c} image mean differs by {:+.3} % = {z:+.2} sd, outside +-{:.2} sd",
                    100.0 * self.mean_rel_diff[c],
                    self.mean_z_bound
                ));
            }
        }
        if !(self.zero_variance_max_abs_diff < ZERO_VARIANCE_TOLERANCE) {
            f.push(format!(
                "zero-variance pixels differ by up to {:.4} >= {ZERO_VARIANCE_TOLERANCE}",
                self.zero_variance_max_abs_diff
            ));
        }
        f
    }
}

#[cfg(test)]
mod tests;
