//! Net quality measured exactly: the t-value of a point set of `n = 2^m` points as a `(t, m, s)`-net
//! in base 2, for the whole set and for every 2D projection, by counting points in elementary
//! intervals.
//!
//! **Definition** (Niederreiter, *Random Number Generation and Quasi-Monte Carlo Methods*, SIAM
//! 1992, §4.1; Dick and Pillichshammer, *Digital Nets and Sequences*, 2010, Def. 4.1). An
//! elementary interval in base 2 of shape `(k_1, ..., k_s)` is a box `prod_j [a_j 2^-k_j, (a_j + 1)
//! 2^-k_j)` with integers `0 <= a_j < 2^k_j`; its volume is `2^-(k_1 + ... + k_s)`. `n = 2^m` points
//! in `[0, 1)^s` form a `(t, m, s)`-net if every elementary interval of volume `2^(t - m)` (every
//! shape with `sum_j k_j = m - t`) holds exactly `2^t` points. Every set is an `(m, m, s)`-net, and a
//! `(t, m, s)`-net is also a `(t + 1, m, s)`-net, so the t-value (the smallest such `t`) is found by
//! trying `t = 0, 1, ...` in turn.
//!
//! **Cost and limits.** Checking one `t` costs one pass over the points per shape, and there are
//! `C(m - t + s - 1, s - 1)` shapes, so the work is at most `n sum_(t=0..m) C(m - t + s - 1, s - 1)
//! = n C(m + s, s)` point visits (fewer when a shape fails early). [`t_value`] refuses (returns
//! [`NetError::TooMuchWork`]) when that bound exceeds its `max_work` argument, and `m` must be at most
//! [`MAX_M`] (the count table has `2^(m - t)` cells). A 2D projection costs at most `n (m + 1)(m +
//! 2)/2` visits: about `2 * 10^7` for `n = 2^17`.

use crate::sampler::PointSet;
use serde::Serialize;

/// Largest `m` (sets of up to `2^MAX_M` points).
pub const MAX_M: u32 = 24;

/// Default work bound of [`t_value`] in point visits (about a second on one core).
pub const DEFAULT_MAX_WORK: u64 = 1 << 28;

/// Why a t-value was not computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetError {
    /// `n` is not a power of two (or is zero).
    #[error("{0} points: a net in base 2 has 2^m points")]
    NotPowerOfTwo(usize),
    /// `m` is larger than [`MAX_M`].
    #[error("2^{0} points: more than 2^{MAX_M}")]
    TooLarge(u32),
    /// A coordinate is outside `[0, 1)`.
    #[error("point {point}, dimension {dim}: {value} is outside [0, 1)")]
    OutOfRange {
        /// Point index.
        point: usize,
        /// Dimension.
        dim: usize,
        /// The value.
        value: f64,
    },
    /// A dimension index is not below the set's dimension, or none was given.
    #[error("dimensions {0:?}: not a non-empty list of dimensions of the set")]
    BadDims(Vec<usize>),
    /// The work bound `n C(m + s, s)` exceeds the limit.
    #[error("the check needs up to {work} point visits, more than the limit {limit}")]
    TooMuchWork {
        /// The bound for this set.
        work: u128,
        /// The limit given.
        limit: u64,
    },
}

/// The t-value of one 2D projection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct PairT {
    /// First dimension.
    pub a: usize,
    /// Second dimension.
    pub b: usize,
    /// The projection is a `(t, m, 2)`-net and not a `(t - 1, m, 2)`-net.
    pub t: u32,
}

/// Binomial coefficient `C(n, k)` in `u128`, saturating.
fn binomial(n: u32, k: u32) -> u128 {
    let k = k.min(n.saturating_sub(k));
    let mut c: u128 = 1;
    for i in 0..k {
        c = c.saturating_mul((n - i) as u128) / (i as u128 + 1);
    }
    c
}

