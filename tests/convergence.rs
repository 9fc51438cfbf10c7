//! The convergence study: exact checks of the harness, bias detection, fitted rates, and the gate's
//! failure on deliberately broken samplers.

use glam::UVec2;
use mcverify::sampler::{Sampler, SamplerKind, SobolRandomize, sobol_u32};
use mcverify::study::convergence::{Integrand, SamplerEntry, Spec, StudySampler, run, run_with};

fn spec(
    integrands: &[&str],
    samplers: &[(&str, Option<&str>)],
    n: &[u64],
    replicates: u32,
) -> Spec {
    Spec {
        samplers: samplers
            .iter()
            .map(|(s, r)| SamplerEntry::named(s, *r).unwrap())
            .collect(),
        integrands: integrands.iter().map(|s| s.parse().unwrap()).collect(),
        n: n.to_vec(),
        replicates,
        seed: 1,
        fit_min_n: 64,
        bootstrap: 100,
    }
}

/// The independent sampler on indicators: RMSE sqrt(N) = sqrt(p(1-p)) exactly in expectation; the
/// pooled z-score uses the exact variance of a binomial's squared error (two-sided 0.1 % level,
/// fixed seed).
#[test]
fn independent_sampler_matches_the_binomial_exactly() {
    let r = run(&spec(
        &["quarter_disk", "step", "triangle"],
        &[("independent", None)],
        &[4, 16, 64, 256, 1024, 4096],
        512,
    ))
    .unwrap();
    assert_eq!(r.exact_checks.len(), 3);
    for c in &r.exact_checks {
        assert!(c.ok, "{}: z = {}", c.integrand, c.z);
        for &(n, v) in &c.measured {
            assert!(
                (v / c.expected - 1.0).abs() < 0.15,
                "{} at N = {n}: {v} vs {}",
                c.integrand,
                c.expected
            );
        }
    }
    // And the slope is -1/2.
    for s in &r.series {
        assert!(
            s.slope_ok && (s.slope.unwrap() + 0.5).abs() < 0.08,
            "{}: {:?}",
            s.integrand,
            s.slope
        );
    }
}

/// The bias check flags the lecture's mistake (naive polar samples weighted as uniform) and passes
/// the correct estimators; cosine sampling of cos/pi has zero variance.
#[test]
fn bias_is_detected_and_importance_sampling_measured() {
    let ids = [
        "disk/naive_polar_claimed_uniform",
        "disk/naive_polar",
        "disk/concentric",
        "disk/square_rejection",
        "hemisphere/cos_over_pi/cosine",
        "hemisphere/cos_over_pi/uniform",
    ];
    let r = run(&spec(
        &ids,
        &[("independent", None)],
        &[16, 64, 256, 1024],
        128,
    ))
    .unwrap();
    let s = |id: &str| r.series.iter().find(|s| s.integrand == id).unwrap();
    // Detected (tiny p) and therefore the series' verdict is "ok": that estimator is biased by design.
    let biased = s("disk/naive_polar_claimed_uniform");
    assert!(
        biased.bias_p < r.bias_alpha && biased.bias_ok,
        "the biased estimator was not found biased: p = {}",
        biased.bias_p
    );
    assert!(r.passed, "{:?}", r.failures);
    for id in &ids[1..] {
        assert!(s(id).bias_ok, "{id}: p = {}", s(id).bias_p);
    }
    let var = |id: &str| {
        r.variance_per_sample
            .iter()
            .find(|v| v.integrand == id)
            .unwrap()
            .variance_per_sample
    };
    assert!(
        var("hemisphere/cos_over_pi/cosine") < 1e-25,
        "cosine sampling of cos/pi must have zero variance"
    );
    // Uniform sampling of cos/pi: f/p = 2 cos(theta) with cos uniform on [0, 1]: variance 1/3.
    assert!((var("hemisphere/cos_over_pi/uniform") - 1.0 / 3.0).abs() < 0.05);
}

/// An unbiased estimator on a lattice of values: Owen-scrambled Sobol on the step x < 1/pi at
/// N = 1024 gives 326/1024 (error +4.9e-5) with probability 0.95, so few replicates often all
/// agree and their sample variance is 0. That is not evidence of bias (a deterministic error
/// above 1/N still is, see the naive polar estimator above).
#[test]
fn identical_replicates_of_a_lattice_estimator_are_not_called_biased() {
    let r = run(&spec(
        &["step"],
        &[("sobol", Some("owen"))],
        &[256, 1024, 4096],
        8,
    ))
    .unwrap();
    let s = &r.series[0];
    assert!(s.bias_ok, "p = {}: {:?}", s.bias_p, r.failures);
}

