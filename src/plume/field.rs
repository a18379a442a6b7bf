//! The field plume model (`[plume] model = "field"`): a concentration field
//! on the cell grid over the whole world (plume area and border), advected
//! by the scenario's wind, diffused, decaying, fed by instantaneous Gaussian
//! releases at the source. The kernels are in `shaders/plume_field.wgsl`;
//! this file holds their CPU twins (same names, same per-invocation
//! functions, the same expressions in the same order) and the CPU generator.
//!
//! # Scheme
//! Every step dt (after the wind kernel `plume_wind` has made the step's
//! wind grid):
//! 1. `field_velocity`: the wind at each cell centre (bilinear, the sensor's
//!    sampler), scaled down where |u| + |v| exceeds `speed_cap`.
//! 2. `field_release` (release steps only): adds the release stamp, a
//!    Gaussian of mass `release_mass` and std `release_sigma` around the
//!    source, normalised on the host so its cells sum to the mass exactly
//!    (up to f32 rounding).
//! 3. `substeps` times `field_step` with h = dt / substeps: donor-cell
//!    upwind advection (each cell sends c |u| h / cell to its downwind x
//!    neighbour and c |v| h / cell to its downwind y neighbour, with its own
//!    velocity), explicit diffusion (D_along along x, D_cross along y; the
//!    5-point Laplacian) and first-order decay (factor exp(-k h)):
//!    `c' = (c + h/cell (inflows - (|u| + |v|) c) + kx (cw + ce - 2c) +
//!    ky (cs + cn - 2c)) * decay` with kx = D_along h / cell^2.
//!    Every flux leaves one cell and enters another, so mass is conserved
//!    (closed boundaries, no decay) up to rounding; every coefficient is
//!    non-negative when `speed_cap h / cell + 2 (kx + ky) <= 1` (validated),
//!    so c never goes negative and the scheme is stable. Donor-cell upwind
//!    adds numerical diffusion of about |u| cell / 2 (1 - |u| h / cell)
//!    along each axis on top of D; a blob in a constant wind moves its
//!    centroid at exactly the wind speed, and with no wind its variance
//!    grows by exactly 2 D h per sub-step.
//!    Values below [`FIELD_FLUSH`] (1e-9) are set to zero, so the field is
//!    exactly zero away from the plume.
//! 4. `field_record` (recorded steps): the plume-area cells rounded to u8
//!    (saturating at 255) into the frame; the border always reads 0 for the
//!    robots (the random toroid), whatever the field holds there.
//!
//! Boundaries (`boundary`): `outflow` treats the cells outside the world as
//! clean air (c = 0: odor leaves with the wind and diffuses out, nothing
//! comes in); `closed` blocks every flux through the edge.

use rayon::prelude::*;

pub use super::field_model::{FieldModel, FieldStatic, StampEntry};
use super::wind::advance_wind;
use super::{mix, wind_sample, PlumeModel, PlumeStatic, PlumeStep, Scenario};

/// Twin of `field_velocity` for cell `n`: the wind at the cell centre from
/// this step's grid, scaled so that |u| + |v| <= speed_cap.
#[inline]
pub fn field_velocity(
    ps: &PlumeStatic,
    fs: &FieldStatic,
    wind_cur: &[[f32; 4]],
    n: u32,
) -> [f32; 2] {
    let i = n % fs.fnx;
    let j = n / fs.fnx;
    let x = fs.fx0 + (i as f32 + 0.5) * fs.cell;
    let y = fs.fy0 + (j as f32 + 0.5) * fs.cell;
    let w = wind_sample(wind_cur, ps.wnx, ps.wny, ps.wx0, ps.wy0, ps.wdx, x, y);
    let s = w[0].abs() + w[1].abs();
    if s > fs.speed_cap {
        let k = fs.speed_cap / s;
        [w[0] * k, w[1] * k]
    } else {
        w
    }
}

/// The per-cell update of `field_step` from the cell's value `c0`, the
/// four neighbours' values as diffusion sees them (`cw, ce, cs, cn`: ghost
/// values at the edge), the inflow speeds from each neighbour (`inw =
/// max(u_west, 0)`, `ine = max(-u_east, 0)`, ...; 0 at the edge) and the
/// cell's own outflow speed `out` (|u| + |v|, without components blocked by
/// a closed edge). The WGSL function `field_update` is the same expression.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn field_update(
    fs: &FieldStatic,
    c0: f32,
    cw: f32,
    ce: f32,
    cs: f32,
    cn: f32,
    inw: f32,
    ine: f32,
    ins: f32,
    inn: f32,
    out: f32,
) -> f32 {
    let adv = (inw * cw + ine * ce) + (ins * cs + inn * cn) - out * c0;
    let dif = fs.kx * ((cw + ce) - 2.0 * c0) + fs.ky * ((cs + cn) - 2.0 * c0);
    // the coefficients are non-negative (the stability limit); the max only
    // removes rounding below zero where terms cancel
    flush((c0 + fs.hoc * adv + dif).max(0.0) * fs.decay)
}

pub use crate::config::FIELD_FLUSH;

/// Twin of WGSL `flush`.
#[inline(always)]
pub fn flush(v: f32) -> f32 {
    if v < FIELD_FLUSH {
        0.0
    } else {
        v
    }
}

