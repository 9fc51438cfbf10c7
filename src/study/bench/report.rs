//! The benchmark's report: `bench.json` (every measurement, the machine, the run facts), log-log
//! plots of the scaling ladders with their fitted slopes, and `summary.md`.
//!
//! Timings are volatile by nature, so the benchmark writes `bench.json` and never `result.json`.

use super::{
    BenchResult, Chi2Scaling, Chi2Warp, RenderRate, RenderScaling, SamplerRate, Spec, StudyTime,
    Timing,
};
use crate::output::plot::{Legend, LinePlot, Series, SeriesStyle};
use crate::output::{OutputError, RunInfo, write_json, write_text};
use crate::stats::fit::PowerLaw;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The contents of `bench.json`.
#[derive(Debug, Clone, Serialize)]
pub struct BenchFile<'a> {
    /// Always `"mcverify"`.
    pub tool: &'static str,
    /// Crate version.
    pub version: &'static str,
    /// Always `"bench"`.
    pub kind: &'static str,
    /// Start time, host, git revision, command line, threads.
    pub run: RunInfo,
    /// The spec that was run, defaults filled in.
    pub spec: &'a Spec,
    /// Every measurement.
    pub result: &'a BenchResult,
}

/// The plot files (stems; each is written as `.png` and `.svg`).
pub const PLOTS: &[&str] = &[
    "chi2_time_vs_samples",
    "chi2_time_vs_cells",
    "render_time_vs_triangles",
];

/// Write `bench.json`, the plots and `summary.md` into `dir`.
pub fn write(dir: &Path, spec: &Spec, r: &BenchResult) -> Result<(), OutputError> {
    crate::output::ensure_dir(dir)?;
    let started =
        std::time::UNIX_EPOCH + std::time::Duration::from_secs_f64(r.started_unix_seconds.max(0.0));
    let file = BenchFile {
        tool: "mcverify",
        version: env!("CARGO_PKG_VERSION"),
        kind: "bench",
        run: RunInfo::collect(started, r.total_seconds),
        spec,
        result: r,
    };
    write_json(&dir.join("bench.json"), &file)?;
    for plot in plots(r) {
        let (stem, p) = plot;
        p.write_png(&dir.join(format!("{stem}.png")))?;
        p.write_svg(&dir.join(format!("{stem}.svg")))?;
    }
    write_text(&dir.join("summary.md"), &summary(&file))
}

fn slope_text(f: &Option<PowerLaw>) -> String {
    f.map_or("-".into(), |f| format!("{:.3}", f.slope))
}

/// A measured series and its fitted power law as a dashed guide; `y` in milliseconds.
fn with_fit(label: &str, pts: Vec<(f64, f64)>, fit: &Option<PowerLaw>) -> Vec<Series> {
    let mut v = vec![Series {
        label: match fit {
            Some(f) => format!("{label}: slope {:.2} (R² {:.3})", f.slope, f.r2),
            None => label.to_string(),
        },
        points: pts.clone(),
        y_err: None,
        style: SeriesStyle::Line,
    }];
    if let Some(f) = fit {
        v.push(Series {
            label: format!(
                "fit {label}: {:.2e} ms x^{:.2}",
                1e3 * f.intercept.exp(),
                f.slope
            ),
            points: pts
                .iter()
                .map(|&(x, _)| (x, 1e3 * (f.intercept + f.slope * x.ln()).exp()))
                .collect(),
            y_err: None,
            style: SeriesStyle::Guide,
        });
    }
    v
}

fn log_log(title: String, x: &str, series: Vec<Series>) -> LinePlot {
    let mut p = LinePlot::new(title, x, "time (ms), fastest run");
    p.log_x = true;
    p.log_y = true;
    p.series = series;
    p.legend = Legend::UpperLeft;
    p
}

/// The scaling plots present in `r`.
fn plots(r: &BenchResult) -> Vec<(&'static str, LinePlot)> {
    let mut out = Vec::new();
    if let Some(s) = &r.chi2_scaling {
        out.extend(chi2_plots(s));
    }
    if let Some(s) = &r.render_scaling {
        out.extend(render_plots(s));
    }
    out
}

