//! The documented subset of Mitsuba 3's XML scene format that mcverify reads.
//!
//! The same file renders in Mitsuba 3 and in mcverify. Supported (everything else is an error that
//! names the file, line, element and attribute; nothing is silently ignored):
//!
//! | element | types and parameters |
//! |---|---|
//! | `<scene version=..>` | children below; `<default name value>` and `$name` substitution in any attribute (overridable by the caller, like Mitsuba's `-D name=value`) |
//! | `<integrator>` | `direct` (optional `emitter_samples`, `bsdf_samples`, which must be 1): informational, the command line picks the estimator |
//! | `<sensor>` | `perspective`: `fov` (degrees, 0 < fov < 180), `fov_axis` (`x` default, `y`, `diagonal`, `smaller`, `larger`), `near_clip` (0.01), `far_clip` (10000), `to_world`; children `sampler`, `film` |
//! | `<sampler>` | `independent` (and the samplers of [`crate::render::samplers::NAMES`]): `sample_count`, `seed` |
//! | `<film>` | `hdrfilm`: `width`, `height` (default 768 x 576, as Mitsuba), `pixel_format` (`rgb`/`rgba`), a required `<rfilter type="box"/>` (Mitsuba's default is a Gaussian, which mcverify does not implement) |
//! | `<shape>` | `obj`, `ply` (`filename`, `face_normals`), `rectangle`, `cube`, `sphere` (`center`, `radius`); all with `to_world`; children one `bsdf` or `ref`, one `emitter type="area"` |
//! | `<bsdf>` | `diffuse` (`reflectance`: rgb or float, default 0.5), `twosided` (one nested BSDF for both sides, or two: front, back); `id` for `<ref id>` |
//! | `<emitter>` | `area` (`radiance`, inside a shape), `constant` (`radiance`, default 1, top level) |
//! | `<transform name="to_world">` | `lookat` (origin, target, up), `translate`, `rotate` (axis + angle in degrees), `scale`, `matrix` (16 numbers, row-major) |
//!
//! Shapes are converted to world space on load. A shape without a BSDF gets Mitsuba's default,
//! diffuse with reflectance 0.5. A mesh without normals gets Mitsuba's angle-weighted vertex
//! normals unless `face_normals` is true (see [`crate::render::mesh`]).

use super::RenderError;
use super::mesh::{self, TriMesh};
use super::transform;
use glam::{DMat4, DVec3};
use roxmltree::{Document, Node};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Which image axis `fov` spans.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FovAxis {
    /// Horizontal (Mitsuba's default).
    X,
    /// Vertical.
    Y,
    /// The image diagonal.
    Diagonal,
    /// The shorter image axis.
    Smaller,
    /// The longer image axis.
    Larger,
}

/// A perspective pinhole camera.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraDesc {
    /// Camera-to-world map (camera looks along +z, +y up, +x to the image's left).
    pub to_world: DMat4,
    /// Field of view in degrees along [`CameraDesc::fov_axis`].
    pub fov_deg: f64,
    /// The axis of `fov_deg`.
    pub fov_axis: FovAxis,
    /// Near clip distance (along the view axis).
    pub near_clip: f64,
    /// Far clip distance (along the view axis).
    pub far_clip: f64,
}

/// Film resolution (box reconstruction filter of radius one half pixel).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FilmDesc {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
}

/// The scene's sampler choice.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SamplerDesc {
    /// Sampler name (`independent`, ...).
    pub kind: String,
    /// Samples per pixel.
    pub sample_count: u32,
    /// Seed, if given.
    pub seed: Option<u64>,
}

/// A diffuse BSDF: albedo on the front side, and on the back side only if two-sided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bsdf {
    /// Reflectance seen from the front (the side the shading normal points to).
    pub front: DVec3,
    /// Reflectance seen from behind; `None` means black (Mitsuba's one-sided `diffuse`).
    pub back: Option<DVec3>,
}

