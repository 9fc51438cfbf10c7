//! Environment-map importance sampling as a [`Warp`]: a lat-long image of texels sampled by the
//! piecewise-constant 2D inversion and mapped to the sphere, with its pdf, inverse and exact
//! support (a lat-long grid piece: texel rows x columns); a procedural HDR map and a reader for a user's EXR map.

use super::{PiecewiseConstant2D, SphericalPiece, Support, Warp};
use crate::math::{PI, TAU, sin_cos, spherical_phi};
use glam::{DVec2, DVec3};
use std::path::{Path, PathBuf};

/// Largest map accepted, in texels (8192 x 4096): the tables hold about 3 f64 per texel.
pub const ENVMAP_MAX_TEXELS: u64 = 8192 * 4096;

/// Why an environment map could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvMapError {
    /// The size is zero, too large, or does not match the number of values.
    #[error("envmap: size {width} x {height} with {values} values is invalid: {expected}")]
    Size {
        /// Texels across (phi).
        width: u64,
        /// Texels down (theta).
        height: u64,
        /// Values given.
        values: usize,
        /// What is allowed.
        expected: String,
    },
    /// A texel's value (or its luminance) is not finite and > 0.
    #[error(
        "envmap: texel (x = {x}, y = {y}) has {what} {value}: every texel must be finite and its \
         luminance > 0 (add a floor to black texels)"
    )]
    Texel {
        /// Column (phi index).
        x: usize,
        /// Row (theta index, 0 at +z).
        y: usize,
        /// Which value: `luminance`, `red`, `green` or `blue`.
        what: &'static str,
        /// The value found.
        value: f64,
    },
    /// The file could not be read as an image.
    #[error("{}: {msg}", file.display())]
    File {
        /// The file.
        file: PathBuf,
        /// What went wrong.
        msg: String,
    },
}

/// Luminance of linear Rec. 709 RGB: `0.2126 R + 0.7152 G + 0.0722 B`.
#[inline]
pub fn luminance(rgb: DVec3) -> f64 {
    0.2126 * rgb.x + 0.7152 * rgb.y + 0.0722 * rgb.z
}

/// Environment-map importance sampler (id `envmap`) on a lat-long image of `W x H` texels.
///
/// **Parameterisation.** Texel `(i, j)` (column `i`, row `j` from the top) covers
/// `phi in [2 pi i / W, 2 pi (i + 1) / W)` and `theta in [pi j / H, pi (j + 1) / H)`; the unit
/// square maps to the sphere by `(x, y) -> (phi, theta) = (2 pi x, pi y)`,
/// `omega = (sin theta cos phi, sin theta sin phi, cos theta)`.
///
/// **Table.** Row `j` has weight `L_ij s_j` with `s_j = (H / pi) (cos theta_j - cos theta_{j+1})`,
/// the *exact mean of sin theta over the row* (not sin at the row's centre). Why: the solid angle
/// of a texel is `(2 pi / W)(cos theta_j - cos theta_{j+1}) = (2 pi^2 / (W H)) s_j`, so with this
/// table a texel is chosen with probability exactly proportional to `L x` its solid angle (a
/// constant map then chooses texels exactly as uniform sphere sampling does); the centre value
/// `sin theta_c` differs from it by a factor `sinc`-like `1 - O(1/H^2)` and both are valid
/// tables, since the pdf below is derived from whichever table is sampled.
///
/// **Sampling.** `(x, y)` from the [`PiecewiseConstant2D`] of the table by the marginal over rows,
/// then the conditional within the row (PBRT 4th ed. §A.5.5 / lecture slides 29-31); density
/// `p(x, y) = T_ij / mean(T)` w.r.t. area on the square.
///
/// **Density.** Domain: the whole sphere; measure: solid angle. The map `(x, y) -> omega` has
/// Jacobian `|d omega / d(x, y)| = (2 pi)(pi) sin theta = 2 pi^2 sin theta` (since
/// `d omega = sin theta d theta d phi`, PBRT 4th ed. §4.2.3/§2.4.1), so
/// `pdf(omega) = p(x, y) / (2 pi^2 sin theta)`. It is constant in phi within a texel and
/// proportional to `1 / sin theta` in theta within a row (integrable at the poles: the
/// `sin theta` of the measure cancels it).
///
/// **Support.** One [`SphericalPiece::LatLong`]: the whole sphere cut at every row edge
/// (`z = cos theta_j`, computed once so adjacent rows meet exactly) and into `W` azimuth sectors
/// (the texel columns), so every texel is a rectangle in (phi, z) that each histogram cell is cut
/// along. Inside a texel the density is constant in phi and smooth in z, and the polar rows end at
/// z = +-1, where the harness's pole substitution makes `1 / sin theta` smooth. So a map is
/// tested at any histogram, the default included: before the columns were declared (one band
/// per row), a cell holding a column jump was integrated across it, and at 101 x 50 cells the
/// procedural map's integral came out 1.0015 with a bound of 2e-12, a false rejection.
///
/// **Inverse.** `omega -> (x, y) = (phi / 2 pi, theta / pi)`, then the inverse of the 2D
/// inversion (the marginal's CDF at y, the row's conditional CDF at x).
///
/// References: PBRT 4th ed. §12.5 (image infinite lights; v4 itself uses an equal-area octahedral
/// map, v3's §14.2.4 the lat-long form used here) and §2.4 (transforming densities); Mitsuba 3's
/// `envmap` emitter (lat-long image, table weighted by `sin theta`, `pdf / (2 pi^2 sin theta)`).
#[derive(Debug, Clone)]
pub struct EnvMap {
    label: String,
    width: usize,
    height: usize,
    luminance: Vec<f64>,
    /// `z` at row edges: `z_edges[j] = cos(pi j / H)`, with the ends exactly +1 and -1.
    z_edges: Vec<f64>,
    dist: PiecewiseConstant2D,
}

