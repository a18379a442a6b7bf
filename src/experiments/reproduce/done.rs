//! `DIR/<preset>/stages.json`: what a preset's comparison and analyses
//! produced (their numbers, and the size and CRC-32 of every file they
//! wrote), with the fingerprint of what they were computed from. Resuming
//! a finished reproduction verifies and reloads it instead of running the
//! two stages again.
//!
//! The file is framed as the run folders' checkpoints (`io::write_framed`:
//! a header line with the body's CRC-32, then a JSON body). It is used only when
//! everything agrees: its checksum, the fingerprint (options, preset,
//! backend, the evolve folder's manifest, the moth file, the gpuevo build)
//! and every listed file. Otherwise the stages run again and say why.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::CompareRow;
use crate::analysis::suite::Numbers;
use crate::error::{Error, Result};

pub const FILE: &str = "stages.json";
const FORMAT: &str = "gpuevo-preset-stages";
const VERSION: u32 = 1;

/// The comparison's and the analyses' numbers of a preset.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StageNumbers {
    pub moth: Option<CompareRow>,
    pub ctrnn_plume: Option<CompareRow>,
    pub fsm: Option<CompareRow>,
    pub fsm_plume: Option<CompareRow>,
    pub p_value_ctrnn_vs_moth: f64,
    /// The moth with the paper's parameters, from plume starts.
    pub paper_moth: CompareRow,
    pub sensed_fraction: f64,
    pub sensed_fraction_world: f64,
    pub analyses: Numbers,
}

#[derive(Serialize, Deserialize)]
struct Body {
    fingerprint: serde_json::Value,
    /// Path (relative to the preset's folder, '/'-separated) -> [bytes, crc32].
    files: BTreeMap<String, (u64, u32)>,
    numbers: StageNumbers,
}

/// The size and CRC-32 of every file under `dir` (recursively), keyed by
/// its path relative to `root`.
fn sums(root: &Path, dir: &Path, out: &mut BTreeMap<String, (u64, u32)>) -> Result<()> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().map(|n| n.to_string_lossy().to_string());
        if name.as_deref().is_none_or(|n| n.starts_with('.')) {
            continue;
        }
        if p.is_dir() {
            sums(root, &p, out)?;
        } else {
            out.insert(rel(root, &p), sum(&p)?);
        }
    }
    Ok(())
}

fn rel(root: &Path, p: &Path) -> String {
    let r = p.strip_prefix(root).unwrap_or(p);
    r.components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}

fn sum(p: &Path) -> Result<(u64, u32)> {
    let bytes = std::fs::read(p).map_err(|e| Error::io(p, e))?;
    Ok((bytes.len() as u64, crc32fast::hash(&bytes)))
}

/// Writes `pdir/stages.json` for `numbers`, listing the files `outputs`
/// (files or folders under `pdir`).
pub fn save(
    pdir: &Path,
    fingerprint: &serde_json::Value,
    outputs: &[&str],
    numbers: &StageNumbers,
) -> Result<()> {
    let mut files = BTreeMap::new();
    for o in outputs {
        let p = pdir.join(o);
        if p.is_dir() {
            sums(pdir, &p, &mut files)?;
        } else {
            files.insert(rel(pdir, &p), sum(&p)?);
        }
    }
    let body = serde_json::to_vec(&Body {
        fingerprint: fingerprint.clone(),
        files,
        numbers: numbers.clone(),
    })
    .expect("stage numbers serialise");
    crate::io::write_framed(&pdir.join(FILE), FORMAT, VERSION, &body)
}

/// What [`load`] found.
pub enum Loaded {
    /// Verified: the stages' numbers.
    Done(Box<StageNumbers>),
    /// No file: the stages have not finished.
    Absent,
    /// A file that cannot be used, and why.
    Stale(String),
}

/// Reads and verifies `pdir/stages.json` against `fingerprint` and the
/// files it lists.
pub fn load(pdir: &Path, fingerprint: &serde_json::Value) -> Loaded {
    let path = pdir.join(FILE);
    let Ok(bytes) = std::fs::read(&path) else {
        return Loaded::Absent;
    };
    match verify(pdir, &bytes, fingerprint) {
        Ok(n) => Loaded::Done(Box::new(n)),
        Err(why) => Loaded::Stale(why),
    }
}

fn verify(
    pdir: &Path,
    bytes: &[u8],
    fingerprint: &serde_json::Value,
) -> std::result::Result<StageNumbers, String> {
    let body = crate::io::read_framed(bytes, FORMAT, VERSION, "stages file")?;
    let b: Body = serde_json::from_slice(body).map_err(|e| format!("corrupt body: {e}"))?;
    if &b.fingerprint != fingerprint {
        return Err(changed(&b.fingerprint, fingerprint));
    }
    for (name, &(len, crc)) in &b.files {
        let p = pdir.join(name);
        match sum(&p) {
            Ok(s) if s == (len, crc) => {}
            Ok(_) => return Err(format!("{name} was changed since it was written")),
            Err(_) => return Err(format!("{name} is missing")),
        }
    }
    Ok(b.numbers)
}

/// Which keys of the fingerprint differ.
fn changed(old: &serde_json::Value, new: &serde_json::Value) -> String {
    let keys: Vec<String> = match (old.as_object(), new.as_object()) {
        (Some(a), Some(b)) => b
            .iter()
            .filter(|(k, v)| a.get(*k) != Some(*v))
            .map(|(k, _)| k.clone())
            .collect(),
        _ => vec!["everything".into()],
    };
    format!("made from other inputs ({} changed)", keys.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_name_files_by_their_relative_paths() {
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path();
        std::fs::create_dir_all(d.join("a/b")).unwrap();
        std::fs::write(d.join("a/b/x.json"), b"{}").unwrap();
        std::fs::write(d.join("a/.lock"), b"1").unwrap();
        let mut m = BTreeMap::new();
        sums(d, &d.join("a"), &mut m).unwrap();
        assert_eq!(
            m.keys().collect::<Vec<_>>(),
            vec!["a/b/x.json"],
            "hidden files left out"
        );
        assert_eq!(m["a/b/x.json"], (2, crc32fast::hash(b"{}")));
    }
}
