//! Per-pixel sums in a fixed tree over blocks of sample index, so that a render split by sample
//! index (shards of `mcverify render` and of the render study) adds up to exactly the bits of the
//! unsharded render.
//!
//! Floating-point addition is not associative, so a pixel's sum must be formed in one order
//! whatever the split. The samples `0..spp` of a pixel are cut into blocks of [`SAMPLE_BLOCK`]
//! consecutive indices; a block's sums are formed in index order from zero; blocks combine in the
//! aligned binary tree over block indices: node `(l, j)` covers blocks `[j 2^l, (j + 1) 2^l)`
//! clipped to the `nb` blocks, and is `left + right` of its children `(l - 1, 2j)` and
//! `(l - 1, 2j + 1)`, or just `left` when the right child covers no block. Any range of blocks is
//! a short list of whole nodes ([`BlockTree::cover`]: at most two per level), so a shard keeps
//! O(log nb) sums per pixel, and the merge ([`TreeFold`], [`Merger`]) rebuilds the root from them
//! with the same additions as the parts arrive, holding at most one node per level.
//!
//! Why a tree rather than an exact accumulator: the unsharded render forms the same sums with no
//! extra cost (a block tree is pairwise summation, slightly more accurate than a running sum),
//! and a render of at most [`SAMPLE_BLOCK`] spp is one block, bit-identical to a running sum.

use super::{RenderOutput, RenderStats};
use crate::render::film::Image;
use glam::DVec3;
use std::ops::Range;

/// Camera samples per pixel in one block: small enough that the blocks of every image of a render
/// study have roughly equal cost (so shards balance), large enough that the tree's bookkeeping
/// vanishes next to the samples.
pub const SAMPLE_BLOCK: u32 = 16;

/// One node of the block tree: level `level` (0 = one block), index `index` at that level.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub struct Node {
    /// Height above the blocks.
    pub level: u32,
    /// Position among the nodes of that level.
    pub index: u32,
}

/// The sums of one pixel over some samples: `s1 = sum v`, `s2 = sum v^2` (component-wise) and
/// `sy2 = sum Y(v)^2` with the luminance `Y` of [`luminance`]: the channels of one sample are
/// correlated, so `Var(Y)` needs the channels' covariance, which `s1` and `s2` alone do not give;
/// `sum Y^2` is the one extra number per pixel that does (`sum Y` is `Y(s1)`, `Y` being linear).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sums {
    /// Sum of the sample values.
    pub s1: DVec3,
    /// Sum of their squares.
    pub s2: DVec3,
    /// Sum of the squares of their luminances.
    pub sy2: f64,
}

/// Luminance of linear Rec. 709 RGB (the environment map's weight, one definition for both).
pub use crate::warp::luminance;

impl Sums {
    /// `self + right`: the one way two nodes' sums combine.
    #[inline(always)]
    pub fn then(self, right: Sums) -> Sums {
        Sums {
            s1: self.s1 + right.s1,
            s2: self.s2 + right.s2,
            sy2: self.sy2 + right.sy2,
        }
    }
}

impl Sums {
    /// The pixel's mean of `spp` samples and the variance of that mean (the unbiased sample
    /// variance over `spp`; zero for one sample).
    pub fn mean_variance(&self, spp: u32) -> (DVec3, DVec3) {
        let nf = spp as f64;
        let m = self.s1 / nf;
        let v = if spp > 1 {
            ((self.s2 / nf - m * m) * (nf / (nf - 1.0))).max(DVec3::ZERO) / nf
        } else {
            DVec3::ZERO
        };
        (m, v)
    }

    /// The variance of the pixel's mean luminance over `spp` samples (unbiased sample variance
    /// of `Y` over `spp`; zero for one sample): `(sum Y^2 - (sum Y)^2 / n) / (n (n - 1))`.
    pub fn luminance_variance(&self, spp: u32) -> f64 {
        let nf = spp as f64;
        if spp < 2 {
            return 0.0;
        }
        let my = luminance(self.s1) / nf;
        ((self.sy2 / nf - my * my) * (nf / (nf - 1.0))).max(0.0) / nf
    }
}

