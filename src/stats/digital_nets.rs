//! Net quality of digital nets from their generator matrices: the exact t-value of a digital
//! `(t, m, s)`-net in base 2 by linear algebra over GF(2), with no points generated.
//!
//! **Digital nets** (Niederreiter 1992, §4.3; Dick and Pillichshammer, *Digital Nets and
//! Sequences*, 2010, Ch. 4). Matrices `C_1, ..., C_s` over GF(2), each `m x m`, define `2^m` points:
//! write the index `i < 2^m` as the digit vector `(i_0, ..., i_(m-1))` (bit `k` of `i`), form
//! `y = C_j i` over GF(2), and take coordinate `j` as `sum_r y_r 2^-(r+1)`. Row `r` of `C_j` gives
//! digit `2^-(r+1)`.
//!
//! **The criterion** (Dick and Pillichshammer 2010, Thm. 4.52; Niederreiter 1992, Thm. 4.28). The
//! net is a `(t, m, s)`-net iff for every `d_1 + ... + d_s = m - t` (`d_j >= 0`) the `m - t` rows made
//! of the first `d_j` rows of every `C_j`, stacked, are linearly independent over GF(2). Why: an
//! elementary interval of shape `(d_1, ..., d_s)` fixes the first `d_j` digits of coordinate `j`,
//! i.e. the value of the stacked matrix times `i`; each of the `2^(m - t)` right-hand sides has
//! exactly `2^t` solutions iff the stacked matrix has full rank `m - t`. Independence of a set of rows
//! implies independence of every subset, so the criterion holding at `t` implies it at `t + 1`, and
//! the t-value (the smallest such `t`) is found by trying `t = 0, 1, ...`.
//!
//! **Algorithm and cost.** For one `t`, a depth-first walk over `d_1, d_2, ...` keeps the reduced
//! basis (Gaussian elimination by XOR, rows as 64-bit words) of the rows stacked so far, so every
//! composition costs at most `m - t` row insertions of `O(m)` word operations, and the walk stops at
//! the first dependent row. There are `C(m - t + s - 1, s - 1)` compositions per `t` and
//! `C(m + s, s)` over all `t`; [`t_value`] refuses (returns [`DigitalNetError::TooMuchWork`]) when
//! `m C(m + s, s)` row insertions exceed its `max_work`. For `s = 2` and `m = 32` that is 18 k row
//! insertions (microseconds).

use super::nets::PairT;
use crate::sampler::{SOBOL_DIMS, sobol_generator_columns};

/// Largest `m` (rows are 64-bit words).
pub const MAX_M: u32 = 64;

/// Largest `m` for Sobol matrices (32-bit direction numbers).
pub const SOBOL_MAX_M: u32 = 32;

/// Default work bound of [`t_value`] in row insertions (well under a second on one core).
pub const DEFAULT_MAX_WORK: u64 = 1 << 26;

/// Why a t-value from generator matrices was not computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DigitalNetError {
    /// No matrices.
    #[error("no generator matrices: s must be at least 1")]
    NoMatrices,
    /// `m` is larger than the limit.
    #[error("m = {m}: more than {limit}")]
    TooLarge {
        /// The `m` asked for.
        m: u32,
        /// The limit.
        limit: u32,
    },
    /// A matrix does not have `m` rows.
    #[error("matrix {matrix} has {rows} rows, expected m = {m}")]
    WrongRows {
        /// Which matrix (0-based).
        matrix: usize,
        /// Rows given.
        rows: usize,
        /// The `m` of the net.
        m: u32,
    },
    /// A row has a bit set at column `m` or above.
    #[error("matrix {matrix}, row {row}: {bits:#x} has bits at column {m} or above (m = {m})")]
    WideRow {
        /// Which matrix.
        matrix: usize,
        /// Which row.
        row: usize,
        /// The row's bits.
        bits: u64,
        /// The `m` of the net.
        m: u32,
    },
    /// A Sobol dimension past the direction table.
    #[error("Sobol dimension {0}: the direction numbers cover dimensions 0..{SOBOL_DIMS}")]
    BadSobolDim(usize),
    /// The work bound `m C(m + s, s)` exceeds the limit.
    #[error(
        "s = {s}, m = {m}: up to {work} row insertions, more than the limit {limit} (use fewer dimensions or a smaller m)"
    )]
    TooMuchWork {
        /// Dimensions.
        s: usize,
        /// `m`.
        m: u32,
        /// The bound for this net.
        work: u128,
        /// The limit given.
        limit: u64,
    },
}