/// The CI-scale gate passes with every default sampler (fixed seed; bands are theory +- 0.1-0.2 and
/// the bias checks are at 1 % family-wise).
#[test]
fn the_gate_passes() {
    let r = run(&Spec::gate()).unwrap();
    assert!(r.passed, "{:#?}", r.failures);
}

/// Owen scrambling that is not nested (here: an XOR digital shift, i.e. a broken "owen"
/// implementation) converges at N^-1 on a smooth integrand, not N^-1.5: the gate fails.
#[test]
fn the_gate_fails_on_a_non_nested_scramble() {
    let mut s = Spec::gate();
    s.integrands = vec!["gaussian".parse().unwrap()];
    let broken = StudySampler::custom(
        "sobol-owen (really xor)",
        SamplerKind::Sobol {
            randomize: SobolRandomize::Owen,
        },
        |n, seed| {
            SamplerKind::Sobol {
                randomize: SobolRandomize::Xor,
            }
            .build(n, seed)
            .unwrap()
        },
    );
    let r = run_with(&s, &[broken], &[Integrand::parse("gaussian").unwrap()]).unwrap();
    assert!(!r.passed);
    let slope = r.series[0].slope.unwrap();
    assert!(slope > -1.3, "slope {slope}");
}

/// Owen-scrambled Sobol padded across dimension pairs the wrong way: every 2D pair reuses Sobol
/// dimensions 0 and 1 with the same scramble seed (Burley's hash-based nested scramble, "Practical
/// Hash-based Owen Scrambling", JCGT 2020), so pairs repeat and a 6D integrand sees x2 = x0, ...
#[derive(Clone)]
struct SamePairOwen {
    spp: u32,
    base: u64,
    seed: u32,
    index: u32,
    dim: usize,
}

fn nested_scramble(x: u32, seed: u32) -> u32 {
    let mut v = x.reverse_bits();
    v ^= v.wrapping_mul(0x3d20_adea);
    v = v.wrapping_add(seed);
    v = v.wrapping_mul((seed >> 16) | 1);
    v ^= v.wrapping_mul(0x0552_6c56);
    v ^= v.wrapping_mul(0x53a2_2864);
    v.reverse_bits()
}

impl Sampler for SamePairOwen {
    fn name(&self) -> String {
        "sobol-owen-same-pair".into()
    }
    fn samples_per_pixel(&self) -> u32 {
        self.spp
    }
    fn start(&mut self, pixel: UVec2, index: u64) {
        self.seed = (mcverify::rng::derive(self.base, pixel.x as u64) >> 32) as u32;
        self.index = index as u32; // this planted sampler keeps the u32 index of sobol_u32
        self.dim = 0;
    }
    fn next_1d(&mut self) -> f64 {
        // The bug: the dimension index wraps at 2, with one seed for all.
        let v = nested_scramble(sobol_u32(self.dim % 2, self.index), self.seed);
        self.dim += 1;
        v as f64 / 4_294_967_296.0
    }
}

/// The bias check catches it on the 6D integrand (and the same sampler is fine in 2D, where it is
/// a correct Owen-scrambled Sobol: the gate holds it to the Owen band there).
#[test]
fn the_gate_fails_on_repeated_dimension_pairs() {
    let s = Spec::gate();
    let broken = StudySampler::custom(
        "sobol-owen-same-pair",
        SamplerKind::Sobol {
            randomize: SobolRandomize::Owen,
        },
        |n, seed| SamePairOwen {
            spp: n as u32,
            base: seed,
            seed: 0,
            index: 0,
            dim: 0,
        },
    );
    let r = run_with(
        &s,
        &[broken],
        &[
            Integrand::parse("gaussian").unwrap(),
            Integrand::parse("exponential_6d").unwrap(),
        ],
    )
    .unwrap();
    let g = r.series.iter().find(|x| x.integrand == "gaussian").unwrap();
    assert!(g.slope_ok && g.bias_ok, "2D: {g:?}");
    let h = r
        .series
        .iter()
        .find(|x| x.integrand == "exponential_6d")
        .unwrap();
    assert!(!h.bias_ok, "repeated pairs were not caught: {h:?}");
    assert!(!r.passed);
}

