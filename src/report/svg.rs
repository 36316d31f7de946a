//! A small SVG plot writer for the HTML report: a rectangle of data coordinates mapped onto a
//! pixel frame (optionally with equal scales, optionally with `x` growing to the left), axes
//! with "nice" ticks (steps of 1, 2 or 5 × 10ᵏ), and marks. Written by hand so the report
//! needs no script and no dependency; numbers are written with 1 decimal of a pixel.

use std::fmt::Write as _;

/// Escapes text for HTML and SVG (element content and attribute values).
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Tick positions over `[lo, hi]`: about `count` of them at a step of 1, 2 or 5 × 10ᵏ.
pub fn ticks(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return vec![lo];
    }
    let raw = span / count.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A tick label: as few decimals as the step needs.
fn tick_label(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil().max(0.0) as usize
    };
    let text = format!("{v:.decimals$}");
    if text.starts_with('-') && text.trim_start_matches(['-', '0', '.']).is_empty() {
        text[1..].to_string()
    } else {
        text
    }
}

/// A plot under construction.
#[derive(Debug, Clone)]
pub struct Plot {
    width_px: f64,
    height_px: f64,
    /// Left, top, right, bottom margins (px).
    margin_px: [f64; 4],
    x: [f64; 2],
    y: [f64; 2],
    x_leftwards: bool,
    x_ticks: bool,
    /// Grid, frame and labels (drawn first, not clipped).
    under: String,
    /// Marks, clipped to the plot area.
    body: String,
    /// Text drawn last, not clipped.
    over: String,
}

impl Plot {
    /// A plot of `x` × `y` (data ranges, low to high) in a `width_px` × `height_px` frame.
    pub fn new(width_px: f64, height_px: f64, x: [f64; 2], y: [f64; 2]) -> Self {
        let fix = |r: [f64; 2]| {
            if r[0].is_finite() && r[1].is_finite() && r[1] > r[0] {
                r
            } else if r[0].is_finite() {
                [r[0] - 1.0, r[0] + 1.0]
            } else {
                [0.0, 1.0]
            }
        };
        Self {
            width_px,
            height_px,
            margin_px: [52.0, 12.0, 14.0, 40.0],
            x: fix(x),
            y: fix(y),
            x_leftwards: false,
            x_ticks: true,
            under: String::new(),
            body: String::new(),
            over: String::new(),
        }
    }

    /// `x` grows to the left (the image plane's `u`, as azimuth does).
    pub fn leftwards(mut self) -> Self {
        self.x_leftwards = true;
        self
    }

    /// No tick labels (nor grid lines) along `x` (a bar chart of named points).
    pub fn without_x_ticks(mut self) -> Self {
        self.x_ticks = false;
        self
    }

    /// Widens one range so that a metre (unit) is as long on both axes (a plan, an image
    /// plane), keeping the ranges centred.
    pub fn equal_scales(mut self) -> Self {
        let [l, t, r, b] = self.margin_px;
        let (w, h) = (self.width_px - l - r, self.height_px - t - b);
        let (sx, sy) = ((self.x[1] - self.x[0]) / w, (self.y[1] - self.y[0]) / h);
        let s = sx.max(sy);
        let widen = |r: [f64; 2], span: f64| {
            let c = 0.5 * (r[0] + r[1]);
            [c - 0.5 * span, c + 0.5 * span]
        };
        self.x = widen(self.x, s * w);
        self.y = widen(self.y, s * h);
        self
    }

    /// Pixel `x` of a data `x`.
    pub fn px(&self, x: f64) -> f64 {
        let [l, _, r, _] = self.margin_px;
        let t = (x - self.x[0]) / (self.x[1] - self.x[0]);
        let t = if self.x_leftwards { 1.0 - t } else { t };
        l + t * (self.width_px - l - r)
    }

    /// Pixel `y` of a data `y` (up is up).
    pub fn py(&self, y: f64) -> f64 {
        let [_, t, _, b] = self.margin_px;
        let s = (y - self.y[0]) / (self.y[1] - self.y[0]);
        self.height_px - b - s * (self.height_px - t - b)
    }

    /// Pixels per data unit along `x`.
    pub fn scale_x(&self) -> f64 {
        let [l, _, r, _] = self.margin_px;
        (self.width_px - l - r) / (self.x[1] - self.x[0])
    }