/// A render of some blocks of every pixel: the sums of the tree nodes covering them, per pixel
/// (node-major), and the counts, which add exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderBlocks {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// Samples per pixel of the whole render.
    pub spp: u32,
    /// Each node and its sums for every pixel (row-major from the top-left).
    pub nodes: Vec<(Node, Vec<Sums>)>,
    /// Rays traced.
    pub rays: u64,
    /// Samples whose value was not finite (counted, not added).
    pub nonfinite_samples: u64,
    /// Wall time in seconds (volatile; not serialised).
    pub seconds: f64,
}

impl RenderBlocks {
    /// Combine the renders of consecutive block ranges of one image, in range order, into its
    /// image ([`Merger`]).
    pub fn merge(parts: impl IntoIterator<Item = RenderBlocks>) -> Result<RenderOutput, String> {
        let mut m: Option<Merger> = None;
        for p in parts {
            m.get_or_insert_with(|| Merger::new(&p)).add(p)?;
        }
        m.ok_or("no block ranges to merge")?.finish()
    }

    /// The image, when the nodes held cover every block once.
    pub fn finish(self) -> Result<RenderOutput, String> {
        RenderBlocks::merge([self])
    }
}

/// The merge of one image's block ranges as they arrive in range order: each pixel's tree is
/// folded as the parts come ([`TreeFold`]), so a merge of any number of shards holds O(log
/// blocks) node images, never every partial. Errors say what does not fit (another image size
/// or spp, a missing or overlapping range).
pub struct Merger {
    width: u32,
    height: u32,
    spp: u32,
    fold: TreeFold<Vec<Sums>>,
    rays: u64,
    nonfinite: u64,
    seconds: f64,
}

fn add_pixels(a: Vec<Sums>, b: Vec<Sums>) -> Vec<Sums> {
    a.into_iter().zip(b).map(|(x, y)| x.then(y)).collect()
}

impl Merger {
    /// A merge of renders shaped like `first` (its size and spp).
    pub fn new(first: &RenderBlocks) -> Merger {
        Merger {
            width: first.width,
            height: first.height,
            spp: first.spp,
            fold: TreeFold::new(BlockTree::new(first.spp)),
            rays: 0,
            nonfinite: 0,
            seconds: 0.0,
        }
    }

    /// Add the next range.
    pub fn add(&mut self, p: RenderBlocks) -> Result<(), String> {
        let (w, h, spp) = (self.width, self.height, self.spp);
        if (p.width, p.height, p.spp) != (w, h, spp) {
            return Err(format!(
                "block ranges of different renders: {}x{} at {} spp against {w}x{h} at {spp} spp",
                p.width, p.height, p.spp
            ));
        }
        let npix = w as usize * h as usize;
        for (n, sums) in p.nodes {
            if sums.len() != npix {
                return Err(format!(
                    "node {n:?} has {} pixels, the image {npix}",
                    sums.len()
                ));
            }
            self.fold.push(n, sums, &add_pixels)?;
        }
        self.rays += p.rays;
        self.nonfinite += p.nonfinite_samples;
        self.seconds += p.seconds;
        Ok(())
    }

    /// The image and its variance, once every block has been added.
    pub fn finish(self) -> Result<RenderOutput, String> {
        let root = self.fold.finish(&add_pixels)?;
        let (w, h) = (self.width, self.height);
        let (mut image, mut variance) = (Image::new(w, h), Image::new(w, h));
        let mut luminance_variance = vec![0.0; root.len()];
        for (i, s) in root.iter().enumerate() {
            (image.data[i], variance.data[i]) = s.mean_variance(self.spp);
            luminance_variance[i] = s.luminance_variance(self.spp);
        }
        Ok(RenderOutput {
            image,
            variance,
            luminance_variance,
            variance_dof: self.spp.saturating_sub(1) as f64,
            stats: RenderStats {
                camera_samples: w as u64 * h as u64 * self.spp as u64,
                rays: self.rays,
                nonfinite_samples: self.nonfinite,
                seconds: self.seconds,
            },
        })
    }
}

