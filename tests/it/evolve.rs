//! `gpuevo evolve`: outputs, determinism, kill-and-resume, Ctrl-C, bad input.
//! Runs use a shortened preset (120 frames, runs of 120 steps) and a small
//! GA so that each takes a fraction of a second.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

use gpuevo::protocol::run_config::{Overrides, RunConfig};

pub(crate) fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_gpuevo"));
    c.env("GPUEVO_BACKEND", "cpu")
        .env_remove("GPUEVO_TEST_PAUSE_AT_GENERATION");
    c
}

/// A small run configuration file (runs of 120 steps).
pub(crate) fn small_config(dir: &Path, generations: usize, evolutions: u32) -> PathBuf {
    config_with(dir, generations, evolutions, 8, 120)
}

pub(crate) fn config_with(
    dir: &Path,
    generations: usize,
    evolutions: u32,
    pop: usize,
    steps: u32,
) -> PathBuf {
    config_ga(
        dir,
        generations,
        evolutions,
        pop,
        steps,
        Overrides::default(),
    )
}

/// Like [`config_with`], with the GA variant, selection and CRN of `ga`.
pub(crate) fn config_ga(
    dir: &Path,
    generations: usize,
    evolutions: u32,
    pop: usize,
    steps: u32,
    ga: Overrides,
) -> PathBuf {
    let o = Overrides {
        crn: ga.crn,
        variant: ga.variant,
        selection: ga.selection,
        preset: Some(gpuevo::config::PresetKind::Low),
        pop: Some(pop),
        lambda: Some(3),
        runs: Some(3),
        generations: Some(generations),
        evolutions: Some(evolutions),
        post_runs: Some(3),
        test_runs: Some(10),
        checkpoint_every: Some(5),
        seed: Some(42),
        ..Default::default()
    };
    let mut cfg = RunConfig::resolve(None, &o).unwrap();
    cfg.preset.plume.frames = steps;
    cfg.preset.robot.steps = steps;
    let p = dir.join(format!(
        "small-{generations}-{evolutions}-{pop}-{steps}-{:?}-{:?}.toml",
        ga.variant, ga.crn
    ));
    std::fs::write(&p, cfg.to_toml()).unwrap();
    p
}

/// `gpuevo evolve --config CFG --out OUT --cache CACHE`, not yet run.
pub(crate) fn evolve_command(cfg: &Path, out: &Path, cache: &Path) -> std::process::Command {
    let mut c = bin();
    c.args([
        "evolve",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ]);
    c
}

pub(crate) fn evolve(cfg: &Path, out: &Path, cache: &Path, extra: &[&str]) -> Output {
    let mut c = evolve_command(cfg, out, cache);
    c.args(extra);
    c.output().unwrap()
}

pub(crate) fn resume(out: &Path, cache: &Path) -> Output {
    bin()
        .args([
            "evolve",
            "--resume",
            out.to_str().unwrap(),
            "--cache",
            cache.to_str().unwrap(),
        ])
        .output()
        .unwrap()
}

pub(crate) fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Starts a run that pauses at generation `g` and returns once it has.
pub(crate) fn start_paused(cfg: &Path, out: &Path, cache: &Path, g: u32) -> Child {
    spawn_paused(evolve_command(cfg, out, cache), g)
}

/// Spawns `c` with the test pause hook at generation `g` and returns once
/// its stderr says it paused (stderr is drained from then on).
pub(crate) fn spawn_paused(mut c: std::process::Command, g: u32) -> Child {
    let mut child = c
        .env("GPUEVO_TEST_PAUSE_AT_GENERATION", g.to_string())
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let err = child.stderr.take().unwrap();
    let mut lines = BufReader::new(err).lines();
    loop {
        let line = lines.next().expect("child exited before pausing").unwrap();
        if line.contains(&format!("paused at generation {g}")) {
            break;
        }
    }
    // keep draining stderr so the child never blocks on a full pipe
    std::thread::spawn(move || for _ in lines {});
    child
}

