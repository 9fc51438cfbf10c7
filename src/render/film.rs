//! Images: linear RGB in f64, written as float EXR (`exr`) or sRGB PNG (`png`), and the error
//! statistics of an image against a reference (RMSE, relative MSE); the agreement check of two
//! estimates is in [`super::agreement`] (re-exported here).

use super::RenderError;
use glam::DVec3;
use serde::Serialize;
use std::path::Path;

pub use super::agreement::{Agreement, Estimate, Other, agreement};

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