/// Twin of `field_step` for cell `n` (any cell, edges included).
#[inline]
pub fn field_step(fs: &FieldStatic, c: &[f32], vel: &[[f32; 2]], n: u32) -> f32 {
    let (nx, ny) = (fs.fnx, fs.fny);
    let i = n % nx;
    let j = n / nx;
    let n = n as usize;
    let c0 = c[n];
    let v0 = vel[n];
    let closed = fs.closed == 1;
    let ghost = if closed { c0 } else { 0.0 };
    let (cw, inw) = if i > 0 {
        (c[n - 1], vel[n - 1][0].max(0.0))
    } else {
        (ghost, 0.0)
    };
    let (ce, ine) = if i + 1 < nx {
        (c[n + 1], (-vel[n + 1][0]).max(0.0))
    } else {
        (ghost, 0.0)
    };
    let (cs, ins) = if j > 0 {
        (c[n - nx as usize], vel[n - nx as usize][1].max(0.0))
    } else {
        (ghost, 0.0)
    };
    let (cn, inn) = if j + 1 < ny {
        (c[n + nx as usize], (-vel[n + nx as usize][1]).max(0.0))
    } else {
        (ghost, 0.0)
    };
    let mut ox = v0[0].abs();
    let mut oy = v0[1].abs();
    if closed {
        if (i == 0 && v0[0] < 0.0) || (i + 1 == nx && v0[0] > 0.0) {
            ox = 0.0;
        }
        if (j == 0 && v0[1] < 0.0) || (j + 1 == ny && v0[1] > 0.0) {
            oy = 0.0;
        }
    }
    field_update(fs, c0, cw, ce, cs, cn, inw, ine, ins, inn, ox + oy)
}

/// Monotonized-central limited slope of the middle of three values
/// (0 at an extremum). Twin of WGSL `mc_slope`.
#[inline(always)]
pub fn mc_slope(cm: f32, c0: f32, cp: f32) -> f32 {
    let a = c0 - cm;
    let b = cp - c0;
    let s = (2.0 * a.abs())
        .min(0.5 * (cp - cm).abs())
        .min(2.0 * b.abs());
    let s = if a * b > 0.0 { s } else { 0.0 };
    if a > 0.0 {
        s
    } else {
        -s
    }
}

/// The MC scheme's flux (u8 units, already times h / cell) through a face
/// from the two cells on each side of it along the line (`cll, cl | cr,
/// crr`) and the velocity components along the line of the two adjacent
/// cells (`ul`, `ur`): each cell sends its own velocity's share from its
/// limited face value, the left one if `ul > 0`, the right one if `ur < 0`.
/// Twin of WGSL `mc_flux`.
#[inline(always)]
pub fn mc_flux(hoc: f32, cll: f32, cl: f32, cr: f32, crr: f32, ul: f32, ur: f32) -> f32 {
    let sl = mc_slope(cll, cl, cr);
    let sr = mc_slope(cl, cr, crr);
    let a = ul * (cl + 0.5 * (1.0 - hoc * ul) * sl);
    let b = ur * (cr - 0.5 * (1.0 + hoc * ur) * sr);
    let ta = if ul > 0.0 { a } else { 0.0 };
    let tb = if ur < 0.0 { b } else { 0.0 };
    (ta + tb) * hoc
}

/// A cell's value and velocity as the MC scheme sees them: inside the world
/// the field; outside it a ghost cell with no velocity, holding 0 (outflow:
/// clean air) or the nearest edge cell's value (closed).
#[inline(always)]
fn mc_cell(fs: &FieldStatic, c: &[f32], vel: &[[f32; 2]], i: i64, j: i64) -> (f32, [f32; 2]) {
    let (nx, ny) = (fs.fnx as i64, fs.fny as i64);
    if i >= 0 && j >= 0 && i < nx && j < ny {
        let m = (j * nx + i) as usize;
        return (c[m], vel[m]);
    }
    if fs.closed == 1 {
        let m = (j.clamp(0, ny - 1) * nx + i.clamp(0, nx - 1)) as usize;
        (c[m], [0.0, 0.0])
    } else {
        (0.0, [0.0, 0.0])
    }
}

/// The x-face flux at face `f` (between cells f - 1 and f) of row `j`.
#[inline(always)]
fn mc_face_x(fs: &FieldStatic, c: &[f32], vel: &[[f32; 2]], f: i64, j: i64) -> f32 {
    if fs.closed == 1 && (f == 0 || f == fs.fnx as i64) {
        return 0.0;
    }
    let (cll, _) = mc_cell(fs, c, vel, f - 2, j);
    let (cl, vl) = mc_cell(fs, c, vel, f - 1, j);
    let (cr, vr) = mc_cell(fs, c, vel, f, j);
    let (crr, _) = mc_cell(fs, c, vel, f + 1, j);
    mc_flux(fs.hoc, cll, cl, cr, crr, vl[0], vr[0])
}

/// The y-face flux at face `f` (between rows f - 1 and f) of column `i`.
#[inline(always)]
fn mc_face_y(fs: &FieldStatic, c: &[f32], vel: &[[f32; 2]], i: i64, f: i64) -> f32 {
    if fs.closed == 1 && (f == 0 || f == fs.fny as i64) {
        return 0.0;
    }
    let (cll, _) = mc_cell(fs, c, vel, i, f - 2);
    let (cl, vl) = mc_cell(fs, c, vel, i, f - 1);
    let (cr, vr) = mc_cell(fs, c, vel, i, f);
    let (crr, _) = mc_cell(fs, c, vel, i, f + 1);
    mc_flux(fs.hoc, cll, cl, cr, crr, vl[1], vr[1])
}

/// The update of a cell from its value, its four face fluxes and its four
/// neighbours as diffusion sees them (ghosts at the edge). Twin of WGSL
/// `mc_update`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn mc_update(
    fs: &FieldStatic,
    c0: f32,
    fw: f32,
    fe: f32,
    fsouth: f32,
    fnorth: f32,
    cw: f32,
    ce: f32,
    cs: f32,
    cn: f32,
) -> f32 {
    let adv = (fw - fe) + (fsouth - fnorth);
    let dif = fs.kx * ((cw + ce) - 2.0 * c0) + fs.ky * ((cs + cn) - 2.0 * c0);
    flush((c0 + adv + dif).max(0.0) * fs.decay)
}

