//! One axis of a histogram grid: its cells as runs of a fine uniform lattice, so that binning stays
//! a multiply, a floor and one table lookup however unequal the cells are.
//!
//! An axis covers the domain's extent `[lo, hi]`. Its lattice of `fine` equal steps covers a box
//! `[box_lo, box_hi]` inside it; a cell is a run of lattice steps, plus at most one cell below the
//! box (`[lo, box_lo)`) and one above it (`(box_hi, hi]`). A uniform axis is the special case of a
//! lattice equal to its cells over the whole extent.

/// The cells along one coordinate (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Axis {
    /// The domain's extent along this coordinate.
    pub lo: f64,
    pub hi: f64,
    box_lo: f64,
    box_hi: f64,
    /// Lattice steps per unit length.
    inv: f64,
    /// Lattice steps minus 1, as a float (for clamping before the cast).
    last_step: f64,
    /// Lattice steps.
    fine: u32,
    /// Cell of each code ([`Axis::code`]): of each lattice step, then of the codes `fine` (below
    /// the box: the first cell), `fine + 1` (above it: the last) and `fine + 2` (invalid: one past
    /// the last).
    cell_of: Vec<u32>,
    /// Edges of the cells in coordinates, `cells + 1` of them, from `lo` to `hi`.
    edges: Vec<f64>,
}

impl Axis {
    /// `n` equal cells over `[lo, hi]` (n >= 1).
    pub fn uniform(lo: f64, hi: f64, n: u32) -> Axis {
        Axis::on_lattice(lo, hi, lo, hi, n, &(0..=n).collect::<Vec<_>>())
    }

    /// Cells on a lattice of `fine` steps over `[box_lo, box_hi]` (inside `[lo, hi]`): `cuts` are
    /// the lattice indices where cells end, increasing, from 0 to `fine`; a cell below (above) the
    /// box is added when `box_lo > lo` (`box_hi < hi`).
    pub fn on_lattice(lo: f64, hi: f64, box_lo: f64, box_hi: f64, fine: u32, cuts: &[u32]) -> Axis {
        let below = u32::from(box_lo > lo);
        let mut cell_of = Vec::with_capacity(fine as usize + 3);
        for (k, w) in cuts.windows(2).enumerate() {
            cell_of.extend(std::iter::repeat_n(
                below + k as u32,
                (w[1] - w[0]) as usize,
            ));
        }
        let step = (box_hi - box_lo) / fine as f64;
        let at = |j: u32| {
            // The box's end exactly, not a rounded product.
            if j == fine {
                box_hi
            } else {
                box_lo + step * j as f64
            }
        };
        let mut edges = Vec::with_capacity(cuts.len() + 2);
        if below == 1 {
            edges.push(lo);
        }
        edges.extend(cuts.iter().map(|&j| at(j)));
        if box_hi < hi {
            edges.push(hi);
        }
        let cells = (edges.len() - 1) as u32;
        cell_of.extend([0, cells - 1, cells]);
        Axis {
            lo,
            hi,
            box_lo,
            box_hi,
            inv: fine as f64 / (box_hi - box_lo),
            last_step: (fine - 1) as f64,
            fine,
            cell_of,
            edges,
        }
    }

    /// Number of cells.
    pub fn cells(&self) -> u32 {
        (self.edges.len() - 1) as u32
    }

    /// Lower and upper edge of cell `k`.
    pub fn cell(&self, k: u32) -> (f64, f64) {
        (self.edges[k as usize], self.edges[k as usize + 1])
    }

    /// The cell edges, from `lo` to `hi`.
    pub fn edges(&self) -> &[f64] {
        &self.edges
    }

    /// Cell of coordinate `c` (NaN excluded), clamped to the axis: points below `lo` land in the
    /// first cell, above `hi` in the last (the caller tells inside from outside).
    #[inline(always)]
    pub fn index(&self, c: f64) -> u32 {
        self.cell_of_code(self.code(c))
    }

    /// The code of coordinate `c`, the first half of [`Axis::index`]: its lattice step in the
    /// box, else `fine` below the box and `fine + 1` above it (NaN gives step 0: the caller marks
    /// such points invalid). Arithmetic and selects only, so that a batch of codes vectorises;
    /// [`Axis::cell_of_code`] looks up the cell.
    #[inline(always)]
    pub fn code(&self, c: f64) -> u32 {
        let (_, step) =
            super::floor_u32(((c - self.box_lo) * self.inv).max(0.0).min(self.last_step));
        if c < self.box_lo {
            self.fine
        } else if c > self.box_hi {
            self.fine + 1
        } else {
            step
        }
    }

    /// The code of no coordinate, for a point the fast path must not place: its cell is one past
    /// the last.
    #[inline(always)]
    pub fn invalid_code(&self) -> u32 {
        self.fine + 2
    }

    /// The cell of a code from [`Axis::code`] or [`Axis::invalid_code`].
    #[inline(always)]
    pub fn cell_of_code(&self, code: u32) -> u32 {
        self.cell_of[code as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_axis_has_equal_cells_ending_at_its_extent() {
        let a = Axis::uniform(-1.0, 1.0, 4);
        assert_eq!(a.cells(), 4);
        assert_eq!(a.edges(), &[-1.0, -0.5, 0.0, 0.5, 1.0]);
        assert_eq!(a.index(-1.0), 0);
        assert_eq!(a.index(-0.25), 1);
        assert_eq!(a.index(1.0), 3);
        assert_eq!(a.index(7.0), 3);
    }

    #[test]
    fn cells_below_and_above_the_box_catch_what_lies_outside_it() {
        // Box [0.5, 0.9] of 8 steps, cells of 2, 5 and 1 steps.
        let a = Axis::on_lattice(0.0, 1.0, 0.5, 0.9, 8, &[0, 2, 7, 8]);
        assert_eq!(a.cells(), 5);
        assert_eq!(a.edges()[0], 0.0);
        assert_eq!(a.edges()[1], 0.5);
        assert!((a.edges()[2] - 0.6).abs() < 1e-15);
        assert_eq!(a.edges()[4], 0.9);
        assert_eq!(a.edges()[5], 1.0);
        assert_eq!(a.index(0.1), 0);
        assert_eq!(a.index(0.5), 1);
        assert_eq!(a.index(0.61), 2);
        assert_eq!(a.index(0.88), 3);
        assert_eq!(a.index(0.9), 3);
        assert_eq!(a.index(0.95), 4);
    }
}
