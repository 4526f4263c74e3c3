//! PNG figures: line charts, particle maps, velocity vectors and heat maps.
//!
//! Drawn with plotters' bitmap backend only. Text is DejaVu Sans (the `dejavu` crate embeds
//! the TrueType file), rasterised with anti-aliasing by `ab_glyph`, so figures need no system
//! font and no font feature of plotters, and labels can use Greek letters and super- and
//! subscripts (`σ`, `τ_xy`, `ρ0`, `m²`).

use std::path::Path;

use anyhow::{anyhow, ensure, Result};
use plotters::prelude::*;

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing: {e}")
}

/// Colours of successive series.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// Height of a text line at `scale` 1, in pixels (the line's box; `scale` multiplies it).
pub const LINE: i32 = 13;

fn font() -> Result<&'static ab_glyph::FontRef<'static>> {
    static FONT: std::sync::OnceLock<Option<ab_glyph::FontRef<'static>>> = std::sync::OnceLock::new();
    FONT.get_or_init(|| ab_glyph::FontRef::try_from_slice(dejavu::sans::regular()).ok())
        .as_ref()
        .ok_or_else(|| anyhow!("drawing: the embedded DejaVu Sans font does not parse"))
}

/// Lays `s` out on one line at `scale` and returns its advance width; with `put`, calls
/// `put(dx, dy, coverage)` for every pixel of the glyphs, `(dx, dy)` relative to the top-left
/// corner of the line's box (`LINE · scale` high). Without it no glyph is rasterised.
fn layout(s: &str, scale: i32, mut put: Option<&mut dyn FnMut(i32, i32, f32)>) -> Result<i32> {
    use ab_glyph::{Font, ScaleFont};
    let f = font()?;
    // the pixel size whose ascent + descent fill the line box
    let unscaled = f.as_scaled(1.0);
    let px = (LINE * scale) as f32 / (unscaled.ascent() - unscaled.descent());
    let sf = f.as_scaled(px);
    let (mut pen, mut prev) = (0.0f32, None);
    for ch in s.chars() {
        let id = sf.glyph_id(ch);
        if let Some(p) = prev {
            pen += sf.kern(p, id);
        }
        if let Some(put) = put.as_mut() {
            let g = id.with_scale_and_position(px, ab_glyph::point(pen, sf.ascent()));
            if let Some(o) = f.outline_glyph(g) {
                let bb = o.px_bounds();
                o.draw(|gx, gy, c| put(bb.min.x as i32 + gx as i32, bb.min.y as i32 + gy as i32, c));
            }
        }
        pen += sf.h_advance(id);
        prev = Some(id);
    }
    Ok(pen.ceil() as i32)
}

/// Draws `text` with the top-left corner of its line box at `(x, y)`, `LINE · scale` pixels
/// high; `vertical` draws it rotated by 90° (reading bottom to top, `(x, y)` its bottom-left).
pub fn text(
    area: &Area,
    s: &str,
    x: i32,
    y: i32,
    scale: i32,
    color: &RGBColor,
    vertical: bool,
) -> Result<()> {
    let mut failed = None;
    layout(s, scale, Some(&mut |dx, dy, c| {
        if c <= 0.0 || failed.is_some() {
            return;
        }
        let (px, py) = if vertical { (x + dy, y - dx) } else { (x + dx, y + dy) };
        let paint = color.mix(f64::from(c.min(1.0)));
        if let Err(e) = area.draw_pixel((px, py), &paint) {
            failed = Some(err(e));
        }
    }))?;
    failed.map_or(Ok(()), Err)
}

/// Width in pixels of `s` at `scale`.
pub fn text_width(s: &str, scale: i32) -> i32 {
    layout(s, scale, None).unwrap_or(0)
}

/// "Nice" tick positions covering `[lo, hi]`.
pub fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(hi > lo) || !lo.is_finite() || !hi.is_finite() {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

fn label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
        s
    } else {
        format!("{v:.0e}")
    }
}

/// A plot frame: pixel rectangle and data ranges, optionally log10 axes.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// Left, top, right, bottom (pixels).
    pub px: (i32, i32, i32, i32),
    /// x range (data units; log10 of them on a log axis).
    pub x: (f64, f64),
    /// y range.
    pub y: (f64, f64),
    /// log10 x axis.
    pub log_x: bool,
    /// log10 y axis.
    pub log_y: bool,
}

