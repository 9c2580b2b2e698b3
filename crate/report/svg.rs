//! The report's figures as inline SVG: line plots with 99 % bands and measured points, log-log
//! spectra and heatmaps. Self-contained markup (no scripts, no fonts beyond the page's
//! sans-serif), coordinates rounded to 0.1 px so the same numbers give the same bytes, and
//! long series thinned to what a printed figure can show.

use std::fmt::Write;

/// Plot area of every figure, in SVG user units (the HTML scales it to the column width).
const WIDTH: f64 = 360.0;
const HEIGHT: f64 = 230.0;
const LEFT: f64 = 58.0;
const RIGHT: f64 = 12.0;
const TOP: f64 = 22.0;
const BOTTOM: f64 = 38.0;
/// Most vertices drawn per line (a printed figure resolves fewer).
const MAX_VERTICES: usize = 1200;
/// Most measured points drawn per figure.
const MAX_MARKERS: usize = 1500;

/// Line colours, colour-blind safe (Okabe–Ito).
pub const BLUE: &str = "#0072b2";
/// See [`BLUE`].
pub const ORANGE: &str = "#d55e00";
/// See [`BLUE`].
pub const GREEN: &str = "#009e73";
/// See [`BLUE`].
pub const GREY: &str = "#555555";

/// One thing drawn in a [`LinePlot`].
pub enum Layer<'a> {
    /// A line through (x, y), optionally dashed, with a legend label.
    Line { x: &'a [f64], y: &'a [f64], color: &'a str, dashed: bool, label: &'a str },
    /// A filled band between `lo` and `hi` along `x`.
    Band { x: &'a [f64], lo: &'a [f64], hi: &'a [f64], color: &'a str, label: &'a str },
    /// Markers at (x, y).
    Points { x: &'a [f64], y: &'a [f64], color: &'a str, label: &'a str },
}

/// A 2-D plot of lines, bands and points on linear or logarithmic axes.
pub struct LinePlot<'a> {
    /// Title above the plot area.
    pub title: &'a str,
    /// Label of the horizontal axis.
    pub x_label: &'a str,
    /// Label of the vertical axis.
    pub y_label: &'a str,
    /// Logarithmic axes (non-positive values are left out).
    pub log_x: bool,
    /// See `log_x`.
    pub log_y: bool,
    /// Drawn in order, the first at the back.
    pub layers: Vec<Layer<'a>>,
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A coordinate rounded to 0.1 user units.
fn c(v: f64) -> String {
    let r = (v * 10.0).round() / 10.0;
    if r == 0.0 {
        "0".into()
    } else {
        format!("{r}")
    }
}

/// A tick label: the shortest of fixed and scientific notation that shows `step`'s digits.
fn tick_label(v: f64, step: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().max(step.abs());
    if (1e-3..1e5).contains(&mag) {
        let decimals = (-step.abs().log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    } else {
        let digits = ((mag.log10().floor() - step.abs().log10().floor()).max(0.0) as usize).min(6);
        let s = format!("{v:.digits$e}");
        s.replace("e-", "e−")
    }
}

/// Ticks at 1, 2 or 5 × 10^k covering [lo, hi], about five of them.
fn linear_ticks(lo: f64, hi: f64) -> (Vec<f64>, f64) {
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let raw = span / 5.0;
    let pow = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * pow).find(|s| *s >= raw).unwrap_or(pow);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    ((first..=last).map(|k| k as f64 * step).collect(), step)
}

/// One axis: data range → pixels.
#[derive(Clone, Copy)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
    from: f64,
    to: f64,
}

