//! Pictures: the paper's figures and the design map as SVG (plotters' SVG backend only:
//! text is written as `<text>` elements, no fonts are rasterised, no system library is
//! used).
//!
//! Every function returns a [`Figure`]: the SVG text and, for each panel, the plotted
//! series in data units together with the panel's axis mapping, so that a caller (or a
//! test) can check what was drawn, or map an SVG pixel back to data
//! ([`Panel::from_pixel`]).
//!
//! - [`trace`]: hand and target position, velocity and contact force over time, every
//!   contact of a run;
//! - [`fig5`]: target velocity over time for several magnifications `A` of
//!   `[m_i d_i k_i]` (the paper's Fig. 5);
//! - [`fig6`]: first-contact `e_R` against `A` for `m_i`, `d_i`, `k_i` and all three (Fig. 6);
//! - [`virtual_mass_figure`]: simulated, impulse- and energy-predicted `m_v` against `d_i`
//!   (Figs. 9 and 10);
//! - [`map::design_map`]: `e_R` over a 2-D log slice of the design space with the matching
//!   and margin contours and the constraint boundaries (Fig. 11 as a map);
//! - [`rate`]: the realized first contact's `e_R` and utilization against the control
//!   rate, with the margin lines (docs/physics.md section 11).

pub mod figures;
pub mod map;

pub use figures::{
    DEFAULT_FIG5_VALUES, FIG6_FROM, FIG6_STEPS, FIG6_TO, RATE_STEPS, fig5, fig6, rate, trace,
    virtual_mass_figure,
};
pub use map::{MapAxis, MapCapture, MapData, MapFigure, MapInputs, MapSpec, design_map};

use crate::error::{Error, Result};
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::prelude::*;
use serde::Serialize;

/// Colours of successive series (hex, as written in the SVG's `stroke` attributes).
pub const PALETTE: [&str; 8] = [
    "#1F77B4", "#D62728", "#2CA02C", "#9467BD", "#FF7F0E", "#8C564B", "#17BECF", "#7F7F7F",
];

/// Font family of every text element (the viewer picks the font).
pub const FONT: &str = "sans-serif";

pub(crate) fn plot_error(e: impl std::fmt::Display) -> Error {
    Error::Numerical {
        what: "plot",
        message: e.to_string(),
    }
}

/// A `#RRGGBB` colour as plotters' colour.
pub(crate) fn rgb(hex: &str) -> RGBColor {
    let h = hex.trim_start_matches('#');
    let c = |i: usize| u8::from_str_radix(h.get(i..i + 2).unwrap_or("00"), 16).unwrap_or(0);
    RGBColor(c(0), c(2), c(4))
}

/// One axis of a panel: `lo` to `hi`, linear or logarithmic. It is also plotters'
/// coordinate, with its own ticks (1-2-5 steps; decades on log axes) and labels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Axis {
    /// Value at the start of the axis.
    pub lo: f64,
    /// Value at the end of the axis.
    pub hi: f64,
    /// Logarithmic.
    pub log: bool,
}

