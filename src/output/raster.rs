//! Rasters that need no axes or text (fast: no fonts): colour maps (viridis, a diverging map) and
//! RGB and palette canvases for heat maps and scatters, written as PNG.

use super::{OutputError, write_png_indexed, write_png_rgb};
use std::path::Path;

/// The viridis colour map, as 9 control points (van der Walt and Smith, matplotlib 2015),
/// interpolated linearly: input `t` in [0, 1].
pub fn viridis(t: f64) -> [u8; 3] {
    const C: [[f64; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 44.0, 123.0],
        [59.0, 81.0, 139.0],
        [44.0, 113.0, 142.0],
        [33.0, 144.0, 141.0],
        [39.0, 173.0, 129.0],
        [92.0, 200.0, 99.0],
        [170.0, 220.0, 50.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * 8.0;
    let i = (x.floor() as usize).min(7);
    let f = x - i as f64;
    let mut out = [0u8; 3];
    for k in 0..3 {
        out[k] = (C[i][k] * (1.0 - f) + C[i + 1][k] * f).round() as u8;
    }
    out
}

/// A diverging blue-white-red map for signed values: `t` in [-1, 1].
pub fn diverging(t: f64) -> [u8; 3] {
    let t = if t.is_finite() {
        t.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let (r, g, b) = if t < 0.0 {
        let a = -t;
        (1.0 - a * 0.8, 1.0 - a * 0.6, 1.0)
    } else {
        (1.0, 1.0 - t * 0.7, 1.0 - t * 0.8)
    };
    [
        (r * 255.0).round() as u8,
        (g * 255.0).round() as u8,
        (b * 255.0).round() as u8,
    ]
}

/// An RGB raster canvas for heat maps and scatters that need no axes or text (fast: no fonts).
#[derive(Debug, Clone)]
pub struct Canvas {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major RGB bytes, top row first.
    pub rgb: Vec<u8>,
}

impl Canvas {
    /// A canvas filled with `color`.
    pub fn new(width: u32, height: u32, color: [u8; 3]) -> Canvas {
        Canvas {
            width,
            height,
            rgb: color.repeat((width * height) as usize),
        }
    }

    /// Set one pixel (ignored outside the canvas).
    #[inline]
    pub fn put(&mut self, x: i64, y: i64, color: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            let i = 3 * (y as usize * self.width as usize + x as usize);
            self.rgb[i..i + 3].copy_from_slice(&color);
        }
    }

    /// Fill the rectangle [x0, x1) x [y0, y1).
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, color: [u8; 3]) {
        for y in y0.max(0)..y1.min(self.height as i64) {
            for x in x0.max(0)..x1.min(self.width as i64) {
                self.put(x, y, color);
            }
        }
    }

    /// Draw `grid` (row-major, `nx` columns, row 0 at the bottom) scaled into the rectangle
    /// `[x0, y0, w, h]`, mapping each value through `color`.
    pub fn draw_grid(
        &mut self,
        grid: &[f64],
        nx: usize,
        rect: [i64; 4],
        color: impl Fn(f64) -> [u8; 3],
    ) {
        let [x0, y0, w, h] = rect;
        let ny = grid.len() / nx.max(1);
        if nx == 0 || ny == 0 || w <= 0 || h <= 0 {
            return;
        }
        // One colour per cell and one cell column per pixel column, then rows are copied: the
        // colour map runs nx * ny times, not once per pixel.
        let colors: Vec<[u8; 3]> = grid.iter().map(|&v| color(v)).collect();
        let cols: Vec<usize> = (0..w).map(|px| (px * nx as i64 / w) as usize).collect();
        let mut line = vec![0u8; 3 * w as usize];
        let mut last_row = usize::MAX;
        for py in 0..h {
            let y = y0 + py;
            if y < 0 || y >= self.height as i64 {
                continue;
            }
            let row = ((h - 1 - py) * ny as i64 / h) as usize;
            if row != last_row {
                for (px, &c) in cols.iter().enumerate() {
                    line[3 * px..3 * px + 3].copy_from_slice(&colors[row * nx + c]);
                }
                last_row = row;
            }
            // Clip the line to the canvas.
            let (a, b) = (x0.max(0), (x0 + w).min(self.width as i64));
            if a >= b {
                continue;
            }
            let dst = 3 * (y as usize * self.width as usize + a as usize);
            let src = 3 * (a - x0) as usize;
            let len = 3 * (b - a) as usize;
            self.rgb[dst..dst + len].copy_from_slice(&line[src..src + len]);
        }
    }

    /// Write as PNG.
    pub fn write_png(&self, path: &Path) -> Result<(), OutputError> {
        write_png_rgb(path, self.width, self.height, &self.rgb)
    }
}

/// A palette-indexed raster canvas (one byte per pixel, at most 256 colours): a third of the memory
/// of [`Canvas`] and a third of the bytes to compress, for the heat maps every gate run writes.
#[derive(Debug, Clone)]
pub struct IndexedCanvas {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The colours the pixels index (at most 256).
    pub palette: Vec<[u8; 3]>,
    /// Row-major palette indices, top row first.
    pub px: Vec<u8>,
}

impl IndexedCanvas {
    /// A canvas of palette colour `background`.
    pub fn new(width: u32, height: u32, palette: Vec<[u8; 3]>, background: u8) -> IndexedCanvas {
        debug_assert!(palette.len() <= 256 && (background as usize) < palette.len());
        IndexedCanvas {
            width,
            height,
            palette,
            px: vec![background; width as usize * height as usize],
        }
    }

    /// Set one pixel (ignored outside the canvas).
    #[inline]
    pub fn put(&mut self, x: i64, y: i64, color: u8) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            self.px[y as usize * self.width as usize + x as usize] = color;
        }
    }

    /// Fill the rectangle [x0, x1) x [y0, y1) (clipped to the canvas).
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, color: u8) {
        let w = self.width as i64;
        let (a, b) = (x0.clamp(0, w), x1.clamp(0, w));
        for y in y0.max(0)..y1.min(self.height as i64) {
            let row = y as usize * self.width as usize;
            self.px[row + a as usize..row + b.max(a) as usize].fill(color);
        }
    }

    /// Draw an `nx` x `ny` grid of cells (row-major, row 0 at the bottom) scaled into the
    /// rectangle `[x0, y0, w, h]`; `color(i)` is the palette index of cell `i`.
    pub fn draw_grid(&mut self, nx: usize, ny: usize, rect: [i64; 4], color: impl Fn(usize) -> u8) {
        let [x0, y0, w, h] = rect;
        if nx == 0 || ny == 0 || w <= 0 || h <= 0 {
            return;
        }
        let colors: Vec<u8> = (0..nx * ny).map(color).collect();
        let cols: Vec<usize> = (0..w).map(|px| (px * nx as i64 / w) as usize).collect();
        let (a, b) = (x0.max(0), (x0 + w).min(self.width as i64));
        if a >= b {
            return;
        }
        // One line per cell row, copied to every pixel row it covers.
        let mut line = vec![0u8; (b - a) as usize];
        let mut last_row = usize::MAX;
        for py in 0..h {
            let y = y0 + py;
            if y < 0 || y >= self.height as i64 {
                continue;
            }
            let row = ((h - 1 - py) * ny as i64 / h) as usize;
            if row != last_row {
                let cells = &colors[row * nx..(row + 1) * nx];
                for (px, &c) in line.iter_mut().zip(&cols[(a - x0) as usize..]) {
                    *px = cells[c];
                }
                last_row = row;
            }
            let dst = y as usize * self.width as usize + a as usize;
            self.px[dst..dst + line.len()].copy_from_slice(&line);
        }
    }

    /// Write as a palette PNG.
    pub fn write_png(&self, path: &Path) -> Result<(), OutputError> {
        write_png_indexed(path, self.width, self.height, &self.palette, &self.px)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_maps_hit_their_ends() {
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [253, 231, 37]);
        assert_eq!(diverging(0.0), [255, 255, 255]);
    }
}
