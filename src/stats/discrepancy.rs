//! L2-type discrepancies of point sets in any dimension: L2-star (Warnock), centered, wrap-around and
//! mixture, with exactly the conventions of `scipy.stats.qmc.discrepancy`.
//!
//! For `n` points `x_i` in `[0, 1)^d`, each is a closed form `A - (c/n) sum_i prod_k f(x_ik)
//! + (1/n^2) sum_i sum_j prod_k g(x_ik, x_jk)`:
//!
//! | method | returned value | `A` | `f(x)`, `c` | `g(x, y)` |
//! |---|---|---|---|---|
//! | `L2Star` (Warnock 1972) | `sqrt(D)`: the L2-star discrepancy | `3^-d` | `(1 - x^2)/2`, 2 | `1 - max(x, y)` |
//! | `Centered` (Hickernell 1998) | `CD^2` | `(13/12)^d` | `1 + a/2 - a^2/2`, 2 | `1 + a/2 + b/2 - |x-y|/2` |
//! | `WrapAround` (Hickernell 1998) | `WD^2` | `-(4/3)^d` | -, 0 | `3/2 - |x-y| (1 - |x-y|)` |
//! | `Mixture` (Zhou, Fang, Ning 2013) | `MD^2` | `(19/12)^d` | `5/3 - a/4 - a^2/4`, 2 | `15/8 - a/4 - b/4 - 3|x-y|/4 + |x-y|^2/2` |
//!
//! with `a = |x - 1/2|`, `b = |y - 1/2|`. As in SciPy, the L2-star value is the square root and the
//! other three are the squared discrepancies (SciPy: "the square root is not taken"); the tests
//! check agreement with SciPy 1.17 to 1e-10 relative on committed fixtures.
//!
//! **Cost.** `O(n^2 d)` time, `O(n d)` memory: the double sum runs over the `n (n - 1) / 2` pairs
//! `i < j` (the kernel is symmetric). About 1.3 ns per pair in 2D on one core here; 4096 points in 2D
//! take a few milliseconds; the time grows 4x per doubling of `n`, so `n = 10^5` takes about a
//! second and `n = 10^6` minutes.
//!
//! **Accuracy.** `D` is a small difference of O(1) terms (catastrophic cancellation): for good point
//! sets the result is `10^-6 .. 10^-10` of the terms. Pair sums are accumulated in 8 lanes per tile of 256 points,
//! tiles add up per row, and rows are combined with Neumaier's compensated summation, so the rounding error is close to
//! that of the three terms themselves (a few ulps of O(1)).
//!
//! **Determinism.** Rows are processed in fixed blocks of [`ROW_BLOCK`] in parallel and the block
//! sums are combined in block order: the result is bit-identical for any thread count.

use crate::sampler::PointSet;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Rows per parallel task.
pub const ROW_BLOCK: usize = 32;

/// Which discrepancy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Method {
    /// L2-star (Warnock); returned as the discrepancy itself (square root taken), like SciPy.
    #[serde(rename = "l2-star")]
    L2Star,
    /// Centered L2 discrepancy, squared (SciPy `CD`).
    #[serde(rename = "cd")]
    Centered,
    /// Wrap-around L2 discrepancy, squared (SciPy `WD`).
    #[serde(rename = "wd")]
    WrapAround,
    /// Mixture discrepancy, squared (SciPy `MD`).
    #[serde(rename = "md")]
    Mixture,
}

impl Method {
    /// All methods in table order.
    pub const ALL: [Method; 4] = [
        Method::L2Star,
        Method::Centered,
        Method::WrapAround,
        Method::Mixture,
    ];

    /// Command-line / spec name.
    pub fn name(self) -> &'static str {
        match self {
            Method::L2Star => "l2-star",
            Method::Centered => "cd",
            Method::WrapAround => "wd",
            Method::Mixture => "md",
        }
    }

    /// What the returned number is, for table headers.
    pub fn label(self) -> &'static str {
        match self {
            Method::L2Star => "L2-star D",
            Method::Centered => "CD^2",
            Method::WrapAround => "WD^2",
            Method::Mixture => "MD^2",
        }
    }

    /// Parse `l2-star|cd|wd|md` (also SciPy's spellings, any case).
    pub fn parse(s: &str) -> Option<Method> {
        match s.trim().to_ascii_lowercase().as_str() {
            "l2-star" | "l2star" | "l2_star" | "star" => Some(Method::L2Star),
            "cd" | "centered" => Some(Method::Centered),
            "wd" | "wrap-around" | "wraparound" => Some(Method::WrapAround),
            "md" | "mixture" => Some(Method::Mixture),
            _ => None,
        }
    }
}

