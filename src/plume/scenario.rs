//! A generated scenario in memory and on disk.
//!
//! File layout (little-endian), version 1:
//! ```text
//! magic      16 bytes  "GPUEVO-SCENARIO\0"
//! version    u32       1
//! header_len u32       length of the JSON header
//! header     JSON      ScenarioInfo: preset, seed, geometry, model parameters, backend
//! conc       frames * ny * nx bytes (u8 concentration, row-major, row 0 at y = 0)
//! wind       frames * wny * wnx * 2 f32 (u_x, u_y per wind-grid node)
//! crc32      u32       CRC-32 of every byte before it
//! ```
//! Writes go to a temporary file in the same folder, then rename, so a file
//! with the final name is always complete. Reads check magic, version, the
//! exact length (truncation) and the checksum (corruption), each with its own
//! message.

use std::path::Path;

use super::{wind_sample, ScenarioInfo};
use crate::error::{Error, Result};
use crate::io::write_atomic;

pub const MAGIC: &[u8; 16] = b"GPUEVO-SCENARIO\0";
pub const VERSION: u32 = 1;

/// A whole scenario: every frame's concentration and wind.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    pub info: ScenarioInfo,
    /// `frames * ny * nx` u8 values.
    pub conc: Vec<u8>,
    /// `frames * wny * wnx` wind vectors.
    pub wind: Vec<[f32; 2]>,
}

impl Scenario {
    /// A scenario's description without its frames (for an evaluator whose
    /// frames live on the GPU: `eval::gpu::GpuEvaluator::from_resident`).
    pub fn described(info: ScenarioInfo) -> Scenario {
        Scenario {
            info,
            conc: Vec::new(),
            wind: Vec::new(),
        }
    }

    pub fn cells(&self) -> usize {
        (self.info.nx * self.info.ny) as usize
    }

    pub fn nodes(&self) -> usize {
        (self.info.wnx * self.info.wny) as usize
    }

    /// The u8 concentration frame `k` (row-major, row 0 at y = 0).
    pub fn frame(&self, k: u32) -> &[u8] {
        let c = self.cells();
        &self.conc[k as usize * c..(k as usize + 1) * c]
    }

    pub fn wind_frame(&self, k: u32) -> &[[f32; 2]] {
        let n = self.nodes();
        &self.wind[k as usize * n..(k as usize + 1) * n]
    }

    /// Frame k's wind as x, y pairs in one flat slice (the CPU fast path's
    /// gathers index it).
    pub fn wind_xy(&self, k: u32) -> &[f32] {
        bytemuck::cast_slice(self.wind_frame(k))
    }

    /// Raw concentration at world position (x, y) in frame k; 0 outside the
    /// plume area (the random toroid's border).
    pub fn conc_at(&self, k: u32, x: f32, y: f32) -> u8 {
        let i = &self.info;
        if !(x >= 0.0 && y >= 0.0 && x < i.area && y < i.area) {
            return 0;
        }
        let cx = ((x / i.cell) as u32).min(i.nx - 1);
        let cy = ((y / i.cell) as u32).min(i.ny - 1);
        self.frame(k)[(cy * i.nx + cx) as usize]
    }

    /// The wind a sensor reads at (x, y) in frame k (anywhere in the world).
    pub fn wind_at(&self, k: u32, x: f32, y: f32) -> [f32; 2] {
        let i = &self.info;
        wind_sample(self.wind_frame(k), i.wnx, i.wny, i.wx0, i.wy0, i.wdx, x, y)
    }