pub(crate) fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn outputs_and_kill_resume_give_identical_results() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = small_config(tmp.path(), 24, 1);
    let a = tmp.path().join("a");
    ok(&evolve(&cfg, &a, &cache, &[]));
    for f in [
        "config.toml",
        "generations.csv",
        "best_per_generation.jsonl",
        "champion.json",
        "results.json",
        "results.md",
        "fitness.png",
        "checkpoint.json",
    ] {
        assert!(a.join(f).is_file(), "missing {f}");
    }
    let csv = read(&a.join("generations.csv"));
    assert_eq!(csv.lines().count(), 25, "header + 24 generations");
    assert!(csv.starts_with("evolution,generation,best_cost,mean_cost,worst_cost,best_d_T"));
    assert_eq!(
        read(&a.join("best_per_generation.jsonl")).lines().count(),
        24
    );
    let champ =
        gpuevo::ctrnn::Genome::load(&a.join("champion.json")).expect("champion loads as a genome");
    assert_eq!(champ.genes().len(), 204);
    let res: serde_json::Value = serde_json::from_str(&read(&a.join("results.json"))).unwrap();
    assert_eq!(res["evolutions"][0]["test_random"]["runs"], 10);
    assert!(read(&a.join("results.md")).contains("| evolution | champion gen | C mean |"));
    // the run is repeatable from its own config.toml
    let a2 = tmp.path().join("a2");
    ok(&evolve(&a.join("config.toml"), &a2, &cache, &[]));
    assert_eq!(
        read(&a2.join("champion.json")),
        read(&a.join("champion.json"))
    );

    // SIGKILL between checkpoints (after generation 10's checkpoint, at 12),
    // and before the first checkpoint (at 3), then resume.
    for g in [12u32, 3] {
        let b = tmp.path().join(format!("killed{g}"));
        let mut child = start_paused(&cfg, &b, &cache, g);
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        assert!(!b.join("champion.json").exists());
        let out = resume(&b, &cache);
        ok(&out);
        assert_eq!(
            read(&b.join("generations.csv")),
            csv,
            "generations.csv differs after kill at {g} and resume"
        );
        assert_eq!(
            read(&b.join("champion.json")),
            read(&a.join("champion.json")),
            "champion differs after kill at {g}"
        );
    }

    // Ctrl-C (SIGINT): checkpoint, exit 130, and the resume matches too.
    let c = tmp.path().join("interrupted");
    let child = start_paused(&cfg, &c, &cache, 7);
    let st = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130));
    let ck = gpuevo::protocol::checkpoint::load(&c).unwrap();
    assert_eq!(
        ck.next_generation, 8,
        "the interrupted generation is completed and checkpointed"
    );
    ok(&resume(&c, &cache));
    assert_eq!(read(&c.join("generations.csv")), csv);
    assert_eq!(
        read(&c.join("champion.json")),
        read(&a.join("champion.json"))
    );

    // A corrupt checkpoint is detected.
    let mut bytes = std::fs::read(c.join("checkpoint.json")).unwrap();
    let n = bytes.len();
    bytes[n - 20] ^= 0x21;
    std::fs::write(c.join("checkpoint.json"), bytes).unwrap();
    let out = resume(&c, &cache);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("checksum mismatch"));
}

#[test]
fn batched_evolutions_equal_separate_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = small_config(tmp.path(), 12, 2);
    let both = tmp.path().join("both");
    ok(&evolve(&cfg, &both, &cache, &[]));
    // evolution 1 of the batch is seed 43 run alone
    let single = tmp.path().join("single");
    ok(&evolve(
        &cfg,
        &single,
        &cache,
        &["--evolutions", "1", "--seed", "43"],
    ));
    let rows_b: Vec<String> = read(&both.join("generations.csv"))
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("1,"))
        .map(|l| l[2..].to_string())
        .collect();
    let rows_s: Vec<String> = read(&single.join("generations.csv"))
        .lines()
        .skip(1)
        .map(|l| l[2..].to_string())
        .collect();
    assert_eq!(rows_b.len(), 12);
    assert_eq!(
        rows_b, rows_s,
        "an evolution must not depend on the others in its batch"
    );
    let c1: serde_json::Value =
        serde_json::from_str(&read(&both.join("champion_e1.json"))).unwrap();
    let c0: serde_json::Value =
        serde_json::from_str(&read(&single.join("champion_e0.json"))).unwrap();
    assert_eq!(c1["genes"], c0["genes"]);
}

