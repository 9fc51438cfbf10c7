//! Progressive multi-jittered (0,2) sequences (PMJ02): the base sets, generated once per process
//! by the progressive construction with an exact search of the free elementary intervals, and
//! the sampler that randomises them per (seed, pixel, dimension pair) without breaking the nets.
//!
//! **References.** P. Christensen, A. Kensler and C. Kilpatrick, "Progressive Multi-Jittered
//! Sample Sequences", EGSR 2018 (the construction); M. Pharr, "Efficient Generation of Points
//! that Satisfy Two-Dimensional Elementary Intervals", JCGT 8(1) 2019 (the search of valid
//! strata as two independent tree walks); A. Helmer, P. Christensen and A. Kensler, "Stochastic
//! Generation of (t, s) Sample Sequences", EGSR 2021 (randomised generation of (0,2)-sequences,
//! whose aligned blocks are nets too). The code here is our own.
//!
//! **Definitions.** An elementary interval of shape `(a, L - a)` is a box `[i 2^-a, (i + 1) 2^-a)
//! x [j 2^-(L-a), (j + 1) 2^-(L-a))` (area `2^-L`). `2^L` points form a `(0, L, 2)`-net in base 2 if
//! every elementary interval of area `2^-L`, of each of the `L + 1` shapes, holds exactly one point.
//! A PMJ02 sequence is a sequence whose every prefix of `2^L` points is such a net.
//!
//! **Construction** (Christensen et al. 2018): coordinates are 32-bit fractions. Point 0 is
//! uniform. With `N = 4^k` points placed (one in each square of the `2^k x 2^k` grid, as the net
//! property implies), point `N + i` goes into the sub-square of the `2^(k+1)` grid diagonally
//! opposite point `i` inside point `i`'s square; then points `2N + i` and `3N + i` go into the two
//! sub-squares that are still empty in point `i`'s square: `2N + i` into the one beside point `i`
//! along x (x digit `k + 1` flipped), `3N + i` into the one beside point `i` along y (one
//! consistent choice for every square; with it no pass of our fixed seeds ever runs out of valid
//! strata, which would panic naming the point). Inside its sub-square a new point must avoid
//! every elementary interval of area `1 / (number of points after this pass)` already occupied.
//!
//! **The exact search** (Pharr 2019). A new point is confined to a sub-square: its leading `b`
//! digits of x (`sx`) and of y (`sy`) are fixed, and the pass makes a `(0, L, 2)`-net with
//! `L in {2b - 1, 2b}`. A shape `(a, L - a)` with `a >= b` needs at most `b` digits of y (all known),
//! so it constrains only the x digits; a shape with `a <= L - b` constrains only the y digits. The
//! valid positions are therefore a product `X x Y`: `X` = the leaves of a depth-first walk over x
//! digits `b+1..L`, pruned at every occupied interval (shape `a` checked at depth `a`), and `Y`
//! the same over y digits. The new point takes the first leaf each walk reaches with the child
//! order at every node drawn at random (every valid cell can be drawn, in O(L) steps plus
//! backtracking, instead of listing all leaves; the choice is not uniform over leaves), and its
//! digits below `L` are uniform.
//!
//! **What is guaranteed.** Every prefix of `2^L` points is a `(0, L, 2)`-net (the search enforces
//! it; the tests check it for every prefix of every base set by counting), so each coordinate's
//! prefixes of `2^L` points are stratified in `2^L` intervals. Aligned blocks `[j 2^m, (j + 1)
//! 2^m)` with `j > 0` are not enforced by the search; measured, every aligned block of the first
//! 2^16 points of every base set is a `(0, m, 2)`-net (so the base sets are (0,2)-sequences
//! there, the property Helmer et al. 2021 build in), and `tests/pmj02.rs` pins it.
//!
//! **Cost** (measured by `tests/pmj02.rs`, one core): about 1.5e6 points/s at 2^16 points (40
//! ms per base set) and 0.4-1e6 points/s at 2^20 (the occupancy bitsets outgrow the caches); a
//! base set is generated once per process and size level, when a pair first picks it.
//!
//! **Randomisation.** Each 2D request of the sampler (a dimension pair) has its own key from
//! `(seed, pixel, dimension)`, which picks one of [`BASE_SETS`] base sets and randomises it by
//! 1. a **shuffle of the index** that maps each octave `[2^K, 2^(K+1))` onto itself by a nested
//!    (Owen) scramble of its `K` low bits, most significant first: every prefix `[0, 2^L)` is
//!    mapped onto itself as a set (so it stays a net), and every aligned block onto an aligned
//!    block of the same size in the same octave (so block nets stay nets); different pairs get
//!    independent shuffles, which decorrelates them;
//! 2. **nested uniform (Owen) scrambling of each coordinate** ([`owen_scramble_u32`]): the leading
//!    `a` digits of the scrambled x are a bijective function of the leading `a` digits of x, so
//!    every elementary interval is mapped onto an interval of the same shape and every net stays a
//!    net; a Cranley-Patterson rotation would not keep this. Digits below 2^-32 are uniform.
//!
//! 1D requests use the x coordinate of such a pair (keyed apart from the 2D ones). Across pairs
//! the randomisations are independent, so higher-dimensional sets are Monte Carlo across pairs.