/// An `m x m` generator matrix over GF(2), stored by rows: bit `k` of row `r` is entry `(r, k)`, the
/// coefficient of index bit `k` in digit `2^-(r+1)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GeneratorMatrix {
    m: u32,
    rows: Vec<u64>,
}

impl GeneratorMatrix {
    /// A matrix from its `m` rows (`m <= 64`; no bit at column `m` or above). `matrix` only names it
    /// in errors.
    pub fn from_rows(m: u32, rows: Vec<u64>, matrix: usize) -> Result<Self, DigitalNetError> {
        if m > MAX_M {
            return Err(DigitalNetError::TooLarge { m, limit: MAX_M });
        }
        if rows.len() != m as usize {
            return Err(DigitalNetError::WrongRows {
                matrix,
                rows: rows.len(),
                m,
            });
        }
        let mask = if m == 64 { u64::MAX } else { (1u64 << m) - 1 };
        if let Some((row, &bits)) = rows.iter().enumerate().find(|(_, r)| **r & !mask != 0) {
            return Err(DigitalNetError::WideRow {
                matrix,
                row,
                bits,
                m,
            });
        }
        Ok(GeneratorMatrix { m, rows })
    }

    /// The leading `m x m` block of a matrix given by 32-bit columns in the Sobol convention:
    /// bit `31 - r` of column `k` is entry `(r, k)` (`m <= 32`). The first `2^m` points use only
    /// columns `0..m`, and a box of volume `2^(t - m)` reads only digits `1..=m`, so this block
    /// decides the t-value of the first `2^m` points.
    pub fn from_columns_u32(m: u32, columns: &[u32; 32]) -> Result<Self, DigitalNetError> {
        if m > SOBOL_MAX_M {
            return Err(DigitalNetError::TooLarge {
                m,
                limit: SOBOL_MAX_M,
            });
        }
        let rows = (0..m)
            .map(|r| {
                (0..m).fold(0u64, |row, k| {
                    row | ((((columns[k as usize] >> (31 - r)) & 1) as u64) << k)
                })
            })
            .collect();
        Ok(GeneratorMatrix { m, rows })
    }

    /// The matrix of Sobol dimension `dim` (`dim < 1024`, `m <= 32`), from
    /// [`crate::sampler::sobol_generator_columns`].
    pub fn sobol(dim: usize, m: u32) -> Result<Self, DigitalNetError> {
        let columns = sobol_generator_columns(dim).ok_or(DigitalNetError::BadSobolDim(dim))?;
        Self::from_columns_u32(m, &columns)
    }

    /// `m`.
    pub fn m(&self) -> u32 {
        self.m
    }

    /// Row `r` (bit `k` = entry `(r, k)`).
    pub fn rows(&self) -> &[u64] {
        &self.rows
    }

    /// Coordinate of point `i < 2^m`: `sum_r <row_r, i> 2^-(r+1)` with the inner product over GF(2)
    /// (the parity of `row_r AND i`). Exact in f64 for `m <= 53`.
    pub fn coordinate(&self, i: u64) -> f64 {
        self.rows
            .iter()
            .enumerate()
            .filter(|(_, row)| (**row & i).count_ones() & 1 == 1)
            .map(|(r, _)| 0.5f64.powi(r as i32 + 1))
            .sum()
    }
}

/// A reduced basis over GF(2): `pivot[b]` is the basis row whose highest set bit is `b` (0 = none).
#[derive(Clone, Copy)]
struct Basis {
    pivot: [u64; 64],
}

