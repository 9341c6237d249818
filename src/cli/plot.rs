//! Line plots as PNG files, drawn by `plotters` on its bitmap backend with the DejaVu Sans
//! font embedded in the program (the `dejavu` crate), so no system font is needed, and
//! encoded by the `png` crate: a [`Figure`] of a grid of [`Panel`]s, each with a frame,
//! grid lines, "nice" ticks ([`nice_ticks`], steps 1, 2 or 5 times a power of ten) and
//! their labels, a title and axis labels, under a figure title and one legend box for the
//! whole figure.
//!
//! Non-finite values are gaps: a series is drawn as the runs of consecutive finite points.

use std::io::Write;
use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::FontStyle;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A colour, 8 bits per channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// Black.
    pub const BLACK: Rgb = Rgb(0, 0, 0);

    /// As plotters' colour.
    fn color(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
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

/// How a series is drawn.
#[derive(Clone, Copy, Debug)]
pub struct Style {
    /// Line colour.
    pub color: Rgb,
    /// Line width (pixels, rounded to whole pixels).
    pub width: f64,
    /// Dashed instead of solid.
    pub dashed: bool,
}

impl Style {
    /// The stroke of the line.
    fn stroke(&self) -> ShapeStyle {
        ShapeStyle {
            color: self.color.color().to_rgba(),
            filled: true,
            stroke_width: self.width.round().max(1.0) as u32,
        }
    }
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

impl Series {
    /// The runs of consecutive points whose coordinates are both finite.
    fn runs(&self) -> Vec<Vec<(f64, f64)>> {
        let mut runs = vec![Vec::new()];
        for (&x, &y) in self.x.iter().zip(&self.y) {
            if x.is_finite() && y.is_finite() {
                runs.last_mut().expect("a run").push((x, y));
            } else if !runs.last().expect("a run").is_empty() {
                runs.push(Vec::new());
            }
        }
        runs.retain(|r| !r.is_empty());
        runs
    }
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
    /// Shaded bands between two curves (e.g. mean ± SD), drawn under the curves.
    pub bands: Vec<Band>,
    /// Vertical lines (e.g. a stance/swing boundary), drawn under the curves.
    pub marks: Vec<Mark>,
}

/// A shaded band between `lo` and `hi` against `x` (non-finite points are gaps).
#[derive(Clone, Debug)]
pub struct Band {
    /// Fill colour.
    pub color: Rgb,
    /// Opacity, 0 to 1.
    pub opacity: f64,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Lower edge.
    pub lo: Vec<f64>,
    /// Upper edge.
    pub hi: Vec<f64>,
}

/// A vertical line across a panel at `x`.
#[derive(Clone, Copy, Debug)]
pub struct Mark {
    /// Where.
    pub x: f64,
    /// How it is drawn.
    pub style: Style,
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

/// Text sizes (pixels) and colours of a figure.
const TITLE_SIZE: f64 = 22.0;
/// Panel titles and the legend.
const LABEL_SIZE: f64 = 16.0;
/// Tick labels and axis labels.
const TICK_SIZE: f64 = 12.0;
/// Grid lines.
const GRID: Rgb = Rgb(225, 225, 225);
/// The zero line, when zero is inside the y range.
const ZERO: Rgb = Rgb(165, 165, 165);
/// Frame, ticks and text.
const INK: Rgb = Rgb(30, 30, 30);
/// [`INK`] as plotters' colour.
const INK_COLOR: RGBColor = RGBColor(INK.0, INK.1, INK.2);

/// The font family every text is written in (DejaVu Sans, registered once).
const FAMILY: &str = "sans-serif";

/// Registers the embedded DejaVu Sans as [`FAMILY`] (plotters' font table is global).
fn register_font() -> Result<(), String> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        result = plotters::style::register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular())
            .map_err(|_| "the embedded DejaVu Sans font does not load".to_string());
    });
    result
}

/// Text of `size` pixels in the figures' ink, at `pos` of the text.
fn text_style(size: f64, pos: Pos) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font())
        .color(&INK_COLOR)
        .pos(pos)
}

/// Text of `size` pixels in the figures' ink, placed where plotters places it.
fn ink(size: f64) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font()).color(&INK_COLOR)
}

/// What goes wrong while drawing, as a message.
fn drawing<E: std::fmt::Debug>(e: E) -> String {
    format!("drawing failed: {e:?}")
}