impl Frame {
    /// Pixel of a data point.
    pub fn at(&self, x: f64, y: f64) -> (i32, i32) {
        let x = if self.log_x { x.log10() } else { x };
        let y = if self.log_y { y.log10() } else { y };
        let (l, t, r, b) = self.px;
        let fx = (x - self.x.0) / (self.x.1 - self.x.0);
        let fy = (y - self.y.0) / (self.y.1 - self.y.0);
        (
            (l as f64 + fx * (r - l) as f64).round() as i32,
            (b as f64 - fy * (b - t) as f64).round() as i32,
        )
    }

    /// Draws the box, ticks, tick labels, axis labels and title.
    pub fn draw(&self, area: &Area, title: &str, xlabel: &str, ylabel: &str) -> Result<()> {
        let (l, t, r, b) = self.px;
        let black = RGBColor(0, 0, 0);
        let grey = RGBColor(220, 220, 220);
        let xt: Vec<f64> = if self.log_x {
            (self.x.0.ceil() as i32..=self.x.1.floor() as i32)
                .map(f64::from)
                .collect()
        } else {
            ticks(self.x.0, self.x.1, 6)
        };
        let yt: Vec<f64> = if self.log_y {
            (self.y.0.ceil() as i32..=self.y.1.floor() as i32)
                .map(f64::from)
                .collect()
        } else {
            ticks(self.y.0, self.y.1, 6)
        };
        let tx = |v: f64| {
            let f = (v - self.x.0) / (self.x.1 - self.x.0);
            (l as f64 + f * (r - l) as f64).round() as i32
        };
        let ty = |v: f64| {
            let f = (v - self.y.0) / (self.y.1 - self.y.0);
            (b as f64 - f * (b - t) as f64).round() as i32
        };
        for &v in &xt {
            let x = tx(v);
            area.draw(&PathElement::new(vec![(x, t), (x, b)], grey))
                .map_err(err)?;
            let s = if self.log_x {
                format!("1e{}", v as i32)
            } else {
                label(v)
            };
            text(area, &s, x - text_width(&s, 1) / 2, b + 6, 1, &black, false)?;
        }
        for &v in &yt {
            let y = ty(v);
            area.draw(&PathElement::new(vec![(l, y), (r, y)], grey))
                .map_err(err)?;
            let s = if self.log_y {
                format!("1e{}", v as i32)
            } else {
                label(v)
            };
            text(area, &s, l - 6 - text_width(&s, 1), y - LINE / 2, 1, &black, false)?;
        }
        area.draw(&Rectangle::new([(l, t), (r, b)], black))
            .map_err(err)?;
        text(
            area,
            title,
            (l + r) / 2 - text_width(title, 2) / 2,
            8,
            2,
            &black,
            false,
        )?;
        text(
            area,
            xlabel,
            (l + r) / 2 - text_width(xlabel, 1) / 2,
            b + 22,
            1,
            &black,
            false,
        )?;
        text(
            area,
            ylabel,
            8,
            (t + b) / 2 + text_width(ylabel, 1) / 2,
            1,
            &black,
            true,
        )?;
        Ok(())
    }
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// Polyline.
    Line,
    /// Filled circles.
    Dots,
    /// Polyline with circles.
    LineDots,
}

/// A series of a line chart.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points (NaN points are skipped).
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub mark: Mark,
    /// Colour.
    pub color: RGBColor,
}

