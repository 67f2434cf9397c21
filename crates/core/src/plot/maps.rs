//! Heat maps: a grid of cells coloured by value (a wave field seen from above, a spectrum),
//! with their axes and colour bar.

use std::fmt::Write as _;

use super::{LEFT, TOP, W, escape, fmt_tick, header, ticks};

/// One cell of a [`Map`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pixel {
    /// Nothing there (outside what was observed): not drawn.
    Empty,
    /// Observed but without a value (e.g. hidden): drawn grey.
    Masked,
    Value(f64),
}

/// A square-celled map over `nx × ny` cells, row-major from (`x0`, `y0`) (the lower left
/// cell's lower left corner), cell size `cell` in both axes.
#[derive(Debug, Clone)]
pub struct Map<'a> {
    /// Caption above the map and the colour bar's label (with unit).
    pub caption: &'a str,
    pub unit: &'a str,
    pub x0: f64,
    pub y0: f64,
    pub cell: f64,
    pub nx: usize,
    pub ny: usize,
    pub pixels: &'a [Pixel],
    /// Points to mark (a black dot each), in the map's coordinates.
    pub marks: &'a [(f64, f64)],
}

/// Colour of `v` on a scale clipped to `±scale` (diverging blue–white–red) when `signed`, else
/// `[0, scale]` (white to dark blue); quantised to 21 levels so neighbouring cells merge.
fn map_colour(v: f64, scale: f64, signed: bool) -> (u8, u8, u8) {
    let levels = 10.0;
    let lerp = |a: f64, b: f64, f: f64| (a + (b - a) * f).round().clamp(0.0, 255.0) as u8;
    if signed {
        let f = ((v / scale).clamp(-1.0, 1.0) * levels).round() / levels;
        if f >= 0.0 {
            (
                lerp(255.0, 178.0, f),
                lerp(255.0, 24.0, f),
                lerp(255.0, 43.0, f),
            )
        } else {
            (
                lerp(255.0, 33.0, -f),
                lerp(255.0, 102.0, -f),
                lerp(255.0, 172.0, -f),
            )
        }
    } else {
        let f = ((v / scale).clamp(0.0, 1.0) * 2.0 * levels).round() / (2.0 * levels);
        (
            lerp(255.0, 8.0, f),
            lerp(255.0, 48.0, f),
            lerp(255.0, 107.0, f),
        )
    }
}

/// Maps side by side with equal scales, each with its colour bar (clipped at the 99th
/// percentile of |value|; signed when any value is negative) and its own axes.
pub fn maps(title: &str, xlabel: &str, ylabel: &str, maps: &[Map]) -> String {
    let n = maps.len().max(1) as f64;
    let side = ((W - 20.0) / n - LEFT - 10.0).min(560.0);
    let height = TOP + 20.0 + side + 45.0 + BAR_H + 30.0;
    let mut svg = header(title, height);
    for (i, m) in maps.iter().enumerate() {
        let (w, h) = (m.nx as f64 * m.cell, m.ny as f64 * m.cell);
        let at = Place {
            left: 10.0 + i as f64 * (W - 20.0) / n + LEFT,
            top: TOP + 20.0,
            side,
            k: side / w.max(h).max(1e-12),
            x0: m.x0,
            y0: m.y0,
        };
        let (scale, signed) = colour_scale(m);
        let _ = writeln!(
            svg,
            r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">{}</text>"##,
            at.left + 0.5 * side,
            at.top - 6.0,
            escape(m.caption)
        );
        let _ = writeln!(
            svg,
            r##"<rect x="{:.1}" y="{:.1}" width="{side:.1}" height="{side:.1}" fill="none" stroke="black"/>"##,
            at.left, at.top
        );
        cells(&mut svg, m, &at, scale, signed);
        for &(x, y) in m.marks {
            let _ = writeln!(
                svg,
                r##"<circle cx="{:.1}" cy="{:.1}" r="3.5" fill="black"/>"##,
                at.px(x),
                at.py(y)
            );
        }
        map_axes(&mut svg, &at, xlabel, ylabel);
        colour_bar(&mut svg, m, &at, scale, signed);
    }
    svg.push_str("</svg>\n");
    svg
}

/// The colour bar's height (px).
const BAR_H: f64 = 12.0;

/// Where one map goes: its square's top left corner and side (px), pixels per metre, and the
/// map's origin (m).
struct Place {
    left: f64,
    top: f64,
    side: f64,
    k: f64,
    x0: f64,
    y0: f64,
}

impl Place {
    fn px(&self, x: f64) -> f64 {
        self.left + (x - self.x0) * self.k
    }

    fn py(&self, y: f64) -> f64 {
        self.top + self.side - (y - self.y0) * self.k
    }
}

/// A map's colour scale: the 99th percentile of |value| (1 when there is none), and whether
/// any value is negative.
fn colour_scale(m: &Map) -> (f64, bool) {
    let mut mags: Vec<f64> = m
        .pixels
        .iter()
        .filter_map(|p| match p {
            Pixel::Value(v) if v.is_finite() => Some(v.abs()),
            _ => None,
        })
        .collect();
    mags.sort_by(f64::total_cmp);
    let scale = mags
        .get(((mags.len() as f64 * 0.99) as usize).min(mags.len().saturating_sub(1)))
        .copied()
        .filter(|s| *s > 0.0)
        .unwrap_or(1.0);
    let signed = m
        .pixels
        .iter()
        .any(|p| matches!(p, Pixel::Value(v) if *v < 0.0));
    (scale, signed)
}

