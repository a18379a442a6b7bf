//! The island model: `--islands N` with migration, its flags
//! and files, resume, and islands stepped in blocks by several ranks (here
//! threads over an in-process transport; `mpirun` in the MPI tests) with
//! the results of one process, byte for byte.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Barrier, Mutex};

use gpuevo::plume::Scenario;
use gpuevo::protocol::checkpoint;
use gpuevo::protocol::evolve;
use gpuevo::protocol::islands;
use gpuevo::protocol::migration::{Topology, DEFAULT_MIGRATION};
use gpuevo::protocol::run_config::{Overrides, RunConfig};
use gpuevo::protocol::state::RunState;
use gpuevo::protocol::transport::{self, Transport};

use super::evolve::{bin, evolve, ok, read, resume, start_paused};

/// A small island run's configuration file (runs of 120 steps).
pub(crate) fn island_config(dir: &Path, name: &str, o: Overrides) -> PathBuf {
    let o = Overrides {
        preset: Some(gpuevo::config::PresetKind::Low),
        pop: o.pop.or(Some(8)),
        runs: Some(3),
        generations: o.generations.or(Some(12)),
        post_runs: Some(3),
        test_runs: Some(10),
        checkpoint_every: Some(5),
        seed: Some(42),
        ..o
    };
    let mut cfg = RunConfig::resolve(None, &o).unwrap();
    cfg.preset.plume.frames = 120;
    cfg.preset.robot.steps = 120;
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, cfg.to_toml()).unwrap();
    p
}

fn islands(n: u32, every: u32) -> Overrides {
    Overrides {
        islands: Some(n),
        migrate_every: Some(every),
        ..Default::default()
    }
}

/// The files of a finished run that must not depend on how it was run.
pub(crate) const RESULT_FILES: [&str; 7] = [
    "generations.csv",
    "best_per_generation.jsonl",
    "results.csv",
    "results.md",
    "champion.json",
    "champion_e1.json",
    "checkpoint.json",
];

/// `results.json` without what differs between two runs of the same
/// computation: wall times, the date, and the host's cores as the process
/// sees them (mpirun binds each rank to a core).
pub(crate) fn results_doc(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(&read(&dir.join("results.json"))).unwrap();
    let o = v.as_object_mut().unwrap();
    for k in ["timing_s", "date", "host_cpu"] {
        assert!(o.remove(k).is_some(), "results.json has no {k}");
    }
    v
}