/// Twin of `field_step` with `scheme = 1` (MC advection) for cell `n`:
/// the cell's value plus the net flux through its four faces, plus the same
/// diffusion as the upwind scheme, times the decay factor.
#[inline]
pub fn field_step_mc(fs: &FieldStatic, c: &[f32], vel: &[[f32; 2]], n: u32) -> f32 {
    let i = (n % fs.fnx) as i64;
    let j = (n / fs.fnx) as i64;
    let c0 = c[n as usize];
    let g = if fs.closed == 1 { c0 } else { 0.0 };
    let d = |di: i64, dj: i64| {
        let (ii, jj) = (i + di, j + dj);
        if ii >= 0 && jj >= 0 && ii < fs.fnx as i64 && jj < fs.fny as i64 {
            c[(jj * fs.fnx as i64 + ii) as usize]
        } else {
            g
        }
    };
    mc_update(
        fs,
        c0,
        mc_face_x(fs, c, vel, i, j),
        mc_face_x(fs, c, vel, i + 1, j),
        mc_face_y(fs, c, vel, i, j),
        mc_face_y(fs, c, vel, i, j + 1),
        d(-1, 0),
        d(1, 0),
        d(0, -1),
        d(0, 1),
    )
}

/// Defines `$name` (calling an AVX2 build of the same body where the CPU
/// has AVX2, else the baseline build) around an `#[inline(always)]` body.
/// Both builds evaluate the same IEEE operations in the same order (no FMA
/// contraction), so they give the same bits; AVX2 only widens the vectors.
macro_rules! simd_dispatch {
    ($(#[$m:meta])* fn $name:ident($($a:ident: $t:ty),* $(,)?) $body:block) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        fn $name($($a: $t),*) {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn body($($a: $t),*) $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            #[allow(clippy::too_many_arguments)]
            unsafe fn avx2($($a: $t),*) {
                body($($a),*)
            }
            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (checked just above).
                return unsafe { avx2($($a),*) };
            }
            body($($a),*)
        }
    };
}

simd_dispatch! {
    /// Interior x-face fluxes of a row: `out[k]` is face k + 2.
    fn mc_fx_inner(hoc: f32, cr: &[f32], ur: &[f32], out: &mut [f32]) {
        for (k, o) in out.iter_mut().enumerate() {
            *o = mc_flux(hoc, cr[k], cr[k + 1], cr[k + 2], cr[k + 3], ur[k + 1], ur[k + 2]);
        }
    }
}

simd_dispatch! {
    /// The y-face fluxes between rows 1 and 2 of four consecutive rows.
    fn mc_fy_inner(hoc: f32, r0: &[f32], r1: &[f32], r2: &[f32], r3: &[f32], v1: &[f32], v2: &[f32], out: &mut [f32]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = mc_flux(hoc, r0[i], r1[i], r2[i], r3[i], v1[i], v2[i]);
        }
    }
}

simd_dispatch! {
    /// Cells i0..i1 (within 1..nx - 1) of an interior row of the MC scheme.
    fn mc_cells_inner(fs: &FieldStatic, r: &[f32], rs: &[f32], rn: &[f32], fxr: &[f32], fys: &[f32], fyn: &[f32], row: &mut [f32], i0: usize, i1: usize) {
        for i in i0..i1 {
            row[i] = mc_update(fs, r[i], fxr[i], fxr[i + 1], fys[i], fyn[i], r[i - 1], r[i + 1], rs[i], rn[i]);
        }
    }
}

simd_dispatch! {
    /// Cells i0..i1 (within 1..nx - 1) of an interior row of the upwind scheme.
    fn upwind_cells_inner(fs: &FieldStatic, rs: &[f32], r0: &[f32], rn: &[f32], vs: &[[f32; 2]], v0: &[[f32; 2]], vn: &[[f32; 2]], row: &mut [f32], i0: usize, i1: usize) {
        for i in i0..i1 {
            let u = v0[i];
            row[i] = field_update(
                fs,
                r0[i],
                r0[i - 1],
                r0[i + 1],
                rs[i],
                rn[i],
                v0[i - 1][0].max(0.0),
                (-v0[i + 1][0]).max(0.0),
                vs[i][1].max(0.0),
                (-vn[i][1]).max(0.0),
                u[0].abs() + u[1].abs(),
            );
        }
    }
}

/// Where every field column and row samples the wind grid: the grid cell
/// (`i0`, `j0`) and the fraction (`fx`, `fy`) that [`wind_sample`] computes
/// at the cell centres of [`field_velocity`]. They depend on the geometry
/// only, so the CPU generator computes them once.
#[derive(Clone, Debug)]
pub struct VelocityTables {
    cols: Vec<(u32, f32)>,
    rows: Vec<(u32, f32)>,
    /// Scratch: the wind interpolated along x at every column, on every
    /// wind-grid row (`wny * fnx` pairs).
    along: Vec<[f32; 2]>,
}

impl VelocityTables {
    pub fn new(ps: &PlumeStatic, fs: &FieldStatic) -> Self {
        // the expressions of `wind_sample` at the centres of `field_velocity`
        let axis = |n: u32, v0: f32, w0: f32, wn: u32| -> Vec<(u32, f32)> {
            (0..n)
                .map(|i| {
                    let x = v0 + (i as f32 + 0.5) * fs.cell;
                    let g = ((x - w0) / ps.wdx).clamp(0.0, (wn - 1) as f32);
                    let i0 = (g.floor() as u32).min(wn - 2);
                    (i0, g - i0 as f32)
                })
                .collect()
        };
        VelocityTables {
            cols: axis(fs.fnx, fs.fx0, ps.wx0, ps.wnx),
            rows: axis(fs.fny, fs.fy0, ps.wy0, ps.wny),
            along: vec![[0.0; 2]; (ps.wny * fs.fnx) as usize],
        }
    }
}

