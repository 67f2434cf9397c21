//! Plots as plain SVG: stacked time-history panels and x–y tracks, with axes, ticks and
//! labels; [`charts`] adds shaded bands (mean ± kσ), log-scale axes (PDF tails on y, training
//! set sizes on x), a caption per panel and per-panel x axes. No fonts or system libraries needed; the files open in any
//! browser and render on GitHub. Knows nothing of ships: callers pass named series.

use std::fmt::Write as _;

mod maps;
pub use maps::{Map, Pixel, maps};

/// One line of a panel.
#[derive(Debug, Clone)]
pub struct Series<'a> {
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
    /// CSS colour.
    pub color: &'a str,
}

/// One panel: a y label (with unit) and its lines.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    pub ylabel: &'a str,
    pub series: Vec<Series<'a>>,
}

const W: f64 = 900.0;
const PANEL_H: f64 = 150.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 20.0;
/// The plot's width inside the margins.
const PW: f64 = W - LEFT - RIGHT;
const TOP: f64 = 40.0;
const GAP: f64 = 30.0;

/// "Nice" tick positions covering `[lo, hi]`.
fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-12);
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() * step;
    let mut v = Vec::new();
    let mut x = start;
    while x <= hi + 1e-9 * span {
        v.push(if x.abs() < 1e-12 * span { 0.0 } else { x });
        x += step;
    }
    v
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 1.0, hi + 1.0);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 || v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    }
}

/// How a panel's axis maps values (the y axis, or the x axis with [`Chart::xscale`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum YScale {
    /// Values as they are.
    #[default]
    Linear,
    /// log10 of the values; values ≤ 0 are left out (their lines break there), ticks at
    /// decades (1-2-5 within less than two decades).
    Log10,
}

/// A shaded band between `lo` and `hi` at each `x` (e.g. mean ± 5σ); it breaks where a value is
/// not finite.
#[derive(Debug, Clone)]
pub struct Band<'a> {
    pub label: &'a str,
    pub x: &'a [f64],
    pub lo: &'a [f64],
    pub hi: &'a [f64],
    /// CSS colour (drawn at 25 % opacity).
    pub color: &'a str,
}

/// One panel of [`charts`]: a [`Panel`] plus bands, a y scale, an x label and a caption.
#[derive(Debug, Clone, Default)]
pub struct Chart<'a> {
    /// y label with unit.
    pub ylabel: &'a str,
    /// x label with unit (with [`XAxis::Shared`] only the last panel's is drawn).
    pub xlabel: &'a str,
    /// Caption at the top left inside the panel (e.g. which voyage); empty for none.
    pub note: &'a str,
    /// Bands, drawn under the lines.
    pub bands: Vec<Band<'a>>,
    pub series: Vec<Series<'a>>,
    pub yscale: YScale,
    /// How the x axis maps values; default linear.
    pub xscale: YScale,
}

impl<'a> From<Panel<'a>> for Chart<'a> {
    fn from(p: Panel<'a>) -> Self {
        Chart {
            ylabel: p.ylabel,
            series: p.series,
            ..Chart::default()
        }
    }
}

/// Whether the panels of [`charts`] share one x range (time histories) or each has its own
/// (one distribution per panel).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum XAxis {
    Shared,
    PerPanel,
}

/// Tick positions (in log10 units) covering `[lo, hi]` (log10 units): decades, or 1-2-5 steps
/// when the range spans less than two decades.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (lo.ceil() as i64, hi.floor() as i64);
    if b - a >= 2 {
        let every = ((b - a) / 8 + 1).max(1);
        return (a..=b)
            .filter(|d| (d - a) % every == 0)
            .map(|d| d as f64)
            .collect();
    }
    let mut v = Vec::new();
    for d in (lo.floor() as i64)..=(hi.ceil() as i64) {
        for m in [1.0f64, 2.0, 5.0] {
            let t = d as f64 + m.log10();
            if t >= lo - 1e-12 && t <= hi + 1e-12 {
                v.push(t);
            }
        }
    }
    v
}