/// Shape geometry in world space.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Triangles.
    Mesh(TriMesh),
    /// An analytic sphere; its front side faces outward.
    Sphere {
        /// Centre.
        center: DVec3,
        /// Radius (> 0).
        radius: f64,
    },
}

/// One shape with its material and optional area emitter.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeDesc {
    /// World-space geometry.
    pub geometry: Geometry,
    /// Material.
    pub bsdf: Bsdf,
    /// Radiance of an area emitter on the front side, if any.
    pub emitter: Option<DVec3>,
    /// Line of the `<shape>` element.
    pub line: u32,
}

/// A parsed scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneDesc {
    /// The file it came from.
    pub file: PathBuf,
    /// Camera.
    pub camera: CameraDesc,
    /// Film.
    pub film: FilmDesc,
    /// Sampler.
    pub sampler: SamplerDesc,
    /// Shapes.
    pub shapes: Vec<ShapeDesc>,
    /// Radiance of a constant environment emitter, if any.
    pub environment: Option<DVec3>,
}

impl SceneDesc {
    /// Read and parse a scene file; `defines` override `<default>` values (`name -> value`).
    pub fn load(path: &Path, defines: &[(String, String)]) -> Result<SceneDesc, RenderError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| RenderError::file(path, format!("cannot read scene: {e}")))?;
        SceneDesc::parse(&text, path, defines)
    }

    /// Parse scene text; relative mesh paths are resolved against `path`'s directory.
    pub fn parse(
        text: &str,
        path: &Path,
        defines: &[(String, String)],
    ) -> Result<SceneDesc, RenderError> {
        let doc = Document::parse(text).map_err(|e| {
            let p = e.pos();
            RenderError::Scene {
                file: path.into(),
                line: p.row,
                col: p.col,
                msg: format!("malformed XML: {e}"),
            }
        })?;
        let mut cx = Ctx {
            file: path,
            doc: &doc,
            vars: HashMap::new(),
            bsdfs: HashMap::new(),
            dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        };
        cx.scene(defines)
    }

    /// Number of triangles over all meshes.
    pub fn triangle_count(&self) -> usize {
        self.shapes
            .iter()
            .map(|s| {
                if let Geometry::Mesh(m) = &s.geometry {
                    m.triangles.len()
                } else {
                    0
                }
            })
            .sum()
    }
}

struct Ctx<'a, 'input> {
    file: &'a Path,
    doc: &'a Document<'input>,
    vars: HashMap<String, String>,
    bsdfs: HashMap<String, Bsdf>,
    dir: PathBuf,
}

type R<T> = Result<T, RenderError>;

/// The parameters and nested plugins of one plugin element, consumed one by one so that leftovers
/// can be reported.
struct Params<'a, 'input> {
    props: Vec<(String, Node<'a, 'input>, bool)>,
    nested: Vec<Node<'a, 'input>>,
}

const PROP_TAGS: &[&str] = &[
    "float",
    "integer",
    "boolean",
    "string",
    "rgb",
    "point",
    "vector",
    "transform",
    "spectrum",
];

