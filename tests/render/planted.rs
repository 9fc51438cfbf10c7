//! Planted renderer bugs ([`mcverify::render::planted`]) against the committed Mitsuba 3 Cornell
//! reference (64 x 64, 65536 spp): each, rendered with `direct`/`mis` at 1024 spp and seed 5
//! (chosen before looking), fails the agreement check the render study's `[mitsuba]` table runs
//! ([`film::agreement`] with the reference's variance ours scaled by the spp ratio), with the
//! gate asserted; the correct renderer passes the same check (family false-alarm rate 1e-3).

use super::*;
use mcverify::render::planted::Planted;

const SPP: u32 = 1024;

fn check(planted: Option<Planted>) -> (film::Agreement, Vec<String>) {
    let w = World::with_planted(&load(CORNELL, 64), planted);
    let out = render(&w, "direct", "mis", SPP, 5);
    let r = Image::read_exr(&root().join("tests/data/cornell_direct_mitsuba_64px.exr")).unwrap();
    let ag = film::agreement(
        &out.estimate(),
        &film::Other::Scaled {
            image: &r,
            factor: SPP as f64 / 65536.0,
        },
    );
    let f = ag.failures();
    (ag, f)
}

/// Measured (seed 5, 1024 spp; tiles of 8 x 8 pixels; bounds at the family rate 1e-3; the same
/// figures as `mcverify render experiments/scenes/cornell-box/cornell_box.xml -D res=64
/// --integrator direct --strategy mis --sampler independent --spp 1024 --seed 5 --reference
/// tests/data/cornell_direct_mitsuba_64px.exr --reference-spp 65536 [--planted NAME]` prints;
/// bias z is gate (b)'s `sum dY / sqrt(sum var)`, bound +-3.72):
/// - correct: mean z^2 1.002 in [0.906, 1.104], bias z +0.23, worst tile p 8.5e-3, 1 |z| > 4
///   (0.19 expected);
/// - light-pdf: mean z^2 28.6, bias z -4.38, tile (4, 3) sum z^2 1814 against 64, 1009 |z| > 4,
///   channel means -0.80 % (-5.3 sd);
/// - light-cosine: mean z^2 7880, bias z +235, channel means +44 % (+289 sd);
/// - mis-weights: mean z^2 4.77, bias z -1.86 (within gate b), tile (3, 7) sum z^2 1073 against
///   53, 188 |z| > 4, channel means -0.35 % (-2.3 sd: within gate e, which the MIS error's signs
///   cancel in);
/// - bvh-drop: mean z^2 86.5 (over the 2371 pixels with variance), bias z -2.50, tile (1, 1) sum
///   z^2 3093 against 33, zero-variance pixels off by 0.288, channel means -9.9 %.
#[test]
fn every_planted_bug_fails_the_mitsuba_check_and_the_correct_renderer_passes() {
    let (ag, f) = check(None);
    assert!(f.is_empty(), "the correct renderer: {f:?} {ag:?}");
    // The gates each bug must fire (by what it does: a regional light bias, a global one, a
    // sign-changing MIS error, a hole in the geometry).
    let gates: [(Planted, &[&str]); 4] = [
        (Planted::LightPdf, &["(b) global bias", "(c) tile"]),
        (Planted::LightCosine, &["(b) global bias", "(e) channel"]),
        (Planted::MisWeights, &["(a) mean z^2", "(c) tile"]),
        (Planted::BvhDrop, &["(c) tile", "zero-variance pixels"]),
    ];
    for (p, want) in gates {
        let (_, f) = check(Some(p));
        for g in want {
            assert!(
                f.iter().any(|s| s.starts_with(g)),
                "{}: no '{g}' in {f:?}",
                p.name()
            );
        }
    }
}
