//! Radical inverses in prime bases, plain and randomised (digit permutations, Owen scrambling).
//!
//! This file is long because its unit tests (about 150 lines, against the definitions and
//! exact digit boxes) sit beside the code they check; the code itself is under 500 lines.
//!
//! The radical inverse of `i = sum_j d_j b^j` in base `b` is `Phi_b(i) = sum_j d_j b^(-j-1)`: the
//! digits mirrored about the radix point (PBRT 4th ed. §8.6.1). Dimension `k` of the Halton sequence
//! uses the `k`-th prime (§8.6.2).
//!
//! **Exact arithmetic.** We keep `n_b` digits, with `n_b` chosen so that `b^(n_b) <= 2^51`, and
//! compute the integer `N = sum_{j < n_b} sigma_j(d_j) b^(n_b - 1 - j)` exactly in `u64`; the value
//! is `N / b^(n_b)` rounded upward ([`to_unit`]). So the value is a pure function of the digits,
//! bit-identical on every path (table, loop, any thread), and a point whose first `m` digits are
//! `D` lies in the box `[D b^-m, (D + 1) b^-m)` even after rounding: never below the left edge, and
//! at least `b^(-n_b) >= 2^-51` below the right edge. Values are multiples of `b^(-n_b)`, with
//! `b^(n_b) > 2^38` for every base here (base 2: 2^48, base 3: 3^30 ~ 2^47.5), far finer than `f32`.
//! Indices are reduced modulo `b^(n_b)` (> 2^38): the index limit of a Halton dimension.
//!
//! **Randomisations** (each digit position `j` gets a bijection `sigma_j` of `{0..b-1}`):
//! - identity (plain Halton);
//! - random digit permutations, one uniformly random permutation per (dimension, digit position),
//!   applied to *all* `n_b` digits including the trailing zeros of `i` (pbrt-v4 `DigitPermutation`,
//!   PBRT 4th ed. §8.6.3); without the trailing digits the values would all be multiples of
//!   `b^-(digits of i)` and the first point would stay at 0;
//! - Owen scrambling (nested uniform scrambling, Owen 1995): `sigma_j` also depends on the digits
//!   `d_0..d_(j-1)` above it: a keyed hash permutation per tree node (see [`owen_numerator`]).
//!   Base 2 uses the bitwise hash of [`owen_scramble_u32`] for its 32 leading digits and, below
//!   them, the nested scramble of [`owen_low`] (so the scramble stays nested past index 2^32;
//!   before, those digits were a plain hash of the index).
//!
//! **Speed.** Digits are processed in groups of `G_b` (the largest `G` with `b^G <= 256`) through
//! tables of `b^G` precomputed group contributions, with division by `b^G` done by a multiply
//! ([`FastDiv`]). Base 2 needs no tables: its permutations are bit flips, so `N` is the reversed bits
//! XOR a mask.

use super::hash::below;
use crate::rng::{derive, mix64};
use std::sync::OnceLock;

/// Number of prime bases available: Halton sequences have at most this many dimensions.
pub const PRIME_COUNT: usize = 1024;

/// The first [`PRIME_COUNT`] primes, 2 to 8161.
pub static PRIMES: [u32; PRIME_COUNT] = first_primes();

const fn first_primes() -> [u32; PRIME_COUNT] {
    let mut out = [0u32; PRIME_COUNT];
    let mut count = 0;
    let mut c = 2u32;
    while count < PRIME_COUNT {
        let mut is_prime = true;
        let mut k = 0;
        while k < count && out[k] * out[k] <= c {
            if c.is_multiple_of(out[k]) {
                is_prime = false;
                break;
            }
            k += 1;
        }
        if is_prime {
            out[count] = c;
            count += 1;
        }
        c += 1;
    }
    out
}