impl Axis {
    /// A linear axis; a degenerate or reversed range is widened around its value.
    pub fn linear(lo: f64, hi: f64) -> Self {
        let (lo, hi) = if lo.is_finite() && hi.is_finite() {
            (lo.min(hi), lo.max(hi))
        } else {
            (0.0, 1.0)
        };
        if hi - lo <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
            let w = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
            return Axis {
                lo: lo - w,
                hi: hi + w,
                log: false,
            };
        }
        Axis { lo, hi, log: false }
    }

    /// A linear axis over `values` (non-finite ones ignored) with 5 % padding.
    pub fn fit(values: impl IntoIterator<Item = f64>) -> Self {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.into_iter().filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if !lo.is_finite() {
            return Axis::linear(0.0, 1.0);
        }
        let pad = 0.05 * (hi - lo);
        Axis::linear(lo - pad, hi + pad)
    }

    /// A logarithmic axis from `lo` to `hi` (both > 0).
    pub fn log(lo: f64, hi: f64) -> Self {
        let (lo, hi) = (lo.min(hi), lo.max(hi));
        if hi / lo < 1.0 + 1e-9 {
            return Axis {
                lo: lo / 2.0,
                hi: hi * 2.0,
                log: true,
            };
        }
        Axis { lo, hi, log: true }
    }

    /// Where `v` lies along the axis: 0 at `lo`, 1 at `hi`.
    pub fn fraction(&self, v: f64) -> f64 {
        if self.log {
            (v.max(f64::MIN_POSITIVE).ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    /// The value at fraction `f` of the axis (the inverse of [`Axis::fraction`]).
    pub fn at_fraction(&self, f: f64) -> f64 {
        if self.log {
            (self.lo.ln() + f * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + f * (self.hi - self.lo)
        }
    }

    fn linear_ticks(&self, max: usize) -> (Vec<f64>, f64) {
        let span = self.hi - self.lo;
        let max = max.max(2);
        let mut step = 10f64.powf((span / max as f64).log10().floor());
        for m in [1.0, 2.0, 5.0, 10.0, 20.0, 50.0] {
            let s = step * m;
            if ((span / s).floor() as usize) < max {
                step = s;
                break;
            }
        }
        let first = (self.lo / step).ceil() as i64;
        let last = (self.hi / step).floor() as i64;
        let ticks = (first..=last)
            .map(|k| {
                let v = k as f64 * step;
                if v.abs() < step * 1e-9 { 0.0 } else { v }
            })
            .collect();
        (ticks, step)
    }

    fn log_ticks(&self, max: usize, light: bool) -> Vec<f64> {
        let d0 = self.lo.log10().floor() as i32;
        let d1 = self.hi.log10().ceil() as i32;
        let inside = |v: &f64| *v >= self.lo * (1.0 - 1e-9) && *v <= self.hi * (1.0 + 1e-9);
        let max = max.max(2);
        let ticks_of = |mults: &[f64], every: i32| -> Vec<f64> {
            (d0..=d1)
                .filter(|d| (*d - d0) % every == 0)
                .flat_map(|d| mults.iter().map(move |m| m * 10f64.powi(d)))
                .filter(inside)
                .collect()
        };
        // From the richest set of multipliers to the poorest; the first that fits wins.
        // (A loop, not a recursion: with 1-2-5 still too dense the next set is [1].)
        let mut sets: Vec<&[f64]> = Vec::new();
        if light {
            sets.push(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
        }
        if (self.hi / self.lo).log10() <= 3.5 {
            sets.push(&[1.0, 2.0, 5.0]);
        }
        for mults in sets {
            let ticks = ticks_of(mults, 1);
            if ticks.len() <= max {
                return ticks;
            }
        }
        // Whole decades only, thinned to every 2nd, 4th, … decade until they fit.
        let mut every = 1;
        loop {
            let ticks = ticks_of(&[1.0], every);
            if ticks.len() <= max || every > 64 {
                return ticks;
            }
            every *= 2;
        }
    }

    /// A tick label: fixed-point when readable, else `1e6` style.
    pub fn label(&self, v: f64) -> String {
        if v == 0.0 {
            return "0".into();
        }
        let a = v.abs();
        if self.log {
            if (1e-3..1e5).contains(&a) {
                let decimals = (-a.log10().floor()).max(0.0) as usize;
                return format!("{v:.decimals$}");
            }
            return format!("{v:e}");
        }
        if (1e-4..1e6).contains(&a) {
            // Ticks are multiples of a 1-2-5 step: 10 significant digits remove the
            // rounding noise, and the shortest representation drops trailing zeros.
            let r: f64 = format!("{v:.10e}").parse().unwrap_or(v);
            format!("{r}")
        } else {
            let s = format!("{v:.3e}");
            // 2.500e3 -> 2.5e3
            match s.split_once('e') {
                Some((m, e)) => {
                    let m = m.trim_end_matches('0').trim_end_matches('.');
                    format!("{m}e{e}")
                }
                None => s,
            }
        }
    }
}

impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let f = self.fraction(*v).clamp(-4.0, 5.0);
        limit.0 + (f64::from(limit.1 - limit.0) * f).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        let max = hint.max_num_points();
        let light = hint.weight().allow_light_points();
        if self.log {
            self.log_ticks(max, light)
        } else if light {
            let bold = self.linear_ticks(hint.bold_points()).0.len().max(1);
            self.linear_ticks(max.min(bold * 5)).0
        } else {
            self.linear_ticks(max).0
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for Axis {
    fn format_ext(&self, value: &f64) -> String {
        self.label(*value)
    }
}

/// One plotted series: a label (as in the legend) and its points in data units, split
/// into segments where values are undefined.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Series {
    /// The legend label.
    pub label: String,
    /// The stroke colour, `#RRGGBB`.
    pub color: String,
    /// Connected runs of points `(x, y)`.
    pub segments: Vec<Vec<(f64, f64)>>,
}

impl Series {
    /// A series from optional points: a `None` (or non-finite) y breaks the line.
    pub fn from_optional(
        label: impl Into<String>,
        color: &str,
        points: impl IntoIterator<Item = (f64, Option<f64>)>,
    ) -> Self {
        let mut segments = vec![Vec::new()];
        for (x, y) in points {
            match y.filter(|y| y.is_finite() && x.is_finite()) {
                Some(y) => segments.last_mut().map_or((), |s| s.push((x, y))),
                None => {
                    if segments.last().is_some_and(|s| !s.is_empty()) {
                        segments.push(Vec::new());
                    }
                }
            }
        }
        segments.retain(|s| !s.is_empty());
        Series {
            label: label.into(),
            color: color.into(),
            segments,
        }
    }

    /// Every point of every segment.
    pub fn points(&self) -> impl Iterator<Item = &(f64, f64)> {
        self.segments.iter().flatten()
    }
}

/// A reference line (drawn dashed): horizontal at `y`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reference {
    /// The legend label.
    pub label: String,
    /// The colour, `#RRGGBB`.
    pub color: String,
    /// The value of y.
    pub y: f64,
}

/// A shaded time interval (drawn as a translucent band over the whole panel height):
/// `from` to `to` along x.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Band {
    /// The legend label.
    pub label: String,
    /// The fill colour, `#RRGGBB` (drawn translucent).
    pub color: String,
    /// Start along x.
    pub from: f64,
    /// End along x.
    pub to: f64,
}

/// A vertical reference line (drawn dashed) at `x`, with a dot at `(x, y)` when `y` is
/// given.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Marker {
    /// The legend label.
    pub label: String,
    /// The colour, `#RRGGBB`.
    pub color: String,
    /// The value of x.
    pub x: f64,
    /// Where along the line the dot goes (`None`: no dot).
    pub y: Option<f64>,
}

/// Opacity of a [`Band`]'s fill.
pub const BAND_OPACITY: f64 = 0.22;

/// One panel of a figure: its axes, their pixel mapping in the SVG, and its series.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Panel {
    /// The panel's title (empty: none).
    pub title: String,
    /// The x-axis description, with its unit.
    pub x_label: String,
    /// The y-axis description, with its unit.
    pub y_label: String,
    /// The x axis.
    pub x: Axis,
    /// The y axis.
    pub y: Axis,
    /// SVG pixel x of `x.lo` and of `x.hi`.
    pub pixel_x: (i32, i32),
    /// SVG pixel y of `y.lo` and of `y.hi`.
    pub pixel_y: (i32, i32),
    /// The data series, in drawing order.
    pub series: Vec<Series>,
    /// Horizontal reference lines.
    pub references: Vec<Reference>,
    /// Shaded intervals along x, drawn under everything else.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub bands: Vec<Band>,
    /// Vertical reference lines.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub markers: Vec<Marker>,
}