/// The chi-square plots: time against N and against cells.
fn chi2_plots(s: &Chi2Scaling) -> Vec<(&'static str, LinePlot)> {
    let mut out = Vec::new();
    let ms = |t: &Timing| 1e3 * t.best;
    let res = s.vs_samples.first().map_or(String::new(), |p| {
        format!(", {} x {} cells", p.resolution[0], p.resolution[1])
    });
    let n = |f: fn(&super::Chi2Point) -> &Timing| {
        s.vs_samples
            .iter()
            .map(|p| (p.samples as f64, ms(f(p))))
            .collect::<Vec<_>>()
    };
    let mut series = with_fit("whole test", n(|p| &p.whole_test), &s.whole_test_vs_samples);
    series.extend(with_fit(
        "sampling + binning",
        n(|p| &p.sampling_binning),
        &s.sampling_binning_vs_samples,
    ));
    out.push((
        PLOTS[0],
        log_log(
            format!(
                "chi-square time vs N: {}{res}, slope {}",
                s.warp,
                slope_text(&s.whole_test_vs_samples)
            ),
            "samples N",
            series,
        ),
    ));
    let c = |f: fn(&super::Chi2Point) -> &Timing| {
        s.vs_cells
            .iter()
            .map(|p| (p.cells as f64, ms(f(p))))
            .collect::<Vec<_>>()
    };
    let mut series = with_fit("whole test", c(|p| &p.whole_test), &s.whole_test_vs_cells);
    series.extend(with_fit(
        "sampling + binning",
        c(|p| &p.sampling_binning),
        &s.sampling_binning_vs_cells,
    ));
    let n_cells = s.vs_cells.first().map_or(0, |p| p.samples);
    out.push((
        PLOTS[1],
        log_log(
            format!(
                "chi-square time vs cells: {}, N = {n_cells}, slope {}",
                s.warp,
                slope_text(&s.whole_test_vs_cells)
            ),
            "cells",
            series,
        ),
    ));
    out
}

/// The render plot: BVH build, world build and render time against triangles.
fn render_plots(s: &RenderScaling) -> Vec<(&'static str, LinePlot)> {
    let mut out = Vec::new();
    let ms = |t: &Timing| 1e3 * t.best;
    let t = |f: fn(&super::TrianglePoint) -> &Timing| {
        s.points
            .iter()
            .map(|p| (p.triangles as f64, ms(f(p))))
            .collect::<Vec<_>>()
    };
    let mut series = with_fit("BVH build", t(|p| &p.bvh_build), &s.bvh_build_vs_triangles);
    series.extend(with_fit(
        "world build (incl. BVH)",
        t(|p| &p.world_build),
        &s.world_build_vs_triangles,
    ));
    series.extend(with_fit(
        &format!("render ({}, {}^2 px, {} spp)", s.integrator, s.res, s.spp),
        t(|p| &p.render),
        &s.render_vs_triangles,
    ));
    out.push((
        PLOTS[2],
        log_log(
            format!(
                "height field: BVH build slope {}, render slope {}",
                slope_text(&s.bvh_build_vs_triangles),
                slope_text(&s.render_vs_triangles)
            ),
            "triangles",
            series,
        ),
    ));
    out
}

fn ms(t: &Timing) -> String {
    format!("{:.2} / {:.2}", 1e3 * t.best, 1e3 * t.median)
}

fn fit_row(s: &mut String, what: &str, f: &Option<PowerLaw>) {
    match f {
        Some(f) => {
            let _ = writeln!(s, "| {what} | {:.3} | {:.4} |", f.slope, f.r2);
        }
        None => {
            let _ = writeln!(s, "| {what} | - | - |");
        }
    }
}