simd_dispatch! {
    /// One row of the velocity field from the x-interpolated wind of the
    /// two wind-grid rows around it (`a` below, `b` above) and the row's
    /// fraction `fy`: `field_velocity`'s bilinear sample and speed cap.
    fn velocity_row(cap: f32, a: &[[f32; 2]], b: &[[f32; 2]], fy: f32, u: &mut [f32], v: &mut [f32]) {
        let n = u.len();
        let (a, b, v) = (&a[..n], &b[..n], &mut v[..n]);
        for i in 0..n {
            let w0 = mix(a[i][0], b[i][0], fy);
            let w1 = mix(a[i][1], b[i][1], fy);
            let s = w0.abs() + w1.abs();
            let k = cap / s;
            let over = s > cap;
            u[i] = if over { w0 * k } else { w0 };
            v[i] = if over { w1 * k } else { w1 };
        }
    }
}

/// [`field_velocity`] for every cell (`vel`, and its components in `u`,
/// `v`), the same bits: the bilinear sample is interpolated along x first
/// (per column, on each wind-grid row, as `wind_sample` does), then along
/// y, with the sampling weights of `t`.
pub fn velocity_field(
    fs: &FieldStatic,
    ps: &PlumeStatic,
    wind_cur: &[[f32; 4]],
    t: &mut VelocityTables,
    vel: &mut [[f32; 2]],
    u: &mut [f32],
    v: &mut [f32],
) {
    let nx = fs.fnx as usize;
    let wnx = ps.wnx as usize;
    let cols = &t.cols;
    for (jj, row) in t.along.chunks_mut(nx).enumerate() {
        for (i, o) in row.iter_mut().enumerate() {
            let (i0, fx) = cols[i];
            let n = jj * wnx + i0 as usize;
            let (w00, w10) = (wind_cur[n], wind_cur[n + 1]);
            *o = [mix(w00[0], w10[0], fx), mix(w00[1], w10[1], fx)];
        }
    }
    let (along, rows, cap) = (&t.along, &t.rows, fs.speed_cap);
    vel.par_chunks_mut(nx)
        .zip(u.par_chunks_mut(nx))
        .zip(v.par_chunks_mut(nx))
        .enumerate()
        .for_each(|(j, ((vr, ur), wr))| {
            let (j0, fy) = rows[j];
            let j0 = j0 as usize;
            let a = &along[j0 * nx..(j0 + 1) * nx];
            let b = &along[(j0 + 1) * nx..(j0 + 2) * nx];
            velocity_row(cap, a, b, fy, ur, wr);
            for i in 0..nx {
                vr[i] = [ur[i], wr[i]];
            }
        });
}

/// Rows per band of the sub-steps' parallel passes: each band of rows is
/// one task that computes its face fluxes and cells and the extents of its
/// output rows, so a sub-step is one parallel pass (the bands change no
/// value: every flux and cell is the same expression wherever it runs).
const BAND_ROWS: usize = 16;

/// A row's first and last non-zero column (`None`: the row is all zero).
pub type RowExtent = Option<(usize, usize)>;

/// The extent of `row`, which is zero outside `a..b`.
#[inline]
fn row_extent(row: &[f32], a: usize, b: usize) -> RowExtent {
    let lo = a + row[a..b].iter().position(|&v| v != 0.0)?;
    let hi = a + row[a..b].iter().rposition(|&v| v != 0.0)?;
    Some((lo, hi))
}

/// The extents of every row of `c`.
fn row_extents(c: &[f32], nx: usize) -> Vec<RowExtent> {
    c.par_chunks(nx).map(|row| row_extent(row, 0, nx)).collect()
}

/// Columns that can change in a sub-step: for each row, the span of cells
/// within `reach` cells (rows and columns) of a non-zero cell (`ext`: the
/// rows' extents), as a half-open range (empty when there is none). Every
/// cell, face flux and update outside it is exactly zero (every term of the
/// schemes is a product with a zero), so the sub-steps compute only these
/// spans and write zeros elsewhere: the same bits as computing everything.
fn active_spans(ext: &[RowExtent], nx: usize, reach: usize) -> Vec<(usize, usize)> {
    let ny = ext.len();
    (0..ny)
        .map(|j| {
            let (mut a, mut b) = (usize::MAX, 0usize);
            for e in ext[j.saturating_sub(reach)..(j + reach + 1).min(ny)]
                .iter()
                .flatten()
            {
                a = a.min(e.0.saturating_sub(reach));
                b = b.max((e.1 + reach + 1).min(nx));
            }
            if a >= b {
                (0, 0)
            } else {
                (a, b)
            }
        })
        .collect()
}