/// The serialised form: sums as hexadecimal IEEE bit patterns (16 digits per double, three
/// channels of `s1`, three of `s2`, then `sy2` per pixel), so they read back bit for bit and
/// compactly.
#[derive(serde::Serialize, serde::Deserialize)]
struct BlocksRepr {
    width: u32,
    height: u32,
    spp: u32,
    rays: u64,
    nonfinite_samples: u64,
    nodes: Vec<NodeRepr>,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct NodeRepr {
    level: u32,
    index: u32,
    sums: String,
}

fn to_hex(sums: &[Sums]) -> String {
    use std::fmt::Write;
    let mut s = String::with_capacity(sums.len() * HEX_PER_PIXEL);
    for p in sums {
        for v in
            p.s1.to_array()
                .into_iter()
                .chain(p.s2.to_array())
                .chain([p.sy2])
        {
            write!(s, "{:016x}", v.to_bits()).expect("writing to a String cannot fail");
        }
    }
    s
}

/// Hex digits per pixel: seven doubles of 16 digits.
const HEX_PER_PIXEL: usize = 7 * 16;

fn from_hex(s: &str) -> Result<Vec<Sums>, String> {
    if !s.len().is_multiple_of(HEX_PER_PIXEL) || !s.is_ascii() {
        return Err(format!(
            "sums of {} characters, not {HEX_PER_PIXEL} per pixel",
            s.len()
        ));
    }
    let word = |i: usize| -> Result<f64, String> {
        u64::from_str_radix(&s[i * 16..(i + 1) * 16], 16)
            .map(f64::from_bits)
            .map_err(|e| format!("sums: {e}"))
    };
    (0..s.len() / HEX_PER_PIXEL)
        .map(|p| {
            let w: Vec<f64> = (0..7).map(|k| word(p * 7 + k)).collect::<Result<_, _>>()?;
            Ok(Sums {
                s1: DVec3::new(w[0], w[1], w[2]),
                s2: DVec3::new(w[3], w[4], w[5]),
                sy2: w[6],
            })
        })
        .collect()
}

impl serde::Serialize for RenderBlocks {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        BlocksRepr {
            width: self.width,
            height: self.height,
            spp: self.spp,
            rays: self.rays,
            nonfinite_samples: self.nonfinite_samples,
            nodes: self
                .nodes
                .iter()
                .map(|(n, s)| NodeRepr {
                    level: n.level,
                    index: n.index,
                    sums: to_hex(s),
                })
                .collect(),
        }
        .serialize(ser)
    }
}

impl<'de> serde::Deserialize<'de> for RenderBlocks {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<RenderBlocks, D::Error> {
        let r = BlocksRepr::deserialize(d)?;
        let nodes = r
            .nodes
            .into_iter()
            .map(|n| {
                Ok((
                    Node {
                        level: n.level,
                        index: n.index,
                    },
                    from_hex(&n.sums)?,
                ))
            })
            .collect::<Result<_, String>>()
            .map_err(serde::de::Error::custom)?;
        Ok(RenderBlocks {
            width: r.width,
            height: r.height,
            spp: r.spp,
            nodes,
            rays: r.rays,
            nonfinite_samples: r.nonfinite_samples,
            seconds: 0.0,
        })
    }
}

/// The block tree of a pixel's `spp` samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BlockTree {
    spp: u32,
    blocks: u32,
}

impl BlockTree {
    /// The tree of `spp` samples per pixel (`spp >= 1`; 0 is taken as 1).
    pub fn new(spp: u32) -> BlockTree {
        let spp = spp.max(1);
        BlockTree {
            spp,
            blocks: spp.div_ceil(SAMPLE_BLOCK),
        }
    }

    /// Number of blocks `nb`.
    pub fn blocks(&self) -> u32 {
        self.blocks
    }

    /// Samples per pixel.
    pub fn spp(&self) -> u32 {
        self.spp
    }

    /// The sample indices of block `b`.
    pub fn samples(&self, b: u32) -> Range<u32> {
        b * SAMPLE_BLOCK..((b + 1) * SAMPLE_BLOCK).min(self.spp)
    }