use super::hash::{self, below, pixel_id};
use super::radical_inverse::owen_scramble_u32;
use super::{Sampler, SamplerError};
use crate::rng::{self, GOLDEN_GAMMA, derive, mix64};
use glam::{DVec2, UVec2};
use std::sync::OnceLock;

/// Number of distinct base sets (each generated with its own fixed internal seed).
pub const BASE_SETS: usize = 4;

/// `log2` of the largest base-set size: 2^22 points.
pub const MAX_LOG2: u32 = 22;

/// Largest number of points (samples per pixel) of the sampler.
pub const MAX_POINTS: u64 = 1 << MAX_LOG2;

/// Sizes (`log2`) at which base sets are generated on demand; a sampler uses the smallest that
/// holds its samples per pixel. The construction is progressive and its random draws are keyed by
/// point index, so a smaller table is exactly the prefix of a larger one.
pub const LEVELS: [u32; 4] = [12, 16, 20, MAX_LOG2];

/// Fixed internal seed of the base sets (never derived from a user seed).
const BASE_SEED: u64 = 0x504d_4a30_3242_6173;

/// Why the point count is limited.
pub const LIMIT_WHY: &str = "PMJ02 base sets are generated up to 2^22 points";

/// Occupancy of the elementary intervals of area `2^-L`, one bit set per shape `(a, L - a)`.
struct Strata {
    l: u32,
    /// `occ[a]`: bit `(y_cell << a) | x_cell`, `x_cell` the leading `a` digits of x and `y_cell`
    /// the leading `L - a` digits of y.
    occ: Vec<Vec<u64>>,
}

impl Strata {
    fn new(l: u32, points: &[(u32, u32)]) -> Strata {
        let words = ((1usize << l) / 64).max(1);
        let mut s = Strata {
            l,
            occ: vec![vec![0u64; words]; l as usize + 1],
        };
        for &p in points {
            s.mark(p);
        }
        s
    }

    #[inline]
    fn cell(&self, a: u32, xc: u32, yc: u32) -> usize {
        ((yc as usize) << a) | xc as usize
    }

    #[inline]
    fn occupied(&self, a: u32, xc: u32, yc: u32) -> bool {
        let c = self.cell(a, xc, yc);
        self.occ[a as usize][c >> 6] >> (c & 63) & 1 == 1
    }

    fn mark(&mut self, (x, y): (u32, u32)) {
        let l = self.l;
        for a in 0..=l {
            let xc = lead(x, a);
            let yc = lead(y, l - a);
            let c = self.cell(a, xc, yc);
            self.occ[a as usize][c >> 6] |= 1 << (c & 63);
        }
    }