    /// Serialises the scenario into the file layout above.
    pub fn to_bytes(&self) -> Vec<u8> {
        let header = serde_json::to_vec(&self.info).expect("header serialises");
        let mut out =
            Vec::with_capacity(24 + header.len() + self.conc.len() + self.wind.len() * 8 + 4);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        out.extend_from_slice(&self.conc);
        for w in &self.wind {
            out.extend_from_slice(&w[0].to_le_bytes());
            out.extend_from_slice(&w[1].to_le_bytes());
        }
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Parses a file's bytes; `path` is only used in messages.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Scenario> {
        let bad = |m: String| Error::format(path, m);
        if bytes.len() < 24 || &bytes[..16] != MAGIC {
            return Err(bad(
                "not a gpuevo scenario file (create one with `gpuevo plume generate`)".into(),
            ));
        }
        let version = u32::from_le_bytes(bytes[16..20].try_into().unwrap());
        if version != VERSION {
            return Err(bad(format!(
                "scenario file version {version} is not supported (this gpuevo reads version {VERSION}); regenerate it"
            )));
        }
        let hlen = u32::from_le_bytes(bytes[20..24].try_into().unwrap()) as usize;
        if bytes.len() < 24 + hlen {
            return Err(bad(
                "truncated scenario file (header incomplete); regenerate it".into(),
            ));
        }
        let info: ScenarioInfo = serde_json::from_slice(&bytes[24..24 + hlen])
            .map_err(|e| bad(format!("corrupt scenario header: {e}")))?;
        check_header(&info).map_err(|m| {
            bad(format!(
                "inconsistent scenario header: {m}; the file was edited or is corrupt, regenerate it"
            ))
        })?;
        let cells = (info.nx as usize) * (info.ny as usize) * info.frames as usize;
        let nodes = (info.wnx as usize) * (info.wny as usize) * info.frames as usize;
        let expect = 24 + hlen + cells + nodes * 8 + 4;
        if bytes.len() != expect {
            return Err(bad(format!(
                "truncated or padded scenario file: {} bytes, expected {expect} for {} frames of {}x{}; regenerate it",
                bytes.len(),
                info.frames,
                info.nx,
                info.ny
            )));
        }
        let body = &bytes[..expect - 4];
        let stored = u32::from_le_bytes(bytes[expect - 4..].try_into().unwrap());
        let actual = crc32fast::hash(body);
        if stored != actual {
            return Err(bad(format!(
                "checksum mismatch (stored {stored:08x}, computed {actual:08x}): the file is corrupt; regenerate it"
            )));
        }
        let c0 = 24 + hlen;
        let mut conc = huge_vec::<u8>(cells);
        conc.extend_from_slice(&bytes[c0..c0 + cells]);
        let mut wind = huge_vec::<[f32; 2]>(nodes);
        wind.extend(bytes[c0 + cells..expect - 4].chunks_exact(8).map(|b| {
            [
                f32::from_le_bytes(b[0..4].try_into().unwrap()),
                f32::from_le_bytes(b[4..8].try_into().unwrap()),
            ]
        }));
        Ok(Scenario { info, conc, wind })
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        write_atomic(path, &self.to_bytes())
    }
}

/// A header's sizes and geometry are what its own model parameters give
/// (so no size read from a file can be zero, huge or inconsistent).
fn check_header(info: &ScenarioInfo) -> std::result::Result<(), String> {
    if info.imported.is_some() {
        return check_imported(info);
    }
    info.params.validate()?;
    let m = super::PlumeModel::from_params(&info.preset, &info.params, info.seed);
    let s = &m.stat;
    let same = |name: &str, got: f64, want: f64| -> std::result::Result<(), String> {
        if got == want {
            Ok(())
        } else {
            Err(format!("{name} is {got} but its parameters give {want}"))
        }
    };
    same("nx", info.nx as f64, s.nx as f64)?;
    same("ny", info.ny as f64, s.ny as f64)?;
    same("wnx", info.wnx as f64, s.wnx as f64)?;
    same("wny", info.wny as f64, s.wny as f64)?;
    same("frames", info.frames as f64, m.frames() as f64)?;
    same("cell", info.cell as f64, s.cell as f64)?;
    same("dt", info.dt as f64, s.dt as f64)?;
    same("wx0", info.wx0 as f64, s.wx0 as f64)?;
    same("wy0", info.wy0 as f64, s.wy0 as f64)?;
    same("wdx", info.wdx as f64, s.wdx as f64)?;
    same("area", info.area as f64, info.params.area as f64)?;
    same("border", info.border as f64, info.params.border as f64)?;
    same(
        "source x",
        info.source[0] as f64,
        info.params.source[0] as f64,
    )?;
    same(
        "source y",
        info.source[1] as f64,
        info.params.source[1] as f64,
    )?;
    Ok(())
}

/// The most cells (frames x rows x columns) of an imported scenario.
pub const MAX_IMPORTED_CELLS: u64 = 1 << 38;

