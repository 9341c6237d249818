//! Line plots as PNG files, drawn without any font or graphics library: an RGB [`Canvas`]
//! with anti-aliased thick (optionally dashed) lines and text in the hand-made bitmap
//! [`font`], and a [`Figure`] of a grid of [`Panel`]s, each with a frame, grid lines, "nice"
//! ticks ([`nice_ticks`], steps 1, 2 or 5 times a power of ten) and their labels, a title and
//! axis labels, under a figure title and one legend box for the whole figure.
//!
//! Non-finite values are gaps: a series is drawn as the runs of consecutive finite points.

mod font;

use std::io::Write;
use std::path::Path;

/// A colour, 8 bits per channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// White.
    pub const WHITE: Rgb = Rgb(255, 255, 255);
    /// Black.
    pub const BLACK: Rgb = Rgb(0, 0, 0);

    /// `self` moved towards `other` by `t` in `[0, 1]`.
    fn mix(self, other: Rgb, t: f32) -> Rgb {
        let m = |a: u8, b: u8| (f32::from(a) + (f32::from(b) - f32::from(a)) * t).round() as u8;
        Rgb(m(self.0, other.0), m(self.1, other.1), m(self.2, other.2))
    }
}

/// Series colours that stay apart from one another, in order of use.
pub const PALETTE: [Rgb; 6] = [
    Rgb(31, 100, 200),
    Rgb(235, 120, 10),
    Rgb(20, 150, 70),
    Rgb(200, 30, 40),
    Rgb(130, 70, 180),
    Rgb(120, 120, 120),
];

/// An RGB image, rows top to bottom, pixel `(x, y)` covering `[x, x+1] x [y, y+1]`.
pub struct Canvas {
    width: usize,
    height: usize,
    pixels: Vec<u8>,
}

/// Where a text's origin `(x, y)` is: `h` is the fraction of its width left of the origin
/// (0 left-aligned, 0.5 centred, 1 right-aligned), `v` the fraction of its capital height
/// above it (0 top, 0.5 middle, 1 baseline).
#[derive(Clone, Copy, Debug)]
pub struct Anchor {
    /// Horizontal fraction, along the text.
    pub h: f64,
    /// Vertical fraction, across the text.
    pub v: f64,
}

impl Anchor {
    /// The origin at the top, centred.
    pub const TOP: Anchor = Anchor { h: 0.5, v: 0.0 };
    /// The origin at the middle of the left edge.
    pub const LEFT: Anchor = Anchor { h: 0.0, v: 0.5 };
    /// The origin at the middle of the right edge.
    pub const RIGHT: Anchor = Anchor { h: 1.0, v: 0.5 };
    /// The origin on the baseline, centred.
    pub const BASELINE: Anchor = Anchor { h: 0.5, v: 1.0 };
}

/// How a text is written.
#[derive(Clone, Copy, Debug)]
pub struct TextStyle {
    /// Pixels per font cell: whole numbers are crisp, others anti-aliased.
    pub size: f64,
    /// Ink.
    pub color: Rgb,
    /// Where the origin is on the text.
    pub anchor: Anchor,
    /// Turned a quarter turn anticlockwise (read from bottom to top).
    pub upward: bool,
}

impl TextStyle {
    /// Horizontal text in the figures' ink.
    pub const fn new(size: f64, anchor: Anchor) -> TextStyle {
        TextStyle {
            size,
            color: INK,
            anchor,
            upward: false,
        }
    }
}

/// Coverage (0..=1) of the pixels of a rectangle `[x0, x0 + w) x [y0, y0 + h)`, blended into
/// the canvas in one go so that overlapping shapes of one colour don't darken each other.
struct Mask {
    x0: i64,
    y0: i64,
    w: usize,
    h: usize,
    cov: Vec<f32>,
}

impl Mask {
    fn new(x0: i64, y0: i64, w: usize, h: usize) -> Mask {
        Mask {
            x0,
            y0,
            w,
            h,
            cov: vec![0.0; w * h],
        }
    }

    /// Adds the area of `[ax0, ax1] x [ay0, ay1]` (pixels) to the coverage, capped at 1.
    fn add_rect(&mut self, ax0: f64, ay0: f64, ax1: f64, ay1: f64) {
        let (px0, px1) = (
            (ax0.floor() as i64).max(self.x0),
            (ax1.ceil() as i64).min(self.x0 + self.w as i64),
        );
        let (py0, py1) = (
            (ay0.floor() as i64).max(self.y0),
            (ay1.ceil() as i64).min(self.y0 + self.h as i64),
        );
        for py in py0..py1 {
            let dy = ay1.min(py as f64 + 1.0) - ay0.max(py as f64);
            for px in px0..px1 {
                let dx = ax1.min(px as f64 + 1.0) - ax0.max(px as f64);
                let i = (py - self.y0) as usize * self.w + (px - self.x0) as usize;
                self.cov[i] = (self.cov[i] + (dx * dy) as f32).min(1.0);
            }
        }
    }