/// The markdown summary of a benchmark run.
pub fn summary(f: &BenchFile) -> String {
    let r = f.result;
    let m = &r.machine;
    let mut s = String::new();
    let _ = writeln!(s, "# mcverify benchmark\n");
    let _ = writeln!(
        s,
        "mcverify {} on `{}` ({}), {} rayon threads, available parallelism {}, started {}, git {}; \
         load average {} at the start, {} at the end. Total {:.1} s.\n",
        f.version,
        f.run.host,
        m.cpu_model.as_deref().unwrap_or("unknown CPU"),
        m.rayon_threads,
        m.available_parallelism
            .map_or("unknown".into(), |n| n.to_string()),
        f.run.started_utc,
        &f.run.git_revision[..f.run.git_revision.len().min(12)],
        m.load_average_start
            .map_or("-".into(), |l| format!("{:.2}", l[0])),
        m.load_average_end
            .map_or("-".into(), |l| format!("{:.2}", l[0])),
        r.total_seconds
    );
    let _ = writeln!(
        s,
        "Every time is the fastest / the median of at least {} runs, repeated up to {} runs until they \
         add up to {} s (ms unless stated); rates use the fastest run. Slopes are least-squares fits \
         of ln(time) on ln(size) over the fastest runs. Measured, never asserted: expect a few per \
         cent of noise, more under other load (see the load average and CPU / wall).\n",
        f.spec.repeats,
        super::MAX_RUNS,
        f.spec.min_seconds
    );
    let _ = writeln!(
        s,
        "| part | wall s | CPU s | CPU / wall |\n|---|---:|---:|---:|"
    );
    for p in &r.parts {
        let _ = writeln!(
            s,
            "| {} | {:.2} | {} | {} |",
            p.part,
            p.seconds,
            p.cpu_seconds.map_or("-".into(), |c| format!("{c:.2}")),
            p.cpu_seconds
                .map_or("-".into(), |c| format!("{:.2}", c / p.seconds))
        );
    }
    if let Some(rows) = &r.chi2 {
        chi2_section(&mut s, rows);
    }
    if let Some(c) = &r.chi2_scaling {
        chi2_scaling_section(&mut s, c);
    }
    if let Some(rows) = &r.samplers {
        samplers_section(&mut s, rows);
    }
    if let Some(rows) = &r.convergence {
        convergence_section(&mut s, rows);
    }
    if let Some(rows) = &r.render {
        render_section(&mut s, rows);
    }
    if let Some(t) = &r.render_scaling {
        render_scaling_section(&mut s, t);
    }
    s
}

/// The per-warp chi-square throughput table.
fn chi2_section(s: &mut String, rows: &[Chi2Warp]) {
    let _ = writeln!(
        s,
        "\n## Chi-square throughput per warp\n\nWhole test: fresh cell integrals and every probe \
         (density, inverse round trip, kept points). Sampling + binning: the same test with its \
         integrals cached and no probes.\n"
    );
    let _ = writeln!(
        s,
        "| warp | cells | N | whole test | sampling + binning | M samples/s whole | M samples/s sampling + binning | accepted |\n|---|---:|---:|---:|---:|---:|---:|---|"
    );
    for w in rows {
        let _ = writeln!(
            s,
            "| `{}` | {} x {} | {} | {} | {} | {:.1} | {:.1} | {} |",
            w.name,
            w.resolution[0],
            w.resolution[1],
            w.samples,
            ms(&w.whole_test),
            ms(&w.sampling_binning),
            w.whole_test_samples_per_s / 1e6,
            w.sampling_binning_samples_per_s / 1e6,
            if w.accepted {
                "yes"
            } else {
                "no (1 % expected)"
            }
        );
    }
}

/// The chi-square scaling tables and fits.
fn chi2_scaling_section(s: &mut String, c: &Chi2Scaling) {
    let _ = writeln!(
        s,
        "\n## Chi-square scaling: `{}`\n\n![time vs N](chi2_time_vs_samples.png)\n![time vs cells](chi2_time_vs_cells.png)\n",
        c.warp
    );
    let _ = writeln!(
        s,
        "| N | cells | whole test | sampling + binning | ns per sample (sampling + binning) |\n|---:|---:|---:|---:|---:|"
    );
    for p in c.vs_samples.iter().chain(&c.vs_cells) {
        let _ = writeln!(
            s,
            "| {} | {} ({} x {}) | {} | {} | {:.2} |",
            p.samples,
            p.cells,
            p.resolution[0],
            p.resolution[1],
            ms(&p.whole_test),
            ms(&p.sampling_binning),
            1e9 * p.sampling_binning.best / p.samples as f64
        );
    }
    let _ = writeln!(s, "\n| fit | slope | R² |\n|---|---:|---:|");
    fit_row(s, "whole test vs N", &c.whole_test_vs_samples);
    fit_row(s, "sampling + binning vs N", &c.sampling_binning_vs_samples);
    fit_row(s, "whole test vs cells", &c.whole_test_vs_cells);
    fit_row(
        s,
        "sampling + binning vs cells",
        &c.sampling_binning_vs_cells,
    );
}