/// Division of `u64` by a constant via one high multiply (Granlund and Montgomery, "Division by
/// invariant integers using multiplication", PLDI 1994, §4): with `l = ceil(log2 d)` and
/// `m = floor(2^64 (2^l - d) / d) + 1`, `t = mulhi(m, n)` gives `n / d = (t + ((n - t) >> 1)) >> (l - 1)`
/// for every 64-bit `n` (shifts adjusted for `l = 0`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FastDiv {
    d: u64,
    m: u64,
    s1: u32,
    s2: u32,
}

impl FastDiv {
    /// Divider by `d >= 1`.
    pub const fn new(d: u64) -> FastDiv {
        assert!(d >= 1);
        let l = 64 - (d - 1).leading_zeros();
        let m = ((1u128 << 64) * ((1u128 << l) - d as u128) / d as u128 + 1) as u64;
        let s1 = if l < 1 { l } else { 1 };
        let s2 = l.saturating_sub(1);
        FastDiv { d, m, s1, s2 }
    }

    /// `n / d`.
    #[inline(always)]
    pub fn div(&self, n: u64) -> u64 {
        let t = ((self.m as u128 * n as u128) >> 64) as u64;
        (t + ((n - t) >> self.s1)) >> self.s2
    }

    /// `(n / d, n % d)`.
    #[inline(always)]
    pub fn div_rem(&self, n: u64) -> (u64, u64) {
        let q = self.div(n);
        (q, n - q * self.d)
    }
}

/// Precomputed facts about one prime base.
#[derive(Clone, Debug)]
pub struct Base {
    /// The prime.
    pub b: u32,
    /// Digits kept, `n_b`; a multiple of `group`.
    pub digits: u32,
    /// Digits per table group, `G_b`.
    pub group: u32,
    /// `b^(n_b)` (the index period and the denominator).
    pub period: u64,
    /// `b^(n_b)` as `f64` (exact).
    pub denom: f64,
    /// `1 / b^(n_b)` (exact only for base 2, the only base it is used for).
    pub inv_denom: f64,
    /// `b^G`.
    pub group_size: u64,
    /// Divider by `b`.
    pub div_b: FastDiv,
    /// Divider by `b^G`.
    pub div_group: FastDiv,
    /// Divider by `b^(n_b)`.
    pub div_period: FastDiv,
    /// Weight of digit position `j`: `b^(n_b - 1 - j)`.
    pub weight: Vec<u64>,
    /// Identity group table: `rev[c]` is the `G`-digit reversal of `c` (empty when `G = 1`).
    pub rev: Vec<u64>,
}

impl Base {
    fn new(b: u32) -> Base {
        let b64 = b as u64;
        let mut max_digits = 0u32;
        let mut p: u128 = 1;
        while p * b as u128 <= 1u128 << 51 {
            p *= b as u128;
            max_digits += 1;
        }
        let mut group = 0u32;
        let mut g: u64 = 1;
        while g * b64 <= 256 {
            g *= b64;
            group += 1;
        }
        let group = group.max(1);
        let group_size = b64.pow(group);
        let digits = max_digits / group * group;
        let period = b64.pow(digits);
        let weight = (0..digits).map(|j| b64.pow(digits - 1 - j)).collect();
        let rev = if group > 1 {
            (0..group_size)
                .map(|c| {
                    let (mut c, mut r) = (c, 0u64);
                    for _ in 0..group {
                        r = r * b64 + c % b64;
                        c /= b64;
                    }
                    r
                })
                .collect()
        } else {
            Vec::new()
        };
        Base {
            b,
            digits,
            group,
            period,
            denom: period as f64,
            inv_denom: 1.0 / period as f64,
            group_size,
            div_b: FastDiv::new(b64),
            div_group: FastDiv::new(group_size),
            div_period: FastDiv::new(period),
            weight,
            rev,
        }
    }

    /// Identity contribution of the first digit group when its chunk value is `c < b^G`.
    #[inline(always)]
    pub fn identity_group0(&self, c: u64) -> u64 {
        let r = if self.group > 1 {
            self.rev[c as usize]
        } else {
            c
        };
        r * self.weight[self.group as usize - 1]
    }