    /// Raises the coverage to that of a `width`-pixel line from `p` to `q` with round caps;
    /// `dash = Some((offset, on, period))` keeps only the parts whose arc length from the
    /// polyline's start, `offset` at `p`, is within `on` modulo `period`.
    fn add_segment(&mut self, p: [f64; 2], q: [f64; 2], width: f64, dash: Option<(f64, f64, f64)>) {
        let half = width / 2.0;
        let reach = half + 1.0;
        let px0 = ((p[0].min(q[0]) - reach).floor() as i64).max(self.x0);
        let px1 = ((p[0].max(q[0]) + reach).ceil() as i64).min(self.x0 + self.w as i64);
        let py0 = ((p[1].min(q[1]) - reach).floor() as i64).max(self.y0);
        let py1 = ((p[1].max(q[1]) + reach).ceil() as i64).min(self.y0 + self.h as i64);
        let d = [q[0] - p[0], q[1] - p[1]];
        let len2 = d[0] * d[0] + d[1] * d[1];
        let len = len2.sqrt();
        for py in py0..py1 {
            for px in px0..px1 {
                let c = [px as f64 + 0.5 - p[0], py as f64 + 0.5 - p[1]];
                let t = if len2 > 0.0 {
                    ((c[0] * d[0] + c[1] * d[1]) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                if let Some((offset, on, period)) = dash
                    && (offset + t * len).rem_euclid(period) >= on
                {
                    continue;
                }
                let e = [c[0] - t * d[0], c[1] - t * d[1]];
                let dist = (e[0] * e[0] + e[1] * e[1]).sqrt();
                let cov = (half + 0.5 - dist).clamp(0.0, 1.0) as f32;
                let i = (py - self.y0) as usize * self.w + (px - self.x0) as usize;
                self.cov[i] = self.cov[i].max(cov);
            }
        }
    }
}

impl Canvas {
    /// A `width` x `height` canvas filled with `background`.
    pub fn new(width: usize, height: usize, background: Rgb) -> Canvas {
        let mut pixels = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            pixels.extend([background.0, background.1, background.2]);
        }
        Canvas {
            width,
            height,
            pixels,
        }
    }

    /// Moves pixel `(x, y)` towards `color` by `alpha`; pixels outside are left alone.
    pub fn blend(&mut self, x: i64, y: i64, color: Rgb, alpha: f32) {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height || alpha <= 0.0 {
            return;
        }
        let i = 3 * (y as usize * self.width + x as usize);
        let old = Rgb(self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]);
        let new = old.mix(color, alpha.min(1.0));
        self.pixels[i..i + 3].copy_from_slice(&[new.0, new.1, new.2]);
    }

    fn paint(&mut self, mask: &Mask, color: Rgb) {
        for j in 0..mask.h {
            for i in 0..mask.w {
                let cov = mask.cov[j * mask.w + i];
                if cov > 0.0 {
                    self.blend(mask.x0 + i as i64, mask.y0 + j as i64, color, cov);
                }
            }
        }
    }

