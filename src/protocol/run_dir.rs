//! A run folder (`gpuevo evolve --out DIR`): the names of its files, how a
//! run is created in it ([`RunDir::create`]) or continued from it
//! ([`RunDir::resume`]), writing its files, whether it is finished
//! ([`is_finished`]) and what the commands read from a finished one: its
//! typed results ([`read_results`]), its champions ([`champion`]) and,
//! for studies of them, its evaluation setup ([`eval_setup`]).
//!
//! Every file is written atomically; `manifest.json` records the size and
//! CRC-32 of every other file, and a folder's files are checked against it
//! before they are used ([`verify_manifest`]). A folder is locked by the
//! process that writes it (`.gpuevo.lock`), so a second writer is refused.
//!
//! Resume rules: a folder with a `config.toml` is a run; its checkpoint, if
//! any, must hold that configuration (only the backend may change); the
//! files the checkpoint regenerates may lag the manifest after a crash
//! between two writes, any other file must match it; a finished run is not
//! run again unless forced (then it is post-evaluated and tested again).

use std::path::{Path, PathBuf};

use super::checkpoint;
use super::evolve::initial_state;
use super::report::{self, Results};
use super::run_config::{Overrides, RunConfig};
use super::state::RunState;
use crate::config::{PresetKind, ScenarioSet};
use crate::ctrnn::Genome;
use crate::error::{Error, Result};
use crate::eval::EvalSetup;
use crate::gpu::Backend;
use crate::io::{write_atomic, Lock};

pub const CONFIG: &str = "config.toml";
pub const GENERATIONS_CSV: &str = "generations.csv";
pub const BESTS_JSONL: &str = "best_per_generation.jsonl";
pub const CHAMPION: &str = "champion.json";
pub const RESULTS_JSON: &str = "results.json";
pub const RESULTS_MD: &str = "results.md";
pub const RESULTS_CSV: &str = "results.csv";
pub const FITNESS_PNG: &str = "fitness.png";
pub const CHECKPOINT: &str = checkpoint::FILE;
pub const MANIFEST: &str = "manifest.json";

/// The champion file of evolution `e` (`champion_e<K>.json`).
pub fn champion_file(e: u32) -> String {
    format!("champion_e{e}.json")
}

/// Whether `name` is a file `evolve` writes into its folder.
pub fn is_output(name: &str) -> bool {
    const FILES: [&str; 10] = [
        CONFIG,
        GENERATIONS_CSV,
        BESTS_JSONL,
        CHAMPION,
        RESULTS_JSON,
        RESULTS_MD,
        RESULTS_CSV,
        FITNESS_PNG,
        CHECKPOINT,
        MANIFEST,
    ];
    FILES.contains(&name) || (name.starts_with("champion_e") && name.ends_with(".json"))
}

/// Whether `dir` holds anything besides its lock file.
pub fn has_files(dir: &Path) -> Result<bool> {
    if !dir.exists() {
        return Ok(false);
    }
    if !dir.is_dir() {
        return Err(Error::Input(format!(
            "{} exists and is not a folder",
            dir.display()
        )));
    }
    Ok(std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok())
        .any(|e| e.file_name() != crate::io::DIR_LOCK))
}

fn not_empty(dir: &Path) -> Error {
    Error::Input(format!(
        "{} is not empty: continue it with --resume {}, or overwrite it with --force",
        dir.display(),
        dir.display()
    ))
}

/// Whether `dir` holds a finished run: `results.json`, listed in its manifest.
pub fn is_finished(dir: &Path) -> bool {
    let Ok(bytes) = std::fs::read(dir.join(MANIFEST)) else {
        return false;
    };
    let lists = serde_json::from_slice::<serde_json::Value>(&bytes)
        .ok()
        .is_some_and(|m| m.get("files").and_then(|f| f.get(RESULTS_JSON)).is_some());
    lists && dir.join(RESULTS_JSON).is_file()
}

