//! The normalisation check of the chi-square test: a claimed density whose integral is off 1 by
//! more than the larger of the bias budget (`Config::integral_tolerance`, 1e-6), the precision's
//! floor and the cubature's own error bound is rejected with a reason naming the integral, for a
//! user's warp (through `test_warp` and through the batch adapter `check::foreign`) as for the
//! registered ones; and no registered warp trips it.
//!
//! These are deterministic checks: the integral does not depend on the samples, so each assertion
//! holds or fails at every seed alike (false-alarm rate 0; the seeds only show that). No assertion
//! here depends on a p-value.

use glam::{DVec2, DVec3};
use mcverify::check::foreign::{ForeignSampler, ForeignWarp, test_foreign};
use mcverify::stats::chi2::{BatchResult, Config, Precision, test_warp};
use mcverify::study::chi2::catalog::correct_cases;
use mcverify::warp::{CosineHemisphere, PointKind, Support, Warp};

/// A user's wrapper around a correct warp whose density is `scale` times the true one; with
/// `inverse` it also forwards the inverse (and so meets the pointwise Jacobian check, whose f64
/// tolerance is 1e-4: a scale error of 1e-5 is left to the integral).
struct Scaled<W> {
    inner: W,
    scale: f64,
    inverse: bool,
}

impl<W: Warp> Warp for Scaled<W> {
    type Point = W::Point;
    fn name(&self) -> String {
        format!("scaled({}, {})", self.inner.name(), self.scale)
    }
    fn sample(&self, u: DVec2) -> W::Point {
        self.inner.sample(u)
    }
    fn pdf(&self, p: W::Point) -> f64 {
        self.scale * self.inner.pdf(p)
    }
    fn inverse(&self, p: W::Point) -> Option<DVec2> {
        if self.inverse {
            self.inner.inverse(p)
        } else {
            None
        }
    }
    fn support(&self) -> Support {
        self.inner.support()
    }
    fn bounds(&self) -> (DVec2, DVec2) {
        self.inner.bounds()
    }
}

fn cfg(seed: u64, precision: Precision) -> Config {
    Config {
        samples: 100_000,
        seed,
        precision,
        ..Config::default()
    }
}

fn names_the_integral(reason: &str) -> bool {
    reason.contains("integrates to") && reason.contains("not 1")
}

/// Seeds 0..4: the verdict is the same at each (deterministic).
const SEEDS: std::ops::Range<u64> = 0..4;

#[test]
fn a_scaled_cosine_pdf_is_rejected_for_its_integral() {
    // 0.999 (the old tolerance, 1e-3, let it through) and 1 - 1e-5, without and with the
    // inverse. The pointwise Jacobian check runs on every Rust warp's map (it finds a 1e-3 scale
    // error first, tolerance 1e-4): at 0.999 it is switched off, so that the integral is seen.
    for (scale, inverse, jacobian_checks) in [
        (0.999, false, 0),
        (0.999, true, 0),
        (1.0 - 1e-5, false, 2048),
        (1.0 - 1e-5, true, 2048),
    ] {
        let w = Scaled {
            inner: CosineHemisphere,
            scale,
            inverse,
        };
        for seed in SEEDS {
            let c = Config {
                jacobian_checks,
                ..cfg(seed, Precision::F64)
            };
            let out = test_warp(&w, &c).unwrap();
            assert!(
                !out.accepted,
                "{scale} {inverse} seed {seed}: {}",
                out.reason
            );
            assert!(
                names_the_integral(&out.reason),
                "{scale} {inverse} seed {seed}: {}",
                out.reason
            );
            let dev = (out.pdf_integral.unwrap() - scale).abs();
            assert!(dev < 1e-12, "integral {:?}", out.pdf_integral);
        }
    }
    // With the default checks the 0.999 wrapper is rejected too (by the Jacobian check).
    let w = Scaled {
        inner: CosineHemisphere,
        scale: 0.999,
        inverse: false,
    };
    assert!(!test_warp(&w, &cfg(0, Precision::F64)).unwrap().accepted);
}

#[test]
fn the_f32_floor_is_honoured_and_no_looser() {
    // Off by 5e-6: beyond the f64 budget (1e-6), inside the f32 floor (1e-5).
    let w = Scaled {
        inner: CosineHemisphere,
        scale: 1.0 - 5e-6,
        inverse: false,
    };
    for seed in SEEDS {
        let f64_out = test_warp(&w, &cfg(seed, Precision::F64)).unwrap();
        assert!(names_the_integral(&f64_out.reason), "{}", f64_out.reason);
        let f32_out = test_warp(&w, &cfg(seed, Precision::F32)).unwrap();
        assert!(!names_the_integral(&f32_out.reason), "{}", f32_out.reason);
    }
    // Off by 3e-5: beyond the f32 floor too.
    let w = Scaled {
        scale: 1.0 - 3e-5,
        ..w
    };
    for seed in SEEDS {
        let out = test_warp(&w, &cfg(seed, Precision::F32)).unwrap();
        assert!(!out.accepted);
        assert!(names_the_integral(&out.reason), "{}", out.reason);
    }
}

fn cosine_rows(u: &[f64], out: &mut [f64]) -> BatchResult {
    for (u, o) in u.chunks(2).zip(out.chunks_mut(3)) {
        let p = CosineHemisphere.sample(DVec2::new(u[0], u[1]));
        o.copy_from_slice(&[p.x, p.y, p.z]);
    }
    Ok(())
}

