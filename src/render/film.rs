//! Images: linear RGB in f64, written as float EXR (`exr`) or sRGB PNG (`png`), and the statistics
//! that compare images (RMSE, relative MSE, agreement z-scores).

use super::RenderError;
use glam::DVec3;
use serde::Serialize;
use std::path::Path;

/// A linear RGB image, row-major from the top-left pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// `width * height` pixels.
    pub data: Vec<DVec3>,
}

/// sRGB transfer function (IEC 61966-2-1) of a linear value in [0, 1].
#[inline]
pub fn linear_to_srgb(x: f64) -> f64 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

impl Image {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Image {
        Image {
            width,
            height,
            data: vec![DVec3::ZERO; width as usize * height as usize],
        }
    }

    /// Pixel (x, y).
    pub fn at(&self, x: u32, y: u32) -> DVec3 {
        self.data[(y * self.width + x) as usize]
    }

    /// Mean of each channel.
    pub fn mean(&self) -> DVec3 {
        self.data.iter().fold(DVec3::ZERO, |a, &v| a + v) / self.data.len().max(1) as f64
    }

    /// Write as a 32-bit float RGB OpenEXR file, atomically (encoded in memory, then written by
    /// [`crate::output::write_atomic`]: an interrupted write leaves no partial file).
    pub fn write_exr(&self, path: &Path) -> Result<(), RenderError> {
        let w = self.width as usize;
        use exr::prelude::*;
        let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
            let v = self.data[y * w + x];
            (v.x as f32, v.y as f32, v.z as f32)
        });
        // Sequential compression: parallel writing emits blocks in completion order, which makes
        // the bytes of the file vary from run to run.
        let mut bytes = std::io::Cursor::new(Vec::new());
        Image::from_channels((w, self.height as usize), channels)
            .write()
            .non_parallel()
            .to_buffered(&mut bytes)
            .map_err(|e| RenderError::file(path, format!("cannot write EXR: {e}")))?;
        let bytes = bytes.into_inner();
        crate::output::write_bytes(path, &bytes).map_err(|e| RenderError::file(path, e.to_string()))
    }

    /// Read the first RGB(A) layer of an OpenEXR file (alpha is dropped).
    pub fn read_exr(path: &Path) -> Result<Image, RenderError> {
        if !path.is_file() {
            return Err(RenderError::file(path, "EXR file not found"));
        }
        // The header first: a corrupt or hostile size must not reach the pixel allocation.
        let meta = exr::meta::MetaData::read_from_file(path, false)
            .map_err(|e| RenderError::file(path, format!("cannot read EXR: {e}")))?;
        for h in meta.headers.iter() {
            let (w, h) = (h.layer_size.width() as u64, h.layer_size.height() as u64);
            if w.saturating_mul(h) > super::MAX_PIXELS {
                return Err(RenderError::file(
                    path,
                    format!(
                        "EXR image of {w} x {h} pixels is larger than the limit of {} pixels",
                        super::MAX_PIXELS
                    ),
                ));
            }
        }
        let img = exr::prelude::read_first_rgba_layer_from_file(
            path,
            |res, _| Image::new(res.width() as u32, res.height() as u32),
            |img: &mut Image, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                let i = pos.y() * img.width as usize + pos.x();
                img.data[i] = DVec3::new(r as f64, g as f64, b as f64);
            },
        )
        .map_err(|e| RenderError::file(path, format!("cannot read EXR: {e}")))?;
        Ok(img.layer_data.channel_data.pixels)
    }

    /// 8-bit sRGB bytes (values clamped to [0, 1] before encoding).
    pub fn to_srgb8(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.data.len() * 3);
        for v in &self.data {
            for c in v.to_array() {
                out.push((linear_to_srgb(c.clamp(0.0, 1.0)) * 255.0 + 0.5) as u8);
            }
        }
        out
    }

    /// Write as an 8-bit sRGB PNG.
    pub fn write_png(&self, path: &Path) -> Result<(), RenderError> {
        crate::output::write_png_rgb(path, self.width, self.height, &self.to_srgb8())
            .map_err(|e| RenderError::file(path, e.to_string()))
    }

    /// Write as EXR or PNG according to the extension.
    pub fn write(&self, path: &Path) -> Result<(), RenderError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("exr") => self.write_exr(path),
            Some("png") => self.write_png(path),
            _ => Err(RenderError::file(path, "output must end in .exr or .png")),
        }
    }

    /// Down-sample by an integer factor (box average), e.g. for thumbnails.
    pub fn downsample(&self, f: u32) -> Image {
        let (w, h) = (self.width / f, self.height / f);
        let mut out = Image::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let mut s = DVec3::ZERO;
                for dy in 0..f {
                    for dx in 0..f {
                        s += self.at(x * f + dx, y * f + dy);
                    }
                }
                out.data[(y * w + x) as usize] = s / (f * f) as f64;
            }
        }
        out
    }
}

