//! Fast Owen-scrambled radical inverses in prime bases `b >= 3`: the digit permutation by table
//! lookup, and batched generation of consecutive indices (several indices in lockstep, a shared
//! table of the top of the scrambling tree). Values are bit-identical to
//! [`super::radical_inverse::owen_numerator`]'s definition (tested exhaustively for the tables and
//! against the per-index definition for batches).
//!
//! **The scramble being computed** (see `owen_numerator`): the root node hash is
//! `h_0 = mix64(key ^ C)`; digit `d_j` of the index (least significant first) is replaced by
//! `sigma_j = permute_words(d_j, b, h_j, mix64(h_j ^ gamma))`, and `h_(j+1) = mix64(h_j + (d_j + 1)
//! gamma)`. The numerator is `N = sum_j sigma_j b^(n_b - 1 - j)`, accumulated here by Horner's rule
//! `N <- N b + sigma_j` over `j = 0..n_b` (exact in `u64`, the same integer).
//!
//! **Why a table is exact.** `permute_words` works on `w`-bit integers (`2^(w-1) < b <= 2^w`): it
//! xors key words masked to `w` bits, multiplies modulo `2^w` (whose low `w` bits depend only on
//! the low `w` bits of the factors), shifts masked values right and adds modulo `2^w`. So its result
//! depends only on the low `w` bits of each of its four 32-bit key words: `4w` bits. For `b <= 7`
//! (`w <= 3`) all `2^(4w) <= 4096` keys are tabulated (filled by calling `permute_words` itself),
//! which also removes the data-dependent cycle-walking branch; for `4 <= w <= 6` (`b <= 61`) each of
//! the three rounds (which depends on two key words and `x`: `3w` bits) and the closing step are
//! tabulated instead, and the cycle walk repeats the four lookups (one index at a time). Wider
//! bases call `permute_words`.
//!
//! **Why batches of `4 <= w <= 6` bases compute instead of looking up.** The walk's exit test
//! `x < b` fails for a lane with probability up to 15/32 (base 17), so as a branch it mispredicted
//! about every other digit and dominated 16D. In batches ([`walk_lanes`]) every lane runs a fixed
//! number of passes of `permute_words`'s own arithmetic (in 16-bit lanes: vector code, no table
//! gathers), a lane already below `b` keeping its value by a select, and only the rare lanes still
//! `>= b` afterwards walk on one by one: the same walk, so the same values.
//!
//! **Why batching is exact and faster.** The node at depth `K` depends only on `i mod b^K`, so in
//! a run of consecutive indices the nodes and partial numerators of the first `K` digits repeat
//! every `b^K` indices; they are computed once per batch into a table (`b^K <= 4096`, and only when
//! the batch holds at least `2 b^K` indices). The remaining digits come from an odometer (no
//! divisions), and [`LANES`] (32) indices are advanced in lockstep so that their independent hash
//! chains overlap in the pipeline instead of waiting on each other's multiply latency. The lanes
//! are kept as arrays by digit position, so on AVX2 machines (the loop is compiled for the
//! baseline and for AVX2, picked at run time) the hashes of all lanes are computed in vector
//! registers; bases 3, 5 and 7 look their permutations up in fixed-size tables (no bounds checks).
//! Base 2 has its own branch-free loop ([`base2_numerators`]). Only integer operations: every
//! copy gives the same bits.
//!
//! This file is long because the three exact fast paths (whole tables, the lane-wise cycle walk,
//! base 2) share the lockstep loop and its node layout, and their bit-for-bit tests against the
//! per-index definition belong beside them.

use super::hash::permute_words;
use super::radical_inverse::{Base, owen_low, owen_low_below_2_32, owen_scramble_u32};
use crate::rng::{GOLDEN_GAMMA, mix64};
use std::sync::OnceLock;

/// Indices advanced in lockstep: enough independent hash chains (four AVX2 vectors of `u64`) to
/// hide the multiply latency of `mix64` (with 8 lanes 16D ran about 1.4 times slower).
pub const LANES: usize = 32;

/// Most digits any base `b >= 3` keeps (base 3: 30).
const MAX_DIGITS: usize = 32;

/// Largest shared tree-top table, in entries.
const MAX_TABLE: u64 = 4096;

/// Root-hash constant of the scramble (the `C` of the module docs).
pub const ROOT: u64 = 0x4f77_656e_4861_6c74;