/// Neumaier (improved Kahan-Babuska) compensated sum.
#[derive(Clone, Copy, Debug, Default)]
pub struct Neumaier {
    sum: f64,
    comp: f64,
}

impl Neumaier {
    /// Add `x`.
    #[inline]
    pub fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.comp += (self.sum - t) + x;
        } else {
            self.comp += (x - t) + self.sum;
        }
        self.sum = t;
    }

    /// The compensated total.
    pub fn total(&self) -> f64 {
        self.sum + self.comp
    }
}

/// Column-major copy with the per-coordinate quantities the kernels need.
struct Columns {
    n: usize,
    d: usize,
    x: Vec<f64>,
    /// `|x - 1/2|`, column-major.
    a: Vec<f64>,
}

impl Columns {
    fn new(ps: &PointSet) -> Columns {
        let (n, d) = (ps.n, ps.dims);
        let mut x = vec![0.0; n * d];
        for (i, p) in ps.iter().enumerate() {
            for (k, &v) in p.iter().enumerate() {
                x[k * n + i] = v;
            }
        }
        let a = x.iter().map(|v| (v - 0.5).abs()).collect();
        Columns { n, d, x, a }
    }
}

#[inline(always)]
fn lane_sum(buf: &[f64]) -> f64 {
    let mut lanes = [0.0f64; 8];
    let chunks = buf.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..8 {
            lanes[l] += c[l];
        }
    }
    let mut s = ((lanes[0] + lanes[4]) + (lanes[1] + lanes[5]))
        + ((lanes[2] + lanes[6]) + (lanes[3] + lanes[7]));
    for &r in rest {
        s += r;
    }
    s
}

/// Columns are processed in tiles of this many points so the product buffer stays in L1.
const TILE: usize = 256;

/// `sum_(j > i) prod_k g(x_ik, x_jk)` for one row, tile by tile.
#[inline]
fn row_pairs(m: Method, c: &Columns, i: usize) -> f64 {
    let (n, d) = (c.n, c.d);
    let mut total = 0.0;
    let mut buf = [0.0f64; TILE];
    let mut j0 = i + 1;
    while j0 < n {
        let len = TILE.min(n - j0);
        let buf = &mut buf[..len];
        buf.fill(1.0);
        for k in 0..d {
            let col = &c.x[k * n + j0..k * n + j0 + len];
            let xi = c.x[k * n + i];
            match m {
                Method::L2Star => {
                    for (b, &xj) in buf.iter_mut().zip(col) {
                        *b *= 1.0 - xi.max(xj);
                    }
                }
                Method::Centered => {
                    let ai = c.a[k * n + i];
                    let acol = &c.a[k * n + j0..k * n + j0 + len];
                    for ((b, &xj), &aj) in buf.iter_mut().zip(col).zip(acol) {
                        *b *= 1.0 + 0.5 * ai + 0.5 * aj - 0.5 * (xi - xj).abs();
                    }
                }
                Method::WrapAround => {
                    for (b, &xj) in buf.iter_mut().zip(col) {
                        let t = (xi - xj).abs();
                        *b *= 1.5 - t * (1.0 - t);
                    }
                }
                Method::Mixture => {
                    let ai = c.a[k * n + i];
                    let acol = &c.a[k * n + j0..k * n + j0 + len];
                    for ((b, &xj), &aj) in buf.iter_mut().zip(col).zip(acol) {
                        let t = (xi - xj).abs();
                        *b *= 1.875 - 0.25 * ai - 0.25 * aj - 0.75 * t + 0.5 * t * t;
                    }
                }
            }
        }
        total += lane_sum(buf);
        j0 += len;
    }
    total
}

/// `g(x_i, x_i)` and `f(x_i)` products of one row.
#[inline]
fn row_diag_single(m: Method, c: &Columns, i: usize) -> (f64, f64) {
    let (n, d) = (c.n, c.d);
    let (mut diag, mut single) = (1.0, 1.0);
    for k in 0..d {
        let x = c.x[k * n + i];
        let a = c.a[k * n + i];
        match m {
            Method::L2Star => {
                diag *= 1.0 - x;
                single *= 1.0 - x * x;
            }
            Method::Centered => {
                diag *= 1.0 + a;
                single *= 1.0 + 0.5 * a - 0.5 * a * a;
            }
            Method::WrapAround => {
                diag *= 1.5;
            }
            Method::Mixture => {
                diag *= 1.875 - 0.5 * a;
                single *= 5.0 / 3.0 - 0.25 * a - 0.25 * a * a;
            }
        }
    }
    (diag, single)
}