/// Call `f` with every composition `(k_1, ..., k_s)` of `total` into `s` non-negative parts, in
/// lexicographic order, until `f` returns `false`; returns whether every call returned `true`.
fn each_composition(total: u32, parts: &mut [u32], f: &mut impl FnMut(&[u32]) -> bool) -> bool {
    fn rec(pos: usize, left: u32, parts: &mut [u32], f: &mut impl FnMut(&[u32]) -> bool) -> bool {
        if pos + 1 == parts.len() {
            parts[pos] = left;
            return f(parts);
        }
        for k in 0..=left {
            parts[pos] = k;
            if !rec(pos + 1, left - k, parts, f) {
                return false;
            }
        }
        true
    }
    rec(0, total, parts, f)
}

/// The t-value of dimensions `dims` of all `n = 2^m` points of `ps` as a `(t, m, s)`-net in base 2
/// (`s = dims.len()`): the smallest `t` such that every elementary interval of volume `2^(t - m)`
/// holds exactly `2^t` points (see the module docs for the definition, the reference and the cost).
/// Errors: `n` not a power of two, `m > MAX_M`, a coordinate outside `[0, 1)`, bad `dims`, or a work
/// bound `n C(m + s, s)` above `max_work`.
pub fn t_value(ps: &PointSet, dims: &[usize], max_work: u64) -> Result<u32, NetError> {
    if dims.is_empty() || dims.iter().any(|&d| d >= ps.dims) {
        return Err(NetError::BadDims(dims.to_vec()));
    }
    if ps.n == 0 || !ps.n.is_power_of_two() {
        return Err(NetError::NotPowerOfTwo(ps.n));
    }
    let m = ps.n.ilog2();
    if m > MAX_M {
        return Err(NetError::TooLarge(m));
    }
    let s = dims.len() as u32;
    let work = binomial(m + s, s).saturating_mul(ps.n as u128);
    if work > max_work as u128 {
        return Err(NetError::TooMuchWork {
            work,
            limit: max_work,
        });
    }
    // The first m binary digits of every coordinate: floor(x 2^m), exact in f64.
    let scale = (1u64 << m) as f64;
    let mut digits = Vec::with_capacity(ps.n * dims.len());
    for (i, p) in ps.iter().enumerate() {
        for &d in dims {
            let x = p[d];
            if !(0.0..1.0).contains(&x) {
                return Err(NetError::OutOfRange {
                    point: i,
                    dim: d,
                    value: x,
                });
            }
            digits.push((x * scale) as u64);
        }
    }
    let s = dims.len();
    let mut counts = vec![0u32; ps.n];
    let mut parts = vec![0u32; s];
    for t in 0..m {
        let cap = 1u32 << t;
        let holds = each_composition(m - t, &mut parts, &mut |shape| {
            let cells = 1usize << (m - t);
            counts[..cells].iter_mut().for_each(|c| *c = 0);
            for point in digits.chunks_exact(s) {
                // The cell index: the k_j leading digits of each coordinate, concatenated.
                let mut cell = 0u64;
                for (&x, &k) in point.iter().zip(shape) {
                    cell = (cell << k) | (x >> (m - k));
                }
                let c = &mut counts[cell as usize];
                *c += 1;
                if *c > cap {
                    return false;
                }
            }
            true
        });
        if holds {
            return Ok(t);
        }
    }
    Ok(m)
}