impl Axis {
    fn new(values: impl Iterator<Item = f64>, log: bool, from: f64, to: f64) -> Axis {
        let (mut lo, mut hi) = values
            .filter(|v| v.is_finite() && (!log || *v > 0.0))
            .map(|v| if log { v.log10() } else { v })
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        if hi - lo <= 1e-300_f64.max(1e-12 * lo.abs()) {
            let pad = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
            (lo, hi) = (lo - pad, hi + pad);
        } else if !log {
            let pad = 0.04 * (hi - lo);
            (lo, hi) = (lo - pad, hi + pad);
        }
        Axis { lo, hi, log, from, to }
    }
    fn px(&self, v: f64) -> f64 {
        let t = if self.log { v.log10() } else { v };
        self.from + (t - self.lo) / (self.hi - self.lo) * (self.to - self.from)
    }
    fn ok(&self, v: f64) -> bool {
        v.is_finite() && (!self.log || v > 0.0)
    }
    /// (value, label) pairs of the ticks.
    fn ticks(&self) -> Vec<(f64, String)> {
        if self.log {
            let (a, b) = (self.lo.ceil() as i64, self.hi.floor() as i64);
            let every = ((b - a) / 6 + 1).max(1);
            (a..=b)
                .filter(|k| (k - a) % every == 0)
                .map(|k| (10f64.powi(k as i32), format!("1e{k}").replace("e-", "e−")))
                .collect()
        } else {
            let (t, step) = linear_ticks(self.lo, self.hi);
            t.into_iter().map(|v| (v, tick_label(v, step))).collect()
        }
    }
}

/// Indices of at most `max` evenly spread elements of 0..n (all when n ≤ max).
fn thin(n: usize, max: usize) -> Vec<usize> {
    if n <= max {
        return (0..n).collect();
    }
    (0..max).map(|k| k * (n - 1) / (max - 1)).collect()
}

fn frame(out: &mut String, title: &str, x_label: &str, y_label: &str) {
    let _ = write!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {WIDTH} {HEIGHT}" role="img" aria-label="{t}" font-family="sans-serif" font-size="9"><text x="{cx}" y="13" text-anchor="middle" font-size="10" font-weight="bold">{t}</text><text x="{cx}" y="{by}" text-anchor="middle">{xl}</text><text transform="translate(11 {cy}) rotate(-90)" text-anchor="middle">{yl}</text>"#,
        t = escape(title),
        cx = c((LEFT + WIDTH - RIGHT) / 2.0),
        by = c(HEIGHT - 4.0),
        cy = c((TOP + HEIGHT - BOTTOM) / 2.0),
        xl = escape(x_label),
        yl = escape(y_label),
    );
}