    /// Reduce an index modulo the period (digits past `n_b` do not contribute).
    #[inline(always)]
    pub fn reduce(&self, i: u64) -> u64 {
        if i < self.period {
            i
        } else {
            self.div_period.div_rem(i).1
        }
    }
}

/// The [`Base`] of every dimension (index = dimension).
pub fn bases() -> &'static [Base] {
    static BASES: OnceLock<Vec<Base>> = OnceLock::new();
    BASES.get_or_init(|| PRIMES.iter().map(|&b| Base::new(b)).collect())
}

/// The [`Base`] of dimension `dim < PRIME_COUNT`.
pub fn base(dim: usize) -> &'static Base {
    &bases()[dim]
}

/// The plain radical-inverse numerator `N` (identity permutations) of `i` in the base of `dim`.
#[inline]
pub fn radical_inverse_numerator(base: &Base, i: u64) -> u64 {
    let mut i = base.reduce(i);
    if base.b == 2 {
        return i.reverse_bits() >> (64 - base.digits);
    }
    let mut acc = 0u64;
    if base.group == 1 {
        let mut j = 0usize;
        while i != 0 {
            let (q, d) = base.div_b.div_rem(i);
            acc += d * base.weight[j];
            i = q;
            j += 1;
        }
    } else {
        let mut g = 0u32;
        while i != 0 {
            let (q, c) = base.div_group.div_rem(i);
            // Group g holds digit positions gG..gG+G-1; its reversal scales by b^(n - (g+1)G).
            acc += base.rev[c as usize] * base.weight[(g * base.group + base.group - 1) as usize];
            i = q;
            g += 1;
        }
    }
    acc
}

/// `N / b^(n_b)` rounded **upward** to a double (the smallest double `x >= N / b^(n_b)`).
///
/// Why upward: a point whose digits end in zeros lies exactly on the left edge of its box
/// (`Phi_b(i) = k / b^m` for `i < b^m`); rounded to nearest it could fall a hair below the edge, and
/// `floor(x * b^m)` would put it in the box to the left. Rounded upward it is never below the edge,
/// and never reaches the right edge, which is at least `b^(-n_b) >= 2^-51` (more than 4 ulps) away.
/// The correction is exact integer arithmetic: with `x = M 2^-s`, compare `M b^(n_b)` with `N 2^s`
/// (both about 2^104, so they fit in `u128`). Base 2 is exact and never corrected.
#[inline(always)]
pub fn to_unit(numerator: u64, base: &Base) -> f64 {
    // numerator < 2^51: the signed conversion is exact and one instruction.
    if base.b == 2 {
        return (numerator as i64) as f64 * base.inv_denom;
    }
    let x = (numerator as i64) as f64 / base.denom;
    if numerator == 0 {
        return 0.0;
    }
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as u32;
    let mantissa = (bits & ((1u64 << 52) - 1)) | (1u64 << 52);
    let s = 1075 - exp;
    // Branch-free: the comparison is true for about half the values, which a branch would mispredict.
    let below = (mantissa as u128 * base.period as u128) < ((numerator as u128) << s);
    f64::from_bits(bits + below as u64)
}

/// Radical inverse `Phi_b(i)` of `i` in the `dim`-th prime base, to `n_b` digits (see module docs),
/// rounded upward ([`to_unit`]).
#[inline]
pub fn radical_inverse(dim: usize, i: u64) -> f64 {
    let base = base(dim);
    to_unit(radical_inverse_numerator(base, i), base)
}

