//! The pixel loop: each pixel value is the box-filtered integral of radiance over the pixel
//! (lecture slides 61-63), estimated with `spp` camera samples; sample `i` of pixel `(x, y)` reads
//! its sampler positioned by `start((x, y), i)`, takes the position inside the pixel from
//! `next_pixel_2d` (jittered box filter) and then the integrator's dimensions.
//!
//! Per-pixel decorrelation is the sampler's contract: `start` keys every value by the pixel, so no
//! two pixels share samples (for [`crate::sampler::Independent`], each `(pixel, index)` has its own
//! PCG stream). Rendering is split into 16 x 16 tiles run with rayon; a pixel's value depends only
//! on its own samples, summed in one fixed order ([`blocks`]: blocks of 16 sample indices summed
//! in index order, blocks combined in a fixed binary tree), so the image is bit-identical for any
//! thread count, and a render split by sample index ([`render_blocks`]) merges to the same bits.

pub mod ao;
pub mod blocks;
pub mod direct;

use super::film::Image;
use super::world::World;
use crate::sampler::Sampler;
pub use blocks::RenderBlocks;
use blocks::{BlockTree, Node, Sums};
use glam::{DVec2, DVec3, UVec2};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// Direction sampling for ambient occlusion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AoStrategy {
    /// Uniform on the hemisphere.
    Uniform,
    /// Cosine-weighted.
    Cosine,
}

/// MIS weighting heuristic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Heuristic {
    /// `p_a / (p_a + p_b)`.
    Balance,
    /// `p_a^2 / (p_a^2 + p_b^2)`.
    Power,
}

/// Sampling strategy for direct lighting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DirectStrategy {
    /// Uniform hemisphere.
    Uniform,
    /// Cosine hemisphere.
    Cosine,
    /// Light-source sampling.
    Light,
    /// One light and one BSDF sample combined by MIS.
    Mis(Heuristic),
}

/// What to estimate per camera sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Ambient occlusion within distance `alpha` (may be infinite).
    Ao {
        /// Direction sampling.
        strategy: AoStrategy,
        /// Occlusion distance.
        alpha: f64,
    },
    /// Emitted plus one-bounce direct light.
    Direct {
        /// Sampling strategy.
        strategy: DirectStrategy,
    },
}

/// An integrator name as specs and the command line spell it (`ao`, `direct`), parsed once.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum IntegratorName {
    /// Ambient occlusion.
    Ao,
    /// Direct lighting.
    Direct,
}

impl IntegratorName {
    /// The name as written.
    pub fn as_str(self) -> &'static str {
        match self {
            IntegratorName::Ao => "ao",
            IntegratorName::Direct => "direct",
        }
    }
}

impl std::str::FromStr for IntegratorName {
    type Err = String;
    fn from_str(s: &str) -> Result<IntegratorName, String> {
        match s {
            "ao" => Ok(IntegratorName::Ao),
            "direct" => Ok(IntegratorName::Direct),
            s => Err(format!("unknown integrator '{s}' (known: ao, direct)")),
        }
    }
}

impl TryFrom<String> for IntegratorName {
    type Error = String;
    fn try_from(s: String) -> Result<IntegratorName, String> {
        s.parse()
    }
}

impl From<IntegratorName> for String {
    fn from(n: IntegratorName) -> String {
        n.as_str().into()
    }
}

/// The strategy spellings and what they mean; `uniform` and `cosine` also name the AO strategies.
const STRATEGIES: &[(&str, DirectStrategy)] = &[
    ("uniform", DirectStrategy::Uniform),
    ("cosine", DirectStrategy::Cosine),
    ("light", DirectStrategy::Light),
    ("mis", DirectStrategy::Mis(Heuristic::Power)),
    ("mis-power", DirectStrategy::Mis(Heuristic::Power)),
    ("mis_power", DirectStrategy::Mis(Heuristic::Power)),
    ("mis-balance", DirectStrategy::Mis(Heuristic::Balance)),
    ("mis_balance", DirectStrategy::Mis(Heuristic::Balance)),
];