impl Basis {
    /// Reduce `v` by the basis; insert it and return `true` if it is independent of it.
    #[inline]
    fn insert(&mut self, mut v: u64) -> bool {
        while v != 0 {
            let b = 63 - v.leading_zeros() as usize;
            if self.pivot[b] == 0 {
                self.pivot[b] = v;
                return true;
            }
            v ^= self.pivot[b];
        }
        false
    }
}

/// Every composition of `left` over matrices `j..` extends `basis` by independent rows.
fn all_independent(mats: &[GeneratorMatrix], j: usize, left: u32, basis: &Basis) -> bool {
    let rows = &mats[j].rows;
    let mut b = *basis;
    if j + 1 == mats.len() {
        return rows[..left as usize].iter().all(|&r| b.insert(r));
    }
    for d in 0..=left {
        if d > 0 && !b.insert(rows[d as usize - 1]) {
            return false;
        }
        if !all_independent(mats, j + 1, left - d, &b) {
            return false;
        }
    }
    true
}

/// Binomial coefficient `C(n, k)` in `u128`, saturating.
fn binomial(n: u32, k: u32) -> u128 {
    let k = k.min(n.saturating_sub(k));
    (0..k).fold(1u128, |c, i| {
        c.saturating_mul((n - i) as u128) / (i as u128 + 1)
    })
}

/// The t-value of the digital net with generator matrices `mats` (all `m x m`): the smallest `t`
/// such that for every `d_1 + ... + d_s = m - t` the first `d_j` rows of the `C_j`, stacked, are
/// linearly independent over GF(2) (the module docs give the reference, the reason and the cost).
/// Errors: no matrices, matrices of different `m`, or `m C(m + s, s)` row insertions above
/// `max_work`.
pub fn t_value(mats: &[GeneratorMatrix], max_work: u64) -> Result<u32, DigitalNetError> {
    let first = mats.first().ok_or(DigitalNetError::NoMatrices)?;
    let m = first.m;
    if let Some((matrix, c)) = mats.iter().enumerate().find(|(_, c)| c.m != m) {
        return Err(DigitalNetError::WrongRows {
            matrix,
            rows: c.rows.len(),
            m,
        });
    }
    let s = mats.len();
    let work = binomial(m + s as u32, s as u32).saturating_mul(m.max(1) as u128);
    if work > max_work as u128 {
        return Err(DigitalNetError::TooMuchWork {
            s,
            m,
            work,
            limit: max_work,
        });
    }
    let empty = Basis { pivot: [0; 64] };
    Ok((0..m)
        .find(|&t| all_independent(mats, 0, m - t, &empty))
        .unwrap_or(m))
}

/// The t-value of the first `2^m` plain Sobol points (`m <= 32`) of dimensions `dims` (each
/// `< 1024`), from their generator matrices. XOR and Owen scrambling keep it (both map every
/// elementary interval onto one of the same shape).
pub fn sobol_t_value(dims: &[usize], m: u32, max_work: u64) -> Result<u32, DigitalNetError> {
    let mats = dims
        .iter()
        .map(|&d| GeneratorMatrix::sobol(d, m))
        .collect::<Result<Vec<_>, _>>()?;
    t_value(&mats, max_work)
}

/// The t-value of every 2D projection `(a, b)`, `a < b < dims`, of the first `2^m` Sobol points, in
/// order of `(a, b)` ([`sobol_t_value`] of `[a, b]`; about `m^3` word operations per pair).
pub fn sobol_projection_t_values(dims: usize, m: u32) -> Result<Vec<PairT>, DigitalNetError> {
    if dims > SOBOL_DIMS {
        return Err(DigitalNetError::BadSobolDim(dims - 1));
    }
    let mats = (0..dims)
        .map(|d| GeneratorMatrix::sobol(d, m))
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = Vec::new();
    for a in 0..dims {
        for b in a + 1..dims {
            let pair = [mats[a].clone(), mats[b].clone()];
            out.push(PairT {
                a,
                b,
                t: t_value(&pair, DEFAULT_MAX_WORK)?,
            });
        }
    }
    Ok(out)
}