/// A randomised sampler that ignores its seed: every replicate is the same point set (here
/// Owen-scrambled Sobol always scrambled as pixel (0, 0)).
#[derive(Clone)]
struct IgnoresSeed(mcverify::sampler::Sobol);

impl Sampler for IgnoresSeed {
    fn name(&self) -> String {
        "sobol-owen-one-scramble".into()
    }
    fn samples_per_pixel(&self) -> u32 {
        self.0.samples_per_pixel()
    }
    fn start(&mut self, _pixel: UVec2, index: u64) {
        self.0.start(UVec2::ZERO, index);
    }
    fn next_1d(&mut self) -> f64 {
        self.0.next_1d()
    }
}

/// Its errors vary (each replicate draws its own random integrand instance) and its slope is
/// Owen's, yet the gate fails it by the replicates check, naming why; the correct sampler in the
/// same run passes that check.
#[test]
fn the_gate_fails_a_sampler_that_ignores_its_seed() {
    let mut s = Spec::gate();
    s.integrands = vec!["random_gaussian".parse().unwrap()];
    let owen = SamplerKind::Sobol {
        randomize: SobolRandomize::Owen,
    };
    let broken = StudySampler::custom("sobol-owen-one-scramble", owen, move |n, seed| {
        let SamplerKind::Sobol { randomize } = owen else {
            unreachable!()
        };
        IgnoresSeed(mcverify::sampler::Sobol::new(n as u32, randomize, seed).unwrap())
    });
    let good = StudySampler::from_spec(&owen.to_spec()).unwrap();
    let r = run_with(
        &s,
        &[broken, good],
        &[Integrand::parse("random_gaussian").unwrap()],
    )
    .unwrap();
    assert!(!r.passed);
    assert!(!r.series[0].replicates_differ && r.series[1].replicates_differ);
    assert!(
        r.failures
            .iter()
            .any(|f| f.starts_with("sobol-owen-one-scramble") && f.contains("ignores its seed")),
        "{:#?}",
        r.failures
    );
    assert!(
        r.failures.iter().all(|f| !f.starts_with("sobol-owen on")),
        "{:#?}",
        r.failures
    );
}

/// Owen and XOR scrambling are told apart by the variance-ratio test at the ladder's largest N
/// (exponential_6d: their MSEs differ about 5x at 2^14), and an "Owen" sampler that is XOR in
/// disguise (another stream of the same scrambling) is not: that comparison is a null case, a
/// false alarm with probability alpha = 1 % at this fixed seed.
#[test]
fn owen_and_xor_are_told_apart_by_their_variance_ratio() {
    let mut s = Spec::gate();
    s.integrands = vec!["exponential_6d".parse().unwrap()];
    s.n = vec![1024, 16384];
    s.fit_min_n = 1024;
    let xor = SamplerKind::Sobol {
        randomize: SobolRandomize::Xor,
    };
    let owen = SamplerKind::Sobol {
        randomize: SobolRandomize::Owen,
    };
    let real = [
        StudySampler::from_spec(&owen.to_spec()).unwrap(),
        StudySampler::from_spec(&xor.to_spec()).unwrap(),
    ];
    let r = run_with(&s, &real, &s.parsed_integrands()).unwrap();
    let [c] = r.scrambles.as_slice() else {
        panic!("one comparison: {:?}", r.scrambles)
    };
    assert_eq!((c.n, c.dims, c.replicates), (16384, 6, 96));
    assert!(c.lower.is_some() && c.p_value < c.alpha, "{c:?}");
    let disguised = StudySampler::custom("sobol-owen (really xor)", owen, move |n, seed| {
        xor.build(n, seed ^ 0x5eed).unwrap()
    });
    let fake = [disguised, StudySampler::from_spec(&xor.to_spec()).unwrap()];
    let r = run_with(&s, &fake, &s.parsed_integrands()).unwrap();
    let [c] = r.scrambles.as_slice() else {
        panic!("one comparison: {:?}", r.scrambles)
    };
    assert!(c.lower.is_none() && c.p_value >= c.alpha, "{c:?}");
}
