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