    /// A valid x cell (x digits `1..=L`): a depth-first walk over the x digits below the `b`
    /// fixed ones, shape `a` in `b..=L` checked at depth `a` (its y cell is the leading `L - a`
    /// digits of `sy`, which has `b >= L - a` digits), children tried in the order given by bit
    /// `a - b` of `order`; `None` if every branch is occupied.
    fn x_walk(&self, a: u32, xc: u32, b: u32, sy: u32, order: u64) -> Option<u32> {
        let yc = sy >> (b - (self.l - a));
        if self.occupied(a, xc, yc) {
            return None;
        }
        if a == self.l {
            return Some(xc);
        }
        let first = ((order >> (a - b)) & 1) as u32;
        self.x_walk(a + 1, 2 * xc + first, b, sy, order)
            .or_else(|| self.x_walk(a + 1, 2 * xc + (first ^ 1), b, sy, order))
    }

    /// A valid y cell (y digits `1..=L`): the same walk over y, shape `a = L - c` checked at y
    /// depth `c` in `b..=L` (its x cell is the leading `a` digits of `sx`).
    fn y_walk(&self, c: u32, yc: u32, b: u32, sx: u32, order: u64) -> Option<u32> {
        let a = self.l - c;
        if self.occupied(a, sx >> (b - a), yc) {
            return None;
        }
        if c == self.l {
            return Some(yc);
        }
        let first = ((order >> (c - b)) & 1) as u32;
        self.y_walk(c + 1, 2 * yc + first, b, sx, order)
            .or_else(|| self.y_walk(c + 1, 2 * yc + (first ^ 1), b, sx, order))
    }
}

/// The leading `d` digits of a 32-bit fraction (`d <= 32`).
#[inline(always)]
fn lead(x: u32, d: u32) -> u32 {
    if d == 0 { 0 } else { x >> (32 - d) }
}

/// Generator state of one base set.
struct Builder {
    key: u64,
    points: Vec<(u32, u32)>,
}

impl Builder {
    /// Random word `w` (0..4) of point `i`: every draw is keyed by the point it places, so the
    /// first `n` points never depend on how many are generated.
    #[inline]
    fn draw(&self, i: usize, w: u64) -> u64 {
        hash::bits(self.key, 4 * i as u64 + w)
    }

    /// Place point `i` in the sub-square with leading digits `(sx, sy)` (`b` digits each) of the
    /// pass whose nets have `2^L` points.
    fn place(&mut self, strata: &mut Strata, i: usize, b: u32, sx: u32, sy: u32) {
        let l = strata.l;
        let none = || {
            panic!(
                "PMJ02 construction: no valid stratum for point {i} (the construction guarantees one)"
            )
        };
        let xl = strata
            .x_walk(b, sx, b, sy, self.draw(i, 0))
            .unwrap_or_else(none);
        let yl = strata
            .y_walk(b, sy, b, sx, self.draw(i, 1))
            .unwrap_or_else(none);
        let low = |bits: u64| (bits >> 32) as u32 >> l;
        let x = (xl << (32 - l)) | low(self.draw(i, 2));
        let y = (yl << (32 - l)) | low(self.draw(i, 3));
        strata.mark((x, y));
        self.points[i] = (x, y);
    }
}

