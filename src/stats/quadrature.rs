//! Adaptive tensor Gauss-Legendre cubature on rectangles, the workhorse of the cell integrals.
//!
//! On each rectangle the 4 x 4 and 8 x 8 Gauss-Legendre rules are compared; if they agree to the
//! tolerance the 8 x 8 value (exact for polynomials of degree 15 in each variable) is kept, else the
//! rectangle is split: in two across the axis along which the integrand varies, when it varies
//! along one only, else in four. For the smooth integrands `stats::domain` produces (it cuts cells
//! at every support boundary and kink first) one level almost always suffices.
//!
//! Which axis: the 8 x 8 values give, along each row and each column, the integrand's Legendre
//! coefficients of degrees 6 and 7 (exact by the 8-point rule up to the integrand's own degree
//! 8); their weighted sizes measure how far each axis is from being resolved (Berntsen, Espelid
//! and Genz 1991 choose the split axis from such per-axis differences). A lobe in (phi, z) whose
//! density depends on z alone has zero coefficients along phi, so its cells are halved in z only,
//! not quartered: at ten levels, 2^10 rectangles instead of 4^10.

use glam::DVec2;

/// Gauss-Legendre nodes on [0, 1] (lower half; the rule is symmetric about 1/2) and weights
/// summing to 1 over the full rule.
const GL4_X: [f64; 2] = [0.069_431_844_202_973_71, 0.330_009_478_207_571_87];
const GL4_W: [f64; 2] = [0.173_927_422_568_726_79, 0.326_072_577_431_273_2];
const GL8_X: [f64; 4] = [
    0.019_855_071_751_231_912,
    0.101_666_761_293_186_64,
    0.237_233_795_041_835_5,
    0.408_282_678_752_175_1,
];
const GL8_W: [f64; 4] = [
    0.050_614_268_145_188_53,
    0.111_190_517_226_687_21,
    0.156_853_322_938_943_44,
    0.181_341_891_689_180_83,
];

fn nodes<const H: usize>(x: &[f64; H], w: &[f64; H]) -> ([f64; 8], [f64; 8], usize) {
    let mut nx = [0.0; 8];
    let mut nw = [0.0; 8];
    for i in 0..H {
        nx[i] = x[i];
        nw[i] = w[i];
        nx[2 * H - 1 - i] = 1.0 - x[i];
        nw[2 * H - 1 - i] = w[i];
    }
    (nx, nw, 2 * H)
}

/// The 4 x 4 tensor Gauss-Legendre rule on [a.x, b.x] x [a.y, b.y] (the 8 x 8 one, which also
/// measures the variation, is [`tensor8_with_variation`]).
fn tensor4(f: &mut impl FnMut(DVec2) -> f64, a: DVec2, b: DVec2) -> f64 {
    let (x, w, n) = nodes(&GL4_X, &GL4_W);
    let d = b - a;
    let mut sum = 0.0;
    for j in 0..n {
        let y = a.y + d.y * x[j];
        let mut row = 0.0;
        for i in 0..n {
            row += w[i] * f(DVec2::new(a.x + d.x * x[i], y));
        }
        sum += w[j] * row;
    }
    sum * d.x * d.y
}

/// `P6` and `P7` (Legendre polynomials on [-1, 1]) at `s`, by Bonnet's recurrence
/// `(n + 1) P_{n+1} = (2n + 1) s P_n - n P_{n-1}`.
const fn legendre_6_7(s: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, s);
    let mut n = 1;
    while n < 7 {
        let k = n as f64;
        let p2 = ((2.0 * k + 1.0) * s * p1 - k * p0) / (k + 1.0);
        p0 = p1;
        p1 = p2;
        n += 1;
    }
    (p0, p1)
}

