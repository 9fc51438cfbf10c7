//! Sobol past 2^32 and every sampler's values below it: a pinned hash of the values at indices
//! below 2^32 (taken before the sample index became a `u64`, so the committed reports cannot move).

use glam::UVec2;
use mcverify::rng::mix64;
use mcverify::sampler::{Sampler, SamplerKind};

fn fold(h: u64, v: u64) -> u64 {
    mix64(h ^ v).wrapping_add(0x9E37_79B9_7F4A_7C15)
}

/// Fill and next_1d/next_2d values over seeds, pixels, dimension counts and start indices up to
/// 2^32 - 1 (the indices are written with `.into()` so the test compiled against the `u32` index
/// and compiles against the `u64` one unchanged).
fn sampler_hash(kind: &SamplerKind, dims_list: &[u32]) -> u64 {
    let mut h = 0u64;
    for seed in [0u64, 1, 0xdead_beef] {
        let mut s = kind.build(64, seed).unwrap();
        for pixel in [UVec2::ZERO, UVec2::new(3, 7)] {
            for &dims in dims_list {
                for first in [0u32, 5, 1000, 123_456, (1 << 31) + 7, u32::MAX - 9] {
                    let mut out = vec![0.0; 10 * dims as usize];
                    s.fill(pixel, first.into(), dims, &mut out);
                    for v in &out {
                        h = fold(h, v.to_bits());
                    }
                }
            }
            for index in [0u32, 1, 2, 63, 77, 99_999, u32::MAX] {
                s.start(pixel, index.into());
                for k in 0..40 {
                    let v = if k % 3 == 0 {
                        s.next_1d()
                    } else {
                        s.next_2d().y
                    };
                    h = fold(h, v.to_bits());
                }
            }
        }
    }
    h
}

#[test]
fn values_below_2_32_are_pinned() {
    let got: Vec<(String, u64)> = SamplerKind::catalog()
        .iter()
        .map(|k| {
            let dims: &[u32] = if matches!(k, SamplerKind::Sobol { .. }) {
                &[1, 2, 3, 16, 1030]
            } else {
                &[1, 2, 3, 16]
            };
            (k.id(), sampler_hash(k, dims))
        })
        .collect();
    // Computed with the u32-index implementation (commit 341408d), before any change.
    let expect: [(&str, u64); 14] = [
        ("independent", 2_926_654_508_835_496_708),
        ("naive", 73_081_737_004_194_252),
        ("grid", 3_649_611_892_970_774_264),
        ("stratified", 4_429_226_616_144_681_727),
        ("lhs", 5_931_029_338_342_406_372),
        ("cmj", 3_785_789_610_658_678_661),
        ("pmj02", 458_135_118_251_839_073),
        ("halton-none", 8_891_651_058_764_513_822),
        ("halton-offset", 10_733_517_399_577_101_851),
        ("halton-permute", 11_333_164_896_128_169_699),
        ("halton-owen", 3_317_923_041_039_665_474),
        ("sobol-none", 16_240_997_151_988_620_119),
        ("sobol-xor", 7_675_972_340_205_864_400),
        ("sobol-owen", 14_675_606_455_117_929_345),
    ];
    let got_ref: Vec<(&str, u64)> = got.iter().map(|(n, h)| (n.as_str(), *h)).collect();
    assert_eq!(got_ref, expect);
}

// ---- Sobol past 2^32, against the definition ----

use mcverify::sampler::{PointSet, SobolRandomize, sobol_u32, sobol_u64};
use mcverify::stats::nets::{projection_t_values, t_value};

/// 64-bit direction numbers of dimension `dim`, computed here from Joe and Kuo's `m_k` by the
/// integer recurrence `m_k = 2 a_1 m_(k-1) ^ 4 a_2 m_(k-2) ^ ... ^ 2^s m_(k-s) ^ m_(k-s)` and
/// `v_k = m_k 2^(64-k)` (Joe and Kuo 2008, eq. (1)-(2)); dimension 0 has every `m_k = 1`.
fn directions_from_m(dim: usize) -> [u64; 64] {
    let text = include_str!("../src/sampler/data/new-joe-kuo-6.1024.txt");
    let mut m = [1u128; 65]; // m[1..=64]
    if dim > 0 {
        let line = text
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
            .nth(dim - 1)
            .unwrap();
        let nums: Vec<u128> = line
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        let (s, a) = (nums[0] as usize, nums[1]);
        for k in 1..=64 {
            m[k] = if k <= s {
                nums[1 + k]
            } else {
                let mut x = m[k - s] ^ (m[k - s] << s);
                for r in 1..s {
                    // a = a_1 .. a_(s-1), a_1 the most significant bit.
                    if (a >> (s - 1 - r)) & 1 == 1 {
                        x ^= m[k - r] << r;
                    }
                }
                x
            };
        }
    }
    std::array::from_fn(|j| {
        let k = j + 1;
        assert!(m[k] < 1u128 << k && m[k] % 2 == 1, "m_{k} of dim {dim}");
        (m[k] << (64 - k)) as u64
    })
}

