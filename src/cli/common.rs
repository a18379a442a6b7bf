//! Helpers shared by the commands: presets, backend, cache, progress bars,
//! output checks.

use std::path::{Path, PathBuf};

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};

use super::args::PresetArg;
use crate::config::{Preset, PresetKind};
use crate::error::Error;
use crate::gpu::Backend;
use crate::plume::{cache, Scenario};

/// Resolves `--preset` / `--config` into a validated preset (default low).
pub fn load_preset(a: &PresetArg) -> Result<Preset> {
    load_preset_for(a, None)
}

/// As [`load_preset`], where `recorded` is the preset the subject (a genome,
/// a run) was made on: it is the default, and an explicit other `--preset`
/// gets a note.
pub fn load_preset_for(a: &PresetArg, recorded: Option<PresetKind>) -> Result<Preset> {
    match &a.config {
        // one schema: a preset file (configs/low.toml) or a run's config.toml
        Some(path) => Ok(crate::protocol::run_config::preset_from_file(path)?),
        None => Ok(Preset::builtin(choose_preset(a.preset, recorded))?),
    }
}

/// The preset to use: `--preset` when given (with a note when it differs
/// from the recorded one), else the recorded one, else low.
pub fn choose_preset(given: Option<PresetKind>, recorded: Option<PresetKind>) -> PresetKind {
    match (given, recorded) {
        (Some(g), Some(r)) if g != r => {
            eprintln!("note: this was made on preset {r}; using --preset {g} as asked");
            g
        }
        (Some(g), _) => g,
        (None, Some(r)) => r,
        (None, None) => PresetKind::Low,
    }
}

pub fn bar(len: u64, template: &str, msg: &str) -> ProgressBar {
    let pb = if super::output::quiet() {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(len)
    };
    pb.set_style(
        ProgressStyle::with_template(template)
            .expect("valid template")
            .progress_chars("=> "),
    );
    pb.set_message(msg.to_string());
    pb
}

pub fn frames_bar(len: u64, msg: &str) -> ProgressBar {
    bar(
        len,
        "{msg:.22} [{bar:20}] {pos}/{len} frames eta {eta}",
        msg,
    )
}

/// A progress bar for each scenario generated in turn (the `frames` hook
/// of `plume::cache::load_all`); cleared when dropped.
pub struct FramesBars {
    /// What the bars name before the seed (`scenario low`).
    what: String,
    current: Option<(u64, ProgressBar)>,
}

impl FramesBars {
    pub fn new(what: &str) -> FramesBars {
        FramesBars {
            what: what.to_string(),
            current: None,
        }
    }

    /// Frame `f` of `total` of scenario `seed`.
    pub fn update(&mut self, seed: u64, f: u32, total: u32) {
        if self.current.as_ref().is_none_or(|(s, _)| *s != seed) {
            if let Some((_, pb)) = self.current.take() {
                pb.finish_and_clear();
            }
            let pb = frames_bar(total as u64, &format!("{} seed {seed}", self.what));
            self.current = Some((seed, pb));
        }
        if let Some((_, pb)) = &self.current {
            pb.set_position(f as u64);
        }
    }
}

impl Drop for FramesBars {
    fn drop(&mut self) {
        if let Some((_, pb)) = self.current.take() {
            pb.finish_and_clear();
        }
    }
}

/// Loads (or generates into the cache) the scenarios `seeds` of `preset`
/// (`plume::cache::load_all`), with a progress bar for each one generated.
pub fn scenarios(
    preset: &Preset,
    seeds: &[u64],
    cache_dir: Option<&Path>,
    backend: &Backend,
) -> Result<Vec<Scenario>> {
    let dir: PathBuf = cache_dir
        .map(Path::to_path_buf)
        .unwrap_or_else(cache::default_dir);
    let mut bars = FramesBars::new(&format!("scenario {}", preset.name));
    Ok(cache::load_all(
        &dir,
        preset,
        seeds,
        backend,
        &mut |s, f, t| bars.update(s, f, t),
    )?)
}

/// Checks up front that `path` can be written, so a long computation is not lost.
pub fn check_writable(path: &Path) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(Error::Input(format!(
            "cannot write {}: folder {} does not exist",
            path.display(),
            dir.display()
        ))
        .into());
    }
    if path.is_dir() {
        return Err(
            Error::Input(format!("cannot write {}: it is a folder", path.display())).into(),
        );
    }
    let probe = dir.join(format!(".gpuevo-write-test.{}", std::process::id()));
    std::fs::write(&probe, b"")
        .map_err(|e| Error::Input(format!("cannot write into {}: {e}", dir.display())))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}