/// Partial sums of one block of rows: (sum of g over pairs i<j, sum of diagonal g, sum of f).
fn block_sums(
    m: Method,
    c: &Columns,
    rows: std::ops::Range<usize>,
) -> (Neumaier, Neumaier, Neumaier) {
    let (mut pairs, mut diag, mut single) = (
        Neumaier::default(),
        Neumaier::default(),
        Neumaier::default(),
    );
    for i in rows {
        pairs.add(row_pairs(m, c, i));
        let (g, f) = row_diag_single(m, c, i);
        diag.add(g);
        single.add(f);
    }
    (pairs, diag, single)
}

fn combine(m: Method, n: usize, d: usize, pairs: f64, diag: f64, single: f64) -> f64 {
    let nf = n as f64;
    let df = d as i32;
    let double_sum = (diag + 2.0 * pairs) / (nf * nf);
    match m {
        Method::L2Star => {
            let v = 3f64.powi(-df) - 2f64.powi(1 - df) / nf * single + double_sum;
            v.max(0.0).sqrt()
        }
        Method::Centered => (13.0f64 / 12.0).powi(df) - 2.0 / nf * single + double_sum,
        Method::WrapAround => -(4.0f64 / 3.0).powi(df) + double_sum,
        Method::Mixture => (19.0f64 / 12.0).powi(df) - 2.0 / nf * single + double_sum,
    }
}

/// The discrepancy `m` of a point set (see the module docs for the formulas and conventions), in
/// parallel over fixed row blocks; bit-identical for any thread count.
pub fn discrepancy(ps: &PointSet, m: Method) -> f64 {
    if ps.n == 0 {
        return f64::NAN;
    }
    let c = Columns::new(ps);
    let blocks: Vec<_> = (0..ps.n.div_ceil(ROW_BLOCK))
        .into_par_iter()
        .map(|b| block_sums(m, &c, b * ROW_BLOCK..((b + 1) * ROW_BLOCK).min(ps.n)))
        .collect();
    finish(m, ps, &blocks)
}

/// [`discrepancy`] on the calling thread only (for callers that already run in parallel); gives the
/// same bits.
pub fn discrepancy_seq(ps: &PointSet, m: Method) -> f64 {
    if ps.n == 0 {
        return f64::NAN;
    }
    let c = Columns::new(ps);
    let blocks: Vec<_> = (0..ps.n.div_ceil(ROW_BLOCK))
        .map(|b| block_sums(m, &c, b * ROW_BLOCK..((b + 1) * ROW_BLOCK).min(ps.n)))
        .collect();
    finish(m, ps, &blocks)
}

fn finish(m: Method, ps: &PointSet, blocks: &[(Neumaier, Neumaier, Neumaier)]) -> f64 {
    let (mut pairs, mut diag, mut single) = (
        Neumaier::default(),
        Neumaier::default(),
        Neumaier::default(),
    );
    for (p, g, f) in blocks {
        pairs.add(p.sum);
        pairs.add(p.comp);
        diag.add(g.sum);
        diag.add(g.comp);
        single.add(f.sum);
        single.add(f.comp);
    }
    combine(
        m,
        ps.n,
        ps.dims,
        pairs.total(),
        diag.total(),
        single.total(),
    )
}

/// Default work bound of [`star_discrepancy`] in point visits (`(n + 1)^(s - 1) n`): about a
/// second on one core; 2D sets up to 2^15 points, 3D up to about 1000, 4D up to about 180.
pub const DEFAULT_STAR_WORK: u64 = 1 << 30;