/// The pygmo variant under CRN (its best ever lives in the checkpoint):
/// killed and resumed, it reproduces the uninterrupted run; batched
/// evolutions equal separate ones.
#[test]
fn pygmo_crn_kill_resume_and_batching_are_identical() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let ga = Overrides {
        variant: Some(gpuevo::ga::Variant::Pygmo),
        crn: Some(true),
        ..Default::default()
    };
    let cfg = config_ga(tmp.path(), 14, 2, 8, 120, ga);
    let a = tmp.path().join("a");
    ok(&evolve(&cfg, &a, &cache, &[]));
    let conf = read(&a.join("config.toml"));
    assert!(
        conf.contains("variant = \"pygmo\"") && conf.contains("crn = true"),
        "{conf}"
    );
    let csv = read(&a.join("generations.csv"));
    assert_eq!(csv.lines().count(), 1 + 2 * 14);
    for g in [7u32, 3] {
        let b = tmp.path().join(format!("killed{g}"));
        let mut child = start_paused(&cfg, &b, &cache, g);
        child.kill().unwrap();
        child.wait().unwrap();
        ok(&resume(&b, &cache));
        for f in [
            "generations.csv",
            "best_per_generation.jsonl",
            "champion.json",
            "champion_e1.json",
        ] {
            assert_eq!(
                read(&b.join(f)),
                read(&a.join(f)),
                "{f} differs after kill at {g}"
            );
        }
    }
    let single = tmp.path().join("single");
    ok(&evolve(
        &cfg,
        &single,
        &cache,
        &["--evolutions", "1", "--seed", "43"],
    ));
    let rows_b: Vec<String> = csv
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("1,"))
        .map(|l| l[2..].to_string())
        .collect();
    let rows_s: Vec<String> = read(&single.join("generations.csv"))
        .lines()
        .skip(1)
        .map(|l| l[2..].to_string())
        .collect();
    assert_eq!(rows_b, rows_s);
}

/// A short evolution (runs of 300 s, so robots can reach the source)
/// lowers the population's mean cost.
#[test]
fn evolution_improves_the_cost() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = config_with(tmp.path(), 30, 1, 20, 600);
    let out = tmp.path().join("run");
    ok(&evolve(&cfg, &out, &cache, &["--runs", "6"]));
    let rows: Vec<(u32, f64, f64)> = read(&out.join("generations.csv"))
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[1].parse().unwrap(),
                f[2].parse().unwrap(),
                f[3].parse().unwrap(),
            )
        })
        .collect();
    let avg = |lo: u32, hi: u32, col: usize| {
        let v: Vec<f64> = rows
            .iter()
            .filter(|r| (lo..hi).contains(&r.0))
            .map(|r| if col == 1 { r.1 } else { r.2 })
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (m0, m1) = (avg(0, 5, 2), avg(25, 30, 2));
    let (b0, b1) = (avg(0, 5, 1), avg(25, 30, 1));
    eprintln!(
        "mean population cost: generations 0-4 {m0:.2}, 25-29 {m1:.2}; best: {b0:.2} -> {b1:.2}"
    );
    assert!(
        m1 < m0 - 3.0,
        "evolution did not improve the mean cost: {m0} -> {m1}"
    );
}

