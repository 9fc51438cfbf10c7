//! The XML layer of the scene parser: the parse context ([`Ctx`]: file, document, `$name`
//! variables, named BSDFs) and the element-independent readers (attributes with substitution,
//! typed parameters, colours, vectors, transforms), each error naming file, line, element and
//! attribute.

use super::Bsdf;
use crate::render::RenderError;
use crate::render::transform;
use glam::{DMat4, DVec3};
use roxmltree::{Document, Node};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// What every element reader needs: where the text came from, the document, the `$name`
/// variables and the BSDFs declared so far (for `<ref id>`).
pub(super) struct Ctx<'a, 'input> {
    pub(super) file: &'a Path,
    pub(super) doc: &'a Document<'input>,
    pub(super) vars: HashMap<String, String>,
    pub(super) bsdfs: HashMap<String, Bsdf>,
    pub(super) dir: PathBuf,
}

pub(super) type R<T> = Result<T, RenderError>;

/// The parameters and nested plugins of one plugin element, consumed one by one so that leftovers
/// can be reported.
pub(super) struct Params<'a, 'input> {
    props: Vec<(String, Node<'a, 'input>, bool)>,
    pub(super) nested: Vec<Node<'a, 'input>>,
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
    pub(super) fn pos(&self, n: Node) -> (u32, u32) {
        let p = self.doc.text_pos_at(n.range().start);
        (p.row, p.col)
    }

    pub(super) fn err(&self, n: Node, msg: impl Into<String>) -> RenderError {
        let (line, col) = self.pos(n);
        RenderError::Scene {
            file: self.file.into(),
            line,
            col,
            msg: msg.into(),
        }
    }

    pub(super) fn describe(n: Node) -> String {
        let tag = n.tag_name().name();
        match (n.attribute("type"), n.attribute("name")) {
            (Some(t), _) => format!("<{tag} type=\"{t}\">"),
            (None, Some(nm)) => format!("<{tag} name=\"{nm}\">"),
            _ => format!("<{tag}>"),
        }
    }

    pub(super) fn check_attrs(&self, n: Node, allowed: &[&str]) -> R<()> {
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
    pub(super) fn attr(&self, n: Node, name: &str) -> R<Option<String>> {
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

    pub(super) fn req_attr(&self, n: Node, name: &str) -> R<String> {
        self.attr(n, name)?.ok_or_else(|| {
            self.err(
                n,
                format!("element {}: missing attribute '{name}'", Self::describe(n)),
            )
        })
    }

    pub(super) fn elements(n: Node<'a, 'input>) -> impl Iterator<Item = Node<'a, 'input>> {
        n.children().filter(|c| c.is_element())
    }

    pub(super) fn check_no_text(&self, n: Node) -> R<()> {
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

    pub(super) fn params(&self, n: Node<'a, 'input>) -> R<Params<'a, 'input>> {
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

    pub(super) fn take(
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

    pub(super) fn finish(&self, owner: Node, p: &Params) -> R<()> {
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

    pub(super) fn number(&self, n: Node, attr: &str, s: &str) -> R<f64> {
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

    pub(super) fn numbers(&self, n: Node, attr: &str, s: &str) -> R<Vec<f64>> {
        s.split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .map(|t| self.number(n, attr, t))
            .collect()
    }

    pub(super) fn value_float(&self, n: Node) -> R<f64> {
        self.check_attrs(n, &["name", "value"])?;
        let s = self.req_attr(n, "value")?;
        self.number(n, "value", &s)
    }

    pub(super) fn float(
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

    pub(super) fn integer(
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

    pub(super) fn positive_u32(
        &self,
        p: &mut Params<'a, 'input>,
        name: &str,
        default: u32,
    ) -> R<u32> {
        match self.integer(p, name)? {
            Some((v, n)) if v < 1 || v > u32::MAX as i64 => Err(self.err(n, format!("element <integer name=\"{name}\">: attribute 'value': {v} must be a positive integer"))),
            Some((v, _)) => Ok(v as u32),
            None => Ok(default),
        }
    }

    pub(super) fn string(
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

    pub(super) fn boolean(&self, p: &mut Params<'a, 'input>, name: &str, default: bool) -> R<bool> {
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
    pub(super) fn color(&self, p: &mut Params<'a, 'input>, name: &str) -> R<Option<DVec3>> {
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
    pub(super) fn vec3_attrs(&self, n: Node, extra: &[&str], default: f64) -> R<DVec3> {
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

    pub(super) fn point(&self, p: &mut Params<'a, 'input>, name: &str) -> R<Option<DVec3>> {
        match self.take(p, name, &["point", "vector"])? {
            Some(n) => Ok(Some(self.vec3_attrs(n, &["name"], 0.0)?)),
            None => Ok(None),
        }
    }

    pub(super) fn vec3_named(&self, n: Node, attr: &str) -> R<DVec3> {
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

    pub(super) fn transform(&self, p: &mut Params<'a, 'input>, name: &str) -> R<DMat4> {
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

    pub(super) fn plugin_type(&self, n: Node, supported: &[&str]) -> R<String> {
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
}