/// Generate base set `set` with `2^log2` points (`1 <= log2 <= MAX_LOG2`), packed `x << 32 | y`.
fn generate(set: usize, log2: u32) -> Vec<u64> {
    assert!((1..=MAX_LOG2).contains(&log2));
    let total = 1usize << log2;
    let key = rng::key(BASE_SEED, "pmj02-base", set as u64);
    let mut g = Builder {
        key,
        points: vec![(0, 0); total],
    };
    g.points[0] = ((g.draw(0, 2) >> 32) as u32, (g.draw(0, 3) >> 32) as u32);
    // n = 4^k points placed.
    let (mut n, mut k) = (1usize, 0u32);
    while n < total {
        let b = k + 1;
        // N -> 2N: diagonally opposite sub-squares; nets of 2^(2k+1) points.
        let mut strata = Strata::new(2 * k + 1, &g.points[..n]);
        for i in 0..n {
            let (x, y) = g.points[i];
            g.place(&mut strata, n + i, b, lead(x, b) ^ 1, lead(y, b) ^ 1);
        }
        if 2 * n >= total {
            break;
        }
        // 2N -> 4N: the two empty sub-squares of each square; nets of 2^(2k+2) points.
        let mut strata = Strata::new(2 * k + 2, &g.points[..2 * n]);
        for i in 0..n {
            let (x, y) = g.points[i];
            g.place(&mut strata, 2 * n + i, b, lead(x, b) ^ 1, lead(y, b));
        }
        for i in 0..n {
            let (x, y) = g.points[i];
            g.place(&mut strata, 3 * n + i, b, lead(x, b), lead(y, b) ^ 1);
        }
        n *= 4;
        k += 1;
    }
    g.points
        .iter()
        .map(|&(x, y)| ((x as u64) << 32) | y as u64)
        .collect()
}

/// Base set `set < BASE_SETS` at size `2^LEVELS[level]`, generated at first use.
fn table(set: usize, level: usize) -> &'static [u64] {
    static TABLES: [[OnceLock<Vec<u64>>; LEVELS.len()]; BASE_SETS] =
        [const { [const { OnceLock::new() }; LEVELS.len()] }; BASE_SETS];
    TABLES[set][level].get_or_init(|| generate(set, LEVELS[level]))
}

/// The smallest level holding `n` points (`n <= MAX_POINTS`).
fn level_for(n: u64) -> usize {
    LEVELS
        .iter()
        .position(|&l| n <= 1u64 << l)
        .expect("n <= MAX_POINTS")
}

/// Point `i` of base set `set` (`i < MAX_POINTS`) as two 32-bit fractions, unrandomised: the
/// construction itself, for tests and analysis.
pub fn base_point(set: usize, i: u32) -> (u32, u32) {
    let v = table(set, level_for(i as u64 + 1))[i as usize];
    ((v >> 32) as u32, v as u32)
}

/// The first `2^log2` points of base set `set` as 32-bit fractions (generated, not cached, for
/// tests that time or inspect the construction).
pub fn generate_base(set: usize, log2: u32) -> Vec<(u32, u32)> {
    generate(set, log2)
        .into_iter()
        .map(|v| ((v >> 32) as u32, v as u32))
        .collect()
}

/// The index shuffle of a pair: octave `[2^K, 2^(K+1))` onto itself by a nested scramble of the
/// `K` low bits (most significant first), keyed by `seed` and `K`; 0 and 1 are fixed.
#[inline(always)]
pub fn shuffle_index(i: u32, seed: u32) -> u32 {
    if i < 2 {
        return i;
    }
    let k = 31 - i.leading_zeros();
    let j = i ^ (1 << k);
    let s = seed ^ (k.wrapping_mul(0x9e37_79b9));
    (1 << k) | (owen_scramble_u32(j << (32 - k), s) >> (32 - k))
}

/// Progressive multi-jittered (0,2) sampling: see the module docs for the construction, the
/// guarantees and the randomisation.
///
/// **Limits.** At most [`MAX_POINTS`] samples per pixel ([`SamplerError::TooManyPoints`]).
/// Indices at or above the samples per pixel are served from the next larger base table; indices
/// at or above [`MAX_POINTS`] get independent uniform values.
///
/// **Cost.** A base set is generated the first time a pair picks it, at the smallest level that
/// holds the samples per pixel (measured in `tests/pmj02.rs`); a value is then a table lookup and
/// four hashes.
#[derive(Clone, Debug)]
pub struct Pmj02 {
    spp: u32,
    /// Index into [`LEVELS`] of the table that holds `spp` points (each base set is generated
    /// only when a pair first picks it).
    level: usize,
    seed_key: u64,
    pixel_key: u64,
    index: u64,
    dim: u32,
}

