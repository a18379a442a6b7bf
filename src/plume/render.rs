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

/// A GIF palette: `ramp` colours at indices 0.. followed by `fixed`
/// (at most 256 in all), as the encoder wants it (RGB triples).
pub fn palette(ramp: &[[u8; 3]], fixed: &[[u8; 3]]) -> Vec<u8> {
    assert!(
        ramp.len() + fixed.len() <= 256,
        "a GIF palette has 256 colours"
    );
    ramp.iter().chain(fixed).flatten().copied().collect()
}

/// The GIF palette of the plume animations: 0..=251 a grey ramp, 252 red
/// (the 6 m circle, the robot), 253 blue (the source; a track with o4 < 0),
/// 254 orange (a track with o4 >= 0), 255 black.
fn gif_palette() -> Vec<u8> {
    let ramp: Vec<[u8; 3]> = (0..252u32)
        .map(|g| {
            let v = (g * 255 / 251) as u8;
            [v, v, v]
        })
        .collect();
    palette(
        &ramp,
        &[[220, 30, 30], [40, 90, 220], [255, 140, 0], [0, 0, 0]],
    )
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

/// An animated GIF being encoded in memory: frames of palette indices,
/// looping forever, written atomically by [`GifAnim::finish`].
pub struct GifAnim {
    enc: gif::Encoder<Vec<u8>>,
    w: u16,
    h: u16,
    /// Delay of a frame (1/100 s).
    pub delay_cs: u16,
}

fn gerr(e: gif::EncodingError) -> Error {
    Error::Input(format!("GIF: {e}"))
}

impl GifAnim {
    /// A `w` x `h` animation with `palette` (RGB triples) playing at `fps`
    /// frames per second (GIF delays are in 1/100 s: 100 / fps, at least 2).
    pub fn new(w: u32, h: u32, palette: &[u8], fps: f32) -> Result<GifAnim> {
        if w > u16::MAX as u32 || h > u16::MAX as u32 {
            return Err(Error::Input("image too large for GIF".into()));
        }
        let mut enc = gif::Encoder::new(Vec::new(), w as u16, h as u16, palette).map_err(gerr)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(gerr)?;
        Ok(GifAnim {
            enc,
            w: w as u16,
            h: h as u16,
            delay_cs: (100.0 / fps.max(0.01)).round().clamp(2.0, 65535.0) as u16,
        })
    }

    /// Appends a frame of `w * h` palette indices shown for `delay_cs`
    /// (`None`: the animation's delay).
    pub fn frame(&mut self, idx: Vec<u8>, delay_cs: Option<u16>) -> Result<()> {
        let mut f = gif::Frame::from_indexed_pixels(self.w, self.h, idx, None);
        f.delay = delay_cs.unwrap_or(self.delay_cs);
        self.enc.write_frame(&f).map_err(gerr)
    }

    /// Ends the animation and writes it to `path` (atomically).
    pub fn finish(self, path: &Path) -> Result<()> {
        let bytes = self
            .enc
            .into_inner()
            .map_err(|e| Error::Input(format!("GIF: {e}")))?;
        crate::io::write_atomic(path, &bytes)
    }
}

/// Writes an animation of frames `start, start+every, ...` (at most `max`) as a GIF
/// playing at 10 frames per second.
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
    let mut anim = GifAnim::new(w, h, &gif_palette(), 10.0)?;
    let mut k = start;
    let mut n = 0;
    while k < s.info.frames && n < max {
        let (_, _, px) = frame_rgb(s, k, threshold, scale);
        anim.frame(indexed(&px), None)?;
        k += every;
        n += 1;
    }
    anim.finish(path)
}
