//! `<shape>` elements (`obj`, `ply`, `rectangle`, `cube`, `sphere`), their `<bsdf>` (`diffuse`,
//! `twosided`) or `<ref>`, and `<emitter type="area">`.

use super::xml::{Ctx, Params, R};
use super::{Bsdf, Geometry, ShapeDesc};
use crate::render::{mesh, transform};
use glam::{DMat4, DVec3};
use roxmltree::Node;

impl<'a, 'input: 'a> Ctx<'a, 'input> {
    /// `<bsdf type="diffuse">` or `<bsdf type="twosided">` (one or two one-sided BSDFs).
    pub(super) fn bsdf(&self, n: Node<'a, 'input>) -> R<Bsdf> {
        let t = self.plugin_type(n, &["diffuse", "twosided"])?;
        self.check_attrs(n, &["type", "id", "name"])?;
        let mut p = self.params(n)?;
        let b = if t == "diffuse" {
            let front = self
                .color(&mut p, "reflectance")?
                .unwrap_or(DVec3::splat(0.5));
            if let Some(c) = p.nested.first() {
                return Err(self.err(
                    *c,
                    format!(
                        "element {} is not allowed inside <bsdf type=\"diffuse\">",
                        Self::describe(*c)
                    ),
                ));
            }
            Bsdf { front, back: None }
        } else {
            let mut inner = vec![];
            for c in &p.nested {
                // Checked before descending: a deep nest of two-sided BSDFs must be rejected at
                // its first level, not recurse (and overflow the stack) first.
                if c.tag_name().name() == "bsdf"
                    && self.attr(*c, "type")?.as_deref() == Some("twosided")
                {
                    return Err(self.err(
                        *c,
                        "element <bsdf type=\"twosided\">: the nested BSDF must be one-sided",
                    ));
                }
                let b =
                    match c.tag_name().name() {
                        "bsdf" => self.bsdf(*c)?,
                        "ref" => self.bsdf_ref(*c)?,
                        other => return Err(self.err(
                            *c,
                            format!(
                                "element <{other}> is not allowed inside <bsdf type=\"twosided\">"
                            ),
                        )),
                    };
                if b.back.is_some() {
                    return Err(self.err(
                        *c,
                        "element <bsdf type=\"twosided\">: the nested BSDF must be one-sided",
                    ));
                }
                inner.push(b.front);
            }
            match inner.as_slice() {
                [f] => Bsdf {
                    front: *f,
                    back: Some(*f),
                },
                [f, b] => Bsdf {
                    front: *f,
                    back: Some(*b),
                },
                _ => return Err(self.err(
                    n,
                    format!(
                        "element <bsdf type=\"twosided\">: needs one or two nested BSDFs, got {}",
                        inner.len()
                    ),
                )),
            }
        };
        self.finish(n, &p)?;
        if b.front.max_element() > 1.0 || b.back.is_some_and(|c| c.max_element() > 1.0) {
            return Err(self.err(
                n,
                "element <bsdf>: reflectance above 1 is not energy-conserving",
            ));
        }
        Ok(b)
    }

    /// `<ref id>`: a BSDF declared earlier at scene level.
    fn bsdf_ref(&self, n: Node) -> R<Bsdf> {
        self.check_attrs(n, &["id", "name"])?;
        let id = self.req_attr(n, "id")?;
        self.bsdfs.get(&id).copied().ok_or_else(|| self.err(n, format!("element <ref>: attribute 'id': no BSDF with id '{id}' declared before this point")))
    }

    /// `<shape>`: its geometry in world space, material and emitter.
    pub(super) fn shape(&self, n: Node<'a, 'input>) -> R<ShapeDesc> {
        let t = self.plugin_type(n, &["obj", "ply", "rectangle", "cube", "sphere"])?;
        self.check_attrs(n, &["type", "id", "name"])?;
        let mut p = self.params(n)?;
        let to_world = self.transform(&mut p, "to_world")?;
        if !transform::is_affine_invertible(&to_world) {
            return Err(self.err(
                n,
                format!("element {}: to_world is singular", Self::describe(n)),
            ));
        }
        let geometry = match t.as_str() {
            "obj" | "ply" => self.mesh_file(n, &t, &mut p, &to_world)?,
            "rectangle" | "cube" => {
                let mut m = if t == "rectangle" {
                    mesh::rectangle()
                } else {
                    mesh::cube()
                };
                m.transform(&to_world);
                m.validate()
                    .map_err(|e| self.err(n, format!("element {}: {e}", Self::describe(n))))?;
                Geometry::Mesh(m)
            }
            _ => self.sphere(n, &mut p, &to_world)?,
        };
        self.finish(n, &p)?;
        let (bsdf, emitter) = self.shape_children(&p)?;
        Ok(ShapeDesc {
            geometry,
            bsdf,
            emitter,
            line: self.pos(n).0,
        })
    }

    /// An `obj` or `ply` mesh (`t`) from `filename`, moved to world space and validated.
    fn mesh_file(
        &self,
        n: Node<'a, 'input>,
        t: &str,
        p: &mut Params<'a, 'input>,
        to_world: &DMat4,
    ) -> R<Geometry> {
        let (fname, fnode) = self.string(p, "filename")?.ok_or_else(|| {
            self.err(
                n,
                format!(
                    "element {}: missing parameter 'filename'",
                    Self::describe(n)
                ),
            )
        })?;
        let face_normals = self.boolean(p, "face_normals", false)?;
        let path = self.dir.join(&fname);
        let loaded = if t == "obj" {
            mesh::load_obj(&path)
        } else {
            mesh::load_ply(&path)
        };
        let mut m = loaded.map_err(|e| {
            self.err(
                fnode,
                format!("element <string name=\"filename\">: attribute 'value': {e}"),
            )
        })?;
        m.transform(to_world);
        m.validate().map_err(|e| {
            self.err(
                fnode,
                format!(
                    "element <string name=\"filename\">: mesh {}: {e}",
                    path.display()
                ),
            )
        })?;
        if face_normals {
            m.normals.clear();
        } else if m.normals.is_empty() {
            m.recompute_vertex_normals();
        }
        Ok(Geometry::Mesh(m))
    }

    /// An analytic sphere: `center`, `radius`, under a similarity `to_world` only.
    fn sphere(
        &self,
        n: Node<'a, 'input>,
        p: &mut Params<'a, 'input>,
        to_world: &DMat4,
    ) -> R<Geometry> {
        let c0 = self.point(p, "center")?.unwrap_or(DVec3::ZERO);
        let r0 = self.float(p, "radius", Some(1.0))?.expect("default");
        if r0.is_nan() || r0 <= 0.0 {
            return Err(self.err(
                n,
                format!(
                    "element {}: radius {r0} must be positive",
                    Self::describe(n)
                ),
            ));
        }
        // A sphere stays a sphere only under a similarity transform.
        let lin = glam::DMat3::from_mat4(*to_world);
        let g = lin.transpose() * lin;
        let s2 = g.x_axis.x;
        let off = (g - glam::DMat3::from_diagonal(DVec3::splat(s2)))
            .to_cols_array()
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()));
        if off > 1e-9 * s2 {
            return Err(self.err(n, "element <shape type=\"sphere\">: to_world must be a similarity (rotation, uniform scale, translation)"));
        }
        let (center, radius) = (transform::point(to_world, c0), r0 * s2.sqrt());
        if !(center.abs().max_element() + radius <= mesh::MAX_COORDINATE) {
            return Err(self.err(
                n,
                format!(
                    "element <shape type=\"sphere\">: center {center} and radius {radius} reach beyond {:e} (the BVH works in f32)",
                    mesh::MAX_COORDINATE
                ),
            ));
        }
        Ok(Geometry::Sphere { center, radius })
    }

    /// The nested `<bsdf>`/`<ref>` (default: diffuse 0.5) and `<emitter>` of a shape.
    fn shape_children(&self, p: &Params<'a, 'input>) -> R<(Bsdf, Option<DVec3>)> {
        let mut bsdf = None;
        let mut emitter = None;
        for c in &p.nested {
            match c.tag_name().name() {
                "bsdf" | "ref" if bsdf.is_some() => return Err(self.err(*c, "element <shape>: a second BSDF")),
                "bsdf" => bsdf = Some(self.bsdf(*c)?),
                "ref" => bsdf = Some(self.bsdf_ref(*c)?),
                "emitter" if emitter.is_some() => return Err(self.err(*c, "element <shape>: a second emitter")),
                "emitter" => emitter = Some(self.area_emitter(*c)?),
                other => return Err(self.err(*c, format!("element <{other}> is not allowed inside <shape> (supported: bsdf, ref, emitter, and parameters)"))),
            }
        }
        let bsdf = bsdf.unwrap_or(Bsdf {
            front: DVec3::splat(0.5),
            back: None,
        });
        Ok((bsdf, emitter))
    }

    /// `<emitter type="area">` inside a shape: its required `radiance`.
    fn area_emitter(&self, c: Node<'a, 'input>) -> R<DVec3> {
        let et = self.plugin_type(c, &["area", "constant"])?;
        if et != "area" {
            return Err(self.err(
                c,
                "element <emitter type=\"constant\"> must be at scene level, not inside a <shape>",
            ));
        }
        self.check_attrs(c, &["type", "id", "name"])?;
        let mut q = self.params(c)?;
        let radiance = self.color(&mut q, "radiance")?.ok_or_else(|| {
            self.err(
                c,
                "element <emitter type=\"area\">: missing parameter 'radiance'",
            )
        })?;
        self.finish(c, &q)?;
        if let Some(x) = q.nested.first() {
            return Err(self.err(
                *x,
                format!(
                    "element {} is not allowed inside <emitter>",
                    Self::describe(*x)
                ),
            ));
        }
        Ok(radiance)
    }
}