impl Panel {
    /// The ticks of the x and y axes for a frame of `width` x `height` pixels, from the
    /// panel's finite data.
    pub fn ticks(&self, width: f64, height: f64) -> (Ticks, Ticks) {
        let xs = self.series.iter().flat_map(|s| &s.x);
        let (xlo, xhi) = finite_range(xs.chain(self.bands.iter().flat_map(|b| &b.x)));
        let ys = self.series.iter().flat_map(|s| &s.y);
        let band_ys = self.bands.iter().flat_map(|b| b.lo.iter().chain(&b.hi));
        let (ylo, yhi) = finite_range(ys.chain(band_ys));
        let nx = (width / 45.0).floor().max(2.0) as usize;
        let ny = (height / 30.0).floor().max(2.0) as usize;
        (nice_ticks(xlo, xhi, nx), nice_ticks(ylo, yhi, ny))
    }

    /// Draws the panel into `area`: title, grid, zero line, curves, frame, ticks, labels.
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (left, right, above, below) = (70u32, 18u32, 34u32, 42u32);
        let (w, h) = area.dim_in_pixel();
        if w <= left + right + 4 || h <= above + below + 4 {
            return Ok(());
        }
        let (xt, yt) = self.ticks(f64::from(w - left - right), f64::from(h - above - below));
        let mut chart = ChartBuilder::on(area)
            .caption(
                &self.title,
                text_style(LABEL_SIZE, Pos::new(HPos::Center, VPos::Top)),
            )
            .margin_right(right)
            .x_label_area_size(below)
            .y_label_area_size(left)
            .build_cartesian_2d(xt.lo..xt.hi, yt.lo..yt.hi)
            .map_err(drawing)?;
        let x_label = |v: &f64| xt.label(*v);
        let y_label = |v: &f64| yt.label(*v);
        chart
            .configure_mesh()
            .x_labels(xt.values.len())
            .y_labels(yt.values.len())
            .x_label_formatter(&x_label)
            .y_label_formatter(&y_label)
            .bold_line_style(GRID.color())
            .light_line_style(TRANSPARENT)
            .axis_style(INK.color())
            .label_style(ink(TICK_SIZE))
            .axis_desc_style(ink(TICK_SIZE))
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .draw()
            .map_err(drawing)?;
        if yt.lo < 0.0 && 0.0 < yt.hi {
            chart
                .draw_series(LineSeries::new([(xt.lo, 0.0), (xt.hi, 0.0)], ZERO.color()))
                .map_err(drawing)?;
        }
        for b in &self.bands {
            let color = b.color.color().mix(b.opacity.clamp(0.0, 1.0));
            let n = b.x.len().min(b.lo.len()).min(b.hi.len());
            let ok = |i: usize| b.x[i].is_finite() && b.lo[i].is_finite() && b.hi[i].is_finite();
            let mut i = 0;
            while i < n {
                if !ok(i) {
                    i += 1;
                    continue;
                }
                let start = i;
                while i < n && ok(i) {
                    i += 1;
                }
                let mut outline: Vec<(f64, f64)> = (start..i).map(|k| (b.x[k], b.hi[k])).collect();
                outline.extend((start..i).rev().map(|k| (b.x[k], b.lo[k])));
                if outline.len() >= 4 {
                    chart
                        .draw_series([Polygon::new(outline, color.filled())])
                        .map_err(drawing)?;
                }
            }
        }
        for m in &self.marks {
            if m.x.is_finite() {
                let line = [(m.x, yt.lo), (m.x, yt.hi)];
                if m.style.dashed {
                    let dashes = DashedLineSeries::new(line, 8, 5, m.style.stroke());
                    chart.draw_series(dashes).map_err(drawing)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(line, m.style.stroke()))
                        .map_err(drawing)?;
                }
            }
        }
        for s in &self.series {
            for run in s.runs() {
                if s.style.dashed {
                    let dashes = DashedLineSeries::new(run, 8, 5, s.style.stroke());
                    chart.draw_series(dashes).map_err(drawing)?;
                } else if run.len() == 1 {
                    // a lone point: a dot of the line's width
                    let r = s.style.stroke().stroke_width.div_ceil(2).max(1);
                    let dot = Circle::new(run[0], r, s.style.stroke().filled());
                    chart.draw_series([dot]).map_err(drawing)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(run, s.style.stroke()))
                        .map_err(drawing)?;
                }
            }
        }
        // the frame, on top of the curves' ends
        let frame = [(xt.lo, yt.lo), (xt.hi, yt.hi)];
        chart
            .draw_series([Rectangle::new(frame, INK_COLOR)])
            .map_err(drawing)?;
        Ok(())
    }
}