/// A map's cells, a run of equal colour per rect (masked ones grey, empty ones left out).
fn cells(svg: &mut String, m: &Map, at: &Place, scale: f64, signed: bool) {
    let colour = |p: &Pixel| match p {
        Pixel::Empty => None,
        Pixel::Masked => Some((170, 170, 170)),
        Pixel::Value(v) if v.is_finite() => Some(map_colour(*v, scale, signed)),
        Pixel::Value(_) => None,
    };
    for row in 0..m.ny {
        let cells = &m.pixels[row * m.nx..((row + 1) * m.nx).min(m.pixels.len())];
        let mut c = 0;
        while c < cells.len() {
            let col = colour(&cells[c]);
            let start = c;
            while c < cells.len() && colour(&cells[c]) == col {
                c += 1;
            }
            if let Some((r, g, b)) = col {
                let x = at.px(m.x0 + start as f64 * m.cell);
                let y = at.py(m.y0 + (row + 1) as f64 * m.cell);
                let _ = writeln!(
                    svg,
                    r##"<rect x="{x:.1}" y="{y:.1}" width="{:.2}" height="{:.2}" fill="#{r:02x}{g:02x}{b:02x}"/>"##,
                    (c - start) as f64 * m.cell * at.k + 0.3,
                    m.cell * at.k + 0.3
                );
            }
        }
    }
}

/// A map's axes: ticks along the bottom and the left, and their labels.
fn map_axes(svg: &mut String, at: &Place, xlabel: &str, ylabel: &str) {
    let (left, top, side) = (at.left, at.top, at.side);
    for t in ticks(at.x0, at.x0 + side / at.k, 4) {
        let _ = writeln!(
            svg,
            r##"<line x1="{0:.1}" y1="{1:.1}" x2="{0:.1}" y2="{2:.1}" stroke="black"/><text x="{0:.1}" y="{3:.1}" font-size="10" text-anchor="middle">{4}</text>"##,
            at.px(t),
            top + side,
            top + side + 4.0,
            top + side + 15.0,
            fmt_tick(t)
        );
    }
    for t in ticks(at.y0, at.y0 + side / at.k, 4) {
        let _ = writeln!(
            svg,
            r##"<line x1="{0:.1}" y1="{1:.1}" x2="{2:.1}" y2="{1:.1}" stroke="black"/><text x="{3:.1}" y="{4:.1}" font-size="10" text-anchor="end">{5}</text>"##,
            left - 4.0,
            at.py(t),
            left,
            left - 6.0,
            at.py(t) + 3.5,
            fmt_tick(t)
        );
    }
    let _ = writeln!(
        svg,
        r##"<text x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle">{}</text>"##,
        left + 0.5 * side,
        top + side + 30.0,
        escape(xlabel)
    );
    let _ = writeln!(
        svg,
        r##"<text transform="translate({:.1},{:.1}) rotate(-90)" font-size="11" text-anchor="middle">{}</text>"##,
        left - 45.0,
        top + 0.5 * side,
        escape(ylabel)
    );
}

/// A map's colour bar: 21 steps from −scale (or 0) to scale, the unit, and grey for the
/// hidden cells when there are any.
fn colour_bar(svg: &mut String, m: &Map, at: &Place, scale: f64, signed: bool) {
    let (left, side) = (at.left, at.side);
    let by = at.top + side + 40.0;
    let steps = 21;
    let bw = 0.6 * side / steps as f64;
    for j in 0..steps {
        let f = j as f64 / (steps - 1) as f64;
        let v = if signed {
            scale * (2.0 * f - 1.0)
        } else {
            scale * f
        };
        let (r, g, b) = map_colour(v, scale, signed);
        let _ = writeln!(
            svg,
            r##"<rect x="{:.1}" y="{by:.1}" width="{:.2}" height="{BAR_H}" fill="#{r:02x}{g:02x}{b:02x}" stroke="none"/>"##,
            left + j as f64 * bw,
            bw + 0.3
        );
    }
    let lo = if signed { -scale } else { 0.0 };
    let _ = writeln!(
        svg,
        r##"<text x="{left:.1}" y="{:.1}" font-size="10">{}</text><text x="{:.1}" y="{:.1}" font-size="10" text-anchor="end">{}</text><text x="{:.1}" y="{:.1}" font-size="10">{}</text>"##,
        by + BAR_H + 11.0,
        fmt_tick(lo),
        left + steps as f64 * bw,
        by + BAR_H + 11.0,
        fmt_tick(scale),
        left + steps as f64 * bw + 8.0,
        by + BAR_H - 2.0,
        escape(m.unit)
    );
    if m.pixels.contains(&Pixel::Masked) {
        let gx = left + 0.8 * side;
        let _ = writeln!(
            svg,
            r##"<rect x="{gx:.1}" y="{by:.1}" width="12" height="{BAR_H}" fill="#aaaaaa"/><text x="{:.1}" y="{:.1}" font-size="10">hidden</text>"##,
            gx + 16.0,
            by + BAR_H - 2.0
        );
    }
}