/// `(13 w_i P6(t_i), 15 w_i P7(t_i))` at the 8-point nodes `t_i` on [0, 1] (in the order
/// [`nodes`] gives them, with `s = 2t - 1`): the weights of the Legendre coefficients
/// `c_k = (2k + 1) int_0^1 f(t) P_k(2t - 1) dt` of degrees 6 and 7.
const GL8_LEGENDRE: [(f64, f64); 8] = {
    let mut out = [(0.0, 0.0); 8];
    let mut i = 0;
    while i < 4 {
        let (p6, p7) = legendre_6_7(2.0 * GL8_X[i] - 1.0);
        let w = GL8_W[i];
        out[i] = (13.0 * w * p6, 15.0 * w * p7);
        // P6 is even and P7 odd about t = 1/2.
        out[7 - i] = (13.0 * w * p6, -15.0 * w * p7);
        i += 1;
    }
    out
};

/// The 8 x 8 tensor rule's value on [a.x, b.x] x [a.y, b.y] (rows summed first), and how much
/// the integrand varies along x and along y beyond what 8 points resolve: the weighted mean over
/// rows (columns) of `|c_6| + |c_7|` along x (y); only their ratio is read.
fn tensor8_with_variation(f: &mut impl FnMut(DVec2) -> f64, a: DVec2, b: DVec2) -> (f64, f64, f64) {
    let (x, w, _) = nodes(&GL8_X, &GL8_W);
    let d = b - a;
    let mut v = [[0.0; 8]; 8];
    let mut sum = 0.0;
    for j in 0..8 {
        let y = a.y + d.y * x[j];
        let mut row = 0.0;
        for i in 0..8 {
            v[j][i] = f(DVec2::new(a.x + d.x * x[i], y));
            row += w[i] * v[j][i];
        }
        sum += w[j] * row;
    }
    let (mut vx, mut vy) = (0.0, 0.0);
    for k in 0..8 {
        let (mut c6x, mut c7x, mut c6y, mut c7y) = (0.0, 0.0, 0.0, 0.0);
        for (i, &(l6, l7)) in GL8_LEGENDRE.iter().enumerate() {
            c6x += l6 * v[k][i];
            c7x += l7 * v[k][i];
            c6y += l6 * v[i][k];
            c7y += l7 * v[i][k];
        }
        vx += w[k] * (c6x.abs() + c7x.abs());
        vy += w[k] * (c6y.abs() + c7y.abs());
    }
    (sum * d.x * d.y, vx, vy)
}

/// Gauss-Legendre rule with `n` = 4 or 8 points on [a, b].
fn line(f: &mut impl FnMut(f64) -> f64, a: f64, b: f64, eight: bool) -> f64 {
    let (x, w, n) = if eight {
        nodes(&GL8_X, &GL8_W)
    } else {
        nodes(&GL4_X, &GL4_W)
    };
    let mut sum = 0.0;
    for i in 0..n {
        sum += w[i] * f(a + (b - a) * x[i]);
    }
    sum * (b - a)
}

thread_local! {
    static UNCONVERGED: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    static ERROR: std::cell::Cell<f64> = const { std::cell::Cell::new(0.0) };
}

fn note_unconverged() {
    UNCONVERGED.with(|c| c.set(c.get() + 1));
}

/// Add a kept leaf's error estimate `|fine - coarse|` (infinite when it is not a number).
fn note_error(err: f64) {
    let e = if err.is_nan() { f64::INFINITY } else { err };
    ERROR.with(|c| c.set(c.get() + e));
}

/// Sum over the rectangles (or intervals) whose values were kept on this thread since the last
/// call, which resets it, of their error estimates `|G8 - G4|`: the difference of the two rules,
/// which bounds the 4-point rule's error and, for integrands smooth enough that the 8-point rule
/// is the more accurate, the kept 8-point value's. Callers read it per result, as with
/// [`take_unconverged`], to bound a sum of integrals by the sum of these estimates.
pub fn take_error() -> f64 {
    ERROR.with(|c| c.replace(0.0))
}

