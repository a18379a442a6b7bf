//! Scenarios from recorded or external plumes: a concentration movie
//! (frames x H x W, u8 or float) and its wind (a movie of frames x H' x
//! W' x 2, one steady field 1 x H' x W' x 2, or a constant mean wind)
//! turned into a normal scenario file (`scenario`'s format, version and
//! checksum, written atomically) whose header's `imported` says how
//! (`super::ImportInfo`). Behind `gpuevo plume import` (with a minimal
//! `.npy` reader, [`read_npy`]) and the Python package's
//! `gpuevo.Scenario.from_arrays`.
//!
//! Mapping, stated in the header:
//! * **sensor**: u8 = min(255, round(value * scale)); `scale` defaults to 1
//!   for u8 movies and to 255 / max for float movies (the movie's largest
//!   value reads 255). NaN, infinite or negative values are refused.
//! * **space**: cell (i, j) of a frame (row i, column j) covers
//!   x in [j cell, (j + 1) cell), y in [i cell, (i + 1) cell): row 0 at
//!   y = 0. The plume area is square; a movie with H != W is refused
//!   unless `pad` (zeros at high y or x up to the larger side).
//! * **wind**: node (i, j) of the wind grid lies at (x0 + j s, y0 + i s);
//!   by default x0 = y0 = 0 and s = W cell / (W' - 1), the grid spanning
//!   the movie (its y spacing must then agree), else `wind_origin` and
//!   `wind_cell`. Outside the grid the sensor reads the nearest edge
//!   (as for generated scenarios). A constant wind is a 2 x 2 grid over
//!   the whole world.
//! * **time**: frame k of the scenario (the robot's step k, dt the
//!   robot's) is frame k of the movie when their intervals agree; a movie
//!   with another interval needs `resample` (frame round(k dt / dt_in));
//!   one shorter than the run needs `looped` (the frame index modulo the
//!   movie's frames). Without either, a mismatch is refused.
//! * **size**: the scenario's memory is checked before it is made
//!   (`resources::check`), and more than `scenario::MAX_IMPORTED_CELLS`
//!   cells are refused.

use std::path::Path;

use super::scenario::{huge_vec, MAX_IMPORTED_CELLS};
use super::{ImportInfo, Scenario, ScenarioInfo};
use crate::config::Preset;
use crate::error::{Error, Result};

/// A concentration movie's values, row-major (frame, row, column).
#[derive(Clone, Copy, Debug)]
pub enum Conc<'a> {
    U8(&'a [u8]),
    F32(&'a [f32]),
    F64(&'a [f64]),
}

impl Conc<'_> {
    fn len(&self) -> usize {
        match self {
            Conc::U8(v) => v.len(),
            Conc::F32(v) => v.len(),
            Conc::F64(v) => v.len(),
        }
    }
    fn dtype(&self) -> &'static str {
        match self {
            Conc::U8(_) => "uint8",
            Conc::F32(_) => "float32",
            Conc::F64(_) => "float64",
        }
    }
    #[inline]
    fn get(&self, i: usize) -> f64 {
        match self {
            Conc::U8(v) => v[i] as f64,
            Conc::F32(v) => v[i] as f64,
            Conc::F64(v) => v[i],
        }
    }
}

/// The wind of a movie.
#[derive(Clone, Copy, Debug)]
pub enum Wind<'a> {
    /// (u, v) per node, `[frames, rows, columns]` with frames equal to the
    /// movie's, or 1 (a steady field).
    Grid { data: &'a [f32], shape: [usize; 3] },
    /// A constant mean wind (u, v) in m/s.
    Constant([f32; 2]),
}

