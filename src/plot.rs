//! SVG charts for solver output: line/marker charts ([`render`]), grids of
//! chart panels ([`render_panels`]) and colour-mapped fields with a colour bar
//! ([`render_heatmap`]), e.g. contact-pressure maps or cross-section shapes.
//!
//! Everything here is pure: the functions take data and return a complete,
//! standalone SVG document as a `String`. No I/O, no external crates.
//!
//! Non-finite data (NaN, ±∞, and magnitudes beyond 1e250) never reaches the
//! output: such points are skipped and break a line, such heatmap cells are
//! left blank.

/// Font stack for all text; ends in the generic `sans-serif`.
const FONT: &str = "DejaVu Sans, Helvetica, Arial, sans-serif";
const TITLE_SIZE: f64 = 15.0;
const LABEL_SIZE: f64 = 13.0;
const TICK_SIZE: f64 = 11.0;
const LEGEND_SIZE: f64 = 12.0;
/// Length of the tick marks outside the plot frame, in pixels.
const TICK_LEN: f64 = 5.0;
/// Width of the heatmap colour bar, in pixels.
const BAR_WIDTH: f64 = 14.0;
/// Gap between the heatmap plot area and its colour bar, in pixels.
const BAR_GAP: f64 = 16.0;
/// Smallest plot area side, so that tiny or zero image sizes stay well defined.
const MIN_PLOT: f64 = 10.0;
/// Data beyond this magnitude is treated like NaN, so that spans, padding and
/// equal-aspect extension cannot overflow to infinity.
const LIMIT: f64 = 1e250;

/// Okabe–Ito colour-blind-friendly palette; yellow last as it is faint on white.
const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442",
];

/// Viridis sampled at 11 evenly spaced points; interpolated linearly in sRGB,
/// which is also how SVG renders the colour-bar gradient built from it.
const VIRIDIS: [[u8; 3]; 11] = [
    [0x44, 0x01, 0x54],
    [0x48, 0x24, 0x75],
    [0x41, 0x44, 0x87],
    [0x35, 0x5f, 0x8d],
    [0x2a, 0x78, 0x8e],
    [0x21, 0x91, 0x8c],
    [0x22, 0xa8, 0x84],
    [0x44, 0xbf, 0x70],
    [0x7a, 0xd1, 0x51],
    [0xbd, 0xdf, 0x26],
    [0xfd, 0xe7, 0x25],
];

/// One data series of a [`Chart`].
#[derive(Debug, Clone)]
pub struct Series {
    /// Name shown in the legend (the legend appears when a chart has more than one series).
    pub label: String,
    /// Data points `(x, y)`; non-finite points are skipped and break the line.
    pub points: Vec<(f64, f64)>,
    /// How the points are drawn.
    pub style: LineStyle,
}

/// Drawing style of a [`Series`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineStyle {
    /// Continuous line through the points.
    Solid,
    /// Dashed line through the points.
    Dashed,
    /// A small circle at each point, no line.
    Markers,
}

/// A 2-D chart of one or more series on shared axes.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Title above the plot area; may be empty.
    pub title: String,
    /// Label below the x axis; may be empty.
    pub x_label: String,
    /// Label left of the y axis (rotated); may be empty.
    pub y_label: String,
    /// Series drawn in order, each in the next of 8 palette colours (repeating after 8).
    pub series: Vec<Series>,
    /// Same scale on both axes (for drawing a cross-section shape).
    ///
    /// The data units per pixel are made equal by extending the smaller range, centred.
    pub equal_aspect: bool,
}

/// A colour-mapped field on a rectilinear grid of cells.
#[derive(Debug, Clone)]
pub struct Heatmap {
    /// Title above the plot area; may be empty.
    pub title: String,
    /// Label below the x axis; may be empty.
    pub x_label: String,
    /// Label left of the y axis (rotated); may be empty.
    pub y_label: String,
    /// Cell-centre coordinates, strictly increasing.
    pub x: Vec<f64>,
    /// Cell-centre coordinates, strictly increasing.
    pub y: Vec<f64>,
    /// values[iy][ix]; NaN means "no value" and is drawn blank.
    pub values: Vec<Vec<f64>>,
    /// Unit shown on the colour bar, e.g. "psi".
    pub unit: String,
    /// Optional closed outline drawn on top (e.g. a contact patch boundary), in data coordinates.
    pub outline: Vec<(f64, f64)>,
    /// Same scale on both axes; the smaller range is extended, centred.
    pub equal_aspect: bool,
}

/// One chart as a complete SVG document (width x height pixels).
#[must_use]
pub fn render(chart: &Chart, width: u32, height: u32) -> String {
    let (w, h) = (f64::from(width), f64::from(height));
    document(w, h, &chart_body(chart, w, h))
}

/// Several charts as panels of one SVG document, `columns` per row, each panel width x height.
///
/// `columns` of 0 is treated as 1. With no charts the document is one blank panel.
#[must_use]
pub fn render_panels(charts: &[Chart], columns: usize, width: u32, height: u32) -> String {
    let cols = columns.clamp(1, charts.len().max(1));
    let rows = charts.len().div_ceil(cols).max(1);
    let (w, h) = (f64::from(width), f64::from(height));
    let mut body = format!(
        "<rect width=\"{}\" height=\"{}\" fill=\"white\"/>\n",
        num(w * cols as f64),
        num(h * rows as f64)
    );
    for (i, chart) in charts.iter().enumerate() {
        let (col, row) = (i % cols, i / cols);
        body.push_str(&format!(
            "<g transform=\"translate({} {})\">\n{}</g>\n",
            num(w * col as f64),
            num(h * row as f64),
            chart_body(chart, w, h)
        ));
    }
    document(w * cols as f64, h * rows as f64, &body)
}

/// A heatmap with colour bar as a complete SVG document (width x height pixels).
///
/// The colour range spans the finite values; the outline, if any, is drawn
/// closed on top of the cells and included in the axis ranges.
#[must_use]
pub fn render_heatmap(map: &Heatmap, width: u32, height: u32) -> String {
    let (w, h) = (f64::from(width), f64::from(height));
    document(w, h, &heatmap_body(map, w, h))
}

// ---------------------------------------------------------------------------
// Ranges and ticks
// ---------------------------------------------------------------------------

/// Whether a data value can be drawn: finite and within ±[`LIMIT`].
fn plottable(v: f64) -> bool {
    v.is_finite() && v.abs() <= LIMIT
}

fn plottable_point(&(x, y): &(f64, f64)) -> bool {
    plottable(x) && plottable(y)
}

/// Min and max of the plottable values, if any.
fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|&v| plottable(v))
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A usable axis range: finite, clamped to ±[`LIMIT`], and padded when
/// (nearly) degenerate so that ticks and pixel mapping are well defined.
fn sane_range(range: Option<(f64, f64)>) -> (f64, f64) {
    let (lo, hi) = match range {
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo <= hi => {
            (lo.clamp(-LIMIT, LIMIT), hi.clamp(-LIMIT, LIMIT))
        }
        _ => return (0.0, 1.0),
    };
    // Spans below ~1e-7 of the magnitude would need more digits than tick
    // labels can carry, and spans below 1e-200 risk subnormal steps.
    let mag = lo.abs().max(hi.abs());
    if hi - lo > mag * 1e-7 && hi - lo > 1e-200 {
        return (lo, hi);
    }
    let c = 0.5 * (lo + hi);
    let d = if c.abs() < 1e-200 { 1.0 } else { c.abs() * 0.1 };
    (c - d, c + d)
}

/// Rounding slack when dividing a range bound by a step; grows with the
/// quotient because its floating-point error does.
fn slack(q: f64) -> f64 {
    1e-9 + q.abs() * 1e-13
}

/// Number of ticks of `step` inside `[lo, hi]`, or, when `loose`, in the
/// smallest multiple-of-step range enclosing it.
fn tick_count(lo: f64, hi: f64, step: f64, loose: bool) -> f64 {
    let (a, b) = (lo / step, hi / step);
    if loose {
        (b - slack(b)).ceil() - (a + slack(a)).floor() + 1.0
    } else {
        (b + slack(b)).floor() - (a - slack(a)).ceil() + 1.0
    }
}

/// Tick count an axis starts from before thinning for label room.
const MAX_TICKS: usize = 10;

