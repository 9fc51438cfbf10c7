//! The `<scene>` element: `<default>` values (resolved first, then the caller's overrides), the
//! top-level children in file order, the informational `<integrator>` and the constant
//! environment emitter.

use super::SceneDesc;
use super::xml::{Ctx, R};
use glam::DVec3;
use roxmltree::Node;

impl<'a, 'input: 'a> Ctx<'a, 'input> {
    /// The `<scene>` root: defaults, then each child in file order.
    pub(super) fn scene(&mut self, defines: &[(String, String)]) -> R<SceneDesc> {
        let root = self.doc.root_element();
        if root.tag_name().name() != "scene" {
            return Err(self.err(
                root,
                format!(
                    "root element is <{}>, expected <scene>",
                    root.tag_name().name()
                ),
            ));
        }
        self.check_attrs(root, &["version"])?;
        self.check_no_text(root)?;
        self.defaults(root, defines)?;
        let mut sensor = None;
        let mut shapes = vec![];
        let mut environment = None;
        for c in Self::elements(root) {
            match c.tag_name().name() {
                "default" => {}
                "integrator" => self.integrator(c)?,
                "sensor" => {
                    if sensor.is_some() {
                        return Err(self.err(c, "element <sensor>: a second sensor (only one is supported)"));
                    }
                    sensor = Some(self.sensor(c)?);
                }
                "shape" => shapes.push(self.shape(c)?),
                "bsdf" => {
                    let id = self.attr(c, "id")?.ok_or_else(|| self.err(c, "element <bsdf> at scene level needs an 'id' attribute"))?;
                    let b = self.bsdf(c)?;
                    self.bsdfs.insert(id, b);
                }
                "emitter" => {
                    let first = environment.is_none();
                    environment = Some(self.constant_emitter(c, first)?);
                }
                other => return Err(self.err(c, format!("unknown element <{other}> in <scene> (supported: default, integrator, sensor, shape, bsdf, emitter)"))),
            }
        }
        let (camera, film, sampler) =
            sensor.ok_or_else(|| self.err(root, "the scene has no <sensor>"))?;
        Ok(SceneDesc {
            file: self.file.into(),
            camera,
            film,
            sampler,
            shapes,
            environment,
        })
    }

    /// `<default name value>` elements (Mitsuba resolves them before anything else), then the
    /// caller's overrides on top.
    fn defaults(&mut self, root: Node<'a, 'input>, defines: &[(String, String)]) -> R<()> {
        for d in Self::elements(root).filter(|c| c.tag_name().name() == "default") {
            self.check_attrs(d, &["name", "value"])?;
            let name = d
                .attribute("name")
                .ok_or_else(|| self.err(d, "element <default>: missing attribute 'name'"))?;
            let value = d
                .attribute("value")
                .ok_or_else(|| self.err(d, "element <default>: missing attribute 'value'"))?;
            self.vars.insert(name.to_string(), value.to_string());
        }
        for (k, v) in defines {
            self.vars.insert(k.clone(), v.clone());
        }
        Ok(())
    }

    /// A top-level `<emitter>`: only `constant`, and only one (`first` is false for a second).
    fn constant_emitter(&self, c: Node<'a, 'input>, first: bool) -> R<DVec3> {
        let t = self.plugin_type(c, &["constant", "area"])?;
        if t == "area" {
            return Err(self.err(
                c,
                "element <emitter type=\"area\"> must be inside a <shape>",
            ));
        }
        if !first {
            return Err(self.err(c, "element <emitter type=\"constant\">: a second environment emitter (only one is supported)"));
        }
        self.check_attrs(c, &["type", "id", "name"])?;
        let mut p = self.params(c)?;
        let radiance = self.color(&mut p, "radiance")?.unwrap_or(DVec3::ONE);
        self.finish(c, &p)?;
        if let Some(n) = p.nested.first() {
            return Err(self.err(
                *n,
                format!(
                    "element {} is not allowed inside <emitter type=\"constant\">",
                    Self::describe(*n)
                ),
            ));
        }
        Ok(radiance)
    }

    /// `<integrator type="direct">`: informational (the command line picks the estimator).
    fn integrator(&self, n: Node<'a, 'input>) -> R<()> {
        self.plugin_type(n, &["direct"])?;
        self.check_attrs(n, &["type", "id", "name"])?;
        let mut p = self.params(n)?;
        for name in ["emitter_samples", "bsdf_samples"] {
            if let Some((v, node)) = self.integer(&mut p, name)?
                && v != 1
            {
                return Err(self.err(node, format!("element <integer name=\"{name}\">: attribute 'value': only 1 is supported (one light and one BSDF sample per camera sample)")));
            }
        }
        if let Some(c) = p.nested.first() {
            return Err(self.err(
                *c,
                format!(
                    "element {} is not allowed inside <integrator>",
                    Self::describe(*c)
                ),
            ));
        }
        self.finish(n, &p)
    }
}