impl Pmj02 {
    /// A PMJ02 sampler with `1 <= spp <= MAX_POINTS` samples per pixel.
    pub fn new(spp: u32, seed: u64) -> Result<Pmj02, SamplerError> {
        if spp == 0 {
            return Err(SamplerError::ZeroPoints);
        }
        if spp as u64 > MAX_POINTS {
            return Err(SamplerError::TooManyPoints {
                sampler: "pmj02".into(),
                n: spp as u64,
                limit: MAX_POINTS,
                why: LIMIT_WHY,
            });
        }
        let level = level_for(spp as u64);
        let seed_key = rng::key(seed, "pmj02", 0);
        Ok(Pmj02 {
            spp,
            level,
            seed_key,
            pixel_key: derive(seed_key, 0),
            index: 0,
            dim: 0,
        })
    }

    /// The randomised point `index` of the pair keyed by `key`, as two 53-bit fractions.
    #[inline]
    fn pair(&self, index: u64, key: u64) -> (u64, u64) {
        let h1 = mix64(key);
        let h2 = mix64(key ^ GOLDEN_GAMMA);
        let low = hash::bits(key, index);
        if index >= MAX_POINTS {
            return (low >> 11, hash::bits(key ^ GOLDEN_GAMMA, index) >> 11);
        }
        let set = below(h2, BASE_SETS as u64) as usize;
        // index < MAX_POINTS = 2^22 here: the cast is exact.
        let j = shuffle_index(index as u32, h2 as u32);
        let t = table(set, self.level);
        let v = if (j as usize) < t.len() {
            t[j as usize]
        } else {
            table(set, level_for(j as u64 + 1))[j as usize]
        };
        let x = owen_scramble_u32((v >> 32) as u32, h1 as u32);
        let y = owen_scramble_u32(v as u32, (h1 >> 32) as u32);
        let mask = (1u64 << 21) - 1;
        (
            ((x as u64) << 21) | (low & mask),
            ((y as u64) << 21) | ((low >> 21) & mask),
        )
    }
}

/// A 53-bit fraction as a double in `[0, 1)` (exact).
#[inline(always)]
fn to_unit(bits: u64) -> f64 {
    (bits as i64) as f64 * (1.0 / (1u64 << 53) as f64)
}

impl Sampler for Pmj02 {
    fn name(&self) -> String {
        "pmj02".into()
    }
    fn samples_per_pixel(&self) -> u32 {
        self.spp
    }
    fn start(&mut self, pixel: UVec2, index: u64) {
        self.pixel_key = derive(self.seed_key, pixel_id(pixel));
        self.index = index;
        self.dim = 0;
    }
    #[inline]
    fn next_1d(&mut self) -> f64 {
        let (x, _) = self.pair(self.index, hash::dim_key(self.pixel_key, self.dim, false));
        self.dim = self.dim.saturating_add(1);
        to_unit(x)
    }
    #[inline]
    fn next_2d(&mut self) -> DVec2 {
        let (x, y) = self.pair(self.index, hash::dim_key(self.pixel_key, self.dim, true));
        self.dim = self.dim.saturating_add(2);
        DVec2::new(to_unit(x), to_unit(y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shuffle_keeps_octaves_and_is_a_bijection() {
        for seed in [0u32, 7, 0xdead_beef] {
            let mut seen = vec![false; 1 << 12];
            for i in 0..1u32 << 12 {
                let j = shuffle_index(i, seed);
                assert_eq!(31 - j.max(1).leading_zeros(), 31 - i.max(1).leading_zeros());
                assert!(!seen[j as usize]);
                seen[j as usize] = true;
            }
        }
    }

    #[test]
    fn small_tables_are_prefixes_of_large_ones() {
        let small = generate_base(1, 8);
        let large = generate_base(1, 12);
        assert_eq!(small[..], large[..256]);
    }
}
