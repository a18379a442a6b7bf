//! A recorded run as an animated GIF, after the paper's video: each frame
//! is the plume's concentration at that time, the path so far on top of it
//! (white markers where o4 >= 0, black where o4 < 0, as in the paper's
//! figures), the robot (red), the source and its dashed 6 m circle, and a
//! header with the time, the distance to the source, o4 and an arrow of
//! the wind the robot reads (its length: the speed relative to the run's
//! largest).
//!
//! Size: a frame every `every` steps (default 8: 4 s of the run, 300
//! frames for 1200 s), the concentration in 24 levels of the figures'
//! plume colour map with a square-root response (weak odor stays
//! visible), 4 pixels per metre (320 x 320 for the plume area, 480 x 480
//! when the path leaves it through the toroid's border); LZW keeps a
//! 1200 s run at a few MB. The palette and the encoder are
//! `plume::render`'s ([`palette`], [`GifAnim`]).

use std::path::Path;

use plotters::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::figures::{self, Colormap};
use crate::plume::render::{palette, GifAnim};
use crate::plume::Scenario;
use crate::strategies::Step;

/// Concentration levels of the palette (indices 0..LEVELS).
pub const LEVELS: usize = 24;
/// Palette indices after the levels: white, black, red, outline grey.
const IW: u8 = LEVELS as u8;
const IB: u8 = IW + 1;
const IR: u8 = IW + 2;
const IO: u8 = IW + 3;
const HEADER: u32 = 62;
/// Pixels per metre.
pub const PPM: f32 = 4.0;

#[derive(Clone, Copy, Debug)]
pub struct AnimOpts {
    /// Steps per frame.
    pub every: u32,
    pub fps: f32,
}

impl Default for AnimOpts {
    fn default() -> Self {
        AnimOpts {
            every: 8,
            fps: 15.0,
        }
    }
}

/// What was written.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct AnimInfo {
    pub frames: usize,
    pub width: u32,
    pub height: u32,
    pub bytes: usize,
}

impl AnimInfo {
    /// What was written to `path`, for a log: "PATH (300 frames, 320x382,
    /// 2.1 MB)".
    pub fn describe(&self, path: &Path) -> String {
        format!(
            "{} ({} frames, {}x{}, {:.1} MB)",
            path.display(),
            self.frames,
            self.width,
            self.height,
            self.bytes as f64 / 1e6
        )
    }
}

/// An error unless `path` names a GIF file (`--animate`).
pub fn check_path(path: &Path) -> Result<()> {
    if path.extension().and_then(|e| e.to_str()) != Some("gif") {
        return Err(Error::Input(format!(
            "--animate {}: the file name must end in .gif",
            path.display()
        )));
    }
    Ok(())
}

/// The palette: the plume colour map's levels, then white, black, red and
/// the area's outline (dark grey).
fn anim_palette() -> Vec<u8> {
    let ramp: Vec<[u8; 3]> = (0..LEVELS)
        .map(|i| Colormap::Plume.at(i as f64 / (LEVELS - 1) as f64))
        .collect();
    palette(
        &ramp,
        &[[255, 255, 255], [0, 0, 0], [220, 30, 30], [70, 70, 70]],
    )
}

/// An indexed image with drawing helpers (y down, origin top-left).
struct Canvas {
    w: i64,
    h: i64,
    px: Vec<u8>,
}

impl Canvas {
    fn put(&mut self, x: i64, y: i64, c: u8) {
        if x >= 0 && y >= 0 && x < self.w && y < self.h {
            self.px[(y * self.w + x) as usize] = c;
        }
    }

    fn square(&mut self, x: i64, y: i64, r: i64, c: u8) {
        for dy in -r..=r {
            for dx in -r..=r {
                self.put(x + dx, y + dy, c);
            }
        }
    }

    fn disc(&mut self, x: i64, y: i64, r: i64, c: u8) {
        for dy in -r..=r {
            for dx in -r..=r {
                if dx * dx + dy * dy <= r * r {
                    self.put(x + dx, y + dy, c);
                }
            }
        }
    }