/// One uniformly random permutation of `{0..b-1}` per digit position, built lazily: full tables for
/// the digit groups an index below `covered` can touch, and just `sigma_j(0)` for the others.
///
/// `sigma_j` is the forward Fisher-Yates shuffle driven by the counter stream `derive(key, j)`:
/// `a = [0..b)`, for `t` in `0..b-1` swap `a[t]` with `a[t + r_t mod (b - t)]`; `sigma_j(d) = a[d]`.
/// Position 0 is final after the first swap, so `sigma_j(0) = r_0 mod b` costs O(1), which is what
/// the trailing zero digits need.
#[derive(Clone, Debug, Default)]
pub struct DigitPermutations {
    /// Group tables, concatenated; group `g` starts at `offsets[g]`.
    tables: Vec<u64>,
    offsets: Vec<usize>,
    /// `zero_tail[g]`: contribution of digit positions `gG..n_b` when all those digits are 0.
    zero_tail: Vec<u64>,
    /// Indices below this are served by the tables.
    covered: u64,
    /// Base 2 only: the XOR mask (bit flips) applied to the reversed bits.
    mask2: u64,
    /// Scratch for rebuilding without allocating once warm.
    perm: Vec<u32>,
    contrib: Vec<Vec<u64>>,
}

/// The `sigma_j` value of digit `d` in a full Fisher-Yates permutation (writes the permutation to `buf`).
fn fisher_yates(key: u64, b: u32, buf: &mut Vec<u32>) {
    buf.clear();
    buf.extend(0..b);
    for t in 0..b.saturating_sub(1) {
        let r = below(super::hash::bits(key, t as u64), (b - t) as u64) as u32;
        buf.swap(t as usize, (t + r) as usize);
    }
}

#[inline(always)]
fn sigma_of_zero(key: u64, b: u32) -> u64 {
    below(super::hash::bits(key, 0), b as u64)
}

impl DigitPermutations {
    /// Permutations for the base `base`, keyed by `key`, with tables covering indices `< covered`.
    pub fn new(base: &Base, key: u64, covered: u64) -> DigitPermutations {
        let mut p = DigitPermutations::default();
        p.rebuild(base, key, covered);
        p
    }

    /// Rebuild in place for a new key (reusing the buffers: no allocation once they are large enough).
    pub fn rebuild(&mut self, base: &Base, key: u64, covered: u64) {
        let digit_key = |j: u32| derive(key, j as u64);
        self.tables.clear();
        self.offsets.clear();
        self.zero_tail.clear();
        if base.b == 2 {
            let mut mask = 0u64;
            for j in 0..base.digits {
                mask |= sigma_of_zero(digit_key(j), 2) << (base.digits - 1 - j);
            }
            self.mask2 = mask;
            self.covered = u64::MAX;
            return;
        }
        let covered = covered.clamp(1, base.period);
        let ngroups_total = (base.digits / base.group) as usize;
        // Groups an index below `covered` can have non-zero digits in.
        let mut ngroups = 1usize;
        let mut span = base.group_size;
        while (span as u128) < covered as u128 && ngroups < ngroups_total {
            span = span.saturating_mul(base.group_size);
            ngroups += 1;
        }
        self.zero_tail.resize(ngroups_total + 1, 0);
        self.contrib.resize(base.group as usize, Vec::new());
        for g in 0..ngroups_total {
            let first_digit = g as u32 * base.group;
            if g < ngroups {
                // Entries needed: chunk values of indices below `covered`.
                let below_group = base.group_size.saturating_pow(g as u32);
                let entries = if g + 1 == ngroups {
                    ((covered - 1) / below_group + 1).min(base.group_size)
                } else {
                    base.group_size
                };
                for t in 0..base.group as usize {
                    let j = first_digit + t as u32;
                    fisher_yates(digit_key(j), base.b, &mut self.perm);
                    let c = &mut self.contrib[t];
                    c.clear();
                    c.extend(
                        self.perm
                            .iter()
                            .map(|&s| s as u64 * base.weight[j as usize]),
                    );
                }
                self.offsets.push(self.tables.len());
                for c in 0..entries {
                    let (mut c, mut v) = (c, 0u64);
                    for contrib_t in &self.contrib {
                        v += contrib_t[(c % base.b as u64) as usize];
                        c /= base.b as u64;
                    }
                    self.tables.push(v);
                }
                self.zero_tail[g] = self.contrib.iter().map(|c| c[0]).sum();
            } else {
                self.zero_tail[g] = (0..base.group)
                    .map(|t| {
                        let j = first_digit + t;
                        sigma_of_zero(digit_key(j), base.b) * base.weight[j as usize]
                    })
                    .sum();
            }
        }
        // Suffix sums: zero_tail[g] = all digit positions from group g on.
        for g in (0..ngroups_total).rev() {
            self.zero_tail[g] += self.zero_tail[g + 1];
        }
        self.covered = covered;
        self.mask2 = 0;
    }