impl Panel {
    /// The SVG pixel of a data point (not rounded).
    pub fn to_pixel(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let fx = self.x.fraction(x);
        let fy = self.y.fraction(y);
        (
            f64::from(self.pixel_x.0) + fx * f64::from(self.pixel_x.1 - self.pixel_x.0),
            f64::from(self.pixel_y.0) + fy * f64::from(self.pixel_y.1 - self.pixel_y.0),
        )
    }

    /// The data point at an SVG pixel (the inverse of [`Panel::to_pixel`]).
    pub fn from_pixel(&self, (px, py): (f64, f64)) -> (f64, f64) {
        let fx = (px - f64::from(self.pixel_x.0)) / f64::from(self.pixel_x.1 - self.pixel_x.0);
        let fy = (py - f64::from(self.pixel_y.0)) / f64::from(self.pixel_y.1 - self.pixel_y.0);
        (self.x.at_fraction(fx), self.y.at_fraction(fy))
    }
}

/// A picture: the SVG document and what each panel shows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Figure {
    /// The SVG document (`<svg xmlns="http://www.w3.org/2000/svg" …>`).
    pub svg: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

/// Where a panel's legend goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegendAt {
    /// Upper right corner.
    UpperRight,
    /// Lower right corner.
    LowerRight,
    /// Upper left corner.
    UpperLeft,
    /// Lower left corner.
    LowerLeft,
}