impl<'a, 'input: 'a> Ctx<'a, 'input> {
    fn pos(&self, n: Node) -> (u32, u32) {
        let p = self.doc.text_pos_at(n.range().start);
        (p.row, p.col)
    }

    fn err(&self, n: Node, msg: impl Into<String>) -> RenderError {
        let (line, col) = self.pos(n);
        RenderError::Scene {
            file: self.file.into(),
            line,
            col,
            msg: msg.into(),
        }
    }

    fn describe(n: Node) -> String {
        let tag = n.tag_name().name();
        match (n.attribute("type"), n.attribute("name")) {
            (Some(t), _) => format!("<{tag} type=\"{t}\">"),
            (None, Some(nm)) => format!("<{tag} name=\"{nm}\">"),
            _ => format!("<{tag}>"),
        }
    }

    fn check_attrs(&self, n: Node, allowed: &[&str]) -> R<()> {
        for a in n.attributes() {
            if !allowed.contains(&a.name()) {
                return Err(self.err(
                    n,
                    format!(
                        "element {}: unknown attribute '{}' (allowed: {})",
                        Self::describe(n),
                        a.name(),
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Attribute value after `$name` substitution.
    fn attr(&self, n: Node, name: &str) -> R<Option<String>> {
        let Some(raw) = n.attribute(name) else {
            return Ok(None);
        };
        let mut out = String::with_capacity(raw.len());
        let mut rest = raw;
        while let Some(i) = rest.find('$') {
            out.push_str(&rest[..i]);
            let after = &rest[i + 1..];
            let len = after
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(after.len());
            let var = &after[..len];
            let v = self.vars.get(var).ok_or_else(|| self.err(n, format!("element {}: attribute '{name}': undefined parameter ${var} (declare it with <default name=\"{var}\" value=\"...\"/>)", Self::describe(n))))?;
            out.push_str(v);
            rest = &after[len..];
        }
        out.push_str(rest);
        Ok(Some(out))
    }

    fn req_attr(&self, n: Node, name: &str) -> R<String> {
        self.attr(n, name)?.ok_or_else(|| {
            self.err(
                n,
                format!("element {}: missing attribute '{name}'", Self::describe(n)),
            )
        })
    }

    fn elements(n: Node<'a, 'input>) -> impl Iterator<Item = Node<'a, 'input>> {
        n.children().filter(|c| c.is_element())
    }

    fn check_no_text(&self, n: Node) -> R<()> {
        for c in n.children() {
            if c.is_text() && !c.text().unwrap_or("").trim().is_empty() {
                return Err(self.err(
                    c,
                    format!(
                        "element {}: unexpected text '{}'",
                        Self::describe(n),
                        c.text().unwrap_or("").trim()
                    ),
                ));
            }
        }
        Ok(())
    }

    fn params(&self, n: Node<'a, 'input>) -> R<Params<'a, 'input>> {
        self.check_no_text(n)?;
        let mut p = Params {
            props: vec![],
            nested: vec![],
        };
        for c in Self::elements(n) {
            let tag = c.tag_name().name();
            if PROP_TAGS.contains(&tag) {
                let name = self.req_attr(c, "name")?;
                if p.props.iter().any(|(nm, _, _)| *nm == name) {
                    return Err(self.err(
                        c,
                        format!(
                            "element {}: parameter '{name}' given twice",
                            Self::describe(n)
                        ),
                    ));
                }
                p.props.push((name, c, false));
            } else {
                p.nested.push(c);
            }
        }
        Ok(p)
    }

    fn take(
        &self,
        p: &mut Params<'a, 'input>,
        name: &str,
        tags: &[&str],
    ) -> R<Option<Node<'a, 'input>>> {
        for (nm, node, used) in &mut p.props {
            if nm == name {
                let tag = node.tag_name().name();
                if !tags.contains(&tag) {
                    return Err(self.err(*node, format!("element <{tag} name=\"{name}\">: parameter '{name}' must be given as <{}>", tags.join("> or <"))));
                }
                *used = true;
                return Ok(Some(*node));
            }
        }
        Ok(None)
    }

    fn finish(&self, owner: Node, p: &Params) -> R<()> {
        if let Some((name, node, _)) = p.props.iter().find(|(_, _, used)| !used) {
            return Err(self.err(
                *node,
                format!(
                    "element {}: unsupported parameter '{name}' (<{} name=\"{name}\">) for {}",
                    Self::describe(*node),
                    node.tag_name().name(),
                    Self::describe(owner)
                ),
            ));
        }
        Ok(())
    }

    fn number(&self, n: Node, attr: &str, s: &str) -> R<f64> {
        let v: f64 = s.trim().parse().map_err(|_| {
            self.err(
                n,
                format!(
                    "element {}: attribute '{attr}': '{s}' is not a number",
                    Self::describe(n)
                ),
            )
        })?;
        if !v.is_finite() {
            return Err(self.err(
                n,
                format!(
                    "element {}: attribute '{attr}': '{s}' is not finite",
                    Self::describe(n)
                ),
            ));
        }
        Ok(v)
    }

    fn numbers(&self, n: Node, attr: &str, s: &str) -> R<Vec<f64>> {
        s.split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .map(|t| self.number(n, attr, t))
            .collect()
    }

    fn value_float(&self, n: Node) -> R<f64> {
        self.check_attrs(n, &["name", "value"])?;
        let s = self.req_attr(n, "value")?;
        self.number(n, "value", &s)
    }

    fn float(
        &self,
        p: &mut Params<'a, 'input>,
        name: &str,
        default: Option<f64>,
    ) -> R<Option<f64>> {
        match self.take(p, name, &["float", "integer"])? {
            Some(n) => Ok(Some(self.value_float(n)?)),
            None => Ok(default),
        }
    }

    fn integer(
        &self,
        p: &mut Params<'a, 'input>,
        name: &str,
    ) -> R<Option<(i64, Node<'a, 'input>)>> {
        match self.take(p, name, &["integer"])? {
            Some(n) => {
                self.check_attrs(n, &["name", "value"])?;
                let s = self.req_attr(n, "value")?;
                let v: i64 = s.trim().parse().map_err(|_| {
                    self.err(
                        n,
                        format!(
                            "element {}: attribute 'value': '{s}' is not an integer",
                            Self::describe(n)
                        ),
                    )
                })?;
                Ok(Some((v, n)))
            }
            None => Ok(None),
        }
    }

    fn positive_u32(&self, p: &mut Params<'a, 'input>, name: &str, default: u32) -> R<u32> {
        match self.integer(p, name)? {
            Some((v, n)) if v < 1 || v > u32::MAX as i64 => Err(self.err(n, format!("element <integer name=\"{name}\">: attribute 'value': {v} must be a positive integer"))),
            Some((v, _)) => Ok(v as u32),
            None => Ok(default),
        }
    }

    fn string(
        &self,
        p: &mut Params<'a, 'input>,
        name: &str,
    ) -> R<Option<(String, Node<'a, 'input>)>> {
        match self.take(p, name, &["string"])? {
            Some(n) => {
                self.check_attrs(n, &["name", "value"])?;
                Ok(Some((self.req_attr(n, "value")?, n)))
            }
            None => Ok(None),
        }
    }

    fn boolean(&self, p: &mut Params<'a, 'input>, name: &str, default: bool) -> R<bool> {
        match self.take(p, name, &["boolean"])? {
            Some(n) => {
                self.check_attrs(n, &["name", "value"])?;
                match self.req_attr(n, "value")?.trim() {
                    "true" => Ok(true),
                    "false" => Ok(false),
                    s => Err(self.err(n, format!("element <boolean name=\"{name}\">: attribute 'value': '{s}' is not true or false"))),
                }
            }
            None => Ok(default),
        }
    }

    /// A colour: `<rgb value="r, g, b">` (or one value for grey) or `<float value>`.
    fn color(&self, p: &mut Params<'a, 'input>, name: &str) -> R<Option<DVec3>> {
        let Some(n) = self.take(p, name, &["rgb", "float"])? else {
            return Ok(None);
        };
        self.check_attrs(n, &["name", "value"])?;
        let s = self.req_attr(n, "value")?;
        let v = self.numbers(n, "value", &s)?;
        let c = match v.as_slice() {
            [g] => DVec3::splat(*g),
            [r, g, b] => DVec3::new(*r, *g, *b),
            _ => {
                return Err(self.err(
                    n,
                    format!(
                        "element {}: attribute 'value': expected 1 or 3 numbers, got {}",
                        Self::describe(n),
                        v.len()
                    ),
                ));
            }
        };
        if c.min_element() < 0.0 {
            return Err(self.err(
                n,
                format!(
                    "element {}: attribute 'value': negative colour",
                    Self::describe(n)
                ),
            ));
        }
        Ok(Some(c))
    }

    /// A 3-vector from `value="x, y, z"` or attributes `x`, `y`, `z` (missing ones = `default`).
    fn vec3_attrs(&self, n: Node, extra: &[&str], default: f64) -> R<DVec3> {
        let mut allowed = vec!["x", "y", "z", "value"];
        allowed.extend_from_slice(extra);
        self.check_attrs(n, &allowed)?;
        if let Some(s) = self.attr(n, "value")? {
            if n.attribute("x").is_some()
                || n.attribute("y").is_some()
                || n.attribute("z").is_some()
            {
                return Err(self.err(
                    n,
                    format!(
                        "element {}: give either 'value' or 'x'/'y'/'z'",
                        Self::describe(n)
                    ),
                ));
            }
            let v = self.numbers(n, "value", &s)?;
            return match v.as_slice() {
                [a] => Ok(DVec3::splat(*a)),
                [a, b, c] => Ok(DVec3::new(*a, *b, *c)),
                _ => Err(self.err(
                    n,
                    format!(
                        "element {}: attribute 'value': expected 3 numbers, got {}",
                        Self::describe(n),
                        v.len()
                    ),
                )),
            };
        }
        let mut c = [default; 3];
        for (k, a) in ["x", "y", "z"].iter().enumerate() {
            if let Some(s) = self.attr(n, a)? {
                c[k] = self.number(n, a, &s)?;
            }
        }
        Ok(DVec3::from_array(c))
    }

    fn point(&self, p: &mut Params<'a, 'input>, name: &str) -> R<Option<DVec3>> {
        match self.take(p, name, &["point", "vector"])? {
            Some(n) => Ok(Some(self.vec3_attrs(n, &["name"], 0.0)?)),
            None => Ok(None),
        }
    }

    fn vec3_named(&self, n: Node, attr: &str) -> R<DVec3> {
        let s = self.req_attr(n, attr)?;
        let v = self.numbers(n, attr, &s)?;
        match v.as_slice() {
            [a, b, c] => Ok(DVec3::new(*a, *b, *c)),
            _ => Err(self.err(
                n,
                format!(
                    "element {}: attribute '{attr}': expected 3 numbers, got {}",
                    Self::describe(n),
                    v.len()
                ),
            )),
        }
    }

    fn transform(&self, p: &mut Params<'a, 'input>, name: &str) -> R<DMat4> {
        let Some(t) = self.take(p, name, &["transform"])? else {
            return Ok(DMat4::IDENTITY);
        };
        self.check_attrs(t, &["name"])?;
        self.check_no_text(t)?;
        let mut m = DMat4::IDENTITY;
        for op in Self::elements(t) {
            let tag = op.tag_name().name();
            let step = match tag {
                "lookat" => {
                    self.check_attrs(op, &["origin", "target", "up"])?;
                    let (o, tg, up) = (self.vec3_named(op, "origin")?, self.vec3_named(op, "target")?, self.vec3_named(op, "up")?);
                    transform::look_at(o, tg, up).map_err(|e| self.err(op, format!("element <lookat>: {e}")))?
                }
                "translate" => transform::translate(self.vec3_attrs(op, &[], 0.0)?),
                "scale" => {
                    let s = self.vec3_attrs(op, &[], 1.0)?;
                    if s.x == 0.0 || s.y == 0.0 || s.z == 0.0 {
                        return Err(self.err(op, "element <scale>: a zero scale factor makes the transform singular"));
                    }
                    transform::scale(s)
                }
                "rotate" => {
                    let axis = self.vec3_attrs(op, &["angle"], 0.0)?;
                    let a = self.req_attr(op, "angle")?;
                    let angle = self.number(op, "angle", &a)?;
                    transform::rotate(axis, angle).map_err(|e| self.err(op, format!("element <rotate>: {e}")))?
                }
                "matrix" => {
                    self.check_attrs(op, &["value"])?;
                    let s = self.req_attr(op, "value")?;
                    let v = self.numbers(op, "value", &s)?;
                    let mm = match v.len() {
                        16 => transform::from_rows(&v.clone().try_into().expect("16")),
                        9 => transform::from_rows(&[v[0], v[1], v[2], 0.0, v[3], v[4], v[5], 0.0, v[6], v[7], v[8], 0.0, 0.0, 0.0, 0.0, 1.0]),
                        k => return Err(self.err(op, format!("element <matrix>: attribute 'value': expected 16 (or 9) numbers, got {k}"))),
                    };
                    if !transform::is_affine_invertible(&mm) {
                        return Err(self.err(op, "element <matrix>: not an invertible affine matrix (last row must be 0 0 0 1)"));
                    }
                    mm
                }
                other => return Err(self.err(op, format!("element <{other}> is not a transform operation (supported: lookat, translate, rotate, scale, matrix)"))),
            };
            m = step * m;
        }
        Ok(m)
    }

    fn plugin_type(&self, n: Node, supported: &[&str]) -> R<String> {
        let t = self.req_attr(n, "type")?;
        if !supported.contains(&t.as_str()) {
            return Err(self.err(
                n,
                format!(
                    "element <{}>: attribute 'type': unknown plugin type '{t}' (supported: {})",
                    n.tag_name().name(),
                    supported.join(", ")
                ),
            ));
        }
        Ok(t)
    }

    fn scene(&mut self, defines: &[(String, String)]) -> R<SceneDesc> {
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
        // Defaults first (Mitsuba resolves them before anything else), then caller overrides.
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
                    let t = self.plugin_type(c, &["constant", "area"])?;
                    if t == "area" {
                        return Err(self.err(c, "element <emitter type=\"area\"> must be inside a <shape>"));
                    }
                    if environment.is_some() {
                        return Err(self.err(c, "element <emitter type=\"constant\">: a second environment emitter (only one is supported)"));
                    }
                    self.check_attrs(c, &["type", "id", "name"])?;
                    let mut p = self.params(c)?;
                    let radiance = self.color(&mut p, "radiance")?.unwrap_or(DVec3::ONE);
                    self.finish(c, &p)?;
                    if let Some(n) = p.nested.first() {
                        return Err(self.err(*n, format!("element {} is not allowed inside <emitter type=\"constant\">", Self::describe(*n))));
                    }
                    environment = Some(radiance);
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

    fn sensor(&self, n: Node<'a, 'input>) -> R<(CameraDesc, FilmDesc, SamplerDesc)> {
        self.plugin_type(n, &["perspective"])?;
        self.check_attrs(n, &["type", "id", "name"])?;
        let mut p = self.params(n)?;
        let fov_node = self.take(&mut p, "fov", &["float", "integer"])?;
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
        let fov_axis = match self.string(&mut p, "fov_axis")? {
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
        if width as u64 * height as u64 > super::MAX_PIXELS {
            return Err(self.err(
                n,
                format!(
                    "element <film>: {width} x {height} pixels is too large (the limit is {} pixels, 4096 x 4096)",
                    super::MAX_PIXELS
                ),
            ));
        }
        Ok(FilmDesc { width, height })
    }

    fn sampler(&self, n: Node<'a, 'input>) -> R<SamplerDesc> {
        let kind = self.plugin_type(n, super::samplers::NAMES)?;
        self.check_attrs(n, &["type", "id", "name"])?;
        let mut p = self.params(n)?;
        let sample_count = match self.integer(&mut p, "sample_count")? {
            Some((v, node)) if v < 1 || v > super::MAX_SPP as i64 => {
                return Err(self.err(
                    node,
                    format!(
                        "element <integer name=\"sample_count\">: attribute 'value': {v} is out of range 1..={}",
                        super::MAX_SPP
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

    fn bsdf(&self, n: Node<'a, 'input>) -> R<Bsdf> {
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

    fn bsdf_ref(&self, n: Node) -> R<Bsdf> {
        self.check_attrs(n, &["id", "name"])?;
        let id = self.req_attr(n, "id")?;
        self.bsdfs.get(&id).copied().ok_or_else(|| self.err(n, format!("element <ref>: attribute 'id': no BSDF with id '{id}' declared before this point")))
    }

    fn shape(&self, n: Node<'a, 'input>) -> R<ShapeDesc> {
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
            "obj" | "ply" => {
                let (fname, fnode) = self.string(&mut p, "filename")?.ok_or_else(|| {
                    self.err(
                        n,
                        format!(
                            "element {}: missing parameter 'filename'",
                            Self::describe(n)
                        ),
                    )
                })?;
                let face_normals = self.boolean(&mut p, "face_normals", false)?;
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
                m.transform(&to_world);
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
                Geometry::Mesh(m)
            }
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
            _ => {
                let c0 = self.point(&mut p, "center")?.unwrap_or(DVec3::ZERO);
                let r0 = self.float(&mut p, "radius", Some(1.0))?.expect("default");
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
                let lin = glam::DMat3::from_mat4(to_world);
                let g = lin.transpose() * lin;
                let s2 = g.x_axis.x;
                let off = (g - glam::DMat3::from_diagonal(DVec3::splat(s2)))
                    .to_cols_array()
                    .iter()
                    .fold(0.0f64, |a, v| a.max(v.abs()));
                if off > 1e-9 * s2 {
                    return Err(self.err(n, "element <shape type=\"sphere\">: to_world must be a similarity (rotation, uniform scale, translation)"));
                }
                let (center, radius) = (transform::point(&to_world, c0), r0 * s2.sqrt());
                if !(center.abs().max_element() + radius <= mesh::MAX_COORDINATE) {
                    return Err(self.err(
                        n,
                        format!(
                            "element <shape type=\"sphere\">: center {center} and radius {radius} reach beyond {:e} (the BVH works in f32)",
                            mesh::MAX_COORDINATE
                        ),
                    ));
                }
                Geometry::Sphere { center, radius }
            }
        };
        self.finish(n, &p)?;
        let mut bsdf = None;
        let mut emitter = None;
        for c in &p.nested {
            match c.tag_name().name() {
                "bsdf" | "ref" if bsdf.is_some() => return Err(self.err(*c, "element <shape>: a second BSDF")),
                "bsdf" => bsdf = Some(self.bsdf(*c)?),
                "ref" => bsdf = Some(self.bsdf_ref(*c)?),
                "emitter" if emitter.is_some() => return Err(self.err(*c, "element <shape>: a second emitter")),
                "emitter" => {
                    let et = self.plugin_type(*c, &["area", "constant"])?;
                    if et != "area" {
                        return Err(self.err(*c, "element <emitter type=\"constant\"> must be at scene level, not inside a <shape>"));
                    }
                    self.check_attrs(*c, &["type", "id", "name"])?;
                    let mut q = self.params(*c)?;
                    let radiance = self.color(&mut q, "radiance")?.ok_or_else(|| self.err(*c, "element <emitter type=\"area\">: missing parameter 'radiance'"))?;
                    self.finish(*c, &q)?;
                    if let Some(x) = q.nested.first() {
                        return Err(self.err(*x, format!("element {} is not allowed inside <emitter>", Self::describe(*x))));
                    }
                    emitter = Some(radiance);
                }
                other => return Err(self.err(*c, format!("element <{other}> is not allowed inside <shape> (supported: bsdf, ref, emitter, and parameters)"))),
            }
        }
        let bsdf = bsdf.unwrap_or(Bsdf {
            front: DVec3::splat(0.5),
            back: None,
        });
        Ok(ShapeDesc {
            geometry,
            bsdf,
            emitter,
            line: self.pos(n).0,
        })
    }
}
