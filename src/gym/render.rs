//! An RGB frame of a gym world: the plume frame that env 0 senses now
//! (`plume::render::frame_rgb`: grey ramp, or black where a threshold is
//! met; the 6 m circle; the random-start box) with every robot on the
//! same scenario as a red disc and a short line along its heading (robots
//! in the border, outside the plume area, are not shown).

use super::world::VecWorld;
use crate::plume::render::frame_rgb;

/// Pixels per cell of [`rgb`]'s frames.
pub const SCALE: u32 = 2;

/// (height, width, pixels as RGB rows from the top).
pub fn rgb(w: &VecWorld) -> (u32, u32, Vec<u8>) {
    let setup = w.setup();
    let poses = w.poses();
    let si = poses.first().map(|p| p.3).unwrap_or(0);
    let scen = &setup.scenarios[si as usize];
    let k = w.step_of(0).min(scen.info.frames - 1);
    let (wd, ht, mut px) = frame_rgb(scen, k, setup.c_thr, SCALE);
    let ppm = SCALE as f32 / scen.info.cell;
    let mut put = |x: f32, y: f32, rgb: [u8; 3]| {
        let pxx = (x * ppm).floor() as i64;
        let py = ht as i64 - 1 - (y * ppm).floor() as i64;
        if pxx >= 0 && py >= 0 && pxx < wd as i64 && py < ht as i64 {
            let o = ((py as u32 * wd + pxx as u32) * 3) as usize;
            px[o..o + 3].copy_from_slice(&rgb);
        }
    };
    let red = [220, 30, 30];
    let dark = [120, 0, 0];
    for &(x, y, psi, s) in &poses {
        if s != si {
            continue;
        }
        // a disc of 0.8 m, then 2.5 m along the heading
        let r = 0.8f32;
        let steps = (r * ppm).ceil() as i32;
        for iy in -steps..=steps {
            for ix in -steps..=steps {
                let (dx, dy) = (ix as f32 / ppm, iy as f32 / ppm);
                if dx * dx + dy * dy <= r * r {
                    put(x + dx, y + dy, red);
                }
            }
        }
        let (c, s_) = (psi.cos(), psi.sin());
        let n = (2.5 * ppm) as i32;
        for t in 0..=n {
            let l = t as f32 / ppm;
            put(x + c * l, y + s_ * l, dark);
        }
    }
    (ht, wd, px)
}