/// The MC sub-step over the whole field, each face's flux computed once
/// per band of rows (bands in parallel; interior faces and cells in
/// branch-free loops over the velocity components `u`, `v` of `vel`): the
/// same values, in the same expressions, as [`field_step_mc`] for every
/// cell. `ext` holds the extents of `c`'s rows; `ext_out` gets those of
/// `out`'s.
#[allow(clippy::too_many_arguments)]
fn substep_mc(
    fs: &FieldStatic,
    c: &[f32],
    vel: &[[f32; 2]],
    u: &[f32],
    v: &[f32],
    out: &mut [f32],
    ext: &[RowExtent],
    ext_out: &mut [RowExtent],
    fx: &mut Vec<f32>,
    fy: &mut Vec<f32>,
) {
    let (nx, ny) = (fs.fnx as usize, fs.fny as usize);
    let hoc = fs.hoc;
    // faces and cells reach 2 cells, the flux rows above and below one more
    let spans = active_spans(ext, nx, 3);
    let bands = ny.div_ceil(BAND_ROWS);
    fx.resize((nx + 1) * ny, 0.0);
    // each band's y faces, its first row's lower face to its last row's upper
    fy.resize(bands * (BAND_ROWS + 1) * nx, 0.0);
    let spans = &spans;
    // the x faces of row j
    let fx_row = |j: usize, row: &mut [f32]| {
        let (a, b) = spans[j];
        row.fill(0.0);
        if a >= b {
            return;
        }
        // faces a..=b
        for f in [0, 1, nx - 1, nx] {
            if f >= a && f <= b {
                row[f] = mc_face_x(fs, c, vel, f as i64, j as i64);
            }
        }
        let (f0, f1) = (a.max(2), (b + 1).min(nx - 1));
        if f0 < f1 {
            let cr = &c[j * nx + f0 - 2..(j + 1) * nx];
            let ur = &u[j * nx + f0 - 2..(j + 1) * nx];
            mc_fx_inner(hoc, cr, ur, &mut row[f0..f1]);
        }
    };
    // the y face f (between rows f - 1 and f)
    let fy_face = |f: usize, row: &mut [f32]| {
        row.fill(0.0);
        let (mut a, mut b) = spans[f.min(ny - 1)];
        if f > 0 {
            let s2 = spans[f - 1];
            if s2.0 < s2.1 {
                (a, b) = if a < b {
                    (a.min(s2.0), b.max(s2.1))
                } else {
                    s2
                };
            }
        }
        if a >= b {
            return;
        }
        if f >= 2 && f + 2 <= ny {
            let r0 = &c[(f - 2) * nx + a..(f - 2) * nx + b];
            let r1 = &c[(f - 1) * nx + a..(f - 1) * nx + b];
            let r2 = &c[f * nx + a..f * nx + b];
            let r3 = &c[(f + 1) * nx + a..(f + 1) * nx + b];
            let v1 = &v[(f - 1) * nx + a..(f - 1) * nx + b];
            let v2 = &v[f * nx + a..f * nx + b];
            mc_fy_inner(hoc, r0, r1, r2, r3, v1, v2, &mut row[a..b]);
        } else {
            for (i, o) in row.iter_mut().enumerate().take(b).skip(a) {
                *o = mc_face_y(fs, c, vel, i as i64, f as i64);
            }
        }
    };
    // the cells of row j from its x faces `fxr` and its y faces below and above
    let cells_row = |j: usize, row: &mut [f32], fxr: &[f32], fys: &[f32], fyn: &[f32]| {
        let (a, b) = spans[j];
        row.fill(0.0);
        if a >= b {
            return;
        }
        let cell = |i: usize| {
            let n = j * nx + i;
            let c0 = c[n];
            let g = if fs.closed == 1 { c0 } else { 0.0 };
            let cw = if i > 0 { c[n - 1] } else { g };
            let ce = if i + 1 < nx { c[n + 1] } else { g };
            let cs = if j > 0 { c[n - nx] } else { g };
            let cn = if j + 1 < ny { c[n + nx] } else { g };
            mc_update(fs, c0, fxr[i], fxr[i + 1], fys[i], fyn[i], cw, ce, cs, cn)
        };
        if j == 0 || j + 1 == ny {
            for (i, o) in row.iter_mut().enumerate().take(b).skip(a) {
                *o = cell(i);
            }
            return;
        }
        if a == 0 {
            row[0] = cell(0);
        }
        if b == nx {
            row[nx - 1] = cell(nx - 1);
        }
        let r = &c[j * nx..(j + 1) * nx];
        let rs = &c[(j - 1) * nx..j * nx];
        let rn = &c[(j + 1) * nx..(j + 2) * nx];
        mc_cells_inner(fs, r, rs, rn, fxr, fys, fyn, row, a.max(1), b.min(nx - 1));
    };
    out.par_chunks_mut(nx * BAND_ROWS)
        .zip(ext_out.par_chunks_mut(BAND_ROWS))
        .zip(fx.par_chunks_mut((nx + 1) * BAND_ROWS))
        .zip(fy.par_chunks_mut((BAND_ROWS + 1) * nx))
        .enumerate()
        .for_each(|(band, (((rows, eo), fxb), fyb))| {
            let j0 = band * BAND_ROWS;
            let n = eo.len();
            for r in 0..n {
                fx_row(j0 + r, &mut fxb[r * (nx + 1)..(r + 1) * (nx + 1)]);
            }
            for r in 0..=n {
                fy_face(j0 + r, &mut fyb[r * nx..(r + 1) * nx]);
            }
            for (r, row) in rows.chunks_mut(nx).enumerate() {
                let j = j0 + r;
                let fxr = &fxb[r * (nx + 1)..(r + 1) * (nx + 1)];
                let fys = &fyb[r * nx..(r + 1) * nx];
                let fyn = &fyb[(r + 1) * nx..(r + 2) * nx];
                cells_row(j, row, fxr, fys, fyn);
                let (a, b) = spans[j];
                eo[r] = if a < b { row_extent(row, a, b) } else { None };
            }
        });
}

/// Twin of `field_record` for word `w` of the frame (4 plume-area cells).
#[inline]
pub fn field_record_word(ps: &PlumeStatic, fs: &FieldStatic, c: &[f32], w: u32) -> u32 {
    let wpr = ps.nx / 4;
    let row = w / wpr;
    let col = (w % wpr) * 4;
    let base = ((row + fs.off) * fs.fnx + col + fs.off) as usize;
    let mut packed = 0u32;
    for k in 0..4 {
        let q = (c[base + k].max(0.0) + 0.5).floor().min(255.0) as u32;
        packed |= q << (8 * k);
    }
    packed
}

