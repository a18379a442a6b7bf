//! The CTRNN genome: one table of gene offsets and bounds shared by the CPU
//! and GPU code (the WGSL kernel receives the offsets as constants generated
//! from this module by `gpu::shaders::constants`), and the genome file format.
//!
//! Network (paper 2.3): 4 inputs, 10 fully recurrent hidden neurons, 4
//! outputs, sigma = tanh.
//! `tau_i dy_i/dt = -y_i + sum_j w_ji tanh(y_j + theta_j) + sum_k w_ki s_k`,
//! Euler at dt; `o_i = tanh(sum_j w_ij tanh(y_j + theta_j) + theta_i)` from the
//! updated state. Time constants are encoded as 1/tau in [0, 1]; 1/tau = 0
//! makes the neuron hold its state.
//!
//! Gene order (204 genes), each block row-major in its first index:
//! | block     | genes | index of (a, b)  | bounds  |
//! |-----------|-------|------------------|---------|
//! | `W_IN`    | 40    | k * 10 + i: input k -> hidden i   | [-2, 2] |
//! | `W_HH`    | 100   | j * 10 + i: hidden j -> hidden i  | [-2, 2] |
//! | `THETA_H` | 10    | j: hidden bias                    | [-2, 2] |
//! | `W_HO`    | 40    | j * 4 + i: hidden j -> output i   | [-2, 2] |
//! | `THETA_O` | 4     | i: output bias                    | [-2, 2] |
//! | `INV_TAU` | 10    | i: 1/tau of hidden i              | [0, 1]  |

use std::path::Path;

use crate::error::{Error, Result};

pub const N_IN: usize = 4;
pub const N_HID: usize = 10;
pub const N_OUT: usize = 4;

pub const W_IN: usize = 0;
pub const W_HH: usize = W_IN + N_IN * N_HID;
pub const THETA_H: usize = W_HH + N_HID * N_HID;
pub const W_HO: usize = THETA_H + N_HID;
pub const THETA_O: usize = W_HO + N_HID * N_OUT;
pub const INV_TAU: usize = THETA_O + N_OUT;
pub const N_GENES: usize = INV_TAU + N_HID;

const _: () = assert!(N_GENES == 204);

/// Lower and upper bound of gene `g`.
pub const fn bounds(g: usize) -> (f32, f32) {
    if g >= INV_TAU {
        (0.0, 1.0)
    } else {
        (-2.0, 2.0)
    }
}

/// Bounds of every gene, in order.
pub fn all_bounds() -> Vec<(f32, f32)> {
    (0..N_GENES).map(bounds).collect()
}

/// A validated genome of `N_GENES` values within bounds: [`Genome::new`] is
/// the only way to make one.
#[derive(Clone, Debug, PartialEq)]
pub struct Genome(Vec<f32>);

impl Genome {
    /// Checks length, finiteness and bounds.
    pub fn new(genes: Vec<f32>) -> std::result::Result<Genome, String> {
        if genes.len() != N_GENES {
            return Err(format!(
                "a genome has {N_GENES} genes, this one has {}",
                genes.len()
            ));
        }
        for (g, &v) in genes.iter().enumerate() {
            let (lo, hi) = bounds(g);
            if !v.is_finite() {
                return Err(format!(
                    "gene {g} ({}) is not a finite number",
                    gene_name(g)
                ));
            }
            if v < lo || v > hi {
                return Err(format!(
                    "gene {g} ({}) = {v} is outside its bounds [{lo}, {hi}]",
                    gene_name(g)
                ));
            }
        }
        Ok(Genome(genes))
    }

    pub fn genes(&self) -> &[f32] {
        &self.0
    }

    /// Genome `index` of a reproducible random set: every gene uniform within
    /// its bounds, drawn from `key` (benches and tests).
    pub fn random(key: u32, index: u32) -> Genome {
        let genes = (0..N_GENES)
            .map(|i| {
                let (lo, hi) = bounds(i);
                lo + (hi - lo)
                    * crate::rng::uniform(key, index, i as u32, crate::rng::purpose::RANDOM_GENOME)
            })
            .collect();
        Genome::new(genes).expect("uniform draws lie within the bounds")
    }

