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

/// What a frame shows: the square [lo, lo + side] m on both axes (the
/// plume area, or the world with its border when the path leaves the
/// area), `mw` pixels wide, under the header.
struct View {
    lo: f32,
    side: f32,
    outside: bool,
    mw: u32,
    w: u32,
    h: u32,
}

impl View {
    fn of(scen: &Scenario, steps: &[Step]) -> View {
        let (a, b) = (scen.info.area, scen.info.border);
        let outside = steps
            .iter()
            .any(|s| s.x < 0.0 || s.y < 0.0 || s.x > a || s.y > a);
        let (lo, side) = if outside { (-b, a + 2.0 * b) } else { (0.0, a) };
        let mw = (side * PPM).round() as u32;
        View {
            lo,
            side,
            outside,
            mw,
            w: mw,
            h: mw + HEADER,
        }
    }

    /// World (m) to pixel.
    fn to_px(&self, x: f32, y: f32) -> (f64, f64) {
        (
            ((x - self.lo) * PPM) as f64,
            (HEADER as f32 + (self.lo + self.side - y) * PPM) as f64,
        )
    }
}

/// The steps drawn: every `every`-th of the first `last` and the last one.
fn frame_steps(last: usize, every: usize) -> Vec<usize> {
    let mut ks: Vec<usize> = (0..last)
        .step_by(every)
        .chain(std::iter::once(last - 1))
        .collect();
    ks.dedup();
    ks
}

/// The palette level of concentration `c` (0: none, else a square-root
/// response up to `vmax`).
fn level(c: u8, vmax: f32) -> u8 {
    if c == 0 {
        0
    } else {
        (1.0 + ((c as f32 / vmax).sqrt() * (LEVELS - 2) as f32).round()).min((LEVELS - 1) as f32)
            as u8
    }
}

/// The concentration of frame `k` (the border reads 0).
fn draw_plume(cv: &mut Canvas, scen: &Scenario, v: &View, k: usize, vmax: f32) {
    let info = &scen.info;
    let a = info.area;
    let f = scen.frame(k as u32);
    for py in 0..v.mw {
        let y = v.lo + v.side - (py as f32 + 0.5) / PPM;
        for pxx in 0..v.mw {
            let x = v.lo + (pxx as f32 + 0.5) / PPM;
            let c = if x >= 0.0 && y >= 0.0 && x < a && y < a {
                let cx = ((x / info.cell) as u32).min(info.nx - 1);
                let cy = ((y / info.cell) as u32).min(info.ny - 1);
                f[(cy * info.nx + cx) as usize]
            } else {
                0
            };
            cv.px[((py + HEADER) * v.w + pxx) as usize] = level(c, vmax);
        }
    }
}

/// The area's outline (when the border shows), the `radius` circle
/// (dashed) and the source.
fn draw_source(cv: &mut Canvas, v: &View, scen: &Scenario, radius: f32) {
    let info = &scen.info;
    let a = info.area;
    if v.outside {
        let c = [
            v.to_px(0.0, 0.0),
            v.to_px(a, 0.0),
            v.to_px(a, a),
            v.to_px(0.0, a),
        ];
        for i in 0..4 {
            cv.line(c[i], c[(i + 1) % 4], 0, IO);
        }
    }
    let (sx, sy) = v.to_px(info.source[0], info.source[1]);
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
}

/// The path up to step `k` (white where o4 >= 0, black else) and the robot.
fn draw_path(cv: &mut Canvas, v: &View, steps: &[Step], k: usize) {
    for s in &steps[..=k] {
        let (x, y) = v.to_px(s.x, s.y);
        cv.square(x as i64, y as i64, 1, if s.o4 { IW } else { IB });
    }
    let (x, y) = v.to_px(steps[k].x, steps[k].y);
    cv.disc(x as i64, y as i64, 4, IB);
    cv.disc(x as i64, y as i64, 3, IR);
}

/// The wind the robot reads (downwind = -up), in the header's right
/// corner, its length the speed relative to the run's largest `ws`.
fn draw_wind(cv: &mut Canvas, w: u32, s: &Step, ws: f32) {
    let c = (w as f64 - 24.0, 12.0);
    let l = 20.0 * (s.up[0].hypot(s.up[1]) / ws) as f64;
    let (ux, uy) = (-s.up[0] as f64, -s.up[1] as f64);
    let n = ux.hypot(uy).max(1e-12);
    let (hx, hy) = (0.5 * l * ux / n, -0.5 * l * uy / n);
    cv.arrow((c.0 - hx, c.1 - hy), (c.0 + hx, c.1 + hy));
}

/// The header: the fixed text (`legend`), the time, distance and o4 of
/// step `s`, the legend's markers and the rule below.
fn draw_header(cv: &mut Canvas, w: u32, legend: &[bool], s: &Step) -> Result<()> {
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
    Ok(())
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
    let v = View::of(scen, steps);
    let w = v.w;
    let last = steps.len().min(scen.info.frames as usize);
    let ks = frame_steps(last, o.every.max(1) as usize);
    let vmax = ks
        .iter()
        .flat_map(|&k| scen.frame(k as u32).iter().copied())
        .max()
        .unwrap_or(1)
        .max(1) as f32;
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
    let mut anim = GifAnim::new(w, v.h, &anim_palette(), o.fps)?;
    let ws = steps
        .iter()
        .map(|s| s.up[0].hypot(s.up[1]))
        .fold(0.0f32, f32::max)
        .max(1e-6);
    for (fi, &k) in ks.iter().enumerate() {
        let mut cv = Canvas {
            w: w as i64,
            h: v.h as i64,
            px: vec![IW; (w * v.h) as usize],
        };
        draw_plume(&mut cv, scen, &v, k, vmax);
        draw_source(&mut cv, &v, scen, radius);
        draw_path(&mut cv, &v, steps, k);
        draw_wind(&mut cv, w, &steps[k], ws);
        draw_header(&mut cv, w, &legend, &steps[k])?;
        let hold = (fi + 1 == ks.len()).then_some(200);
        anim.frame(cv.px, hold)?;
    }
    anim.finish(path)?;
    Ok(AnimInfo {
        frames: ks.len(),
        width: w,
        height: v.h,
        bytes: std::fs::metadata(path).map_or(0, |m| m.len() as usize),
    })
}