/// The CPU field generator's state between steps.
pub struct CpuField<'m> {
    pub model: &'m PlumeModel,
    pub field: &'m FieldModel,
    /// The concentration, `fnx * fny` cells, row-major in y.
    pub c: Vec<f32>,
    next: Vec<f32>,
    /// The extents of `c`'s rows (kept from each sub-step's output).
    ext: Vec<RowExtent>,
    ext_next: Vec<RowExtent>,
    pub vel: Vec<[f32; 2]>,
    uv: (Vec<f32>, Vec<f32>),
    tables: VelocityTables,
    fx: Vec<f32>,
    fy: Vec<f32>,
    /// Per wind node `(u, v, psi_even, psi_odd)`, as the GPU's `wind_cur`.
    pub wind_cur: Vec<[f32; 4]>,
    pub step: u32,
}

impl<'m> CpuField<'m> {
    pub fn new(model: &'m PlumeModel) -> Self {
        let field = model
            .field
            .as_ref()
            .expect("CpuField needs a field-model PlumeModel");
        let n = field.cells();
        let ny = field.stat.fny as usize;
        CpuField {
            model,
            field,
            c: vec![0.0; n],
            next: vec![0.0; n],
            ext: vec![None; ny],
            ext_next: vec![None; ny],
            vel: vec![[0.0; 2]; n],
            uv: (vec![0.0; n], vec![0.0; n]),
            tables: VelocityTables::new(&model.stat, &field.stat),
            fx: Vec::new(),
            fy: Vec::new(),
            wind_cur: vec![[0.0; 4]; model.wind_nodes()],
            step: 0,
        }
    }

    /// Advances one step (the GPU's dispatch order): wind, velocities,
    /// release, sub-steps. Returns the step's parameters (the caller records
    /// the frame if `record`).
    pub fn advance(&mut self) -> PlumeStep {
        let m = self.model;
        let st = m.step_params(self.step);
        advance_wind(m, &st, &mut self.wind_cur);
        let fs = self.field.stat;
        // `field_velocity` of every cell (the same bits, tested)
        velocity_field(
            &fs,
            &m.stat,
            &self.wind_cur,
            &mut self.tables,
            &mut self.vel,
            &mut self.uv.0,
            &mut self.uv.1,
        );
        if st.release == 1 {
            let nx = fs.fnx as usize;
            for e in &self.field.stamp {
                let k = e.idx as usize;
                self.c[k] += e.amount;
                // (a conservative extent: a wider one changes no value)
                let (j, i) = (k / nx, k % nx);
                self.ext[j] = Some(self.ext[j].map_or((i, i), |(a, b)| (a.min(i), b.max(i))));
            }
        }
        for _ in 0..fs.substeps {
            substep_ext(
                &fs,
                &self.c,
                &self.vel,
                &self.uv,
                &mut self.next,
                &self.ext,
                &mut self.ext_next,
                &mut self.fx,
                &mut self.fy,
            );
            std::mem::swap(&mut self.c, &mut self.next);
            std::mem::swap(&mut self.ext, &mut self.ext_next);
        }
        self.step += 1;
        st
    }

    /// Writes the plume-area frame of the current field into `out`: the
    /// bytes of `field_record_word` (tested), a row at a time.
    pub fn record(&self, out: &mut [u8]) {
        let ps = &self.model.stat;
        let fs = &self.field.stat;
        let (pnx, fnx, off) = (ps.nx as usize, fs.fnx as usize, fs.off as usize);
        let c = &self.c;
        out.par_chunks_mut(pnx * BAND_ROWS)
            .enumerate()
            .for_each(|(band, rows)| {
                for (r, bytes) in rows.chunks_mut(pnx).enumerate() {
                    let row = band * BAND_ROWS + r;
                    let base = (row + off) * fnx + off;
                    record_row(&c[base..base + pnx], bytes);
                }
            });
    }

    /// Total mass in the world (u8 units x m^2), in f64.
    pub fn mass(&self) -> f64 {
        let a = (self.field.stat.cell as f64).powi(2);
        self.c.iter().map(|&v| v as f64).sum::<f64>() * a
    }
}

simd_dispatch! {
    /// A frame row from field cells `c`: each cell's byte of
    /// `field_record_word` (rounded, saturating at 255).
    fn record_row(c: &[f32], out: &mut [u8]) {
        let c = &c[..out.len()];
        for i in 0..out.len() {
            out[i] = (c[i].max(0.0) + 0.5).floor().min(255.0) as u32 as u8;
        }
    }
}

/// One sub-step over the whole field with the model's scheme; `uv` holds
/// the velocity components of `vel` as two arrays, `fx`, `fy` are scratch
/// space (the MC scheme's face fluxes).
#[allow(clippy::too_many_arguments)]
pub fn substep(
    fs: &FieldStatic,
    c: &[f32],
    vel: &[[f32; 2]],
    uv: &(Vec<f32>, Vec<f32>),
    out: &mut [f32],
    fx: &mut Vec<f32>,
    fy: &mut Vec<f32>,
) {
    let ext = row_extents(c, fs.fnx as usize);
    let mut ext_out = vec![None; ext.len()];
    substep_ext(fs, c, vel, uv, out, &ext, &mut ext_out, fx, fy)
}

/// [`substep`] given the extents of `c`'s rows; writes those of `out`'s.
#[allow(clippy::too_many_arguments)]
fn substep_ext(
    fs: &FieldStatic,
    c: &[f32],
    vel: &[[f32; 2]],
    uv: &(Vec<f32>, Vec<f32>),
    out: &mut [f32],
    ext: &[RowExtent],
    ext_out: &mut [RowExtent],
    fx: &mut Vec<f32>,
    fy: &mut Vec<f32>,
) {
    if fs.scheme == 1 {
        substep_mc(fs, c, vel, &uv.0, &uv.1, out, ext, ext_out, fx, fy)
    } else {
        substep_upwind(fs, c, vel, out, ext, ext_out)
    }
}