pub(crate) fn same_results(a: &Path, b: &Path) {
    for f in RESULT_FILES {
        assert_eq!(
            read(&a.join(f)),
            read(&b.join(f)),
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
    assert_eq!(results_doc(a), results_doc(b));
}

#[test]
fn islands_flags_files_and_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = island_config(tmp.path(), "plain", Overrides::default());
    let out = tmp.path().join("isl");
    ok(&evolve(&cfg, &out, &cache, &["--islands", "3"]));
    let conf = read(&out.join("config.toml"));
    assert!(
        conf.contains("evolutions = 3")
            && conf.contains("[migration]\nevery = 10\nmigrants = 1\ntopology = \"ring\""),
        "{conf}"
    );
    let ck = checkpoint::load(&out).unwrap();
    assert_eq!(ck.config.migration, Some(DEFAULT_MIGRATION));
    assert_eq!(ck.evolutions.len(), 3);
    let res: serde_json::Value = serde_json::from_str(&read(&out.join("results.json"))).unwrap();
    assert_eq!(res["migration"]["topology"], "ring");
    assert_eq!(res["evolutions"].as_array().unwrap().len(), 3);
    // a run without islands writes no migration key (its files are as before)
    let plain = tmp.path().join("plain");
    ok(&evolve(&cfg, &plain, &cache, &["--generations", "2"]));
    assert!(!read(&plain.join("config.toml")).contains("migration"));
    assert!(!read(&plain.join("results.json")).contains("migration"));
    // the flags tune it, config.toml keeps it, and it is repeatable from there
    let tuned = tmp.path().join("tuned");
    ok(&evolve(
        &cfg,
        &tuned,
        &cache,
        &[
            "--islands",
            "4",
            "--migrate-every",
            "3",
            "--migrants",
            "2",
            "--topology",
            "fully-connected",
        ],
    ));
    let again = tmp.path().join("again");
    ok(&evolve(&tuned.join("config.toml"), &again, &cache, &[]));
    same_results(&tuned, &again);

    let bad = |args: &[&str], needle: &str| {
        let o = tmp.path().join("bad");
        let mut a = vec![
            "evolve",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
            "--cache",
            cache.to_str().unwrap(),
        ];
        a.extend_from_slice(args);
        let r = bin().args(&a).output().unwrap();
        super::common::assert_user_error(&r, needle);
        assert!(!o.join("config.toml").exists(), "{args:?} wrote a run");
    };
    bad(&["--migrants", "2"], "give --islands N too");
    bad(&["--topology", "ring"], "give --islands N too");
    bad(
        &["--islands", "2", "--evolutions", "2"],
        "cannot be used with",
    );
    bad(&["--islands", "0"], "--islands");
    bad(
        &["--islands", "3", "--topology", "star"],
        "invalid value 'star'",
    );
    bad(
        &["--islands", "3", "--migrate-every", "0"],
        "--migrate-every",
    );
    bad(
        &["--islands", "3", "--ga-variant", "paper-text"],
        "need the pygmo GA variant",
    );
    bad(
        &["--islands", "3", "--migrants", "4"],
        "would replace 8 of an island's 8 individuals",
    );
    // a config file's [migration] is checked as strictly
    let f = tmp.path().join("typo.toml");
    std::fs::write(
        &f,
        "[migration]\nevery = 5\nmigrants = 1\ntopology = \"ring\"\nwhen = 3\n",
    )
    .unwrap();
    let r = bin()
        .args(["evolve", "--config", f.to_str().unwrap(), "--out"])
        .arg(tmp.path().join("bad2"))
        .output()
        .unwrap();
    super::common::assert_user_error(&r, "unknown field `when`");
}

/// Islands whose migration never comes are `--evolutions` byte for byte;
/// with migration the generations before the first one are too, and the
/// islands differ from there on.
#[test]
fn islands_are_evolutions_plus_migration() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = island_config(tmp.path(), "base", Overrides::default());
    let evo = tmp.path().join("evolutions");
    ok(&evolve(&cfg, &evo, &cache, &["--evolutions", "3"]));
    let never = tmp.path().join("never");
    ok(&evolve(
        &cfg,
        &never,
        &cache,
        &["--islands", "3", "--migrate-every", "12"],
    ));
    for f in [
        "generations.csv",
        "best_per_generation.jsonl",
        "results.csv",
        "champion.json",
    ] {
        assert_eq!(read(&evo.join(f)), read(&never.join(f)), "{f}");
    }
    let mig = tmp.path().join("migrating");
    ok(&evolve(
        &cfg,
        &mig,
        &cache,
        &["--islands", "3", "--migrate-every", "4"],
    ));
    let rows = |d: &Path| -> Vec<String> {
        read(&d.join("generations.csv"))
            .lines()
            .skip(1)
            .map(String::from)
            .collect()
    };
    let (a, b) = (rows(&evo), rows(&mig));
    // 3 rows per generation: generations 0..3 come before the first migration
    assert_eq!(a[..12], b[..12]);
    assert_ne!(a[12..], b[12..], "migration changed nothing");
}

/// Killed between checkpoints (right after a migration, and before the
/// first checkpoint) and resumed, an island run equals the uninterrupted one.
#[test]
fn island_runs_resume_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = island_config(tmp.path(), "isl", islands(3, 3));
    let a = tmp.path().join("a");
    ok(&evolve(&cfg, &a, &cache, &[]));
    for g in [6u32, 2] {
        let b = tmp.path().join(format!("killed{g}"));
        let mut child = start_paused(&cfg, &b, &cache, g);
        child.kill().unwrap();
        child.wait().unwrap();
        ok(&resume(&b, &cache));
        same_results(&a, &b);
    }
}

/// A run folder written before islands (no `migration` key) still loads
/// and resumes as independent evolutions.
#[test]
fn runs_from_before_islands_load_as_independent_evolutions() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = island_config(tmp.path(), "old", Overrides::default());
    let text = read(&cfg);
    assert!(!text.contains("migration"));
    let file = RunConfig::from_run_file(&cfg).unwrap();
    let c = RunConfig::resolve(Some(file), &Overrides::default()).unwrap();
    assert_eq!(c.migration, None);
    let b = tmp.path().join("b");
    let mut child = start_paused(&cfg, &b, &cache, 7);
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(checkpoint::load(&b).unwrap().config.migration, None);
    ok(&resume(&b, &cache));
    let a = tmp.path().join("a");
    ok(&evolve(&cfg, &a, &cache, &[]));
    assert_eq!(
        read(&a.join("generations.csv")),
        read(&b.join("generations.csv"))
    );
}

/// Ranks as threads: an in-process [`Transport`] for the tests.
struct Hub {
    slots: Mutex<Vec<Vec<u8>>>,
    barrier: Barrier,
}

struct ThreadRank {
    hub: Arc<Hub>,
    rank: usize,
    size: usize,
}