    /// The frame, grid lines and tick labels, and the axis labels.
    pub fn axes(&mut self, x_label: &str, y_label: &str) {
        let [l, t, r, b] = self.margin_px;
        let (right, bottom) = (self.width_px - r, self.height_px - b);
        let xt = if self.x_ticks {
            ticks(self.x[0], self.x[1], 6)
        } else {
            Vec::new()
        };
        let yt = ticks(self.y[0], self.y[1], 5);
        let step = |v: &[f64]| if v.len() > 1 { v[1] - v[0] } else { 1.0 };
        let (xs, ys) = (step(&xt), step(&yt));
        let mut out = String::new();
        for v in &xt {
            let x = self.px(*v);
            let _ = write!(
                out,
                r##"<line x1="{x:.1}" y1="{t:.1}" x2="{x:.1}" y2="{bottom:.1}" class="grid"/><text x="{x:.1}" y="{:.1}" text-anchor="middle" class="tick">{}</text>"##,
                bottom + 14.0,
                tick_label(*v, xs)
            );
        }
        for v in &yt {
            let y = self.py(*v);
            let _ = write!(
                out,
                r##"<line x1="{l:.1}" y1="{y:.1}" x2="{right:.1}" y2="{y:.1}" class="grid"/><text x="{:.1}" y="{:.1}" text-anchor="end" class="tick">{}</text>"##,
                l - 4.0,
                y + 4.0,
                tick_label(*v, ys)
            );
        }
        let _ = write!(
            out,
            r##"<rect x="{l:.1}" y="{t:.1}" width="{:.1}" height="{:.1}" class="frame"/><text x="{:.1}" y="{:.1}" text-anchor="middle" class="axis">{}</text><text transform="translate(12 {:.1}) rotate(-90)" text-anchor="middle" class="axis">{}</text>"##,
            right - l,
            bottom - t,
            0.5 * (l + right),
            self.height_px - 6.0,
            escape(x_label),
            0.5 * (t + bottom),
            escape(y_label)
        );
        // Grid and frame go under the marks.
        self.under.push_str(&out);
    }

    /// A polyline through data points.
    pub fn polyline(&mut self, points: &[[f64; 2]], class: &str) {
        if points.len() < 2 {
            return;
        }
        let mut d = String::with_capacity(points.len() * 12);
        for p in points {
            let _ = write!(d, "{:.1},{:.1} ", self.px(p[0]), self.py(p[1]));
        }
        let _ = write!(
            self.body,
            r#"<polyline points="{}" class="{class}"/>"#,
            d.trim_end()
        );
    }