impl YScale {
    /// Tick positions (plotted units) over the plotted range `r`, about `target` of them on a
    /// linear axis, with their labels.
    fn ticks(self, r: (f64, f64), target: usize) -> Vec<(f64, String)> {
        match self {
            YScale::Linear => ticks(r.0, r.1, target)
                .into_iter()
                .map(|t| (t, fmt_tick(t)))
                .collect(),
            YScale::Log10 => log_ticks(r.0, r.1)
                .into_iter()
                .map(|t| (t, fmt_log_tick(t)))
                .collect(),
        }
    }
}

/// Label of a log-axis tick at log10 value `t`: plain between 0.01 and 1000, else `2e-5`.
fn fmt_log_tick(t: f64) -> String {
    let d = (t + 1e-9).floor();
    let m = 10f64.powf(t - d).round();
    if (-2.0..=3.0).contains(&d) {
        fmt_tick(m * 10f64.powi(d as i32))
    } else {
        format!("{m:.0}e{d:.0}")
    }
}

/// Where one set of axes sits and how it maps data.
struct Frame<'a> {
    y0: f64,
    h: f64,
    xlabel: Option<&'a str>,
    ylabel: &'a str,
    note: &'a str,
    /// x range in plotted units (log10 of x for [`YScale::Log10`]).
    xr: (f64, f64),
    xscale: YScale,
    /// y range in plotted units (log10 of y for [`YScale::Log10`]).
    yr: (f64, f64),
    yscale: YScale,
}

/// A y value in plotted units: NaN where the scale cannot show it.
fn to_plot(y: f64, scale: YScale) -> f64 {
    match scale {
        YScale::Linear => y,
        YScale::Log10 if y > 0.0 => y.log10(),
        YScale::Log10 => f64::NAN,
    }
}

/// The y range of lines and bands in plotted units.
fn y_range(series: &[Series], bands: &[Band], scale: YScale) -> (f64, f64) {
    range(
        series
            .iter()
            .flat_map(|s| s.y.iter())
            .chain(bands.iter().flat_map(|b| b.lo.iter().chain(b.hi)))
            .map(|&y| to_plot(y, scale)),
    )
}

/// The x range of lines and bands in plotted units, without `range`'s padding.
fn x_range_tight<'a>(series: impl Iterator<Item = &'a f64>, scale: YScale) -> (f64, f64) {
    let xr = range(series.map(|&x| to_plot(x, scale)));
    (
        xr.0 + 0.05 / 1.1 * (xr.1 - xr.0),
        xr.1 - 0.05 / 1.1 * (xr.1 - xr.0),
    )
}

/// Draws one set of axes with its bands and lines.
fn axes(svg: &mut String, f: &Frame, series: &[Series], bands: &[Band]) {
    frame_and_labels(svg, f);
    for b in bands {
        band(svg, f, b);
    }
    for s in series {
        line(svg, f, s);
    }
    if series.len() > 1
        || series.iter().any(|s| !s.label.is_empty())
        || bands.iter().any(|b| !b.label.is_empty())
    {
        legend(svg, f, series, bands);
    }
}

impl Frame<'_> {
    /// The pixel of a data x.
    fn px(&self, x: f64) -> f64 {
        self.pxp(to_plot(x, self.xscale))
    }

    /// The pixel of an x in plotted units (a tick's).
    fn pxp(&self, x: f64) -> f64 {
        LEFT + (x - self.xr.0) / (self.xr.1 - self.xr.0) * PW
    }

    /// The pixel of a y in plotted units.
    fn py(&self, y: f64) -> f64 {
        self.y0 + self.h - (y - self.yr.0) / (self.yr.1 - self.yr.0) * self.h
    }
}