fn plain(v: &[u64; 64], i: u64) -> u64 {
    (0..64)
        .filter(|j| (i >> j) & 1 == 1)
        .fold(0, |x, j| x ^ v[j])
}

/// The index whose plain point is `x` (the generator matrix is unit upper triangular).
fn solve(v: &[u64; 64], mut x: u64) -> u64 {
    let mut i = 0;
    for p in 0..64 {
        if (x >> p) & 1 == 1 {
            i |= 1 << (63 - p);
            x ^= v[63 - p];
        }
    }
    i
}

const BIG: [u64; 6] = [
    1 << 32,
    (1 << 32) + 1,
    (1 << 40) + 12345,
    (1 << 63) + 7,
    u64::MAX - 1,
    u64::MAX,
];
const DIMS: [usize; 8] = [0, 1, 2, 3, 7, 100, 511, 1023];

#[test]
fn plain_values_past_2_32_are_the_xor_of_the_direction_numbers() {
    let mut s = SamplerKind::Sobol {
        randomize: SobolRandomize::None,
    }
    .build(16, 3)
    .unwrap();
    for &dim in &DIMS {
        let v = directions_from_m(dim);
        for i in BIG.into_iter().chain([0, 1, 5, 12345, u32::MAX as u64]) {
            let x = plain(&v, i);
            assert_eq!(sobol_u64(dim, i), x, "dim {dim} index {i}");
            if i <= u32::MAX as u64 {
                assert_eq!(x & 0xffff_ffff, 0);
                assert_eq!(sobol_u32(dim, i as u32) as u64, x >> 32);
            }
            s.start(UVec2::new(4, 1), i);
            let mut got = 0.0;
            for _ in 0..=dim {
                got = s.next_1d();
            }
            // The sampler keeps the 53 leading digits.
            assert_eq!(got, (x >> 11) as f64 / (1u64 << 53) as f64, "dim {dim} {i}");
        }
    }
}

fn block(randomize: SobolRandomize, seed: u64, first: u64, m: u32, dims: u32) -> PointSet {
    let mut s = SamplerKind::Sobol { randomize }
        .build(1 << m, seed)
        .unwrap();
    let mut out = vec![0.0; (dims as usize) << m];
    s.fill(UVec2::new(2, 9), first, dims, &mut out);
    assert!(out.iter().all(|x| (0.0..1.0).contains(x)));
    PointSet::new(dims as usize, out)
}

#[test]
fn aligned_blocks_past_2_32_are_the_same_nets() {
    // [j 2^m, (j+1) 2^m) of a digital net is the first block XOR a fixed shift (the high index
    // bits' point), so every elementary-interval count, hence every 2D projection's t-value, is
    // the first block's. Counted exactly (stats::nets), for all three randomisations.
    let m = 12;
    for randomize in SobolRandomize::ALL {
        let reference = projection_t_values(&block(randomize, 1, 0, m, 5), 1 << 40).unwrap();
        let pair01 = reference.iter().find(|p| (p.a, p.b) == (0, 1)).unwrap();
        assert_eq!(pair01.t, 0, "dims (0, 1) are a (0, 2)-sequence");
        for first in [
            1u64 << 32,
            3 << 32,
            ((1 << 20) + 5) << 32,
            u32::MAX as u64 * (1 << 32),
            (1 << 63) + (7 << m),
            u64::MAX - ((1 << m) - 1),
        ] {
            let ps = block(randomize, 1, first, m, 5);
            assert_eq!(
                projection_t_values(&ps, 1 << 40).unwrap(),
                reference,
                "{} block at {first}",
                randomize.name()
            );
            assert_eq!(t_value(&ps, &[0, 1], 1 << 40).unwrap(), 0);
        }
    }
}

/// The 53-bit numerator of a value (exact).
fn digits53(x: f64) -> u64 {
    (x * (1u64 << 53) as f64) as u64
}

#[test]
fn owen_past_2_32_is_a_nested_scramble() {
    // A nested (Owen) scramble keeps, for every pair of points, the number of leading digits they
    // share (each digit's permutation depends only on the digits before it, and is a bijection).
    // Pairs sharing exactly p digits are built from the definition: index j and j ^ e with
    // x(e) = 2^(63-p), one of them below 2^32 where that helps cross the boundary.
    let randomize = SobolRandomize::Owen;
    let mut s = SamplerKind::Sobol { randomize }.build(16, 5).unwrap();
    let mut value = |dim: usize, i: u64| {
        s.start(UVec2::new(1, 1), i);
        let mut x = 0.0;
        for _ in 0..=dim {
            x = s.next_1d();
        }
        digits53(x)
    };
    for &dim in &DIMS {
        let v = directions_from_m(dim);
        for p in [0u32, 5, 31, 32, 33, 34, 40, 47, 52] {
            let e = solve(&v, 1 << (63 - p));
            assert_eq!(plain(&v, e), 1 << (63 - p));
            for j in [
                0u64,
                77,
                1 << 32,
                (1 << 40) + 12345,
                (1 << 63) + 7,
                u64::MAX,
            ] {
                // One side below 2^32 when e's own bits allow it.
                let j = if j == 0 { e & 0xffff_ffff } else { j };
                let (a, b) = (value(dim, j), value(dim, j ^ e));
                let shared = (a ^ b).leading_zeros() - 11;
                assert_eq!(
                    shared,
                    p,
                    "dim {dim}: {j} and {} share {shared} digits",
                    j ^ e
                );
            }
        }
    }
}