/// The t-value of every 2D projection `(a, b)`, `a < b`, of `ps` ([`t_value`] of `[a, b]`), in
/// order of `(a, b)`; the first error ends the list (the limits are those of [`t_value`] for
/// `s = 2`, checked once for all pairs: `n C(m + 2, 2)` visits per pair times the pair count
/// must be at most `max_work`).
pub fn projection_t_values(ps: &PointSet, max_work: u64) -> Result<Vec<PairT>, NetError> {
    let pairs = (ps.dims * ps.dims.saturating_sub(1) / 2) as u64;
    let per_pair = max_work / pairs.max(1);
    let mut out = Vec::new();
    for a in 0..ps.dims {
        for b in a + 1..ps.dims {
            out.push(PairT {
                a,
                b,
                t: t_value(ps, &[a, b], per_pair)?,
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::radical_inverse::radical_inverse;
    use crate::sampler::{SamplerKind, SobolRandomize, points};
    use crate::stats::stratification;

    fn hammersley(m: u32) -> PointSet {
        let n = 1usize << m;
        let data = (0..n)
            .flat_map(|i| [i as f64 / n as f64, radical_inverse(0, i as u64)])
            .collect();
        PointSet::new(2, data)
    }

    /// The definition, directly: every box of every shape summing to m - t, by nested loops.
    fn brute_is_net(ps: &PointSet, t: u32) -> bool {
        let m = ps.n.ilog2();
        let mut parts = vec![0u32; ps.dims];
        each_composition(m - t, &mut parts, &mut |shape| {
            let boxes: u64 = shape.iter().map(|&k| 1u64 << k).product();
            (0..boxes).all(|mut id| {
                let lo: Vec<f64> = shape
                    .iter()
                    .rev()
                    .map(|&k| {
                        let a = id % (1 << k);
                        id >>= k;
                        a as f64 / (1u64 << k) as f64
                    })
                    .collect::<Vec<_>>()
                    .into_iter()
                    .rev()
                    .collect();
                let inside = ps
                    .iter()
                    .filter(|p| {
                        (0..ps.dims).all(|j| {
                            let w = 1.0 / (1u64 << shape[j]) as f64;
                            p[j] >= lo[j] && p[j] < lo[j] + w
                        })
                    })
                    .count();
                inside == 1 << t
            })
        })
    }

    #[test]
    fn sobol_and_hammersley_are_zero_nets() {
        for m in 0..=10 {
            let n = 1u64 << m;
            let s = points::points(
                &SamplerKind::Sobol {
                    randomize: SobolRandomize::None,
                },
                n,
                2,
                1,
                0,
            )
            .unwrap();
            assert_eq!(t_value(&s, &[0, 1], DEFAULT_MAX_WORK), Ok(0), "sobol m={m}");
            assert_eq!(t_value(&hammersley(m), &[0, 1], DEFAULT_MAX_WORK), Ok(0));
        }
    }

    #[test]
    fn t_value_matches_the_definition_and_the_2d_check() {
        let mut x = 3u64;
        for m in 1..=6 {
            for dims in 1..=3usize {
                for trial in 0..6 {
                    let n = 1usize << m;
                    // Random points on a coarse dyadic grid, so small t-values occur.
                    let data: Vec<f64> = (0..n * dims)
                        .map(|_| {
                            x = crate::rng::mix64(x.wrapping_add(1));
                            (x >> 61) as f64 / 8.0 + ((x >> 20) & 0xff) as f64 / 2048.0
                        })
                        .collect();
                    let ps = if trial == 0 && dims == 2 {
                        hammersley(m)
                    } else {
                        PointSet::new(dims, data)
                    };
                    let all: Vec<usize> = (0..dims).collect();
                    let t = t_value(&ps, &all, DEFAULT_MAX_WORK).unwrap();
                    assert!(brute_is_net(&ps, t), "m={m} dims={dims}");
                    assert!(t == 0 || !brute_is_net(&ps, t - 1), "m={m} dims={dims}");
                    if dims == 2 {
                        assert_eq!(Some(t), stratification::net_t(&ps, 0, 1, m));
                    }
                }
            }
        }
    }

    #[test]
    fn limits_and_errors() {
        let ps = PointSet::new(2, vec![0.5; 6]);
        assert_eq!(
            t_value(&ps, &[0, 1], 1 << 20),
            Err(NetError::NotPowerOfTwo(3))
        );
        let one = PointSet::new(3, vec![0.25; 3]);
        assert_eq!(t_value(&one, &[0, 1, 2], 100), Ok(0));
        assert!(matches!(
            t_value(&one, &[3], 100),
            Err(NetError::BadDims(_))
        ));
        let same = PointSet::new(2, vec![0.1; 16]);
        assert_eq!(t_value(&same, &[0, 1], 1000), Ok(3));
        assert!(matches!(
            t_value(&same, &[0, 1], 10),
            Err(NetError::TooMuchWork { .. })
        ));
        let h = hammersley(4);
        let pairs = projection_t_values(&h, DEFAULT_MAX_WORK).unwrap();
        assert_eq!(pairs, vec![PairT { a: 0, b: 1, t: 0 }]);
    }
}