impl Figure {
    /// The figure as RGB pixels, rows top to bottom (`3 · width · height` bytes).
    ///
    /// # Errors
    /// The font does not load, or plotters fails to draw.
    pub fn render(&self) -> Result<Vec<u8>, String> {
        register_font()?;
        let mut pixels = vec![255; 3 * self.width * self.height];
        {
            let size = (self.width as u32, self.height as u32);
            let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
            root.fill(&WHITE).map_err(drawing)?;
            let w = self.width as f64;
            // the title shrinks to fit the width
            let font = text_style(TITLE_SIZE, Pos::new(HPos::Left, VPos::Top));
            let (tw, _) = root
                .estimate_text_size(&self.title, &font)
                .map_err(drawing)?;
            let size = TITLE_SIZE * ((w - 40.0) / f64::from(tw.max(1))).min(1.0);
            let style = text_style(size, Pos::new(HPos::Center, VPos::Top));
            root.draw(&Text::new(
                self.title.as_str(),
                ((w / 2.0) as i32, 14),
                style,
            ))
            .map_err(drawing)?;
            let top = 14.0 + TITLE_SIZE + 12.0;
            let legend_bottom = self.draw_legend(&root, top)?;
            let grid_top = (legend_bottom + 6.0).round() as u32;
            let (_, grid) = root.split_vertically(grid_top);
            let (rows, cols) = (self.rows.max(1), self.cols.max(1));
            for (panel, area) in self.panels.iter().zip(grid.split_evenly((rows, cols))) {
                panel.draw(&area)?;
            }
            root.present().map_err(drawing)?;
        }
        Ok(pixels)
    }