    /// Contribution of the first digit group when its chunk value is `c` (bases >= 3; `c` must be
    /// below the table size, which holds for the chunks of covered indices).
    #[inline(always)]
    pub fn group0(&self, c: u64) -> u64 {
        self.tables[c as usize]
    }

    /// Whether index `i` (already reduced) is served by the tables.
    #[inline(always)]
    pub fn covers(&self, i: u64) -> bool {
        i < self.covered
    }

    /// The permuted numerator `N` of index `i < covered` (reduced modulo the period).
    #[inline(always)]
    pub fn numerator(&self, base: &Base, i: u64) -> u64 {
        if base.b == 2 {
            return (i.reverse_bits() >> (64 - base.digits)) ^ self.mask2;
        }
        let mut i = i;
        let mut acc = 0u64;
        let mut g = 0usize;
        while i != 0 {
            let (q, c) = base.div_group.div_rem(i);
            acc += self.tables[self.offsets[g] + c as usize];
            i = q;
            g += 1;
        }
        acc + self.zero_tail[g]
    }
}

/// Owen scrambling of a 32-bit base-2 fraction `x` (bit 31 = first digit) with a 32-bit seed.
///
/// In bit-reversed order (first digit in bit 0) every step flips bit `k` by a function of bits
/// `< k` only (multiplication by an even constant, addition, multiplication by an odd number), so
/// each digit is permuted depending only on the digits before it: a nested scramble. The step
/// sequence and constants are the hash of Burley, "Practical Hash-based Owen Scrambling", JCGT 9(4)
/// 2020, as improved by N. Vegdahl (2021); the construction follows Laine and Karras, "Stratified
/// sampling for stochastic transparency", EGSR 2011.
#[inline(always)]
pub fn owen_scramble_u32(x: u32, seed: u32) -> u32 {
    owen_hash_reversed(x.reverse_bits(), seed).reverse_bits()
}

/// The nested hash of [`owen_scramble_u32`] on a bit-reversed input, returning the scrambled value
/// still bit-reversed (first digit in bit 0).
#[inline(always)]
pub fn owen_hash_reversed(mut v: u32, seed: u32) -> u32 {
    v ^= v.wrapping_mul(0x3d20_adea);
    v = v.wrapping_add(seed);
    v = v.wrapping_mul((seed >> 16) | 1);
    v ^= v.wrapping_mul(0x0552_6c56);
    v ^= v.wrapping_mul(0x53a2_2864);
    v
}

/// Key constant of the base-2 digits below 2^-32 (the `C` of `hash::bits(key ^ C, i mod 2^32)`).
const LOW_KEY: u64 = 0x6f77_656e;

/// Key constant of the seed of the nested scramble of the base-2 digits below 2^-32.
const LOW_SEED_KEY: u64 = 0x6c6f_775f_7365_6564;

/// The `low_bits` base-2 digits below 2^-32 of an index whose bits above 32 are all zero (every
/// index below 2^32): random bits of the tree node, which the 32 leading digits `i mod 2^32`
/// identify.
#[inline(always)]
pub fn owen_low_below_2_32(key: u64, i: u32, low_bits: u32) -> u64 {
    super::hash::bits(key ^ LOW_KEY, i as u64) >> (64 - low_bits)
}