/// Everything an import needs.
#[derive(Clone, Debug)]
pub struct Movie<'a> {
    pub conc: Conc<'a>,
    /// `[frames, rows (H), columns (W)]`.
    pub shape: [usize; 3],
    pub wind: Wind<'a>,
    /// The movie's frame interval (s).
    pub dt: f32,
    /// The side of a cell (m).
    pub cell: f32,
    /// The source (m), inside the plume area.
    pub source: [f32; 2],
    /// The sensor mapping (see the module docs); `None`: the default.
    pub scale: Option<f64>,
    pub looped: bool,
    pub resample: bool,
    pub pad: bool,
    /// The toroid's border around the plume area (m); `None`: the preset's.
    pub border: Option<f32>,
    pub wind_origin: Option<[f32; 2]>,
    pub wind_cell: Option<f32>,
    /// The scenario's seed (a label: its place in a preset's sets).
    pub seed: u64,
    /// Where it came from, for the header.
    pub origin: String,
}

fn bad(m: String) -> Error {
    Error::Input(m)
}

/// The scenario of `movie` for `preset`'s robot (its dt and steps) and
/// plume parameters (the header's `params`, with the movie's geometry):
/// the movie's checks in the order of the module docs (shape, time, space,
/// wind, memory, values), then its frames, wind and header.
pub fn import(movie: &Movie, preset: &Preset) -> Result<Scenario> {
    check_shape(movie)?;
    let time = Timing::of(movie, preset.robot.dt, preset.robot.steps as usize)?;
    let space = Space::of(movie, preset, time.out_frames)?;
    let grid = WindGrid::of(movie, &space)?;
    // memory: the frames, the wind, and the file's bytes while it is written
    let wind_nodes = time.out_frames as u64 * (grid.wnx * grid.wny) as u64;
    crate::resources::check(
        "this import",
        2 * space.cells + 2 * wind_nodes * 8 + movie.conc.len() as u64,
    )?;
    let (scale, max_in) = sensor_scale(movie)?;
    let conc = conc_frames(movie, &time, &space, scale);
    let wind = wind_frames(movie, &time, &grid, wind_nodes);
    let info = header(movie, preset, &time, &space, grid, scale, max_in);
    Ok(Scenario { info, conc, wind })
}

/// The movie's shape against its values, and its dt and cell.
fn check_shape(movie: &Movie) -> Result<()> {
    let [f_in, h, w] = movie.shape;
    if f_in == 0 || h == 0 || w == 0 {
        return Err(bad(format!(
            "the concentration movie must have shape (frames, H, W) with every size >= 1, got {:?}",
            movie.shape
        )));
    }
    if movie.conc.len() != f_in * h * w {
        return Err(bad(format!(
            "the concentration movie has {} values, not frames x H x W = {f_in} x {h} x {w}",
            movie.conc.len()
        )));
    }
    for (name, v) in [("dt", movie.dt), ("cell", movie.cell)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(format!("{name} must be a positive number, got {v}")));
        }
    }
    Ok(())
}

/// Time: which movie frame each scenario frame shows.
struct Timing {
    /// The movie's frames.
    f_in: usize,
    same_dt: bool,
    looped: bool,
    /// Robot dt / movie dt.
    ratio: f64,
    /// The scenario's frames.
    out_frames: usize,
}

impl Timing {
    /// The time mapping of `movie` for a robot of `steps` steps of `dt`.
    fn of(movie: &Movie, dt: f32, steps: usize) -> Result<Self> {
        let f_in = movie.shape[0];
        let same_dt = (movie.dt - dt).abs() <= 1e-6 * dt;
        if !same_dt && !movie.resample {
            return Err(bad(format!(
                "the movie's frame interval is {} s but the robot senses every {} s: resample it explicitly (--resample / resample=True: the nearest frame in time)",
                movie.dt, dt
            )));
        }
        let t = Timing {
            f_in,
            same_dt,
            looped: movie.looped,
            ratio: dt as f64 / movie.dt as f64,
            out_frames: if same_dt && !movie.looped {
                f_in
            } else {
                steps
            },
        };
        let last_needed = t.needed_in(steps - 1);
        if last_needed >= f_in && !movie.looped {
            return Err(bad(format!(
                "the movie has {f_in} frames of {} s ({:.1} s) but a run of {} steps of {} s needs {} frames: loop it explicitly (--loop / loop=True) or give a longer movie",
                movie.dt,
                f_in as f64 * movie.dt as f64,
                steps,
                dt,
                last_needed + 1
            )));
        }
        Ok(t)
    }