#[test]
fn owen_past_2_32_differs_by_seed_and_pixel() {
    let kind = SamplerKind::Sobol {
        randomize: SobolRandomize::Owen,
    };
    let draw = |seed: u64, pixel: UVec2, i: u64| {
        let mut s = kind.build(16, seed).unwrap();
        s.start(pixel, i);
        (0..40).map(|_| s.next_1d()).collect::<Vec<f64>>()
    };
    for i in BIG {
        let a = draw(1, UVec2::ZERO, i);
        assert!(a.iter().all(|x| (0.0..1.0).contains(x)));
        assert_eq!(a, draw(1, UVec2::ZERO, i), "deterministic");
        for b in [draw(2, UVec2::ZERO, i), draw(1, UVec2::new(0, 1), i)] {
            assert!(a.iter().zip(&b).all(|(x, y)| x != y), "index {i}");
        }
    }
}

// ---- every sampler at indices past 2^32 ----

use mcverify::sampler::radical_inverse::{PRIMES, radical_inverse};

#[test]
fn every_sampler_serves_every_u64_index() {
    // Values in [0, 1), deterministic, fill = the trait path across 2^32 and across the wrap at
    // 2^64, and no aliasing onto the index modulo 2^32.
    for kind in SamplerKind::catalog() {
        let mut s = kind.build(64, 7).unwrap();
        let pixel = UVec2::new(5, 3);
        let mut draw = |i: u64| {
            s.start(pixel, i);
            let mut v: Vec<f64> = (0..3).map(|_| s.next_1d()).collect();
            let p = s.next_2d();
            v.extend([p.x, p.y]);
            v
        };
        for i in BIG {
            let a = draw(i);
            assert!(
                a.iter().all(|x| (0.0..1.0).contains(x)),
                "{} {i}: {a:?}",
                kind.id()
            );
            assert_eq!(a, draw(i), "{} {i}", kind.id());
            if kind.id() != "naive" && kind.id() != "grid" && !kind.id().ends_with("-none") {
                // naive, grid and the plain sequences ignore or repeat by design; the others
                // must not give index i mod 2^32's values.
                assert_ne!(a, draw(i & 0xffff_ffff), "{} {i} aliases", kind.id());
            }
        }
        for first in [(1u64 << 32) - 3, u64::MAX - 2] {
            let dims = 5u32;
            let mut out = vec![0.0; 6 * dims as usize];
            let mut f = kind.build(64, 7).unwrap();
            f.fill(pixel, first, dims, &mut out);
            for (p, point) in out.chunks(dims as usize).enumerate() {
                let mut t = kind.build(64, 7).unwrap();
                t.start(pixel, first.wrapping_add(p as u64));
                let a = t.next_2d();
                let b = t.next_2d();
                let c = t.next_1d();
                assert_eq!(
                    point,
                    &[a.x, a.y, b.x, b.y, c],
                    "{} at {first}+{p}",
                    kind.id()
                );
            }
        }
    }
}

#[test]
fn plain_halton_is_the_radical_inverse_of_the_u64_index() {
    // Digits computed here: Phi_b(i) = sum_j d_j b^(-j-1), for i below each base's period
    // (b^(n_b) >= 3^30 here) and reduced modulo it above (the documented index period).
    let mut s = SamplerKind::Halton {
        randomize: mcverify::sampler::HaltonRandomize::None,
    }
    .build(16, 1)
    .unwrap();
    for i in [(1u64 << 32) + 1, (1 << 40) + 12345, (1 << 45) + 3] {
        s.start(UVec2::ZERO, i);
        for &b in &PRIMES[..3] {
            let (mut n, mut x, mut w) = (i, 0.0f64, 1.0 / b as f64);
            while n > 0 {
                x += (n % b as u64) as f64 * w;
                n /= b as u64;
                w /= b as f64;
            }
            let got = s.next_1d();
            assert!((got - x).abs() < 1e-13, "base {b} index {i}: {got} vs {x}");
        }
        assert_eq!(
            radical_inverse(0, i),
            (i.reverse_bits() >> 16) as f64 / 2f64.powi(48)
        );
    }
}