/// A strategy name, parsed once; it keeps its spelling (`mis`, `mis-power`, ...) so that a spec
/// serialises back as it was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StrategyName {
    spelling: &'static str,
    strategy: DirectStrategy,
}

impl StrategyName {
    /// The name as written.
    pub fn as_str(&self) -> &'static str {
        self.spelling
    }
}

impl std::str::FromStr for StrategyName {
    type Err = String;
    fn from_str(s: &str) -> Result<StrategyName, String> {
        STRATEGIES
            .iter()
            .find(|(n, _)| *n == s)
            .map(|&(spelling, strategy)| StrategyName { spelling, strategy })
            .ok_or_else(|| {
                format!(
                    "unknown strategy '{s}' (known: ao: uniform, cosine; direct: uniform, cosine, light, mis, mis-power, mis-balance)"
                )
            })
    }
}

// By hand rather than derived: a derive would make the `&'static str` borrow from the input.
impl serde::Serialize for StrategyName {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.spelling)
    }
}

impl<'de> serde::Deserialize<'de> for StrategyName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<StrategyName, D::Error> {
        <String as serde::Deserialize>::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

impl From<StrategyName> for String {
    fn from(n: StrategyName) -> String {
        n.spelling.into()
    }
}

impl Integrator {
    /// Parse `integrator` and `strategy` names as the command line and specs spell them:
    /// `ao` with `uniform|cosine` (default cosine); `direct` with `uniform|cosine|light|mis|mis-power|
    /// mis-balance` (default `mis` = power heuristic).
    pub fn from_names(
        integrator: &str,
        strategy: Option<&str>,
        alpha: f64,
    ) -> Result<Integrator, String> {
        let integrator: IntegratorName = integrator.parse()?;
        let known = match integrator {
            IntegratorName::Ao => "uniform, cosine",
            IntegratorName::Direct => "uniform, cosine, light, mis, mis-power, mis-balance",
        };
        let strategy = strategy
            .map(|s| {
                s.parse::<StrategyName>().map_err(|_| {
                    format!(
                        "unknown {} strategy '{s}' (known: {known})",
                        integrator.as_str()
                    )
                })
            })
            .transpose()?;
        Integrator::new(integrator, strategy, alpha)
    }

    /// The estimator `integrator` with `strategy` (default: `cosine` for ao, `mis` for direct);
    /// `Err` for a strategy the integrator does not have or a non-positive ao distance `alpha`.
    pub fn new(
        integrator: IntegratorName,
        strategy: Option<StrategyName>,
        alpha: f64,
    ) -> Result<Integrator, String> {
        match integrator {
            IntegratorName::Ao => {
                let strategy = match strategy.map(|s| (s.spelling, s.strategy)) {
                    None | Some((_, DirectStrategy::Cosine)) => AoStrategy::Cosine,
                    Some((_, DirectStrategy::Uniform)) => AoStrategy::Uniform,
                    Some((s, _)) => {
                        return Err(format!(
                            "unknown ao strategy '{s}' (known: uniform, cosine)"
                        ));
                    }
                };
                if alpha.is_nan() || alpha <= 0.0 {
                    return Err(format!(
                        "ao distance alpha must be positive (or inf), got {alpha}"
                    ));
                }
                Ok(Integrator::Ao { strategy, alpha })
            }
            IntegratorName::Direct => Ok(Integrator::Direct {
                strategy: strategy.map_or(DirectStrategy::Mis(Heuristic::Power), |s| s.strategy),
            }),
        }
    }