    /// The movie frame scenario frame `k` shows, before looping.
    fn needed_in(&self, k: usize) -> usize {
        if self.same_dt {
            k
        } else {
            (k as f64 * self.ratio).round() as usize
        }
    }

    /// The movie frame scenario frame `k` shows.
    fn frame_of(&self, k: usize) -> usize {
        self.needed_in(k) % self.f_in
    }

    /// The header's words for the mapping.
    fn describe(&self) -> &'static str {
        match (self.same_dt, self.looped) {
            (true, false) => "as recorded",
            (true, true) => "looped",
            (false, false) => "resampled (nearest frame)",
            (false, true) => "resampled (nearest frame), looped",
        }
    }
}

/// Space: the square plume area the movie is padded to, its border and
/// the scenario's cells.
struct Space {
    /// Cells per side.
    n: usize,
    /// Cells of all frames.
    cells: u64,
    area: f32,
    border: f32,
}

impl Space {
    fn of(movie: &Movie, preset: &Preset, out_frames: usize) -> Result<Self> {
        let [_, h, w] = movie.shape;
        if h != w && !movie.pad {
            return Err(bad(format!(
                "the plume area is square but the movie is {h} x {w} (H x W): pad it explicitly (--pad / pad=True: zeros up to {} x {})",
                h.max(w),
                h.max(w)
            )));
        }
        let n = h.max(w);
        let cells = out_frames as u64 * (n * n) as u64;
        if cells > MAX_IMPORTED_CELLS {
            return Err(bad(format!(
                "{out_frames} frames of {n} x {n} cells is more than an imported scenario may hold ({MAX_IMPORTED_CELLS} cells)"
            )));
        }
        let area = n as f32 * movie.cell;
        let border = movie.border.unwrap_or(preset.plume.border);
        if !(border.is_finite() && border >= 0.0) {
            return Err(bad(format!("border must be >= 0 m, got {border}")));
        }
        let [sx, sy] = movie.source;
        if !(sx >= 0.0 && sy >= 0.0 && sx <= area && sy <= area) {
            return Err(bad(format!(
                "the source ({sx}, {sy}) lies outside the plume area [0, {area}] x [0, {area}] m"
            )));
        }
        Ok(Space {
            n,
            cells,
            area,
            border,
        })
    }
}

/// The scenario's wind grid: nodes, origin, spacing, the movie's wind
/// frames (1: steady) and the header's description.
struct WindGrid {
    wnx: usize,
    wny: usize,
    x0: f32,
    y0: f32,
    dx: f32,
    frames: usize,
    desc: String,
}