    /// A line between data points.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], class: &str) {
        let _ = write!(
            self.body,
            r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" class="{class}"/>"#,
            self.px(a[0]),
            self.py(a[1]),
            self.px(b[0]),
            self.py(b[1])
        );
    }

    /// An arrow from `a` to `b` (data), with a head of `head_px`.
    pub fn arrow(&mut self, a: [f64; 2], b: [f64; 2], head_px: f64, class: &str) {
        let (x0, y0, x1, y1) = (self.px(a[0]), self.py(a[1]), self.px(b[0]), self.py(b[1]));
        let (dx, dy) = (x1 - x0, y1 - y0);
        let len = dx.hypot(dy);
        if len < 1e-6 {
            return;
        }
        let (ux, uy) = (dx / len, dy / len);
        let h = head_px.min(0.6 * len);
        let (bx, by) = (x1 - ux * h, y1 - uy * h);
        let _ = write!(
            self.body,
            r#"<path d="M{x0:.1},{y0:.1}L{x1:.1},{y1:.1}M{:.1},{:.1}L{x1:.1},{y1:.1}L{:.1},{:.1}" class="{class}"/>"#,
            bx - uy * 0.5 * h,
            by + ux * 0.5 * h,
            bx + uy * 0.5 * h,
            by - ux * 0.5 * h,
        );
    }

    /// A circle of `r_px` at a data point.
    pub fn dot(&mut self, p: [f64; 2], r_px: f64, class: &str) {
        let _ = write!(
            self.body,
            r#"<circle cx="{:.1}" cy="{:.1}" r="{r_px:.1}" class="{class}"/>"#,
            self.px(p[0]),
            self.py(p[1])
        );
    }

    /// A `+` (or, `diagonal`, a `×`) of half-size `r_px` at a data point.
    pub fn cross(&mut self, p: [f64; 2], r_px: f64, diagonal: bool, class: &str) {
        let (x, y) = (self.px(p[0]), self.py(p[1]));
        let d = if diagonal {
            format!(
                "M{:.1},{:.1}L{:.1},{:.1}M{:.1},{:.1}L{:.1},{:.1}",
                x - r_px,
                y - r_px,
                x + r_px,
                y + r_px,
                x - r_px,
                y + r_px,
                x + r_px,
                y - r_px
            )
        } else {
            format!(
                "M{:.1},{y:.1}L{:.1},{y:.1}M{x:.1},{:.1}L{x:.1},{:.1}",
                x - r_px,
                x + r_px,
                y - r_px,
                y + r_px
            )
        };
        let _ = write!(self.body, r#"<path d="{d}" class="{class}"/>"#);
    }

    /// A filled rectangle between two data corners.
    pub fn rect(&mut self, a: [f64; 2], b: [f64; 2], class: &str) {
        let (x0, x1) = (self.px(a[0]), self.px(b[0]));
        let (y0, y1) = (self.py(a[1]), self.py(b[1]));
        let _ = write!(
            self.body,
            r#"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" class="{class}"/>"#,
            x0.min(x1),
            y0.min(y1),
            (x1 - x0).abs().max(0.5),
            (y1 - y0).abs()
        );
    }

    /// Text at a data point, moved by `(dx, dy)` pixels.
    pub fn text(
        &mut self,
        p: [f64; 2],
        offset_px: [f64; 2],
        anchor: &str,
        class: &str,
        text: &str,
    ) {
        let _ = write!(
            self.body,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="{anchor}" class="{class}">{}</text>"#,
            self.px(p[0]) + offset_px[0],
            self.py(p[1]) + offset_px[1],
            escape(text)
        );
    }

    /// Text at a pixel position of the frame (drawn over everything, not clipped).
    pub fn text_px(&mut self, at_px: [f64; 2], anchor: &str, class: &str, text: &str) {
        let _ = write!(
            self.over,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="{anchor}" class="{class}">{}</text>"#,
            at_px[0],
            at_px[1],
            escape(text)
        );
    }

    /// The plot area's left and right pixel edges.
    pub fn inner_x_px(&self) -> [f64; 2] {
        [self.margin_px[0], self.width_px - self.margin_px[2]]
    }

    /// The plot area's top and bottom pixel edges.
    pub fn inner_y_px(&self) -> [f64; 2] {
        [self.margin_px[1], self.height_px - self.margin_px[3]]
    }

    /// The finished `<svg>` element with an accessible title; the marks are clipped to the
    /// plot area.
    pub fn finish(self, id: &str, title: &str) -> String {
        let [l, t, r, b] = self.margin_px;
        let clip = format!("{}-clip", escape(id));
        format!(
            r#"<svg id="{}" class="plot" xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="0 0 {:.0} {:.0}" role="img"><title>{}</title><defs><clipPath id="{clip}"><rect x="{l:.1}" y="{t:.1}" width="{:.1}" height="{:.1}"/></clipPath></defs>{}<g clip-path="url(#{clip})">{}</g>{}</svg>"#,
            escape(id),
            self.width_px,
            self.height_px,
            self.width_px,
            self.height_px,
            escape(title),
            self.width_px - l - r,
            self.height_px - t - b,
            self.under,
            self.body,
            self.over
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice_and_inside() {
        assert_eq!(ticks(0.0, 10.0, 5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = ticks(-0.33, 0.41, 6);
        assert!(t.iter().all(|v| (-0.33..=0.41).contains(v)));
        // 0.74 / 6 = 0.123: the next nice step is 0.2.
        assert!((t[1] - t[0] - 0.2).abs() < 1e-12);
        assert_eq!(tick_label(-0.0, 0.1), "0.0");
        assert_eq!(tick_label(0.25, 0.05), "0.25");
    }

    #[test]
    fn leftwards_mirrors_x_and_equal_scales_match() {
        let p = Plot::new(400.0, 300.0, [0.0, 10.0], [0.0, 1.0]).equal_scales();
        let sx = (p.px(1.0) - p.px(0.0)).abs();
        let sy = (p.py(1.0) - p.py(0.0)).abs();
        assert!((sx - sy).abs() < 1e-9);
        let q = Plot::new(400.0, 300.0, [0.0, 1.0], [0.0, 1.0]).leftwards();
        assert!(q.px(1.0) < q.px(0.0));
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(escape(r#"<a & "b">"#), "&lt;a &amp; &quot;b&quot;&gt;");
    }
}
