//! A user tests their own warp without touching the crate: implement `Warp`, call `test_warp`.
//! (The README shows the same code.)

use glam::{DVec2, DVec3};
use mcverify::stats::chi2::{Config, test_warp};
use mcverify::warp::{Support, Warp};

/// Cosine-weighted hemisphere by inversion, written from scratch as a user would.
struct MyCosine;

impl Warp for MyCosine {
    type Point = DVec3;
    fn name(&self) -> String {
        "my_cosine".into()
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        let (r, phi) = (u.x.sqrt(), std::f64::consts::TAU * u.y);
        DVec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u.x).sqrt())
    }
    fn pdf(&self, w: DVec3) -> f64 {
        if w.z >= 0.0 {
            w.z / std::f64::consts::PI
        } else {
            0.0
        }
    }
    fn support(&self) -> Support {
        Support::hemisphere()
    }
}

/// The same sampler with the classic bug: it claims the uniform density.
struct MyBuggyCosine;

impl Warp for MyBuggyCosine {
    type Point = DVec3;
    fn name(&self) -> String {
        "my_buggy_cosine".into()
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        MyCosine.sample(u)
    }
    fn pdf(&self, w: DVec3) -> f64 {
        if w.z >= 0.0 {
            0.5 / std::f64::consts::PI
        } else {
            0.0
        }
    }
}

#[test]
fn a_user_warp_is_accepted_and_a_buggy_one_rejected() {
    // One test each at alpha = 1 %: the fixed seed makes the outcome deterministic.
    let cfg = Config {
        seed: 3,
        ..Config::default()
    };
    let good = test_warp(&MyCosine, &cfg).unwrap();
    assert!(good.accepted, "{}", good.reason);
    let bad = test_warp(&MyBuggyCosine, &cfg).unwrap();
    assert!(!bad.accepted);
    assert!(bad.p_value.unwrap() < 1e-100, "{}", bad.reason);
}

