//! The perspective pinhole camera of Mitsuba 3 (`perspective` sensor).
//!
//! A film position `(x, y)` in pixel units (`0 <= x < width`, `0 <= y < height`, y down) maps to the
//! camera-space direction `((1 - 2 x / W) tan_x, (1 - 2 y / H) tan_y, 1)`, where `tan_x`, `tan_y` are
//! the tangents of the half fields of view (camera +x is the image's left, as in Mitsuba's
//! `look_at`), then to world space by the linear part of `to_world`. The ray starts at the near
//! clip plane and ends at the far one (distances along the view axis, as in Mitsuba).

use super::bvh::Ray;
use super::scene::{CameraDesc, FilmDesc, FovAxis};
use super::transform;
use glam::{DMat3, DVec2, DVec3};

/// A camera ready to generate rays.
#[derive(Debug, Clone)]
pub struct Camera {
    origin: DVec3,
    lin: DMat3,
    tan_half: DVec2,
    inv_res: DVec2,
    near: f64,
    far: f64,
    /// Film width in pixels.
    pub width: u32,
    /// Film height in pixels.
    pub height: u32,
}

/// Tangents of the half fields of view `(tan_x, tan_y)` for `fov_deg` along `axis` on a W x H film.
pub fn half_fov_tangents(fov_deg: f64, axis: FovAxis, width: u32, height: u32) -> DVec2 {
    let t = (0.5 * fov_deg).to_radians().tan();
    let (w, h) = (width as f64, height as f64);
    let axis = match axis {
        FovAxis::Smaller => {
            if w <= h {
                FovAxis::X
            } else {
                FovAxis::Y
            }
        }
        FovAxis::Larger => {
            if w >= h {
                FovAxis::X
            } else {
                FovAxis::Y
            }
        }
        a => a,
    };
    match axis {
        FovAxis::X => DVec2::new(t, t * h / w),
        FovAxis::Y => DVec2::new(t * w / h, t),
        _ => {
            let d = (w * w + h * h).sqrt();
            DVec2::new(t * w / d, t * h / d)
        }
    }
}

impl Camera {
    /// Camera of a scene's sensor and film.
    pub fn new(desc: &CameraDesc, film: &FilmDesc) -> Camera {
        Camera {
            origin: transform::point(&desc.to_world, DVec3::ZERO),
            lin: DMat3::from_mat4(desc.to_world),
            tan_half: half_fov_tangents(desc.fov_deg, desc.fov_axis, film.width, film.height),
            inv_res: DVec2::new(1.0 / film.width as f64, 1.0 / film.height as f64),
            near: desc.near_clip,
            far: desc.far_clip,
            width: film.width,
            height: film.height,
        }
    }

    /// Camera position.
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The primary ray through film position `p` (pixel units).
    #[inline(always)]
    pub fn ray(&self, p: DVec2) -> Ray {
        let s = p * self.inv_res;
        let local = DVec3::new(
            (1.0 - 2.0 * s.x) * self.tan_half.x,
            (1.0 - 2.0 * s.y) * self.tan_half.y,
            1.0,
        );
        let inv_len = 1.0 / local.length();
        // local.z / |local| is the cosine to the view axis: clip distances are along that axis.
        let cos = inv_len;
        let d = (self.lin * local).normalize();
        Ray {
            o: self.origin,
            d,
            tmin: self.near / cos,
            tmax: self.far / cos,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DMat4;

    #[test]
    fn fov_axes() {
        let t = half_fov_tangents(90.0, FovAxis::X, 200, 100);
        assert!((t.x - 1.0).abs() < 1e-15 && (t.y - 0.5).abs() < 1e-15);
        let t = half_fov_tangents(90.0, FovAxis::Smaller, 200, 100);
        assert!((t.y - 1.0).abs() < 1e-15 && (t.x - 2.0).abs() < 1e-15);
        let t = half_fov_tangents(90.0, FovAxis::Diagonal, 300, 400);
        assert!((t.length() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn centre_ray_looks_down_z_and_left_is_plus_x() {
        let desc = CameraDesc {
            to_world: DMat4::IDENTITY,
            fov_deg: 90.0,
            fov_axis: FovAxis::X,
            near_clip: 0.5,
            far_clip: 10.0,
        };
        let cam = Camera::new(
            &desc,
            &FilmDesc {
                width: 4,
                height: 4,
            },
        );
        let r = cam.ray(DVec2::new(2.0, 2.0));
        assert!((r.d - DVec3::Z).length() < 1e-15 && (r.tmin - 0.5).abs() < 1e-15);
        // Left edge of the image, middle row: 45 degrees toward camera +x.
        let r = cam.ray(DVec2::new(0.0, 2.0));
        assert!((r.d - DVec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-15);
        assert!((r.tmin - 0.5 * 2f64.sqrt()).abs() < 1e-14);
        // Top row: camera +y.
        assert!(cam.ray(DVec2::new(2.0, 0.0)).d.y > 0.0);
    }
}