impl WindGrid {
    fn of(movie: &Movie, space: &Space) -> Result<Self> {
        let (f_in, h, w) = (movie.shape[0], movie.shape[1], movie.shape[2]);
        let (area, border) = (space.area, space.border);
        match movie.wind {
            Wind::Constant(u) => {
                if !(u[0].is_finite() && u[1].is_finite()) {
                    return Err(bad(format!(
                        "the constant wind ({}, {}) must be finite",
                        u[0], u[1]
                    )));
                }
                Ok(WindGrid {
                    wnx: 2,
                    wny: 2,
                    x0: -border,
                    y0: -border,
                    dx: area + 2.0 * border,
                    frames: 1,
                    desc: format!("constant ({}, {}) m/s", u[0], u[1]),
                })
            }
            Wind::Grid { data, shape } => {
                let [wf, wh, ww] = shape;
                if wf != f_in && wf != 1 {
                    return Err(bad(format!(
                        "the wind movie has {wf} frames but the concentration movie {f_in}: give one wind frame per concentration frame, or one steady field"
                    )));
                }
                if wh < 2 || ww < 2 {
                    return Err(bad(format!(
                        "the wind grid must have at least 2 x 2 nodes, got {wh} x {ww}"
                    )));
                }
                if data.len() != wf * wh * ww * 2 {
                    return Err(bad(format!(
                        "the wind movie has {} values, not frames x H' x W' x 2 = {wf} x {wh} x {ww} x 2",
                        data.len()
                    )));
                }
                if let Some(i) = data.iter().position(|v| !v.is_finite()) {
                    return Err(bad(format!(
                        "the wind movie has a non-finite value ({}) at frame {}",
                        data[i],
                        i / (wh * ww * 2)
                    )));
                }
                let (x0, y0) = match movie.wind_origin {
                    Some([x, y]) => (x, y),
                    None => (0.0, 0.0),
                };
                let s = match movie.wind_cell {
                    Some(s) => s,
                    None => {
                        let sx = w as f32 * movie.cell / (ww - 1) as f32;
                        let sy = h as f32 * movie.cell / (wh - 1) as f32;
                        if (sx - sy).abs() > 1e-4 * sx {
                            return Err(bad(format!(
                                "a wind grid of {wh} x {ww} nodes spanning the movie has spacings {sy} m (y) and {sx} m (x): give its node spacing (--wind-cell) and origin (--wind-origin)"
                            )));
                        }
                        sx
                    }
                };
                if !(s.is_finite() && s > 0.0 && x0.is_finite() && y0.is_finite()) {
                    return Err(bad(format!(
                        "the wind grid's origin ({x0}, {y0}) and spacing {s} must be finite, the spacing positive"
                    )));
                }
                let desc = if wf == 1 {
                    format!("steady field {wh}x{ww}")
                } else {
                    format!("movie {wh}x{ww}")
                };
                Ok(WindGrid {
                    wnx: ww,
                    wny: wh,
                    x0,
                    y0,
                    dx: s,
                    frames: wf,
                    desc,
                })
            }
        }
    }
}

/// Values: refused when NaN, infinite or negative; the sensor's scale and
/// the movie's largest value.
fn sensor_scale(movie: &Movie) -> Result<(f64, f64)> {
    let [_, h, w] = movie.shape;
    let mut max_in = 0f64;
    if !matches!(movie.conc, Conc::U8(_)) {
        for i in 0..movie.conc.len() {
            let v = movie.conc.get(i);
            if !(v.is_finite() && v >= 0.0) {
                let what = if v.is_nan() {
                    "NaN"
                } else if v < 0.0 {
                    "negative"
                } else {
                    "infinite"
                };
                return Err(bad(format!(
                    "the concentration movie has a {what} value ({v}) at frame {}, row {}, column {}: concentrations must be finite and >= 0",
                    i / (h * w),
                    i / w % h,
                    i % w
                )));
            }
            max_in = max_in.max(v);
        }
    } else if let Conc::U8(v) = movie.conc {
        max_in = v.iter().copied().max().unwrap_or(0) as f64;
    }
    let scale = match (movie.scale, movie.conc) {
        (Some(s), _) => {
            if !(s.is_finite() && s > 0.0) {
                return Err(bad(format!("scale must be a positive number, got {s}")));
            }
            s
        }
        (None, Conc::U8(_)) => 1.0,
        (None, _) => {
            if max_in > 0.0 {
                255.0 / max_in
            } else {
                1.0
            }
        }
    };
    Ok((scale, max_in))
}

/// The scenario's u8 frames: each movie frame it shows, scaled, padded
/// with zeros to the square area.
fn conc_frames(movie: &Movie, time: &Timing, space: &Space, scale: f64) -> Vec<u8> {
    let [_, h, w] = movie.shape;
    let n = space.n;
    let to_u8 = |v: f64| -> u8 { (v * scale).round().min(255.0) as u8 };
    let identity = matches!(movie.conc, Conc::U8(_)) && scale == 1.0;
    let mut conc = huge_vec::<u8>(space.cells as usize);
    for k in 0..time.out_frames {
        let f = time.frame_of(k);
        let base = f * h * w;
        for i in 0..n {
            if i >= h {
                conc.extend(std::iter::repeat_n(0u8, n));
                continue;
            }
            let row = base + i * w;
            match movie.conc {
                Conc::U8(v) if identity => conc.extend_from_slice(&v[row..row + w]),
                _ => conc.extend((row..row + w).map(|j| to_u8(movie.conc.get(j)))),
            }
            conc.extend(std::iter::repeat_n(0u8, n - w));
        }
    }
    conc
}

