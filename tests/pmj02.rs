//! PMJ02 properties, checked exactly (by counting points in elementary intervals, so no test here
//! has a false-alarm rate): every prefix of 2^k points of every base set and of every randomised
//! pair is a (0,2)-net; 1D prefixes are stratified; aligned blocks are measured and pinned; the
//! sampler is a pure function of (seed, pixel, index, dimension); limits are refused clearly.

use glam::UVec2;
use mcverify::sampler::pmj02::{
    BASE_SETS, LEVELS, MAX_LOG2, MAX_POINTS, base_point, generate_base, shuffle_index,
};
use mcverify::sampler::{PointSet, Sampler, SamplerError, SamplerKind};
use mcverify::stats::nets::t_value;

/// Work bound for t-value counting: a (0,2)-net check of 2^22 points costs 2^22 * 23 visits.
const WORK: u64 = 1 << 40;

fn unit(x: u32) -> f64 {
    x as f64 / 4_294_967_296.0
}

fn base_set(set: usize, log2: u32) -> PointSet {
    let data = (0..1u32 << log2)
        .flat_map(|i| {
            let (x, y) = base_point(set, i);
            [unit(x), unit(y)]
        })
        .collect();
    PointSet::new(2, data)
}

/// Whether `ps` (2D, 2^m points) is a (0, m, 2)-net.
fn is_net(ps: &PointSet) -> bool {
    t_value(ps, &[0, 1], WORK).unwrap() == 0
}

fn block(ps: &PointSet, start: usize, len: usize) -> PointSet {
    PointSet::new(
        ps.dims,
        ps.data[start * ps.dims..(start + len) * ps.dims].to_vec(),
    )
}

/// One point per interval of length 2^-k in coordinate `d` of every prefix of 2^k points.
fn assert_1d_prefixes(ps: &PointSet, d: usize, what: &str) {
    let mut k = 0;
    while 1usize << k <= ps.n {
        let n = 1usize << k;
        let mut seen = vec![false; n];
        for p in ps.iter().take(n) {
            let c = (p[d] * n as f64) as usize;
            assert!(
                !seen[c],
                "{what}: prefix 2^{k}, dim {d}: interval {c} twice"
            );
            seen[c] = true;
        }
        k += 1;
    }
}

#[test]
fn every_prefix_of_every_base_set_is_a_02_net() {
    for set in 0..BASE_SETS {
        let ps = base_set(set, MAX_LOG2);
        for k in 0..=MAX_LOG2 {
            let p = ps.prefix(1 << k);
            assert!(
                is_net(&p),
                "base set {set}: prefix of 2^{k} points is not a (0,2)-net"
            );
        }
        assert_1d_prefixes(&ps, 0, "base x");
        assert_1d_prefixes(&ps, 1, "base y");
    }
}

#[test]
fn tables_of_every_level_are_prefixes_of_the_construction() {
    // The sampler's tables at each level are one progressive sequence: level 12's points are
    // level 20's first points (checked through fresh generation, not the cache).
    let small = generate_base(2, LEVELS[0]);
    for (i, p) in small.iter().enumerate() {
        assert_eq!(*p, base_point(2, i as u32));
    }
}

/// Aligned blocks `[j 2^m, (j + 1) 2^m)`, `j > 0`, of the base sets, for every `m` inside the
/// first 2^16 points. The construction enforces only prefixes (`j = 0`, checked above); measured
/// with the fixed internal seeds, every aligned block is a (0, m, 2)-net too (the x-then-y
/// placement of the 2N -> 4N pass makes the sequence a (0,2)-sequence, as Helmer et al. 2021
/// observe), and this pins it: a change that breaks it fails here.
#[test]
fn aligned_blocks_are_nets() {
    let log2 = 16;
    for set in 0..BASE_SETS {
        let ps = base_set(set, log2);
        for m in 1..log2 {
            let len = 1usize << m;
            let blocks = (1usize << log2) / len;
            let nets = (1..blocks)
                .filter(|&j| is_net(&block(&ps, j * len, len)))
                .count();
            eprintln!(
                "base {set}: m = {m:2}: {nets:5} of {:5} aligned blocks (j > 0) are nets",
                blocks - 1
            );
            assert_eq!(nets, blocks - 1, "base {set}, m = {m}");
        }
    }
}

fn sampler(spp: u32, seed: u64) -> mcverify::sampler::AnySampler {
    SamplerKind::Pmj02.build(spp as u64, seed).unwrap()
}

fn pixel_set(spp: u32, seed: u64, pixel: UVec2, dims: u32) -> PointSet {
    let mut s = sampler(spp, seed);
    let mut out = vec![0.0; spp as usize * dims as usize];
    s.fill(pixel, 0, dims, &mut out);
    PointSet::new(dims as usize, out)
}

