//! Adaptive tensor Gauss-Legendre cubature on rectangles, the workhorse of the cell integrals.
//!
//! On each rectangle the 4 x 4 and 8 x 8 Gauss-Legendre rules are compared; if they agree to the
//! tolerance the 8 x 8 value (exact for polynomials of degree 15 in each variable) is kept, else the
//! rectangle is split in four. For the smooth integrands `stats::domain` produces (it cuts cells at
//! every support boundary and kink first) one level almost always suffices.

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

/// Tensor Gauss-Legendre rule with `n` = 4 or 8 points per axis on [a.x, b.x] x [a.y, b.y].
fn tensor(f: &mut impl FnMut(DVec2) -> f64, a: DVec2, b: DVec2, eight: bool) -> f64 {
    let (x, w, n) = if eight {
        nodes(&GL8_X, &GL8_W)
    } else {
        nodes(&GL4_X, &GL4_W)
    };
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
    let coarse = tensor(f, a, b, false);
    let fine = tensor(f, a, b, true);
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