    /// Fills the pixels `x0..x1` x `y0..y1` (clipped to the canvas).
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, color: Rgb) {
        for y in y0.max(0)..y1.min(self.height as i64) {
            for x in x0.max(0)..x1.min(self.width as i64) {
                self.blend(x, y, color, 1.0);
            }
        }
    }

    /// The outline, 1 pixel wide, of the pixels `x0..x1` x `y0..y1`.
    pub fn stroke_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, color: Rgb) {
        self.fill_rect(x0, y0, x1, y0 + 1, color);
        self.fill_rect(x0, y1 - 1, x1, y1, color);
        self.fill_rect(x0, y0, x0 + 1, y1, color);
        self.fill_rect(x1 - 1, y0, x1, y1, color);
    }

    /// A polyline through `points` (pixel coordinates), `style.width` pixels wide, clipped to
    /// `clip = [x0, y0, x1, y1]`; a non-finite point breaks the line, a lone finite point
    /// is a dot.
    pub fn polyline(&mut self, points: &[[f64; 2]], style: &Style, clip: [i64; 4]) {
        let [x0, y0, x1, y1] = clip;
        let (x0, y0) = (x0.max(0), y0.max(0));
        let (x1, y1) = (x1.min(self.width as i64), y1.min(self.height as i64));
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        let mut mask = Mask::new(x0, y0, (x1 - x0) as usize, (y1 - y0) as usize);
        let finite = |p: &[f64; 2]| p[0].is_finite() && p[1].is_finite();
        let mut arc = 0.0;
        for run in points.split(|p| !finite(p)) {
            match run {
                [] => {}
                [p] => mask.add_segment(*p, *p, style.width, None),
                _ => {
                    for w in run.windows(2) {
                        let dash = style.dashed.then_some((
                            arc,
                            3.0 * style.width + 2.0,
                            5.0 * style.width + 3.0,
                        ));
                        mask.add_segment(w[0], w[1], style.width, dash);
                        arc += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
                    }
                }
            }
        }
        self.paint(&mask, style.color);
    }

    /// Width and capital height (pixels) of `text` at `size` pixels per font cell.
    pub fn text_size(text: &str, size: f64) -> (f64, f64) {
        let n = text.chars().count();
        let w = if n == 0 {
            0.0
        } else {
            (n * font::ADVANCE - (font::ADVANCE - font::WIDTH)) as f64 * size
        };
        (w, font::CAP as f64 * size)
    }

    /// Writes `text` at `(x, y)` in `style`.
    pub fn text(&mut self, x: f64, y: f64, text: &str, style: &TextStyle) {
        let TextStyle {
            size,
            color,
            anchor,
            upward,
        } = *style;
        let (w, h) = Canvas::text_size(text, size);
        // the top-left corner of the text along its own axes, on whole pixels
        let u0 = -anchor.h * w;
        let v0 = -anchor.v * h;
        let full = font::ROWS as f64 * size;
        let (bx0, by0, bw, bh) = if upward {
            ((x + v0).round(), (y - u0 - w).round(), full, w)
        } else {
            ((x + u0).round(), (y + v0).round(), w, full)
        };
        let mut mask = Mask::new(
            bx0 as i64 - 1,
            by0 as i64 - 1,
            bw.ceil() as usize + 2,
            bh.ceil() as usize + 2,
        );
        for (k, c) in text.chars().enumerate() {
            for row in 0..font::ROWS {
                for col in 0..font::WIDTH {
                    if !font::lit(c, col, row) {
                        continue;
                    }
                    let u = (k * font::ADVANCE + col) as f64 * size;
                    let v = row as f64 * size;
                    if upward {
                        // u runs up from the bottom of the box, v to the right
                        let (ax0, ay1) = (bx0 + v, by0 + bh - u);
                        mask.add_rect(ax0, ay1 - size, ax0 + size, ay1);
                    } else {
                        mask.add_rect(bx0 + u, by0 + v, bx0 + u + size, by0 + v + size);
                    }
                }
            }
        }
        self.paint(&mask, color);
    }

    /// The image as a PNG file (8-bit RGB).
    ///
    /// # Errors
    /// The encoder fails (it does not for a canvas that fits in memory).
    pub fn encode_png(&self) -> Result<Vec<u8>, String> {
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, self.width as u32, self.height as u32);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            encoder.set_compression(png::Compression::Fast);
            let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
            writer
                .write_image_data(&self.pixels)
                .map_err(|e| e.to_string())?;
            writer.finish().map_err(|e| e.to_string())?;
        }
        Ok(bytes)
    }

    /// Writes the image to `path` as PNG.
    ///
    /// # Errors
    /// The file cannot be written, named in the message.
    pub fn save_png(&self, path: &Path) -> Result<(), String> {
        let bytes = self.encode_png()?;
        std::fs::File::create(path)
            .and_then(|mut f| f.write_all(&bytes))
            .map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug)]
pub struct Style {
    /// Line colour.
    pub color: Rgb,
    /// Line width (pixels).
    pub width: f64,
    /// Dashed instead of solid.
    pub dashed: bool,
}

/// One curve: `y` against `x`, point by point (the shorter length counts).
#[derive(Clone, Debug)]
pub struct Series {
    /// The legend's name for it.
    pub label: String,
    /// How it is drawn.
    pub style: Style,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
}

/// One subplot: its curves, drawn in order (the last on top), and its labels.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Above the frame.
    pub title: String,
    /// Below the x tick labels, with the unit, e.g. `"time (s)"`.
    pub x_label: String,
    /// Left of the y tick labels, read upward, with the unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
}

