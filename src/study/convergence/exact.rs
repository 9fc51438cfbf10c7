//! The exact check of the harness: the independent sampler on an indicator of area p, where the
//! MSE must be p (1 - p) / N, tested with the exact variance of a binomial's squared error.

use super::measure::Errors;
use super::result::ExactCheck;
use crate::estimate::integrand::Integrand;
use crate::estimate::integrands::Square;

/// The area of the indicators the check knows (`None` for every other integrand).
fn indicator_area(f: &Integrand) -> Option<f64> {
    match f {
        Integrand::Square {
            f: Square::QuarterDisk,
        }
        | Integrand::Square {
            f: Square::Triangle,
        } => Some(0.5),
        Integrand::Square { f: Square::Step } => Some(crate::math::FRAC_1_PI),
        _ => None,
    }
}

/// One check per indicator integrand of the independent sampler `ii`, and the failed ones'
/// messages.
pub fn exact_checks(
    errors: &Errors,
    integrands: &[Integrand],
    ii: usize,
    m: f64,
) -> (Vec<ExactCheck>, Vec<String>) {
    let ladder = &errors.ladder;
    let mut checks = Vec::new();
    let mut failures = Vec::new();
    for (k, f) in integrands.iter().enumerate() {
        let Some(p) = indicator_area(f) else {
            continue;
        };
        let q = 1.0 - p;
        let mut z_sum = 0.0;
        let mut measured = Vec::new();
        for (i, &n) in ladder.iter().enumerate() {
            let e = errors.at(ii, k, i);
            let mse = e.iter().map(|x| x * x).sum::<f64>() / m;
            let nf = n as f64;
            let var_e2 = p * q * (1.0 + 2.0 * nf * p * q - 6.0 * p * q) / (nf * nf * nf);
            z_sum += (mse - p * q / nf) / (var_e2 / m).sqrt();
            measured.push((n, mse.sqrt() * nf.sqrt()));
        }
        let z = z_sum / (ladder.len() as f64).sqrt();
        let ok = z.abs() < 3.29;
        if !ok {
            failures.push(format!("exact check on {}: z = {z:.2}", f.id()));
        }
        checks.push(ExactCheck {
            integrand: f.id(),
            p,
            expected: (p * q).sqrt(),
            measured,
            z,
            ok,
        });
    }
    (checks, failures)
}
