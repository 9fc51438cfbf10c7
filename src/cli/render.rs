//! `mcverify render` and `mcverify bench render`.

use super::Status;
use anyhow::{Context, Result, bail};
use clap::Args;
use mcverify::render::film::{self, Image};
use mcverify::render::integrator::{self, Integrator, RenderOptions};
use mcverify::render::samplers;
use mcverify::render::scene::SceneDesc;
use mcverify::render::world::World;
use std::path::PathBuf;

// Arguments of `mcverify render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Scene file (Mitsuba 3 XML subset).
    pub scene: PathBuf,
    /// Estimator: ao or direct.
    #[arg(long, default_value = "direct")]
    pub integrator: String,
    /// Strategy: ao: uniform|cosine (default cosine); direct: uniform|cosine|light|mis|mis-power|mis-balance (default mis = power heuristic).
    #[arg(long)]
    pub strategy: Option<String>,
    /// Sampler name (default: the scene's).
    #[arg(long)]
    pub sampler: Option<String>,
    /// Samples per pixel (default: the scene's sample_count).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Seed (default: the scene's sampler seed, else 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// AO occlusion distance (default unbounded).
    #[arg(long, default_value_t = f64::INFINITY)]
    pub alpha: f64,
    /// Override a scene <default>: -D name=value (repeatable).
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    pub define: Vec<String>,
    /// Output image (.exr linear float, .png sRGB).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Also write the per-pixel variance of the estimate (EXR).
    #[arg(long)]
    pub variance_out: Option<PathBuf>,
    /// Compare with a converged reference EXR rendered with the same estimator (e.g. by Mitsuba).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Samples per pixel of the reference: its per-pixel variance is taken as ours x spp / this.
    #[arg(long, requires = "reference")]
    pub reference_spp: Option<u64>,
    /// Gate: fail (exit 1) if a channel mean differs from the reference by more than this fraction.
    #[arg(long, default_value_t = 0.005)]
    pub max_mean_rel_diff: f64,
}

pub(crate) fn parse_defines(d: &[String]) -> Result<Vec<(String, String)>> {
    d.iter()
        .map(|s| match s.split_once('=') {
            Some((k, v)) if !k.is_empty() => Ok((k.to_string(), v.to_string())),
            _ => bail!("-D expects NAME=VALUE, got '{s}'"),
        })
        .collect()
}

/// `mcverify render`.
pub fn run(a: RenderArgs) -> Result<Status> {
    let defines = parse_defines(&a.define)?;
    let desc = SceneDesc::load(&a.scene, &defines)?;
    let integ = Integrator::from_names(&a.integrator, a.strategy.as_deref(), a.alpha)
        .map_err(anyhow::Error::msg)?;
    if !matches!(
        a.output.extension().and_then(|e| e.to_str()),
        Some("exr" | "png")
    ) {
        bail!("{}: output must end in .exr or .png", a.output.display());
    }
    let spp = a.spp.unwrap_or(desc.sampler.sample_count);
    mcverify::render::check_image_size(desc.film.width, desc.film.height, spp).map_err(|e| {
        anyhow::anyhow!(
            "{}: {e}",
            if a.spp.is_some() {
                "--spp"
            } else {
                "the scene's sample_count"
            }
        )
    })?;
    let world = World::new(&desc);
    if matches!(integ, Integrator::Direct { .. }) {
        world.require_emitter(&a.scene)?;
    }
    let seed = a.seed.or(desc.sampler.seed).unwrap_or(0);
    let name = a.sampler.clone().unwrap_or(desc.sampler.kind.clone());
    let sampler = samplers::build(&name, spp, seed).map_err(anyhow::Error::msg)?;
    let out = integrator::render(&world, &integ, &sampler, &RenderOptions { progress: true });
    out.image.write(&a.output)?;
    if let Some(v) = &a.variance_out {
        out.variance.write_exr(v)?;
    }
    let s = &out.stats;
    eprintln!(
        "{}: {}x{} {} {} spp seed {} in {:.3} s: {:.2} M camera samples/s, {:.2} M rays/s{}",
        a.output.display(),
        desc.film.width,
        desc.film.height,
        integ.label(),
        spp,
        seed,
        s.seconds,
        s.camera_samples as f64 / s.seconds / 1e6,
        s.rays as f64 / s.seconds / 1e6,
        if world.dropped_degenerate > 0 {
            format!(
                " ({} zero-area triangles dropped)",
                world.dropped_degenerate
            )
        } else {
            String::new()
        }
    );
    if s.nonfinite_samples > 0 {
        bail!(
            "{} samples were not finite (a bug): the image is not trustworthy",
            s.nonfinite_samples
        );
    }
    match &a.reference {
        Some(rp) => compare(&a, rp, &out, spp),
        None => Ok(Status::Pass),
    }
}