fn range(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals {
        let v = if log { v.log10() } else { v };
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if log {
        return (
            lo.floor().min(hi.ceil() - 1.0),
            hi.ceil().max(lo.floor() + 1.0),
        );
    }
    if hi - lo < 1e-300 {
        return (lo - 1.0, hi + 1.0);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// An x–y chart of several series with a legend, written as PNG.
pub fn line_chart(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
    log: (bool, bool),
) -> Result<()> {
    let (w, h) = (1000u32, 600u32);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let ok = |v: f64, lg: bool| v.is_finite() && (!lg || v > 0.0);
    let pts = || {
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| ok(p.0, log.0) && ok(p.1, log.1))
    };
    let frame = Frame {
        px: (90, 40, w as i32 - 320, h as i32 - 50),
        x: range(pts().map(|p| p.0), log.0),
        y: range(pts().map(|p| p.1), log.1),
        log_x: log.0,
        log_y: log.1,
    };
    frame.draw(&root, title, xlabel, ylabel)?;
    let plot = root.clone();
    for (k, s) in series.iter().enumerate() {
        let px: Vec<(i32, i32)> = s
            .points
            .iter()
            .filter(|p| ok(p.0, log.0) && ok(p.1, log.1))
            .map(|p| frame.at(p.0, p.1))
            .collect();
        if matches!(s.mark, Mark::Line | Mark::LineDots) && px.len() > 1 {
            plot.draw(&PathElement::new(px.clone(), s.color.stroke_width(2)))
                .map_err(err)?;
        }
        if matches!(s.mark, Mark::Dots | Mark::LineDots) {
            for p in &px {
                plot.draw(&Circle::new(*p, 3, s.color.filled()))
                    .map_err(err)?;
            }
        }
        let ly = 50 + 18 * k as i32;
        let lx = w as i32 - 310;
        plot.draw(&PathElement::new(
            vec![(lx, ly + 4), (lx + 20, ly + 4)],
            s.color.stroke_width(2),
        ))
        .map_err(err)?;
        text(&root, &s.label, lx + 26, ly, 1, &RGBColor(0, 0, 0), false)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Colour of a value in `[0, 1]` on a blue–white–red scale.
pub fn diverging(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.5
    };
    let (a, b) = if t < 0.5 {
        ((59.0, 76.0, 192.0), (240.0, 240.0, 240.0))
    } else {
        ((240.0, 240.0, 240.0), (180.0, 4.0, 38.0))
    };
    let s = if t < 0.5 { t * 2.0 } else { (t - 0.5) * 2.0 };
    let m = |x: f64, y: f64| (x + s * (y - x)) as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

/// Colour of a value in `[0, 1]` on a sequential (dark blue to yellow) scale.
pub fn sequential(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let stops = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let g = t * (stops.len() - 1) as f64;
    let i = (g.floor() as usize).min(stops.len() - 2);
    let s = g - i as f64;
    let (a, b) = (stops[i], stops[i + 1]);
    let m = |x: f64, y: f64| (x + s * (y - x)) as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

/// One particle of a map.
#[derive(Clone, Copy, Debug)]
pub struct Dot {
    /// Position.
    pub x: f64,
    /// Position.
    pub y: f64,
    /// Colour.
    pub color: RGBColor,
}

/// A square map of dots (particles) over `[lo, hi]²`, with an optional outline box
/// (the container), written as PNG.
pub fn particle_map(
    path: &Path,
    title: &str,
    dots: &[Dot],
    lo: [f64; 2],
    hi: [f64; 2],
    outline: Option<([f64; 2], [f64; 2])>,
) -> Result<()> {
    let (w, h) = (700u32, 720u32);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let frame = Frame {
        px: (70, 40, w as i32 - 30, h as i32 - 60),
        x: (lo[0], hi[0]),
        y: (lo[1], hi[1]),
        log_x: false,
        log_y: false,
    };
    frame.draw(&root, title, "x", "y")?;
    if let Some((a, b)) = outline {
        let p = [
            frame.at(a[0], a[1]),
            frame.at(b[0], a[1]),
            frame.at(b[0], b[1]),
            frame.at(a[0], b[1]),
            frame.at(a[0], a[1]),
        ];
        root.draw(&PathElement::new(p.to_vec(), RGBColor(120, 120, 120)))
            .map_err(err)?;
    }
    for d in dots {
        if d.x.is_finite() && d.y.is_finite() {
            root.draw(&Circle::new(frame.at(d.x, d.y), 3, d.color.filled()))
                .map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Velocity vectors `(x, y, u, v)` over `[lo, hi]²`, arrows scaled so that the largest has
/// length `arrow` in data units, written as PNG.
pub fn quiver(
    path: &Path,
    title: &str,
    vecs: &[(f64, f64, f64, f64)],
    lo: [f64; 2],
    hi: [f64; 2],
    arrow: f64,
) -> Result<()> {
    let (w, h) = (700u32, 720u32);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let frame = Frame {
        px: (70, 40, w as i32 - 30, h as i32 - 60),
        x: (lo[0], hi[0]),
        y: (lo[1], hi[1]),
        log_x: false,
        log_y: false,
    };
    frame.draw(&root, title, "x", "y")?;
    let vmax = vecs
        .iter()
        .map(|v| (v.2 * v.2 + v.3 * v.3).sqrt())
        .filter(|s| s.is_finite())
        .fold(0.0, f64::max);
    if vmax > 0.0 {
        let k = arrow / vmax;
        for &(x, y, u, v) in vecs {
            if !(x.is_finite() && y.is_finite() && u.is_finite() && v.is_finite()) {
                continue;
            }
            let (x1, y1) = (x + k * u, y + k * v);
            let a = frame.at(x, y);
            let b = frame.at(x1, y1);
            let c = RGBColor(31, 119, 180);
            root.draw(&PathElement::new(vec![a, b], c)).map_err(err)?;
            // head: two short strokes back from the tip
            let (dx, dy) = ((b.0 - a.0) as f64, (b.1 - a.1) as f64);
            let len = (dx * dx + dy * dy).sqrt();
            if len > 2.0 {
                let (ux, uy) = (dx / len, dy / len);
                let hl = (0.35 * len).min(5.0);
                for s in [-1.0, 1.0] {
                    let hx = b.0 as f64 - hl * (ux * 0.866 - s * uy * 0.5);
                    let hy = b.1 as f64 - hl * (uy * 0.866 + s * ux * 0.5);
                    root.draw(&PathElement::new(
                        vec![b, (hx.round() as i32, hy.round() as i32)],
                        c,
                    ))
                    .map_err(err)?;
                }
            }
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// A heat map of `values[row][col]` (rows along y, bottom first) with the value printed in
/// each cell, written as PNG. Non-finite values are drawn grey and printed as `fail`.
pub fn heatmap(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    cols: &[String],
    rows: &[String],
    values: &[Vec<f64>],
) -> Result<()> {
    let (w, h) = (
        160 + 120 * cols.len().max(1) as u32,
        140 + 70 * rows.len().max(1) as u32,
    );
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let black = RGBColor(0, 0, 0);
    let fin = values
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite() && *v > 0.0);
    let (lo, hi) = fin.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v.log10()), b.max(v.log10()))
    });
    let (l, t) = (120i32, 40i32);
    let (cw, ch) = (120i32, 70i32);
    let b = t + ch * rows.len() as i32;
    for (r, row) in values.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            let x0 = l + c as i32 * cw;
            let y0 = b - (r as i32 + 1) * ch;
            let color = if v.is_finite() && *v > 0.0 {
                sequential(if hi > lo {
                    (v.log10() - lo) / (hi - lo)
                } else {
                    0.5
                })
            } else {
                RGBColor(170, 170, 170)
            };
            root.draw(&Rectangle::new(
                [(x0, y0), (x0 + cw, y0 + ch)],
                color.filled(),
            ))
            .map_err(err)?;
            let s = if v.is_finite() {
                format!("{v:.4}")
            } else {
                "fail".into()
            };
            let tc = if v.is_finite() && hi > lo && (v.log10() - lo) / (hi - lo) > 0.6 {
                black
            } else {
                WHITE
            };
            text(
                &root,
                &s,
                x0 + cw / 2 - text_width(&s, 1),
                y0 + ch / 2 - 8,
                2,
                &tc,
                false,
            )?;
        }
    }
    for (c, s) in cols.iter().enumerate() {
        text(
            &root,
            s,
            l + c as i32 * cw + cw / 2 - text_width(s, 1) / 2,
            b + 8,
            1,
            &black,
            false,
        )?;
    }
    for (r, s) in rows.iter().enumerate() {
        text(
            &root,
            s,
            l - 8 - text_width(s, 1),
            b - r as i32 * ch - ch / 2 - 4,
            1,
            &black,
            false,
        )?;
    }
    text(&root, title, 10, 10, 2, &black, false)?;
    text(
        &root,
        xlabel,
        l + cw * cols.len() as i32 / 2 - text_width(xlabel, 1) / 2,
        b + 26,
        1,
        &black,
        false,
    )?;
    text(
        &root,
        ylabel,
        8,
        (t + b) / 2 + text_width(ylabel, 1) / 2,
        1,
        &black,
        true,
    )?;
    root.present().map_err(err)?;
    Ok(())
}

/// One panel of [`heatmap_panels`]: a grid `[row][col]` of positive values (log colour
/// scale shared by all panels; values that are not positive are grey).
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// Values, `[row][col]`, row 0 at the bottom.
    pub values: Vec<Vec<f64>>,
    /// The text of each cell.
    pub labels: Vec<Vec<String>>,
    /// A second, smaller line under each label.
    pub notes: Vec<Vec<String>>,
    /// Cells framed in red.
    pub marked: Vec<Vec<bool>>,
}

/// Heat maps side by side on a common log colour scale, with shared column and row labels, a
/// title and a legend line.
#[allow(clippy::too_many_arguments)]
pub fn heatmap_panels(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    cols: &[String],
    rows: &[String],
    panels: &[Panel],
    legend: &str,
) -> Result<()> {
    let (cw, ch) = (84i32, 44i32);
    let (nc, nr) = (cols.len().max(1) as i32, rows.len().max(1) as i32);
    let (left, gap, top) = (70i32, 64i32, 70i32);
    let pw = nc * cw;
    let w = left + panels.len().max(1) as i32 * (pw + gap);
    let w = w.max(text_width(legend, 1) + 20).max(text_width(title, 2) + 20);
    let h = top + nr * ch + 70;
    let root = BitMapBackend::new(path, (w as u32, h as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let black = RGBColor(0, 0, 0);
    let red = RGBColor(214, 39, 40);
    let (lo, hi) = panels
        .iter()
        .flat_map(|p| p.values.iter().flatten())
        .filter(|v| v.is_finite() && **v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v.log10()), b.max(v.log10()))
        });
    let b = top + nr * ch;
    for (k, p) in panels.iter().enumerate() {
        let l = left + k as i32 * (pw + gap);
        text(
            &root,
            &p.title,
            l + pw / 2 - text_width(&p.title, 1) / 2,
            top - 16,
            1,
            &black,
            false,
        )?;
        for (r, row) in p.values.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                let x0 = l + c as i32 * cw;
                let y0 = b - (r as i32 + 1) * ch;
                let t = if hi > lo {
                    (v.log10() - lo) / (hi - lo)
                } else {
                    0.5
                };
                let color = if v.is_finite() && *v > 0.0 {
                    sequential(t)
                } else {
                    RGBColor(170, 170, 170)
                };
                root.draw(&Rectangle::new([(x0, y0), (x0 + cw, y0 + ch)], color.filled()))
                    .map_err(err)?;
                if p.marked.get(r).and_then(|m| m.get(c)).copied().unwrap_or(false) {
                    for d in 1..3 {
                        root.draw(&Rectangle::new(
                            [(x0 + d, y0 + d), (x0 + cw - d, y0 + ch - d)],
                            red,
                        ))
                        .map_err(err)?;
                    }
                }
                let tc = if v.is_finite() && *v > 0.0 && t > 0.6 {
                    black
                } else {
                    WHITE
                };
                let label = p.labels.get(r).and_then(|m| m.get(c)).cloned().unwrap_or_default();
                text(&root, &label, x0 + cw / 2 - text_width(&label, 1) / 2, y0 + 10, 1, &tc, false)?;
                let note = p.notes.get(r).and_then(|m| m.get(c)).cloned().unwrap_or_default();
                text(&root, &note, x0 + cw / 2 - text_width(&note, 1) / 2, y0 + 26, 1, &tc, false)?;
            }
        }
        root.draw(&Rectangle::new([(l, top), (l + pw, b)], black))
            .map_err(err)?;
        for (c, s) in cols.iter().enumerate() {
            text(&root, s, l + c as i32 * cw + cw / 2 - text_width(s, 1) / 2, b + 6, 1, &black, false)?;
        }
        for (r, s) in rows.iter().enumerate() {
            text(&root, s, l - 6 - text_width(s, 1), b - r as i32 * ch - ch / 2 - LINE / 2, 1, &black, false)?;
        }
        text(&root, xlabel, l + pw / 2 - text_width(xlabel, 1) / 2, b + 20, 1, &black, false)?;
        text(&root, ylabel, l - 50, (top + b) / 2 + text_width(ylabel, 1) / 2, 1, &black, true)?;
    }
    text(&root, title, 10, 10, 2, &black, false)?;
    text(&root, legend, 10, b + 40, 1, &black, false)?;
    root.present().map_err(err)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Speed maps

fn draw_text(img: &mut [u8], w: usize, h: usize, s: &str, x: usize, y: usize, scale: usize) -> Result<()> {
    layout(s, scale as i32, Some(&mut |dx, dy, c| {
        let (px, py) = (x as i64 + i64::from(dx), y as i64 + i64::from(dy));
        if c <= 0.0 || px < 0 || py < 0 || px as usize >= w || py as usize >= h {
            return;
        }
        let o = 3 * (py as usize * w + px as usize);
        let keep = 1.0 - c.min(1.0);
        for v in &mut img[o..o + 3] {
            *v = (f32::from(*v) * keep).round() as u8;
        }
    }))?;
    Ok(())
}

/// Writes a speed map `values` (`dims[0] × dims[1]` cells over `extent = [x0, x1, y0, y1]`,
/// row-major, bottom row first) as PNG with a colour bar from 0 to `vmax` and the obstacle
/// `[x0, x1, y0, y1]` outlined.
pub fn write_speed_map(
    path: &Path,
    title: &str,
    dims: [usize; 2],
    values: &[f64],
    extent: [f64; 4],
    vmax: f64,
    obstacle: [f64; 4],
) -> Result<()> {
    let [mx, my] = dims;
    ensure!(
        mx > 0 && my > 0 && values.len() == mx * my,
        "map of {} values for {mx} × {my} cells",
        values.len()
    );
    let px = (1400 / mx).max(1);
    let (pw, ph) = (mx * px, my * px);
    let (left, top, bar) = (40usize, 30usize, 60usize);
    let (w, h) = (left + pw + 20 + bar, top + ph + 40);
    let mut img = vec![255u8; w * h * 3];
    let vmax = if vmax > 0.0 && vmax.is_finite() {
        vmax
    } else {
        1.0
    };
    for b in 0..my {
        for a in 0..mx {
            let c = sequential(values[b * mx + a] / vmax);
            for yy in 0..px {
                for xx in 0..px {
                    let (x, y) = (left + a * px + xx, top + (my - 1 - b) * px + yy);
                    let o = 3 * (y * w + x);
                    img[o..o + 3].copy_from_slice(&[c.0, c.1, c.2]);
                }
            }
        }
    }
    // obstacle outline
    let to_px = |x: f64, y: f64| {
        let fx = (x - extent[0]) / (extent[1] - extent[0]) * pw as f64;
        let fy = (extent[3] - y) / (extent[3] - extent[2]) * ph as f64;
        (left as f64 + fx, top as f64 + fy)
    };
    let (a0, b0) = to_px(obstacle[0], obstacle[3]);
    let (a1, b1) = to_px(obstacle[1], obstacle[2]);
    for x in a0.round() as usize..=(a1.round() as usize).min(w - 1) {
        for y in [b0.round() as usize, (b1.round() as usize).min(h - 1)] {
            let o = 3 * (y * w + x);
            img[o..o + 3].copy_from_slice(&[255, 255, 255]);
        }
    }
    for y in b0.round() as usize..=(b1.round() as usize).min(h - 1) {
        for x in [a0.round() as usize, (a1.round() as usize).min(w - 1)] {
            let o = 3 * (y * w + x);
            img[o..o + 3].copy_from_slice(&[255, 255, 255]);
        }
    }
    // colour bar
    let bx = left + pw + 20;
    for y in 0..ph {
        let c = sequential(1.0 - y as f64 / (ph - 1).max(1) as f64);
        for x in bx..bx + 15 {
            let o = 3 * ((top + y) * w + x);
            img[o..o + 3].copy_from_slice(&[c.0, c.1, c.2]);
        }
    }
    draw_text(&mut img, w, h, &format!("{vmax:.2}"), bx + 17, top, 1)?;
    draw_text(&mut img, w, h, "0", bx + 17, top + ph - 8, 1)?;
    draw_text(&mut img, w, h, title, 4, 8, 1)?;
    for k in 0..=4 {
        let xv = extent[0] + (extent[1] - extent[0]) * k as f64 / 4.0;
        let (x, _) = to_px(xv, extent[2]);
        draw_text(
            &mut img,
            w,
            h,
            &format!("{xv:.0}"),
            (x as usize).saturating_sub(4),
            top + ph + 6,
            1,
        )?;
    }
    draw_text(&mut img, w, h, &format!("{:.0}", extent[3]), 4, top, 1)?;
    draw_text(
        &mut img,
        w,
        h,
        &format!("{:.0}", extent[2]),
        4,
        top + ph - 8,
        1,
    )?;
    let root = BitMapBackend::new(path, (w as u32, h as u32)).into_drawing_area();
    let de = |e: plotters::drawing::DrawingAreaErrorKind<_>| {
        anyhow::anyhow!("drawing {}: {e}", path.display())
    };
    for y in 0..h {
        for x in 0..w {
            let o = 3 * (y * w + x);
            root.draw_pixel(
                (x as i32, y as i32),
                &RGBColor(img[o], img[o + 1], img[o + 2]),
            )
            .map_err(de)?;
        }
    }
    root.present().map_err(de)?;
    Ok(())
}