/// Error of an image against a reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Root mean squared error over all pixels and channels.
    pub rmse: f64,
    /// Standard error of `rmse`: the pixels' squared errors are independent given the reference,
    /// so `se(MSE) = sd(per-pixel squared error) / sqrt(pixels)`, and by the delta method
    /// `se(RMSE) = se(MSE) / (2 RMSE)`. When the variance-corrected MSE clamps to 0 the delta
    /// method does not apply and `sqrt(se(MSE))` is given: a bound, since RMSE <= sqrt(MSE + se).
    pub rmse_se: f64,
    /// Mean over pixels and channels of `(a - b)^2 / (b^2 + 1e-2)` (relative MSE, PBRT/Mitsuba
    /// convention with a small offset so black pixels do not dominate).
    pub rel_mse: f64,
    /// Standard error of `rel_mse` (over pixels, as for `rmse_se`).
    pub rel_mse_se: f64,
}

/// RMSE and relative MSE of `a` against `reference`, with standard errors; `ref_var` (per pixel
/// and channel variance of the reference's own estimate), when given, is subtracted from the
/// squared error so that the reference's noise does not bias the result
/// (`E[(a - b)^2] = MSE(a) + Var(b)` for independent `a`, `b`).
pub fn error_stats(a: &Image, reference: &Image, ref_var: Option<&Image>) -> ErrorStats {
    assert_eq!(
        (a.width, a.height),
        (reference.width, reference.height),
        "image sizes"
    );
    // Per-pixel means over the channels (channels of one pixel are correlated; pixels are not).
    let (mut se, mut se2, mut rel, mut rel2) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..a.data.len() {
        let d = a.data[i] - reference.data[i];
        let v = ref_var.map_or(DVec3::ZERO, |v| v.data[i]);
        let sq = d * d - v;
        let m = sq.element_sum() / 3.0;
        se += m;
        se2 += m * m;
        let b = reference.data[i];
        let r = (sq / (b * b + DVec3::splat(1e-2))).element_sum() / 3.0;
        rel += r;
        rel2 += r * r;
    }
    let n = a.data.len().max(1) as f64;
    let sem = |s: f64, s2: f64| {
        let mean = s / n;
        ((s2 / n - mean * mean).max(0.0) / n).sqrt()
    };
    let rmse = (se / n).max(0.0).sqrt();
    let mse_se = sem(se, se2);
    ErrorStats {
        rmse,
        rmse_se: if rmse > 0.0 {
            mse_se / (2.0 * rmse)
        } else {
            mse_se.sqrt()
        },
        rel_mse: rel / n,
        rel_mse_se: sem(rel, rel2),
    }
}

/// How two independent estimates of the same image agree.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Agreement {
    /// Per-channel mean of image a.
    pub mean_a: [f64; 3],
    /// Per-channel mean of image b.
    pub mean_b: [f64; 3],
    /// Per-channel `mean_a / mean_b - 1`.
    pub mean_rel_diff: [f64; 3],
    /// Standard error of `mean_rel_diff` implied by the variances.
    pub mean_rel_sigma: [f64; 3],
    /// Number of (pixel, channel) values compared by z-score.
    pub n: usize,
    /// Mean of z, `z = (a - b) / sqrt(var_a + var_b + floor)`.
    pub z_mean: f64,
    /// Mean of z^2 (1 for Gaussian noise; sensitive to a few pixels whose variance estimate is
    /// too small, see `median_abs_z`).
    pub z2_mean: f64,
    /// Median of |z| (0.674 for Gaussian noise; robust to outliers).
    pub median_abs_z: f64,
    /// Fraction with |z| > 3 (0.0027 for Gaussian noise).
    pub frac_abs_z_gt_3: f64,
    /// Fraction with |z| > 4 (6.3e-5 for Gaussian noise).
    pub frac_abs_z_gt_4: f64,
    /// Values left out because image a's own variance estimate is zero (every sample of the pixel
    /// gave the same value: fully lit, fully shadowed or seeing the light): their z is undefined.
    pub zero_variance_values: usize,
    /// Largest |a - b| among those values.
    pub zero_variance_max_abs_diff: f64,
}

