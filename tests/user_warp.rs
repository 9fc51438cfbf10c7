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