/// A figure: a title, one legend for all panels, and `rows` x `cols` panels filled row by
/// row.
#[derive(Clone, Debug)]
pub struct Figure {
    /// Image width (pixels).
    pub width: usize,
    /// Image height (pixels).
    pub height: usize,
    /// At the top, centred.
    pub title: String,
    /// Below the title, a legend box: a swatch and a name per series label, in order of
    /// first appearance in the panels.
    pub legend: bool,
    /// Rows of panels.
    pub rows: usize,
    /// Columns of panels.
    pub cols: usize,
    /// The panels, row by row (extra ones are not drawn).
    pub panels: Vec<Panel>,
}

/// Axis ticks: the axis runs from `lo` to `hi`, both multiples of `step`.
#[derive(Clone, Debug, PartialEq)]
pub struct Ticks {
    /// Start of the axis.
    pub lo: f64,
    /// End of the axis.
    pub hi: f64,
    /// 1, 2 or 5 times a power of ten.
    pub step: f64,
    /// The tick values, `lo` to `hi` by `step`.
    pub values: Vec<f64>,
}

impl Ticks {
    /// Decimals enough to tell the ticks apart.
    fn decimals(&self) -> usize {
        (-self.step.log10().floor()).max(0.0) as usize
    }

    /// The label of tick value `v`.
    pub fn label(&self, v: f64) -> String {
        let s = format!("{:.*}", self.decimals(), v);
        // no "-0" or "-0.0"
        if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
            s[1..].to_string()
        } else {
            s
        }
    }
}

/// The smallest 1-2-5 step whose multiples cover `[lo, hi]` in at most `max_intervals`
/// intervals, and those multiples. Non-finite or reversed bounds give `[0, 1]`; an empty
/// range (`lo == hi`) is widened around the value.
pub fn nice_ticks(lo: f64, hi: f64, max_intervals: usize) -> Ticks {
    let (mut lo, mut hi) = if lo.is_finite() && hi.is_finite() && lo <= hi {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    if hi - lo <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo, hi) = (lo - pad, hi + pad);
    }
    let max_intervals = max_intervals.max(1) as i64;
    let raw = (hi - lo) / max_intervals as f64;
    let mut exponent = raw.log10().floor() as i32;
    // index into the mantissas 1, 2, 5: start at the first step not below `raw`
    let mut m = [1.0, 2.0, 5.0]
        .iter()
        .position(|&m| m * 10f64.powi(exponent) >= raw * (1.0 - 1e-9))
        .unwrap_or(3);
    loop {
        if m == 3 {
            (m, exponent) = (0, exponent + 1);
        }
        let step = [1.0, 2.0, 5.0][m] * 10f64.powi(exponent);
        let (k0, k1) = (
            (lo / step + 1e-9).floor() as i64,
            (hi / step - 1e-9).ceil() as i64,
        );
        if k1 - k0 <= max_intervals {
            return Ticks {
                lo: k0 as f64 * step,
                hi: k1 as f64 * step,
                step,
                values: (k0..=k1).map(|k| k as f64 * step).collect(),
            };
        }
        m += 1;
    }
}

/// The smallest and largest finite values, or `(inf, -inf)` if there are none.
fn finite_range<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        })
}

/// The map from data to pixels of one panel: the frame `[x0, y0, x1, y1]` (pixels) shows
/// `x_ticks.lo..x_ticks.hi` left to right and `y_ticks.lo..y_ticks.hi` bottom to top.
pub struct Axes {
    /// The frame's inside, pixel edges.
    pub frame: [f64; 4],
    /// The x axis.
    pub x_ticks: Ticks,
    /// The y axis.
    pub y_ticks: Ticks,
}

impl Axes {
    /// Pixel column of abscissa `x`.
    pub fn px(&self, x: f64) -> f64 {
        let t = &self.x_ticks;
        self.frame[0] + (x - t.lo) / (t.hi - t.lo) * (self.frame[2] - self.frame[0])
    }

    /// Pixel row of ordinate `y`.
    pub fn py(&self, y: f64) -> f64 {
        let t = &self.y_ticks;
        self.frame[3] - (y - t.lo) / (t.hi - t.lo) * (self.frame[3] - self.frame[1])
    }

    /// Draws `series` inside the frame.
    pub fn draw_series(&self, canvas: &mut Canvas, series: &Series) {
        let points: Vec<[f64; 2]> = series
            .x
            .iter()
            .zip(&series.y)
            .map(|(&x, &y)| [self.px(x), self.py(y)])
            .collect();
        let f = self.frame;
        let clip = [
            f[0].floor() as i64,
            f[1].floor() as i64,
            f[2].ceil() as i64,
            f[3].ceil() as i64,
        ];
        canvas.polyline(&points, &series.style, clip);
    }
}