/// The exact star discrepancy (L-infinity) of `ps` in `[0, 1]^s`:
/// `D*_n = sup_y max(V(y) - A([0, y))/n, A([0, y])/n - V(y))` over anchored boxes, open and closed,
/// with `V(y) = prod_j y_j` and `A` the number of points in the box; `None` when the work
/// `(n + 1)^(s - 1) n` exceeds `max_work` or the set is empty.
///
/// **Algorithm.** `A([0, y))` is constant while each `y_j` stays in a half-open gap `(g_k, g_(k+1)]`
/// between consecutive coordinates of dimension `j` (with `g = 1` appended) and `V` grows, so the
/// open-box supremum is attained on the grid of coordinates and 1; likewise the closed-box supremum
/// on the grid of coordinates (Niederreiter 1992, §2.1; in 2D this is the sweep of Bundschuh and
/// Zhu, "A method for exact calculation of the discrepancy of low-dimensional finite point sets I",
/// Abh. Math. Sem. Univ. Hamburg 63, 1993). For every grid value of dimensions `0..s-1`
/// (`(n + 1)^(s - 1)` of them) one merge of the points, sorted by their last coordinate, with the
/// last dimension's grid gives both counts at every last-dimension grid value: `O((n + 1)^(s - 1) n
/// s)` time, `O(n s)` memory; 2D is the `O(n^2)` sweep. Values are exact up to the rounding of the
/// products `V(y)` (a few ulps).
pub fn star_discrepancy(ps: &PointSet, max_work: u64) -> Option<f64> {
    let (n, s) = (ps.n, ps.dims);
    if n == 0 || s == 0 {
        return None;
    }
    let work = ((n + 1) as u128)
        .checked_pow(s as u32 - 1)?
        .saturating_mul(n as u128);
    if work > max_work as u128 {
        return None;
    }
    // Grid of each dimension: the sorted distinct coordinates, then 1.
    let grids: Vec<Vec<f64>> = (0..s)
        .map(|j| {
            let mut g: Vec<f64> = ps.iter().map(|p| p[j]).collect();
            g.sort_by(f64::total_cmp);
            g.dedup();
            if g.last().is_none_or(|&x| x < 1.0) {
                g.push(1.0);
            }
            g
        })
        .collect();
    let last = s - 1;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| ps.point(a)[last].total_cmp(&ps.point(b)[last]));
    let inv_n = 1.0 / n as f64;
    let mut idx = vec![0usize; last];
    let mut worst = 0.0f64;
    let mut open = vec![false; n];
    let mut closed = vec![false; n];
    loop {
        let y: Vec<f64> = idx.iter().zip(&grids).map(|(&k, g)| g[k]).collect();
        let vol: f64 = y.iter().product();
        for (r, &p) in order.iter().enumerate() {
            let x = ps.point(p);
            open[r] = (0..last).all(|j| x[j] < y[j]);
            closed[r] = (0..last).all(|j| x[j] <= y[j]);
        }
        // Merge the sorted last coordinates with the last grid.
        let (mut po, mut pc, mut co, mut cc) = (0usize, 0usize, 0usize, 0usize);
        for &g in &grids[last] {
            while po < n && ps.point(order[po])[last] < g {
                co += open[po] as usize;
                po += 1;
            }
            while pc < n && ps.point(order[pc])[last] <= g {
                cc += closed[pc] as usize;
                pc += 1;
            }
            let v = vol * g;
            worst = worst.max(v - co as f64 * inv_n).max(cc as f64 * inv_n - v);
        }
        // Next grid value of dimensions 0..s-1 (an odometer).
        let mut j = 0;
        loop {
            if j == last {
                return Some(worst);
            }
            idx[j] += 1;
            if idx[j] < grids[j].len() {
                break;
            }
            idx[j] = 0;
            j += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Direct O(n^2 d) evaluation of the double sum over all (i, j), for cross-checking.
    fn brute(ps: &PointSet, m: Method) -> f64 {
        let (n, d) = (ps.n, ps.dims);
        let mut single = 0.0;
        let mut double = 0.0;
        for i in 0..n {
            let p = ps.point(i);
            let mut f = 1.0;
            for &x in p {
                let a = (x - 0.5).abs();
                f *= match m {
                    Method::L2Star => 1.0 - x * x,
                    Method::Centered => 1.0 + 0.5 * a - 0.5 * a * a,
                    Method::WrapAround => 1.0,
                    Method::Mixture => 5.0 / 3.0 - 0.25 * a - 0.25 * a * a,
                };
            }
            single += f;
            for j in 0..n {
                let q = ps.point(j);
                let mut g = 1.0;
                for k in 0..d {
                    let (x, y) = (p[k], q[k]);
                    let (a, b, t) = ((x - 0.5).abs(), (y - 0.5).abs(), (x - y).abs());
                    g *= match m {
                        Method::L2Star => 1.0 - x.max(y),
                        Method::Centered => 1.0 + 0.5 * a + 0.5 * b - 0.5 * t,
                        Method::WrapAround => 1.5 - t * (1.0 - t),
                        Method::Mixture => 1.875 - 0.25 * a - 0.25 * b - 0.75 * t + 0.5 * t * t,
                    };
                }
                double += g;
            }
        }
        let (nf, di) = (n as f64, d as i32);
        let double = double / (nf * nf);
        match m {
            Method::L2Star => (3f64.powi(-di) - 2f64.powi(1 - di) / nf * single + double).sqrt(),
            Method::Centered => (13.0f64 / 12.0).powi(di) - 2.0 / nf * single + double,
            Method::WrapAround => -(4.0f64 / 3.0).powi(di) + double,
            Method::Mixture => (19.0f64 / 12.0).powi(di) - 2.0 / nf * single + double,
        }
    }

    #[test]
    fn matches_brute_force() {
        let c = crate::rng::Counter::new(1, "disc-test", 0);
        for (n, d) in [(1usize, 1usize), (7, 1), (33, 2), (70, 3), (40, 5)] {
            let ps = PointSet::new(d, (0..n * d).map(|i| c.f64_at(i as u64)).collect());
            for m in Method::ALL {
                let (a, b) = (discrepancy(&ps, m), brute(&ps, m));
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1e-3),
                    "{m:?} n={n} d={d}: {a} vs {b}"
                );
                assert_eq!(a.to_bits(), discrepancy_seq(&ps, m).to_bits());
            }
        }
    }

    #[test]
    fn scipy_docstring_example() {
        // scipy.stats.qmc.discrepancy docstring: CD of this 6-point design is 0.008142039609053464.
        let raw = [
            [1.0, 3.0],
            [2.0, 6.0],
            [3.0, 2.0],
            [4.0, 5.0],
            [5.0, 1.0],
            [6.0, 4.0],
        ];
        let data = raw
            .iter()
            .flat_map(|p| p.map(|v: f64| (v - 0.5) / 6.0))
            .collect();
        let cd = discrepancy(&PointSet::new(2, data), Method::Centered);
        assert!((cd - 0.008142039609053464).abs() < 1e-15, "{cd}");
    }

    /// The definition by brute force: every grid point of every dimension's coordinates and 1,
    /// both counts by a pass over the points.
    fn star_brute(ps: &PointSet) -> f64 {
        let grids: Vec<Vec<f64>> = (0..ps.dims)
            .map(|j| ps.iter().map(|p| p[j]).chain([1.0]).collect())
            .collect();
        let total: usize = grids.iter().map(|g| g.len()).product();
        let mut worst = 0.0f64;
        for mut id in 0..total {
            let y: Vec<f64> = grids
                .iter()
                .map(|g| {
                    let v = g[id % g.len()];
                    id /= g.len();
                    v
                })
                .collect();
            let v: f64 = y.iter().product();
            let open = ps
                .iter()
                .filter(|p| p.iter().zip(&y).all(|(a, b)| a < b))
                .count();
            let closed = ps
                .iter()
                .filter(|p| p.iter().zip(&y).all(|(a, b)| a <= b))
                .count();
            let n = ps.n as f64;
            worst = worst.max(v - open as f64 / n).max(closed as f64 / n - v);
        }
        worst
    }

    #[test]
    fn star_discrepancy_matches_brute_force_and_known_values() {
        let mut x = 11u64;
        for dims in 1..=3usize {
            for n in [1usize, 2, 3, 5, 8, 13] {
                for coarse in [false, true] {
                    let data: Vec<f64> = (0..n * dims)
                        .map(|_| {
                            x = crate::rng::mix64(x.wrapping_add(7));
                            let u = crate::rng::u64_to_unit(x);
                            // Coarse values repeat, which exercises ties and closed boxes.
                            if coarse { (u * 4.0).floor() / 4.0 } else { u }
                        })
                        .collect();
                    let ps = PointSet::new(dims, data);
                    let fast = star_discrepancy(&ps, DEFAULT_STAR_WORK).unwrap();
                    let brute = star_brute(&ps);
                    assert!(
                        (fast - brute).abs() < 1e-14,
                        "{dims}D n={n}: {fast} vs {brute}"
                    );
                }
            }
        }
        // One point (a, b): max(a, b, 1 - ab).
        let (a, b) = (0.3, 0.6);
        let one = star_discrepancy(&PointSet::new(2, vec![a, b]), 100).unwrap();
        assert!((one - (1.0f64 - a * b).max(a).max(b)).abs() < 1e-15);
        // 1D: (2i + 1)/(2n) has D* = 1/(2n); i/n has D* = 1/n.
        for n in [1usize, 4, 10] {
            let mid = PointSet::new(
                1,
                (0..n)
                    .map(|i| (2 * i + 1) as f64 / (2 * n) as f64)
                    .collect(),
            );
            let left = PointSet::new(1, (0..n).map(|i| i as f64 / n as f64).collect());
            assert!((star_discrepancy(&mid, 1000).unwrap() - 0.5 / n as f64).abs() < 1e-15);
            assert!((star_discrepancy(&left, 1000).unwrap() - 1.0 / n as f64).abs() < 1e-15);
        }
        // The work bound.
        let big = PointSet::new(3, vec![0.5; 300]);
        assert_eq!(star_discrepancy(&big, 1000), None);
    }
}