/// A 1, 2 or 5 × 10^k step giving 5–8 ticks (6 preferred) and at most `max_ticks`.
///
/// Up to 10 ticks are accepted when nothing in 5–8 exists: the 2 → 5 gap
/// otherwise forces e.g. a span of 0.18 down to 3 ticks.
fn choose_step(lo: f64, hi: f64, loose: bool, max_ticks: usize) -> f64 {
    let e = (hi - lo).log10().floor() as i32;
    let mut best = (f64::INFINITY, 1.0);
    for k in (e - 2)..=(e + 1) {
        for m in [1.0, 2.0, 5.0] {
            let step = m * 10f64.powi(k);
            let n = tick_count(lo, hi, step, loose);
            let cost = if n > max_ticks as f64 {
                // Infeasible; only the least bad is kept, in case nothing fits.
                1000.0 + n
            } else if n < 5.0 {
                15.0 - n
            } else if n <= 8.0 {
                (n - 6.0).abs()
            } else {
                n - 5.0
            };
            if cost < best.0 {
                best = (cost, step);
            }
        }
    }
    best.1
}

/// Multiples of `step` inside `[lo, hi]`, clamped onto it against rounding.
fn ticks_in(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let (a, b) = (lo / step, hi / step);
    let first = (a - slack(a)).ceil();
    let last = (b + slack(b)).floor();
    let n = (last - first + 1.0).clamp(0.0, 100.0) as usize;
    (0..n)
        .map(|i| ((first + i as f64) * step).clamp(lo, hi))
        .collect()
}

/// "Nice" tick values inside `[lo, hi]`: multiples of a 1, 2 or 5 × 10^k
/// step, 5–8 of them where possible (9–10 when no step gives 5–8, rather
/// than fewer than 5). A degenerate or non-finite range is
/// padded first, so the result is never empty.
#[must_use]
pub fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (lo, hi) = sane_range(Some((lo.min(hi), hi.max(lo))));
    ticks_in(lo, hi, choose_step(lo, hi, false, MAX_TICKS))
}

/// Decimal exponent of a 1/2/5 × 10^k step, i.e. k.
fn step_exponent(step: f64) -> i32 {
    (step.log10() + 1e-9).floor() as i32
}

/// Compact labels for ticks of spacing `step`: fixed notation for moderate
/// magnitudes, otherwise `1.5e-5` style. One notation per axis so labels match.
fn tick_labels(ticks: &[f64], step: f64) -> Vec<String> {
    let k = step_exponent(step);
    let max_abs = ticks.iter().fold(0.0_f64, |m, t| m.max(t.abs()));
    let decimals = (-k).max(0) as usize;
    let fixed = max_abs < 1e6 && (max_abs >= 1e-4 || max_abs == 0.0) && decimals <= 6;
    ticks
        .iter()
        .map(|&t| {
            if t.abs() < step * 1e-6 {
                "0".to_string()
            } else if fixed {
                normalise_zero(trim_fraction(format!("{t:.decimals$}")))
            } else {
                let digits = ((t.abs().log10() + 1e-9).floor() as i32 - k).clamp(0, 15) as usize;
                let s = format!("{t:.digits$e}");
                match s.split_once('e') {
                    Some((mantissa, exp)) => {
                        format!("{}e{exp}", trim_fraction(mantissa.to_string()))
                    }
                    None => s,
                }
            }
        })
        .collect()
}

/// Drops trailing zeros (and a bare trailing point) of a decimal number.
fn trim_fraction(mut s: String) -> String {
    if s.contains('.') {
        let keep = s.trim_end_matches('0').trim_end_matches('.').len();
        s.truncate(keep);
    }
    s
}

/// Rounding can leave "-0"; it means 0.
fn normalise_zero(s: String) -> String {
    if s == "-0" {
        "0".to_string()
    } else {
        s
    }
}

/// A pixel coordinate or length with at most 2 decimals; non-finite becomes 0.
fn num(v: f64) -> String {
    if !v.is_finite() {
        return "0".to_string();
    }
    normalise_zero(trim_fraction(format!("{:.2}", v.clamp(-1e9, 1e9))))
}

/// Estimated rendered width of `text`; there are no font metrics here, and
/// an average sans-serif glyph is a little over half the font size wide.
fn text_width(text: &str, size: f64) -> f64 {
    text.chars().count() as f64 * size * 0.6
}

/// Escapes text for XML content and attribute values, dropping control
/// characters that XML 1.0 does not allow.
fn esc(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(' '),
            c if c.is_control() => {}
            c => out.push(c),
        }
    }
    out
}

/// One axis: its final data range, tick values and their labels.
#[derive(Debug, Clone)]
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    labels: Vec<String>,
}

impl Axis {
    /// Ticks for `range` over `length` pixels, thinned until labels do not
    /// collide. When `loose` the range grows to the enclosing ticks.
    fn build(range: (f64, f64), loose: bool, length: f64, horizontal: bool) -> Axis {
        let (lo, hi) = if (range.1 - range.0).is_finite() && range.1 > range.0 {
            range
        } else {
            sane_range(None)
        };
        let mut max_ticks = MAX_TICKS;
        loop {
            let step = choose_step(lo, hi, loose, max_ticks);
            let (alo, ahi) = if loose {
                let (a, b) = (lo / step, hi / step);
                ((a + slack(a)).floor() * step, (b - slack(b)).ceil() * step)
            } else {
                (lo, hi)
            };
            let ticks = ticks_in(alo, ahi, step);
            let labels = tick_labels(&ticks, step);
            let needed = if horizontal {
                labels
                    .iter()
                    .map(|l| text_width(l, TICK_SIZE))
                    .fold(0.0, f64::max)
                    + 12.0
            } else {
                TICK_SIZE * 1.8
            };
            let spacing = length * step / (ahi - alo);
            if spacing >= needed || max_ticks <= 2 {
                return Axis {
                    lo: alo,
                    hi: ahi,
                    ticks,
                    labels,
                };
            }
            max_ticks -= 1;
        }
    }

    fn range(&self) -> (f64, f64) {
        (self.lo, self.hi)
    }

    fn label_width(&self) -> f64 {
        self.labels
            .iter()
            .map(|l| text_width(l, TICK_SIZE))
            .fold(0.0, f64::max)
    }
}

/// Extends the range with fewer data units per pixel, about its centre, so
/// that both axes have the same scale.
fn equalize(x: (f64, f64), y: (f64, f64), pw: f64, ph: f64) -> ((f64, f64), (f64, f64)) {
    let (ux, uy) = ((x.1 - x.0) / pw, (y.1 - y.0) / ph);
    let widen = |r: (f64, f64), half: f64| {
        let c = 0.5 * (r.0 + r.1);
        (c - half, c + half)
    };
    if ux > uy {
        (x, widen(y, 0.5 * ux * ph))
    } else {
        (widen(x, 0.5 * uy * pw), y)
    }
}

// ---------------------------------------------------------------------------
// Layout
// ---------------------------------------------------------------------------

/// Plot area in pixels and the axes mapped onto it.
#[derive(Debug, Clone)]
struct Frame {
    left: f64,
    top: f64,
    w: f64,
    h: f64,
    x: Axis,
    y: Axis,
}

impl Frame {
    fn px(&self, v: f64) -> f64 {
        self.left + (v - self.x.lo) / (self.x.hi - self.x.lo) * self.w
    }

    fn py(&self, v: f64) -> f64 {
        self.top + (self.y.hi - v) / (self.y.hi - self.y.lo) * self.h
    }

    fn right(&self) -> f64 {
        self.left + self.w
    }

    fn bottom(&self) -> f64 {
        self.top + self.h
    }
}

/// What a frame must fit: image size, fixed margins, data ranges and scaling.
struct FrameSpec {
    w: f64,
    h: f64,
    top: f64,
    bottom: f64,
    /// Space left of the y tick labels (for the y axis label).
    left_base: f64,
    /// Least space right of the plot area.
    right_min: f64,
    x: (f64, f64),
    y: (f64, f64),
    equal_aspect: bool,
    /// Extend ranges to the enclosing ticks (charts) or keep them (heatmaps).
    loose: bool,
}

impl FrameSpec {
    /// Finds side margins that fit the tick labels. Margins only grow, so
    /// this settles after a few rounds even though the labels depend on the
    /// plot width and the plot width on the labels.
    fn fit(&self) -> Frame {
        let mut left = self.left_base + 30.0;
        let mut right = self.right_min;
        let mut frame = self.frame(left, right);
        for _ in 0..4 {
            let need_left = self.left_base + frame.y.label_width() + TICK_LEN + 4.0;
            let overhang = match (frame.x.ticks.last(), frame.x.labels.last()) {
                (Some(&t), Some(l)) => frame.px(t) + 0.5 * text_width(l, TICK_SIZE) + 4.0,
                _ => 0.0,
            } - frame.right();
            let need_right = self.right_min.max(overhang);
            if need_left <= left + 0.5 && need_right <= right + 0.5 {
                break;
            }
            left = left.max(need_left);
            right = right.max(need_right);
            frame = self.frame(left, right);
        }
        frame
    }