/// `--reference`: the agreement of our image `out` (at `spp`) with a converged reference EXR.
fn compare(
    a: &RenderArgs,
    rp: &std::path::Path,
    out: &integrator::RenderOutput,
    spp: u32,
) -> Result<Status> {
    let reference = Image::read_exr(rp)?;
    if (reference.width, reference.height) != (out.image.width, out.image.height) {
        bail!(
            "{}: reference is {}x{}, the render {}x{}",
            rp.display(),
            reference.width,
            reference.height,
            out.image.width,
            out.image.height
        );
    }
    let ref_spp = a
        .reference_spp
        .context("--reference needs --reference-spp")?;
    let scale = spp as f64 / ref_spp as f64;
    let ref_var = Image {
        width: reference.width,
        height: reference.height,
        data: out.variance.data.iter().map(|v| *v * scale).collect(),
    };
    let ag = film::agreement(&out.image, &out.variance, &reference, &ref_var);
    println!("{}", serde_json::to_string_pretty(&ag)?);
    let worst = ag.mean_rel_diff.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    if worst > a.max_mean_rel_diff {
        eprintln!(
            "gate failed: channel mean differs by {:.3} % > {:.3} %",
            worst * 100.0,
            a.max_mean_rel_diff * 100.0
        );
        return Ok(Status::GateFailed);
    }
    Ok(Status::Pass)
}

/// Largest procedural mesh `bench render --big-mesh` builds (72 bytes a triangle before the BVH).
const MAX_BIG_MESH: usize = 1 << 22;

// Arguments of `mcverify bench render`.
#[derive(Args, Debug)]
pub struct BenchRenderArgs {
    /// The scene to time (default: the shipped Cornell box).
    #[arg(long, default_value = "experiments/scenes/cornell-box/cornell_box.xml")]
    pub scene: PathBuf,
    /// A large mesh scene whose BVH build is timed too.
    #[arg(long, default_value = "experiments/scenes/ao-detail/ao_detail.xml")]
    pub mesh_scene: PathBuf,
    /// Film size (square).
    #[arg(long, default_value_t = 256)]
    pub res: u32,
    /// Samples per pixel per timed render.
    #[arg(long, default_value_t = 64)]
    pub spp: u32,
    /// Timed repetitions (the best is reported).
    #[arg(long, default_value_t = 3)]
    pub repeat: u32,
    /// Also time the BVH build of a procedural mesh of this many triangles (0: skip).
    #[arg(long, default_value_t = 1_000_000)]
    pub big_mesh: usize,
    /// Write the figures as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

#[derive(serde::Serialize)]
struct BenchReport {
    renders: Vec<mcverify::study::bench::RenderRate>,
    bvh: Vec<(String, usize, f64)>,
}

/// `mcverify bench render`: camera samples/s and rays/s for ao and direct, and BVH build times
/// (the measuring is [`mcverify::study::bench::render_rates`]).
pub fn bench(a: BenchRenderArgs) -> Result<Status> {
    use mcverify::study::bench as lib;
    mcverify::render::check_image_size(a.res, a.res, a.spp)
        .map_err(|e| anyhow::anyhow!("--res/--spp: {e}"))?;
    if a.big_mesh > MAX_BIG_MESH {
        bail!(
            "--big-mesh {}: above the limit of {MAX_BIG_MESH} triangles",
            a.big_mesh
        );
    }
    let world = World::new(&lib::load_scene(&a.scene, a.res, a.spp)?);
    let threads = rayon::current_num_threads();
    let renders = lib::render_rates(
        &world,
        &a.scene.display().to_string(),
        a.spp,
        lib::Repeat::times(a.repeat),
    )?;
    for line in &renders {
        println!(
            "{:<20} {}x{} {:>4} spp {} threads: {:>8.3} s  {:>7.2} M camera samples/s  {:>7.2} M rays/s  {:>7} M camera samples per CPU-second",
            line.integrator,
            line.width,
            line.height,
            line.spp,
            threads,
            line.time.best,
            line.camera_samples_per_s / 1e6,
            line.rays_per_s / 1e6,
            line.camera_samples_per_cpu_s
                .map_or("-".to_string(), |c| format!("{:.2}", c / 1e6))
        );
    }
    let mut rep = BenchReport {
        renders,
        bvh: vec![],
    };
    for p in [&a.scene, &a.mesh_scene] {
        if !p.is_file() {
            continue;
        }
        let w = World::new(&lib::load_scene(p, a.res, 1)?);
        println!(
            "BVH build {}: {} primitives in {:.2} ms",
            p.display(),
            w.primitive_count(),
            w.bvh_build_time.as_secs_f64() * 1e3
        );
        rep.bvh.push((
            p.display().to_string(),
            w.primitive_count(),
            w.bvh_build_time.as_secs_f64(),
        ));
    }
    // A procedural height field of `big_mesh` triangles: BVH build time at scale.
    if a.big_mesh > 0 {
        let mesh = lib::heightfield_mesh(a.big_mesh as u64);
        let n = mesh.triangles.len();
        let w = World::new(&lib::heightfield_scene(mesh, a.res, 1));
        let t = w.bvh_build_time.as_secs_f64();
        println!(
            "BVH build procedural height field: {n} triangles in {:.1} ms",
            t * 1e3
        );
        rep.bvh.push(("procedural height field".into(), n, t));
    }
    if let Some(j) = &a.json {
        mcverify::report::write_json(j, &rep)?;
    }
    Ok(Status::Pass)
}