/// The configuration of the run in `dir` (`config.toml`; keys newer than
/// the run get the values it was made with).
pub fn read_config(dir: &Path) -> Result<RunConfig> {
    let path = dir.join(CONFIG);
    if !path.is_file() {
        return Err(Error::Input(format!(
            "{} has no {CONFIG}: not an evolve output folder",
            dir.display()
        )));
    }
    RunConfig::resolve(
        Some(RunConfig::from_run_file(&path)?),
        &Overrides::default(),
    )
}

/// The configuration of the run in `dir` ([`read_config`]) and the
/// evaluation setup of its preset on the scenarios of `set`
/// ([`EvalSetup::from_cache`]: from the cache in `cache_dir`, a missing
/// scenario generated on `backend`): what a study of a run's champions
/// starts from.
pub fn eval_setup(
    dir: &Path,
    set: ScenarioSet,
    cache_dir: &Path,
    backend: &Backend,
) -> Result<(RunConfig, EvalSetup)> {
    let cfg = read_config(dir)?;
    let setup = EvalSetup::from_cache(&cfg.preset, set, cache_dir, backend)?;
    Ok((cfg, setup))
}

/// The results of the finished run in `dir`, after every file has been
/// checked against its manifest.
pub fn read_results(dir: &Path) -> Result<Results> {
    let shown = dir.display();
    if !dir.is_dir() {
        return Err(Error::Input(format!("{shown}: not a folder")));
    }
    if !dir.join(CONFIG).is_file() {
        return Err(Error::Input(format!(
            "{shown}: not a gpuevo evolve run folder (no {CONFIG})"
        )));
    }
    if !is_finished(dir) {
        return Err(Error::Input(format!(
            "{shown}: an unfinished run (no results yet): finish it with `gpuevo evolve --resume {shown}`"
        )));
    }
    verify_manifest(dir, &|_, _| false)?;
    let path = dir.join(RESULTS_JSON);
    let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
    let res: Results = serde_json::from_slice(&bytes)
        .map_err(|e| Error::format(&path, format!("not gpuevo results: {e}")))?;
    if res.format != report::RESULTS_FORMAT {
        return Err(Error::format(&path, "not gpuevo results"));
    }
    if res.version != report::RESULTS_VERSION {
        return Err(Error::format(
            &path,
            format!(
                "results version {} is not supported (expected {})",
                res.version,
                report::RESULTS_VERSION
            ),
        ));
    }
    if res.evolutions.is_empty() || res.best_evolution as usize >= res.evolutions.len() {
        return Err(Error::format(&path, "names no best evolution of its own"));
    }
    Ok(res)
}

/// The champion of the run in `dir` (the best evolution's, or evolution
/// `evolution`'s) and the preset it was evolved on. The folder's files must
/// match its manifest.
pub fn champion(dir: &Path, evolution: Option<u32>) -> Result<(Genome, Option<PresetKind>)> {
    let name = evolution.map_or(CHAMPION.to_string(), champion_file);
    let path = dir.join(&name);
    if !path.is_file() {
        return Err(Error::Input(format!(
            "{} has no {name}: pass the output folder of a finished `gpuevo evolve`{}",
            dir.display(),
            if evolution.is_some() {
                " and an evolution it ran"
            } else {
                ""
            }
        )));
    }
    verify_manifest(dir, &|_, _| false)?;
    let genome = Genome::load(&path)?;
    Ok((genome, recorded_preset(&path)))
}

/// Every evolution's champion of a finished run folder, in the order of
/// its results.
pub fn champions(dir: &Path) -> Result<Vec<(u32, Genome)>> {
    read_results(dir)?
        .evolutions
        .iter()
        .map(|e| Ok((e.evolution, champion(dir, Some(e.evolution))?.0)))
        .collect()
}

/// The preset a genome or champion file records (its `"preset"` field).
pub fn recorded_preset(path: &Path) -> Option<PresetKind> {
    let text = std::fs::read_to_string(path).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    PresetKind::from_name(v.get("preset")?.as_str()?)
}

