//! Pictures of a scenario, as in paper Fig. 1 and 16: dark = high
//! concentration, the 6 m circle around the source and the box in which
//! robots start during evolution. PNG for one frame, GIF for an animation.

use std::path::Path;

use super::Scenario;
use crate::error::{Error, Result};

/// Colour of one cell: with a threshold, black where the reading is non-zero
/// (Fig. 16); without, a grey ramp with a square-root response so that weak
/// odor stays visible (Fig. 1).
fn shade(c: u8, threshold: u8) -> u8 {
    if threshold > 0 {
        if c >= threshold {
            0
        } else {
            255
        }
    } else {
        let v = (c as f32 / 255.0).sqrt();
        (255.0 - 255.0 * v).round() as u8
    }
}

/// RGB image of frame `k`, `scale` pixels per cell, y pointing up.
pub fn frame_rgb(s: &Scenario, k: u32, threshold: u8, scale: u32) -> (u32, u32, Vec<u8>) {
    let i = &s.info;
    let (w, h) = (i.nx * scale, i.ny * scale);
    let f = s.frame(k);
    let mut px = vec![0u8; (w * h * 3) as usize];
    for py in 0..h {
        let cy = i.ny - 1 - py / scale;
        for pxx in 0..w {
            let cx = pxx / scale;
            let g = shade(f[(cy * i.nx + cx) as usize], threshold);
            let o = ((py * w + pxx) * 3) as usize;
            px[o..o + 3].copy_from_slice(&[g, g, g]);
        }
    }
    let ppm = scale as f32 / i.cell; // pixels per metre
    let mut put = |x: f32, y: f32, rgb: [u8; 3]| {
        let pxx = (x * ppm) as i64;
        let py = h as i64 - 1 - (y * ppm) as i64;
        if pxx >= 0 && py >= 0 && pxx < w as i64 && py < h as i64 {
            let o = ((py as u32 * w + pxx as u32) * 3) as usize;
            px[o..o + 3].copy_from_slice(&rgb);
        }
    };
    // 6 m circle around the source
    let n = 720;
    for a in 0..n {
        let t = a as f32 / n as f32 * std::f32::consts::TAU;
        put(
            i.source[0] + 6.0 * t.cos(),
            i.source[1] + 6.0 * t.sin(),
            [220, 30, 30],
        );
    }
    // start box of evolution: x in [56, 80], y in [0, 80]
    let steps = (i.area * ppm) as u32;
    for s_ in 0..steps {
        let y = s_ as f32 / ppm;
        put(56.0, y, [40, 90, 220]);
        let x = 56.0 + (i.area - 56.0) * s_ as f32 / steps as f32;
        put(x, 0.05, [40, 90, 220]);
        put(x, i.area - 0.05, [40, 90, 220]);
    }
    (w, h, px)
}

pub fn check_frame(s: &Scenario, k: u32) -> Result<()> {
    if k >= s.info.frames {
        return Err(Error::Input(format!(
            "frame {k} is out of range: the scenario has frames 0..={}",
            s.info.frames - 1
        )));
    }
    Ok(())
}

/// Writes frame `k` as a PNG.
pub fn write_png(s: &Scenario, k: u32, threshold: u8, scale: u32, path: &Path) -> Result<()> {
    check_frame(s, k)?;
    let (w, h, px) = frame_rgb(s, k, threshold, scale);
    let mut buf = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut buf, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc
            .write_header()
            .map_err(|e| Error::Input(format!("PNG: {e}")))?;
        wr.write_image_data(&px)
            .map_err(|e| Error::Input(format!("PNG: {e}")))?;
    }
    crate::io::write_atomic(path, &buf)
}

/// The GIF palette of the animations: 0..=251 a grey ramp, 252 red (the
/// 6 m circle, the robot), 253 blue (the source; a track with o4 < 0), 254
/// orange (a track with o4 >= 0), 255 black.
fn gif_palette() -> Vec<u8> {
    let mut palette = Vec::with_capacity(256 * 3);
    for g in 0..252u32 {
        let v = (g * 255 / 251) as u8;
        palette.extend_from_slice(&[v, v, v]);
    }
    palette.extend_from_slice(&[220, 30, 30, 40, 90, 220, 255, 140, 0, 0, 0, 0]);
    palette
}