/// The sampler generation rates table.
fn samplers_section(s: &mut String, rows: &[SamplerRate]) {
    let _ = writeln!(
        s,
        "\n## Sampler generation rates\n\nStreaming: each task fills a reused chunk buffer and sums it. Into memory: the whole set written to one buffer.\n"
    );
    let _ = writeln!(
        s,
        "| sampler | dims | values | streaming | values/s | values/s into memory |\n|---|---:|---:|---:|---:|---:|"
    );
    for v in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.3e} | {} |",
            v.sampler,
            v.dims,
            v.values,
            ms(&v.streaming),
            v.values_per_second,
            v.materialised_values_per_second
                .map_or("-".into(), |m| format!("{m:.3e}"))
        );
    }
}

/// The convergence study times table.
fn convergence_section(s: &mut String, rows: &[StudyTime]) {
    let _ = writeln!(
        s,
        "\n## Convergence studies\n\n| study | replicates | series | records | s (fastest / median) | its checks |\n|---|---:|---:|---:|---:|---|"
    );
    for c in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.2} / {:.2} | {} |",
            c.study,
            c.replicates,
            c.series,
            c.records,
            c.time.best,
            c.time.median,
            match c.failures.as_slice() {
                [] => "pass".to_string(),
                [one] => format!("failed: {one}"),
                [first, rest @ ..] =>
                    format!("failed: {first}; and {} more (bench.json)", rest.len()),
            }
        );
    }
}

/// The render throughput table.
fn render_section(s: &mut String, rows: &[RenderRate]) {
    let _ = writeln!(
        s,
        "\n## Render throughput\n\n| scene | integrator | film | spp | s | M camera samples/s | M rays/s | M camera samples per CPU s |\n|---|---|---|---:|---:|---:|---:|---:|"
    );
    for l in rows {
        let _ = writeln!(
            s,
            "| `{}` | {} | {} x {} | {} | {:.3} / {:.3} | {:.2} | {:.2} | {} |",
            l.scene,
            l.integrator,
            l.width,
            l.height,
            l.spp,
            l.time.best,
            l.time.median,
            l.camera_samples_per_s / 1e6,
            l.rays_per_s / 1e6,
            l.camera_samples_per_cpu_s
                .map_or("-".into(), |c| format!("{:.2}", c / 1e6))
        );
    }
}

/// The render scaling table and fits.
fn render_scaling_section(s: &mut String, t: &RenderScaling) {
    let _ = writeln!(
        s,
        "\n## Render scaling: procedural height field\n\n{} at {} x {} pixels, {} spp, on a height field tessellated \
         ever finer (the same surface; only the triangle count changes).\n\n![time vs triangles](render_time_vs_triangles.png)\n",
        t.integrator, t.res, t.res, t.spp
    );
    let _ = writeln!(
        s,
        "| triangles | world build | BVH build | render | M rays/s |\n|---:|---:|---:|---:|---:|"
    );
    for p in &t.points {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.2} |",
            p.triangles,
            ms(&p.world_build),
            ms(&p.bvh_build),
            ms(&p.render),
            p.rays_per_s / 1e6
        );
    }
    let _ = writeln!(s, "\n| fit | slope | R² |\n|---|---:|---:|");
    fit_row(s, "BVH build vs triangles", &t.bvh_build_vs_triangles);
    fit_row(s, "world build vs triangles", &t.world_build_vs_triangles);
    fit_row(s, "render vs triangles", &t.render_vs_triangles);
}