/// Checks every file `manifest.json` lists against its recorded size and
/// CRC-32. A file that differs is an error naming it, unless
/// `accept(name, bytes)` says its content is fine anyway (e.g. a file the
/// checkpoint regenerates). A folder without a manifest passes.
pub fn verify_manifest(dir: &Path, accept: &dyn Fn(&str, &[u8]) -> bool) -> Result<()> {
    let path = dir.join(MANIFEST);
    if !path.exists() {
        return Ok(());
    }
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let doc: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::format(&path, format!("not a gpuevo manifest: {e}")))?;
    if doc.get("format").and_then(|f| f.as_str()) != Some("gpuevo-manifest") {
        return Err(Error::format(&path, "not a gpuevo manifest"));
    }
    let files = doc
        .get("files")
        .and_then(|f| f.as_object())
        .ok_or_else(|| Error::format(&path, "the manifest lists no files"))?;
    for (name, entry) in files {
        if name.contains('/') || name.contains('\\') || name.starts_with('.') {
            return Err(Error::format(&path, format!("bad file name {name:?}")));
        }
        let file = dir.join(name);
        let bytes = std::fs::read(&file).map_err(|e| Error::io(&file, e))?;
        let size = entry.get("bytes").and_then(|b| b.as_u64());
        let crc = entry.get("crc32").and_then(|c| c.as_str());
        let matches =
            size == Some(bytes.len() as u64) && crc == Some(crate::io::crc32_hex(&bytes).as_str());
        if !matches && !accept(name, &bytes) {
            return Err(Error::format(
                &file,
                format!(
                    "does not match {MANIFEST} (size or CRC-32 differ): it was edited or is corrupt"
                ),
            ));
        }
    }
    Ok(())
}

/// Writes `DIR/manifest.json`: format, version and the size and CRC-32 of
/// every other file in DIR, so any output can be checked after the fact.
pub fn write_manifest(dir: &Path) -> Result<()> {
    let mut files = serde_json::Map::new();
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n != MANIFEST && !n.starts_with('.'))
        .collect();
    names.sort();
    for n in names {
        let p = dir.join(&n);
        let bytes = std::fs::read(&p).map_err(|e| Error::io(&p, e))?;
        files.insert(
            n,
            serde_json::json!({"bytes": bytes.len(), "crc32": crate::io::crc32_hex(&bytes)}),
        );
    }
    let doc = serde_json::json!({"format": "gpuevo-manifest", "version": 1, "files": files});
    write_atomic(
        &dir.join(MANIFEST),
        serde_json::to_string_pretty(&doc)
            .expect("serialises")
            .as_bytes(),
    )
}

/// A run folder this process writes (locked while the value lives).
#[derive(Debug)]
pub struct RunDir {
    path: PathBuf,
    _lock: Lock,
}

/// How [`RunDir::resume`] continues a run (default: the run's own backend,
/// a finished run left as it is).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ResumeOptions {
    /// The backend was chosen anew (`config.toml` may then differ from the
    /// manifest).
    pub backend_given: bool,
    /// A finished run is post-evaluated and tested again instead of being
    /// [`Resumed::Finished`] (`--force`).
    pub force: bool,
}

impl ResumeOptions {
    /// The backend chosen anew, a finished run left as it is (`reproduce`,
    /// which always names its backend).
    pub fn backend_given() -> Self {
        ResumeOptions {
            backend_given: true,
            force: false,
        }
    }
}

/// What [`RunDir::resume`] found.
#[derive(Debug)]
pub enum Resumed {
    /// Continue from this state.
    Run(RunDir, Box<RunState>),
    /// A finished run: nothing to do.
    Finished,
}

fn lock(dir: &Path) -> Result<Lock> {
    crate::io::check_dir_writable(dir)?;
    let lock = crate::io::lock_dir(dir)?;
    crate::io::remove_stale_temps(dir, None);
    Ok(lock)
}