/// Which table the sampler is built from (the correct one, or a planted bug's).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Table {
    /// `L_ij s_j`, the mean of sin theta over the row.
    MeanSin,
    /// `L_ij` alone: the sin theta forgotten (a planted bug).
    LuminanceOnly,
}

impl EnvMap {
    /// A map from `width * height` luminance values, row-major from the top row (theta = 0).
    /// Every value must be finite and > 0 (the error names the first texel that is not).
    pub fn from_luminance(
        label: &str,
        width: usize,
        height: usize,
        lum: &[f64],
    ) -> Result<EnvMap, EnvMapError> {
        Self::with_table(label, width, height, lum, Table::MeanSin)
    }

    /// A map from linear RGB texels (their Rec. 709 [`luminance`] is sampled); every channel must
    /// be finite and >= 0 and the luminance > 0.
    pub fn from_rgb(
        label: &str,
        width: usize,
        height: usize,
        rgb: &[DVec3],
    ) -> Result<EnvMap, EnvMapError> {
        check_size(width, height, rgb.len())?;
        for (k, c) in rgb.iter().enumerate() {
            for (what, v) in [("red", c.x), ("green", c.y), ("blue", c.z)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(EnvMapError::Texel {
                        x: k % width,
                        y: k / width,
                        what,
                        value: v,
                    });
                }
            }
        }
        let lum: Vec<f64> = rgb.iter().map(|&c| luminance(c)).collect();
        Self::from_luminance(label, width, height, &lum)
    }

    /// Read a lat-long map from the first RGB(A) layer of an OpenEXR file (alpha dropped; any
    /// aspect ratio is accepted, though lat-long maps are usually 2:1). Label `exr:<file name>`.
    pub fn read_exr(path: &Path) -> Result<EnvMap, EnvMapError> {
        let file_err = |msg: String| EnvMapError::File {
            file: path.to_path_buf(),
            msg,
        };
        if !path.is_file() {
            return Err(file_err("EXR file not found".into()));
        }
        // The header first: a corrupt or hostile size must not reach the texel allocation.
        let meta = exr::meta::MetaData::read_from_file(path, false)
            .map_err(|e| file_err(format!("cannot read EXR: {e}")))?;
        for h in meta.headers.iter() {
            let (w, h) = (h.layer_size.width() as u64, h.layer_size.height() as u64);
            if w.saturating_mul(h) > ENVMAP_MAX_TEXELS {
                return Err(file_err(format!(
                    "EXR image of {w} x {h} texels is larger than the limit of \
                     {ENVMAP_MAX_TEXELS} texels"
                )));
            }
        }
        type Texels = (usize, Vec<DVec3>);
        let img = exr::prelude::read_first_rgba_layer_from_file(
            path,
            |res, _| -> Texels { (res.width(), vec![DVec3::ZERO; res.width() * res.height()]) },
            |t: &mut Texels, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                t.1[pos.y() * t.0 + pos.x()] = DVec3::new(r as f64, g as f64, b as f64);
            },
        )
        .map_err(|e| file_err(format!("cannot read EXR: {e}")))?;
        let size = img.layer_data.size;
        let (_, texels) = img.layer_data.channel_data.pixels;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::from_rgb(&format!("exr:{name}"), size.width(), size.height(), &texels)
    }

    /// The procedural HDR map of [`procedural_luminance`] at 64 x 32 (label `procedural`).
    pub fn procedural() -> EnvMap {
        Self::procedural_sized(64, 32)
    }

    /// The procedural HDR map at `w x h` texels (both >= 1; label `procedural`).
    pub fn procedural_sized(w: usize, h: usize) -> EnvMap {
        Self::from_luminance("procedural", w, h, &procedural_luminance(w, h))
            .expect("the procedural map is positive")
    }

    pub(crate) fn with_table(
        label: &str,
        width: usize,
        height: usize,
        lum: &[f64],
        table: Table,
    ) -> Result<EnvMap, EnvMapError> {
        check_size(width, height, lum.len())?;
        if let Some(k) = lum.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(EnvMapError::Texel {
                x: k % width,
                y: k / width,
                what: "luminance",
                value: lum[k],
            });
        }
        let mut z_edges: Vec<f64> = (0..=height)
            .map(|j| (PI * j as f64 / height as f64).cos())
            .collect();
        z_edges[0] = 1.0;
        z_edges[height] = -1.0;
        let mut weights = Vec::with_capacity(lum.len());
        for (j, row) in lum.chunks(width).enumerate() {
            let s = match table {
                Table::MeanSin => (z_edges[j] - z_edges[j + 1]) * height as f64 / PI,
                Table::LuminanceOnly => 1.0,
            };
            weights.extend(row.iter().map(|l| l * s));
        }
        let dist =
            PiecewiseConstant2D::new(&weights, width, height).map_err(|e| EnvMapError::Size {
                width: width as u64,
                height: height as u64,
                values: lum.len(),
                expected: e.to_string(),
            })?;
        Ok(EnvMap {
            label: label.to_string(),
            width,
            height,
            luminance: lum.to_vec(),
            z_edges,
            dist,
        })
    }

    /// Size (W, H) in texels.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Luminance of texel `(x, y)`.
    pub fn texel(&self, x: usize, y: usize) -> f64 {
        self.luminance[y * self.width + x]
    }

    /// The 2D distribution over the square that is sampled.
    pub fn distribution(&self) -> &PiecewiseConstant2D {
        &self.dist
    }

    /// `z` at the row edges, `cos(pi j / H)` for `j = 0..=H` (exactly 1 and -1 at the ends).
    pub fn z_edges(&self) -> &[f64] {
        &self.z_edges
    }

    /// The square's point of a direction: `(phi / 2 pi, theta / pi)` with theta from
    /// `atan2(sqrt(x^2 + y^2), z)` (accurate near the poles, unlike `acos z`).
    #[inline]
    pub fn direction_to_square(w: DVec3) -> DVec2 {
        let r = (w.x * w.x + w.y * w.y).sqrt();
        DVec2::new(spherical_phi(w) / TAU, r.atan2(w.z) / PI)
    }

    /// The direction of the square's point `(x, y)`: `phi = 2 pi x`, `theta = pi y`.
    #[inline]
    pub fn square_to_direction(p: DVec2) -> DVec3 {
        // The crate's branch-free sin_cos (as the other sphere warps): std's is half the gate's
        // time for this warp.
        let (st, ct) = sin_cos(PI * p.y);
        let (sp, cp) = sin_cos(TAU * p.x);
        DVec3::new(st * cp, st * sp, ct)
    }

    /// `p(x, y) / (2 pi^2 sin theta)` at direction `w`, with `(x, y)` the square's point of `w`
    /// (`sin theta` from `w`, floored at 1e-300 so the exact pole gives a large finite value).
    ///
    /// The row comes from `z` against the row edges (a binary search, not a second `atan2`: the
    /// harness evaluates the pdf at every cubature node, and this halves its cost); the column
    /// from `phi`. Off the closed square nothing is returned but the table's values.
    #[inline]
    pub fn pdf_of(&self, w: DVec3) -> f64 {
        let r = (w.x * w.x + w.y * w.y).sqrt();
        // z_edges descend from 1 to -1: the row is the number of interior edges above z.
        let row = self.z_edges[1..self.height].partition_point(|&e| e > w.z);
        let col = ((spherical_phi(w) / TAU * self.width as f64) as usize).min(self.width - 1);
        let p = self.dist.weight(col, row) / self.dist.integral();
        p / (2.0 * PI * PI * r.max(1e-300))
    }
}