impl Agreement {
    /// What disagrees, judged as for two independent estimates of one image: channel means within
    /// 0.5 %, and per-pixel z-scores consistent with noise. For ~10^4 Gaussian z-scores the mean
    /// of z^2 has sd 0.014 and the median |z| sd ~0.01: the bounds are > 10 sd wide and allow for
    /// the heavier tails of means of a few hundred samples. Empty when they agree.
    pub fn failures(&self) -> Vec<String> {
        let mut f = Vec::new();
        for (c, d) in self.mean_rel_diff.iter().enumerate() {
            if !(d.abs() < 0.005) {
                f.push(format!("channel {c} mean differs by {:.3} %", 100.0 * d));
            }
        }
        if !(0.8..1.3).contains(&self.z2_mean) {
            f.push(format!("mean z^2 {:.3} outside [0.8, 1.3)", self.z2_mean));
        }
        if !(0.6..0.75).contains(&self.median_abs_z) {
            f.push(format!(
                "median |z| {:.3} outside [0.6, 0.75)",
                self.median_abs_z
            ));
        }
        if !(self.frac_abs_z_gt_4 < 0.003) {
            f.push(format!(
                "{:.4} of values with |z| > 4",
                self.frac_abs_z_gt_4
            ));
        }
        if !(self.zero_variance_max_abs_diff < 0.02) {
            f.push(format!(
                "zero-variance pixels differ by up to {:.4}",
                self.zero_variance_max_abs_diff
            ));
        }
        f
    }
}

/// Relative round-off floor added to the variance in [`agreement`]: f32 accumulation over many
/// samples (Mitsuba's films are f32) differs from an f64 sum by ~1e-6 relative.
pub const AGREEMENT_REL_FLOOR: f64 = 1e-5;
/// Absolute floor (f32 round-off of values near zero).
pub const AGREEMENT_ABS_FLOOR: f64 = 1e-6;

/// Compare two estimates with per-pixel variances of their means.
pub fn agreement(a: &Image, var_a: &Image, b: &Image, var_b: &Image) -> Agreement {
    assert_eq!((a.width, a.height), (b.width, b.height), "image sizes");
    let (ma, mb) = (a.mean(), b.mean());
    let np = a.data.len() as f64;
    let vmean = (var_a.mean() + var_b.mean()) / np;
    let (mut zs, mut zv0, mut zmax0) = (Vec::with_capacity(3 * a.data.len()), 0usize, 0.0f64);
    for i in 0..a.data.len() {
        for c in 0..3 {
            let (x, y) = (a.data[i][c], b.data[i][c]);
            let d = x - y;
            if var_a.data[i][c] > 0.0 {
                let fl = (AGREEMENT_REL_FLOOR * x.abs().max(y.abs())).powi(2)
                    + AGREEMENT_ABS_FLOOR * AGREEMENT_ABS_FLOOR;
                zs.push(d / (var_a.data[i][c] + var_b.data[i][c] + fl).sqrt());
            } else {
                zv0 += 1;
                zmax0 = zmax0.max(d.abs());
            }
        }
    }
    let n = zs.len();
    let nf = n.max(1) as f64;
    let mean_z = zs.iter().sum::<f64>() / nf;
    let z2 = zs.iter().map(|z| z * z).sum::<f64>() / nf;
    let g3 = zs.iter().filter(|z| z.abs() > 3.0).count() as f64 / nf;
    let g4 = zs.iter().filter(|z| z.abs() > 4.0).count() as f64 / nf;
    let mut abs: Vec<f64> = zs.iter().map(|z| z.abs()).collect();
    abs.sort_by(f64::total_cmp);
    let median = if abs.is_empty() {
        0.0
    } else {
        abs[abs.len() / 2]
    };
    let arr = |v: DVec3| v.to_array();
    Agreement {
        mean_a: arr(ma),
        mean_b: arr(mb),
        mean_rel_diff: arr(ma / mb - DVec3::ONE),
        mean_rel_sigma: arr(DVec3::new(vmean.x.sqrt(), vmean.y.sqrt(), vmean.z.sqrt()) / mb),
        n,
        z_mean: mean_z,
        z2_mean: z2,
        median_abs_z: median,
        frac_abs_z_gt_3: g3,
        frac_abs_z_gt_4: g4,
        zero_variance_values: zv0,
        zero_variance_max_abs_diff: zmax0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_endpoints_and_exr_round_trip() {
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-12);
        let mut img = Image::new(3, 2);
        img.data[4] = DVec3::new(0.25, 1.5, 3.0);
        let dir = std::env::temp_dir().join(format!("mcverify-film-{}", std::process::id()));
        let p = dir.join("x.exr");
        img.write_exr(&p).unwrap();
        let back = Image::read_exr(&p).unwrap();
        assert_eq!(back, img);
        img.write(&dir.join("x.png")).unwrap();
        assert!(img.write(&dir.join("x.jpg")).is_err());
        std::fs::remove_dir_all(dir).ok();
    }

    #[test]
    fn error_stats_subtracts_reference_variance() {
        let a = Image {
            width: 1,
            height: 1,
            data: vec![DVec3::splat(1.0)],
        };
        let b = Image {
            width: 1,
            height: 1,
            data: vec![DVec3::splat(0.0)],
        };
        assert!((error_stats(&a, &b, None).rmse - 1.0).abs() < 1e-15);
        let v = Image {
            width: 1,
            height: 1,
            data: vec![DVec3::splat(0.75)],
        };
        assert!((error_stats(&a, &b, Some(&v)).rmse - 0.5).abs() < 1e-15);
    }
}