    fn frame(&self, left: f64, right: f64) -> Frame {
        let pw = (self.w - left - right).max(MIN_PLOT);
        let ph = (self.h - self.top - self.bottom).max(MIN_PLOT);
        let (x, y) = if self.equal_aspect {
            let (xr, yr) = if self.loose {
                (
                    Axis::build(self.x, true, pw, true).range(),
                    Axis::build(self.y, true, ph, false).range(),
                )
            } else {
                (self.x, self.y)
            };
            let (xr, yr) = equalize(xr, yr, pw, ph);
            (
                Axis::build(xr, false, pw, true),
                Axis::build(yr, false, ph, false),
            )
        } else {
            (
                Axis::build(self.x, self.loose, pw, true),
                Axis::build(self.y, self.loose, ph, false),
            )
        };
        Frame {
            left,
            top: self.top,
            w: pw,
            h: ph,
            x,
            y,
        }
    }
}

fn top_margin(title: &str, without_title: f64) -> f64 {
    if title.trim().is_empty() {
        without_title
    } else {
        40.0
    }
}

fn bottom_margin(x_label: &str) -> f64 {
    if x_label.trim().is_empty() {
        30.0
    } else {
        50.0
    }
}

fn left_base(y_label: &str) -> f64 {
    if y_label.trim().is_empty() {
        10.0
    } else {
        14.0 + LABEL_SIZE
    }
}

/// The plot frame of a chart, keeping at least `right_min` pixels on the right.
fn chart_frame(chart: &Chart, w: f64, h: f64, right_min: f64) -> Frame {
    let points = || {
        chart
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| plottable_point(p))
    };
    FrameSpec {
        w,
        h,
        top: top_margin(&chart.title, 14.0),
        bottom: bottom_margin(&chart.x_label),
        left_base: left_base(&chart.y_label),
        right_min,
        x: sane_range(extent(points().map(|p| p.0))),
        y: sane_range(extent(points().map(|p| p.1))),
        equal_aspect: chart.equal_aspect,
        loose: true,
    }
    .fit()
}

// ---------------------------------------------------------------------------
// Drawing
// ---------------------------------------------------------------------------

fn document(w: f64, h: f64, body: &str) -> String {
    let (w, h) = (num(w), num(h));
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
         viewBox=\"0 0 {w} {h}\" font-family=\"{FONT}\">\n{body}</svg>\n"
    )
}

fn text(out: &mut String, x: f64, y: f64, anchor: &str, content: &str) {
    out.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"{anchor}\">{}</text>\n",
        num(x),
        num(y),
        esc(content)
    ));
}

fn line(out: &mut String, x1: f64, y1: f64, x2: f64, y2: f64) {
    out.push_str(&format!(
        "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\"/>\n",
        num(x1),
        num(y1),
        num(x2),
        num(y2)
    ));
}

/// Light grid lines at the ticks, under the data.
fn draw_grid(out: &mut String, f: &Frame) {
    out.push_str("<g class=\"grid\" stroke=\"#e6e6e6\" stroke-width=\"1\">\n");
    for &t in &f.x.ticks {
        let x = f.px(t);
        line(out, x, f.top, x, f.bottom());
    }
    for &t in &f.y.ticks {
        let y = f.py(t);
        line(out, f.left, y, f.right(), y);
    }
    out.push_str("</g>\n");
}

/// Zero lines, where a range strictly spans zero.
fn draw_zero_lines(out: &mut String, f: &Frame) {
    let x_zero = f.x.lo < 0.0 && f.x.hi > 0.0;
    let y_zero = f.y.lo < 0.0 && f.y.hi > 0.0;
    if !x_zero && !y_zero {
        return;
    }
    out.push_str("<g class=\"zero\" stroke=\"#9a9a9a\" stroke-width=\"1\">\n");
    if x_zero {
        let x = f.px(0.0);
        line(out, x, f.top, x, f.bottom());
    }
    if y_zero {
        let y = f.py(0.0);
        line(out, f.left, y, f.right(), y);
    }
    out.push_str("</g>\n");
}

/// Frame, tick marks, tick labels, axis labels and title.
fn draw_axes(out: &mut String, f: &Frame, title: &str, x_label: &str, y_label: &str, h: f64) {
    out.push_str(&format!(
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444\"/>\n",
        num(f.left),
        num(f.top),
        num(f.w),
        num(f.h)
    ));
    out.push_str("<g stroke=\"#444\">\n");
    for &t in &f.x.ticks {
        let x = f.px(t);
        line(out, x, f.bottom(), x, f.bottom() + TICK_LEN);
    }
    for &t in &f.y.ticks {
        let y = f.py(t);
        line(out, f.left - TICK_LEN, y, f.left, y);
    }
    out.push_str("</g>\n");

    out.push_str(&format!(
        "<g class=\"ticks\" font-size=\"{}\" fill=\"#333\">\n",
        num(TICK_SIZE)
    ));
    for (&t, l) in f.x.ticks.iter().zip(&f.x.labels) {
        text(
            out,
            f.px(t),
            f.bottom() + TICK_LEN + TICK_SIZE + 1.0,
            "middle",
            l,
        );
    }
    for (&t, l) in f.y.ticks.iter().zip(&f.y.labels) {
        // A third of the font size below the tick centres digits on it.
        text(
            out,
            f.left - TICK_LEN - 3.0,
            f.py(t) + TICK_SIZE * 0.35,
            "end",
            l,
        );
    }
    out.push_str("</g>\n");

    let cx = f.left + 0.5 * f.w;
    out.push_str(&format!(
        "<g font-size=\"{}\" fill=\"#222\">\n",
        num(LABEL_SIZE)
    ));
    if !x_label.trim().is_empty() {
        text(out, cx, h - 12.0, "middle", x_label);
    }
    if !y_label.trim().is_empty() {
        let (x, y) = (10.0 + LABEL_SIZE, f.top + 0.5 * f.h);
        out.push_str(&format!(
            "<text x=\"{0}\" y=\"{1}\" text-anchor=\"middle\" transform=\"rotate(-90 {0} {1})\">{2}</text>\n",
            num(x),
            num(y),
            esc(y_label)
        ));
    }
    out.push_str("</g>\n");
    if !title.trim().is_empty() {
        out.push_str(&format!(
            "<text x=\"{}\" y=\"24\" text-anchor=\"middle\" font-size=\"{}\" font-weight=\"bold\" fill=\"#111\">{}</text>\n",
            num(cx),
            num(TITLE_SIZE),
            esc(title)
        ));
    }
}

/// Maximal runs of consecutive plottable points of a series, in pixels.
fn pixel_runs(series: &Series, f: &Frame) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for &(x, y) in &series.points {
        if plottable(x) && plottable(y) {
            run.push((f.px(x), f.py(y)));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// Filled circles of radius `r` at the given pixel positions.
fn dots<'a>(out: &mut String, points: impl Iterator<Item = &'a (f64, f64)>, r: f64, colour: &str) {
    out.push_str(&format!("<g fill=\"{colour}\">\n"));
    for &(x, y) in points {
        out.push_str(&format!(
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\"/>\n",
            num(x),
            num(y),
            num(r)
        ));
    }
    out.push_str("</g>\n");
}

fn draw_series(out: &mut String, series: &Series, runs: &[Vec<(f64, f64)>], colour: &str) {
    if series.style == LineStyle::Markers {
        dots(out, runs.iter().flatten(), 3.0, colour);
        return;
    }
    let mut d = String::new();
    for run in runs.iter().filter(|r| r.len() > 1) {
        for (i, &(x, y)) in run.iter().enumerate() {
            d.push_str(&format!(
                "{}{} {}",
                if i == 0 { "M" } else { "L" },
                num(x),
                num(y)
            ));
        }
    }
    if !d.is_empty() {
        let dash = if series.style == LineStyle::Dashed {
            " stroke-dasharray=\"7 4\""
        } else {
            ""
        };
        out.push_str(&format!(
            "<path d=\"{d}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.8\" \
             stroke-linejoin=\"round\" stroke-linecap=\"round\"{dash}/>\n"
        ));
    }
    // A lone point between gaps has no line; a dot keeps it visible.
    if runs.iter().any(|r| r.len() == 1) {
        dots(
            out,
            runs.iter().filter(|r| r.len() == 1).flatten(),
            2.5,
            colour,
        );
    }
}

/// Axis-aligned rectangle in pixels: x, y, width, height.
type Rect = (f64, f64, f64, f64);

fn contains(r: Rect, (x, y): (f64, f64)) -> bool {
    x >= r.0 && x <= r.0 + r.2 && y >= r.1 && y <= r.1 + r.3
}

/// Whether segment a–b meets rectangle `r` (Liang–Barsky clipping).
fn segment_hits(r: Rect, a: (f64, f64), b: (f64, f64)) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - r.0),
        (dx, r.0 + r.2 - a.0),
        (-dy, a.1 - r.1),
        (dy, r.1 + r.3 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    t0 <= t1
}

