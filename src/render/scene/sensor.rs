//! The `<sensor type="perspective">` element and its children `<film type="hdrfilm">` (with the
//! required box `<rfilter>`) and `<sampler>`.

use super::xml::{Ctx, Params, R};
use super::{CameraDesc, FilmDesc, FovAxis, SamplerDesc};
use crate::render::{mesh, transform};
use glam::DVec3;
use roxmltree::Node;

impl<'a, 'input: 'a> Ctx<'a, 'input> {
    /// `<sensor type="perspective">`: the camera, its film and sampler.
    pub(super) fn sensor(&self, n: Node<'a, 'input>) -> R<(CameraDesc, FilmDesc, SamplerDesc)> {
        self.plugin_type(n, &["perspective"])?;
        self.check_attrs(n, &["type", "id", "name"])?;
        let mut p = self.params(n)?;
        let (fov_deg, fov_axis) = self.fov(n, &mut p)?;
        let near_clip = self
            .float(&mut p, "near_clip", Some(0.01))?
            .expect("default");
        let far_clip = self
            .float(&mut p, "far_clip", Some(10000.0))?
            .expect("default");
        if !(near_clip > 0.0 && far_clip > near_clip) {
            return Err(self.err(n, format!("element <sensor>: need 0 < near_clip < far_clip, got {near_clip} and {far_clip}")));
        }
        let to_world = self.transform(&mut p, "to_world")?;
        if !transform::is_affine_invertible(&to_world) {
            return Err(self.err(n, "element <sensor>: to_world is singular"));
        }
        let origin = transform::point(&to_world, DVec3::ZERO);
        if !(origin.abs().max_element() <= mesh::MAX_COORDINATE) {
            return Err(self.err(
                n,
                format!(
                    "element <sensor>: the camera at {origin} lies beyond {:e} (the BVH works in f32)",
                    mesh::MAX_COORDINATE
                ),
            ));
        }
        self.finish(n, &p)?;
        let (film, sampler) = self.sensor_children(n, &p)?;
        Ok((
            CameraDesc {
                to_world,
                fov_deg,
                fov_axis,
                near_clip,
                far_clip,
            },
            film,
            sampler,
        ))
    }

    /// `fov` (required, degrees in (0, 180)) and `fov_axis` (default `x`).
    fn fov(&self, n: Node<'a, 'input>, p: &mut Params<'a, 'input>) -> R<(f64, FovAxis)> {
        let fov_node = self.take(p, "fov", &["float", "integer"])?;
        let fov_deg = match fov_node {
            Some(f) => {
                let v = self.value_float(f)?;
                if !(v > 0.0 && v < 180.0) {
                    return Err(self.err(f, format!("element <float name=\"fov\">: attribute 'value': degenerate camera: fov {v} must lie in (0, 180) degrees")));
                }
                v
            }
            None => {
                return Err(self.err(
                    n,
                    "element <sensor type=\"perspective\">: missing parameter 'fov' (degrees)",
                ));
            }
        };
        let fov_axis = match self.string(p, "fov_axis")? {
            None => FovAxis::X,
            Some((s, node)) => match s.as_str() {
                "x" => FovAxis::X,
                "y" => FovAxis::Y,
                "diagonal" => FovAxis::Diagonal,
                "smaller" => FovAxis::Smaller,
                "larger" => FovAxis::Larger,
                _ => return Err(self.err(node, format!("element <string name=\"fov_axis\">: attribute 'value': '{s}' (supported: x, y, diagonal, smaller, larger)"))),
            },
        };
        Ok((fov_deg, fov_axis))
    }

    /// The `<film>` (required) and `<sampler>` (default: independent, 4 spp) of a sensor.
    fn sensor_children(
        &self,
        n: Node<'a, 'input>,
        p: &Params<'a, 'input>,
    ) -> R<(FilmDesc, SamplerDesc)> {
        let mut film = None;
        let mut sampler = None;
        for c in &p.nested {
            match c.tag_name().name() {
                "film" if film.is_none() => film = Some(self.film(*c)?),
                "sampler" if sampler.is_none() => sampler = Some(self.sampler(*c)?),
                other => {
                    return Err(self.err(
                        *c,
                        format!("element <{other}> is not allowed (or repeated) inside <sensor>"),
                    ));
                }
            }
        }
        let film =
            film.ok_or_else(|| self.err(n, "element <sensor>: missing <film type=\"hdrfilm\">"))?;
        let sampler = sampler.unwrap_or(SamplerDesc {
            kind: "independent".into(),
            sample_count: 4,
            seed: None,
        });
        Ok((film, sampler))
    }

    /// `<film type="hdrfilm">`: size, pixel format, and the box reconstruction filter.
    fn film(&self, n: Node<'a, 'input>) -> R<FilmDesc> {
        self.plugin_type(n, &["hdrfilm"])?;
        self.check_attrs(n, &["type", "id", "name"])?;
        let mut p = self.params(n)?;
        let width = self.positive_u32(&mut p, "width", 768)?;
        let height = self.positive_u32(&mut p, "height", 576)?;
        if let Some((s, node)) = self.string(&mut p, "pixel_format")?
            && s != "rgb"
            && s != "rgba"
        {
            return Err(self.err(node, format!("element <string name=\"pixel_format\">: attribute 'value': '{s}' (supported: rgb, rgba)")));
        }
        self.finish(n, &p)?;
        let mut has_box = false;
        for c in &p.nested {
            if c.tag_name().name() != "rfilter" || has_box {
                return Err(self.err(
                    *c,
                    format!(
                        "element {} is not allowed (or repeated) inside <film>",
                        Self::describe(*c)
                    ),
                ));
            }
            self.plugin_type(*c, &["box"])?;
            self.check_attrs(*c, &["type", "id", "name"])?;
            let q = self.params(*c)?;
            self.finish(*c, &q)?;
            if let Some(x) = q.nested.first() {
                return Err(self.err(*x, "element <rfilter> takes no children"));
            }
            has_box = true;
        }
        if !has_box {
            return Err(self.err(n, "element <film type=\"hdrfilm\">: missing <rfilter type=\"box\"/> (Mitsuba's default filter is a Gaussian, which mcverify does not implement)"));
        }
        if width as u64 * height as u64 > crate::render::MAX_PIXELS {
            return Err(self.err(
                n,
                format!(
                    "element <film>: {width} x {height} pixels is too large (the limit is {} pixels, 4096 x 4096)",
                    crate::render::MAX_PIXELS
                ),
            ));
        }
        Ok(FilmDesc { width, height })
    }

    /// `<sampler>`: one of the names of [`crate::render::samplers::NAMES`], `sample_count`, `seed`.
    fn sampler(&self, n: Node<'a, 'input>) -> R<SamplerDesc> {
        let kind = self.plugin_type(n, crate::render::samplers::NAMES)?;
        self.check_attrs(n, &["type", "id", "name"])?;
        let mut p = self.params(n)?;
        let sample_count = match self.integer(&mut p, "sample_count")? {
            Some((v, node)) if v < 1 || v > crate::render::MAX_SPP as i64 => {
                return Err(self.err(
                    node,
                    format!(
                        "element <integer name=\"sample_count\">: attribute 'value': {v} is out of range 1..={}",
                        crate::render::MAX_SPP
                    ),
                ));
            }
            Some((v, _)) => v as u32,
            None => 4,
        };
        let seed = match self.integer(&mut p, "seed")? {
            Some((v, node)) if v < 0 => {
                return Err(self.err(
                    node,
                    "element <integer name=\"seed\">: attribute 'value': must be >= 0",
                ));
            }
            Some((v, _)) => Some(v as u64),
            None => None,
        };
        self.finish(n, &p)?;
        if let Some(c) = p.nested.first() {
            return Err(self.err(
                *c,
                format!(
                    "element {} is not allowed inside <sampler>",
                    Self::describe(*c)
                ),
            ));
        }
        Ok(SamplerDesc {
            kind,
            sample_count,
            seed,
        })
    }
}