/// Number of sub-rectangles (or sub-intervals) on this thread that hit the depth limit without
/// meeting the tolerance since the last call, which resets it. Callers that integrate on one
/// thread (as `stats::domain` does, per row of cells) read it to know whether a result is as exact
/// as claimed.
pub fn take_unconverged() -> u64 {
    UNCONVERGED.with(|c| c.replace(0))
}

/// Tolerances of the adaptive rules.
#[derive(Debug, Clone, Copy)]
pub struct Tolerance {
    /// Relative tolerance on a rectangle's value.
    pub rel: f64,
    /// Absolute tolerance on a rectangle's value (quartered on each split of a rectangle, halved
    /// on each split of an interval).
    pub abs: f64,
    /// Maximum subdivision depth.
    pub max_depth: u32,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            rel: 1e-10,
            abs: 1e-15,
            max_depth: 10,
        }
    }
}

/// Adaptive integral of `f` over the rectangle [a, b].
pub fn integrate_rect(f: &mut impl FnMut(DVec2) -> f64, a: DVec2, b: DVec2, tol: Tolerance) -> f64 {
    if !(b.x > a.x && b.y > a.y) {
        return 0.0;
    }
    rect_rec(f, a, b, tol.abs, tol, 0)
}

fn rect_rec(
    f: &mut impl FnMut(DVec2) -> f64,
    a: DVec2,
    b: DVec2,
    abs: f64,
    tol: Tolerance,
    depth: u32,
) -> f64 {
    let coarse = tensor4(f, a, b);
    let (fine, vx, vy) = tensor8_with_variation(f, a, b);
    let err = (fine - coarse).abs();
    if err <= abs.max(tol.rel * fine.abs()) || !err.is_finite() {
        note_error(err);
        return fine;
    }
    if depth >= tol.max_depth {
        note_unconverged();
        note_error(err);
        return fine;
    }
    let m = 0.5 * (a + b);
    // Halve across one axis when the other is resolved by a wide margin.
    if vy <= SPLIT_ONE_AXIS * vx || vx <= SPLIT_ONE_AXIS * vy {
        let (lo_hi, hi_lo) = if vy <= SPLIT_ONE_AXIS * vx {
            (DVec2::new(m.x, b.y), DVec2::new(m.x, a.y))
        } else {
            (DVec2::new(b.x, m.y), DVec2::new(a.x, m.y))
        };
        let h = abs * 0.5;
        return rect_rec(f, a, lo_hi, h, tol, depth + 1) + rect_rec(f, hi_lo, b, h, tol, depth + 1);
    }
    let q = abs * 0.25;
    rect_rec(f, a, m, q, tol, depth + 1)
        + rect_rec(
            f,
            DVec2::new(m.x, a.y),
            DVec2::new(b.x, m.y),
            q,
            tol,
            depth + 1,
        )
        + rect_rec(
            f,
            DVec2::new(a.x, m.y),
            DVec2::new(m.x, b.y),
            q,
            tol,
            depth + 1,
        )
        + rect_rec(f, m, b, q, tol, depth + 1)
}

/// A rectangle is halved across one axis only when the other axis's variation is at most this
/// share of it (else quartered): a margin wide enough that an axis the integrand barely varies
/// along is not left unresolved by a split that never comes.
const SPLIT_ONE_AXIS: f64 = 1.0 / 16.0;

/// Adaptive integral of `f` over [a, b].
pub fn integrate_line(f: &mut impl FnMut(f64) -> f64, a: f64, b: f64, tol: Tolerance) -> f64 {
    if b <= a {
        return 0.0;
    }
    line_rec(f, a, b, tol.abs, tol, 0)
}

