//! Affine transforms as Mitsuba 3 composes them in `<transform name="to_world">`.
//!
//! Each child element (`lookat`, `translate`, `rotate`, `scale`, `matrix`) *left*-multiplies the
//! transform built so far, so the operations apply in the order they are written (Mitsuba 3 docs,
//! "Scene format: transformations"). Points map by the full matrix, vectors by its linear part,
//! normals by the inverse transpose of the linear part (PBRT 4th ed. §3.10.3).

use glam::{DMat3, DMat4, DVec3, DVec4};

/// `lookat(origin, target, up)`: the camera-to-world map of Mitsuba 3 (`Transform4f::look_at`).
///
/// Columns: `left = normalize(up x dir)`, `new_up = dir x left`, `dir = normalize(target - origin)`,
/// translation `origin`. So camera-space +z looks at the target, +y is up and +x points to the
/// image's left. Errors when `target == origin` or `up` is parallel to the view direction.
pub fn look_at(origin: DVec3, target: DVec3, up: DVec3) -> Result<DMat4, String> {
    let d = target - origin;
    if d.length() == 0.0 || !d.is_finite() {
        return Err("lookat: target equals origin (no view direction)".into());
    }
    let dir = d.normalize();
    let left = up.cross(dir);
    if left.length() <= 1e-12 * up.length() || !left.is_finite() {
        return Err("lookat: up is zero or parallel to the view direction".into());
    }
    let left = left.normalize();
    let new_up = dir.cross(left);
    Ok(DMat4::from_cols(
        left.extend(0.0),
        new_up.extend(0.0),
        dir.extend(0.0),
        origin.extend(1.0),
    ))
}

/// Translation by `t`.
pub fn translate(t: DVec3) -> DMat4 {
    DMat4::from_translation(t)
}

/// Rotation by `angle_deg` degrees about `axis` (right-handed, counter-clockwise looking down the
/// axis), Rodrigues' formula. Errors on a zero axis.
pub fn rotate(axis: DVec3, angle_deg: f64) -> Result<DMat4, String> {
    if axis.length() == 0.0 || !axis.is_finite() {
        return Err("rotate: the axis is zero".into());
    }
    Ok(DMat4::from_axis_angle(
        axis.normalize(),
        angle_deg.to_radians(),
    ))
}

/// Non-uniform scale.
pub fn scale(s: DVec3) -> DMat4 {
    DMat4::from_scale(s)
}

/// A matrix given row by row, as Mitsuba's `<matrix value="m00 m01 m02 m03 m10 ...">`.
pub fn from_rows(m: &[f64; 16]) -> DMat4 {
    DMat4::from_cols_array(m).transpose()
}

/// Apply the affine map to a point.
#[inline]
pub fn point(m: &DMat4, p: DVec3) -> DVec3 {
    let h = *m * DVec4::new(p.x, p.y, p.z, 1.0);
    h.truncate() / h.w
}

/// Apply the linear part to a vector.
#[inline]
pub fn vector(m: &DMat4, v: DVec3) -> DVec3 {
    DMat3::from_mat4(*m) * v
}

/// The matrix that maps normals: inverse transpose of the linear part.
pub fn normal_matrix(m: &DMat4) -> DMat3 {
    DMat3::from_mat4(*m).inverse().transpose()
}

/// Whether the last row is (0, 0, 0, 1) and the linear part invertible and finite.
pub fn is_affine_invertible(m: &DMat4) -> bool {
    let r = m.row(3);
    let lin = DMat3::from_mat4(*m);
    m.is_finite() && r == DVec4::new(0.0, 0.0, 0.0, 1.0) && lin.determinant().abs() > 1e-300
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn look_at_maps_axes() {
        let m = look_at(
            DVec3::new(0.0, 0.0, 3.9),
            DVec3::new(0.0, 0.0, 2.9),
            DVec3::Y,
        )
        .unwrap();
        // +z of the camera looks toward -z of the world; +x (image left) is world -x... left = up x dir.
        assert!((vector(&m, DVec3::Z) - DVec3::new(0.0, 0.0, -1.0)).length() < 1e-15);
        assert!((vector(&m, DVec3::X) - DVec3::Y.cross(-DVec3::Z)).length() < 1e-15);
        assert!((point(&m, DVec3::ZERO) - DVec3::new(0.0, 0.0, 3.9)).length() < 1e-15);
        assert!(look_at(DVec3::ONE, DVec3::ONE, DVec3::Y).is_err());
        assert!(look_at(DVec3::ZERO, DVec3::Y, DVec3::Y).is_err());
    }

    #[test]
    fn rotate_and_rows() {
        let r = rotate(DVec3::Z, 90.0).unwrap();
        assert!((vector(&r, DVec3::X) - DVec3::Y).length() < 1e-15);
        let m = from_rows(&[
            1.0, 0.0, 0.0, 5.0, 0.0, 1.0, 0.0, 6.0, 0.0, 0.0, 1.0, 7.0, 0.0, 0.0, 0.0, 1.0,
        ]);
        assert_eq!(point(&m, DVec3::ZERO), DVec3::new(5.0, 6.0, 7.0));
        // Normals of a non-uniformly scaled plane stay perpendicular to its tangents.
        let s = scale(DVec3::new(2.0, 1.0, 1.0)) * rotate(DVec3::Z, 30.0).unwrap();
        let (t, n) = (DVec3::new(1.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 0.0));
        assert!((vector(&s, t)).dot(normal_matrix(&s) * n).abs() < 1e-14);
    }
}