/// A user warp that misbehaves in one way, on a unit-square plane domain.
struct Bad(&'static str);

impl Warp for Bad {
    type Point = DVec2;
    fn name(&self) -> String {
        if self.0 == "panic_in_name" {
            panic!("no name today");
        }
        format!("bad_{}", self.0)
    }
    fn bounds(&self) -> (DVec2, DVec2) {
        (DVec2::ZERO, DVec2::ONE)
    }
    fn sample(&self, u: DVec2) -> DVec2 {
        match self.0 {
            "nan_sample" if u.x < 0.01 => DVec2::new(f64::NAN, u.y),
            "outside" if u.x < 0.01 => DVec2::new(1.5, u.y),
            "panic_in_sample" if u.x < 0.001 => panic!("boom in sample at u = {u:?}"),
            "panic_everywhere" => panic!("every sample explodes"),
            _ => u,
        }
    }
    fn pdf(&self, p: DVec2) -> f64 {
        match self.0 {
            "negative_pdf" if p.x < 0.5 => -1.0,
            "nan_pdf" if p.x < 0.5 => f64::NAN,
            "infinite_pdf" if p.x < 0.5 => f64::INFINITY,
            "panic_in_pdf" if p.y > 0.99 => panic!("boom in pdf"),
            _ => 1.0,
        }
    }
    fn inverse(&self, p: DVec2) -> Option<DVec2> {
        if self.0 == "panic_in_inverse" {
            panic!("boom in inverse");
        }
        Some(p)
    }
}

/// A direction warp that returns vectors of length 2.
struct NotUnit;

impl Warp for NotUnit {
    type Point = DVec3;
    fn name(&self) -> String {
        "not_unit".into()
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        2.0 * MyCosine.sample(u)
    }
    fn pdf(&self, w: DVec3) -> f64 {
        MyCosine.pdf(w)
    }
}

#[test]
fn misbehaving_user_warps_are_rejected_with_the_reason() {
    let cfg = Config {
        samples: 200_000,
        seed: 1,
        ..Config::default()
    };
    // Sanity: the well-behaved version passes.
    let ok = test_warp(&Bad("none"), &cfg).unwrap();
    assert!(ok.accepted, "{}", ok.reason);
    for (kind, needle) in [
        ("nan_sample", "not finite"),
        ("outside", "outside"),
        ("negative_pdf", "pdf is -1"),
        ("nan_pdf", "pdf is NaN"),
        ("infinite_pdf", "pdf is inf"),
        ("panic_in_sample", "the warp panicked: boom in sample"),
        (
            "panic_everywhere",
            "the warp panicked: every sample explodes",
        ),
        ("panic_in_pdf", "the warp panicked: boom in pdf"),
        ("panic_in_inverse", "the warp panicked: boom in inverse"),
        ("panic_in_name", "the warp panicked: no name today"),
    ] {
        let o = test_warp(&Bad(kind), &cfg).unwrap_or_else(|e| panic!("{kind}: {e}"));
        assert!(!o.accepted, "{kind} was accepted");
        assert!(o.reason.contains(needle), "{kind}: {}", o.reason);
    }
    let o = test_warp(&NotUnit, &cfg).unwrap();
    assert!(
        !o.accepted && o.reason.contains("not a unit vector"),
        "{}",
        o.reason
    );
}

#[test]
fn absurd_test_settings_are_refused_before_sampling() {
    for (cfg, needle) in [
        (
            Config {
                samples: 1_000_000_000_000_000,
                ..Config::default()
            },
            "2^40",
        ),
        (
            Config {
                keep_points: 1 << 40,
                ..Config::default()
            },
            "keep_points",
        ),
        (
            Config {
                alpha: f64::NAN,
                ..Config::default()
            },
            "alpha",
        ),
        (
            Config {
                resolution: Some([0, 10]),
                ..Config::default()
            },
            "resolution",
        ),
        (
            Config {
                resolution: Some([1 << 20, 1 << 20]),
                ..Config::default()
            },
            "4096",
        ),
    ] {
        let e = test_warp(&MyCosine, &cfg).unwrap_err().to_string();
        assert!(e.contains(needle), "{e}");
    }
}

/// A warp whose sampler itself runs rayon jobs (or, as its twin of the same name and so the same
/// stream, does not): while it waits for them, its thread may pick up another unit of the same
/// histogram. The test must neither deadlock nor miscount.
struct ParallelInside(bool);

impl Warp for ParallelInside {
    type Point = DVec3;
    fn name(&self) -> String {
        "parallel_inside".into()
    }
    fn sample(&self, u: DVec2) -> DVec3 {
        if self.0 {
            rayon::join(|| MyCosine.sample(u), || ()).0
        } else {
            MyCosine.sample(u)
        }
    }
    fn pdf(&self, w: DVec3) -> f64 {
        MyCosine.pdf(w)
    }
    fn support(&self) -> Support {
        Support::hemisphere()
    }
}

#[test]
fn a_sampler_that_runs_rayon_jobs_itself_is_counted_like_any_other() {
    let cfg = Config {
        seed: 3,
        samples: 200_000,
        ..Config::default()
    };
    let inside = test_warp(&ParallelInside(true), &cfg).unwrap();
    let plain = test_warp(&ParallelInside(false), &cfg).unwrap();
    // Same uniforms, same points: the same histogram, hence the same statistic.
    assert_eq!(inside.statistic, plain.statistic);
    assert_eq!(
        inside.histogram.unwrap().observed,
        plain.histogram.unwrap().observed
    );
    assert!(inside.accepted, "{}", inside.reason);
}

/// A stream sampler whose rejection loop can never accept would hang the test (and a CI gate);
/// its draws per sample are bounded, so it is rejected with a reason naming the budget, the same
/// reason at every thread count, and a sampler that needs many draws is not.
#[test]
fn a_rejection_loop_that_never_accepts_is_stopped_by_its_budget() {
    use mcverify::stats::chi2::{StreamRng, StreamSource, run};
    use mcverify::stats::domain::Domain;
    use rand::Rng;
    let domain = Domain::Plane {
        min: DVec2::ZERO,
        max: DVec2::ONE,
    };
    let cfg = Config {
        samples: 100_000,
        ..Config::default()
    };
    let no_inverse = None::<fn(DVec2) -> Option<DVec2>>;
    let uniform = |_: DVec2| 1.0;
    let stuck = StreamSource::new(7, |r: &mut StreamRng| {
        loop {
            let x = mcverify::rng::u64_to_unit(r.next_u64());
            if x > 1.0 {
                return DVec2::splat(x);
            }
        }
    })
    .with_budget(10_000);
    let reasons: Vec<String> = [1, 2]
        .into_iter()
        .map(|threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let o = pool
                .install(|| {
                    run(
                        "stuck",
                        domain,
                        &Support::rect(DVec2::ZERO, DVec2::ONE),
                        &stuck,
                        uniform,
                        no_inverse,
                        &cfg,
                    )
                })
                .unwrap();
            assert!(!o.accepted);
            o.reason
        })
        .collect();
    assert!(
        reasons[0].contains("drew more than 10000 random numbers for one sample"),
        "{}",
        reasons[0]
    );
    assert_eq!(reasons[0], reasons[1]);
    // 5000 draws per sample, within a budget of 10^4: accepted.
    let patient = StreamSource::new(7, |r: &mut StreamRng| {
        let mut last = 0;
        for _ in 0..5000 {
            last = r.next_u64();
        }
        DVec2::new(
            mcverify::rng::u64_to_unit(last),
            mcverify::rng::u64_to_unit(r.next_u64()),
        )
    })
    .with_budget(10_000);
    let small = Config {
        samples: 2000,
        ..Config::default()
    };
    let o = run(
        "patient",
        domain,
        &Support::rect(DVec2::ZERO, DVec2::ONE),
        &patient,
        uniform,
        no_inverse,
        &small,
    )
    .unwrap();
    assert!(!o.reason.contains("drew more than"), "{}", o.reason);
}