fn line_rec(
    f: &mut impl FnMut(f64) -> f64,
    a: f64,
    b: f64,
    abs: f64,
    tol: Tolerance,
    depth: u32,
) -> f64 {
    let coarse = line(f, a, b, false);
    let fine = line(f, a, b, true);
    let err = (fine - coarse).abs();
    if err <= abs.max(tol.rel * fine.abs()) || !err.is_finite() {
        note_error(err);
        return fine;
    }
    if depth >= tol.max_depth {
        note_unconverged();
        note_error(err);
        return fine;
    }
    let m = 0.5 * (a + b);
    line_rec(f, a, m, abs * 0.5, tol, depth + 1) + line_rec(f, m, b, abs * 0.5, tol, depth + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_integrate_polynomials_exactly() {
        let tol = Tolerance::default();
        let mut f = |p: DVec2| p.x.powi(7) * p.y.powi(3) + 1.0;
        let v = integrate_rect(&mut f, DVec2::ZERO, DVec2::ONE, tol);
        assert!((v - (1.0 / 32.0 + 1.0)).abs() < 1e-15, "{v}");
        let mut g = |x: f64| x.powi(15);
        assert!((integrate_line(&mut g, 0.0, 2.0, tol) - 65536.0 / 16.0).abs() < 1e-11);
    }

    /// The weights give `c_6 = 1, c_7 = 0` for `P6` and the reverse for `P7` (the 8-point rule
    /// integrates their products, of degree at most 14, exactly).
    #[test]
    fn the_legendre_weights_recover_p6_and_p7() {
        let (x, _, _) = nodes(&GL8_X, &GL8_W);
        for (k, want) in [(6, (1.0, 0.0)), (7, (0.0, 1.0))] {
            let (mut c6, mut c7) = (0.0, 0.0);
            for (&t, (l6, l7)) in x.iter().zip(GL8_LEGENDRE) {
                let (p6, p7) = legendre_6_7(2.0 * t - 1.0);
                let v = if k == 6 { p6 } else { p7 };
                c6 += l6 * v;
                c7 += l7 * v;
            }
            assert!((c6 - want.0).abs() < 1e-12, "P{k}: c6 = {c6}");
            assert!((c7 - want.1).abs() < 1e-12, "P{k}: c7 = {c7}");
        }
    }

    /// An integrand varying along y alone (a lobe in (phi, z) whose density depends on z only)
    /// has no degree-6/7 coefficients along x, so its rectangles are halved across y, not
    /// quartered: the same accuracy from far fewer evaluations. A bump varying along both axes
    /// is still quartered and still accurate.
    #[test]
    fn a_lobe_along_one_axis_is_halved_not_quartered() {
        let tol = Tolerance::default();
        let k = 400.0;
        let mut calls = 0u64;
        let mut f = |p: DVec2| {
            calls += 1;
            (-k * p.y).exp()
        };
        let v = integrate_rect(&mut f, DVec2::ZERO, DVec2::ONE, tol);
        let exact = (1.0 - (-k).exp()) / k;
        assert!(((v - exact) / exact).abs() < 1e-12, "{v} vs {exact}");
        // Halving takes 5,200 evaluations (65 rectangles); quartering every split took
        // 1,336,080 (measured with the one-axis split turned off).
        assert!(calls <= 10_000, "{calls} evaluations");
        let bump = |p: DVec2| (-((p - DVec2::new(0.3, 0.6)).length_squared()) / 2e-3).exp();
        let v = integrate_rect(&mut |p| bump(p), DVec2::ZERO, DVec2::ONE, tol);
        let exact = std::f64::consts::PI * 2e-3;
        assert!(((v - exact) / exact).abs() < 1e-9, "{v} vs {exact}");
    }

    #[test]
    fn adaptivity_handles_a_peak() {
        // A narrow Lorentzian: integral of 1 / (1 + ((x - 0.3)/e)^2) over [0, 1].
        let e: f64 = 1e-3;
        let exact = e * (((1.0 - 0.3) / e).atan() - ((0.0 - 0.3) / e).atan());
        let mut f = |x: f64| 1.0 / (1.0 + ((x - 0.3) / e).powi(2));
        let v = integrate_line(
            &mut f,
            0.0,
            1.0,
            Tolerance {
                max_depth: 30,
                ..Default::default()
            },
        );
        assert!(((v - exact) / exact).abs() < 1e-9, "{v} vs {exact}");
    }
}