/// The frame's box, grid and tick labels, its axis labels and its note.
fn frame_and_labels(svg: &mut String, f: &Frame) {
    let (y0, h, pw) = (f.y0, f.h, PW);
    let _ = writeln!(
        svg,
        r##"<rect x="{LEFT}" y="{y0}" width="{pw}" height="{h}" fill="none" stroke="#444"/>"##
    );
    for (t, label) in f.xscale.ticks(f.xr, 8) {
        let x = f.pxp(t);
        let _ = writeln!(
            svg,
            r##"<line x1="{x:.1}" y1="{y0}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" font-size="11" text-anchor="middle">{}</text>"##,
            y0 + h,
            y0 + h + 14.0,
            label
        );
    }
    for (t, label) in f.yscale.ticks(f.yr, 4) {
        let y = f.py(t);
        let _ = writeln!(
            svg,
            r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end">{label}</text>"##,
            LEFT + pw,
            LEFT - 5.0,
            y + 4.0,
        );
    }
    let _ = writeln!(
        svg,
        r##"<text x="16" y="{:.1}" font-size="12" text-anchor="middle" transform="rotate(-90 16 {:.1})">{}</text>"##,
        y0 + h / 2.0,
        y0 + h / 2.0,
        escape(f.ylabel)
    );
    if let Some(xl) = f.xlabel {
        let _ = writeln!(
            svg,
            r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">{}</text>"##,
            LEFT + pw / 2.0,
            y0 + h + 28.0,
            escape(xl)
        );
    }
    if !f.note.is_empty() {
        let _ = writeln!(
            svg,
            r##"<text x="{:.1}" y="{:.1}" font-size="11" fill="#333">{}</text>"##,
            LEFT + 6.0,
            y0 + 14.0,
            escape(f.note)
        );
    }
}