/// How much of the data a legend box at `r` would cover: points inside it
/// plus drawn line segments crossing it.
fn coverage(r: Rect, chart: &Chart, runs: &[Vec<Vec<(f64, f64)>>]) -> usize {
    let mut hits = 0;
    for (series, runs) in chart.series.iter().zip(runs) {
        for run in runs {
            hits += run.iter().filter(|&&p| contains(r, p)).count();
            if series.style != LineStyle::Markers {
                hits += run
                    .windows(2)
                    .filter(|s| segment_hits(r, s[0], s[1]))
                    .count();
            }
        }
    }
    hits
}

const LEGEND_ROW: f64 = 18.0;
const LEGEND_PAD: f64 = 8.0;
const LEGEND_SAMPLE: f64 = 24.0;
/// Distance of the legend from the plot frame, inside or beside it.
const LEGEND_INSET: f64 = 10.0;
/// Least space right of a chart's plot area, for the last x tick label.
const CHART_RIGHT: f64 = 18.0;

fn legend_size(chart: &Chart) -> (f64, f64) {
    let label_w = chart
        .series
        .iter()
        .map(|s| text_width(&s.label, LEGEND_SIZE))
        .fold(0.0, f64::max);
    (
        LEGEND_PAD + LEGEND_SAMPLE + 6.0 + label_w + LEGEND_PAD,
        LEGEND_PAD + LEGEND_ROW * chart.series.len() as f64,
    )
}

/// The position inside the plot area, corners and edge midpoints, where a
/// legend of `size` covers the least data; with how much it covers.
fn inside_legend(
    f: &Frame,
    (bw, bh): (f64, f64),
    chart: &Chart,
    runs: &[Vec<Vec<(f64, f64)>>],
) -> (Rect, usize) {
    let (left, right) = (f.left + LEGEND_INSET, f.right() - LEGEND_INSET - bw);
    let (top, bottom) = (f.top + LEGEND_INSET, f.bottom() - LEGEND_INSET - bh);
    let (centre, middle) = (0.5 * (left + right), 0.5 * (top + bottom));
    // Corners first, then edge midpoints, the centre last; ties keep the earlier.
    let candidates = [
        (right, top),
        (left, top),
        (right, bottom),
        (left, bottom),
        (centre, top),
        (centre, bottom),
        (right, middle),
        (left, middle),
        (centre, middle),
    ];
    let mut best = ((right, top, bw, bh), usize::MAX);
    for (x, y) in candidates {
        let r = (x, y, bw, bh);
        let hits = coverage(r, chart, runs);
        if hits < best.1 {
            best = (r, hits);
        }
    }
    best
}

/// Where everything of a chart goes, in pixels.
struct ChartLayout {
    frame: Frame,
    /// Pixel runs of each series, see [`pixel_runs`].
    runs: Vec<Vec<Vec<(f64, f64)>>>,
    legend: Option<Rect>,
}

/// Lays out a chart. The legend goes inside the plot area where it covers
/// no data; otherwise beside it, unless that would narrow the plot too much.
fn chart_layout(chart: &Chart, w: f64, h: f64) -> ChartLayout {
    let runs_in = |f: &Frame| -> Vec<_> { chart.series.iter().map(|s| pixel_runs(s, f)).collect() };
    let frame = chart_frame(chart, w, h, CHART_RIGHT);
    let runs = runs_in(&frame);
    if chart.series.len() < 2 {
        return ChartLayout {
            frame,
            runs,
            legend: None,
        };
    }
    let size = legend_size(chart);
    let (inside, hits) = inside_legend(&frame, size, chart, &runs);
    if hits > 0 {
        let beside = chart_frame(chart, w, h, 2.0 * LEGEND_INSET + size.0);
        if beside.w >= 0.6 * frame.w {
            let legend = (beside.right() + LEGEND_INSET, beside.top, size.0, size.1);
            return ChartLayout {
                runs: runs_in(&beside),
                frame: beside,
                legend: Some(legend),
            };
        }
    }
    ChartLayout {
        frame,
        runs,
        legend: Some(inside),
    }
}

fn draw_legend(out: &mut String, chart: &Chart, (x, y, bw, bh): Rect) {
    out.push_str(&format!(
        "<g class=\"legend\" font-size=\"{}\">\n<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" \
         rx=\"3\" fill=\"white\" fill-opacity=\"0.9\" stroke=\"#bbb\"/>\n",
        num(LEGEND_SIZE),
        num(x),
        num(y),
        num(bw),
        num(bh)
    ));
    for (i, s) in chart.series.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let cy = y + LEGEND_PAD * 0.5 + LEGEND_ROW * (i as f64 + 0.5);
        let sx = x + LEGEND_PAD;
        match s.style {
            LineStyle::Markers => out.push_str(&format!(
                "<circle cx=\"{}\" cy=\"{}\" r=\"3\" fill=\"{colour}\"/>\n",
                num(sx + 0.5 * LEGEND_SAMPLE),
                num(cy)
            )),
            style => out.push_str(&format!(
                "<line x1=\"{}\" y1=\"{2}\" x2=\"{}\" y2=\"{2}\" stroke=\"{colour}\" stroke-width=\"1.8\"{3}/>\n",
                num(sx),
                num(sx + LEGEND_SAMPLE),
                num(cy),
                if style == LineStyle::Dashed {
                    " stroke-dasharray=\"7 4\""
                } else {
                    ""
                }
            )),
        }
        out.push_str(&format!(
            "<text x=\"{}\" y=\"{}\" fill=\"#222\">{}</text>\n",
            num(sx + LEGEND_SAMPLE + 6.0),
            num(cy + LEGEND_SIZE * 0.35),
            esc(&s.label)
        ));
    }
    out.push_str("</g>\n");
}

/// Chart contents for a `w` x `h` area with its origin at the top left.
fn chart_body(chart: &Chart, w: f64, h: f64) -> String {
    let ChartLayout {
        frame: f,
        runs,
        legend,
    } = chart_layout(chart, w, h);
    let mut out = format!(
        "<rect width=\"{}\" height=\"{}\" fill=\"white\"/>\n",
        num(w),
        num(h)
    );
    draw_grid(&mut out, &f);
    draw_zero_lines(&mut out, &f);
    out.push_str("<g class=\"series\">\n");
    for (i, (s, r)) in chart.series.iter().zip(&runs).enumerate() {
        draw_series(&mut out, s, r, PALETTE[i % PALETTE.len()]);
    }
    out.push_str("</g>\n");
    draw_axes(
        &mut out,
        &f,
        &chart.title,
        &chart.x_label,
        &chart.y_label,
        h,
    );
    if let Some(r) = legend {
        draw_legend(&mut out, chart, r);
    }
    out
}

// ---------------------------------------------------------------------------
// Heatmap
// ---------------------------------------------------------------------------

/// Viridis colour at `t` in [0, 1] (clamped).
fn viridis(t: f64) -> [u8; 3] {
    let pos = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    } * 10.0;
    let i = (pos.floor() as usize).min(9);
    let frac = pos - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix =
        |k: usize| (f64::from(a[k]) + (f64::from(b[k]) - f64::from(a[k])) * frac).round() as u8;
    [mix(0), mix(1), mix(2)]
}