/// The scenario's wind: per frame, the nodes of the movie's wind frame it
/// shows (its one frame when steady; 4 equal nodes for a constant wind).
fn wind_frames(movie: &Movie, time: &Timing, grid: &WindGrid, nodes: u64) -> Vec<[f32; 2]> {
    let mut wind = huge_vec::<[f32; 2]>(nodes as usize);
    for k in 0..time.out_frames {
        match movie.wind {
            Wind::Constant(u) => wind.extend(std::iter::repeat_n(u, 4)),
            Wind::Grid { data, .. } => {
                let wf = if grid.frames == 1 {
                    0
                } else {
                    time.frame_of(k)
                };
                let m = grid.wnx * grid.wny;
                wind.extend(
                    data[wf * m * 2..(wf + 1) * m * 2]
                        .chunks_exact(2)
                        .map(|c| [c[0], c[1]]),
                );
            }
        }
    }
    wind
}

/// The scenario's header: the preset's plume parameters with the movie's
/// geometry, and how it was imported.
fn header(
    movie: &Movie,
    preset: &Preset,
    time: &Timing,
    space: &Space,
    grid: WindGrid,
    scale: f64,
    max_in: f64,
) -> ScenarioInfo {
    let [f_in, h, w] = movie.shape;
    let (n, out_frames, dt) = (space.n, time.out_frames, preset.robot.dt);
    let mut params = preset.plume.clone();
    params.area = space.area;
    params.cell = movie.cell;
    params.border = space.border;
    params.source = movie.source;
    params.frames = out_frames as u32;
    params.dt = dt;
    params.scenario_files = None;
    ScenarioInfo {
        preset: preset.name.clone(),
        seed: movie.seed,
        nx: n as u32,
        ny: n as u32,
        cell: movie.cell,
        frames: out_frames as u32,
        dt,
        wnx: grid.wnx as u32,
        wny: grid.wny as u32,
        wx0: grid.x0,
        wy0: grid.y0,
        wdx: grid.dx,
        area: space.area,
        border: space.border,
        source: movie.source,
        params,
        backend: "import".into(),
        imported: Some(ImportInfo {
            origin: movie.origin.clone(),
            frames_in: f_in as u32,
            height_in: h as u32,
            width_in: w as u32,
            dtype: movie.conc.dtype().into(),
            dt_in: movie.dt,
            scale,
            max_in,
            padded: h != w,
            time: time.describe().into(),
            wind: grid.desc,
        }),
    }
}

/// An array read from a `.npy` file: its shape and values.
#[derive(Clone, Debug, PartialEq)]
pub enum Npy {
    U8(Vec<usize>, Vec<u8>),
    F32(Vec<usize>, Vec<f32>),
    F64(Vec<usize>, Vec<f64>),
}

impl Npy {
    pub fn shape(&self) -> &[usize] {
        match self {
            Npy::U8(s, _) | Npy::F32(s, _) | Npy::F64(s, _) => s,
        }
    }
    /// The values as f32 (the wind).
    pub fn to_f32(&self) -> Vec<f32> {
        match self {
            Npy::U8(_, v) => v.iter().map(|&x| x as f32).collect(),
            Npy::F32(_, v) => v.clone(),
            Npy::F64(_, v) => v.iter().map(|&x| x as f32).collect(),
        }
    }
}

/// Reads a `.npy` file (format 1.0-3.0) of little-endian uint8, float32
/// or float64 values in C order; anything else is refused with a message.
pub fn read_npy(path: &Path) -> Result<Npy> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    crate::resources::check(&format!("reading {}", path.display()), meta.len())?;
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_npy(&bytes).map_err(|m| Error::format(path, m))
}

