//! The chi-square parts: the whole test and sampling + binning of every selected correct case
//! (`chi2`), and one case's time against N and against the cell count (`chi2_scaling`). Every
//! test is the registered catalog case, run as `mcverify chi2` runs it.

use super::BenchError;
use super::harness::{Repeat, Timing};
use super::result::{Chi2Point, Chi2Scaling, Chi2Warp};
use super::spec::{Spec, scaling_case};
use crate::stats::chi2::{Config, Outcome};
use crate::stats::domain::Domain;
use crate::stats::fit::{PowerLaw, fit_power_law};
use crate::study::catalog;
use std::time::Instant;

pub(super) fn domain_name(d: &Domain) -> &'static str {
    match d {
        Domain::Line { .. } => "line",
        Domain::Plane { .. } => "plane",
        Domain::Sphere => "sphere",
    }
}

/// The grid nearest `cells` cells on `domain` with the default aspect (sphere: 2 phi cells per z
/// cell; plane: square; line: `cells` x 1).
pub fn resolution_for(domain: &Domain, cells: u64) -> [u32; 2] {
    let c = cells.max(1) as f64;
    let side = |v: f64| (v.round() as u32).clamp(1, 4096);
    match domain {
        Domain::Line { .. } => [side(c), 1],
        Domain::Plane { .. } => [side(c.sqrt()); 2],
        Domain::Sphere => {
            let ny = side((c / 2.0).sqrt());
            [side(c / ny as f64), ny]
        }
    }
}

/// Whole test (fresh integrals) and sampling + binning (cached integrals, no probes) of the
/// `index`-th correct case, in pairs as often as `rep` asks (of the faster of the two); a fresh
/// case per pair so every whole test integrates its cells.
pub(super) fn time_case(
    index: usize,
    cfg: &Config,
    rep: Repeat,
) -> Result<(Timing, Timing, Outcome), BenchError> {
    let warm_cfg = Config {
        pdf_checks: 0,
        inverse_checks: 0,
        keep_points: 0,
        ..cfg.clone()
    };
    let (mut cold, mut warm) = (Vec::new(), Vec::new());
    let mut last = None;
    let mut r = 0u32;
    while rep.more(r, cold.iter().sum::<f64>().min(warm.iter().sum())) {
        r += 1;
        let case = catalog::correct_cases().swap_remove(index);
        let err = |source| BenchError::Chi2 {
            case: case.name.clone(),
            source,
        };
        let c = Config {
            seed: r as u64,
            ..cfg.clone()
        };
        let t = Instant::now();
        let o = case.run(&c).map_err(err)?;
        cold.push(t.elapsed().as_secs_f64());
        let w = Config {
            seed: r as u64,
            ..warm_cfg.clone()
        };
        let t = Instant::now();
        let o2 = case.run(&w).map_err(err)?;
        warm.push(t.elapsed().as_secs_f64());
        std::hint::black_box(o2);
        last = Some(o);
    }
    Ok((
        Timing::from_runs(cold),
        Timing::from_runs(warm),
        last.expect("at least one run"),
    ))
}

pub(super) fn chi2_part(
    spec: &Spec,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<Chi2Warp>, BenchError> {
    let cfg = Config {
        samples: spec.chi2.samples,
        ..Config::default()
    };
    let cases = catalog::correct_cases();
    let mut out = Vec::new();
    for (i, case) in cases.iter().enumerate() {
        if !spec.chi2.warps.iter().any(|w| catalog::matches(w, case)) {
            continue;
        }
        let (whole, sb, o) = time_case(i, &cfg, spec.repeat())?;
        let n = cfg.samples as f64;
        let row = Chi2Warp {
            id: case.id.to_string(),
            name: case.name.clone(),
            domain: domain_name(&o.domain).into(),
            resolution: o.resolution,
            samples: cfg.samples,
            whole_test_samples_per_s: n / whole.best,
            sampling_binning_samples_per_s: n / sb.best,
            whole_test: whole,
            sampling_binning: sb,
            accepted: o.accepted,
        };
        progress(&format!(
            "chi2 {:<44} whole {:>8.2} ms  sampling+binning {:>8.2} ms  {:>7.1} M samples/s",
            row.name,
            row.whole_test.best * 1e3,
            row.sampling_binning.best * 1e3,
            row.sampling_binning_samples_per_s / 1e6
        ));
        out.push(row);
    }
    Ok(out)
}

fn fit(
    points: &[Chi2Point],
    x: impl Fn(&Chi2Point) -> f64,
    y: impl Fn(&Chi2Point) -> f64,
) -> Option<PowerLaw> {
    fit_power_law(&points.iter().map(|p| (x(p), y(p))).collect::<Vec<_>>())
}

pub(super) fn chi2_scaling_part(
    spec: &Spec,
    progress: &mut dyn FnMut(&str),
) -> Result<Chi2Scaling, BenchError> {
    let s = &spec.chi2_scaling;
    let index = scaling_case(&s.warp)?;
    let name = catalog::correct_cases().swap_remove(index).name;
    let point = |samples: u64, resolution: Option<[u32; 2]>, p: &mut dyn FnMut(&str)| {
        let cfg = Config {
            samples,
            resolution,
            ..Config::default()
        };
        let (whole, sb, o) = time_case(index, &cfg, spec.repeat())?;
        p(&format!(
            "chi2 scaling {name}: N = {samples:>10}, {:>4} x {:<4} cells: whole {:>9.2} ms  sampling+binning {:>9.2} ms",
            o.resolution[0],
            o.resolution[1],
            whole.best * 1e3,
            sb.best * 1e3
        ));
        Ok::<_, BenchError>(Chi2Point {
            samples,
            cells: o.resolution[0] as u64 * o.resolution[1] as u64,
            resolution: o.resolution,
            whole_test: whole,
            sampling_binning: sb,
        })
    };
    // The case's domain, for the cell ladder's grids.
    let domain = catalog::correct_cases()
        .swap_remove(index)
        .run(&Config {
            samples: 1000,
            ..Config::default()
        })
        .map_err(|source| BenchError::Chi2 {
            case: name.clone(),
            source,
        })?
        .domain;
    let mut ns = s.n.clone();
    ns.sort_unstable();
    ns.dedup();
    let mut vs_samples = Vec::new();
    for &n in &ns {
        vs_samples.push(point(n, None, progress)?);
    }
    let mut cells = s.cells.clone();
    cells.sort_unstable();
    cells.dedup();
    let mut vs_cells: Vec<Chi2Point> = Vec::new();
    for &c in &cells {
        let res = resolution_for(&domain, c);
        if vs_cells.iter().any(|p| p.resolution == res) {
            continue;
        }
        vs_cells.push(point(s.cells_samples, Some(res), progress)?);
    }
    let n = |p: &Chi2Point| p.samples as f64;
    let c = |p: &Chi2Point| p.cells as f64;
    let whole = |p: &Chi2Point| p.whole_test.best;
    let sb = |p: &Chi2Point| p.sampling_binning.best;
    Ok(Chi2Scaling {
        warp: name,
        whole_test_vs_samples: fit(&vs_samples, n, whole),
        sampling_binning_vs_samples: fit(&vs_samples, n, sb),
        whole_test_vs_cells: fit(&vs_cells, c, whole),
        sampling_binning_vs_cells: fit(&vs_cells, c, sb),
        vs_samples,
        vs_cells,
    })
}
