//! Planted environment-map bugs: the procedural lat-long map with one defect each (the table or
//! the pdf missing sin theta, a half-texel offset, a flipped v), rejected by the chi-square gate
//! through the same code path as every warp.

use super::super::*;
use glam::{DVec2, DVec3};

/// The ways an environment-map sampler goes wrong (see [`envmap_bugs`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnvMapDefect {
    /// Sampled from the table `L` without sin theta; the pdf claimed is the correct one.
    TableMissingSin,
    /// Sampled correctly; the pdf returns `p(x, y) / (2 pi^2)`, without the 1 / sin theta.
    PdfMissingSin,
    /// Sampled with phi shifted by half a texel (texel centres taken as edges); pdf correct.
    HalfTexelOffset,
    /// Sampled with theta = pi (1 - y) (the image read bottom-up); pdf correct.
    FlippedV,
}

/// A planted environment-map bug: the procedural map with one [`EnvMapDefect`]. Its inverse is the
/// inverse of the map it actually samples (so the map is one-to-one and the pointwise Jacobian
/// check judges the claimed density), except for `PdfMissingSin`, declared without one, as
/// sample-and-pdf-only renderer code is.
pub struct EnvMapBug {
    /// Case id, `planted_envmap_...`.
    pub id: &'static str,
    /// What is wrong, in one sentence.
    pub defect: &'static str,
    /// Which defect.
    pub kind: EnvMapDefect,
    correct: EnvMap,
    sampled: EnvMap,
}

impl Warp for EnvMapBug {
    type Point = DVec3;
    fn name(&self) -> String {
        self.id.to_string()
    }
    #[inline]
    fn sample(&self, u: DVec2) -> DVec3 {
        let (w, _) = self.correct.size();
        let mut p = self.sampled.distribution().sample(u);
        match self.kind {
            EnvMapDefect::HalfTexelOffset => p.x = (p.x + 0.5 / w as f64).fract(),
            EnvMapDefect::FlippedV => p.y = 1.0 - p.y,
            _ => {}
        }
        EnvMap::square_to_direction(p)
    }
    fn pdf(&self, d: DVec3) -> f64 {
        match self.kind {
            EnvMapDefect::PdfMissingSin => {
                let p = self
                    .correct
                    .distribution()
                    .pdf(EnvMap::direction_to_square(d));
                p / (2.0 * std::f64::consts::PI * std::f64::consts::PI)
            }
            _ => self.correct.pdf(d),
        }
    }
    fn inverse(&self, d: DVec3) -> Option<DVec2> {
        let (w, _) = self.correct.size();
        let mut p = EnvMap::direction_to_square(d);
        match self.kind {
            EnvMapDefect::PdfMissingSin => return None,
            EnvMapDefect::HalfTexelOffset => p.x = (p.x - 0.5 / w as f64).rem_euclid(1.0),
            EnvMapDefect::FlippedV => p.y = 1.0 - p.y,
            EnvMapDefect::TableMissingSin => {}
        }
        Some(self.sampled.distribution().invert(p))
    }
    fn support(&self) -> Support {
        self.correct.support()
    }
}

/// The planted environment-map bugs on the procedural map at 32 x 16 texels
/// ([`EnvMap::procedural_sized`]), and the check that sees each:
///
/// - `planted_envmap_table_missing_sin` (Jacobian check): the samples follow `L / (2 pi^2 sin
///   theta)` normalised, which over-weights the poles against the claimed `L s_j / ...`; the map
///   is one-to-one with an inverse, so `pdf |det DT| = s_j x const` differs from 1 by row.
/// - `planted_envmap_pdf_missing_sin` (integral): the claimed pdf integrates to
///   `int p(x, y) sin(pi y) dx dy < 1` (about 0.8 for this map), which the cell integrals show
///   before any sample is needed.
/// - `planted_envmap_half_texel_offset` (Jacobian check): each sample carries its texel's density
///   to its neighbour's place; `pdf |det DT|` is the ratio of neighbouring texels, not 1, wherever
///   they differ (the sun, the sky's azimuthal variation).
/// - `planted_envmap_flipped_v` (Jacobian check): sky samples land on the ground, where the claimed
///   pdf is the ground's; `pdf |det DT|` is the ratio of mirrored rows.
pub fn envmap_bugs() -> Vec<EnvMapBug> {
    // A 32 x 16 map, tested at the default grid like any user's map: the checks that see these
    // bugs need no fine map, and the cell integrals' cost grows with the texels each cell meets.
    let correct = EnvMap::procedural_sized(32, 16);
    let (w, h) = correct.size();
    let lum = procedural_luminance(w, h);
    let no_sin = EnvMap::with_table("procedural", w, h, &lum, Table::LuminanceOnly)
        .expect("the procedural map is positive");
    let bug = |id, defect, kind, sampled: &EnvMap| EnvMapBug {
        id,
        defect,
        kind,
        correct: correct.clone(),
        sampled: sampled.clone(),
    };
    vec![
        bug(
            "planted_envmap_table_missing_sin",
            "environment map sampled from a table of luminance alone (the sin theta of the lat-long map forgotten), claiming the correct pdf",
            EnvMapDefect::TableMissingSin,
            &no_sin,
        ),
        bug(
            "planted_envmap_pdf_missing_sin",
            "environment map sampled correctly but its pdf returns p(u, v) / (2 pi^2) without the 1 / sin theta of the Jacobian",
            EnvMapDefect::PdfMissingSin,
            &correct,
        ),
        bug(
            "planted_envmap_half_texel_offset",
            "environment map whose sampled phi is shifted by half a texel (texel centres taken as edges), claiming the correct pdf",
            EnvMapDefect::HalfTexelOffset,
            &correct,
        ),
        bug(
            "planted_envmap_flipped_v",
            "environment map sampled with theta = pi (1 - v) (the image read bottom-up), claiming the correct pdf",
            EnvMapDefect::FlippedV,
            &correct,
        ),
    ]
}
