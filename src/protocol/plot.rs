//! A small line-plot renderer for `fitness.png` (cost per generation): axes,
//! ticks and labels drawn with a built-in 5x7 bitmap font, so no font files
//! or plotting stack are needed on a fresh machine.

use std::path::Path;

use crate::error::{Error, Result};

const GLYPHS: &[(char, [u8; 7])] = &[
    ('0', [0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e]),
    ('1', [0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e]),
    ('2', [0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f]),
    ('3', [0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e]),
    ('4', [0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02]),
    ('5', [0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e]),
    ('6', [0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e]),
    ('7', [0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08]),
    ('8', [0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e]),
    ('9', [0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c]),
    ('-', [0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00]),
    ('.', [0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c]),
    (':', [0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x00]),
    ('A', [0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11]),
    ('B', [0x1e, 0x11, 0x11, 0x1e, 0x11, 0x11, 0x1e]),
    ('C', [0x0e, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0e]),
    ('D', [0x1c, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1c]),
    ('E', [0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f]),
    ('G', [0x0e, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0f]),
    ('H', [0x11, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11]),
    ('I', [0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e]),
    ('L', [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f]),
    ('M', [0x11, 0x1b, 0x15, 0x15, 0x11, 0x11, 0x11]),
    ('N', [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11]),
    ('O', [0x0e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e]),
    ('P', [0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10]),
    ('R', [0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11]),
    ('S', [0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e]),
    ('T', [0x1f, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04]),
    ('U', [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e]),
    ('V', [0x11, 0x11, 0x11, 0x11, 0x11, 0x0a, 0x04]),
    ('W', [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0a]),
];

pub struct Canvas {
    pub w: usize,
    pub h: usize,
    pub px: Vec<u8>,
}

impl Canvas {
    pub fn new(w: usize, h: usize) -> Self {
        Canvas {
            w,
            h,
            px: vec![255; w * h * 3],
        }
    }
    pub fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let o = (y as usize * self.w + x as usize) * 3;
            self.px[o..o + 3].copy_from_slice(&c);
        }
    }
    pub fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: [u8; 3], thick: i64) {
        let n = ((x1 - x0).abs().max((y1 - y0).abs()) as usize).max(1);
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            for dx in 0..thick {
                for dy in 0..thick {
                    self.set(x as i64 + dx - thick / 2, y as i64 + dy - thick / 2, c);
                }
            }
        }
    }
    /// Text with its top-left corner at (x, y), `s` pixels per font pixel.
    pub fn text(&mut self, x: i64, y: i64, t: &str, s: i64, c: [u8; 3]) {
        for (i, ch) in t.to_uppercase().chars().enumerate() {
            if let Some((_, rows)) = GLYPHS.iter().find(|(g, _)| *g == ch) {
                for (r, bits) in rows.iter().enumerate() {
                    for col in 0..5 {
                        if bits & (0x10 >> col) != 0 {
                            for a in 0..s {
                                for b in 0..s {
                                    self.set(
                                        x + (i as i64 * 6 + col) * s + a,
                                        y + r as i64 * s + b,
                                        c,
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    pub fn text_width(t: &str, s: i64) -> i64 {
        t.chars().count() as i64 * 6 * s
    }
    pub fn save_png(&self, path: &Path) -> Result<()> {
        let mut buf = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut buf, self.w as u32, self.h as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut wr = enc
                .write_header()
                .map_err(|e| Error::Input(format!("PNG: {e}")))?;
            wr.write_image_data(&self.px)
                .map_err(|e| Error::Input(format!("PNG: {e}")))?;
        }
        crate::io::write_atomic(path, &buf)
    }
}

/// One line of a plot.
pub struct Series {
    pub label: String,
    pub color: [u8; 3],
    pub points: Vec<(f64, f64)>,
}

fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).max(1e-9);
    let raw = span / n as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= n as f64)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 {
        out.push(if t.abs() < step * 1e-9 { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(v: f64) -> String {
    if v.fract().abs() < 1e-9 {
        format!("{}", v as i64)
    } else {
        format!("{v:.1}")
    }
}

/// Draws series over a common x/y range with axes, ticks, labels and a legend.
pub fn line_plot(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
    path: &Path,
) -> Result<()> {
    let (w, h) = (900usize, 560usize);
    let (l, r, t, b) = (90.0, 30.0, 50.0, 70.0);
    let mut cv = Canvas::new(w, h);
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.05).max(1.0);
    y0 -= pad;
    y1 += pad;
    let (pw, ph) = (w as f64 - l - r, h as f64 - t - b);
    let sx = |x: f64| l + (x - x0) / (x1 - x0) * pw;
    let sy = |y: f64| t + (1.0 - (y - y0) / (y1 - y0)) * ph;
    let grey = [200, 200, 200];
    let black = [0, 0, 0];
    for ty in nice_ticks(y0, y1, 6) {
        cv.line(l, sy(ty), l + pw, sy(ty), grey, 1);
        let s = fmt_tick(ty);
        cv.text(
            l as i64 - 8 - Canvas::text_width(&s, 2),
            sy(ty) as i64 - 7,
            &s,
            2,
            black,
        );
    }
    for tx in nice_ticks(x0, x1, 8) {
        cv.line(sx(tx), t, sx(tx), t + ph, grey, 1);
        let s = fmt_tick(tx);
        cv.text(
            sx(tx) as i64 - Canvas::text_width(&s, 2) / 2,
            (t + ph) as i64 + 8,
            &s,
            2,
            black,
        );
    }
    cv.line(l, t, l, t + ph, black, 2);
    cv.line(l, t + ph, l + pw, t + ph, black, 2);
    for s in series {
        for win in s.points.windows(2) {
            let (a, bb) = (win[0], win[1]);
            if a.1.is_finite() && bb.1.is_finite() {
                cv.line(sx(a.0), sy(a.1), sx(bb.0), sy(bb.1), s.color, 2);
            }
        }
    }
    cv.text(
        (w as i64 - Canvas::text_width(title, 3)) / 2,
        12,
        title,
        3,
        black,
    );
    cv.text(
        (l + pw / 2.0) as i64 - Canvas::text_width(xlabel, 2) / 2,
        h as i64 - 30,
        xlabel,
        2,
        black,
    );
    cv.text(8, 20, ylabel, 2, black);
    let mut ly = t as i64 + 10;
    for s in series.iter().filter(|s| !s.label.is_empty()) {
        let lx = (l + pw) as i64 - 240;
        cv.line(
            lx as f64,
            ly as f64 + 7.0,
            lx as f64 + 30.0,
            ly as f64 + 7.0,
            s.color,
            3,
        );
        cv.text(lx + 40, ly, &s.label, 2, black);
        ly += 22;
    }
    cv.save_png(path)
}
