//! The benchmark's run: the machine facts, a warm-up, then every selected part in the order of
//! [`PARTS`], each with its wall and CPU time.

use super::machine::{Machine, cpu_model, load_average, process_cpu_seconds};
use super::result::{BenchResult, PartTime, RenderRate, SamplerRate};
use super::spec::Spec;
use super::{BenchError, PARTS, chi2, convergence, render, samplers};
use crate::render::world::World;
use crate::stats::chi2::Config;
use crate::study::catalog;
use std::time::Instant;

/// Run the benchmark without progress reports.
pub fn run(spec: &Spec) -> Result<BenchResult, BenchError> {
    run_with_progress(spec, &mut |_| {})
}

/// Run the benchmark; `progress` receives one line per finished measurement (the library never
/// prints).
pub fn run_with_progress(
    spec: &Spec,
    progress: &mut dyn FnMut(&str),
) -> Result<BenchResult, BenchError> {
    spec.validate()?;
    let started = std::time::SystemTime::now();
    let t0 = Instant::now();
    let mut res = empty_result(started);
    // Warm the thread pool and the caches once before anything is timed.
    if let Some(c) = catalog::correct_cases().first() {
        let _ = c.run(&Config {
            samples: 100_000,
            ..Config::default()
        });
    }
    for &part in PARTS {
        if !spec.runs(part) {
            continue;
        }
        let (w0, c0) = (Instant::now(), process_cpu_seconds());
        run_part(part, spec, &mut res, progress)?;
        res.parts.push(PartTime {
            part: part.into(),
            seconds: w0.elapsed().as_secs_f64(),
            cpu_seconds: process_cpu_seconds().zip(c0).map(|(a, b)| a - b),
        });
    }
    res.machine.load_average_end = load_average();
    res.total_seconds = t0.elapsed().as_secs_f64();
    Ok(res)
}

/// The result before any part ran: the machine and the start time.
fn empty_result(started: std::time::SystemTime) -> BenchResult {
    let load_average_start = load_average();
    BenchResult {
        machine: Machine {
            rayon_threads: rayon::current_num_threads(),
            available_parallelism: std::thread::available_parallelism().ok().map(|n| n.get()),
            cpu_model: cpu_model(),
            load_average_start,
            load_average_end: None,
        },
        started_unix_seconds: started
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs_f64())
            .unwrap_or(0.0),
        total_seconds: 0.0,
        parts: Vec::new(),
        chi2: None,
        chi2_scaling: None,
        samplers: None,
        convergence: None,
        render: None,
        render_scaling: None,
    }
}

/// Run part `part` into its field of `res`.
fn run_part(
    part: &str,
    spec: &Spec,
    res: &mut BenchResult,
    progress: &mut dyn FnMut(&str),
) -> Result<(), BenchError> {
    match part {
        "chi2" => res.chi2 = Some(chi2::chi2_part(spec, progress)?),
        "chi2_scaling" => res.chi2_scaling = Some(chi2::chi2_scaling_part(spec, progress)?),
        "samplers" => {
            let p = &spec.samplers;
            let rows = samplers::sampler_rates(
                p.values,
                &p.dims,
                spec.repeat(),
                p.materialised,
                &mut |r| progress(&sampler_line(r)),
            )?;
            res.samplers = Some(rows);
        }
        "convergence" => res.convergence = Some(convergence::convergence_part(spec, progress)?),
        "render" => {
            let r = &spec.render;
            let desc = render::load_scene(&r.scene, r.res, r.spp)?;
            let world = World::new(&desc);
            let rows =
                render::render_rates(&world, &r.scene.display().to_string(), r.spp, spec.repeat())?;
            for l in &rows {
                progress(&render_line(l));
            }
            res.render = Some(rows);
        }
        "render_scaling" => res.render_scaling = Some(render::render_scaling_part(spec, progress)?),
        _ => unreachable!("PARTS are matched above"),
    }
    Ok(())
}

fn sampler_line(r: &SamplerRate) -> String {
    format!(
        "sampler {:<16} {:>3}D: {:>9.3e} values/s{}",
        r.sampler,
        r.dims,
        r.values_per_second,
        r.materialised_values_per_second
            .map_or(String::new(), |m| format!(" ({m:.3e} into memory)"))
    )
}

fn render_line(l: &RenderRate) -> String {
    format!(
        "render {} {}x{} {} spp: {:.3} s = {:.2} M camera samples/s, {:.2} M rays/s",
        l.integrator,
        l.width,
        l.height,
        l.spp,
        l.time.best,
        l.camera_samples_per_s / 1e6,
        l.rays_per_s / 1e6
    )
}