    /// Short label, e.g. `direct-mis-power`, `ao-cosine`.
    pub fn label(&self) -> String {
        match self {
            Integrator::Ao {
                strategy: AoStrategy::Uniform,
                ..
            } => "ao-uniform".into(),
            Integrator::Ao {
                strategy: AoStrategy::Cosine,
                ..
            } => "ao-cosine".into(),
            Integrator::Direct { strategy } => match strategy {
                DirectStrategy::Uniform => "direct-uniform".into(),
                DirectStrategy::Cosine => "direct-cosine".into(),
                DirectStrategy::Light => "direct-light".into(),
                DirectStrategy::Mis(Heuristic::Power) => "direct-mis-power".into(),
                DirectStrategy::Mis(Heuristic::Balance) => "direct-mis-balance".into(),
            },
        }
    }
}

/// Options of one render.
#[derive(Debug, Clone, Copy, Default)]
pub struct RenderOptions {
    /// Show a progress bar on stderr once the render has taken more than a second (hidden when
    /// stderr is not a terminal).
    pub progress: bool,
}

/// Counts and time of one render.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RenderStats {
    /// Camera samples (pixels x spp).
    pub camera_samples: u64,
    /// Rays traced (camera, shadow and bounce rays).
    pub rays: u64,
    /// Samples whose value was not finite (a bug if ever non-zero; they are counted, not added).
    pub nonfinite_samples: u64,
    /// Wall time in seconds (volatile).
    pub seconds: f64,
}

/// A rendered image with its per-pixel noise estimate.
#[derive(Debug, Clone)]
pub struct RenderOutput {
    /// Mean of the samples in each pixel.
    pub image: Image,
    /// Estimated variance of each pixel's mean (sample variance / spp; zero when spp = 1).
    pub variance: Image,
    /// Estimated variance of each pixel's mean luminance ([`blocks::luminance`]), from the
    /// samples' own luminances (so the channels' covariance is in it), row-major.
    pub luminance_variance: Vec<f64>,
    /// Degrees of freedom of those variance estimates: `spp - 1` (a sample variance of `spp`
    /// independent samples; right for the independent sampler only, since stratified and
    /// quasi-Monte Carlo samples are not independent).
    pub variance_dof: f64,
    /// Counts.
    pub stats: RenderStats,
}

impl RenderOutput {
    /// The image with its variances, as [`crate::render::agreement`] takes it.
    pub fn estimate(&self) -> crate::render::agreement::Estimate<'_> {
        crate::render::agreement::Estimate {
            image: &self.image,
            variance: &self.variance,
            luminance_variance: &self.luminance_variance,
            dof: self.variance_dof,
        }
    }
}

const TILE: u32 = 16;

/// Render `world` with `integrator`, drawing samples from `sampler` (its `samples_per_pixel` is the
/// number of camera samples per pixel).
pub fn render<S: Sampler>(
    world: &World,
    integrator: &Integrator,
    sampler: &S,
    opts: &RenderOptions,
) -> RenderOutput {
    let start = Instant::now();
    let tree = BlockTree::new(sampler.samples_per_pixel());
    let part = render_blocks(world, integrator, sampler, 0..tree.blocks(), opts);
    let mut out = part
        .finish()
        .expect("the whole range of blocks is the tree's root");
    out.stats.seconds = start.elapsed().as_secs_f64();
    out
}