/// The upwind sub-step: bands of rows in parallel; interior cells take a
/// branch-free path that computes exactly what [`field_step`] does.
fn substep_upwind(
    fs: &FieldStatic,
    c: &[f32],
    vel: &[[f32; 2]],
    out: &mut [f32],
    ext: &[RowExtent],
    ext_out: &mut [RowExtent],
) {
    let nx = fs.fnx as usize;
    let ny = fs.fny as usize;
    let spans = active_spans(ext, nx, 1);
    let spans = &spans;
    let cells_row = |j: usize, row: &mut [f32]| {
        let (a, b) = spans[j];
        row.fill(0.0);
        if a >= b {
            return;
        }
        if j == 0 || j + 1 == ny || nx < 3 {
            for (i, o) in row.iter_mut().enumerate().take(b).skip(a) {
                *o = field_step(fs, c, vel, (j * nx + i) as u32);
            }
            return;
        }
        let (rs, r0, rn) = (
            &c[(j - 1) * nx..j * nx],
            &c[j * nx..(j + 1) * nx],
            &c[(j + 1) * nx..(j + 2) * nx],
        );
        let (vs, v0, vn) = (
            &vel[(j - 1) * nx..j * nx],
            &vel[j * nx..(j + 1) * nx],
            &vel[(j + 1) * nx..(j + 2) * nx],
        );
        upwind_cells_inner(fs, rs, r0, rn, vs, v0, vn, row, a.max(1), b.min(nx - 1));
        if a == 0 {
            row[0] = field_step(fs, c, vel, (j * nx) as u32);
        }
        if b == nx {
            row[nx - 1] = field_step(fs, c, vel, (j * nx + nx - 1) as u32);
        }
    };
    out.par_chunks_mut(nx * BAND_ROWS)
        .zip(ext_out.par_chunks_mut(BAND_ROWS))
        .enumerate()
        .for_each(|(band, (rows, eo))| {
            for (r, row) in rows.chunks_mut(nx).enumerate() {
                let j = band * BAND_ROWS + r;
                cells_row(j, row);
                let (a, b) = spans[j];
                eo[r] = if a < b { row_extent(row, a, b) } else { None };
            }
        });
}