/// An imported scenario's header is consistent in itself: a square plume
/// area of `nx` cells of `cell` m, a wind grid of at least 2 x 2 nodes,
/// the source inside the area, sizes within bounds (its `params` are the
/// preset's, with this geometry, and were not generated from).
fn check_imported(i: &ScenarioInfo) -> std::result::Result<(), String> {
    let fin = |name: &str, v: f32| {
        if v.is_finite() {
            Ok(())
        } else {
            Err(format!("{name} is {v}"))
        }
    };
    for (n, v) in [
        ("cell", i.cell),
        ("dt", i.dt),
        ("wdx", i.wdx),
        ("wx0", i.wx0),
        ("wy0", i.wy0),
        ("area", i.area),
        ("border", i.border),
    ] {
        fin(n, v)?;
    }
    if i.nx == 0 || i.nx != i.ny {
        return Err(format!(
            "an imported plume area is square, got {}x{}",
            i.nx, i.ny
        ));
    }
    if i.frames == 0 || (i.frames as u64) * (i.nx as u64) * (i.ny as u64) > MAX_IMPORTED_CELLS {
        return Err(format!(
            "{} frames of {}x{} is out of range",
            i.frames, i.nx, i.ny
        ));
    }
    if i.wnx < 2 || i.wny < 2 || (i.wnx as u64) * (i.wny as u64) > 1 << 24 {
        return Err(format!("wind grid {}x{} is out of range", i.wnx, i.wny));
    }
    if !(i.cell > 0.0 && i.dt > 0.0 && i.wdx > 0.0 && i.border >= 0.0) {
        return Err(
            "cell, dt and the wind spacing must be positive, the border not negative".into(),
        );
    }
    if i.area != i.nx as f32 * i.cell {
        return Err(format!(
            "area {} is not {} cells of {} m",
            i.area, i.nx, i.cell
        ));
    }
    let [x, y] = i.source;
    if !(x >= 0.0 && y >= 0.0 && x <= i.area && y <= i.area) {
        return Err(format!("source ({x}, {y}) lies outside the plume area"));
    }
    Ok(())
}

/// An empty vector with room for `n` values whose memory the kernel is
/// asked to back with transparent huge pages (Linux; elsewhere, or where
/// the kernel declines, an ordinary vector): the robots read a scenario's
/// frames one after the other, a few bytes of each, and with 4 KiB pages
/// nearly every read of a new frame is a TLB miss.
pub fn huge_vec<T>(n: usize) -> Vec<T> {
    // (the advice must come before the pages are first touched)
    let v: Vec<T> = Vec::with_capacity(n);
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let start = v.as_ptr() as usize;
        let end = start + n * std::mem::size_of::<T>();
        let (a, b) = (start.next_multiple_of(HUGE), end / HUGE * HUGE);
        if b > a {
            // SAFETY: advice on pages this vector owns (its capacity); it
            // changes no contents, and a refusal is harmless.
            unsafe {
                libc::madvise(a as *mut libc::c_void, b - a, libc::MADV_HUGEPAGE);
            }
        }
    }
    v
}

/// `n` copies of `x` in a [`huge_vec`].
pub fn huge_filled<T: Clone>(n: usize, x: T) -> Vec<T> {
    let mut v = huge_vec(n);
    v.resize(n, x);
    v
}

/// A [`huge_filled`] buffer whose first value starts a cache line (64
/// bytes): the allocator's large blocks start 16 bytes past a page, so a
/// tiled scenario's 128-byte wind entries of a node would straddle three
/// lines instead of two, and the lines the fast path asks the cache for in
/// advance (`eval::fast::PrefetchPlan`) would miss the third. Derefs to the
/// `n` values.
pub struct LineAligned<T> {
    buf: Vec<T>,
    lead: usize,
    len: usize,
}

/// Bytes per cache line.
pub const LINE: usize = 64;

impl<T: Clone> LineAligned<T> {
    /// `n` copies of `x`, the first at a line start.
    pub fn filled(n: usize, x: T) -> Self {
        let size = std::mem::size_of::<T>().max(1);
        assert!(LINE.is_multiple_of(size), "values that tile a line");
        let spare = LINE / size;
        let buf = huge_filled(n + spare, x);
        let lead = (buf.as_ptr() as usize).next_multiple_of(LINE) - buf.as_ptr() as usize;
        // (an allocation is aligned to T, so the gap is whole values)
        let lead = lead / size;
        LineAligned { buf, lead, len: n }
    }
}

impl<T> std::ops::Deref for LineAligned<T> {
    type Target = [T];
    #[inline(always)]
    fn deref(&self) -> &[T] {
        &self.buf[self.lead..self.lead + self.len]
    }
}

impl<T> std::ops::DerefMut for LineAligned<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T] {
        &mut self.buf[self.lead..self.lead + self.len]
    }
}

impl Scenario {
    pub fn load(path: &Path) -> Result<Scenario> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        Scenario::from_bytes(&bytes, path)
    }
}