fn axes(out: &mut String, ax: &Axis, ay: &Axis) {
    let (x0, x1, y0, y1) = (LEFT, WIDTH - RIGHT, HEIGHT - BOTTOM, TOP);
    out.push_str(r##"<g stroke="#ddd" stroke-width="0.5">"##);
    for (v, _) in ax.ticks() {
        let p = c(ax.px(v));
        let _ = write!(out, r#"<line x1="{p}" x2="{p}" y1="{}" y2="{}"/>"#, c(y0), c(y1));
    }
    for (v, _) in ay.ticks() {
        let p = c(ay.px(v));
        let _ = write!(out, r#"<line y1="{p}" y2="{p}" x1="{}" x2="{}"/>"#, c(x0), c(x1));
    }
    out.push_str("</g>");
    let _ = write!(
        out,
        r##"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#333" stroke-width="0.7"/>"##,
        c(x0),
        c(y1),
        c(x1 - x0),
        c(y0 - y1)
    );
    for (v, l) in ax.ticks() {
        let _ = write!(
            out,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            c(ax.px(v)),
            c(y0 + 11.0),
            escape(&l)
        );
    }
    for (v, l) in ay.ticks() {
        let _ = write!(
            out,
            r#"<text x="{}" y="{}" text-anchor="end">{}</text>"#,
            c(x0 - 3.0),
            c(ay.px(v) + 3.0),
            escape(&l)
        );
    }
}

fn legend(out: &mut String, entries: &[(&str, &str, &str)]) {
    // (label, colour, kind: line | dash | band | point), left to right under the title
    let mut x = LEFT + 4.0;
    let y = TOP + 9.0;
    for (label, color, kind) in entries {
        if label.is_empty() {
            continue;
        }
        match *kind {
            "band" => {
                let _ = write!(
                    out,
                    r#"<rect x="{}" y="{}" width="12" height="6" fill="{color}" fill-opacity="0.25"/>"#,
                    c(x),
                    c(y - 5.0)
                );
            }
            "point" => {
                let _ = write!(
                    out,
                    r#"<circle cx="{}" cy="{}" r="1.8" fill="{color}"/>"#,
                    c(x + 6.0),
                    c(y - 2.0)
                );
            }
            _ => {
                let dash = if *kind == "dash" { r#" stroke-dasharray="3 2""# } else { "" };
                let _ = write!(
                    out,
                    r#"<line x1="{}" x2="{}" y1="{}" y2="{}" stroke="{color}" stroke-width="1.4"{dash}/>"#,
                    c(x),
                    c(x + 12.0),
                    c(y - 2.0),
                    c(y - 2.0)
                );
            }
        }
        let _ =
            write!(out, r#"<text x="{}" y="{}">{}</text>"#, c(x + 15.0), c(y + 1.0), escape(label));
        x += 22.0 + 4.6 * label.chars().count() as f64;
    }
}

impl LinePlot<'_> {
    /// The figure as one `<svg>` element.
    pub fn render(&self) -> String {
        let xs = self.layers.iter().flat_map(|l| match l {
            Layer::Line { x, .. } | Layer::Band { x, .. } | Layer::Points { x, .. } => x.iter(),
        });
        let ys = self.layers.iter().flat_map(|l| match l {
            Layer::Line { y, .. } | Layer::Points { y, .. } => y.iter().chain([].iter()),
            Layer::Band { lo, hi, .. } => lo.iter().chain(hi.iter()),
        });
        let ax = Axis::new(xs.copied(), self.log_x, LEFT, WIDTH - RIGHT);
        let ay = Axis::new(ys.copied(), self.log_y, HEIGHT - BOTTOM, TOP + 12.0);
        let mut out = String::new();
        frame(&mut out, self.title, self.x_label, self.y_label);
        axes(&mut out, &ax, &ay);
        let mut entries = Vec::new();
        for layer in &self.layers {
            match layer {
                Layer::Band { x, lo, hi, color, label } => {
                    let keep: Vec<usize> = thin(x.len(), MAX_VERTICES)
                        .into_iter()
                        .filter(|&i| ax.ok(x[i]) && ay.ok(lo[i]) && ay.ok(hi[i]))
                        .collect();
                    if keep.len() > 1 {
                        let mut d = String::new();
                        for (k, &i) in keep.iter().enumerate() {
                            let _ = write!(
                                d,
                                "{}{} {}",
                                if k == 0 { "M" } else { "L" },
                                c(ax.px(x[i])),
                                c(ay.px(hi[i]))
                            );
                        }
                        for &i in keep.iter().rev() {
                            let _ = write!(d, "L{} {}", c(ax.px(x[i])), c(ay.px(lo[i])));
                        }
                        let _ = write!(
                            out,
                            r#"<path d="{d}Z" fill="{color}" fill-opacity="0.25" stroke="none"/>"#
                        );
                    }
                    entries.push((*label, *color, "band"));
                }
                Layer::Line { x, y, color, dashed, label } => {
                    let mut d = String::new();
                    let mut pen = false;
                    for i in thin(x.len(), MAX_VERTICES) {
                        if ax.ok(x[i]) && ay.ok(y[i]) {
                            let _ = write!(
                                d,
                                "{}{} {}",
                                if pen { "L" } else { "M" },
                                c(ax.px(x[i])),
                                c(ay.px(y[i]))
                            );
                            pen = true;
                        } else {
                            pen = false;
                        }
                    }
                    let dash = if *dashed { r#" stroke-dasharray="4 2""# } else { "" };
                    let _ = write!(
                        out,
                        r#"<path d="{d}" fill="none" stroke="{color}" stroke-width="1.2"{dash}/>"#
                    );
                    entries.push((*label, *color, if *dashed { "dash" } else { "line" }));
                }
                Layer::Points { x, y, color, label } => {
                    let _ = write!(out, r#"<g fill="{color}">"#);
                    for i in thin(x.len(), MAX_MARKERS) {
                        if ax.ok(x[i]) && ay.ok(y[i]) {
                            let _ = write!(
                                out,
                                r#"<circle cx="{}" cy="{}" r="1.5"/>"#,
                                c(ax.px(x[i])),
                                c(ay.px(y[i]))
                            );
                        }
                    }
                    out.push_str("</g>");
                    entries.push((*label, *color, "point"));
                }
            }
        }
        legend(&mut out, &entries);
        out.push_str("</svg>");
        out
    }
}

/// Colour scales of a [`Heatmap`].
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Blue – white – red, symmetric about zero (signed errors).
    Diverging,
    /// Light to dark (magnitudes such as a band's half-width).
    Sequential,
}

/// Levels of the colour scale: cells are drawn as one path per level, so a smooth surface
/// costs a few kB whatever its grid.
const LEVELS: usize = 32;

/// A field on a regular grid, x along columns and y along rows, with a colour bar.
pub struct Heatmap<'a> {
    /// Title above the plot area.
    pub title: &'a str,
    /// Label of the horizontal axis.
    pub x_label: &'a str,
    /// Label of the vertical axis.
    pub y_label: &'a str,
    /// Cell centres along x (ascending, evenly spaced).
    pub x: &'a [f64],
    /// Cell centres along y.
    pub y: &'a [f64],
    /// `values[j * x.len() + i]` at (x[i], y[j]).
    pub values: &'a [f64],
    /// Colour scale.
    pub scale: Scale,
    /// Markers drawn over the field (x, y pairs), e.g. the training inputs.
    pub markers: &'a [[f64; 2]],
}

fn mix(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t]
}

/// Colour of level `k` of `LEVELS` on `scale`.
fn level_color(scale: Scale, k: usize) -> String {
    let t = (k as f64 + 0.5) / LEVELS as f64;
    let rgb = match scale {
        Scale::Diverging => {
            let (blue, white, red) =
                ([33.0, 102.0, 172.0], [247.0, 247.0, 247.0], [178.0, 24.0, 43.0]);
            if t < 0.5 {
                mix(blue, white, t / 0.5)
            } else {
                mix(white, red, (t - 0.5) / 0.5)
            }
        }
        Scale::Sequential => {
            let stops = [
                [255.0, 247.0, 188.0],
                [254.0, 153.0, 41.0],
                [204.0, 76.0, 2.0],
                [102.0, 37.0, 6.0],
            ];
            let s = t * (stops.len() - 1) as f64;
            let i = (s.floor() as usize).min(stops.len() - 2);
            mix(stops[i], stops[i + 1], s - i as f64)
        }
    };
    format!("#{:02x}{:02x}{:02x}", rgb[0].round() as u8, rgb[1].round() as u8, rgb[2].round() as u8)
}

impl Heatmap<'_> {
    /// The figure as one `<svg>` element (the colour bar at the right).
    pub fn render(&self) -> String {
        let (nx, ny) = (self.x.len(), self.y.len());
        let bar = 46.0;
        let right = WIDTH - RIGHT - bar;
        let step = |v: &[f64]| {
            if v.len() > 1 {
                (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64
            } else {
                1.0
            }
        };
        let (sx, sy) = (step(self.x), step(self.y));
        let (xlo, xhi) = (self.x[0] - sx / 2.0, self.x[nx - 1] + sx / 2.0);
        let (ylo, yhi) = (self.y[0] - sy / 2.0, self.y[ny - 1] + sy / 2.0);
        let ax = Axis { lo: xlo, hi: xhi, log: false, from: LEFT, to: right };
        let ay = Axis { lo: ylo, hi: yhi, log: false, from: HEIGHT - BOTTOM, to: TOP };
        let (lo, hi) = self.value_range();
        let paths = self.level_paths(right, lo, hi);
        let mut out = String::new();
        frame(&mut out, self.title, self.x_label, self.y_label);
        for (k, d) in paths.iter().enumerate() {
            if !d.is_empty() {
                let _ = write!(out, r#"<path fill="{}" d="{d}"/>"#, level_color(self.scale, k));
            }
        }
        if !self.markers.is_empty() {
            out.push_str(r##"<g fill="none" stroke="#000" stroke-width="0.6">"##);
            for m in self.markers.iter().take(MAX_MARKERS) {
                if m[0] >= xlo && m[0] <= xhi && m[1] >= ylo && m[1] <= yhi {
                    let _ = write!(
                        out,
                        r#"<circle cx="{}" cy="{}" r="1.6"/>"#,
                        c(ax.px(m[0])),
                        c(ay.px(m[1]))
                    );
                }
            }
            out.push_str("</g>");
        }
        axes(&mut out, &ax, &ay);
        self.color_bar(&mut out, right, lo, hi);
        out.push_str("</svg>");
        out
    }

    /// The ends of the colour scale: ±max|v| (diverging), or the finite values' range, widened
    /// when it is one value (sequential).
    fn value_range(&self) -> (f64, f64) {
        let finite = self.values.iter().copied().filter(|v| v.is_finite());
        match self.scale {
            Scale::Diverging => {
                let m = finite.fold(0.0_f64, |m, v| m.max(v.abs()));
                let m = if m > 0.0 { m } else { 1.0 };
                (-m, m)
            }
            Scale::Sequential => {
                let (a, b) = finite
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
                if !a.is_finite() {
                    (0.0, 1.0)
                } else if b > a {
                    (a, b)
                } else {
                    (a - 0.5 * a.abs().max(1e-300), b + 0.5 * b.abs().max(1e-300))
                }
            }
        }
    }

    /// One SVG path per colour level over the plot area that ends at `right`, for the scale
    /// `lo..hi`.
    fn level_paths(&self, right: f64, lo: f64, hi: f64) -> Vec<String> {
        let (nx, ny) = (self.x.len(), self.y.len());
        let level = |v: f64| {
            (((v - lo) / (hi - lo) * LEVELS as f64).floor() as isize).clamp(0, LEVELS as isize - 1)
                as usize
        };
        // One path per level; a run of equal level is one rectangle, the runs taken along
        // rows or along columns, whichever draws fewer (a field that varies along one
        // input only is then a few stripes).
        let (cw, ch) = ((right - LEFT) / nx as f64, (HEIGHT - BOTTOM - TOP) / ny as f64);
        let runs = |along_rows: bool| -> (Vec<String>, usize) {
            let mut paths = vec![String::new(); LEVELS];
            let mut count = 0;
            let (outer, inner) = if along_rows { (ny, nx) } else { (nx, ny) };
            let at = |o: usize, i: usize| {
                if along_rows {
                    self.values[o * nx + i]
                } else {
                    self.values[i * nx + o]
                }
            };
            for o in 0..outer {
                let mut i = 0;
                while i < inner {
                    if !at(o, i).is_finite() {
                        i += 1;
                        continue;
                    }
                    let k = level(at(o, i));
                    let start = i;
                    while i < inner && at(o, i).is_finite() && level(at(o, i)) == k {
                        i += 1;
                    }
                    let len = (i - start) as f64;
                    let (x0, y0, w, h) = if along_rows {
                        (
                            LEFT + start as f64 * cw,
                            HEIGHT - BOTTOM - (o + 1) as f64 * ch,
                            len * cw,
                            ch,
                        )
                    } else {
                        (LEFT + o as f64 * cw, HEIGHT - BOTTOM - i as f64 * ch, cw, len * ch)
                    };
                    let _ = write!(
                        paths[k],
                        "M{} {}h{}v{}h-{}z",
                        c(x0),
                        c(y0),
                        c(w + 0.3),
                        c(h + 0.3),
                        c(w + 0.3)
                    );
                    count += 1;
                }
            }
            (paths, count)
        };
        let (by_rows, n_rows) = runs(true);
        let (by_columns, n_columns) = runs(false);
        if n_columns < n_rows {
            by_columns
        } else {
            by_rows
        }
    }

    /// The colour bar right of the plot area, with its ticks over `lo..hi`.
    fn color_bar(&self, out: &mut String, right: f64, lo: f64, hi: f64) {
        let (bx, bw) = (right + 8.0, 8.0);
        let bh = (HEIGHT - BOTTOM - TOP) / LEVELS as f64;
        for k in 0..LEVELS {
            let _ = write!(
                out,
                r#"<rect x="{}" y="{}" width="{bw}" height="{}" fill="{}"/>"#,
                c(bx),
                c(HEIGHT - BOTTOM - (k + 1) as f64 * bh),
                c(bh + 0.2),
                level_color(self.scale, k)
            );
        }
        let bar_axis = Axis { lo, hi, log: false, from: HEIGHT - BOTTOM, to: TOP };
        for (v, l) in bar_axis.ticks() {
            let _ = write!(
                out,
                r#"<text x="{}" y="{}">{}</text>"#,
                c(bx + bw + 2.0),
                c(bar_axis.px(v) + 3.0),
                escape(&l)
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        // span 0.034: a fifth is 0.0068, rounded up to 1 × 10⁻²
        let (t, step) = linear_ticks(-0.013, 0.021);
        assert_eq!(step, 0.01);
        assert_eq!(t.len(), 4);
        assert_eq!(t.first().copied(), Some(-0.01));
        assert!((t.last().unwrap() - 0.02).abs() < 1e-15);
        assert_eq!(tick_label(2.5e-6, 5e-7), "2.5e−6");
        assert_eq!(tick_label(0.25, 0.05), "0.25");
    }

    #[test]
    fn heatmap_merges_runs_into_one_path_per_level() {
        // the rectangles of the field's paths (one `z` each)
        let rects = |svg: &str| -> usize {
            svg.split("<path fill=")
                .skip(1)
                .map(|p| p.split("\"/>").next().unwrap().matches('z').count())
                .sum()
        };
        let x: Vec<f64> = (0..50).map(f64::from).collect();
        // constant along y: one run per column; its transpose: one run per row
        let by_x: Vec<f64> = (0..50 * 50).map(|k| if k % 50 < 25 { -1.0 } else { 1.0 }).collect();
        let by_y: Vec<f64> = (0..50 * 50).map(|k| if k / 50 < 25 { -1.0 } else { 1.0 }).collect();
        for values in [&by_x, &by_y] {
            let svg = Heatmap {
                title: "t",
                x_label: "x",
                y_label: "y",
                x: &x,
                y: &x,
                values,
                scale: Scale::Diverging,
                markers: &[],
            }
            .render();
            assert_eq!(svg.matches("<path fill=").count(), 2, "two levels, one path each");
            assert_eq!(rects(&svg), 50, "one rectangle per row or column");
        }
    }

    #[test]
    fn coordinates_are_rounded_and_markup_escaped() {
        let x = [0.0, 1.0, 2.0];
        let y = [0.123456, 0.5, 0.9];
        let svg = LinePlot {
            title: "a < b & c",
            x_label: "x",
            y_label: "y",
            log_x: false,
            log_y: false,
            layers: vec![Layer::Line { x: &x, y: &y, color: BLUE, dashed: false, label: "η̂" }],
        }
        .render();
        assert!(svg.contains("a &lt; b &amp; c"));
        let d = svg.split("<path d=\"").nth(1).unwrap().split('"').next().unwrap();
        for num in d.split(['M', 'L', ' ']).filter(|s| !s.is_empty()) {
            let decimals = num.split('.').nth(1).map_or(0, str::len);
            assert!(decimals <= 1, "{num}");
        }
    }
}