/// Render the blocks `blocks` (of [`blocks::SAMPLE_BLOCK`] sample indices each) of every pixel:
/// the sums of the tree nodes that cover them, which [`RenderBlocks::merge`] combines with the
/// other ranges' into exactly the image [`render`] makes.
pub fn render_blocks<S: Sampler>(
    world: &World,
    integrator: &Integrator,
    sampler: &S,
    blocks: std::ops::Range<u32>,
    opts: &RenderOptions,
) -> RenderBlocks {
    let start = Instant::now();
    let cam = &world.camera;
    let (w, h) = (cam.width, cam.height);
    let tree = BlockTree::new(sampler.samples_per_pixel());
    let cover = tree.cover(blocks);
    let (tx, ty) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let ntiles = (tx * ty) as u64;
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(ntiles),
        indicatif::ProgressDrawTarget::hidden(),
    );
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "rendering {bar:40} {pos}/{len} tiles, {elapsed} elapsed, eta {eta}",
    ) {
        bar.set_style(style);
    }
    let shown = AtomicBool::new(false);
    let done = AtomicU64::new(0);
    let tiles: Vec<Tile> = (0..tx * ty)
        .into_par_iter()
        .map(|ti| {
            let (x0, y0) = ((ti % tx) * TILE, (ti / tx) * TILE);
            let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
            let tile = render_tile(world, integrator, sampler, [x0, y0, x1, y1], &tree, &cover);
            if opts.progress {
                let k = done.fetch_add(1, Ordering::Relaxed) + 1;
                if !shown.load(Ordering::Relaxed)
                    && start.elapsed().as_secs_f64() > 1.0
                    && !shown.swap(true, Ordering::Relaxed)
                {
                    bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                }
                bar.set_position(k);
            }
            tile
        })
        .collect();
    bar.finish_and_clear();
    let npix = w as usize * h as usize;
    let mut nodes: Vec<(Node, Vec<Sums>)> = cover
        .iter()
        .map(|&n| (n, vec![Sums::default(); npix]))
        .collect();
    let (mut rays, mut bad) = (0, 0);
    let k = cover.len();
    for (ti, (sums, r, b)) in tiles.into_iter().enumerate() {
        let ti = ti as u32;
        let (x0, y0) = ((ti % tx) * TILE, (ti / tx) * TILE);
        let x1 = (x0 + TILE).min(w);
        let tw = x1 - x0;
        for (i, px) in sums.chunks_exact(k.max(1)).enumerate() {
            let (x, y) = (x0 + i as u32 % tw, y0 + i as u32 / tw);
            for (node, s) in nodes.iter_mut().zip(px) {
                node.1[(y * w + x) as usize] = *s;
            }
        }
        rays += r;
        bad += b;
    }
    RenderBlocks {
        width: w,
        height: h,
        spp: tree.spp(),
        nodes,
        rays,
        nonfinite_samples: bad,
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// A tile's per-pixel node sums (pixel-major: the cover's nodes of one pixel together), rays
/// traced and non-finite samples.
type Tile = (Vec<Sums>, u64, u64);

/// Render the pixels `[x0, x1) x [y0, y1)` for the nodes `cover` of `tree`. Compiled for the
/// baseline and, picked at run time, for AVX2 (popcnt and wider vectors speed up the BVH
/// traversal inlined here); Rust never contracts `a * b + c` into an FMA on its own, so every
/// version computes the same bits.
#[multiversion::multiversion(targets(
    "x86_64+avx2+fma+bmi1+bmi2+lzcnt+popcnt",
    "x86_64+sse4.2+popcnt"
))]
fn render_tile<S: Sampler>(
    world: &World,
    integrator: &Integrator,
    sampler: &S,
    rect: [u32; 4],
    tree: &BlockTree,
    cover: &[Node],
) -> Tile {
    let [x0, y0, x1, y1] = rect;
    let n = ((x1 - x0) * (y1 - y0)) as usize;
    let mut sums = Vec::with_capacity(n * cover.len());
    let mut rays = 0u64;
    let mut bad = 0u64;
    let mut smp = sampler.clone();
    for y in y0..y1 {
        for x in x0..x1 {
            for &node in cover {
                sums.push(tree.node_sums(node, |b| {
                    let mut s = Sums::default();
                    for i in tree.samples(b) {
                        smp.start(UVec2::new(x, y), i as u64);
                        let v = sample_pixel(world, integrator, &mut smp, x, y, &mut rays);
                        if v.is_finite() {
                            s.s1 += v;
                            s.s2 += v * v;
                            let y = blocks::luminance(v);
                            s.sy2 += y * y;
                        } else {
                            bad += 1;
                        }
                    }
                    s
                }));
            }
        }
    }
    (sums, rays, bad)
}

/// One camera sample of pixel `(x, y)`: jittered position, camera ray, integrator.
#[inline(always)]
fn sample_pixel<S: Sampler>(
    world: &World,
    integrator: &Integrator,
    smp: &mut S,
    x: u32,
    y: u32,
    rays: &mut u64,
) -> DVec3 {
    let p = DVec2::new(x as f64, y as f64) + smp.next_pixel_2d();
    let ray = world.camera.ray(p);
    match *integrator {
        Integrator::Ao { strategy, alpha } => ao::sample(world, strategy, alpha, &ray, smp, rays),
        Integrator::Direct { strategy } => direct::sample(world, strategy, &ray, smp, rays),
    }
}