/// A band: one polygon per run of finite points, along hi and back along lo.
fn band(svg: &mut String, f: &Frame, b: &Band) {
    let n = b.x.len().min(b.lo.len()).min(b.hi.len());
    let ok = |j: usize| {
        to_plot(b.x[j], f.xscale).is_finite()
            && to_plot(b.lo[j], f.yscale).is_finite()
            && to_plot(b.hi[j], f.yscale).is_finite()
    };
    let mut i = 0;
    while i < n {
        if !ok(i) {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < n && ok(j) {
            j += 1;
        }
        let mut pts = String::new();
        for k in i..j {
            let _ = write!(
                pts,
                "{:.1},{:.1} ",
                f.px(b.x[k]),
                f.py(to_plot(b.hi[k], f.yscale))
            );
        }
        for k in (i..j).rev() {
            let _ = write!(
                pts,
                "{:.1},{:.1} ",
                f.px(b.x[k]),
                f.py(to_plot(b.lo[k], f.yscale))
            );
        }
        let _ = writeln!(
            svg,
            r##"<polygon points="{pts}" fill="{}" fill-opacity="0.25" stroke="none"/>"##,
            b.color
        );
        i = j;
    }
}

/// A line: one polyline per run of finite points, so a gap stays a gap.
fn line(svg: &mut String, f: &Frame, s: &Series) {
    let mut pts = String::new();
    let mut flush = |pts: &mut String| {
        if !pts.is_empty() {
            let _ = writeln!(
                svg,
                r##"<polyline points="{pts}" fill="none" stroke="{}" stroke-width="1.3"/>"##,
                s.color
            );
            pts.clear();
        }
    };
    for (&x, &y) in s.x.iter().zip(s.y) {
        let y = to_plot(y, f.yscale);
        if to_plot(x, f.xscale).is_finite() && y.is_finite() {
            let _ = write!(pts, "{:.1},{:.1} ", f.px(x), f.py(y));
        } else {
            flush(&mut pts);
        }
    }
    flush(&mut pts);
}

/// The legend, top right: every line, and the bands with a label (e.g. not one quantile range
/// per line).
fn legend(svg: &mut String, f: &Frame, series: &[Series], bands: &[Band]) {
    let lx = W - RIGHT - 150.0;
    let y0 = f.y0;
    let count = series.len() + bands.iter().filter(|b| !b.label.is_empty()).count();
    let _ = writeln!(
        svg,
        r##"<rect x="{:.1}" y="{:.1}" width="146" height="{:.1}" fill="white" fill-opacity="0.8"/>"##,
        lx - 4.0,
        y0 + 3.0,
        14.0 * count as f64 + 2.0
    );
    let entries = series.iter().map(|s| (s.label, s.color, false)).chain(
        bands
            .iter()
            .filter(|b| !b.label.is_empty())
            .map(|b| (b.label, b.color, true)),
    );
    for (i, (label, color, band)) in entries.enumerate() {
        let ly = y0 + 14.0 + 14.0 * i as f64;
        if band {
            let _ = writeln!(
                svg,
                r##"<rect x="{lx:.1}" y="{:.1}" width="18" height="8" fill="{color}" fill-opacity="0.25"/>"##,
                ly - 8.0
            );
        } else {
            let _ = writeln!(
                svg,
                r##"<line x1="{lx:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{color}" stroke-width="2"/>"##,
                ly - 4.0,
                lx + 18.0,
                ly - 4.0,
            );
        }
        let _ = writeln!(
            svg,
            r##"<text x="{:.1}" y="{ly:.1}" font-size="11">{}</text>"##,
            lx + 22.0,
            escape(label)
        );
    }
}

/// Stacked time-history panels sharing the x axis.
pub fn panels(title: &str, xlabel: &str, panels: &[Panel]) -> String {
    let charts_: Vec<Chart> = panels
        .iter()
        .map(|p| Chart {
            xlabel,
            ..Chart::from(p.clone())
        })
        .collect();
    charts(title, XAxis::Shared, &charts_)
}

/// Stacked panels with bands, log or linear y, captions; the x axis shared or per panel.
pub fn charts(title: &str, xaxis: XAxis, charts: &[Chart]) -> String {
    let gap = match xaxis {
        XAxis::Shared => GAP,
        XAxis::PerPanel => GAP + 20.0,
    };
    let n = charts.len().max(1) as f64;
    let height = TOP + n * (PANEL_H + gap) + 20.0;
    let mut svg = header(title, height);
    let xs = |c: &'_ Chart<'_>| -> Vec<f64> {
        c.series
            .iter()
            .flat_map(|s| s.x.iter().copied())
            .chain(c.bands.iter().flat_map(|b| b.x.iter().copied()))
            .collect()
    };
    // A shared x axis takes the first panel's scale.
    let xscale0 = charts.first().map_or(YScale::Linear, |c| c.xscale);
    let shared = x_range_tight(
        charts.iter().flat_map(xs).collect::<Vec<_>>().iter(),
        xscale0,
    );
    for (i, c) in charts.iter().enumerate() {
        let last = i + 1 == charts.len();
        let (xr, xlabel, xscale) = match xaxis {
            XAxis::Shared => (shared, last.then_some(c.xlabel), xscale0),
            XAxis::PerPanel => (
                x_range_tight(xs(c).iter(), c.xscale),
                Some(c.xlabel),
                c.xscale,
            ),
        };
        let frame = Frame {
            y0: TOP + i as f64 * (PANEL_H + gap),
            h: PANEL_H,
            xlabel,
            ylabel: c.ylabel,
            note: c.note,
            xr,
            xscale,
            yr: y_range(&c.series, &c.bands, c.yscale),
            yscale: c.yscale,
        };
        axes(&mut svg, &frame, &c.series, &c.bands);
    }
    svg.push_str("</svg>\n");
    svg
}

/// An x–y track with equal scales.
pub fn track(title: &str, xlabel: &str, ylabel: &str, series: &[Series]) -> String {
    let xr = range(series.iter().flat_map(|s| s.x.iter().copied()));
    let yr = range(series.iter().flat_map(|s| s.y.iter().copied()));
    let pw = W - LEFT - RIGHT;
    // Equal scale: the plot height follows the data's aspect ratio, within limits.
    let mut h = pw * (yr.1 - yr.0) / (xr.1 - xr.0);
    let mut yr = yr;
    let mut xr = xr;
    if h > 700.0 {
        h = 700.0;
        let xs = (yr.1 - yr.0) * pw / h;
        let c = 0.5 * (xr.0 + xr.1);
        xr = (c - xs / 2.0, c + xs / 2.0);
    } else if h < 200.0 {
        h = 200.0;
        let ys = (xr.1 - xr.0) * h / pw;
        let c = 0.5 * (yr.0 + yr.1);
        yr = (c - ys / 2.0, c + ys / 2.0);
    }
    let mut svg = header(title, TOP + h + 50.0);
    let frame = Frame {
        y0: TOP,
        h,
        xlabel: Some(xlabel),
        ylabel,
        note: "",
        xr,
        xscale: YScale::Linear,
        yr,
        yscale: YScale::Linear,
    };
    axes(&mut svg, &frame, series, &[]);
    svg.push_str("</svg>\n");
    svg
}

/// One cell of a [`Grid`]: its text and CSS fill.
#[derive(Debug, Clone, PartialEq)]
pub struct GridCell {
    pub text: String,
    pub fill: &'static str,
}

/// A table of coloured cells (`rows × cols`, row-major; `None` a cell with nothing in it,
/// drawn grey) under a caption, rows and columns labelled.
#[derive(Debug, Clone)]
pub struct Grid<'a> {
    pub caption: &'a str,
    pub rows: &'a [String],
    pub cols: &'a [String],
    pub cells: &'a [Option<GridCell>],
}