impl Transport for ThreadRank {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn all_gather(&self, mine: &[u8]) -> gpuevo::Result<Vec<Vec<u8>>> {
        self.hub.slots.lock().unwrap()[self.rank] = mine.to_vec();
        self.hub.barrier.wait();
        let all = self.hub.slots.lock().unwrap().clone();
        // nobody writes the next round before everyone has read this one
        self.hub.barrier.wait();
        Ok(all)
    }
    fn broadcast(&self, bytes: Vec<u8>) -> gpuevo::Result<Vec<u8>> {
        Ok(self.all_gather(&bytes)?.swap_remove(0))
    }
}

/// A whole run (evolution, post-evaluation, test) on one rank of `t`.
fn run_rank(
    cfg: &RunConfig,
    scen: &(Vec<Scenario>, Scenario),
    t: &dyn Transport,
) -> (RunState, String) {
    let (mut ev, mut tev) = evolve::evaluators(
        cfg,
        &gpuevo::gpu::Backend::Cpu,
        scen.0.clone(),
        scen.1.clone(),
    )
    .unwrap();
    let mut ck = evolve::initial_state(cfg);
    let stop = Default::default();
    let done = evolve::run_generations_on(
        &mut ck,
        ev.as_mut(),
        &stop,
        &mut |_| Ok(()),
        &mut |_, _, _, _, _| {},
        t,
    )
    .unwrap();
    assert!(done);
    let active = islands::share(ck.evolutions.len(), t.rank(), t.size());
    let res = evolve::post_and_test_of(
        &ck,
        active,
        ev.as_mut(),
        tev.as_mut(),
        &stop,
        &mut |_, _| {},
    )
    .unwrap();
    let res = transport::gather_json(t, res).unwrap();
    (ck, serde_json::to_string(&res).unwrap())
}

/// 1, 2 and 3 ranks (threads over an in-process transport), with and
/// without CRN, every topology: the same checkpoints and results.
#[test]
fn islands_on_several_ranks_equal_one_process() {
    let tmp = tempfile::tempdir().unwrap();
    // without CRN the toroid streams come from the runs' places in the
    // batch: runs long enough to leave the area test that they are kept
    for (crn, topology, steps) in [
        (true, Topology::Ring, 120),
        (false, Topology::FullyConnected, 600),
        (true, Topology::OneWayRing, 120),
    ] {
        let o = Overrides {
            islands: Some(5),
            migrate_every: Some(3),
            migrants: Some(2),
            topology: Some(topology),
            crn: Some(crn),
            pop: Some(10),
            runs: Some(3),
            generations: Some(8),
            post_runs: Some(3),
            test_runs: Some(20),
            seed: Some(5),
            preset: Some(gpuevo::config::PresetKind::Low),
            ..Default::default()
        };
        let mut cfg = RunConfig::resolve(None, &o).unwrap();
        cfg.preset.plume.frames = steps;
        cfg.preset.robot.steps = steps;
        let p = &cfg.preset;
        let load = |s: u64| {
            gpuevo::plume::cache::load_or_generate(
                tmp.path(),
                p,
                s,
                &gpuevo::gpu::Backend::Cpu,
                |_, _| {},
            )
            .unwrap()
        };
        let scen = (
            p.train_seeds.iter().map(|&s| load(s)).collect::<Vec<_>>(),
            load(p.test_seed),
        );
        let one = run_rank(&cfg, &scen, &transport::Solo);
        for size in [2usize, 3] {
            let hub = Arc::new(Hub {
                slots: Mutex::new(vec![Vec::new(); size]),
                barrier: Barrier::new(size),
            });
            let outs: Vec<(RunState, String)> = std::thread::scope(|s| {
                let hs: Vec<_> = (0..size)
                    .map(|rank| {
                        let t = ThreadRank {
                            hub: hub.clone(),
                            rank,
                            size,
                        };
                        let (cfg, scen) = (&cfg, &scen);
                        s.spawn(move || run_rank(cfg, scen, &t))
                    })
                    .collect();
                hs.into_iter().map(|h| h.join().unwrap()).collect()
            });
            for (rank, (ck, res)) in outs.iter().enumerate() {
                assert!(
                    *ck == one.0,
                    "crn {crn}, {topology}: rank {rank} of {size} holds another state"
                );
                assert_eq!(
                    res, &one.1,
                    "crn {crn}, {topology}: results on rank {rank} of {size}"
                );
            }
        }
    }
}

#[cfg(not(feature = "mpi"))]
#[test]
fn without_the_mpi_feature_an_mpi_launch_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let r = bin()
        .args(["evolve", "--islands", "2", "--out"])
        .arg(tmp.path().join("o"))
        .env("OMPI_COMM_WORLD_SIZE", "2")
        .output()
        .unwrap();
    super::common::assert_user_error(&r, "built without MPI");
    assert!(!tmp.path().join("o").join("config.toml").exists());
}