impl LegendAt {
    fn plotters(self) -> SeriesLabelPosition {
        match self {
            LegendAt::UpperRight => SeriesLabelPosition::UpperRight,
            LegendAt::LowerRight => SeriesLabelPosition::LowerRight,
            LegendAt::UpperLeft => SeriesLabelPosition::UpperLeft,
            LegendAt::LowerLeft => SeriesLabelPosition::LowerLeft,
        }
    }
}

pub(crate) type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<Axis, Axis>>;

/// Builds a chart with the panel's axes, mesh and axis descriptions on `area`.
pub(crate) fn chart_on<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    x: Axis,
    y: Axis,
) -> Result<Chart<'a, 'b>> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .margin_right(24)
        .x_label_area_size(44)
        .y_label_area_size(78);
    if !title.is_empty() {
        builder.caption(title, (FONT, 17));
    }
    let mut chart = builder.build_cartesian_2d(x, y).map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(10)
        .y_labels(8)
        .max_light_lines(4)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .draw()
        .map_err(plot_error)?;
    Ok(chart)
}

/// The pixel mapping of a chart: pixels of `(x.lo, x.hi)` and `(y.lo, y.hi)`.
pub(crate) fn pixel_mapping(chart: &Chart, x: Axis, y: Axis) -> ((i32, i32), (i32, i32)) {
    let a = chart.backend_coord(&(x.lo, y.lo));
    let b = chart.backend_coord(&(x.hi, y.hi));
    ((a.0, b.0), (a.1, b.1))
}