    /// Loads `{"format": "gpuevo-genome", "version": 1, "genes": [...]}`.
    pub fn load(path: &Path) -> Result<Genome> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Genome::from_json(&text).map_err(|m| Error::format(path, m))
    }

    pub fn from_json(text: &str) -> std::result::Result<Genome, String> {
        // Numbers are read as f64 so NaN-like strings and out-of-range values give clear messages.
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| format!("malformed JSON: {e}"))?;
        if v.get("format").and_then(|f| f.as_str()) != Some(GENOME_FORMAT) {
            return Err(format!(
                "not a genome file: expected \"format\": \"{GENOME_FORMAT}\""
            ));
        }
        match v.get("version").and_then(|x| x.as_u64()) {
            Some(GENOME_VERSION) => {}
            Some(other) => {
                return Err(format!(
                    "genome file version {other} is not supported (expected {GENOME_VERSION})"
                ))
            }
            None => return Err("genome file lacks \"version\"".into()),
        }
        let arr = v
            .get("genes")
            .and_then(|g| g.as_array())
            .ok_or("genome file lacks a \"genes\" list")?;
        let mut genes = Vec::with_capacity(arr.len());
        for (i, x) in arr.iter().enumerate() {
            let f = x
                .as_f64()
                .ok_or_else(|| format!("gene {i} is not a number: {x}"))?;
            genes.push(f as f32);
        }
        let g = Genome::new(genes)?;
        // files written by gpuevo carry a checksum of the genes; hand-written ones may omit it
        if let Some(c) = v.get("checksum") {
            let want = c.as_str().ok_or("\"checksum\" must be a string")?;
            if want != g.checksum() {
                return Err(format!(
                    "checksum mismatch (file says {want}, genes give {}): the genome file is corrupt",
                    g.checksum()
                ));
            }
        }
        Ok(g)
    }

    /// CRC-32 (hex) of the genes as little-endian f32 bytes.
    pub fn checksum(&self) -> String {
        crate::io::f32s_checksum(&self.0)
    }

    /// The JSON document, with optional provenance fields merged in.
    pub fn to_json(&self, extra: serde_json::Value) -> serde_json::Value {
        let mut doc = serde_json::json!({
            "format": GENOME_FORMAT,
            "version": GENOME_VERSION,
            "genes": self.0,
            "checksum": self.checksum(),
        });
        if let (Some(d), serde_json::Value::Object(e)) = (doc.as_object_mut(), extra) {
            for (k, v) in e {
                d.entry(k).or_insert(v);
            }
        }
        doc
    }
}

/// `n` random genomes (see [`Genome::random`]).
pub fn random_genomes(n: usize, key: u32) -> Vec<Genome> {
    (0..n as u32).map(|g| Genome::random(key, g)).collect()
}

pub const GENOME_FORMAT: &str = "gpuevo-genome";
pub const GENOME_VERSION: u64 = 1;

/// Human-readable name of gene `g`, e.g. `w_hh[3->7]`.
pub fn gene_name(g: usize) -> String {
    match g {
        _ if g < W_HH => format!("w_in[s{}->h{}]", (g - W_IN) / N_HID + 1, (g - W_IN) % N_HID),
        _ if g < THETA_H => format!("w_hh[h{}->h{}]", (g - W_HH) / N_HID, (g - W_HH) % N_HID),
        _ if g < W_HO => format!("theta_h[{}]", g - THETA_H),
        _ if g < THETA_O => format!("w_ho[h{}->o{}]", (g - W_HO) / N_OUT, (g - W_HO) % N_OUT + 1),
        _ if g < INV_TAU => format!("theta_o[o{}]", g - THETA_O + 1),
        _ => format!("inv_tau[h{}]", g - INV_TAU),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_counts_and_bounds() {
        assert_eq!(N_GENES, 4 * 10 + 10 * 10 + 10 + 10 * 4 + 4 + 10);
        assert_eq!(
            (W_IN, W_HH, THETA_H, W_HO, THETA_O, INV_TAU),
            (0, 40, 140, 150, 190, 194)
        );
        assert_eq!(bounds(0), (-2.0, 2.0));
        assert_eq!(bounds(193), (-2.0, 2.0));
        assert_eq!(bounds(194), (0.0, 1.0));
        assert_eq!(bounds(203), (0.0, 1.0));
        assert_eq!(gene_name(W_HH + 3 * 10 + 7), "w_hh[h3->h7]");
        assert_eq!(gene_name(INV_TAU + 9), "inv_tau[h9]");
    }

    #[test]
    fn genome_json_validation() {
        let ok = Genome::new(vec![0.5; N_GENES]).unwrap();
        let text = ok.to_json(serde_json::json!({"note": "x"})).to_string();
        assert_eq!(Genome::from_json(&text).unwrap(), ok);
        let short = r#"{"format":"gpuevo-genome","version":1,"genes":[0.1,0.2]}"#;
        assert!(Genome::from_json(short).unwrap_err().contains("204 genes"));
        let mut g = vec![0.0f32; N_GENES];
        g[INV_TAU] = 1.5;
        let e = Genome::new(g).unwrap_err();
        assert!(e.contains("inv_tau[h0]") && e.contains("outside"), "{e}");
        let mut nan =
            serde_json::json!({"format":"gpuevo-genome","version":1,"genes": vec![0.0; N_GENES]});
        nan["genes"][3] = serde_json::json!("NaN");
        assert!(Genome::from_json(&nan.to_string())
            .unwrap_err()
            .contains("gene 3 is not a number"));
        assert!(Genome::from_json("{not json")
            .unwrap_err()
            .contains("malformed JSON"));
        assert!(
            Genome::from_json(r#"{"format":"other","version":1,"genes":[]}"#)
                .unwrap_err()
                .contains("not a genome")
        );
        // a written file carries a checksum; a changed gene is detected
        let mut doc = ok.to_json(serde_json::json!({}));
        assert_eq!(doc["checksum"], ok.checksum());
        doc["genes"][7] = serde_json::json!(0.25);
        assert!(Genome::from_json(&doc.to_string())
            .unwrap_err()
            .contains("checksum mismatch"));
    }
}