    /// A line of half-width `r` pixels.
    fn line(&mut self, a: (f64, f64), b: (f64, f64), r: i64, c: u8) {
        let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as i64).max(1);
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let (x, y) = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            self.square(x.round() as i64, y.round() as i64, r, c);
        }
    }

    /// An arrow from `a` to `b` with a halo.
    fn arrow(&mut self, a: (f64, f64), b: (f64, f64)) {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let l = dx.hypot(dy);
        if l < 1.0 {
            self.disc(a.0 as i64, a.1 as i64, 2, IB);
            return;
        }
        let (ux, uy) = (dx / l, dy / l);
        let head = (0.35 * l).clamp(4.0, 10.0);
        let side = |s: f64| {
            let (c, sn) = (150f64.to_radians().cos(), s * 150f64.to_radians().sin());
            (
                b.0 + head * (ux * c - uy * sn),
                b.1 + head * (ux * sn + uy * c),
            )
        };
        for (r, c) in [(2, IW), (0, IB)] {
            self.line(a, b, r, c);
            self.line(b, side(1.0), r, c);
            self.line(b, side(-1.0), r, c);
        }
    }
}

/// Black text on the header as a mask: `text` drawn with the figures'
/// font at (x, y) px of a `w` x `HEADER` strip; returns the pixels that
/// are ink.
fn text_mask(w: u32, items: &[(&str, i32, i32, u32)]) -> Result<Vec<bool>> {
    figures::register_font();
    let mut buf = vec![255u8; (w * HEADER * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, HEADER)).into_drawing_area();
        for &(t, x, y, size) in items {
            root.draw(&Text::new(
                t.to_string(),
                (x, y),
                (figures::FAMILY, size)
                    .into_font()
                    .color(&plotters::style::colors::BLACK),
            ))
            .map_err(|e| Error::Input(format!("drawing the animation's text: {e}")))?;
        }
        root.present()
            .map_err(|e| Error::Input(format!("drawing the animation's text: {e}")))?;
    }
    Ok(buf.chunks_exact(3).map(|p| p[0] < 140).collect())
}