    /// The root's level: the least `L` with `2^L >= nb`.
    pub fn root(&self) -> Node {
        Node {
            level: self.blocks.next_power_of_two().trailing_zeros(),
            index: 0,
        }
    }

    /// The blocks node `n` covers (clipped to `nb`).
    pub fn span(&self, n: Node) -> Range<u32> {
        let start = (n.index as u64) << n.level;
        let end = ((n.index as u64 + 1) << n.level).min(self.blocks as u64);
        start.min(self.blocks as u64) as u32..end as u32
    }

    /// The nodes that exactly tile the blocks `range` (a sub-range of `0..nb`), left to right,
    /// each the highest node starting where it starts that fits, so that the merge finds them on
    /// its way down from the root.
    pub fn cover(&self, range: Range<u32>) -> Vec<Node> {
        let (mut pos, end) = (range.start, range.end.min(self.blocks));
        let top = self.root().level;
        let mut out = Vec::new();
        while pos < end {
            let mut level = pos.trailing_zeros().min(top);
            while self
                .span(Node {
                    level,
                    index: pos >> level,
                })
                .end
                > end
            {
                level -= 1;
            }
            let n = Node {
                level,
                index: pos >> level,
            };
            out.push(n);
            pos = self.span(n).end;
        }
        out
    }

    /// The sums of node `n`, from the sums of its blocks `block(b)` taken in index order: a
    /// stack of finished left siblings (a binary counter) so that no recursion or allocation is
    /// needed in the pixel loop. The stack's last entries are the clipped right edge; folding
    /// them from the right is the tree's `left + right` (a missing right child adds nothing).
    #[inline(always)]
    pub fn node_sums(&self, n: Node, mut block: impl FnMut(u32) -> Sums) -> Sums {
        let mut stack = [(0u32, Sums::default()); 33];
        let mut len = 0usize;
        for b in self.span(n) {
            let mut cur = (0u32, block(b));
            let mut idx = b;
            // Merge with the left sibling while the new node is a right child.
            while len > 0 && stack[len - 1].0 == cur.0 && idx & 1 == 1 {
                len -= 1;
                cur = (cur.0 + 1, stack[len].1.then(cur.1));
                idx >>= 1;
            }
            stack[len] = cur;
            len += 1;
        }
        let mut acc = stack[len - 1].1;
        for k in (0..len - 1).rev() {
            acc = stack[k].1.then(acc);
        }
        acc
    }
}

/// The root of a block tree from node sums that arrive left to right (the covers of consecutive
/// ranges, in range order), combined as the tree combines them while they arrive: two siblings
/// become their parent at once, so at most one node per level is held (a merge of any number of
/// shards holds O(log blocks) images, not every partial).
pub struct TreeFold<T> {
    tree: BlockTree,
    stack: Vec<(Node, T)>,
    next: u32,
}

impl<T> TreeFold<T> {
    /// An empty fold over `tree`.
    pub fn new(tree: BlockTree) -> TreeFold<T> {
        TreeFold {
            tree,
            stack: Vec::new(),
            next: 0,
        }
    }

    /// Add the sums `v` of node `n`, the node after the last one added; `then(left, right)`
    /// combines two nodes. `Err` when `n` does not start where the last one ended (a missing or
    /// overlapping range).
    pub fn push(&mut self, n: Node, v: T, then: &impl Fn(T, T) -> T) -> Result<(), String> {
        let span = self.tree.span(n);
        if span.start != self.next || span.is_empty() {
            return Err(if span.start > self.next {
                format!(
                    "no sums for block {} (samples {:?})",
                    self.next,
                    self.tree.samples(self.next)
                )
            } else {
                format!(
                    "blocks {span:?} were given twice (overlapping ranges; the next expected is {})",
                    self.next
                )
            });
        }
        self.next = span.end;
        let mut cur = (n, v);
        while let Some((top, _)) = self.stack.last() {
            let siblings = top.level == cur.0.level
                && top.index.is_multiple_of(2)
                && top.index + 1 == cur.0.index;
            if !siblings {
                break;
            }
            let (left, lv) = self.stack.pop().expect("just looked");
            cur = (
                Node {
                    level: left.level + 1,
                    index: left.index / 2,
                },
                then(lv, cur.1),
            );
        }
        self.stack.push(cur);
        Ok(())
    }