fn hex([r, g, b]: [u8; 3]) -> String {
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// Cell extents from cell centres: edges halfway between neighbours, the
/// outer cells as wide as their neighbour spacing. `None` for unplottable centres.
fn cell_edges(centres: &[f64]) -> Vec<Option<(f64, f64)>> {
    let finite: Vec<(usize, f64)> = centres
        .iter()
        .copied()
        .enumerate()
        .filter(|&(_, c)| plottable(c))
        .collect();
    let mut edges = vec![None; centres.len()];
    for (k, &(i, c)) in finite.iter().enumerate() {
        let prev = k.checked_sub(1).map(|j| finite[j].1);
        let next = finite.get(k + 1).map(|n| n.1);
        let (lo, hi) = match (prev, next) {
            (Some(p), Some(n)) => (0.5 * (p + c), 0.5 * (c + n)),
            (Some(p), None) => (0.5 * (p + c), c + 0.5 * (c - p)),
            (None, Some(n)) => (c - 0.5 * (n - c), 0.5 * (c + n)),
            (None, None) => sane_range(Some((c, c))),
        };
        edges[i] = Some((lo.min(hi), lo.max(hi)));
    }
    edges
}

fn heatmap_body(map: &Heatmap, w: f64, h: f64) -> String {
    let xe = cell_edges(&map.x);
    let ye = cell_edges(&map.y);
    let outline: Vec<(f64, f64)> = map
        .outline
        .iter()
        .copied()
        .filter(plottable_point)
        .collect();
    let edge_values = |e: &[Option<(f64, f64)>]| {
        e.iter()
            .flatten()
            .flat_map(|&(a, b)| [a, b])
            .collect::<Vec<_>>()
    };
    let xr = sane_range(extent(
        edge_values(&xe)
            .into_iter()
            .chain(outline.iter().map(|p| p.0)),
    ));
    let yr = sane_range(extent(
        edge_values(&ye)
            .into_iter()
            .chain(outline.iter().map(|p| p.1)),
    ));
    let vr = sane_range(extent(map.values.iter().flatten().copied()));

    let top = top_margin(&map.title, 28.0);
    let bottom = bottom_margin(&map.x_label);
    let bar = Axis::build(vr, false, (h - top - bottom).max(MIN_PLOT), false);
    let bar_labels_w = bar
        .label_width()
        .max(0.5 * text_width(&map.unit, TICK_SIZE));
    let f = FrameSpec {
        w,
        h,
        top,
        bottom,
        left_base: left_base(&map.y_label),
        right_min: BAR_GAP + BAR_WIDTH + TICK_LEN + 3.0 + bar_labels_w + 8.0,
        x: xr,
        y: yr,
        equal_aspect: map.equal_aspect,
        loose: false,
    }
    .fit();

    let mut out = format!(
        "<rect width=\"{}\" height=\"{}\" fill=\"white\"/>\n",
        num(w),
        num(h)
    );
    draw_cells(&mut out, map, &f, &xe, &ye, vr);
    if outline.len() > 1 {
        let mut d = String::new();
        for (i, &(x, y)) in outline.iter().enumerate() {
            d.push_str(&format!(
                "{}{} {}",
                if i == 0 { "M" } else { "L" },
                num(f.px(x)),
                num(f.py(y))
            ));
        }
        d.push('Z');
        // A dark halo under a white line keeps the outline visible on every colour.
        out.push_str(&format!(
            "<g class=\"outline\" fill=\"none\" stroke-linejoin=\"round\">\n\
             <path d=\"{d}\" stroke=\"#000\" stroke-opacity=\"0.55\" stroke-width=\"3.5\"/>\n\
             <path d=\"{d}\" stroke=\"#fff\" stroke-width=\"1.5\"/>\n</g>\n"
        ));
    }
    draw_axes(&mut out, &f, &map.title, &map.x_label, &map.y_label, h);
    draw_colour_bar(&mut out, &f, &bar, &map.unit);
    out
}

/// Cells as rectangles; runs of equal colour along a row merge into one.
fn draw_cells(
    out: &mut String,
    map: &Heatmap,
    f: &Frame,
    xe: &[Option<(f64, f64)>],
    ye: &[Option<(f64, f64)>],
    (vlo, vhi): (f64, f64),
) {
    // crispEdges avoids hairline seams between adjacent cells.
    out.push_str("<g class=\"cells\" shape-rendering=\"crispEdges\">\n");
    for (row, y_edge) in map.values.iter().zip(ye) {
        let Some((y0, y1)) = *y_edge else { continue };
        let (top, bottom) = (f.py(y1), f.py(y0));
        let mut run: Option<(f64, f64, String)> = None;
        let flush = |out: &mut String, run: Option<(f64, f64, String)>| {
            if let Some((a, b, colour)) = run {
                out.push_str(&format!(
                    "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{colour}\"/>\n",
                    num(a),
                    num(top),
                    num(b - a),
                    num(bottom - top)
                ));
            }
        };
        for (v, x_edge) in row.iter().zip(xe) {
            let cell = match *x_edge {
                Some((x0, x1)) if plottable(*v) => {
                    Some((f.px(x0), f.px(x1), hex(viridis((v - vlo) / (vhi - vlo)))))
                }
                _ => None,
            };
            run = match (run, cell) {
                (Some((a, b, c)), Some((x0, x1, colour)))
                    if c == colour && (x0 - b).abs() < 0.01 =>
                {
                    Some((a, x1, c))
                }
                (prev, cell) => {
                    flush(out, prev);
                    cell
                }
            };
        }
        flush(out, run);
    }
    out.push_str("</g>\n");
}

fn draw_colour_bar(out: &mut String, f: &Frame, bar: &Axis, unit: &str) {
    let x = f.right() + BAR_GAP;
    let py = |v: f64| f.top + (bar.hi - v) / (bar.hi - bar.lo) * f.h;
    out.push_str("<defs><linearGradient id=\"viridis\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">\n");
    for (i, c) in VIRIDIS.iter().enumerate() {
        out.push_str(&format!(
            "<stop offset=\"{}\" stop-color=\"{}\"/>\n",
            num(i as f64 / 10.0),
            hex(*c)
        ));
    }
    out.push_str("</linearGradient></defs>\n");
    out.push_str(&format!(
        "<g class=\"colorbar\">\n<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" \
         fill=\"url(#viridis)\" stroke=\"#444\"/>\n<g stroke=\"#444\">\n",
        num(x),
        num(f.top),
        num(BAR_WIDTH),
        num(f.h)
    ));
    let x1 = x + BAR_WIDTH;
    for &t in &bar.ticks {
        line(out, x1, py(t), x1 + TICK_LEN, py(t));
    }
    out.push_str(&format!(
        "</g>\n<g font-size=\"{}\" fill=\"#333\">\n",
        num(TICK_SIZE)
    ));
    for (&t, l) in bar.ticks.iter().zip(&bar.labels) {
        text(
            out,
            x1 + TICK_LEN + 3.0,
            py(t) + TICK_SIZE * 0.35,
            "start",
            l,
        );
    }
    if !unit.trim().is_empty() {
        text(out, x + 0.5 * BAR_WIDTH, f.top - 8.0, "middle", unit);
    }
    out.push_str("</g>\n</g>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A start tag: element name and attributes in document order.
    type Tag = (String, Vec<(String, String)>);

    /// Tiny well-formedness check: a single `<svg>` root, properly nested
    /// and balanced tags, quoted attributes without duplicates or `<`, and no
    /// raw `&`, `<` or `>` in text. Returns the start tags on success.
    fn parse_xml(doc: &str) -> Result<Vec<Tag>, String> {
        fn head(s: &str) -> String {
            s.chars().take(10).collect()
        }
        fn check_entities(s: &str) -> Result<(), String> {
            let mut rest = s;
            while let Some(i) = rest.find('&') {
                rest = &rest[i..];
                let ok = ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"]
                    .iter()
                    .any(|e| rest.starts_with(e));
                if !ok {
                    return Err(format!("bad entity at {:?}", head(rest)));
                }
                rest = &rest[1..];
            }
            Ok(())
        }
        let is_name = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | ':');
        let mut tags = Vec::new();
        let mut stack: Vec<String> = Vec::new();
        let mut roots = 0;
        let mut rest = doc;
        loop {
            let Some(lt) = rest.find('<') else {
                if !rest.trim().is_empty() && stack.is_empty() {
                    return Err("text after the root".into());
                }
                break;
            };
            let text = &rest[..lt];
            if text.contains('>') {
                return Err(format!("raw '>' in text {text:?}"));
            }
            if stack.is_empty() && !text.trim().is_empty() {
                return Err("text outside the root".into());
            }
            check_entities(text)?;
            rest = &rest[lt + 1..];
            if let Some(r) = rest.strip_prefix('/') {
                let end = r.find('>').ok_or("unterminated end tag")?;
                let name = r[..end].trim();
                match stack.pop() {
                    Some(open) if open == name => {}
                    other => return Err(format!("</{name}> closes {other:?}")),
                }
                rest = &r[end + 1..];
                continue;
            }
            let name_len = rest.find(|c: char| !is_name(c)).ok_or("unterminated tag")?;
            let name = rest[..name_len].to_string();
            if name.is_empty() {
                return Err(format!("bad tag start {:?}", head(rest)));
            }
            if stack.is_empty() {
                roots += 1;
                if roots > 1 || name != "svg" {
                    return Err(format!("unexpected root <{name}>"));
                }
            }
            rest = &rest[name_len..];
            let mut attrs: Vec<(String, String)> = Vec::new();
            loop {
                rest = rest.trim_start();
                if let Some(r) = rest.strip_prefix("/>") {
                    rest = r;
                    break;
                }
                if let Some(r) = rest.strip_prefix('>') {
                    rest = r;
                    stack.push(name.clone());
                    break;
                }
                let n = rest.find(|c: char| !is_name(c)).ok_or("unterminated tag")?;
                let attr = rest[..n].to_string();
                if attr.is_empty() {
                    return Err(format!("junk in <{name}>: {:?}", head(rest)));
                }
                let r = rest[n..]
                    .strip_prefix("=\"")
                    .ok_or(format!("unquoted {attr}"))?;
                let end = r.find('"').ok_or("unterminated attribute")?;
                let value = &r[..end];
                if value.contains('<') {
                    return Err(format!("'<' in attribute {attr}"));
                }
                check_entities(value)?;
                if attrs.iter().any(|(a, _)| *a == attr) {
                    return Err(format!("duplicate attribute {attr} in <{name}>"));
                }
                attrs.push((attr, value.to_string()));
                rest = &r[end + 1..];
            }
            tags.push((name, attrs));
        }
        if !stack.is_empty() {
            return Err(format!("unclosed {stack:?}"));
        }
        if roots != 1 {
            return Err("no root".into());
        }
        Ok(tags)
    }

    /// Asserts well-formed SVG, no non-finite numbers, and pixel numbers
    /// with at most 2 decimals and no exponent.
    fn check_svg(doc: &str) -> Vec<Tag> {
        let tags = parse_xml(doc).unwrap_or_else(|e| panic!("{e}\n{doc}"));
        assert!(doc.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" "));
        let root = &tags[0].1;
        for a in ["width", "height", "viewBox", "font-family"] {
            assert!(root.iter().any(|(k, _)| k == a), "root lacks {a}");
        }
        assert!(!doc.contains("NaN") && !doc.contains("inf"), "{doc}");
        const NUMERIC: [&str; 14] = [
            "x",
            "y",
            "x1",
            "y1",
            "x2",
            "y2",
            "cx",
            "cy",
            "r",
            "width",
            "height",
            "d",
            "transform",
            "viewBox",
        ];
        for (name, attrs) in &tags {
            for (k, v) in attrs.iter().filter(|(k, _)| NUMERIC.contains(&k.as_str())) {
                let bytes = v.as_bytes();
                for w in bytes.windows(2) {
                    assert!(
                        !(w[0].is_ascii_digit() && (w[1] == b'e' || w[1] == b'E')),
                        "exponent in <{name} {k}=\"{v}\">"
                    );
                }
                for token in v.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-')) {
                    if let Some((_, frac)) = token.split_once('.') {
                        assert!(frac.len() <= 2, "<{name} {k}=\"{v}\"> has >2 decimals");
                    }
                }
            }
        }
        tags
    }

    fn series(label: &str, points: Vec<(f64, f64)>, style: LineStyle) -> Series {
        Series {
            label: label.into(),
            points,
            style,
        }
    }

    fn chart(series: Vec<Series>) -> Chart {
        Chart {
            title: "Title".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            series,
            equal_aspect: false,
        }
    }

    fn assert_close(actual: &[f64], expected: &[f64]) {
        assert_eq!(actual.len(), expected.len(), "{actual:?} vs {expected:?}");
        for (a, e) in actual.iter().zip(expected) {
            assert!(
                (a - e).abs() <= 1e-9 * e.abs().max(1e-300) + 1e-15,
                "{actual:?} vs {expected:?}"
            );
        }
    }

    /// Pixel coordinate pairs of every series path in the document.
    fn path_points(tags: &[Tag]) -> Vec<(f64, f64)> {
        tags.iter()
            .filter(|(n, _)| n == "path")
            .flat_map(|(_, a)| a.iter().filter(|(k, _)| k == "d"))
            .flat_map(|(_, d)| {
                let nums: Vec<f64> = d
                    .split(|c: char| c.is_ascii_alphabetic() || c == ' ')
                    .filter(|t| !t.is_empty())
                    .map(|t| t.parse().unwrap())
                    .collect();
                nums.chunks(2).map(|c| (c[0], c[1])).collect::<Vec<_>>()
            })
            .collect()
    }

    #[test]
    fn xml_checker_rejects_malformed_documents() {
        let ok = "<svg xmlns=\"a\"><g a=\"1\"><text>x &amp; y</text></g><rect/></svg>\n";
        assert!(parse_xml(ok).is_ok());
        for bad in [
            "<svg><g></svg>",
            "<svg><g></text></g></svg>",
            "<svg a=1></svg>",
            "<svg a=\"1\" a=\"2\"></svg>",
            "<svg><text>a & b</text></svg>",
            "<svg><text>a < b</text></svg>",
            "<svg><text>a > b</text></svg>",
            "<svg></svg><svg></svg>",
            "<g></g>",
            "<svg>",
        ] {
            assert!(parse_xml(bad).is_err(), "accepted {bad}");
        }
    }

    #[test]
    fn nice_ticks_on_typical_ranges() {
        assert_close(&nice_ticks(0.0, 1.0), &[0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_close(
            &nice_ticks(-3.7, 12.2),
            &[-2.0, 0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0],
        );
        assert_close(&nice_ticks(0.0, 1e-6), &[0.0, 2e-7, 4e-7, 6e-7, 8e-7, 1e-6]);
        assert_close(&nice_ticks(2.3e-6, 7.9e-6), &[3e-6, 4e-6, 5e-6, 6e-6, 7e-6]);
        assert_close(&nice_ticks(0.0, 20000.0), &[0.0, 5e3, 1e4, 1.5e4, 2e4]);
        // Reversed and degenerate input still gives ticks.
        assert_close(&nice_ticks(1.0, 0.0), &[0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert!(!nice_ticks(5.0, 5.0).is_empty());
        assert!(!nice_ticks(f64::NAN, f64::INFINITY).is_empty());
    }

    #[test]
    fn nice_ticks_sweep_has_uniform_125_steps_inside_range() {
        for exp in -12..=12 {
            for &(lo_frac, span_mantissa) in
                &[(0.0, 1.0), (-0.37, 1.59), (0.123, 7.3), (-5.0, 2.25)]
            {
                let span = span_mantissa * 10f64.powi(exp);
                let lo = lo_frac * 10f64.powi(exp);
                let hi = lo + span;
                let t = nice_ticks(lo, hi);
                assert!((4..=10).contains(&t.len()), "{lo}..{hi}: {t:?}");
                let step = t[1] - t[0];
                let mantissa = step / 10f64.powi(step_exponent(step));
                assert!(
                    [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6),
                    "step {step} for {lo}..{hi}"
                );
                for w in t.windows(2) {
                    assert!(((w[1] - w[0]) - step).abs() < step * 1e-6);
                }
                let tol = span * 1e-9;
                assert!(t[0] >= lo - tol && *t.last().unwrap() <= hi + tol);
            }
        }
    }

    #[test]
    fn loose_axis_extends_to_enclosing_ticks() {
        let a = Axis::build((-3.7, 12.2), true, 400.0, false);
        assert_eq!((a.lo, a.hi), (-5.0, 15.0));
        assert_close(&a.ticks, &[-5.0, 0.0, 5.0, 10.0, 15.0]);
        assert_eq!(a.labels, ["-5", "0", "5", "10", "15"]);
    }

    #[test]
    fn horizontal_axis_thins_ticks_when_labels_would_collide() {
        let wide = Axis::build((0.0, 1.5e-5), false, 600.0, true);
        let narrow = Axis::build((0.0, 1.5e-5), false, 90.0, true);
        assert!(narrow.ticks.len() < wide.ticks.len());
        assert!(narrow.ticks.len() >= 2);
    }

    #[test]
    fn tick_labels_are_compact() {
        assert_eq!(
            tick_labels(&[0.001, 0.0012, 0.0014], 0.0002),
            ["0.001", "0.0012", "0.0014"]
        );
        assert_eq!(
            tick_labels(&[0.0, 5e-6, 1e-5, 1.5e-5], 5e-6),
            ["0", "5e-6", "1e-5", "1.5e-5"]
        );
        assert_eq!(tick_labels(&[0.0, 1e4, 2e4], 1e4), ["0", "10000", "20000"]);
        assert_eq!(
            tick_labels(&[-2e6, 0.0, 2e6, 4e6], 2e6),
            ["-2e6", "0", "2e6", "4e6"]
        );
        assert_eq!(
            tick_labels(&[-0.0, -1e-17, 0.6000000000000001], 0.2),
            ["0", "0", "0.6"]
        );
        assert_eq!(tick_labels(&[-0.5, 0.0, 0.5], 0.5), ["-0.5", "0", "0.5"]);
    }

    #[test]
    fn coordinates_are_short_and_never_minus_zero() {
        assert_eq!(num(1.23456), "1.23");
        assert_eq!(num(2.0), "2");
        assert_eq!(num(2.5), "2.5");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(f64::NAN), "0");
    }

    #[test]
    fn ranges_are_sanitised() {
        assert_eq!(sane_range(Some((5.0, 5.0))), (4.5, 5.5));
        assert_eq!(sane_range(Some((0.0, 0.0))), (-1.0, 1.0));
        assert_eq!(sane_range(None), (0.0, 1.0));
        let (lo, hi) = sane_range(Some((-f64::MAX, f64::MAX)));
        assert!((hi - lo).is_finite() && hi > lo);
        let (lo, hi) = sane_range(Some((1e-310, 1e-310)));
        assert!(hi > lo && (hi - lo) > 1e-200);
    }

    #[test]
    fn extreme_points_map_inside_plot_area() {
        let pts = vec![(-3.7, 1e3), (12.2, -5e2), (4.0, 250.0), (0.5, 999.0)];
        let c = chart(vec![series("a", pts.clone(), LineStyle::Solid)]);
        let f = chart_layout(&c, 500.0, 300.0).frame;
        for &(x, y) in &pts {
            let (px, py) = (f.px(x), f.py(y));
            assert!(px >= f.left && px <= f.right(), "x {x} -> {px}");
            assert!(py >= f.top && py <= f.bottom(), "y {y} -> {py}");
        }
        assert!(f.left > 0.0 && f.right() < 500.0 && f.top > 0.0 && f.bottom() < 300.0);
        let tags = check_svg(&render(&c, 500, 300));
        let drawn = path_points(&tags);
        assert_eq!(drawn.len(), pts.len());
        for (x, y) in drawn {
            assert!(x >= f.left - 0.01 && x <= f.right() + 0.01);
            assert!(y >= f.top - 0.01 && y <= f.bottom() + 0.01);
        }
    }

    #[test]
    fn non_finite_points_are_skipped_and_break_the_line() {
        let pts = vec![
            (0.0, 0.0),
            (1.0, 1.0),
            (f64::NAN, 2.0),
            (3.0, f64::INFINITY),
            (4.0, 4.0),
            (5.0, 5.0),
            (f64::NEG_INFINITY, 1.0),
            (6.0, 2.0),
        ];
        let c = chart(vec![series("a", pts, LineStyle::Dashed)]);
        let doc = render(&c, 400, 300);
        let tags = check_svg(&doc);
        let d = tags
            .iter()
            .find(|(n, _)| n == "path")
            .and_then(|(_, a)| a.iter().find(|(k, _)| k == "d"))
            .map(|(_, v)| v.clone())
            .unwrap();
        assert_eq!(d.matches('M').count(), 2, "{d}");
        assert!(doc.contains("stroke-dasharray"));
        // The lone point (6, 2) is drawn as a dot.
        assert_eq!(tags.iter().filter(|(n, _)| n == "circle").count(), 1);
    }

    #[test]
    fn out_of_limit_points_are_skipped_like_nan() {
        let pts = vec![(0.0, 1.0), (1.0, 1e300), (2.0, 3.0), (3.0, 4.0)];
        let c = chart(vec![series("a", pts, LineStyle::Solid)]);
        let f = chart_layout(&c, 400.0, 300.0).frame;
        assert_eq!((f.y.lo, f.y.hi), (1.0, 4.0));
        let tags = check_svg(&render(&c, 400, 300));
        assert_eq!(path_points(&tags).len(), 2);
        assert_eq!(tags.iter().filter(|(n, _)| n == "circle").count(), 1);
    }

    #[test]
    fn edge_cases_render_without_panic() {
        let nan_only = vec![(f64::NAN, f64::NAN), (f64::INFINITY, 1.0)];
        let cases = vec![
            chart(vec![]),
            chart(vec![series("empty", vec![], LineStyle::Solid)]),
            chart(vec![series("one", vec![(2.0, 3.0)], LineStyle::Solid)]),
            chart(vec![series(
                "flat",
                vec![(1.0, 7.0), (1.0, 7.0)],
                LineStyle::Markers,
            )]),
            chart(vec![series("nan", nan_only, LineStyle::Solid)]),
            chart(vec![series(
                "huge",
                vec![(-1e308, 1e308), (1e308, -1e308)],
                LineStyle::Solid,
            )]),
            chart(vec![series(
                "tiny",
                vec![(1e-310, 0.0), (2e-310, 1e-300)],
                LineStyle::Solid,
            )]),
            chart(vec![
                series("hi", vec![(0.0, 1e12), (1.0, 2e12)], LineStyle::Solid),
                series("lo", vec![(0.0, 1e12 + 1e-3)], LineStyle::Markers),
            ]),
        ];
        for mut c in cases {
            for equal_aspect in [false, true] {
                c.equal_aspect = equal_aspect;
                for (w, h) in [(600, 400), (0, 0), (30, 20), (2000, 50)] {
                    check_svg(&render(&c, w, h));
                }
            }
        }
        let markers = chart(vec![series(
            "m",
            vec![(1.0, 1.0), (2.0, 3.0)],
            LineStyle::Markers,
        )]);
        let tags = check_svg(&render(&markers, 300, 200));
        assert_eq!(tags.iter().filter(|(n, _)| n == "circle").count(), 2);
        assert!(!tags.iter().any(|(n, _)| n == "path"));
    }

    #[test]
    fn equal_aspect_gives_equal_scales() {
        let pts = vec![(0.0, 0.0), (10.0, 1.0), (3.0, 0.4)];
        for (w, h) in [(600, 400), (300, 700), (500, 500)] {
            let mut c = chart(vec![series("a", pts.clone(), LineStyle::Solid)]);
            c.equal_aspect = true;
            let f = chart_layout(&c, f64::from(w), f64::from(h)).frame;
            let ux = (f.x.hi - f.x.lo) / f.w;
            let uy = (f.y.hi - f.y.lo) / f.h;
            assert!((ux - uy).abs() <= 1e-9 * ux, "{w}x{h}: {ux} vs {uy}");
            for &(x, y) in &pts {
                assert!(f.px(x) >= f.left - 1e-9 && f.px(x) <= f.right() + 1e-9);
                assert!(f.py(y) >= f.top - 1e-9 && f.py(y) <= f.bottom() + 1e-9);
            }
            check_svg(&render(&c, w, h));
        }
        // The extended range stays centred on the data.
        let mut c = chart(vec![series(
            "a",
            vec![(0.0, 0.0), (10.0, 1.0)],
            LineStyle::Solid,
        )]);
        c.equal_aspect = true;
        let f = chart_layout(&c, 600.0, 400.0).frame;
        assert!(((f.y.lo + f.y.hi) * 0.5 - 0.5).abs() < 1e-9);
    }

    #[test]
    fn legend_only_for_several_series() {
        let a = series("alpha", vec![(0.0, 0.0), (1.0, 1.0)], LineStyle::Solid);
        let b = series("beta", vec![(0.0, 1.0), (1.0, 0.0)], LineStyle::Dashed);
        let one = render(&chart(vec![a.clone()]), 400, 300);
        check_svg(&one);
        assert!(!one.contains("class=\"legend\""));
        assert!(!one.contains("alpha"));
        let two = render(&chart(vec![a, b]), 400, 300);
        check_svg(&two);
        assert!(two.contains("class=\"legend\""));
        assert!(two.contains(">alpha</text>") && two.contains(">beta</text>"));
        // Distinct palette colours per series.
        assert!(two.contains(PALETTE[0]) && two.contains(PALETTE[1]));
    }

    /// The legend box as drawn in the document: x, y, width, height.
    fn legend_rect(tags: &[Tag]) -> Rect {
        let (_, attrs) = tags
            .iter()
            .filter(|(n, _)| n == "rect")
            .find(|(_, a)| a.iter().any(|(k, v)| k == "fill-opacity" && v == "0.9"))
            .expect("legend box");
        let get = |k: &str| -> f64 {
            attrs
                .iter()
                .find(|(a, _)| a == k)
                .unwrap()
                .1
                .parse()
                .unwrap()
        };
        (get("x"), get("y"), get("width"), get("height"))
    }

    #[test]
    fn legend_goes_inside_where_it_covers_no_data() {
        // Lines hug the top right and bottom left, leaving the other corners free.
        let a = series(
            "a",
            vec![(0.0, 0.0), (1.0, 0.1), (9.0, 9.9), (10.0, 10.0)],
            LineStyle::Solid,
        );
        let b = series(
            "b",
            vec![(0.0, 0.5), (0.5, 0.0), (10.0, 9.5), (9.5, 10.0)],
            LineStyle::Markers,
        );
        let c = chart(vec![a, b]);
        let layout = chart_layout(&c, 500.0, 400.0);
        let r = legend_rect(&check_svg(&render(&c, 500, 400)));
        assert_eq!(coverage(r, &c, &layout.runs), 0);
        let f = &layout.frame;
        assert!(r.0 > f.left && r.0 + r.2 < f.right() && r.1 > f.top && r.1 + r.3 < f.bottom());
        // Top left, the first free candidate.
        assert!(r.0 < f.left + 0.5 * f.w && r.1 < f.top + 0.5 * f.h);
    }

    #[test]
    fn legend_moves_beside_a_full_plot() {
        // Zigzags fill the whole plot area, so no inside position is free.
        let zigzag = |phase: f64| -> Vec<(f64, f64)> {
            (0..200)
                .map(|i| (i as f64, ((i as f64 + phase) % 2.0).min(1.0) * 10.0))
                .collect()
        };
        let c = chart(vec![
            series("first", zigzag(0.0), LineStyle::Solid),
            series("second", zigzag(1.0), LineStyle::Dashed),
        ]);
        let layout = chart_layout(&c, 600.0, 400.0);
        let r = layout.legend.unwrap();
        assert!(r.0 > layout.frame.right() && r.0 + r.2 <= 600.0);
        let drawn = legend_rect(&check_svg(&render(&c, 600, 400)));
        assert!((drawn.0 - r.0).abs() < 0.01 && (drawn.1 - r.1).abs() < 0.01);
        // Too narrow to give up the width: it stays inside.
        let narrow = chart_layout(&c, 200.0, 300.0);
        assert!(narrow.legend.unwrap().0 < narrow.frame.right());
    }

    #[test]
    fn zero_line_only_when_range_spans_zero() {
        let spans = chart(vec![series(
            "a",
            vec![(-1.0, 1.0), (1.0, 2.0)],
            LineStyle::Solid,
        )]);
        assert!(render(&spans, 400, 300).contains("class=\"zero\""));
        let positive = chart(vec![series(
            "a",
            vec![(1.0, 1.0), (2.0, 2.0)],
            LineStyle::Solid,
        )]);
        assert!(!render(&positive, 400, 300).contains("class=\"zero\""));
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(
            esc("a<b & \"c\" > 'd'"),
            "a&lt;b &amp; &quot;c&quot; &gt; &apos;d&apos;"
        );
        assert_eq!(esc("x\u{0}y\tz"), "xy z");
        let mut c = chart(vec![
            series(
                "<one> & \"two\"",
                vec![(0.0, 0.0), (1.0, 1.0)],
                LineStyle::Solid,
            ),
            series("three", vec![(0.0, 1.0)], LineStyle::Markers),
        ]);
        c.title = "Load & <deflection>".into();
        c.y_label = "\"quoted\"".into();
        let doc = render(&c, 400, 300);
        check_svg(&doc);
        assert!(doc.contains("Load &amp; &lt;deflection&gt;"));
        assert!(doc.contains("&lt;one&gt; &amp; &quot;two&quot;"));
        assert!(doc.contains("&quot;quoted&quot;"));
    }

    #[test]
    fn panels_tile_charts() {
        let c = chart(vec![series(
            "a",
            vec![(0.0, 0.0), (1.0, 1.0)],
            LineStyle::Solid,
        )]);
        let doc = render_panels(&[c.clone(), c.clone(), c], 2, 300, 200);
        let tags = check_svg(&doc);
        let root = &tags[0].1;
        assert!(root.contains(&("width".into(), "600".into())));
        assert!(root.contains(&("height".into(), "400".into())));
        assert_eq!(doc.matches("<g transform=\"translate(").count(), 3);
        assert!(doc.contains("translate(0 200)"));
        check_svg(&render_panels(&[], 0, 300, 200));
        check_svg(&render_panels(&[chart(vec![])], 0, 0, 0));
    }

    fn heatmap(values: Vec<Vec<f64>>) -> Heatmap {
        Heatmap {
            title: "Pressure".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            x: (0..values.first().map_or(0, Vec::len))
                .map(|i| i as f64)
                .collect(),
            y: (0..values.len()).map(|i| i as f64 * 0.5).collect(),
            values,
            unit: "psi".into(),
            outline: vec![],
            equal_aspect: false,
        }
    }

    /// Fill colours of the cell rectangles.
    fn cell_fills(doc: &str) -> Vec<String> {
        let start = doc.find("class=\"cells\"").unwrap();
        let end = start + doc[start..].find("</g>").unwrap();
        doc[start..end]
            .split("fill=\"")
            .skip(1)
            .map(|s| s[..7].to_string())
            .collect()
    }

    #[test]
    fn colour_map_ends() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[10]);
        assert_eq!(viridis(0.5), VIRIDIS[5]);
        assert_eq!(viridis(-3.0), VIRIDIS[0]);
        assert_eq!(viridis(f64::NAN), VIRIDIS[0]);
    }

    #[test]
    fn heatmap_min_and_max_get_colour_map_ends_and_nan_is_blank() {
        let doc = render_heatmap(
            &heatmap(vec![vec![0.0, 10.0], vec![f64::NAN, 5.0]]),
            400,
            300,
        );
        check_svg(&doc);
        let fills = cell_fills(&doc);
        assert_eq!(fills.len(), 3, "NaN cell must not be drawn: {fills:?}");
        assert_eq!(fills[0], hex(VIRIDIS[0]));
        assert_eq!(fills[1], hex(VIRIDIS[10]));
        assert_eq!(fills[2], hex(VIRIDIS[5]));
        assert!(doc.contains(">psi</text>"));
        assert!(doc.contains("url(#viridis)"));
    }

    #[test]
    fn heatmap_merges_equal_cells_along_rows() {
        let doc = render_heatmap(&heatmap(vec![vec![1.0; 5], vec![2.0; 5]]), 400, 300);
        check_svg(&doc);
        assert_eq!(cell_fills(&doc).len(), 2);
    }

    #[test]
    fn heatmap_outline_and_equal_aspect() {
        let mut m = heatmap(vec![vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0]]);
        m.outline = vec![
            (0.0, 0.0),
            (2.0, 0.0),
            (f64::NAN, 1.0),
            (2.0, 3.0),
            (0.0, 3.0),
        ];
        m.equal_aspect = true;
        let doc = render_heatmap(&m, 600, 300);
        let tags = check_svg(&doc);
        let outline: Vec<_> = tags
            .iter()
            .filter(|(n, _)| n == "path")
            .flat_map(|(_, a)| a.iter().filter(|(k, _)| k == "d"))
            .collect();
        assert_eq!(outline.len(), 2);
        assert!(outline[0].1.starts_with('M') && outline[0].1.ends_with('Z'));
        assert_eq!(outline[0].1.matches('L').count(), 3);
    }

    #[test]
    fn heatmap_edge_cases_render_without_panic() {
        let mut cases = vec![
            heatmap(vec![]),
            heatmap(vec![vec![f64::NAN; 3]; 2]),
            heatmap(vec![vec![4.0]]),
            heatmap(vec![vec![2.0; 3]; 3]),
            heatmap(vec![vec![1e300, -1e300], vec![f64::INFINITY, 0.0]]),
        ];
        let mut ragged = heatmap(vec![vec![1.0, 2.0], vec![3.0]]);
        ragged.x = vec![0.0, f64::NAN, 2.0];
        cases.push(ragged);
        let mut reversed = heatmap(vec![vec![1.0, 2.0, 3.0]]);
        reversed.x = vec![3.0, 2.0, 1.0];
        cases.push(reversed);
        for mut m in cases {
            for equal_aspect in [false, true] {
                m.equal_aspect = equal_aspect;
                for (w, h) in [(500, 400), (0, 0), (40, 40)] {
                    check_svg(&render_heatmap(&m, w, h));
                }
            }
        }
    }
}