    /// The legend box, centred below `top`, entries in one row; returns its bottom edge.
    fn draw_legend<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        top: f64,
    ) -> Result<f64, String> {
        let mut entries: Vec<(&str, Style)> = Vec::new();
        for s in self.panels.iter().flat_map(|p| &p.series) {
            if !entries.iter().any(|(l, _)| *l == s.label) {
                entries.push((&s.label, s.style));
            }
        }
        if !self.legend || entries.is_empty() {
            return Ok(top);
        }
        let font = text_style(LABEL_SIZE, Pos::new(HPos::Left, VPos::Top));
        let (swatch, gap, pad) = (36.0, 24.0, 10.0);
        let mut widths = Vec::new();
        for (label, _) in &entries {
            let (w, _) = root.estimate_text_size(label, &font).map_err(drawing)?;
            widths.push(swatch + 8.0 + f64::from(w));
        }
        let total = widths.iter().sum::<f64>() + gap * (widths.len() - 1) as f64 + 2.0 * pad;
        let height = LABEL_SIZE + 2.0 * pad;
        let x0 = ((self.width as f64 - total) / 2.0).round();
        let y0 = top.round();
        let corners = [
            (x0 as i32, y0 as i32),
            ((x0 + total) as i32, (y0 + height) as i32),
        ];
        root.draw(&Rectangle::new(corners, RGBColor(250, 250, 250).filled()))
            .map_err(drawing)?;
        root.draw(&Rectangle::new(corners, RGBColor(150, 150, 150)))
            .map_err(drawing)?;
        let mid = (y0 + pad + LABEL_SIZE / 2.0) as i32;
        let mut x = x0 + pad;
        for ((label, style), w) in entries.iter().zip(&widths) {
            let line = [(x as i32, mid), ((x + swatch) as i32, mid)];
            if style.dashed {
                root.draw(&DashedPathElement::new(line, 8, 5, style.stroke()))
                    .map_err(drawing)?;
            } else {
                root.draw(&PathElement::new(line, style.stroke()))
                    .map_err(drawing)?;
            }
            let at = ((x + swatch + 8.0) as i32, mid);
            let text = text_style(LABEL_SIZE, Pos::new(HPos::Left, VPos::Center));
            root.draw(&Text::new(*label, at, text)).map_err(drawing)?;
            x += w + gap;
        }
        Ok(y0 + height)
    }

    /// Renders the figure and writes it to `path` as an RGB PNG.
    ///
    /// # Errors
    /// The figure cannot be drawn or the file cannot be written (the message names it).
    pub fn save_png(&self, path: &Path) -> Result<(), String> {
        let pixels = self.render()?;
        let bytes = encode_png(self.width, self.height, &pixels)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        std::fs::File::create(path)
            .and_then(|mut f| f.write_all(&bytes))
            .map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// RGB pixels (rows top to bottom) as a PNG file's bytes.
///
/// # Errors
/// The encoder fails (e.g. a size that does not match the pixels).
fn encode_png(width: usize, height: usize, rgb: &[u8]) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(bytes)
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

    /// The pixels of `figure` satisfying `pred`.
    fn count(pixels: &[u8], pred: impl Fn(Rgb) -> bool) -> usize {
        pixels
            .chunks_exact(3)
            .filter(|p| pred(Rgb(p[0], p[1], p[2])))
            .count()
    }

    fn bluish(c: Rgb) -> bool {
        c.2 > 200 && c.0 < 150
    }

    /// A one-panel figure of `s`, 300 x 200 pixels, without title or legend.
    fn one(s: Series) -> Figure {
        Figure {
            width: 300,
            height: 200,
            title: String::new(),
            legend: false,
            rows: 1,
            cols: 1,
            panels: vec![Panel {
                series: vec![s],
                ..Panel::default()
            }],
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
    fn nan_points_are_gaps() {
        let x: Vec<f64> = (0..=10).map(|i| f64::from(i) / 10.0).collect();
        let mut y = vec![0.5; 11];
        y[5] = f64::NAN;
        let s = series(x.clone(), y);
        assert_eq!(s.runs().len(), 2);
        assert_eq!(s.runs()[0].len(), 5);
        let gap = count(&one(s).render().unwrap(), |c| c == BLUE.color);
        let full = count(&one(series(x, vec![0.5; 11])).render().unwrap(), |c| {
            c == BLUE.color
        });
        // x = 0.4 .. 0.6 of the line is missing
        assert!(gap > full / 2 && gap < full * 9 / 10, "{gap} of {full}");
    }

    #[test]
    fn all_nan_and_constant_series_do_not_panic() {
        let nan = Panel {
            title: "nan".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![series(vec![f64::NAN; 4], vec![f64::NAN; 4])],
            ..Panel::default()
        };
        let constant = Panel {
            series: vec![series(vec![1.0; 4], vec![2.0; 4])],
            ..nan.clone()
        };
        let lone = Panel {
            series: vec![series(vec![1.0, f64::NAN], vec![2.0, 3.0])],
            ..nan.clone()
        };
        let figure = Figure {
            width: 400,
            height: 300,
            title: "degenerate".into(),
            legend: false,
            rows: 2,
            cols: 2,
            panels: vec![nan, constant, lone, Panel::default()],
        };
        let pixels = figure.render().unwrap();
        // the constant series and the lone point are dots in the middle of their panels
        assert!(count(&pixels, bluish) > 0);
    }

    #[test]
    fn bands_are_filled_and_marks_drawn() {
        let x: Vec<f64> = (0..=10).map(f64::from).collect();
        let red = Rgb(200, 0, 0);
        let band = Band {
            color: red,
            opacity: 1.0,
            x: x.clone(),
            lo: vec![0.0; 11],
            hi: vec![1.0; 11],
        };
        let mut figure = one(series(x.clone(), vec![2.0; 11]));
        let empty = count(&figure.render().unwrap(), |c| c == red);
        figure.panels[0].bands.push(band.clone());
        let filled = count(&figure.render().unwrap(), |c| c == red);
        // the band spans 0 to 1 of an axis from 0 to 2: about half the plot area
        assert_eq!(empty, 0);
        assert!(filled > 300 * 200 / 8, "{filled} pixels");
        let green = Rgb(0, 150, 0);
        figure.panels[0].marks.push(Mark {
            x: 5.0,
            style: Style {
                color: green,
                width: 1.0,
                dashed: false,
            },
        });
        let marked = count(&figure.render().unwrap(), |c| c == green);
        assert!(marked > 50, "{marked} pixels of the mark");
    }

    #[test]
    fn dashed_lines_have_gaps() {
        let solid = series(vec![0.0, 1.0], vec![0.5, 0.5]);
        let mut dashed = solid.clone();
        dashed.style.dashed = true;
        let on = count(&one(dashed).render().unwrap(), |c| c == BLUE.color);
        let all = count(&one(solid).render().unwrap(), |c| c == BLUE.color);
        assert!(on > all / 3 && on < all * 4 / 5, "{on} of {all} pixels on");
    }

    #[test]
    fn png_decodes_back() {
        let figure = one(series(vec![0.0, 1.0], vec![0.0, 1.0]));
        let pixels = figure.render().unwrap();
        let bytes = encode_png(300, 200, &pixels).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (300, 200));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(&buf[..info.buffer_size()], &pixels[..]);
        assert!(encode_png(300, 201, &pixels).is_err());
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
            ..Panel::default()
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
        let pixels = figure.render().unwrap();
        assert_eq!(pixels.len(), 3 * 600 * 450);
        assert!(count(&pixels, bluish) > 4 * 200);
        // text and frames: dark, neither white nor coloured
        assert!(count(&pixels, |c| c.0 < 90 && c.1 < 90 && c.2 < 90) > 1500);
    }
}