/// Largest `m` of [`net_points`] (2^24 points).
pub const NET_POINTS_MAX_M: u32 = 24;

/// Points of the digital net: point `i < 2^m` is `(C_1 i, ..., C_s i)` read as binary fractions
/// (for tests and for users who want to look at a net they built). Errors: no matrices, matrices of
/// different `m`, `m >` [`NET_POINTS_MAX_M`].
pub fn net_points(mats: &[GeneratorMatrix]) -> Result<crate::sampler::PointSet, DigitalNetError> {
    let m = mats.first().ok_or(DigitalNetError::NoMatrices)?.m;
    if m > NET_POINTS_MAX_M {
        return Err(DigitalNetError::TooLarge {
            m,
            limit: NET_POINTS_MAX_M,
        });
    }
    if let Some((matrix, c)) = mats.iter().enumerate().find(|(_, c)| c.m != m) {
        return Err(DigitalNetError::WrongRows {
            matrix,
            rows: c.rows.len(),
            m,
        });
    }
    let data = (0..1u64 << m)
        .flat_map(|i| mats.iter().map(move |c| c.coordinate(i)))
        .collect();
    Ok(crate::sampler::PointSet::new(mats.len(), data))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::{SamplerKind, SobolRandomize, points};
    use crate::stats::nets;

    fn sobol_points(m: u32, dims: u64) -> crate::sampler::PointSet {
        let kind = SamplerKind::Sobol {
            randomize: SobolRandomize::None,
        };
        points::points(&kind, 1 << m, dims, 0, 0).unwrap()
    }

    #[test]
    fn net_points_are_the_sobol_points() {
        let ps = sobol_points(8, 5);
        let mats: Vec<_> = (0..5)
            .map(|d| GeneratorMatrix::sobol(d, 8).unwrap())
            .collect();
        let built = net_points(&mats).unwrap();
        assert_eq!(built.n, ps.n);
        for (a, b) in built.iter().zip(ps.iter()) {
            for (x, y) in a.iter().zip(b) {
                // The sampler's low 21 bits are 0 for the plain sequence, and the first 8 digits
                // are the matrix's: the rest come from columns 8.. which index < 2^8 never reads.
                assert_eq!(*x, (*y * 256.0).floor() / 256.0);
            }
        }
    }

    #[test]
    fn first_two_sobol_dimensions_are_zero_nets_for_every_m() {
        for m in 0..=32 {
            assert_eq!(sobol_t_value(&[0, 1], m, DEFAULT_MAX_WORK), Ok(0), "m={m}");
        }
    }

    #[test]
    fn matrices_agree_with_counting_on_sobol_pairs() {
        // 12 dimensions: 66 pairs, many with t > 0 at m = 12.
        let mut positive = 0;
        for m in 1..=12 {
            let ps = sobol_points(m, 12);
            let counted = nets::projection_t_values(&ps, u64::MAX).unwrap();
            let from_mats = sobol_projection_t_values(12, m).unwrap();
            assert_eq!(counted, from_mats, "m={m}");
            positive += counted.iter().filter(|p| p.t > 0).count();
        }
        assert!(positive > 0);
    }

    #[test]
    fn known_sobol_pairs_with_positive_t() {
        // Pairs where counting the points finds t > 0 (pinned from a counting run), and the
        // matrices agree: the t-value is a property of the construction, not of the count.
        for (a, b, m, t) in [(1, 7, 6, 4), (0, 8, 10, 4), (5, 9, 12, 4), (2, 3, 12, 2)] {
            let ps = sobol_points(m, b as u64 + 1);
            assert_eq!(
                nets::t_value(&ps, &[a, b], u64::MAX),
                Ok(t),
                "({a}, {b}) m={m}"
            );
            assert_eq!(sobol_t_value(&[a, b], m, DEFAULT_MAX_WORK), Ok(t));
        }
    }

    #[test]
    fn scrambled_sobol_keeps_the_matrices_t_value() {
        // XOR and Owen scrambling map elementary intervals onto intervals of the same shape, so
        // the counted t-value of a scrambled set is the plain matrices' t-value.
        for randomize in [SobolRandomize::Xor, SobolRandomize::Owen] {
            let kind = SamplerKind::Sobol { randomize };
            for (m, rep) in [(6u32, 0u32), (9, 1), (11, 2)] {
                let ps = points::points(&kind, 1 << m, 8, 5, rep).unwrap();
                let counted = nets::projection_t_values(&ps, u64::MAX).unwrap();
                assert_eq!(counted, sobol_projection_t_values(8, m).unwrap(), "m={m}");
            }
        }
    }

    #[test]
    fn whole_sets_agree_with_counting() {
        for s in 1..=5u64 {
            for m in 0..=10 {
                let ps = sobol_points(m, s);
                let dims: Vec<usize> = (0..s as usize).collect();
                let counted = nets::t_value(&ps, &dims, u64::MAX).unwrap();
                assert_eq!(
                    sobol_t_value(&dims, m, DEFAULT_MAX_WORK),
                    Ok(counted),
                    "s={s} m={m}"
                );
            }
        }
    }

    #[test]
    fn random_matrices_agree_with_counting() {
        let mut x = 11u64;
        let mut seen = [0u32; 8];
        for trial in 0..300 {
            let m = 1 + trial % 8;
            let s = 1 + (trial / 8) % 3;
            let mats: Vec<_> = (0..s)
                .map(|j| {
                    let rows = (0..m)
                        .map(|_| {
                            x = crate::rng::mix64(x.wrapping_add(1));
                            x & ((1u64 << m) - 1)
                        })
                        .collect();
                    GeneratorMatrix::from_rows(m as u32, rows, j).unwrap()
                })
                .collect();
            let ps = net_points(&mats).unwrap();
            let dims: Vec<usize> = (0..s).collect();
            let counted = nets::t_value(&ps, &dims, u64::MAX).unwrap();
            assert_eq!(
                t_value(&mats, DEFAULT_MAX_WORK),
                Ok(counted),
                "trial {trial}"
            );
            seen[counted as usize] += 1;
        }
        // The random matrices reach several t-values, not only the trivial t = m.
        assert!(seen.iter().filter(|&&c| c > 0).count() >= 4, "{seen:?}");
    }

    #[test]
    fn bad_input_errors() {
        assert_eq!(t_value(&[], 10), Err(DigitalNetError::NoMatrices));
        assert_eq!(
            GeneratorMatrix::from_rows(65, vec![0; 65], 0),
            Err(DigitalNetError::TooLarge { m: 65, limit: 64 })
        );
        assert!(matches!(
            GeneratorMatrix::from_rows(3, vec![1, 2], 4),
            Err(DigitalNetError::WrongRows {
                matrix: 4,
                rows: 2,
                m: 3
            })
        ));
        assert!(matches!(
            GeneratorMatrix::from_rows(3, vec![1, 2, 8], 0),
            Err(DigitalNetError::WideRow { row: 2, .. })
        ));
        assert_eq!(
            GeneratorMatrix::sobol(1024, 4),
            Err(DigitalNetError::BadSobolDim(1024))
        );
        assert_eq!(
            GeneratorMatrix::sobol(3, 33),
            Err(DigitalNetError::TooLarge { m: 33, limit: 32 })
        );
        let a = GeneratorMatrix::sobol(0, 4).unwrap();
        let b = GeneratorMatrix::sobol(1, 5).unwrap();
        assert!(matches!(
            t_value(&[a, b], DEFAULT_MAX_WORK),
            Err(DigitalNetError::WrongRows { matrix: 1, .. })
        ));
        let err = sobol_t_value(&(0..40).collect::<Vec<_>>(), 32, DEFAULT_MAX_WORK).unwrap_err();
        assert!(matches!(err, DigitalNetError::TooMuchWork { s: 40, .. }));
        assert!(err.to_string().contains("more than the limit"), "{err}");
    }
}