/// Draws a line panel: bands (translucent, under the rest), references (dashed),
/// vertical markers (dashed), series (solid, 2 px) and the legend.
pub(crate) fn draw_line_panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    mut panel: Panel,
    legend: LegendAt,
) -> Result<Panel> {
    let mut chart = chart_on(
        area,
        &panel.title,
        &panel.x_label,
        &panel.y_label,
        panel.x,
        panel.y,
    )?;
    let (px, py) = pixel_mapping(&chart, panel.x, panel.y);
    panel.pixel_x = px;
    panel.pixel_y = py;
    let (x0, x1) = (panel.x.lo, panel.x.hi);
    let (y0, y1) = (panel.y.lo, panel.y.hi);
    for b in &panel.bands {
        let c = rgb(&b.color);
        let (from, to) = (b.from.max(x0), b.to.min(x1));
        let shown = from <= to;
        let rect =
            shown.then(|| Rectangle::new([(from, y0), (to, y1)], c.mix(BAND_OPACITY).filled()));
        chart
            .draw_series(rect)
            .map_err(plot_error)?
            .label(b.label.clone())
            .legend(move |(x, y)| {
                Rectangle::new(
                    [(x, y - 6), (x + 22, y + 6)],
                    c.mix(BAND_OPACITY * 2.0).filled(),
                )
            });
    }
    for r in &panel.references {
        let c = rgb(&r.color);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, r.y), (x1, r.y)],
                8,
                5,
                c.stroke_width(1),
            ))
            .map_err(plot_error)?
            .label(r.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(1)));
    }
    for m in &panel.markers {
        let c = rgb(&m.color);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(m.x, y0), (m.x, y1)],
                6,
                4,
                c.stroke_width(2),
            ))
            .map_err(plot_error)?
            .label(m.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x + 11, y - 7), (x + 11, y + 7)], c.stroke_width(2))
            });
        if let Some(y) = m.y {
            chart
                .draw_series(std::iter::once(Circle::new((m.x, y), 4, c.filled())))
                .map_err(plot_error)?;
        }
    }
    for s in &panel.series {
        let c = rgb(&s.color);
        let mut labelled = false;
        let segments: Vec<&Vec<(f64, f64)>> = s.segments.iter().collect();
        let empty = Vec::new();
        let all = if segments.is_empty() {
            vec![&empty]
        } else {
            segments
        };
        for seg in all {
            let drawn = chart
                .draw_series(LineSeries::new(seg.iter().copied(), c.stroke_width(2)))
                .map_err(plot_error)?;
            if !labelled {
                drawn.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(2))
                });
                labelled = true;
            }
        }
    }
    chart
        .configure_series_labels()
        .position(legend.plotters())
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(150, 150, 150))
        .label_font((FONT, 13))
        .margin(10)
        .draw()
        .map_err(plot_error)?;
    Ok(panel)
}

/// Renders panels stacked top to bottom into one SVG of `width × height` pixels.
pub(crate) fn render_stack(
    width: u32,
    height: u32,
    title: &str,
    panels: Vec<(Panel, LegendAt)>,
) -> Result<Figure> {
    let mut svg = String::new();
    let mut out = Vec::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut body = root.clone();
        for line in title.lines().filter(|l| !l.is_empty()) {
            body = body.titled(line, (FONT, 18)).map_err(plot_error)?;
        }
        let areas = body.split_evenly((panels.len().max(1), 1));
        for ((panel, legend), area) in panels.into_iter().zip(areas.iter()) {
            out.push(draw_line_panel(area, panel, legend)?);
        }
        root.present().map_err(plot_error)?;
    }
    Ok(Figure { svg, panels: out })
}

/// A number for titles and legends: 4 significant digits, trailing zeros dropped.
pub fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e6).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
            None => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Axis;

    /// Issue 15, item 5: `--y-range 1:1000` recursed forever (1-2-5 ticks too dense for
    /// the hint, and the fallback asked for the same 1-2-5 set again).
    #[test]
    fn log_ticks_end_for_every_range_and_hint() {
        for (lo, hi) in [
            (1.0, 1000.0),
            (1.0, 500.0),
            (2.0, 2000.0),
            (0.1, 100.0),
            (10.0, 10000.0),
            (1.0, 1.5),
            (1e-6, 1e9),
            (3.0, 3.0),
        ] {
            let axis = Axis::log(lo, hi);
            for max in 0..40 {
                for light in [false, true] {
                    let ticks = axis.log_ticks(max, light);
                    assert!(
                        ticks.len() <= max.max(2) || ticks.len() <= 2,
                        "{lo}:{hi} {max} {light}: {ticks:?}"
                    );
                    assert!(
                        ticks
                            .iter()
                            .all(|t| *t >= axis.lo * 0.999 && *t <= axis.hi * 1.001)
                    );
                }
            }
        }
    }
}