/// The `low_bits <= 32` Owen-scrambled base-2 digits below 2^-32 of index `i` (reduced, so
/// `i < 2^(32 + low_bits)`): digits `33..` of the radical inverse are the reversed bits
/// `32..32 + low_bits` of `i`, `v = reverse(i >> 32)`.
///
/// `low = c ^ S(v) ^ S(0)`, with `c` = [`owen_low_below_2_32`] of `i mod 2^32` (the node's random
/// bits on the all-zero path: the value for `v = 0`, so nothing below 2^32 moves) and `S` the
/// nested scramble [`owen_scramble_u32`] of the `low_bits`-digit `v`, seeded by a hash `s` of
/// `(key, i mod 2^32)`. Why this is a nested uniform scramble: `S` flips digit `k` of `v` by
/// `g_k(s; v_0..v_(k-1))`, so digit `k` of `low` is `v_k ^ c_k ^ g_k(s; v_<k) ^ g_k(s; 0)`: its flip
/// depends only on the digits above it (`i mod 2^32` through `c` and `s`, and `v_<k`). On the
/// all-zero prefix the flip is `c_k`; on any other prefix it is `c_k` xor `g_k` of that prefix xor
/// `g_k` of the zero prefix, which (with `s` hashed apart from `c`) is as uniform and as independent
/// across prefixes as the hash's own bits. Before, these digits were a hash of the whole `i`, so
/// indices past 2^32 sharing leading digits did not keep sharing them (not nested).
#[inline(always)]
pub fn owen_low(key: u64, i: u64, low_bits: u32) -> u64 {
    let lo = i as u32;
    let c = owen_low_below_2_32(key, lo, low_bits);
    // reverse(i >> 32) already in the leading `low_bits` bits of a 32-bit fraction.
    let v = ((i >> 32) as u32).reverse_bits() & !(u32::MAX >> low_bits);
    let seed = super::hash::bits(key ^ LOW_SEED_KEY, lo as u64) as u32;
    // The leading `low_bits` output bits of S depend only on the leading input bits (nested).
    c ^ ((owen_scramble_u32(v, seed) ^ owen_scramble_u32(0, seed)) >> (32 - low_bits)) as u64
}