/// The digit permutation `permute_words(d, b, a, mix64(a ^ gamma))` of one tree node `a`.
#[derive(Clone, Copy, Debug)]
pub struct NodePerm {
    b: u32,
    w: u32,
    mask: u64,
    how: How,
}

#[derive(Clone, Copy, Debug)]
enum How {
    /// `table[key << 3 | d]`, `key` the `4w` relevant key bits (`b <= 7`).
    Whole(&'static [u8]),
    /// Per-round tables (`4 <= w <= 6`): `round[(ka << 2w) | (kb << w) | x]` is one round
    /// `x -> y ^ (y >> ceil(w/2))`, `y = ((x ^ ka) (kb | 1)) mod 2^w`, and `last[(k << w) | x]` the
    /// closing `x -> y ^ (y >> max(1, ceil(ceil(w/2)/2)))`, `y = (x + k) mod 2^w`; one pass of
    /// `permute_words` is three rounds and the closing step, repeated while the value is `>= b`.
    Rounds(&'static [u8], &'static [u8]),
    /// `permute_words` itself.
    Direct,
}

fn width(b: u32) -> u32 {
    32 - (b - 1).leading_zeros()
}

fn whole_table(b: u32) -> &'static [u8] {
    static TABLES: [OnceLock<Vec<u8>>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    let slot = match b {
        3 => 0,
        5 => 1,
        7 => 2,
        _ => unreachable!("whole tables exist for b = 3, 5, 7 only"),
    };
    TABLES[slot].get_or_init(|| {
        let w = width(b);
        let m = (1u64 << w) - 1;
        let mut t = vec![0u8; 8 << (4 * w)];
        for key in 0..1u64 << (4 * w) {
            let k = |r: u32| (key >> (r * w)) & m;
            let a = k(0) | (k(1) << 32);
            let bw = k(2) | (k(3) << 32);
            for d in 0..b {
                t[(key << 3 | d as u64) as usize] = permute_words(d, b, a, bw) as u8;
            }
        }
        t
    })
}

fn round_tables(w: u32) -> (&'static [u8], &'static [u8]) {
    static TABLES: [OnceLock<(Vec<u8>, Vec<u8>)>; 3] =
        [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    let t = TABLES[(w - 4) as usize].get_or_init(|| {
        let m = (1u32 << w) - 1;
        let shift = w.div_ceil(2);
        let last_shift = shift.div_ceil(2).max(1);
        let mut round = vec![0u8; 1 << (3 * w)];
        for ka in 0..=m {
            for kb in 0..=m {
                for x in 0..=m {
                    let y = ((x ^ ka).wrapping_mul(kb | 1)) & m;
                    round[((ka << (2 * w)) | (kb << w) | x) as usize] = (y ^ (y >> shift)) as u8;
                }
            }
        }
        let mut last = vec![0u8; 1 << (2 * w)];
        for k in 0..=m {
            for x in 0..=m {
                let y = x.wrapping_add(k) & m;
                last[((k << w) | x) as usize] = (y ^ (y >> last_shift)) as u8;
            }
        }
        (round, last)
    });
    (&t.0, &t.1)
}

impl NodePerm {
    /// The permutation of base `b >= 2`.
    pub fn new(b: u32) -> NodePerm {
        let w = width(b);
        let how = match (b, w) {
            (3 | 5 | 7, _) => How::Whole(whole_table(b)),
            (_, 4..=6) => {
                let (r, l) = round_tables(w);
                How::Rounds(r, l)
            }
            _ => How::Direct,
        };
        NodePerm {
            b,
            w,
            mask: (1u64 << w) - 1,
            how,
        }
    }

    /// `sigma(d)` at the node with hash `node`.
    #[inline(always)]
    pub fn apply(&self, d: u64, node: u64) -> u64 {
        let second = mix64(node ^ GOLDEN_GAMMA);
        self.apply_words(d, node, second)
    }

    /// `sigma(d)` with the node's second key word `second = mix64(node ^ gamma)` given.
    #[inline(always)]
    pub fn apply_words(&self, d: u64, node: u64, second: u64) -> u64 {
        let (m, w) = (self.mask, self.w);
        let k = [node & m, (node >> 32) & m, second & m, (second >> 32) & m];
        match self.how {
            How::Whole(t) => {
                let key = k[0] | k[1] << w | k[2] << (2 * w) | k[3] << (3 * w);
                t[(key << 3 | d) as usize] as u64
            }
            How::Rounds(round, last) => {
                let o0 = ((k[0] << w | k[1]) << w) as usize;
                let o1 = ((k[1] << w | k[2]) << w) as usize;
                let o2 = ((k[2] << w | k[3]) << w) as usize;
                let o3 = (k[3] << w) as usize;
                let mut x = d as usize;
                loop {
                    x = round[o0 | x] as usize;
                    x = round[o1 | x] as usize;
                    x = round[o2 | x] as usize;
                    x = last[o3 | x] as usize;
                    if x < self.b as usize {
                        return x as u64;
                    }
                }
            }
            How::Direct => permute_words(d as u32, self.b, node, second) as u64,
        }
    }
}

/// Base-2 Owen numerators of the indices `first, first + 1, ...` (reduced modulo the period
/// 2^48), exactly the base-2 branch of [`super::radical_inverse::owen_numerator`]: the 32 leading
/// digits by [`owen_scramble_u32`] with seed `mix64(key)`, the `n_2 - 32` digits below by
/// [`owen_low`] (the node's random bits for indices below 2^32, plus the nested scramble of the
/// index's bits above 32 past it). Plain loops of integer operations with no branch (one loop for
/// the indices below 2^32, which need no scramble of the bits above, one for the others),
/// compiled for the baseline and, picked at run time, for AVX2 (where they run as vector code);
/// every copy computes the same bits.
#[multiversion::multiversion(targets("x86_64+avx2+bmi1+bmi2"))]
pub fn base2_numerators(base: &Base, key: u64, first: u64, out: &mut [u64]) {
    debug_assert!(base.b == 2 && base.digits > 32 && base.digits <= 64);
    let seed = mix64(key) as u32;
    let low_bits = base.digits - 32;
    let top = |i: u64| (owen_scramble_u32((i as u32).reverse_bits(), seed) as u64) << low_bits;
    let mut p = 0;
    while p < out.len() {
        let i = (first.wrapping_add(p as u64)) & (base.period - 1);
        // Indices up to the next multiple of 2^32 or the period (at most to the end of `out`).
        let run = (((i | u32::MAX as u64) - i + 1) as usize).min(out.len() - p);
        let part = &mut out[p..p + run];
        if i >> 32 == 0 {
            for (q, n) in part.iter_mut().enumerate() {
                let i = i + q as u64;
                *n = top(i) | owen_low_below_2_32(key, i as u32, low_bits);
            }
        } else {
            for (q, n) in part.iter_mut().enumerate() {
                let i = i + q as u64;
                *n = top(i) | owen_low(key, i, low_bits);
            }
        }
        p += run;
    }
}

/// The child hash of `node` along digit `d`.
#[inline(always)]
pub fn child(node: u64, d: u64) -> u64 {
    mix64(node.wrapping_add((d + 1).wrapping_mul(GOLDEN_GAMMA)))
}

/// Reusable buffers of batched generation (no allocation once warm).
#[derive(Clone, Debug, Default)]
pub struct OwenBatch {
    /// `(node hash, partial numerator)` after the first `K` digits, per `i mod b^K`.
    top: Vec<(u64, u64)>,
}

impl OwenBatch {
    /// `out[p]` = the Owen-scrambled numerator of index `first + p` in `base` (`b >= 3`) keyed by
    /// `key`; every index must be below the period.
    pub fn numerators(&mut self, base: &Base, key: u64, first: u64, out: &mut [u64]) {
        debug_assert!(base.b >= 3);
        let count = out.len() as u64;
        if count == 0 {
            return;
        }
        debug_assert!(first + (count - 1) < base.period);
        let b = base.b as u64;
        let nd = base.digits as usize;
        let perm = NodePerm::new(base.b);
        // Depth of the shared top: b^K <= MAX_TABLE, used at least twice per entry.
        let (mut depth, mut span) = (0usize, 1u64);
        while depth < nd && span * b <= MAX_TABLE && 2 * span * b <= count {
            span *= b;
            depth += 1;
        }
        self.build_top(base, &perm, key, depth, span);
        // Digits of `first`, least significant first.
        let mut digits = [0u64; MAX_DIGITS];
        let mut q = first;
        for d in digits.iter_mut().take(nd) {
            let (qq, r) = base.div_b.div_rem(q);
            *d = r;
            q = qq;
        }
        let c = (first % span) as usize;
        let run = Run {
            top: &self.top,
            perm,
            b,
            depth,
            nd,
            span: span as usize,
        };
        lockstep(&run, digits, c, out);
    }

    /// Fill `top[c]`, `c < b^depth = span`, with the node and partial numerator after the first
    /// `depth` digits of any index `i` with `i mod b^depth = c`.
    fn build_top(&mut self, base: &Base, perm: &NodePerm, key: u64, depth: usize, span: u64) {
        let b = base.b as u64;
        self.top.clear();
        self.top.resize(span as usize, (0, 0));
        self.top[0] = (mix64(key ^ ROOT), 0);
        // Level j holds entries 0..b^j; child c + d b^j of entry c, written for d descending so
        // entry c (d = 0) is overwritten last.
        let mut width = 1usize;
        for _ in 0..depth {
            for c in 0..width {
                let (node, acc) = self.top[c];
                let second = mix64(node ^ GOLDEN_GAMMA);
                for d in (0..b).rev() {
                    self.top[c + d as usize * width] =
                        (child(node, d), acc * b + perm.apply_words(d, node, second));
                }
            }
            width *= b as usize;
        }
    }
}

/// The lockstep loop for one base, monomorphised for the commonest bases (so that `acc * b` is a
/// shift-and-add and the permutation table has a fixed size, so its lookups need no bounds
/// check) and compiled for the baseline and, picked at run time, for AVX2: the lanes' hashes are
/// then computed in vector registers. Integer arithmetic only, so every copy computes the same
/// bits.
#[multiversion::multiversion(targets("x86_64+avx2+bmi1+bmi2"))]
fn lockstep(run: &Run, digits: [u64; MAX_DIGITS], c: usize, out: &mut [u64]) {
    let w = run.perm.w;
    let perm = run.perm;
    let one = |d, [node, second]: [u64; 2]| perm.apply_words(d, node, second);
    match (run.b, run.perm.how) {
        (3, How::Whole(t)) => {
            let t: &[u8; 2048] = t.try_into().expect("base-3 table has 8 << 8 entries");
            run.go(
                digits,
                c,
                out,
                |a| a * 3,
                lanes_of(|d, k| whole(t, w, d, k)),
                one,
            )
        }
        (5, How::Whole(t)) => {
            let t: &[u8; 32768] = t.try_into().expect("base-5 table has 8 << 12 entries");
            run.go(
                digits,
                c,
                out,
                |a| a * 5,
                lanes_of(|d, k| whole(t, w, d, k)),
                one,
            )
        }
        (7, How::Whole(t)) => {
            let t: &[u8; 32768] = t.try_into().expect("base-7 table has 8 << 12 entries");
            run.go(
                digits,
                c,
                out,
                |a| a * 7,
                lanes_of(|d, k| whole(t, w, d, k)),
                one,
            )
        }
        (b, How::Rounds(..)) => {
            let passes = fixed_passes(b as u32, w);
            let b16 = b as u16;
            match w {
                4 => run.go(
                    digits,
                    c,
                    out,
                    |a| a * b,
                    |d, n, s| walk_lanes::<4>(b16, passes, d, n, s),
                    one,
                ),
                5 => run.go(
                    digits,
                    c,
                    out,
                    |a| a * b,
                    |d, n, s| walk_lanes::<5>(b16, passes, d, n, s),
                    one,
                ),
                _ => run.go(
                    digits,
                    c,
                    out,
                    |a| a * b,
                    |d, n, s| walk_lanes::<6>(b16, passes, d, n, s),
                    one,
                ),
            }
        }
        (b, _) => run.go(digits, c, out, |a| a * b, lanes_of(one), one),
    }
}

/// A per-lane permutation applied to every lane.
#[inline(always)]
fn lanes_of(
    sigma: impl Fn(u64, [u64; 2]) -> u64,
) -> impl Fn(&[u64; LANES], &[u64; LANES], &[u64; LANES]) -> [u64; LANES] {
    move |d, node, second| std::array::from_fn(|l| sigma(d[l], [node[l], second[l]]))
}

/// Passes of `permute_words`'s cycle walk run unconditionally for all lanes by [`walk_lanes`]:
/// the fewest after which some of the [`LANES`] lanes still needs another pass with probability
/// below about 1/3 (a lane is still `>= b` after `p` passes with probability about
/// `((2^w - b) / 2^w)^p`).
fn fixed_passes(b: u32, w: u32) -> u32 {
    let q = ((1u32 << w) - b) as f64 / (1u32 << w) as f64;
    let mut p = 1;
    while p < 12 && 3.0 * LANES as f64 * q.powi(p as i32) > 1.0 {
        p += 1;
    }
    p
}

/// [`NodePerm::apply_words`] of `4 <= W <= 6` bit bases for all lanes, computed (not looked up)
/// in 16-bit lanes: `permute_words` only multiplies, adds, xors and shifts right values masked to
/// `W` bits, so the low `W` bits of 16-bit arithmetic are its bits (and 16-bit lanes multiply as
/// vectors on SSE2 already, `pmullw`). The cycle walk runs `passes` passes for every lane, a lane
/// that is already below `b` keeping its value (a select, not a branch), and then finishes the
/// rare lanes still `>= b` one by one: the same walk, so the same values.
#[inline(always)]
fn walk_lanes<const W: u32>(
    b: u16,
    passes: u32,
    d: &[u64; LANES],
    node: &[u64; LANES],
    second: &[u64; LANES],
) -> [u64; LANES] {
    let m: u16 = (1 << W) - 1;
    let shift = W.div_ceil(2);
    let last_shift = shift.div_ceil(2).max(1);
    let k0: [u16; LANES] = std::array::from_fn(|l| node[l] as u16 & m);
    let k1: [u16; LANES] = std::array::from_fn(|l| (node[l] >> 32) as u16 & m);
    let k2: [u16; LANES] = std::array::from_fn(|l| second[l] as u16 & m);
    let k3: [u16; LANES] = std::array::from_fn(|l| (second[l] >> 32) as u16 & m);
    let pass = |x: u16, l: usize| {
        let mut x = x;
        x ^= k0[l];
        x = x.wrapping_mul(k1[l] | 1) & m;
        x ^= x >> shift;
        x ^= k1[l];
        x = x.wrapping_mul(k2[l] | 1) & m;
        x ^= x >> shift;
        x ^= k2[l];
        x = x.wrapping_mul(k3[l] | 1) & m;
        x ^= x >> shift;
        x = x.wrapping_add(k3[l]) & m;
        x ^ (x >> last_shift)
    };
    let mut x: [u16; LANES] = std::array::from_fn(|l| pass(d[l] as u16, l));
    for _ in 1..passes {
        for (l, xl) in x.iter_mut().enumerate() {
            let y = pass(*xl, l);
            *xl = if *xl < b { *xl } else { y };
        }
    }
    if x.iter().any(|&v| v >= b) {
        for (l, xl) in x.iter_mut().enumerate() {
            while *xl >= b {
                *xl = pass(*xl, l);
            }
        }
    }
    std::array::from_fn(|l| x[l] as u64)
}

/// The whole-table lookup of [`NodePerm::apply_words`] (`b <= 7`) for a table of fixed size `N`
/// (a power of two: the index mask keeps it in range and changes nothing, since the index is
/// below `N`).
#[inline(always)]
fn whole<const N: usize>(t: &[u8; N], w: u32, d: u64, [node, second]: [u64; 2]) -> u64 {
    let m = (1u64 << w) - 1;
    let key = (node & m)
        | ((node >> 32) & m) << w
        | (second & m) << (2 * w)
        | ((second >> 32) & m) << (3 * w);
    t[((key << 3 | d) as usize) & (N - 1)] as u64
}

/// The lockstep loop of [`OwenBatch::numerators`] over a shared top of depth `depth`.
struct Run<'a> {
    top: &'a [(u64, u64)],
    perm: NodePerm,
    b: u64,
    depth: usize,
    nd: usize,
    span: usize,
}

impl Run<'_> {
    /// Numerators of consecutive indices starting at the one with `digits` (least significant
    /// first) and `i mod b^depth = c`; `mul_b(a) = a b`, `sigma(d, [node, second])` the node's
    /// digit permutation given its two key words.
    #[inline(always)]
    fn go(
        &self,
        mut digits: [u64; MAX_DIGITS],
        mut c: usize,
        out: &mut [u64],
        mul_b: impl Fn(u64) -> u64,
        sigma_lanes: impl Fn(&[u64; LANES], &[u64; LANES], &[u64; LANES]) -> [u64; LANES],
        sigma: impl Fn(u64, [u64; 2]) -> u64,
    ) {
        let (b, nd, depth) = (self.b, self.nd, self.depth);
        // (d + 1) gamma per digit, kept beside the digit so the child hash needs no multiply.
        let mut gam = [0u64; MAX_DIGITS];
        for (g, &d) in gam.iter_mut().zip(&digits) {
            *g = (d + 1).wrapping_mul(GOLDEN_GAMMA);
        }
        let advance =
            |digits: &mut [u64; MAX_DIGITS], gam: &mut [u64; MAX_DIGITS], c: &mut usize| {
                let mut j = 0;
                digits[0] += 1;
                gam[0] = gam[0].wrapping_add(GOLDEN_GAMMA);
                while digits[j] == b && j + 1 < nd {
                    digits[j] = 0;
                    gam[j] = GOLDEN_GAMMA;
                    j += 1;
                    digits[j] += 1;
                    gam[j] = gam[j].wrapping_add(GOLDEN_GAMMA);
                }
                *c += 1;
                if *c == self.span {
                    *c = 0;
                }
            };
        let mut chunks = out.chunks_exact_mut(LANES);
        // Digits and (d + 1) gamma of the lanes, by digit position (structure of arrays, so each
        // step below is a plain loop over lanes: vector code on AVX2).
        let mut dig = [[0u64; LANES]; MAX_DIGITS];
        let mut gm = [[0u64; LANES]; MAX_DIGITS];
        for chunk in &mut chunks {
            let mut node = [0u64; LANES];
            let mut acc = [0u64; LANES];
            for l in 0..LANES {
                (node[l], acc[l]) = self.top[c];
                for j in depth..nd {
                    dig[j][l] = digits[j];
                    gm[j][l] = gam[j];
                }
                advance(&mut digits, &mut gam, &mut c);
            }
            for (dj, gj) in dig[depth..nd].iter().zip(&gm[depth..nd]) {
                let second: [u64; LANES] = std::array::from_fn(|l| mix64(node[l] ^ GOLDEN_GAMMA));
                let s = sigma_lanes(dj, &node, &second);
                for l in 0..LANES {
                    acc[l] = mul_b(acc[l]) + s[l];
                    node[l] = mix64(node[l].wrapping_add(gj[l]));
                }
            }
            chunk.copy_from_slice(&acc);
        }
        for x in chunks.into_remainder() {
            let (mut node, mut acc) = self.top[c];
            for (&d, &g) in digits[depth..nd].iter().zip(&gam[depth..nd]) {
                acc = mul_b(acc) + sigma(d, [node, mix64(node ^ GOLDEN_GAMMA)]);
                node = mix64(node.wrapping_add(g));
            }
            *x = acc;
            advance(&mut digits, &mut gam, &mut c);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::radical_inverse::{bases, owen_numerator};

    #[test]
    fn tables_match_permute_words() {
        for b in [3u32, 5, 7, 11, 13, 17, 31, 37, 61, 67, 8161] {
            let p = NodePerm::new(b);
            let mut x = 9u64;
            for _ in 0..20_000 {
                x = mix64(x.wrapping_add(b as u64));
                let (a, s) = (x, mix64(x ^ 1));
                for d in 0..b {
                    assert_eq!(
                        p.apply_words(d as u64, a, s),
                        permute_words(d, b, a, s) as u64
                    );
                }
            }
        }
    }

    #[test]
    fn base2_numerators_match_the_definition() {
        let base = &bases()[0];
        for (first, count) in [
            (0u64, 1usize),
            (0, 1000),
            (77_777, 513),
            (u32::MAX as u64 - 20, 40),
            ((1 << 32) + 5, 300),
            ((3 << 32) - 100, 300),
            ((1 << 38) - 7, 20),
            ((1 << 48) - 10, 30),
        ] {
            let key = mix64(first ^ 3);
            let mut out = vec![0u64; count];
            base2_numerators(base, key, first, &mut out);
            for (p, &n) in out.iter().enumerate() {
                let i = base.reduce(first + p as u64);
                assert_eq!(n, owen_numerator(base, i, key), "index {i}");
            }
        }
    }

    #[test]
    fn batches_match_the_definition() {
        let mut batch = OwenBatch::default();
        // Bases 3, 5, 7 (whole tables), 11, 13, 17, 31, 41, 61 (computed walks of 4, 5, 6 bits),
        // 127 and wider (`permute_words`).
        for dim in [1usize, 2, 3, 4, 5, 6, 10, 12, 17, 30, 200, 1023] {
            let base = &bases()[dim];
            for (first, count) in [
                (0u64, 1usize),
                (0, 7),
                (17, 100),
                (5, 3000),
                (123_456, 9000),
                ((1 << 32) - 100, 100),
            ] {
                let key = mix64(first ^ dim as u64);
                let mut out = vec![0u64; count];
                batch.numerators(base, key, first, &mut out);
                for (p, &n) in out.iter().enumerate() {
                    assert_eq!(
                        n,
                        owen_numerator(base, first + p as u64, key),
                        "base {} index {}",
                        base.b,
                        first + p as u64
                    );
                }
            }
        }
    }
}