/// [`frame_rgb`]'s pixels as indices into [`gif_palette`].
fn indexed(px: &[u8]) -> Vec<u8> {
    px.chunks_exact(3)
        .map(|p| match p {
            [220, 30, 30] => 252,
            [40, 90, 220] => 253,
            _ => (p[0] as u32 * 251 / 255) as u8,
        })
        .collect()
}

/// Writes an animation of frames `start, start+every, ...` (at most `max`) as a GIF
/// playing at `fps`.
pub fn write_gif(
    s: &Scenario,
    start: u32,
    every: u32,
    max: u32,
    threshold: u8,
    scale: u32,
    path: &Path,
) -> Result<()> {
    check_frame(s, start)?;
    let every = every.max(1);
    let (w, h, _) = frame_rgb(s, start, threshold, scale);
    if w > u16::MAX as u32 || h > u16::MAX as u32 {
        return Err(Error::Input("image too large for GIF".into()));
    }
    let palette = gif_palette();
    let mut buf = Vec::new();
    {
        let gerr = |e: gif::EncodingError| Error::Input(format!("GIF: {e}"));
        let mut enc = gif::Encoder::new(&mut buf, w as u16, h as u16, &palette).map_err(gerr)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(gerr)?;
        let mut k = start;
        let mut n = 0;
        while k < s.info.frames && n < max {
            let (_, _, px) = frame_rgb(s, k, threshold, scale);
            let idx = indexed(&px);
            let mut frame = gif::Frame::from_indexed_pixels(w as u16, h as u16, idx, None);
            frame.delay = 10; // 1/100 s units: 10 fps
            enc.write_frame(&frame).map_err(gerr)?;
            k += every;
            n += 1;
        }
    }
    crate::io::write_atomic(path, &buf)
}

/// A robot's track drawn over the moving plume as an animated GIF: frame
/// `k * every` of `s` with the positions `track[..=k * every]` (orange where
/// o4 >= 0, blue where o4 < 0, the current position red, the 6 m circle and
/// the source as in [`frame_rgb`]); positions in the border are not shown.
pub fn write_track_gif(
    s: &Scenario,
    track: &[(f32, f32, bool)],
    every: u32,
    scale: u32,
    path: &Path,
) -> Result<()> {
    let every = every.max(1) as usize;
    let (w, h, _) = frame_rgb(s, 0, 0, scale);
    if w > u16::MAX as u32 || h > u16::MAX as u32 {
        return Err(Error::Input("image too large for GIF".into()));
    }
    let palette = gif_palette();
    let ppm = scale as f32 / s.info.cell;
    let pixel = |x: f32, y: f32| -> Option<usize> {
        let px = (x * ppm) as i64;
        let py = h as i64 - 1 - (y * ppm) as i64;
        (px >= 0 && py >= 0 && px < w as i64 && py < h as i64)
            .then(|| (py as u32 * w + px as u32) as usize)
    };
    let mut buf = Vec::new();
    {
        let gerr = |e: gif::EncodingError| Error::Input(format!("GIF: {e}"));
        let mut enc = gif::Encoder::new(&mut buf, w as u16, h as u16, &palette).map_err(gerr)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(gerr)?;
        let last = track.len().min(s.info.frames as usize);
        for k in (0..last).step_by(every) {
            let (_, _, px) = frame_rgb(s, k as u32, 0, scale);
            let mut idx = indexed(&px);
            for &(x, y, o4) in &track[..=k] {
                if let Some(i) = pixel(x, y) {
                    idx[i] = if o4 { 254 } else { 253 };
                }
            }
            let (x, y, _) = track[k];
            for (dx, dy) in [(0.0, 0.0), (0.5, 0.0), (-0.5, 0.0), (0.0, 0.5), (0.0, -0.5)] {
                if let Some(i) = pixel(x + dx, y + dy) {
                    idx[i] = 252;
                }
            }
            let mut frame = gif::Frame::from_indexed_pixels(w as u16, h as u16, idx, None);
            frame.delay = 10;
            enc.write_frame(&frame).map_err(gerr)?;
        }
    }
    crate::io::write_atomic(path, &buf)
}