/// Generates a whole field-model scenario on the CPU. `progress(frames)`
/// is called after each recorded frame.
pub fn generate(model: &PlumeModel, mut progress: impl FnMut(u32)) -> Scenario {
    let cells = model.cells_per_frame();
    let nodes = model.wind_nodes();
    let frames = model.frames() as usize;
    let mut conc = super::scenario::huge_filled(cells * frames, 0u8);
    let mut wind = super::scenario::huge_filled(nodes * frames, [0f32; 2]);
    let mut sim = CpuField::new(model);
    for _ in 0..model.total_steps() {
        let st = sim.advance();
        if st.record == 1 {
            let f = st.frame as usize;
            for (dst, src) in wind[f * nodes..(f + 1) * nodes]
                .iter_mut()
                .zip(&sim.wind_cur)
            {
                *dst = [src[0], src[1]];
            }
            sim.record(&mut conc[f * cells..(f + 1) * cells]);
            progress(st.frame + 1);
        }
    }
    Scenario {
        info: model.info("cpu"),
        conc,
        wind,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{FieldAdvection, FieldBoundary, FieldParams, Preset, PresetKind};

    fn model(adv: FieldAdvection, boundary: FieldBoundary) -> PlumeModel {
        let mut p = Preset::builtin(PresetKind::Low).unwrap().plume;
        p.model = crate::config::PlumeModelKind::Field;
        p.field = Some(FieldParams {
            diffusivity_along: 0.05,
            diffusivity_cross: 0.2,
            decay_per_s: 0.01,
            release_mass: 2000.0,
            release_sigma: 0.4,
            substeps: 8,
            speed_cap: 3.0,
            boundary,
            advection: adv,
        });
        p.frames = 4;
        PlumeModel::from_params("low", &p, 5)
    }

    /// The whole-field sub-steps (rows in parallel, interior fast paths,
    /// face fluxes computed once, only the spans that can change) give
    /// exactly the per-cell twins of the WGSL kernel, edges included, for
    /// both schemes and boundaries, on a rough field and on one that is zero
    /// but for two patches (one touching the edge).
    #[test]
    fn fast_substep_equals_per_cell_twin() {
        for adv in [FieldAdvection::Upwind, FieldAdvection::Mc] {
            for b in [FieldBoundary::Outflow, FieldBoundary::Closed] {
                let m = model(adv, b);
                let fm = m.field.as_ref().unwrap();
                let fs = fm.stat;
                let n = fm.cells();
                let nx = fs.fnx as usize;
                let rough: Vec<f32> = (0..n)
                    .map(|k| {
                        let h = crate::rng::uniform(7, k as u32, 0, 1);
                        if h < 0.3 {
                            0.0
                        } else {
                            200.0 * h * h
                        }
                    })
                    .collect();
                let patches: Vec<f32> = (0..n)
                    .map(|k| {
                        let (i, j) = (k % nx, k / nx);
                        let inside = (60..75).contains(&i) && (100..112).contains(&j)
                            || (i < 4 && (30..40).contains(&j));
                        if inside {
                            50.0 + (k % 7) as f32
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let vel: Vec<[f32; 2]> = (0..n)
                    .map(|k| {
                        let a = crate::rng::uniform(7, k as u32, 1, 2) - 0.5;
                        let b = crate::rng::uniform(7, k as u32, 2, 3) - 0.5;
                        [2.0 * a, 1.6 * b]
                    })
                    .collect();
                let uv = (
                    vel.iter().map(|v| v[0]).collect::<Vec<_>>(),
                    vel.iter().map(|v| v[1]).collect::<Vec<_>>(),
                );
                for c in [rough, patches] {
                    // stale values in the output: every cell must be written
                    let mut out = vec![7f32; n];
                    let (mut fx, mut fy) = (vec![3f32; 10], Vec::new());
                    substep(&fs, &c, &vel, &uv, &mut out, &mut fx, &mut fy);
                    for (k, o) in out.iter().enumerate() {
                        let want = if fs.scheme == 1 {
                            field_step_mc(&fs, &c, &vel, k as u32)
                        } else {
                            field_step(&fs, &c, &vel, k as u32)
                        };
                        assert_eq!(
                            o.to_bits(),
                            want.to_bits(),
                            "{adv:?} {b:?} cell {k}: {o} vs {want}"
                        );
                    }
                }
            }
        }
    }

    /// The whole-field velocity (sampling weights computed once, along x
    /// then y, rows in parallel, the speed cap branch-free) gives exactly
    /// the per-cell twin `field_velocity` of the WGSL kernel, at every cell,
    /// over steps of the real wind and on a wind scaled up so that the
    /// speed cap binds at many cells.
    #[test]
    fn velocity_field_equals_per_cell_twin() {
        for adv in [FieldAdvection::Upwind, FieldAdvection::Mc] {
            let m = model(adv, FieldBoundary::Outflow);
            let fm = m.field.as_ref().unwrap();
            let (fs, ps) = (fm.stat, m.stat);
            let n = fm.cells();
            let mut t = VelocityTables::new(&ps, &fs);
            let mut sim = CpuField::new(&m);
            let (mut vel, mut u, mut v) = (vec![[9f32; 2]; n], vec![9f32; n], vec![9f32; n]);
            let mut capped = 0usize;
            for step in 0..12 {
                sim.advance();
                let mut wind = sim.wind_cur.clone();
                if step % 2 == 1 {
                    for w in wind.iter_mut() {
                        (w[0], w[1]) = (w[0] * 2.9, w[1] * 7.0 - 0.3);
                    }
                }
                velocity_field(&fs, &ps, &wind, &mut t, &mut vel, &mut u, &mut v);
                for k in 0..n {
                    let want = field_velocity(&ps, &fs, &wind, k as u32);
                    for c in 0..2 {
                        assert_eq!(
                            vel[k][c].to_bits(),
                            want[c].to_bits(),
                            "step {step} cell {k}"
                        );
                    }
                    assert_eq!(u[k].to_bits(), want[0].to_bits());
                    assert_eq!(v[k].to_bits(), want[1].to_bits());
                    let s = want[0].abs() + want[1].abs();
                    capped += (s >= fs.speed_cap * 0.999) as usize;
                }
            }
            assert!(capped > n, "the speed cap binds at {capped} cells");
        }
    }

    /// `CpuField::advance` (velocities, release, sub-steps over bands with
    /// the row extents carried from step to step) and `record` give exactly
    /// what the per-cell twins of the WGSL kernels give from the same field,
    /// step after step, for both presets' schemes, releases included.
    #[test]
    fn generator_steps_equal_per_cell_twins() {
        for kind in [PresetKind::Low, PresetKind::High] {
            let p = Preset::builtin(kind).unwrap().plume;
            let m = PlumeModel::from_params(kind.name(), &p, 3);
            let fm = m.field.as_ref().unwrap();
            let (fs, ps) = (fm.stat, m.stat);
            let n = fm.cells();
            let mut sim = CpuField::new(&m);
            let mut frame = vec![0u8; m.cells_per_frame()];
            let mut nonzero = 0usize;
            for step in 0..40 {
                let mut c = sim.c.clone();
                let mut wind = sim.wind_cur.clone();
                let st = m.step_params(sim.step);
                crate::plume::wind::advance_wind(&m, &st, &mut wind);
                let vel: Vec<[f32; 2]> = (0..n)
                    .map(|k| field_velocity(&ps, &fs, &wind, k as u32))
                    .collect();
                if st.release == 1 {
                    for e in &fm.stamp {
                        c[e.idx as usize] += e.amount;
                    }
                }
                for _ in 0..fs.substeps {
                    c = (0..n as u32)
                        .map(|k| {
                            if fs.scheme == 1 {
                                field_step_mc(&fs, &c, &vel, k)
                            } else {
                                field_step(&fs, &c, &vel, k)
                            }
                        })
                        .collect();
                }
                sim.advance();
                for (k, (a, b)) in sim.c.iter().zip(&c).enumerate() {
                    assert_eq!(a.to_bits(), b.to_bits(), "{kind:?} step {step} cell {k}");
                }
                sim.record(&mut frame);
                for (w, b) in frame.chunks(4).enumerate() {
                    let want = field_record_word(&ps, &fs, &sim.c, w as u32);
                    assert_eq!(u32::from_le_bytes(b.try_into().unwrap()), want);
                }
                nonzero = frame.iter().filter(|&&b| b > 0).count();
            }
            assert!(
                nonzero > 100,
                "{kind:?}: a plume to compare ({nonzero} cells)"
            );
        }
    }

    /// The release stamp holds the release mass.
    #[test]
    fn stamp_holds_the_release_mass() {
        let m = model(FieldAdvection::Upwind, FieldBoundary::Outflow);
        let f = m.field.as_ref().unwrap();
        let cell2 = (f.stat.cell as f64).powi(2);
        let mass: f64 = f.stamp.iter().map(|e| e.amount as f64).sum::<f64>() * cell2;
        assert!((mass - 2000.0).abs() < 1e-3, "{mass}");
        assert!(f.stamp.len() > 20);
    }
}