fn parse_npy(b: &[u8]) -> std::result::Result<Npy, String> {
    if b.len() < 10 || &b[..6] != b"\x93NUMPY" {
        return Err("not a .npy file (numpy.save writes them)".into());
    }
    let major = b[6];
    let (hlen, h0) = match major {
        1 => (u16::from_le_bytes([b[8], b[9]]) as usize, 10),
        2 | 3 if b.len() >= 12 => (u32::from_le_bytes([b[8], b[9], b[10], b[11]]) as usize, 12),
        _ => return Err(format!(".npy format version {major} is not supported")),
    };
    if b.len() < h0 + hlen {
        return Err("truncated .npy header".into());
    }
    let header = std::str::from_utf8(&b[h0..h0 + hlen]).map_err(|_| "corrupt .npy header")?;
    let field = |key: &str| -> Option<&str> {
        let i = header.find(&format!("'{key}'"))?;
        let rest = &header[i + key.len() + 2..];
        let rest = rest.trim_start().strip_prefix(':')?.trim_start();
        Some(rest)
    };
    let descr = field("descr").ok_or("no descr in the .npy header")?;
    let descr = descr
        .strip_prefix('\'')
        .and_then(|d| d.split('\'').next())
        .ok_or("corrupt descr in the .npy header")?;
    let fortran = field("fortran_order").ok_or("no fortran_order in the .npy header")?;
    if fortran.starts_with("True") {
        return Err(
            "the array is in Fortran order: save numpy.ascontiguousarray(a) instead".into(),
        );
    }
    let shape = field("shape").ok_or("no shape in the .npy header")?;
    let shape = shape
        .strip_prefix('(')
        .and_then(|s| s.split(')').next())
        .ok_or("corrupt shape in the .npy header")?;
    let shape: Vec<usize> = shape
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<usize>()
                .map_err(|_| format!("corrupt shape entry '{s}'"))
        })
        .collect::<std::result::Result<_, _>>()?;
    let count = shape
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .ok_or("the .npy shape is too large")?;
    let data = &b[h0 + hlen..];
    let need = |size: usize| -> std::result::Result<(), String> {
        if data.len() == count * size {
            Ok(())
        } else {
            Err(format!(
                "the .npy data has {} bytes, not {} for shape {shape:?}",
                data.len(),
                count * size
            ))
        }
    };
    match descr {
        "|u1" | "<u1" => {
            need(1)?;
            Ok(Npy::U8(shape, data.to_vec()))
        }
        "<f4" => {
            need(4)?;
            Ok(Npy::F32(
                shape,
                data.chunks_exact(4)
                    .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                    .collect(),
            ))
        }
        "<f8" => {
            need(8)?;
            Ok(Npy::F64(
                shape,
                data.chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                    .collect(),
            ))
        }
        d => Err(format!(
            "element type {d} is not supported: use uint8, float32 or float64 (little-endian)"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
        let mut h = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
        while (10 + h.len() + 1) % 64 != 0 {
            h.push(' ');
        }
        h.push('\n');
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend_from_slice(&(h.len() as u16).to_le_bytes());
        b.extend_from_slice(h.as_bytes());
        b.extend_from_slice(data);
        b
    }

    #[test]
    fn npy_reads_and_refuses() {
        let b = npy("|u1", "(2, 3)", &[1, 2, 3, 4, 5, 6]);
        assert_eq!(
            parse_npy(&b).unwrap(),
            Npy::U8(vec![2, 3], vec![1, 2, 3, 4, 5, 6])
        );
        let f: Vec<u8> = [1.5f32, -2.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        assert_eq!(
            parse_npy(&npy("<f4", "(2,)", &f)).unwrap(),
            Npy::F32(vec![2], vec![1.5, -2.0])
        );
        assert!(parse_npy(&npy("<i8", "(1,)", &[0; 8]))
            .unwrap_err()
            .contains("not supported"));
        assert!(parse_npy(&npy("|u1", "(2, 3)", &[1]))
            .unwrap_err()
            .contains("bytes"));
        assert!(parse_npy(b"hello world")
            .unwrap_err()
            .contains("not a .npy"));
    }

    fn preset() -> Preset {
        let mut p = Preset::builtin(crate::config::PresetKind::Low).unwrap();
        p.robot.steps = 4;
        p
    }

    fn movie<'a>(conc: Conc<'a>, shape: [usize; 3]) -> Movie<'a> {
        Movie {
            conc,
            shape,
            wind: Wind::Constant([1.0, 0.0]),
            dt: 0.5,
            cell: 0.5,
            source: [1.0, 1.0],
            scale: None,
            looped: false,
            resample: false,
            pad: false,
            border: None,
            wind_origin: None,
            wind_cell: None,
            seed: 7,
            origin: "test".into(),
        }
    }

    #[test]
    fn maps_and_refuses() {
        let p = preset();
        // float: max reads 255; padded to square
        let v: Vec<f32> = (0..4 * 2 * 3).map(|i| i as f32).collect();
        let mut m = movie(Conc::F32(&v), [4, 2, 3]);
        let e = import(&m, &p).unwrap_err().to_string();
        assert!(e.contains("pad it explicitly"), "{e}");
        m.pad = true;
        let s = import(&m, &p).unwrap();
        assert_eq!((s.info.nx, s.info.frames, s.info.area), (3, 4, 1.5));
        assert_eq!(s.frame(3)[..6], [200, 211, 222, 233, 244, 255]);
        assert_eq!(s.frame(3)[6..], [0, 0, 0]);
        assert_eq!(s.info.imported.as_ref().unwrap().time, "as recorded");
        // the file round-trips (header check of imported files included)
        let b = s.to_bytes();
        assert_eq!(Scenario::from_bytes(&b, Path::new("x")).unwrap(), s);
        // NaN, negative
        let mut bad = v.clone();
        bad[7] = f32::NAN;
        let e = import(
            &Movie {
                pad: true,
                ..movie(Conc::F32(&bad), [4, 2, 3])
            },
            &p,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("NaN") && e.contains("frame 1"), "{e}");
        bad[7] = -1.0;
        let e = import(
            &Movie {
                pad: true,
                ..movie(Conc::F32(&bad), [4, 2, 3])
            },
            &p,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("negative"), "{e}");
        // too few frames, then looped; another interval, then resampled
        let u: Vec<u8> = (0..3 * 2 * 2).map(|i| i as u8).collect();
        let e = import(&movie(Conc::U8(&u), [3, 2, 2]), &p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("loop it explicitly"), "{e}");
        let mut m = movie(Conc::U8(&u), [3, 2, 2]);
        m.looped = true;
        let s = import(&m, &p).unwrap();
        assert_eq!(s.info.frames, 4);
        assert_eq!(s.frame(3), s.frame(0));
        assert_eq!(s.frame(2), &u[8..12]);
        let mut m = movie(Conc::U8(&u), [3, 2, 2]);
        m.dt = 0.25;
        assert!(import(&m, &p).unwrap_err().to_string().contains("resample"));
        m.resample = true;
        m.looped = true;
        let s = import(&m, &p).unwrap();
        // step k shows movie frame round(2k) mod 3: 0, 2, 1, 0
        assert_eq!(s.frame(1), &u[8..12]);
        assert_eq!(s.frame(2), &u[4..8]);
        // wrong shapes
        assert!(import(&movie(Conc::U8(&u), [3, 2, 3]), &p).is_err());
        let m = Movie {
            wind: Wind::Grid {
                data: &[0.0; 5 * 2 * 2 * 2],
                shape: [5, 2, 2],
            },
            looped: true,
            ..movie(Conc::U8(&u), [3, 2, 2])
        };
        assert!(import(&m, &p)
            .unwrap_err()
            .to_string()
            .contains("wind movie has 5 frames"));
        let m = Movie {
            source: [9.0, 0.0],
            looped: true,
            ..movie(Conc::U8(&u), [3, 2, 2])
        };
        assert!(import(&m, &p).unwrap_err().to_string().contains("outside"));
    }
}