fn check_size(width: usize, height: usize, values: usize) -> Result<(), EnvMapError> {
    let texels = (width as u64).saturating_mul(height as u64);
    let expected = if width == 0 || height == 0 {
        "width and height must be >= 1".to_string()
    } else if texels > ENVMAP_MAX_TEXELS {
        format!("at most {ENVMAP_MAX_TEXELS} texels")
    } else if values as u64 != texels {
        "exactly width * height values".to_string()
    } else {
        return Ok(());
    };
    Err(EnvMapError::Size {
        width: width as u64,
        height: height as u64,
        values,
        expected,
    })
}

impl Warp for EnvMap {
    type Point = DVec3;
    fn name(&self) -> String {
        format!("envmap({} {}x{})", self.label, self.width, self.height)
    }
    #[inline]
    fn sample(&self, u: DVec2) -> DVec3 {
        Self::square_to_direction(self.dist.sample(u))
    }
    #[inline]
    fn pdf(&self, w: DVec3) -> f64 {
        self.pdf_of(w)
    }
    fn inverse(&self, w: DVec3) -> Option<DVec2> {
        Some(self.dist.invert(Self::direction_to_square(w)))
    }
    fn support(&self) -> Support {
        // The piece's edges ascend; the map's descend from the top row.
        let z_edges = self.z_edges.iter().rev().copied().collect();
        Support::Sphere(vec![SphericalPiece::LatLong {
            z_edges,
            phi_cells: self.width as u32,
        }])
    }
}

