//! Plots drawn from result structs only (never recomputing anything): log-log line plots with error
//! bars and guide lines (plotters, PNG and SVG), and raster helpers for heat maps and scatters.

use super::{ReportError, write_png_rgb, write_text};
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONTS: Once = Once::new();

/// Register the embedded DejaVu Sans font as plotters' "sans-serif" (no system fonts are needed).
pub fn ensure_fonts() {
    FONTS.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// Solid line with point markers.
    Line,
    /// Dashed guide line (e.g. a theoretical slope), no markers.
    Guide,
    /// Markers only.
    Points,
}

/// One named series of (x, y) points with optional symmetric y error bars.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Optional half-widths of y error bars, one per point.
    pub y_err: Option<Vec<f64>>,
    /// Drawing style.
    pub style: SeriesStyle,
}

/// Where a plot's legend goes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Legend {
    /// Upper right corner (the default: suits falling error curves).
    #[default]
    UpperRight,
    /// Upper left corner (suits rising curves, such as time against size).
    UpperLeft,
    /// Lower right corner.
    LowerRight,
}

/// A line plot with optional log axes.
#[derive(Debug, Clone)]
pub struct LinePlot {
    /// Title above the plot.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The series.
    pub series: Vec<Series>,
    /// Size in pixels.
    pub size: (u32, u32),
    /// Legend position.
    pub legend: Legend,
}

/// A qualitative palette (Okabe-Ito plus extras), distinguishable for colour-blind readers.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
    RGBColor(128, 64, 0),
    RGBColor(100, 100, 100),
];

fn tick_label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let e = a.log10().floor();
        let m = v / 10f64.powf(e);
        if (m - m.round()).abs() < 1e-6 {
            format!("{}e{}", m.round(), e)
        } else {
            format!("{m:.1}e{e}")
        }
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

impl LinePlot {
    /// A plot with default size 800 x 560.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        LinePlot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            log_x: false,
            log_y: false,
            series: Vec::new(),
            size: (800, 560),
            legend: Legend::default(),
        }
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for s in &self.series {
            for (i, &(x, y)) in s.points.iter().enumerate() {
                let e = s.y_err.as_ref().map_or(0.0, |e| e[i]);
                let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
                if ok(x, self.log_x) {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                }
                for yy in [y - e, y + e, y] {
                    if ok(yy, self.log_y) {
                        y0 = y0.min(yy);
                        y1 = y1.max(yy);
                    }
                }
            }
        }
        if !x0.is_finite() {
            (x0, x1) = (1.0, 10.0);
        }
        if !y0.is_finite() {
            (y0, y1) = (1.0, 10.0);
        }
        let pad = |a: f64, b: f64, log: bool| {
            if log {
                let (la, lb) = (a.log10(), b.log10());
                let p = ((lb - la) * 0.05).max(0.05);
                (10f64.powf(la - p), 10f64.powf(lb + p))
            } else {
                let p = ((b - a) * 0.05).max(1e-12 + a.abs() * 1e-3);
                (a - p, b + p)
            }
        };
        (pad(x0, x1, self.log_x), pad(y0, y1, self.log_y))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(72);
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(&self.x_label)
                    .y_desc(&self.y_label)
                    .x_label_formatter(&|v| tick_label(*v))
                    .y_label_formatter(&|v| tick_label(*v))
                    .label_style(("sans-serif", 14))
                    .draw()
                    .map_err(e)?;
                for (i, s) in self.series.iter().enumerate() {
                    // Guides (theory slopes) are grey so that they never share a sampler's colour.
                    let color = if s.style == SeriesStyle::Guide {
                        RGBColor(110, 110, 110)
                    } else {
                        PALETTE[i % PALETTE.len()]
                    };
                    let pts: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .copied()
                        .filter(|&(x, y)| {
                            x.is_finite()
                                && y.is_finite()
                                && (!self.log_x || x > 0.0)
                                && (!self.log_y || y > 0.0)
                        })
                        .collect();
                    let legend_color = color;
                    match s.style {
                        SeriesStyle::Line => {
                            chart
                                .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                                .map_err(e)?
                                .label(&s.label)
                                .legend(move |(x, y)| {
                                    PathElement::new(
                                        vec![(x, y), (x + 20, y)],
                                        legend_color.stroke_width(2),
                                    )
                                });
                            chart
                                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                                .map_err(e)?;
                        }
                        SeriesStyle::Guide => {
                            chart
                                .draw_series(DashedLineSeries::new(
                                    pts.clone(),
                                    6,
                                    4,
                                    color.stroke_width(1),
                                ))
                                .map_err(e)?
                                .label(&s.label)
                                .legend(move |(x, y)| {
                                    PathElement::new(
                                        vec![(x, y), (x + 20, y)],
                                        legend_color.stroke_width(1),
                                    )
                                });
                        }
                        SeriesStyle::Points => {
                            chart
                                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                                .map_err(e)?
                                .label(&s.label)
                                .legend(move |(x, y)| {
                                    Circle::new((x + 10, y), 3, legend_color.filled())
                                });
                        }
                    }
                    if let Some(errs) = &s.y_err {
                        let bars: Vec<_> = s
                            .points
                            .iter()
                            .zip(errs)
                            .filter(|((x, y), err)| {
                                x.is_finite()
                                    && y.is_finite()
                                    && err.is_finite()
                                    && (!self.log_y || *y - **err > 0.0)
                            })
                            .map(|(&(x, y), &err)| {
                                ErrorBar::new_vertical(
                                    x,
                                    y - err,
                                    y,
                                    y + err,
                                    color.stroke_width(1),
                                    6,
                                )
                            })
                            .collect();
                        chart.draw_series(bars).map_err(e)?;
                    }
                }
                chart
                    .configure_series_labels()
                    .position(match self.legend {
                        Legend::UpperRight => SeriesLabelPosition::UpperRight,
                        Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
                        Legend::LowerRight => SeriesLabelPosition::LowerRight,
                    })
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 13))
                    .draw()
                    .map_err(e)?;
            }};
        }
        match (self.log_x, self.log_y) {
            (true, true) => body!(
                builder
                    .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                    .map_err(e)?
            ),
            (true, false) => body!(
                builder
                    .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                    .map_err(e)?
            ),
            (false, true) => body!(
                builder
                    .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                    .map_err(e)?
            ),
            (false, false) => body!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?),
        }
        root.present().map_err(|e| e.to_string())
    }

    /// Draw to a PNG file.
    pub fn write_png(&self, path: &Path) -> Result<(), ReportError> {
        ensure_fonts();
        let (w, h) = self.size;
        let mut buf = vec![0u8; 3 * w as usize * h as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            self.draw(root).map_err(|msg| ReportError::Plot {
                path: path.to_path_buf(),
                msg,
            })?;
        }
        write_png_rgb(path, w, h, &buf)
    }

    /// Draw to an SVG file.
    pub fn write_svg(&self, path: &Path) -> Result<(), ReportError> {
        ensure_fonts();
        let mut s = String::new();
        {
            let root = SVGBackend::with_string(&mut s, self.size).into_drawing_area();
            self.draw(root).map_err(|msg| ReportError::Plot {
                path: path.to_path_buf(),
                msg,
            })?;
        }
        write_text(path, &s)
    }
}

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