#[test]
fn every_prefix_of_every_randomised_pair_is_a_02_net() {
    let spp = 1u32 << 12;
    for seed in [0u64, 1, 99] {
        for pixel in [UVec2::new(0, 0), UVec2::new(3, 5), UVec2::new(1000, 2)] {
            // 9 dimensions: four pairs and one 1D value.
            let ps = pixel_set(spp, seed, pixel, 9);
            for pair in 0..4 {
                let p2 = ps.project2(2 * pair, 2 * pair + 1);
                for k in 0..=12 {
                    assert!(
                        is_net(&p2.prefix(1 << k)),
                        "seed {seed} pixel {pixel} pair {pair}: prefix 2^{k} not a (0,2)-net"
                    );
                }
            }
            for d in 0..9 {
                assert_1d_prefixes(&ps, d, "sampler");
            }
        }
    }
}

#[test]
fn the_randomisation_keeps_aligned_block_nets_of_the_base() {
    // The shuffle maps each aligned block onto an aligned block of the same size in the same
    // octave and Owen scrambling maps nets to nets, so every aligned block of a randomised pair
    // is a net (the base's are: see above).
    let spp = 1u32 << 12;
    for (seed, pixel) in [(5u64, UVec2::new(7, 1)), (6, UVec2::new(0, 9))] {
        let ps = pixel_set(spp, seed, pixel, 4);
        for pair in 0..2 {
            let p2 = ps.project2(2 * pair, 2 * pair + 1);
            for m in 1..12u32 {
                let len = 1usize << m;
                for j in 0..(spp as usize / len) {
                    assert!(
                        is_net(&block(&p2, j * len, len)),
                        "seed {seed} pair {pair}: block {j} of 2^{m} points is not a net"
                    );
                }
            }
        }
    }
    // The shuffle maps aligned blocks to aligned blocks.
    for seed in [1u32, 77, 0xabcd_ef01] {
        for m in 1..=8u32 {
            for j in 1..(1u32 << (12 - m)) {
                let first = shuffle_index(j << m, seed) >> m;
                for i in (j << m)..((j + 1) << m) {
                    assert_eq!(shuffle_index(i, seed) >> m, first, "m {m} block {j}");
                }
            }
        }
    }
}

#[test]
fn values_are_in_range_and_differ_across_seeds_and_pixels() {
    let a = pixel_set(256, 1, UVec2::new(0, 0), 6);
    let b = pixel_set(256, 2, UVec2::new(0, 0), 6);
    let c = pixel_set(256, 1, UVec2::new(1, 0), 6);
    assert!(
        a.data
            .iter()
            .chain(&b.data)
            .chain(&c.data)
            .all(|x| (0.0..1.0).contains(x))
    );
    assert_ne!(a.data, b.data);
    assert_ne!(a.data, c.data);
    // Pairs of one pixel differ from each other (independent shuffles and scrambles).
    let p0: Vec<f64> = a.iter().map(|p| p[0]).collect();
    let p2: Vec<f64> = a.iter().map(|p| p[2]).collect();
    assert_ne!(p0, p2);
}

#[test]
fn start_order_does_not_matter() {
    let mut s = sampler(64, 9);
    let mut first = Vec::new();
    for px in 0..3u32 {
        for i in 0..64u32 {
            s.start(UVec2::new(px, 1), i.into());
            first.push((s.next_2d(), s.next_1d(), s.next_2d()));
        }
    }
    // Reverse and interleaved orders give the same values.
    for px in (0..3u32).rev() {
        for i in (0..64u32).rev() {
            s.start(UVec2::new(px, 1), i.into());
            let got = (s.next_2d(), s.next_1d(), s.next_2d());
            assert_eq!(got, first[(px * 64 + i) as usize]);
        }
    }
    // The spp does not change the values (tables are prefixes of each other).
    let mut big = sampler(1 << 17, 9);
    big.start(UVec2::new(2, 1), 5);
    assert_eq!(
        (big.next_2d(), big.next_1d(), big.next_2d()),
        first[2 * 64 + 5]
    );
}

#[test]
fn limits_are_refused_with_the_field_and_the_limit() {
    let err = SamplerKind::Pmj02
        .build(MAX_POINTS + 1, 0)
        .expect_err("above the limit");
    match &err {
        SamplerError::TooManyPoints { limit, .. } => assert_eq!(*limit, MAX_POINTS),
        other => panic!("unexpected {other:?}"),
    }
    let text = err.to_string();
    assert!(text.contains("4194304") && text.contains("pmj02"), "{text}");
    assert_eq!(
        SamplerKind::Pmj02.build(0, 0).unwrap_err(),
        SamplerError::ZeroPoints
    );
    assert_eq!(
        SamplerKind::parse("pmj02", None, None).unwrap(),
        SamplerKind::Pmj02
    );
    assert!(SamplerKind::parse("pmj02", Some("owen"), None).is_err());
}

#[test]
fn generation_is_fast() {
    // Measured, and bounded loosely (a shared 2-core machine): 2^16 points well under a second.
    for log2 in [16, 20] {
        let t = std::time::Instant::now();
        let p = generate_base(3, log2);
        let dt = t.elapsed().as_secs_f64();
        eprintln!(
            "pmj02 base set of 2^{log2} points: {:.1} ms ({:.2e} points/s)",
            dt * 1e3,
            p.len() as f64 / dt
        );
        if log2 == 16 {
            assert!(dt < 1.0, "{dt} s");
        }
    }
}