/// Owen-scrambled radical-inverse numerator of `i` (reduced) in `base`, keyed by `key`.
///
/// Base 2: [`owen_scramble_u32`] on the 32 leading digits, then the digits below 2^-32 by
/// [`owen_low`] (random bits of the node `i mod 2^32` for indices below 2^32, nested-scrambled
/// reversed bits of `i >> 32` above). Other bases: for digit position `j` the node is identified by the
/// hash chain `h_(j+1) = mix64(h_j + (d_j + 1) gamma)` over the original digits above it, and the
/// digit is permuted by the keyed permutation [`super::permute`] of `{0..b-1}` with key `h_j` (as pbrt-v4's
/// `OwenScrambledRadicalInverse` does with `PermutationElement`). Affine permutations `h d + g`
/// would be cheaper but keep the first digit linear in `i` in every dimension, which leaves the
/// lattice artefact of high Halton pairs in place; a nonlinear permutation removes it.
#[inline]
pub fn owen_numerator(base: &Base, i: u64, key: u64) -> u64 {
    if base.b == 2 {
        let top = owen_scramble_u32((i as u32).reverse_bits(), mix64(key) as u32) as u64;
        let low_bits = base.digits - 32;
        let low = if i >> 32 == 0 {
            owen_low_below_2_32(key, i as u32, low_bits)
        } else {
            owen_low(key, i, low_bits)
        };
        return (top << low_bits) | low;
    }
    // Node hash of the root; each child is mix64(node + (d + 1) * gamma): two mixes per digit.
    // The digit permutation goes through `NodePerm` (a table lookup for b <= 7, the same values).
    let perm = super::owen_halton::NodePerm::new(base.b);
    let mut node = mix64(key ^ super::owen_halton::ROOT);
    let mut i = i;
    let mut acc = 0u64;
    for _ in 0..base.digits {
        let (q, d) = base.div_b.div_rem(i);
        // Horner: after all n_b digits, acc = sum_j sigma_j b^(n_b - 1 - j).
        acc = acc * base.b as u64 + perm.apply(d, node);
        node = super::owen_halton::child(node, d);
        i = q;
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primes_are_right() {
        assert_eq!(&PRIMES[..10], &[2, 3, 5, 7, 11, 13, 17, 19, 23, 29]);
        assert_eq!(PRIMES[63], 311); // the 64th prime
        assert_eq!(PRIMES[255], 1619); // the 256th prime
        assert_eq!(PRIMES[1023], 8161);
    }

    #[test]
    fn to_unit_rounds_upward_exactly() {
        for dim in [1usize, 2, 8, 100] {
            let base = base(dim);
            let mut x = 5u64;
            for _ in 0..20_000 {
                x = mix64(x);
                let n = x % base.period;
                let v = to_unit(n, base);
                // v >= n / B and v.next_down() < n / B, checked in exact rational arithmetic via u128
                // on the scaled values v * 2^1100 (as integers: mantissa << exponent).
                let ge = |y: f64| {
                    let b = y.to_bits();
                    let m = ((b & ((1 << 52) - 1)) | (1 << 52)) as u128;
                    let s = 1075 - ((b >> 52) & 0x7ff) as u32;
                    m * base.period as u128 >= (n as u128) << s
                };
                assert!(ge(v), "{n} / {}", base.period);
                assert!(
                    n == 0 || !ge(v.next_down()),
                    "{n} / {} not tight",
                    base.period
                );
            }
        }
    }

    #[test]
    fn fast_div_matches_division() {
        let mut x = 0x1234_5678_9abc_def0u64;
        for &d in &[
            1u64,
            2,
            3,
            5,
            7,
            243,
            256,
            1619,
            8161,
            3u64.pow(30),
            (1 << 40) + 1,
            u64::MAX,
        ] {
            let f = FastDiv::new(d);
            for n in [0u64, 1, d - 1, d, d.wrapping_add(1), u64::MAX, u64::MAX - 1] {
                assert_eq!(f.div(n), n / d, "{n} / {d}");
            }
            for _ in 0..2000 {
                x = mix64(x);
                assert_eq!(f.div_rem(x), (x / d, x % d), "{x} / {d}");
                let y = x >> (x % 64);
                assert_eq!(f.div(y), y / d);
            }
        }
    }

    #[test]
    fn bases_have_enough_digits() {
        for dim in 0..PRIME_COUNT {
            let b = base(dim);
            assert!(
                b.period <= 1 << 51 && b.period >= 1 << 38,
                "base {} period {}",
                b.b,
                b.period
            );
            assert_eq!(b.digits % b.group, 0);
        }
        assert_eq!(base(0).digits, 48);
    }

    #[test]
    fn radical_inverse_by_definition() {
        // Phi_b(i) = sum d_j b^(-j-1), computed digit by digit in exact rationals.
        for dim in [0usize, 1, 2, 4, 6, 20, 100, 1023] {
            let b = PRIMES[dim] as u64;
            for i in [0u64, 1, 2, 3, 4, 10, 100, 12345, 1 << 31, u32::MAX as u64] {
                let (mut k, mut num, mut den) = (i, 0u128, 1u128);
                while k > 0 {
                    num = num * b as u128 + (k % b) as u128;
                    den *= b as u128;
                    k /= b;
                }
                let expect = num as f64 / den as f64;
                let got = radical_inverse(dim, i);
                assert!(
                    (got - expect).abs() <= 1e-15,
                    "dim {dim} i {i}: {got} vs {expect}"
                );
            }
        }
    }

    #[test]
    fn digit_permutations_tables_match_digit_loop() {
        for dim in [1usize, 2, 3, 5, 6, 30, 500] {
            let base = base(dim);
            let key = 77 + dim as u64;
            for covered in [1u64, 16, 1000, 1 << 20] {
                let p = DigitPermutations::new(base, key, covered);
                let mut perms = Vec::new();
                let mut buf = Vec::new();
                for j in 0..base.digits {
                    fisher_yates(derive(key, j as u64), base.b, &mut buf);
                    assert_eq!(buf[0] as u64, sigma_of_zero(derive(key, j as u64), base.b));
                    perms.push(buf.clone());
                }
                for i in (0..covered.min(3000)).chain([covered - 1]) {
                    assert!(p.covers(i));
                    let (mut k, mut expect) = (i, 0u64);
                    for (perm, w) in perms.iter().zip(&base.weight) {
                        expect += perm[(k % base.b as u64) as usize] as u64 * w;
                        k /= base.b as u64;
                    }
                    assert_eq!(
                        p.numerator(base, i),
                        expect,
                        "dim {dim} covered {covered} i {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn base2_owen_is_nested_past_2_32() {
        // A nested scramble keeps the number of leading digits two points share: pairs of indices
        // whose radical inverses share exactly `len` leading digits (the reversed index bits:
        // index bits 0..len equal, bit len different) share exactly `len` after scrambling too.
        // Lengths 30..n_2 - 1, indices at or past 2^32 (or one of them below it: across 2^32),
        // up to the Halton index limit 2^38 and up to the period 2^48.
        let base = base(0);
        let n = base.digits;
        let shared = |x: u64, y: u64| ((x ^ y) << (64 - n)).leading_zeros().min(n);
        let mut x = 11u64;
        for len in 30..n {
            for t in 0..400 {
                x = mix64(x.wrapping_add(len as u64));
                let key = mix64(x ^ 0x55);
                let limit = if t % 2 == 0 { 38 } else { n };
                // Random index with its bits past `len` random, at least 2^32 unless `len < 32`
                // lets it stay below; `j` flips bit `len` and re-randomises the bits above it.
                let mut i = mix64(x ^ 1) & ((1u64 << limit) - 1);
                if t % 3 != 0 {
                    i |= 1 << 32;
                }
                let above = !((2u64 << len) - 1) & ((1u64 << limit) - 1);
                let j = ((i & ((2u64 << len) - 1)) ^ (1 << len)) | (mix64(x ^ 2) & above);
                let j = base.reduce(j);
                let (ri, rj) = (
                    radical_inverse_numerator(base, i),
                    radical_inverse_numerator(base, j),
                );
                assert_eq!(shared(ri, rj), len, "plain {i} {j}");
                let (si, sj) = (owen_numerator(base, i, key), owen_numerator(base, j, key));
                assert_eq!(shared(si, sj), len, "len {len}: indices {i:#x} {j:#x}");
            }
        }
        // Below 2^32 the digits past 2^-32 are the node's random bits, as before.
        for i in [0u64, 1, 12345, u32::MAX as u64] {
            let key = mix64(i ^ 9);
            assert_eq!(
                owen_numerator(base, i, key) & ((1 << (n - 32)) - 1),
                super::super::hash::bits(key ^ LOW_KEY, i) >> (64 - (n - 32))
            );
        }
    }

    #[test]
    fn owen_scramble_is_nested() {
        // Points sharing their first k digits still share them after scrambling.
        for seed in [1u32, 0xdead_beef] {
            for k in 1..16 {
                let a = 0xabcd_1234u32;
                let b = a ^ (1 << (31 - k)); // differs in digit k (0-based from the top)
                let (sa, sb) = (owen_scramble_u32(a, seed), owen_scramble_u32(b, seed));
                assert_eq!(sa >> (32 - k), sb >> (32 - k), "prefix of {k} digits");
                assert_ne!(
                    (sa >> (31 - k)) & 1,
                    (sb >> (31 - k)) & 1,
                    "digit {k} still differs"
                );
            }
        }
    }
}
