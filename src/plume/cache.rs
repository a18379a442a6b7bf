//! The scenario cache: scenarios are generated on first use and kept as
//! files named `<preset>-<seed>-<params hash>.scn`, so a change of any
//! model parameter gives new files instead of stale ones. A damaged cached
//! file is regenerated with a warning. An entry is locked while it is
//! checked or written (`.<name>.lock`), so concurrent runs generate it once;
//! temporary files a killed writer left behind are removed under the lock.
//!
//! Location: `--cache DIR`, else `$GPUEVO_CACHE`, else
//! `$XDG_CACHE_HOME/gpuevo`, else `$HOME/.cache/gpuevo`, else `.gpuevo-cache`.

use std::path::{Path, PathBuf};

use super::{PlumeModel, Scenario};
use crate::config::{PlumeParams, Preset};
use crate::error::{Error, Result};
use crate::gpu::Backend;

/// The default cache folder.
pub fn default_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("GPUEVO_CACHE") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("gpuevo");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".cache").join("gpuevo");
    }
    PathBuf::from(".gpuevo-cache")
}

/// Hash of the plume parameters that name a cache file.
pub fn params_hash(p: &PlumeParams) -> u32 {
    crc32fast::hash(toml::to_string(p).expect("params serialise").as_bytes())
}

pub fn file_name(preset: &str, seed: u64, p: &PlumeParams) -> String {
    format!("{preset}-{seed}-{:08x}.scn", params_hash(p))
}

/// Loads scenario `seed` of `preset` from `dir`, generating (and caching) it
/// when absent or damaged. `progress(done, total)` reports frames.
pub fn load_or_generate(
    dir: &Path,
    preset: &Preset,
    seed: u64,
    backend: &Backend,
    mut progress: impl FnMut(u32, u32),
) -> Result<Scenario> {
    let name = file_name(&preset.name, seed, &preset.plume);
    let path = dir.join(&name);
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    // one writer per entry: a second process waits here, then finds the file
    let _lock = crate::io::lock_file_blocking(&dir.join(format!(".{name}.lock")))?;
    let stale = crate::io::remove_stale_temps(dir, Some(&name));
    if stale > 0 {
        eprintln!(
            "removed {stale} unfinished temporary file(s) of {name} left by a killed process"
        );
    }
    if path.exists() {
        match Scenario::load(&path) {
            Ok(s) if s.info.params == preset.plume && s.info.seed == seed => return Ok(s),
            Ok(_) => eprintln!(
                "warning: {} does not match its name; regenerating",
                path.display()
            ),
            Err(e) => eprintln!("warning: cached scenario unusable ({e}); regenerating"),
        }
    }
    let model = PlumeModel::new(preset, seed);
    let total = model.frames();
    let s = match backend {
        Backend::Cpu => super::cpu::generate(&model, |f| progress(f, total)),
        Backend::Gpu(ctx) => {
            super::gpu::generate(ctx, &model, |f| progress(f, total))?.download(ctx)?
        }
    };
    s.save(&path)?;
    Ok(s)
}