#[test]
fn bad_input_exits_2_and_overwrites_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let out = tmp.path().join("o");
    let o = out.to_str().unwrap();
    let c = cache.to_str().unwrap();
    let check = |args: &[&str], needle: &str| {
        let mut a = vec!["evolve", "--out", o, "--cache", c];
        a.extend_from_slice(args);
        let r = bin().args(&a).output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr).to_string();
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            err.to_lowercase().contains(&needle.to_lowercase()),
            "{args:?}: '{needle}' not in {err}"
        );
    };
    check(&["--pop", "1"], "at least 2");
    check(&["--pop", "4", "--lambda", "5"], "lambda");
    check(&["--runs", "0"], "runs must be at least 1");
    check(&["--generations", "0"], "generations must be at least 1");
    check(&["--preset", "medium"], "invalid value");
    check(&["--pop", "-3"], "'-3'");
    let bad = tmp.path().join("bad.toml");
    std::fs::write(&bad, "[ga]\nmutation_rate = nan\n").unwrap();
    check(&["--config", bad.to_str().unwrap()], "mutation_rate");
    std::fs::write(&bad, "[ga]\ncrossover_rate = 1.5\n").unwrap();
    check(&["--config", bad.to_str().unwrap()], "crossover_rate");
    check(&["--ga-variant", "pygmo-2"], "invalid value 'pygmo-2'");
    check(&["--selection", "best30"], "invalid value 'best30'");
    std::fs::write(&bad, "[ga]\nvariant = \"sga\"\n").unwrap();
    check(
        &["--config", bad.to_str().unwrap()],
        "unknown variant `sga`",
    );
    std::fs::write(&bad, "crn = \"yes\"\n").unwrap();
    check(&["--config", bad.to_str().unwrap()], "crn");
    std::fs::write(&bad, "popsize = 3\n").unwrap();
    check(&["--config", bad.to_str().unwrap()], "unknown field");
    // an existing non-empty folder is not touched
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "precious").unwrap();
    check(&[], "--resume");
    assert_eq!(read(&out.join("keep.txt")), "precious");
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);
    let r = bin()
        .args([
            "evolve",
            "--resume",
            tmp.path().join("nothing").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
}

/// Off a terminal (here: a pipe) evolve prints plain progress lines: at
/// least every few seconds and after the last generation.
#[test]
fn off_a_terminal_progress_is_plain_lines() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = small_config(tmp.path(), 6, 2);
    let o = evolve(
        &cfg,
        &tmp.path().join("run"),
        &tmp.path().join("cache"),
        &[],
    );
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.lines()
            .any(|l| l.starts_with("generation 6/6: best so far") && l.contains("(2 evolutions)")),
        "{err}"
    );
}

/// Off a terminal a longer run prints a progress line at least every 5 s.
#[test]
fn off_a_terminal_a_line_at_least_every_five_seconds() {
    use std::io::{BufRead, BufReader};
    let tmp = tempfile::tempdir().unwrap();
    // ~7 s of generations of runs of 600 steps
    let cfg = config_with(tmp.path(), 100_000, 1, 30, 600);
    // one thread: the lines' cadence is the reporter's, not the cores', and
    // the other core runs the other tests meanwhile
    let mut child = bin()
        .args([
            "evolve",
            "--threads",
            "1",
            "--config",
            cfg.to_str().unwrap(),
        ])
        .args(["--out", tmp.path().join("run").to_str().unwrap()])
        .args(["--cache", tmp.path().join("cache").to_str().unwrap()])
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    // time the lines from the first progress line on: the scenarios are
    // generated after the "output:" line, and how long that takes depends
    // on the machine's load, not on the progress reporting
    loop {
        let l = lines.next().unwrap().unwrap();
        if l.starts_with("generation ") {
            break;
        }
    }
    let t0 = std::time::Instant::now();
    let mut last: Option<std::time::Instant> = Some(t0);
    let mut gaps = Vec::new();
    while t0.elapsed().as_secs_f64() < 14.0 {
        let l = lines.next().unwrap().unwrap();
        if l.starts_with("generation ") {
            if let Some(t) = last {
                gaps.push(t.elapsed().as_secs_f64());
            }
            last = Some(std::time::Instant::now());
        }
    }
    child.kill().unwrap();
    let _ = child.wait();
    assert!(
        gaps.len() >= 2,
        "progress lines in 14 s: {}",
        gaps.len() + 1
    );
    for g in &gaps {
        assert!(*g <= 5.0, "{g:.2} s between two progress lines: {gaps:?}");
    }
}

