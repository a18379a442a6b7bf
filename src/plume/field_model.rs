//! The field model's grid, its constants as the kernels read them
//! ([`FieldStatic`]) and its release stamp, made from the preset's
//! parameters (the rest of the model: `plume::field`).

use bytemuck::{Pod, Zeroable};

use crate::config::{FieldAdvection, FieldBoundary, FieldParams, PlumeParams};

/// Parameters every field kernel reads (uniform, group 1 binding 0).
/// Layout checked against the WGSL struct `FieldStatic` by naga reflection.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct FieldStatic {
    /// Field cells per side (plume area plus both borders).
    pub fnx: u32,
    pub fny: u32,
    /// Field index of plume cell 0 (border / cell).
    pub off: u32,
    /// Entries of the release stamp.
    pub n_stamp: u32,
    /// 1 when the boundary is closed.
    pub closed: u32,
    pub substeps: u32,
    /// 0: donor-cell upwind advection, 1: MC-limited second order.
    pub scheme: u32,
    pub _pad1: u32,
    /// Cell size (m) and the world position of the field's corner.
    pub cell: f32,
    pub fx0: f32,
    pub fy0: f32,
    /// h / cell, h = dt / substeps.
    pub hoc: f32,
    /// D_along h / cell^2 and D_cross h / cell^2.
    pub kx: f32,
    pub ky: f32,
    /// exp(-decay_per_s h).
    pub decay: f32,
    pub speed_cap: f32,
}

/// One cell of the release stamp (storage, group 1 binding 1).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, Default)]
pub struct StampEntry {
    pub idx: u32,
    pub amount: f32,
}

/// The field model's share of a [`PlumeModel`].
#[derive(Clone, Debug)]
pub struct FieldModel {
    pub stat: FieldStatic,
    pub stamp: Vec<StampEntry>,
}

impl FieldModel {
    pub fn new(p: &PlumeParams, f: &FieldParams) -> FieldModel {
        let span = p.area + 2.0 * p.border;
        let fnx = (span / p.cell).round() as u32;
        let off = (p.border / p.cell).round() as u32;
        let h = p.dt / f.substeps as f32;
        let fx0 = -p.border;
        let fy0 = -p.border;
        // the release stamp: a Gaussian around the source out to 4 sigma,
        // normalised in f64 so that its cells hold release_mass
        let sig = f.release_sigma as f64;
        let reach = 4.0 * sig + p.cell as f64;
        let (sx, sy) = (p.source[0] as f64, p.source[1] as f64);
        let cell = p.cell as f64;
        let lo = |s: f64| (((s - reach - fx0 as f64) / cell).floor().max(0.0)) as u32;
        let hi = |s: f64| (((s + reach - fx0 as f64) / cell).ceil() as u32).min(fnx - 1);
        let mut w = Vec::new();
        for j in lo(sy)..=hi(sy) {
            for i in lo(sx)..=hi(sx) {
                let x = fx0 as f64 + (i as f64 + 0.5) * cell;
                let y = fy0 as f64 + (j as f64 + 0.5) * cell;
                let d2 = (x - sx).powi(2) + (y - sy).powi(2);
                if d2 <= reach * reach {
                    w.push((j * fnx + i, (-d2 / (2.0 * sig * sig)).exp()));
                }
            }
        }
        let total: f64 = w.iter().map(|e| e.1).sum::<f64>() * cell * cell;
        let stamp: Vec<StampEntry> = w
            .into_iter()
            .map(|(idx, v)| StampEntry {
                idx,
                amount: (f.release_mass as f64 * v / total) as f32,
            })
            .collect();
        let stat = FieldStatic {
            fnx,
            fny: fnx,
            off,
            n_stamp: stamp.len() as u32,
            closed: (f.boundary == FieldBoundary::Closed) as u32,
            substeps: f.substeps,
            scheme: (f.advection == FieldAdvection::Mc) as u32,
            _pad1: 0,
            cell: p.cell,
            fx0,
            fy0,
            hoc: h / p.cell,
            kx: f.diffusivity_along * h / (p.cell * p.cell),
            ky: f.diffusivity_cross * h / (p.cell * p.cell),
            decay: (-(f.decay_per_s as f64) * h as f64).exp() as f32,
            speed_cap: f.speed_cap,
        };
        FieldModel { stat, stamp }
    }

    pub fn cells(&self) -> usize {
        (self.stat.fnx * self.stat.fny) as usize
    }
}