/// Text sizes (pixels per font cell) and colours of a figure.
const TITLE_SIZE: f64 = 3.0;
/// Panel titles and the legend.
const LABEL_SIZE: f64 = 2.0;
/// Tick labels and axis labels.
const TICK_SIZE: f64 = 1.5;
/// Grid lines.
const GRID: Rgb = Rgb(225, 225, 225);
/// The zero line, when zero is inside the y range.
const ZERO: Rgb = Rgb(165, 165, 165);
/// Frame, ticks and text.
const INK: Rgb = Rgb(30, 30, 30);

impl Panel {
    /// The axes of the panel for the frame `[x0, y0, x1, y1]`, from its finite data.
    pub fn axes(&self, frame: [f64; 4]) -> Axes {
        let (xlo, xhi) = finite_range(self.series.iter().flat_map(|s| &s.x));
        let (ylo, yhi) = finite_range(self.series.iter().flat_map(|s| &s.y));
        let nx = ((frame[2] - frame[0]) / 45.0).floor().max(2.0) as usize;
        let ny = ((frame[3] - frame[1]) / 30.0).floor().max(2.0) as usize;
        Axes {
            frame,
            x_ticks: nice_ticks(xlo, xhi, nx),
            y_ticks: nice_ticks(ylo, yhi, ny),
        }
    }

    /// Draws the panel with its frame's inside at `frame`: grid, curves, frame, ticks, labels.
    pub fn draw(&self, canvas: &mut Canvas, frame: [f64; 4]) {
        let axes = self.axes(frame);
        let [x0, y0, x1, y1] = frame.map(|v| v.round() as i64);
        for &v in &axes.x_ticks.values {
            let x = axes.px(v).round() as i64;
            canvas.fill_rect(x, y0, x + 1, y1, GRID);
        }
        for &v in &axes.y_ticks.values {
            let y = axes.py(v).round() as i64;
            let color = if v == 0.0 { ZERO } else { GRID };
            canvas.fill_rect(x0, y, x1, y + 1, color);
        }
        for s in &self.series {
            axes.draw_series(canvas, s);
        }
        canvas.stroke_rect(x0 - 1, y0 - 1, x1 + 1, y1 + 1, INK);
        let tick = 5;
        for &v in &axes.x_ticks.values {
            let x = axes.px(v).round() as i64;
            canvas.fill_rect(x, y1, x + 1, y1 + tick, INK);
            let label = axes.x_ticks.label(v);
            canvas.text(
                x as f64 + 0.5,
                (y1 + tick + 3) as f64,
                &label,
                &TextStyle::new(TICK_SIZE, Anchor::TOP),
            );
        }
        let mut widest: f64 = 0.0;
        for &v in &axes.y_ticks.values {
            let y = axes.py(v).round() as i64;
            canvas.fill_rect(x0 - tick, y, x0, y + 1, INK);
            let label = axes.y_ticks.label(v);
            widest = widest.max(Canvas::text_size(&label, TICK_SIZE).0);
            canvas.text(
                (x0 - tick - 3) as f64,
                y as f64 + 0.5,
                &label,
                &TextStyle::new(TICK_SIZE, Anchor::RIGHT),
            );
        }
        let (_, cap) = Canvas::text_size("0", TICK_SIZE);
        let below = y1 as f64 + tick as f64 + 3.0 + font::ROWS as f64 * TICK_SIZE + 4.0;
        canvas.text(
            (x0 + x1) as f64 / 2.0,
            below,
            &self.x_label,
            &TextStyle::new(TICK_SIZE, Anchor::TOP),
        );
        let left = x0 as f64 - tick as f64 - 3.0 - widest - 8.0 - cap;
        let style = TextStyle {
            upward: true,
            ..TextStyle::new(TICK_SIZE, Anchor { h: 0.5, v: 0.0 })
        };
        canvas.text(left, (y0 + y1) as f64 / 2.0, &self.y_label, &style);
        canvas.text(
            (x0 + x1) as f64 / 2.0,
            y0 as f64 - 8.0,
            &self.title,
            &TextStyle::new(LABEL_SIZE, Anchor::BASELINE),
        );
    }
}