/// Re-ranking: `--post-rerank 0` is the paper's rule (no selection cost),
/// `--post-rerank 1` re-runs the paper's champion only (the same champion,
/// now with its cost on fresh runs), and a larger K picks among the K best
/// post-evaluated candidates (never one with a lower post-evaluation cost
/// than the paper's champion, which has the lowest). A run folder whose
/// config.toml predates the option resumes with the paper's rule.
#[test]
fn post_rerank_picks_among_the_best_post_evaluated() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = small_config(tmp.path(), 6, 2);
    let results = |name: &str, extra: &[&str]| -> serde_json::Value {
        let out = tmp.path().join(name);
        ok(&evolve(&cfg, &out, &cache, extra));
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap()
    };
    let paper = results("k0", &["--post-rerank", "0"]);
    let one = results("k1", &["--post-rerank", "1", "--post-rerank-runs", "9"]);
    let four = results("k4", &["--post-rerank", "4", "--post-rerank-runs", "9"]);
    let cfg_text = std::fs::read_to_string(tmp.path().join("k4/config.toml")).unwrap();
    assert!(cfg_text.contains("post_rerank = 4") && cfg_text.contains("post_rerank_runs = 9"));
    for e in 0..2 {
        let (p, o, f) = (
            &paper["evolutions"][e],
            &one["evolutions"][e],
            &four["evolutions"][e],
        );
        assert!(p.get("selection_cost_mean").is_none(), "{p}");
        assert_eq!(o["champion_generation"], p["champion_generation"]);
        assert_eq!(o["post_cost_mean"], p["post_cost_mean"]);
        assert!(o["selection_cost_mean"].as_f64().unwrap().is_finite());
        assert!(f["post_cost_mean"].as_f64().unwrap() >= p["post_cost_mean"].as_f64().unwrap());
        assert!(f["selection_cost_mean"].as_f64().unwrap().is_finite());
    }
    // a config.toml written before the option: the paper's rule on resume
    let out = tmp.path().join("k4");
    let text = cfg_text
        .lines()
        .filter(|l| !l.starts_with("post_rerank"))
        .collect::<Vec<_>>()
        .join("\n");
    let legacy = tmp.path().join("legacy.toml");
    std::fs::write(&legacy, &text).unwrap();
    let c = RunConfig::from_run_file(&legacy).unwrap();
    assert_eq!(c.post_rerank, Some(0));
    let c = RunConfig::from_file(&legacy).unwrap();
    assert_eq!(
        c.post_rerank, None,
        "a --config file without it takes the default"
    );
    let resolved = RunConfig::resolve(Some(c), &Overrides::default()).unwrap();
    assert_eq!(resolved.post_rerank, 10);
    assert!(out.join("results.json").exists());
}

/// `--restart-stalled`: an evolution whose best never ends within 6 m in
/// the check's runs (runs of 60 s from the random box never do) restarts
/// from a fresh population after every G generations up to half of the run, as
/// results.json and the checkpoint record; the first G generations are
/// those of the run without restarts, and a run killed after a restart
/// resumes to the same files.
#[test]
fn stalled_evolutions_restart_and_resume_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = config_with(tmp.path(), 12, 2, 8, 120);
    let plain = tmp.path().join("plain");
    ok(&evolve(&cfg, &plain, &cache, &[]));
    let flags = ["--restart-stalled", "3", "--restart-runs", "12"];
    let a = tmp.path().join("a");
    ok(&evolve(&cfg, &a, &cache, &flags));
    let res: serde_json::Value = serde_json::from_str(&read(&a.join("results.json"))).unwrap();
    for e in res["evolutions"].as_array().unwrap() {
        let r: Vec<u64> = e["restarts"]
            .as_array()
            .expect("restarts recorded")
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        assert_eq!(r, vec![2, 5], "checks after generations 3 and 6 of 12: {e}");
    }
    let conf = read(&a.join("config.toml"));
    assert!(
        conf.contains("restart_every = 3") && conf.contains("restart_runs = 12"),
        "{conf}"
    );
    // before the first restart: the plain run's generations
    let rows = |d: &Path| -> Vec<String> {
        read(&d.join("generations.csv"))
            .lines()
            .map(String::from)
            .collect()
    };
    let (rp, ra) = (rows(&plain), rows(&a));
    assert_eq!(rp[..1 + 2 * 3], ra[..1 + 2 * 3]);
    assert_ne!(rp, ra, "the restarts change the later generations");
    let b = tmp.path().join("b");
    let mut c = evolve_command(&cfg, &b, &cache);
    c.args(flags);
    let mut child = spawn_paused(c, 7);
    child.kill().unwrap();
    child.wait().unwrap();
    ok(&resume(&b, &cache));
    for f in [
        "generations.csv",
        "best_per_generation.jsonl",
        "champion.json",
    ] {
        assert_eq!(
            read(&b.join(f)),
            read(&a.join(f)),
            "{f} differs after the resume"
        );
    }
    // a rule that would never check is refused
    let bad = evolve(
        &cfg,
        &tmp.path().join("bad"),
        &cache,
        &["--restart-stalled", "7"],
    );
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("half of the run"), "{err}");
}