impl RunDir {
    /// A new run of `cfg` in `dir` (created): refused when `dir` holds
    /// anything unless `force`, which removes the files an earlier run wrote
    /// there (and nothing else). Writes `config.toml`.
    pub fn create(dir: &Path, cfg: &RunConfig, force: bool) -> Result<(RunDir, RunState)> {
        if !force && has_files(dir)? {
            return Err(not_empty(dir));
        }
        let lock = lock(dir)?;
        // checked again under the lock: another run may have just finished here
        if has_files(dir)? {
            if !force {
                return Err(not_empty(dir));
            }
            for e in std::fs::read_dir(dir)
                .map_err(|e| Error::io(dir, e))?
                .flatten()
            {
                let name = e.file_name().to_string_lossy().to_string();
                if is_output(&name) {
                    std::fs::remove_file(e.path()).map_err(|err| Error::io(e.path(), err))?;
                }
            }
        }
        write_atomic(&dir.join(CONFIG), cfg.to_toml().as_bytes())?;
        let d = RunDir {
            path: dir.to_path_buf(),
            _lock: lock,
        };
        Ok((d, initial_state(cfg)))
    }

    /// Continues the run in `dir`, whose configuration is `cfg`
    /// ([`read_config`], with the backend it continues on), as `opt` says.
    pub fn resume(dir: &Path, cfg: &RunConfig, opt: ResumeOptions) -> Result<Resumed> {
        let ResumeOptions {
            backend_given,
            force,
        } = opt;
        let lock = lock(dir)?;
        let state = if dir.join(CHECKPOINT).exists() {
            let mut st = checkpoint::load(dir)?;
            st.config.backend = cfg.backend;
            if st.config != *cfg {
                return Err(Error::Input(format!(
                    "{} does not match the checkpoint (was it edited?)",
                    dir.join(CONFIG).display()
                )));
            }
            let csv = report::generations_csv(&st);
            let jsonl = report::bests_jsonl(&st);
            verify_manifest(dir, &|name, bytes| match name {
                CHECKPOINT => true,
                GENERATIONS_CSV => bytes == csv.as_bytes(),
                BESTS_JSONL => bytes == jsonl.as_bytes(),
                CONFIG => backend_given,
                _ => false,
            })?;
            st
        } else {
            eprintln!(
                "no checkpoint yet in {}: starting from generation 0",
                dir.display()
            );
            initial_state(cfg)
        };
        if state.evolved() && is_finished(dir) && !force {
            eprintln!(
                "{} is a finished run: nothing to do (its results are in {RESULTS_JSON}; add --force to post-evaluate and test again)",
                dir.display()
            );
            return Ok(Resumed::Finished);
        }
        // the configuration on disk names the backend the run continues on
        write_atomic(&dir.join(CONFIG), cfg.to_toml().as_bytes())?;
        eprintln!(
            "resuming {} at generation {}",
            dir.display(),
            state.next_generation
        );
        let d = RunDir {
            path: dir.to_path_buf(),
            _lock: lock,
        };
        Ok(Resumed::Run(d, Box::new(state)))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The checkpoint and the per-generation files of `state`, then the manifest.
    pub fn save(&self, state: &RunState) -> Result<()> {
        checkpoint::save(&self.path, state)?;
        write_atomic(
            &self.path.join(GENERATIONS_CSV),
            report::generations_csv(state).as_bytes(),
        )?;
        write_atomic(
            &self.path.join(BESTS_JSONL),
            report::bests_jsonl(state).as_bytes(),
        )?;
        write_manifest(&self.path)
    }

    /// `fitness.png` of the finished evolution.
    pub fn write_fitness(&self, state: &RunState) -> Result<()> {
        report::fitness_png(&self.path.join(FITNESS_PNG), state)
    }

    /// The champions, `results.json`, `results.md`, `results.csv`, then the manifest.
    pub fn write_results(&self, state: &RunState, res: &Results) -> Result<()> {
        for r in &res.evolutions {
            let doc =
                serde_json::to_string_pretty(&report::champion_doc(state, r)?).expect("serialises");
            write_atomic(&self.path.join(champion_file(r.evolution)), doc.as_bytes())?;
        }
        let doc = serde_json::to_string_pretty(&report::champion_doc(state, res.best())?)
            .expect("serialises");
        write_atomic(&self.path.join(CHAMPION), doc.as_bytes())?;
        write_atomic(
            &self.path.join(RESULTS_JSON),
            serde_json::to_string_pretty(res)
                .expect("serialises")
                .as_bytes(),
        )?;
        write_atomic(
            &self.path.join(RESULTS_MD),
            report::table_markdown(state, &res.evolutions).as_bytes(),
        )?;
        write_atomic(
            &self.path.join(RESULTS_CSV),
            report::results_csv(&res.evolutions).as_bytes(),
        )?;
        write_manifest(&self.path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cost::RunResult;
    use crate::gpu::BackendChoice;
    use crate::protocol::evolve::EvoResult;
    use crate::protocol::report::Timing;
    use crate::protocol::state::{BestEntry, GenRow};

    fn cfg() -> RunConfig {
        RunConfig::resolve(
            None,
            &Overrides {
                generations: Some(2),
                pop: Some(6),
                runs: Some(1),
                post_runs: Some(1),
                test_runs: Some(1),
                ..Default::default()
            },
        )
        .unwrap()
    }

    /// `state` after its two generations (rows and bests made up).
    fn evolve_fake(state: &mut RunState) {
        for g in 0..2 {
            for (e, ev) in state.evolutions.iter_mut().enumerate() {
                ev.rows.push(GenRow {
                    evolution: e as u32,
                    generation: g,
                    best_cost: -1.0,
                    mean_cost: 0.0,
                    worst_cost: 1.0,
                    best_d_t: 3.0,
                    best_c_mean: 0.5,
                    best_p_passed: 1.0,
                    best_p_within_6m: 1.0,
                    best_mi_norm: 0.2,
                });
                ev.bests.push(BestEntry {
                    evolution: e as u32,
                    generation: g,
                    cost: -1.0,
                    genes: ev.population[0].clone(),
                });
            }
        }
        state.next_generation = 2;
    }

    fn results(state: &RunState) -> Results {
        let r = RunResult {
            cost: -1.0,
            d_t: 3.0,
            c_mean: 0.5,
            passed: true,
            ended: true,
            mi_norm: 0.2,
        };
        let s = crate::eval::summarize(&[r, r]);
        let e = EvoResult {
            evolution: 0,
            seed: 1,
            champion_generation: 1,
            post_cost_mean: -1.0,
            post_runs: 1,
            selection_cost_mean: None,
            restarts: Vec::new(),
            test_random: s.clone(),
            test_plume: s,
        };
        let prov = crate::provenance::Provenance::now("cpu", "test");
        Results::new(state, vec![e], "cpu", prov, Timing::default())
    }

    #[test]
    fn create_refuses_a_full_folder_and_force_removes_only_outputs() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("notes.txt"), "mine").unwrap();
        std::fs::write(dir.join(RESULTS_MD), "old").unwrap();
        let e = RunDir::create(&dir, &cfg(), false).unwrap_err().to_string();
        assert!(e.contains("is not empty") && e.contains("--resume"), "{e}");
        let (d, st) = RunDir::create(&dir, &cfg(), true).unwrap();
        assert_eq!(st.next_generation, 0);
        assert!(dir.join("notes.txt").exists(), "not a gpuevo file: kept");
        assert!(
            !dir.join(RESULTS_MD).exists(),
            "an earlier run's output: removed"
        );
        assert_eq!(read_config(&dir).unwrap(), cfg());
        // a second writer is refused while the first holds the folder
        let e = RunDir::resume(&dir, &cfg(), ResumeOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("in use by another gpuevo process"), "{e}");
        drop(d);
        assert!(matches!(
            RunDir::resume(&dir, &cfg(), ResumeOptions::default()).unwrap(),
            Resumed::Run(_, _)
        ));
    }

    #[test]
    fn resume_needs_a_run_folder_and_continues_its_checkpoint() {
        let tmp = tempfile::tempdir().unwrap();
        let e = read_config(tmp.path()).unwrap_err().to_string();
        assert!(e.contains("not an evolve output folder"), "{e}");
        let dir = tmp.path().join("run");
        let (d, mut st) = RunDir::create(&dir, &cfg(), false).unwrap();
        drop(d);
        // no checkpoint yet: from generation 0
        let Resumed::Run(d, got) = RunDir::resume(&dir, &cfg(), ResumeOptions::default()).unwrap()
        else {
            panic!("not finished")
        };
        assert_eq!(*got, st);
        evolve_fake(&mut st);
        d.save(&st).unwrap();
        drop(d);
        let Resumed::Run(d, got) = RunDir::resume(&dir, &cfg(), ResumeOptions::default()).unwrap()
        else {
            panic!("evolved but not post-evaluated: not finished")
        };
        assert_eq!(*got, st);
        drop(d);
        // another backend may continue it; any other change of config.toml is refused
        let mut gpu = cfg();
        gpu.backend = BackendChoice::Gpu;
        assert!(RunDir::resume(
            &dir,
            &gpu,
            ResumeOptions {
                backend_given: true,
                ..Default::default()
            }
        )
        .is_ok());
        let mut other = cfg();
        other.seed = 99;
        let e = RunDir::resume(&dir, &other, ResumeOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not match the checkpoint"), "{e}");
    }

    #[test]
    fn files_are_checked_against_the_manifest_and_a_lagging_table_is_accepted() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        let (d, mut st) = RunDir::create(&dir, &cfg(), false).unwrap();
        evolve_fake(&mut st);
        let mut first = st.clone();
        first.next_generation = 1;
        for ev in first.evolutions.iter_mut() {
            ev.rows.truncate(1);
            ev.bests.truncate(1);
        }
        d.save(&first).unwrap();
        // a crash after the checkpoint and the tables of the next save,
        // before its manifest: they are newer than the manifest, and the
        // checkpoint regenerates them
        checkpoint::save(&dir, &st).unwrap();
        std::fs::write(dir.join(GENERATIONS_CSV), report::generations_csv(&st)).unwrap();
        std::fs::write(dir.join(BESTS_JSONL), report::bests_jsonl(&st)).unwrap();
        drop(d);
        let Resumed::Run(d, got) = RunDir::resume(&dir, &cfg(), ResumeOptions::default()).unwrap()
        else {
            panic!("not finished")
        };
        assert_eq!(*got, st);
        drop(d);
        // an edited file the checkpoint does not regenerate is refused
        std::fs::write(dir.join(GENERATIONS_CSV), "edited").unwrap();
        let e = RunDir::resume(&dir, &cfg(), ResumeOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not match manifest.json"), "{e}");
    }

    #[test]
    fn a_finished_run_is_read_back_and_not_run_again_unless_forced() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        let (d, mut st) = RunDir::create(&dir, &cfg(), false).unwrap();
        assert!(!is_finished(&dir));
        let e = read_results(&dir).unwrap_err().to_string();
        assert!(e.contains("an unfinished run"), "{e}");
        evolve_fake(&mut st);
        d.save(&st).unwrap();
        let res = results(&st);
        d.write_results(&st, &res).unwrap();
        drop(d);
        assert!(is_finished(&dir));
        assert_eq!(read_results(&dir).unwrap(), res);
        let (g, preset) = champion(&dir, None).unwrap();
        assert_eq!(g.genes(), &st.evolutions[0].bests[1].genes[..]);
        assert_eq!(preset, Some(PresetKind::Low));
        assert_eq!(champion(&dir, Some(0)).unwrap().0, g);
        let e = champion(&dir, Some(3)).unwrap_err().to_string();
        assert!(
            e.contains("champion_e3.json") && e.contains("an evolution it ran"),
            "{e}"
        );
        assert!(matches!(
            RunDir::resume(&dir, &cfg(), ResumeOptions::default()).unwrap(),
            Resumed::Finished
        ));
        assert!(matches!(
            RunDir::resume(
                &dir,
                &cfg(),
                ResumeOptions {
                    force: true,
                    ..Default::default()
                }
            )
            .unwrap(),
            Resumed::Run(_, _)
        ));
        // an edited result is found
        let text = std::fs::read_to_string(dir.join(RESULTS_JSON)).unwrap();
        std::fs::write(
            dir.join(RESULTS_JSON),
            text.replace("\"seed\": 1", "\"seed\": 2"),
        )
        .unwrap();
        let e = read_results(&dir).unwrap_err().to_string();
        assert!(e.contains("does not match manifest.json"), "{e}");
    }
}
