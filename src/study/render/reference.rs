//! The reference cache, the one file access of the render study's run (the exception
//! [`crate::study::Env::cache_dir`] declares): `reference.exr`, `reference_variance.exr` and
//! `reference.hash` in the cache directory, reused while the hash of the reference's inputs is
//! unchanged and the images have the film's size.

use super::StudyError;
use crate::output::{self, OutputError};
use crate::render::film::Image;
use crate::render::integrator::RenderOutput;
use crate::rng;
use std::path::Path;

/// A reference image and its per-pixel variance, and whether they came from the cache.
pub(super) struct Reference {
    /// Mean per pixel (f32 values, as stored).
    pub image: Image,
    /// Variance of each pixel's mean.
    pub variance: Image,
    /// Whether the cached pair was reused.
    pub reused: bool,
}

/// The reference from its `R` independent renders: one render is taken as it is (its variance
/// is its sample variance over spp, right for independent samples); several are averaged, and the
/// variance of the average is their spread, `sum (x_r - mean)^2 / (R (R - 1))` per pixel and
/// channel, which is unbiased whatever the sampler because the renders are independent (the
/// per-render variance of a randomised quasi-Monte Carlo render is not its sample variance).
pub(super) fn combine(renders: &[RenderOutput]) -> (Image, Image) {
    if let [one] = renders {
        return (one.image.clone(), one.variance.clone());
    }
    let first = &renders[0].image;
    let (w, h) = (first.width, first.height);
    let r = renders.len() as f64;
    let (mut mean, mut var) = (Image::new(w, h), Image::new(w, h));
    for i in 0..mean.data.len() {
        let m = renders.iter().map(|x| x.image.data[i]).sum::<glam::DVec3>() / r;
        let ss = renders
            .iter()
            .map(|x| (x.image.data[i] - m) * (x.image.data[i] - m))
            .sum::<glam::DVec3>();
        mean.data[i] = m;
        var.data[i] = ss / (r * (r - 1.0));
    }
    (mean, var)
}

/// The hex hash of `parts` (everything the reference depends on).
pub(super) fn hash_hex(parts: &[String]) -> String {
    let mut h = rng::hash_str("render-reference");
    for p in parts {
        h = rng::derive(h, rng::hash_str(p));
    }
    format!("{h:016x}")
}

/// The cached reference in `dir` if its hash is `hash` and both images are `size`; else
/// `render()` (mean, variance), stored and read back.
pub(super) fn cached_or_render(
    dir: &Path,
    hash: &str,
    size: (u32, u32),
    render: impl FnOnce() -> Result<(Image, Image), StudyError>,
) -> Result<Reference, StudyError> {
    let (img_file, var_file) = (
        dir.join("reference.exr"),
        dir.join("reference_variance.exr"),
    );
    let hash_file = dir.join("reference.hash");
    let cached = std::fs::read_to_string(&hash_file)
        .ok()
        .filter(|h| h.trim() == hash)
        .and_then(|_| {
            Some((
                Image::read_exr(&img_file).ok()?,
                Image::read_exr(&var_file).ok()?,
            ))
        })
        // A cache from another film size (an interrupted run of another scale) is not reused.
        .filter(|(a, b)| (a.width, a.height) == size && (b.width, b.height) == size);
    if let Some((image, variance)) = cached {
        return Ok(Reference {
            image,
            variance,
            reused: true,
        });
    }
    let (image, variance) = render()?;
    output::ensure_dir(dir)?;
    // The hash goes first and comes back last: an interruption between the two images leaves no
    // hash, so a half-replaced pair is never taken for a valid cache.
    match std::fs::remove_file(&hash_file) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(OutputError::Io {
                path: hash_file,
                source: e,
            }
            .into());
        }
        _ => {}
    }
    image.write_exr(&img_file)?;
    variance.write_exr(&var_file)?;
    output::write_text(&hash_file, &format!("{hash}\n"))?;
    // Re-read so that a fresh run and a cached run use the same (f32) values.
    Ok(Reference {
        image: Image::read_exr(&img_file)?,
        variance: Image::read_exr(&var_file)?,
        reused: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::integrator::RenderStats;
    use glam::DVec3;

    fn render(v: f64, var: f64) -> RenderOutput {
        let mut image = Image::new(2, 1);
        image.data = vec![DVec3::splat(v), DVec3::splat(2.0 * v)];
        let mut variance = Image::new(2, 1);
        variance.data = vec![DVec3::splat(var); 2];
        RenderOutput {
            image,
            variance,
            luminance_variance: vec![var; 2],
            variance_dof: 1.0,
            stats: RenderStats {
                camera_samples: 0,
                rays: 0,
                nonfinite_samples: 0,
                seconds: 0.0,
            },
        }
    }

    #[test]
    fn several_renders_give_their_mean_and_the_variance_of_their_mean() {
        // One render is taken with its own variance.
        let (m, v) = combine(&[render(1.0, 0.5)]);
        assert_eq!((m.data[0].x, v.data[0].x), (1.0, 0.5));
        // Values 1, 3 (and 2, 6): mean 2 (4); variance of the mean s^2 / R = 2 / 2 = 1 (4). The
        // renders' own variances are ignored: they are wrong for a randomised QMC sampler.
        let (m, v) = combine(&[render(1.0, 9.0), render(3.0, 9.0)]);
        assert_eq!((m.data[0].x, v.data[0].x), (2.0, 1.0));
        assert_eq!((m.data[1].y, v.data[1].y), (4.0, 4.0));
    }
}