    /// The root, once every block has been added: what is left is the clipped right edge, whose
    /// nodes fold from the right (a node with an empty right child is its left child).
    pub fn finish(mut self, then: &impl Fn(T, T) -> T) -> Result<T, String> {
        if self.next != self.tree.blocks() {
            return Err(format!(
                "no sums for block {} (samples {:?})",
                self.next,
                self.tree.samples(self.next)
            ));
        }
        let (_, mut acc) = self.stack.pop().ok_or("no node sums given")?;
        while let Some((_, left)) = self.stack.pop() {
            acc = then(left, acc);
        }
        Ok(acc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sums of blocks whose values make every association give a different double.
    fn leaf(b: u32) -> Sums {
        let v = 1.0 / (b as f64 + 3.0) + 1e-17 * b as f64;
        Sums {
            s1: DVec3::splat(v),
            s2: DVec3::new(v * v, v, 1.0 + v),
            sy2: v * v + 1e-17,
        }
    }

    fn fold(t: BlockTree, nodes: impl IntoIterator<Item = Node>) -> Result<Sums, String> {
        let then = |a: Sums, b: Sums| a.then(b);
        let mut f = TreeFold::new(t);
        for n in nodes {
            f.push(n, t.node_sums(n, leaf), &then)?;
        }
        f.finish(&then)
    }

    #[test]
    fn every_split_gives_the_root_bits() {
        for spp in [1u32, 15, 16, 17, 100, 1000, 16 * 11, 4096, 16 * 37 + 5] {
            let t = BlockTree::new(spp);
            let whole = t.node_sums(t.root(), leaf);
            assert_eq!(t.cover(0..t.blocks()), vec![t.root()]);
            let nb = t.blocks();
            let mut splits = vec![vec![], vec![nb / 2], vec![1, nb / 3, nb - 1], vec![3, 4, 5]];
            // Every single cut, and cuts at every block.
            splits.extend((1..nb).map(|c| vec![c]));
            splits.push((1..nb).collect());
            for cuts in splits {
                let mut bounds = vec![0];
                bounds.extend(cuts.into_iter().filter(|&c| c > 0 && c < nb));
                bounds.push(nb);
                bounds.dedup();
                let mut nodes = Vec::new();
                for w in bounds.windows(2) {
                    for n in t.cover(w[0]..w[1]) {
                        let span = t.span(n);
                        assert!(span.start >= w[0] && span.end <= w[1]);
                        nodes.push(n);
                    }
                }
                assert_eq!(fold(t, nodes).unwrap(), whole, "spp {spp} cuts {bounds:?}");
            }
        }
    }

    #[test]
    fn one_block_is_a_running_sum_and_covers_are_short() {
        let t = BlockTree::new(SAMPLE_BLOCK);
        assert_eq!(t.blocks(), 1);
        assert_eq!(t.node_sums(t.root(), leaf), leaf(0));
        let t = BlockTree::new(1 << 20);
        for r in [1..65535u32, 12345..54321, 0..1, 65535..65536] {
            let c = t.cover(r.clone());
            assert!(c.len() <= 2 * 17, "{r:?}: {}", c.len());
            let covered: u32 = c.iter().map(|&n| t.span(n).len() as u32).sum();
            assert_eq!(covered, r.len() as u32);
        }
    }

    #[test]
    fn a_missing_or_overlapping_range_is_named() {
        let t = BlockTree::new(16 * 5);
        let e = fold(t, t.cover(0..3)).unwrap_err();
        assert!(e.contains("block 3"), "{e}");
        let e = fold(t, t.cover(0..3).into_iter().chain(t.cover(4..5))).unwrap_err();
        assert!(e.contains("block 3"), "{e}");
        let e = fold(t, t.cover(0..3).into_iter().chain(t.cover(2..5))).unwrap_err();
        assert!(e.contains("twice"), "{e}");
    }
}