/// Draw titled scatter panels into one PNG (`cols` panels per row, `cell` pixels each), every
/// panel over the same `[x0, x1, y0, y1]` range.
pub fn scatter_panels(
    path: &Path,
    panels: &[(String, &[(f64, f64)])],
    range: [f64; 4],
    cols: usize,
    cell: u32,
) -> Result<(), ReportError> {
    ensure_fonts();
    let cols = cols.max(1).min(panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let (w, h) = (cell * cols as u32, (cell + 10) * rows as u32);
    let mut buf = vec![0u8; 3 * w as usize * h as usize];
    let err = |msg: String| ReportError::Plot {
        path: path.to_path_buf(),
        msg,
    };
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let areas = root.split_evenly((rows, cols));
        for ((title, pts), area) in panels.iter().zip(areas) {
            let mut chart = ChartBuilder::on(&area)
                .caption(title, ("sans-serif", 15))
                .margin(8)
                .x_label_area_size(22)
                .y_label_area_size(30)
                .build_cartesian_2d(range[0]..range[1], range[2]..range[3])
                .map_err(|e| err(e.to_string()))?;
            chart
                .configure_mesh()
                .x_labels(3)
                .y_labels(3)
                .disable_mesh()
                .label_style(("sans-serif", 11))
                .draw()
                .map_err(|e| err(e.to_string()))?;
            let size = if pts.len() > 2000 { 1 } else { 2 };
            chart
                .draw_series(
                    pts.iter()
                        .map(|&p| Circle::new(p, size, PALETTE[0].filled())),
                )
                .map_err(|e| err(e.to_string()))?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    write_png_rgb(path, w, h, &buf)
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
    pub fn write_png(&self, path: &Path) -> Result<(), ReportError> {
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
    pub fn write_png(&self, path: &Path) -> Result<(), ReportError> {
        super::write_png_indexed(path, self.width, self.height, &self.palette, &self.px)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.1), "0.1");
        assert_eq!(tick_label(0.099999999998), "0.1");
        assert_eq!(tick_label(1e-5), "1e-5");
        assert_eq!(tick_label(65536.0), "65536");
    }

    #[test]
    fn colour_maps_hit_their_ends() {
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [253, 231, 37]);
        assert_eq!(diverging(0.0), [255, 255, 255]);
    }
}