/// Grids stacked top to bottom (e.g. one verdict per cell of a sweep, one grid per lead time),
/// with one legend of `(fill, meaning)` under the title.
pub fn grids(title: &str, legend: &[(&str, &str)], grids: &[Grid]) -> String {
    let row_label = 150.0;
    let (cell_h, col_label) = (18.0, 34.0);
    let heights: Vec<f64> = grids
        .iter()
        .map(|g| 20.0 + col_label + g.rows.len() as f64 * cell_h + 16.0)
        .collect();
    let height = TOP + 24.0 + heights.iter().sum::<f64>() + 10.0;
    let mut svg = header(title, height);
    let mut x = 10.0;
    for (fill, text) in legend {
        let _ = writeln!(
            svg,
            r##"<rect x="{x:.1}" y="{:.1}" width="14" height="12" fill="{fill}" stroke="#888"/><text x="{:.1}" y="{:.1}" font-size="11">{}</text>"##,
            TOP - 6.0,
            x + 18.0,
            TOP + 4.0,
            escape(text)
        );
        x += 26.0 + 6.5 * text.chars().count() as f64;
    }
    let mut top = TOP + 24.0;
    for (g, h) in grids.iter().zip(&heights) {
        let ncols = g.cols.len().max(1) as f64;
        let cell_w = (W - 10.0 - row_label - RIGHT) / ncols;
        let _ = writeln!(
            svg,
            r##"<text x="10" y="{:.1}" font-size="13">{}</text>"##,
            top + 14.0,
            escape(g.caption)
        );
        let grid_top = top + 20.0 + col_label;
        for (j, c) in g.cols.iter().enumerate() {
            let cx = 10.0 + row_label + (j as f64 + 0.5) * cell_w;
            // Two lines: the label's halves at its first space (e.g. "135°" over "20 kn").
            let (a, b) = c.split_once(' ').unwrap_or((c.as_str(), ""));
            for (line, text) in [(0.0, a), (1.0, b)] {
                let _ = writeln!(
                    svg,
                    r##"<text x="{cx:.1}" y="{:.1}" font-size="10" text-anchor="middle">{}</text>"##,
                    grid_top - col_label + 12.0 + 12.0 * line,
                    escape(text)
                );
            }
        }
        for (i, r) in g.rows.iter().enumerate() {
            let y = grid_top + i as f64 * cell_h;
            let _ = writeln!(
                svg,
                r##"<text x="{:.1}" y="{:.1}" font-size="10" text-anchor="end">{}</text>"##,
                10.0 + row_label - 6.0,
                y + cell_h - 5.0,
                escape(r)
            );
            for j in 0..g.cols.len() {
                let cx = 10.0 + row_label + j as f64 * cell_w;
                let cell = g.cells.get(i * g.cols.len() + j).and_then(|c| c.as_ref());
                let (fill, text) = cell.map_or(("#e0e0e0", ""), |c| (c.fill, c.text.as_str()));
                let _ = writeln!(
                    svg,
                    r##"<rect x="{cx:.1}" y="{y:.1}" width="{cell_w:.1}" height="{cell_h:.1}" fill="{fill}" stroke="white"/><text x="{:.1}" y="{:.1}" font-size="9" text-anchor="middle">{}</text>"##,
                    cx + 0.5 * cell_w,
                    y + cell_h - 5.0,
                    escape(text)
                );
            }
        }
        top += h;
    }
    svg.push_str("</svg>\n");
    svg
}

fn header(title: &str, height: f64) -> String {
    format!(
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{height:.0}" viewBox="0 0 {W} {height:.0}" font-family="sans-serif">
<rect width="100%" height="100%" fill="white"/>
<text x="{:.1}" y="22" font-size="15" text-anchor="middle">{}</text>
"##,
        W / 2.0,
        escape(title)
    )
}

#[cfg(test)]
mod tests;