impl Figure {
    /// The figure as an image.
    pub fn render(&self) -> Canvas {
        let mut canvas = Canvas::new(self.width, self.height, Rgb::WHITE);
        let w = self.width as f64;
        // the title shrinks to fit the width
        let fit = (w - 40.0) / Canvas::text_size(&self.title, 1.0).0.max(1.0);
        canvas.text(
            w / 2.0,
            14.0,
            &self.title,
            &TextStyle::new(TITLE_SIZE.min(fit), Anchor::TOP),
        );
        let top = 14.0 + TITLE_SIZE * font::ROWS as f64 + 8.0;
        let legend_bottom = self.draw_legend(&mut canvas, top);
        // each cell: panel title above, tick and axis labels below and left
        let (left, right, above, below) = (80.0, 18.0, 34.0, 50.0);
        let grid_top = legend_bottom + 6.0;
        let (rows, cols) = (self.rows.max(1), self.cols.max(1));
        let cell_w = w / cols as f64;
        let cell_h = (self.height as f64 - grid_top) / rows as f64;
        for (i, panel) in self.panels.iter().take(rows * cols).enumerate() {
            let (r, c) = ((i / cols) as f64, (i % cols) as f64);
            let (cx, cy) = (c * cell_w, grid_top + r * cell_h);
            let frame = [
                (cx + left).round(),
                (cy + above).round(),
                (cx + cell_w - right).round(),
                (cy + cell_h - below).round(),
            ];
            if frame[2] - frame[0] >= 4.0 && frame[3] - frame[1] >= 4.0 {
                panel.draw(&mut canvas, frame);
            }
        }
        canvas
    }

    /// The legend box, centred below `top`, entries in one row; returns its bottom edge.
    fn draw_legend(&self, canvas: &mut Canvas, top: f64) -> f64 {
        let mut entries: Vec<(&str, Style)> = Vec::new();
        for s in self.panels.iter().flat_map(|p| &p.series) {
            if !entries.iter().any(|(l, _)| *l == s.label) {
                entries.push((&s.label, s.style));
            }
        }
        if !self.legend || entries.is_empty() {
            return top;
        }
        let (swatch, gap, pad) = (36.0, 24.0, 10.0);
        let widths: Vec<f64> = entries
            .iter()
            .map(|(l, _)| swatch + 8.0 + Canvas::text_size(l, LABEL_SIZE).0)
            .collect();
        let total = widths.iter().sum::<f64>() + gap * (widths.len() - 1) as f64 + 2.0 * pad;
        let height = LABEL_SIZE * font::ROWS as f64 + 2.0 * pad;
        let x0 = ((self.width as f64 - total) / 2.0).round();
        let y0 = top.round();
        let (l, t, r, b) = (
            x0 as i64,
            y0 as i64,
            (x0 + total) as i64,
            (y0 + height) as i64,
        );
        canvas.fill_rect(l, t, r, b, Rgb(250, 250, 250));
        canvas.stroke_rect(l, t, r, b, Rgb(150, 150, 150));
        let mid = y0 + pad + LABEL_SIZE * font::CAP as f64 / 2.0;
        let mut x = x0 + pad;
        for ((label, style), w) in entries.iter().zip(&widths) {
            let clip = [0, 0, self.width as i64, self.height as i64];
            canvas.polyline(&[[x, mid], [x + swatch, mid]], style, clip);
            canvas.text(
                x + swatch + 8.0,
                mid,
                label,
                &TextStyle::new(LABEL_SIZE, Anchor::LEFT),
            );
            x += w + gap;
        }
        y0 + height
    }