/// Writes the animation of `steps` (a recorded run on `scen`) to `path`;
/// `radius` is the near-source circle, `title` the header's first words.
pub fn animate(
    scen: &Scenario,
    steps: &[Step],
    radius: f32,
    title: &str,
    o: &AnimOpts,
    path: &Path,
) -> Result<AnimInfo> {
    if steps.is_empty() {
        return Err(Error::Input("the run has no steps to animate".into()));
    }
    let info = &scen.info;
    let (a, b) = (info.area, info.border);
    let outside = steps
        .iter()
        .any(|s| s.x < 0.0 || s.y < 0.0 || s.x > a || s.y > a);
    let (lo, side) = if outside { (-b, a + 2.0 * b) } else { (0.0, a) };
    let mw = (side * PPM).round() as u32;
    let (w, h) = (mw, mw + HEADER);
    // world (m) to pixel
    let to_px = |x: f32, y: f32| -> (f64, f64) {
        (
            ((x - lo) * PPM) as f64,
            (HEADER as f32 + (lo + side - y) * PPM) as f64,
        )
    };
    let every = o.every.max(1) as usize;
    let last = steps.len().min(info.frames as usize);
    let ks: Vec<usize> = (0..last)
        .step_by(every)
        .chain(std::iter::once(last - 1))
        .collect();
    let mut ks = ks;
    ks.dedup();
    let vmax = ks
        .iter()
        .flat_map(|&k| scen.frame(k as u32).iter().copied())
        .max()
        .unwrap_or(1)
        .max(1) as f32;
    let level = |c: u8| -> u8 {
        if c == 0 {
            0
        } else {
            (1.0 + ((c as f32 / vmax).sqrt() * (LEVELS - 2) as f32).round())
                .min((LEVELS - 1) as f32) as u8
        }
    };
    // the header's fixed text and legend
    let legend = text_mask(
        w,
        &[
            (title, 6, 3, 15),
            ("o4 >= 0", 20, 42, 13),
            ("o4 < 0", 86, 42, 13),
            ("robot", 146, 42, 13),
            (&format!("{radius} m, source"), 210, 42, 13),
            ("wind", w as i32 - 76, 4, 13),
        ],
    )?;
    let mut anim = GifAnim::new(w, h, &anim_palette(), o.fps)?;
    let mut frames = 0;
    let ws = steps
        .iter()
        .map(|s| s.up[0].hypot(s.up[1]))
        .fold(0.0f32, f32::max)
        .max(1e-6);
    for (fi, &k) in ks.iter().enumerate() {
        let mut cv = Canvas {
            w: w as i64,
            h: h as i64,
            px: vec![IW; (w * h) as usize],
        };
        // the concentration of frame k (the border reads 0)
        let f = scen.frame(k as u32);
        for py in 0..mw {
            let y = lo + side - (py as f32 + 0.5) / PPM;
            for pxx in 0..mw {
                let x = lo + (pxx as f32 + 0.5) / PPM;
                let c = if x >= 0.0 && y >= 0.0 && x < a && y < a {
                    let cx = ((x / info.cell) as u32).min(info.nx - 1);
                    let cy = ((y / info.cell) as u32).min(info.ny - 1);
                    f[(cy * info.nx + cx) as usize]
                } else {
                    0
                };
                cv.px[((py + HEADER) * w + pxx) as usize] = level(c);
            }
        }
        if outside {
            let c = [to_px(0.0, 0.0), to_px(a, 0.0), to_px(a, a), to_px(0.0, a)];
            for i in 0..4 {
                cv.line(c[i], c[(i + 1) % 4], 0, IO);
            }
        }
        // the 6 m circle, dashed, and the source
        let (sx, sy) = to_px(info.source[0], info.source[1]);
        let rp = (radius * PPM) as f64;
        for i in 0..360 {
            if i % 20 < 12 {
                let t = std::f64::consts::TAU * i as f64 / 360.0;
                for r in [rp, rp + 1.0] {
                    let p = (sx + r * t.cos(), sy - r * t.sin());
                    cv.put(p.0.round() as i64, p.1.round() as i64, IR);
                }
            }
        }
        for (r, c) in [(1, IB), (0, IR)] {
            cv.line((sx - 5.0, sy - 5.0), (sx + 5.0, sy + 5.0), r, c);
            cv.line((sx - 5.0, sy + 5.0), (sx + 5.0, sy - 5.0), r, c);
        }
        // the path so far
        for s in &steps[..=k] {
            let (x, y) = to_px(s.x, s.y);
            cv.square(x as i64, y as i64, 1, if s.o4 { IW } else { IB });
        }
        let s = &steps[k];
        let (x, y) = to_px(s.x, s.y);
        cv.disc(x as i64, y as i64, 4, IB);
        cv.disc(x as i64, y as i64, 3, IR);
        // the wind the robot reads (downwind = -up), in the header's
        // right corner, its length the speed relative to the run's largest
        let c = (w as f64 - 24.0, 12.0);
        let l = 20.0 * (s.up[0].hypot(s.up[1]) / ws) as f64;
        let (ux, uy) = (-s.up[0] as f64, -s.up[1] as f64);
        let n = ux.hypot(uy).max(1e-12);
        let (hx, hy) = (0.5 * l * ux / n, -0.5 * l * uy / n);
        cv.arrow((c.0 - hx, c.1 - hy), (c.0 + hx, c.1 + hy));
        // the header: fixed text, legend markers, the time
        let o4 = s
            .o4_scored
            .map_or(if s.o4 { "o4 >= 0" } else { "o4 < 0" }.to_string(), |v| {
                format!("o4 = {v:+.2}")
            });
        let now = text_mask(
            w,
            &[(
                &format!("t = {:.0} s   d = {:.1} m   {o4}", s.t, s.d),
                6,
                22,
                15,
            )],
        )?;
        for (i, (&l1, &l2)) in legend.iter().zip(&now).enumerate() {
            if l1 || l2 {
                cv.px[i] = IB;
            }
        }
        cv.square(12, 50, 3, IB);
        cv.square(12, 50, 2, IW);
        cv.square(78, 50, 3, IB);
        cv.disc(138, 50, 4, IB);
        cv.disc(138, 50, 3, IR);
        cv.line((196.0, 50.0), (206.0, 50.0), 0, IR);
        cv.line(
            (0.0, (HEADER - 1) as f64),
            (w as f64, (HEADER - 1) as f64),
            0,
            IO,
        );
        let hold = (fi + 1 == ks.len()).then_some(200);
        anim.frame(cv.px, hold)?;
        frames += 1;
    }
    anim.finish(path)?;
    Ok(AnimInfo {
        frames,
        width: w,
        height: h,
        bytes: std::fs::metadata(path).map_or(0, |m| m.len() as usize),
    })
}
