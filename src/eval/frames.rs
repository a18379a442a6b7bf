//! A scenario's frames laid out for the CPU fast path ([`TiledFrames`]):
//! the same values as `Scenario::frame` and `Scenario::wind_frame`, in an
//! order that follows a robot through time instead of sweeping whole
//! frames.
//!
//! A scenario stores frame after frame (25.6 KB of concentration and 7.7 KB
//! of wind each; ~80 MB in all), and a robot reads a few bytes of every
//! frame, one frame per step: almost every read of a new step is a cache
//! miss, and a small batch (an evolution of 180 robots) runs at memory
//! latency. Here the frames come in tiles of [`TILE`] consecutive frames,
//! and within a tile every cell (every wind node) holds its [`TILE`] values
//! together: a robot that stays within a few cells for [`TILE`] steps reads
//! one line of concentration and two of wind (one per row of wind nodes)
//! for all of them. Each wind entry holds the node and its +x neighbour
//! (`u, v` of node n, then of node n + 1), so the sensor's four nodes are two
//! 16-byte loads per robot (no gather).
//!
//! The layout changes no value: the fast path reads from it exactly what
//! the twin reads from the frames (tested bit for bit).

use rayon::prelude::*;

use crate::plume::scenario::LineAligned;
use crate::plume::Scenario;

/// Frames per tile.
pub const TILE: usize = 8;

/// Bytes after the last tile's concentration (a gather reads 4 bytes).
pub const PAD: usize = 4;

/// Floats per wind entry: `(u, v)` of the node and of its +x neighbour.
pub const WIND_ENTRY: usize = 4;

/// One scenario's frames in tiles (see the module docs).
pub struct TiledFrames {
    /// `[tile][cell][t]`: the u8 concentration of cell `cell` at frame
    /// `tile * TILE + t`, then [`PAD`] zeros (from a line start: a cell's
    /// tile never straddles two lines).
    pub conc: LineAligned<u8>,
    /// `[tile][node][t][WIND_ENTRY]` (from a line start: a node's tile is
    /// two lines, steps 0-3 and 4-7).
    pub wind: LineAligned<f32>,
    pub cells: usize,
    pub nodes: usize,
    /// Wind nodes per row.
    pub wnx: usize,
    /// Frames (the tiles hold `frames.div_ceil(TILE) * TILE`, zero-padded).
    pub frames: usize,
}

impl TiledFrames {
    pub fn new(s: &Scenario) -> TiledFrames {
        let cells = s.cells();
        let nodes = s.nodes();
        let wnx = s.info.wnx as usize;
        let frames = s.info.frames as usize;
        let tiles = frames.div_ceil(TILE);
        // (and PAD bytes more, so every value can be read as 4 bytes)
        let mut conc = LineAligned::filled(tiles * cells * TILE + PAD, 0u8);
        // (written in order, reading the tile's frames side by side)
        conc[..tiles * cells * TILE]
            .par_chunks_mut(cells * TILE)
            .enumerate()
            .for_each(|(tile, out)| {
                let n = TILE.min(frames - tile * TILE);
                let f: Vec<&[u8]> = (0..n).map(|t| s.frame((tile * TILE + t) as u32)).collect();
                for (c, o) in out.chunks_exact_mut(TILE).enumerate() {
                    for t in 0..n {
                        o[t] = f[t][c];
                    }
                }
            });
        let mut wind = LineAligned::filled(tiles * nodes * TILE * WIND_ENTRY, 0f32);
        wind.par_chunks_mut(nodes * TILE * WIND_ENTRY)
            .enumerate()
            .for_each(|(tile, out)| {
                let n = TILE.min(frames - tile * TILE);
                let w: Vec<&[[f32; 2]]> = (0..n)
                    .map(|t| s.wind_frame((tile * TILE + t) as u32))
                    .collect();
                for (node, o) in out.chunks_exact_mut(TILE * WIND_ENTRY).enumerate() {
                    // the +x neighbour, clamped at the row's end (the
                    // sensor never reads past it: its cell's x node is at
                    // most wnx - 2)
                    let e = if (node + 1) % wnx == 0 {
                        node
                    } else {
                        node + 1
                    };
                    for t in 0..n {
                        let (a, b) = (w[t][node], w[t][e]);
                        o[t * WIND_ENTRY..(t + 1) * WIND_ENTRY]
                            .copy_from_slice(&[a[0], a[1], b[0], b[1]]);
                    }
                }
            });
        TiledFrames {
            conc,
            wind,
            cells,
            nodes,
            wnx,
            frames,
        }
    }

    /// Index of frame `k`'s value of cell 0 in `conc`: cell c's is
    /// `conc_base(k) + c * TILE`.
    #[inline(always)]
    pub fn conc_base(&self, k: u32) -> u32 {
        let (tile, t) = (k as usize / TILE, k as usize % TILE);
        (tile * self.cells * TILE + t) as u32
    }

    /// Index of frame `k`'s entry of node 0 in `wind`: node n's is
    /// `wind_base(k) + n * TILE * WIND_ENTRY`.
    #[inline(always)]
    pub fn wind_base(&self, k: u32) -> u32 {
        let (tile, t) = (k as usize / TILE, k as usize % TILE);
        ((tile * self.nodes * TILE + t) * WIND_ENTRY) as u32
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.conc.len() + self.wind.len() * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Preset, PresetKind};
    use crate::plume::PlumeModel;

    /// Every value of the frames is where the index functions say, wind
    /// entries with their +x neighbour, for a frame count that leaves a
    /// partial tile.
    #[test]
    fn tiles_hold_the_frames() {
        let mut p = Preset::builtin(PresetKind::Low).unwrap().plume;
        p.frames = 21;
        let info = PlumeModel::from_params("low", &p, 1).info("cpu");
        let (frames, wnx) = (info.frames, info.wnx);
        let nodes = (info.wnx * info.wny) as usize;
        let cells = (info.nx * info.ny) as usize;
        let conc: Vec<u8> = (0..cells * frames as usize)
            .map(|i| (i * 7 % 251) as u8)
            .collect();
        let wind: Vec<[f32; 2]> = (0..nodes * frames as usize)
            .map(|i| [i as f32, -(i as f32) * 0.5])
            .collect();
        let s = Scenario { info, conc, wind };
        let t = TiledFrames::new(&s);
        for k in 0..frames {
            let f = s.frame(k);
            let w = s.wind_frame(k);
            for (c, &v) in f.iter().enumerate() {
                assert_eq!(t.conc[t.conc_base(k) as usize + c * TILE], v);
            }
            for n in 0..nodes {
                let o = t.wind_base(k) as usize + n * TILE * WIND_ENTRY;
                assert_eq!(t.wind[o..o + 2], w[n]);
                if (n + 1) % wnx as usize != 0 {
                    assert_eq!(t.wind[o + 2..o + 4], w[n + 1]);
                }
            }
        }
    }
}