#[test]
fn a_foreign_warp_with_a_scaled_pdf_is_rejected_for_its_integral() {
    for scale in [0.999, 1.0 - 1e-5] {
        let pdf = move |p: &[f64], out: &mut [f64]| -> BatchResult {
            for (p, o) in p.chunks(3).zip(out.iter_mut()) {
                *o = scale * CosineHemisphere.pdf(DVec3::new(p[0], p[1], p[2]));
            }
            Ok(())
        };
        let w = ForeignWarp {
            name: format!("foreign_scaled_cosine({scale})"),
            kind: PointKind::Sphere,
            bounds: PointKind::Sphere.default_bounds(),
            support: Support::hemisphere(),
            batch: 1 << 16,
            sample: ForeignSampler::Map(&cosine_rows),
            pdf: &pdf,
            inverse: None,
        };
        for seed in SEEDS {
            let out = test_foreign(&w, &cfg(seed, Precision::F64), None).unwrap();
            assert!(!out.accepted, "{scale}: {}", out.reason);
            assert!(names_the_integral(&out.reason), "{scale}: {}", out.reason);
        }
    }
}

#[test]
fn every_registered_warp_passes_its_integral_check() {
    // The tighter tolerance raises no false alarm: every correct case integrates to 1 within
    // 1e-6 (f64) and the reason never names the integral, in either precision.
    for precision in [Precision::F64, Precision::F32] {
        for case in correct_cases() {
            let out = case.run(&cfg(0, precision)).unwrap();
            assert!(
                !names_the_integral(&out.reason),
                "{} ({precision:?}): {}",
                case.name,
                out.reason
            );
            let dev = (out.pdf_integral.unwrap() - 1.0).abs();
            assert!(dev <= 1e-6, "{}: integral off by {dev:e}", case.name);
            assert_eq!(out.unconverged_cells, 0, "{}", case.name);
        }
    }
}

#[test]
fn the_cubature_bound_covers_every_registered_integral() {
    // With no bias budget the tolerance is the cubature's own error bound: each correct case's
    // computed integral lies within it of 1, so the bound is honest about the cubature's error
    // (and the budget, 1e-6, sits far above both).
    for case in correct_cases() {
        let c = Config {
            integral_tolerance: 0.0,
            ..cfg(0, Precision::F64)
        };
        let out = case.run(&c).unwrap();
        assert!(
            !names_the_integral(&out.reason),
            "{}: {}",
            case.name,
            out.reason
        );
    }
}

/// A correct 1D warp whose density steps from 0.5 to 1.25 at x = 1/3, a discontinuity its
/// support does not declare: the cell holding it stops at the cubature's depth limit.
struct UndeclaredStep;

impl Warp for UndeclaredStep {
    type Point = f64;
    fn name(&self) -> String {
        "undeclared_step".into()
    }
    fn sample(&self, u: DVec2) -> f64 {
        // The inverse of the CDF, which reaches 1/6 at the step.
        if u.x < 1.0 / 6.0 {
            2.0 * u.x
        } else {
            1.0 / 3.0 + (u.x - 1.0 / 6.0) / 1.25
        }
    }
    fn pdf(&self, x: f64) -> f64 {
        if !(0.0..=1.0).contains(&x) {
            0.0
        } else if x < 1.0 / 3.0 {
            0.5
        } else {
            1.25
        }
    }
}

#[test]
fn unconverged_cells_are_named_where_they_matter() {
    use mcverify::stats::domain::{Domain, DomainPoint, Grid, cell_integrals};
    // Two cells: the step's cell errs by `e`, which is a tenth of its count's noise at
    // n = 0.01 v / e^2 samples (deterministic: no p-value is asserted here).
    let res = [2, 1];
    let grid = Grid::new(Domain::Line { min: 0.0, max: 1.0 }, res).unwrap();
    let c = cell_integrals(&grid, &Support::Whole, |p| {
        UndeclaredStep.pdf(f64::from_param(p))
    })
    .unwrap()
    .unwrap();
    let (v, e) = (c.values[0], c.errors[0]);
    let matters = 0.01 * v / (e * e);
    assert!(
        matters < 2e7,
        "the step's cell matters only at {matters:e} samples"
    );
    let at = |samples: u64| {
        // The two equal cells above (the rule would move the cut).
        let cfg = Config {
            samples,
            resolution: Some(res),
            cells: mcverify::stats::chi2::Cells::EqualArea,
            ..Config::default()
        };
        test_warp(&UndeclaredStep, &cfg).unwrap()
    };
    let few = at((matters / 100.0) as u64);
    assert_eq!(few.unconverged_cells, 0, "{}", few.reason);
    assert!(!few.reason.contains("0.1 sqrt(count)"), "{}", few.reason);
    let many = at((4.0 * matters) as u64);
    assert_eq!(many.unconverged_cells, 1, "{}", many.reason);
    assert!(
        many.reason
            .contains("1 cells' expected counts may err by more than 0.1 sqrt(count)"),
        "{}",
        many.reason
    );
    // Its integral is still checked, to the cubature's bound.
    assert!(!names_the_integral(&many.reason), "{}", many.reason);
}