/// The procedural HDR map's luminance at `w x h` texels, row-major from the top: a sky (z > 0)
/// brightening towards the horizon and varying with azimuth, a sun disk of angular radius 6
/// degrees at theta = 35 degrees, phi = 1.2 (luminance 2000, with a glow), and a dark ground
/// (z < 0, luminance 0.03). Evaluated at texel centres; asymmetric in phi and theta, so that
/// offsets and flips show.
pub fn procedural_luminance(w: usize, h: usize) -> Vec<f64> {
    let sun = EnvMap::square_to_direction(DVec2::new(1.2 / TAU, 35.0 / 180.0));
    let cos_sun = (6.0f64).to_radians().cos();
    let mut out = Vec::with_capacity(w * h);
    for j in 0..h {
        for i in 0..w {
            let c = DVec2::new((i as f64 + 0.5) / w as f64, (j as f64 + 0.5) / h as f64);
            let d = EnvMap::square_to_direction(c);
            let l = if d.z < 0.0 {
                0.03
            } else {
                let cos_a = d.dot(sun);
                let sky = 0.4 + 0.8 * (1.0 - d.z) + 0.3 * (TAU * c.x).cos();
                let glow = 20.0 * ((cos_a - 1.0) * 40.0).exp();
                let disk = if cos_a >= cos_sun { 2000.0 } else { 0.0 };
                sky + glow + disk
            };
            out.push(l);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_procedural_map_has_a_sun_and_a_dark_ground() {
        let m = EnvMap::procedural();
        let max = m.luminance.iter().cloned().fold(0.0, f64::max);
        assert!(max > 2000.0, "the sun disk covers a texel centre: {max}");
        assert_eq!(m.texel(3, 31), 0.03);
    }
}
