//! Plots drawn from result structs only (never recomputing anything): log-log line plots with error
//! bars and guide lines, as PNG and SVG, and titled scatter panels (plotters, with an embedded
//! font). Axis-free rasters (heat maps, colour maps) are in [`super::raster`].

use super::{OutputError, write_png_rgb, write_text};
use plotters::coord::ranged1d::ValueFormatter;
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

/// A drawing-area error as the plain message callers wrap in [`OutputError::Plot`].
fn area_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// A series' colour: guides (theory slopes) are grey so that they never share a sampler's colour.
fn series_color(i: usize, s: &Series) -> RGBColor {
    if s.style == SeriesStyle::Guide {
        RGBColor(110, 110, 110)
    } else {
        PALETTE[i % PALETTE.len()]
    }
}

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
        root.fill(&WHITE).map_err(area_err)?;
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(72);
        // The four axis combinations differ only in coordinate type, so one generic body serves all.
        match (self.log_x, self.log_y) {
            (true, true) => self.draw_chart(
                builder
                    .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                    .map_err(area_err)?,
            )?,
            (true, false) => self.draw_chart(
                builder
                    .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                    .map_err(area_err)?,
            )?,
            (false, true) => self.draw_chart(
                builder
                    .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                    .map_err(area_err)?,
            )?,
            (false, false) => self.draw_chart(
                builder
                    .build_cartesian_2d(x0..x1, y0..y1)
                    .map_err(area_err)?,
            )?,
        }
        root.present().map_err(|e| e.to_string())
    }

    /// Mesh, every series (marks, then error bars) and the legend, on a built chart.
    fn draw_chart<'a, DB, X, Y>(
        &self,
        mut chart: ChartContext<'a, DB, Cartesian2d<X, Y>>,
    ) -> Result<(), String>
    where
        DB: DrawingBackend + 'a,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(area_err)?;
        for (i, s) in self.series.iter().enumerate() {
            let color = series_color(i, s);
            self.draw_marks(&mut chart, s, color)?;
            if let Some(errs) = &s.y_err {
                self.draw_error_bars(&mut chart, s, errs, color)?;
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
            .map_err(area_err)
    }

    /// The points of `s` that the axes can show (finite, and positive on a log axis).
    fn visible_points(&self, s: &Series) -> Vec<(f64, f64)> {
        s.points
            .iter()
            .copied()
            .filter(|&(x, y)| {
                x.is_finite()
                    && y.is_finite()
                    && (!self.log_x || x > 0.0)
                    && (!self.log_y || y > 0.0)
            })
            .collect()
    }

    /// One series' line and/or markers in its style, with its legend entry.
    fn draw_marks<'a, DB, X, Y>(
        &self,
        chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
        s: &Series,
        color: RGBColor,
    ) -> Result<(), String>
    where
        DB: DrawingBackend + 'a,
        X: Ranged<ValueType = f64>,
        Y: Ranged<ValueType = f64>,
    {
        let pts = self.visible_points(s);
        let legend_color = color;
        match s.style {
            SeriesStyle::Line => {
                chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                    .map_err(area_err)?
                    .label(&s.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], legend_color.stroke_width(2))
                    });
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(area_err)?;
            }
            SeriesStyle::Guide => {
                chart
                    .draw_series(DashedLineSeries::new(
                        pts.clone(),
                        6,
                        4,
                        color.stroke_width(1),
                    ))
                    .map_err(area_err)?
                    .label(&s.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], legend_color.stroke_width(1))
                    });
            }
            SeriesStyle::Points => {
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(area_err)?
                    .label(&s.label)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 3, legend_color.filled()));
            }
        }
        Ok(())
    }

    /// Vertical error bars of one series (finite ones; on a log axis only those whose bottom is
    /// positive).
    fn draw_error_bars<'a, DB, X, Y>(
        &self,
        chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
        s: &Series,
        errs: &[f64],
        color: RGBColor,
    ) -> Result<(), String>
    where
        DB: DrawingBackend + 'a,
        X: Ranged<ValueType = f64>,
        Y: Ranged<ValueType = f64>,
    {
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
                ErrorBar::new_vertical(x, y - err, y, y + err, color.stroke_width(1), 6)
            })
            .collect();
        chart.draw_series(bars).map_err(area_err)?;
        Ok(())
    }

    /// Draw to a PNG file.
    pub fn write_png(&self, path: &Path) -> Result<(), OutputError> {
        ensure_fonts();
        let (w, h) = self.size;
        let mut buf = vec![0u8; 3 * w as usize * h as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            self.draw(root).map_err(|msg| OutputError::Plot {
                path: path.to_path_buf(),
                msg,
            })?;
        }
        write_png_rgb(path, w, h, &buf)
    }

    /// Draw to an SVG file.
    pub fn write_svg(&self, path: &Path) -> Result<(), OutputError> {
        ensure_fonts();
        let mut s = String::new();
        {
            let root = SVGBackend::with_string(&mut s, self.size).into_drawing_area();
            self.draw(root).map_err(|msg| OutputError::Plot {
                path: path.to_path_buf(),
                msg,
            })?;
        }
        write_text(path, &s)
    }
}

/// Draw titled scatter panels into one PNG (`cols` panels per row, `cell` pixels each), every
/// panel over the same `[x0, x1, y0, y1]` range.
pub fn scatter_panels(
    path: &Path,
    panels: &[(String, &[(f64, f64)])],
    range: [f64; 4],
    cols: usize,
    cell: u32,
) -> Result<(), OutputError> {
    ensure_fonts();
    let cols = cols.max(1).min(panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let (w, h) = (cell * cols as u32, (cell + 10) * rows as u32);
    let mut buf = vec![0u8; 3 * w as usize * h as usize];
    let err = |msg: String| OutputError::Plot {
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
}