    /// Renders the figure and writes it to `path` as PNG.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn save_png(&self, path: &Path) -> Result<(), String> {
        self.render().save_png(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BLUE: Style = Style {
        color: Rgb(0, 0, 255),
        width: 2.0,
        dashed: false,
    };

    fn series(x: Vec<f64>, y: Vec<f64>) -> Series {
        Series {
            label: "s".into(),
            style: BLUE,
            x,
            y,
        }
    }

    impl Canvas {
        /// Width (pixels).
        fn width(&self) -> usize {
            self.width
        }

        /// Height (pixels).
        fn height(&self) -> usize {
            self.height
        }

        /// The colour of pixel `(x, y)`.
        ///
        /// # Panics
        /// `(x, y)` is outside the canvas.
        fn get(&self, x: usize, y: usize) -> Rgb {
            assert!(
                x < self.width && y < self.height,
                "pixel ({x}, {y}) outside"
            );
            let i = 3 * (y * self.width + x);
            Rgb(self.pixels[i], self.pixels[i + 1], self.pixels[i + 2])
        }
    }

    fn count(canvas: &Canvas, pred: impl Fn(Rgb) -> bool) -> usize {
        let mut n = 0;
        for y in 0..canvas.height() {
            for x in 0..canvas.width() {
                n += usize::from(pred(canvas.get(x, y)));
            }
        }
        n
    }

    fn bluish(c: Rgb) -> bool {
        c.2 > 200 && c.0 < 150
    }

    fn axes() -> Axes {
        Axes {
            frame: [10.0, 10.0, 110.0, 60.0],
            x_ticks: nice_ticks(0.0, 1.0, 5),
            y_ticks: nice_ticks(0.0, 1.0, 5),
        }
    }

    #[test]
    fn ticks_are_1_2_5_steps_covering_the_range() {
        for &(lo, hi) in &[
            (0.0, 1.0),
            (-61.8, 14.0),
            (0.013, 0.0171),
            (-1e5, 3e5),
            (2.5, 2.5000001),
            (-7.0, -3.0),
        ] {
            for target in [3, 5, 8] {
                let t = nice_ticks(lo, hi, target);
                let slack = 1e-9 * t.step;
                assert!(
                    t.lo <= lo + slack && t.hi >= hi - slack,
                    "{t:?} does not cover {lo}..{hi}"
                );
                let mantissa = t.step / 10f64.powf(t.step.log10().floor());
                assert!(
                    [1.0, 2.0, 5.0, 10.0]
                        .iter()
                        .any(|m| (mantissa - m).abs() < 1e-9),
                    "step {}",
                    t.step
                );
                let n = t.values.len() - 1;
                assert!(n >= 1 && n <= target, "{n} intervals for {target}");
                assert!(
                    (t.values[0] - t.lo).abs() < 1e-12
                        && (t.values[n] - t.hi).abs() < 1e-9 * t.hi.abs().max(1.0)
                );
                // no smaller 1-2-5 step fits
                let prev = t.step
                    * if (mantissa - 5.0).abs() < 1e-9 {
                        0.4
                    } else {
                        0.5
                    };
                let n_prev = (hi / prev - 1e-9).ceil() - (lo / prev + 1e-9).floor();
                assert!(n_prev > target as f64, "{lo}..{hi}: step {prev} fits too");
                for w in t.values.windows(2) {
                    assert!((w[1] - w[0] - t.step).abs() < 1e-6 * t.step);
                }
            }
        }
        let t = nice_ticks(-61.8, 14.0, 5);
        assert_eq!((t.lo, t.hi, t.step), (-80.0, 20.0, 20.0));
        assert_eq!(t.label(-20.0), "-20");
        // a range on whole steps gets no extra step
        let t = nice_ticks(0.0, 1.0, 5);
        assert_eq!((t.lo, t.values.len()), (0.0, 6));
        assert!((t.hi - 1.0).abs() < 1e-15);
        let t = nice_ticks(0.0, 1.1, 6);
        assert!((t.step - 0.2).abs() < 1e-15);
        assert_eq!(t.label(0.6000000000000001), "0.6");
        assert_eq!(t.label(-1e-17), "0.0");
    }

    #[test]
    fn degenerate_ranges_do_not_divide_by_zero() {
        for (lo, hi) in [
            (3.0, 3.0),
            (0.0, 0.0),
            (f64::INFINITY, f64::NEG_INFINITY),
            (f64::NAN, 1.0),
        ] {
            let t = nice_ticks(lo, hi, 5);
            assert!(
                t.hi > t.lo && t.step > 0.0 && t.step.is_finite(),
                "{lo} {hi}: {t:?}"
            );
            if lo.is_finite() && lo == hi {
                assert!(t.lo < lo && t.hi > lo);
            }
        }
    }

    #[test]
    fn a_horizontal_series_lands_on_its_row() {
        let mut canvas = Canvas::new(120, 70, Rgb::WHITE);
        let a = axes();
        a.draw_series(&mut canvas, &series(vec![0.0, 1.0], vec![0.5, 0.5]));
        let row = a.py(0.5); // 35.0: the line covers rows 34 and 35 fully
        assert_eq!(row, 35.0);
        for x in 12..108 {
            assert_eq!(canvas.get(x, 34), BLUE.color, "x {x}");
            assert_eq!(canvas.get(x, 35), BLUE.color, "x {x}");
            assert_eq!(canvas.get(x, 32), Rgb::WHITE, "x {x}");
            assert_eq!(canvas.get(x, 37), Rgb::WHITE, "x {x}");
        }
        // clipped to the frame
        assert_eq!(canvas.get(5, 35), Rgb::WHITE);
        assert_eq!(canvas.get(115, 35), Rgb::WHITE);
    }

    #[test]
    fn nan_points_are_gaps() {
        let mut canvas = Canvas::new(120, 70, Rgb::WHITE);
        let a = axes();
        let x: Vec<f64> = (0..=10).map(|i| f64::from(i) / 10.0).collect();
        let mut y = vec![0.5; 11];
        y[5] = f64::NAN;
        a.draw_series(&mut canvas, &series(x, y));
        // x = 0.4 .. 0.6 is pixels 50 .. 70: nothing drawn in the middle
        assert_eq!(canvas.get(60, 34), Rgb::WHITE);
        assert_eq!(canvas.get(60, 35), Rgb::WHITE);
        assert_eq!(canvas.get(30, 35), BLUE.color);
        assert_eq!(canvas.get(90, 35), BLUE.color);
    }

    #[test]
    fn all_nan_and_constant_series_do_not_panic() {
        let nan = Panel {
            title: "nan".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![series(vec![f64::NAN; 4], vec![f64::NAN; 4])],
        };
        let constant = Panel {
            series: vec![series(vec![1.0; 4], vec![2.0; 4])],
            ..nan.clone()
        };
        let empty = Panel::default();
        let figure = Figure {
            width: 400,
            height: 300,
            title: "degenerate".into(),
            legend: false,
            rows: 2,
            cols: 2,
            panels: vec![nan, constant, empty],
        };
        let canvas = figure.render();
        // the constant series is a dot in the middle of its panel
        assert!(count(&canvas, bluish) > 0);
    }

    #[test]
    fn dashed_lines_have_gaps() {
        let mut canvas = Canvas::new(120, 70, Rgb::WHITE);
        let a = axes();
        let mut s = series(vec![0.0, 1.0], vec![0.5, 0.5]);
        s.style.dashed = true;
        a.draw_series(&mut canvas, &s);
        let on = (10..110)
            .filter(|&x| canvas.get(x, 35) == BLUE.color)
            .count();
        assert!(on > 30 && on < 80, "{on} of 100 pixels on");
    }

    #[test]
    fn text_draws_inside_its_box() {
        let mut canvas = Canvas::new(100, 40, Rgb::WHITE);
        let text = "Ag 1.5";
        let style = TextStyle {
            color: Rgb::BLACK,
            ..TextStyle::new(2.0, Anchor { h: 0.0, v: 0.0 })
        };
        canvas.text(10.0, 10.0, text, &style);
        let (w, _) = Canvas::text_size(text, 2.0);
        assert_eq!(w, 70.0);
        let mut inside = 0;
        for y in 0..40 {
            for x in 0..100 {
                let ink = canvas.get(x, y) != Rgb::WHITE;
                let in_box = (10..80).contains(&x) && (10..10 + 18).contains(&y);
                assert!(!ink || in_box, "ink at ({x}, {y})");
                inside += usize::from(ink);
            }
        }
        assert!(inside > 100, "{inside} pixels of ink");
        // size 2 is crisp: every pixel is ink or background
        assert_eq!(count(&canvas, |c| c != Rgb::WHITE && c != Rgb::BLACK), 0);
        // upward text fills a box turned a quarter turn
        let mut canvas = Canvas::new(40, 100, Rgb::WHITE);
        let up = TextStyle {
            upward: true,
            ..style
        };
        canvas.text(10.0, 90.0, text, &up);
        for y in 0..100 {
            for x in 0..40 {
                if canvas.get(x, y) != Rgb::WHITE {
                    assert!(
                        (10..28).contains(&x) && (20..90).contains(&y),
                        "ink at ({x}, {y})"
                    );
                }
            }
        }
        assert!(count(&canvas, |c| c == Rgb::BLACK) > 100);
    }

    #[test]
    fn png_decodes_back() {
        let mut canvas = Canvas::new(37, 21, Rgb(10, 20, 30));
        canvas.fill_rect(3, 4, 5, 6, Rgb(200, 100, 50));
        let bytes = canvas.encode_png().unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (37, 21));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(&buf[..3], &[10, 20, 30]);
        let i = 3 * (4 * 37 + 3);
        assert_eq!(&buf[i..i + 3], &[200, 100, 50]);
        assert_eq!(&buf[..info.buffer_size()], &canvas.pixels[..]);
    }

    #[test]
    fn a_figure_has_its_size_and_ink() {
        let x: Vec<f64> = (0..50).map(|i| f64::from(i) * 0.02).collect();
        let y: Vec<f64> = x.iter().map(|t| (6.0 * t).sin() * 30.0).collect();
        let panel = Panel {
            title: "knee theta1".into(),
            x_label: "time (s)".into(),
            y_label: "angle (deg)".into(),
            series: vec![series(x, y)],
        };
        let figure = Figure {
            width: 600,
            height: 450,
            title: "Test".into(),
            legend: true,
            rows: 2,
            cols: 2,
            panels: vec![panel.clone(), panel.clone(), panel.clone(), panel],
        };
        let canvas = figure.render();
        assert_eq!((canvas.width(), canvas.height()), (600, 450));
        assert!(count(&canvas, bluish) > 4 * 200);
        assert!(count(&canvas, |c| c == INK) > 1500);
    }
}
