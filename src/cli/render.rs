//! `mcverify render` (`mcverify bench render` is in `cli/bench.rs`).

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
    /// Extra gate besides the statistical check: fail (exit 1) if a channel mean differs from the
    /// reference by more than this fraction (none by default).
    #[arg(long)]
    pub max_mean_rel_diff: Option<f64>,
    /// Render only shard m of n of every pixel's samples (`m/n`; `auto` from a Slurm job array,
    /// `auto/N` from a Kubernetes Indexed Job) into a partial file; `mcverify merge` then writes
    /// the image (named like `--output`) bit-identical to the unsharded render's.
    #[arg(long, value_name = "m/n|auto", conflicts_with_all = ["reference", "variance_out"])]
    pub shard: Option<mcverify::study::shard::ShardArg>,
    /// Render with a planted bug (light-pdf, light-cosine, mis-weights, bvh-drop), to see the
    /// `--reference` check reject it.
    #[arg(long, conflicts_with = "shard")]
    pub planted: Option<String>,
    /// Directory for the partial file of `--shard` (default: `<output>.parts`).
    #[arg(long, requires = "shard")]
    pub parts: Option<PathBuf>,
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
    let planted = a
        .planted
        .as_deref()
        .map(str::parse::<mcverify::render::planted::Planted>)
        .transpose()
        .map_err(|e| anyhow::anyhow!("--planted: {e}"))?;
    let world = World::with_planted(&desc, planted);
    if matches!(integ, Integrator::Direct { .. }) {
        world.require_emitter(&a.scene)?;
    }
    let seed = a.seed.or(desc.sampler.seed).unwrap_or(0);
    let name = a.sampler.clone().unwrap_or(desc.sampler.kind.clone());
    let sampler = samplers::build(&name, spp, seed).map_err(anyhow::Error::msg)?;
    if let Some(arg) = a.shard {
        return shard(&a, arg, defines, &name, spp, seed);
    }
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

/// `--shard`: this shard's samples of every pixel, as a partial of an `image` experiment (the
/// scene's defaults resolved here, so every shard and the merge see one explicit spec).
fn shard(
    a: &RenderArgs,
    arg: mcverify::study::shard::ShardArg,
    defines: Vec<(String, String)>,
    sampler: &str,
    spp: u32,
    seed: u64,
) -> Result<Status> {
    use mcverify::study::image::{Image, Spec};
    let file = a
        .output
        .file_name()
        .with_context(|| format!("{}: --output needs a file name", a.output.display()))?;
    let spec = Spec {
        scene: a.scene.clone(),
        defines: defines.into_iter().collect(),
        integrator: a.integrator.parse().map_err(anyhow::Error::msg)?,
        strategy: a
            .strategy
            .as_deref()
            .map(str::parse)
            .transpose()
            .map_err(anyhow::Error::msg)?,
        alpha: Some(a.alpha).filter(|x| x.is_finite()),
        sampler: sampler.parse().map_err(anyhow::Error::msg)?,
        spp,
        seed,
        output: file.to_string_lossy().into(),
    };
    let parts = a.parts.clone().unwrap_or_else(|| {
        let mut p = a.output.clone().into_os_string();
        p.push(".parts");
        PathBuf::from(p)
    });
    let shard = super::merge::resolve(arg)?;
    let path = mcverify::study::shard::run_shard::<Image>(&spec, shard, &parts, &mut |l| {
        eprintln!("{l}")
    })?;
    Ok(super::merge::report_partial(shard, &path))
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
    if a.sampler.as_deref().is_some_and(|s| s != "independent") {
        eprintln!(
            "note: the check takes the sample variance over spp as the variance of a pixel mean, which holds for the independent sampler only"
        );
    }
    // The reference has no variance file: its variance is ours scaled by the spp ratio.
    let ag = film::agreement(
        &out.estimate(),
        &film::Other::Scaled {
            image: &reference,
            factor: spp as f64 / ref_spp as f64,
        },
    );
    println!("{}", serde_json::to_string_pretty(&ag)?);
    let mut failures = ag.failures();
    let worst = ag.mean_rel_diff.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    if let Some(max) = a.max_mean_rel_diff
        && !(worst <= max)
    {
        failures.push(format!(
            "channel mean differs by {:.3} % > --max-mean-rel-diff {:.3} %",
            worst * 100.0,
            max * 100.0
        ));
    }
    eprintln!(
        "agreement over {} pixels ({}..{} dof; family false-alarm rate {:.0e}): mean z^2 {:.4} in [{:.4}, {:.4}], bias z {:+.2}, worst tile p {:.1e}, {} |z| > 4 ({:.2} expected)",
        ag.n,
        ag.dof[0],
        ag.dof[1],
        ag.alpha,
        ag.z2_mean,
        ag.z2_bounds[0],
        ag.z2_bounds[1],
        ag.bias_z,
        ag.worst_tile.as_ref().map_or(f64::NAN, |t| t.p()),
        ag.outliers,
        ag.outliers_expected
    );
    if !failures.is_empty() {
        for f in &failures {
            eprintln!("gate failed: {f}");
        }
        return Ok(Status::GateFailed);
    }
    Ok(Status::Pass)
}
