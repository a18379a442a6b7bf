//! The binary: main commands work, bad input gives a clear message and exit
//! code 2 without a panic.

use crate::common::{assert_user_error, gpuevo};

#[test]
fn generate_stats_render_roundtrip() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.scn");
    let fs = f.to_str().unwrap();
    let out = gpuevo(&[
        "plume", "generate", "--preset", "high", "--seed", "5", "--frames", "30", "--out", fs,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = gpuevo(&["plume", "stats", fs, "--threshold", "20", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["frames"], 30);
    assert_eq!(v["nx"], 160);
    assert_eq!(v["cell_m"], 0.5);
    assert_eq!(v["threshold"], 20);
    let sf = v["sensed_fraction"].as_f64().unwrap();
    assert!(sf > 0.0 && sf < 0.2, "{sf}");
    assert!(v["mean_wind"][0].as_f64().unwrap() > 0.3);
    let png = dir.path().join("f.png");
    let out = gpuevo(&[
        "plume",
        "render",
        fs,
        "--out",
        png.to_str().unwrap(),
        "--frame",
        "29",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    let gif = dir.path().join("a.gif");
    let out = gpuevo(&[
        "plume",
        "render",
        fs,
        "--out",
        gif.to_str().unwrap(),
        "--gif",
        "--every",
        "5",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(&std::fs::read(&gif).unwrap()[..6], b"GIF89a");
}

#[test]
fn bad_input_exits_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.scn");
    let fs = f.to_str().unwrap();
    assert_user_error(
        &gpuevo(&["plume", "generate", "--preset", "medium", "--out", fs]),
        "invalid value 'medium'",
    );
    assert_user_error(
        &gpuevo(&["plume", "generate", "--seed", "-3", "--out", fs]),
        "-3",
    );
    assert_user_error(
        &gpuevo(&["plume", "generate", "--seed", "abc", "--out", fs]),
        "invalid value",
    );
    assert_user_error(
        &gpuevo(&[
            "plume",
            "generate",
            "--out",
            "/nonexistent-gpuevo-dir/x.scn",
            "--frames",
            "5",
        ]),
        "does not exist",
    );
    let out = gpuevo(&["plume", "generate", "--frames", "10", "--out", fs]);
    assert!(out.status.success());
    assert_user_error(
        &gpuevo(&[
            "plume",
            "render",
            fs,
            "--out",
            "/tmp/x.png",
            "--frame",
            "10",
        ]),
        "out of range",
    );
    assert_user_error(
        &gpuevo(&["plume", "stats", "/nonexistent-gpuevo.scn"]),
        "no such file",
    );
    let junk = dir.path().join("junk.scn");
    std::fs::write(&junk, b"definitely not a scenario").unwrap();
    assert_user_error(
        &gpuevo(&["plume", "stats", junk.to_str().unwrap()]),
        "not a gpuevo scenario",
    );
    let bad_cfg = dir.path().join("bad.toml");
    std::fs::write(&bad_cfg, "name = 3").unwrap();
    assert_user_error(
        &gpuevo(&[
            "plume",
            "generate",
            "--config",
            bad_cfg.to_str().unwrap(),
            "--out",
            fs,
        ]),
        "invalid configuration",
    );
    assert_user_error(
        &gpuevo(&["plume", "generate", "--backend", "tpu", "--out", fs]),
        "invalid value",
    );
}

/// A genome file with all genes at `v` (inv_tau clamped to its bounds).
fn genome_file(dir: &std::path::Path, v: f32) -> std::path::PathBuf {
    let genes: Vec<f32> = (0..gpuevo::ctrnn::N_GENES)
        .map(|g| {
            let (lo, hi) = gpuevo::ctrnn::bounds(g);
            v.clamp(lo, hi)
        })
        .collect();
    let p = dir.join("g.json");
    let doc = gpuevo::ctrnn::Genome::new(genes)
        .unwrap()
        .to_json(serde_json::json!({"note": "test"}));
    std::fs::write(&p, doc.to_string()).unwrap();
    p
}

#[test]
fn eval_prints_json_and_rejects_bad_genomes() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let cfg = dir.path().join("short.toml");
    // a short preset keeps the test fast: 200 frames, runs of 200 steps
    let mut p = gpuevo::config::Preset::builtin(gpuevo::config::PresetKind::High).unwrap();
    p.plume.frames = 200;
    p.robot.steps = 200;
    std::fs::write(&cfg, p.to_toml()).unwrap();
    let g = genome_file(dir.path(), 0.3);
    let args = [
        "eval",
        g.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--runs",
        "40",
        "--start",
        "plume",
    ];
    let mut a: Vec<&str> = args.to_vec();
    a.extend(["--cache", cache.to_str().unwrap(), "--json"]);
    let out = gpuevo(&a);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in [
        "cost_mean",
        "d_T_mean",
        "d_T_std",
        "p_within_6m",
        "mi_norm_mean",
        "runs",
    ] {
        assert!(v.get(k).is_some(), "missing key {k} in {v}");
    }
    assert_eq!(v["runs"], 40);
    let d = v["d_T_mean"].as_f64().unwrap();
    assert!(d > 0.0 && d < 200.0, "{d}");
    // the same command again reads the cached scenario and gives the same
    // numbers (all but the provenance's date); --save-runs writes every run
    let runs_csv = dir.path().join("runs.csv");
    let mut b = a.clone();
    b.extend(["--save-runs", runs_csv.to_str().unwrap()]);
    let again = gpuevo(&b);
    let mut w: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    let mut v0 = v.clone();
    v0["date"] = "".into();
    w["date"] = "".into();
    assert_eq!(v0, w);
    let csv = std::fs::read_to_string(&runs_csv).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "strategy,scenario,start_x,start_y,start_psi,d_T,c_mean,passed,ended,mi_norm,cost"
    );
    assert_eq!(lines.len(), 41, "a header and one line per run");
    let d_mean: f64 = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(5).unwrap().parse::<f64>().unwrap())
        .sum::<f64>()
        / 40.0;
    assert!(
        (d_mean - d).abs() < 1e-9,
        "the rows are the runs the summary averages"
    );
    for l in &lines[1..] {
        let x: f64 = l.split(',').nth(2).unwrap().parse().unwrap();
        assert!((40.0..=60.0).contains(&x), "plume starts: {l}");
    }

    let bad = dir.path().join("bad.json");
    std::fs::write(
        &bad,
        r#"{"format":"gpuevo-genome","version":1,"genes":[1,2,3]}"#,
    )
    .unwrap();
    assert_user_error(&gpuevo(&["eval", bad.to_str().unwrap()]), "204 genes");
    let mut genes = vec![serde_json::json!(0.0); 204];
    genes[5] = serde_json::json!(7.5);
    std::fs::write(
        &bad,
        serde_json::json!({"format":"gpuevo-genome","version":1,"genes":genes}).to_string(),
    )
    .unwrap();
    assert_user_error(
        &gpuevo(&["eval", bad.to_str().unwrap()]),
        "outside its bounds",
    );
    std::fs::write(&bad, "{\"format\": \"gpuevo-genome\", \"genes\": [").unwrap();
    assert_user_error(&gpuevo(&["eval", bad.to_str().unwrap()]), "malformed JSON");
    assert_user_error(
        &gpuevo(&["eval", "/nonexistent-genome.json"]),
        "no such file",
    );
    assert_user_error(
        &gpuevo(&["eval", g.to_str().unwrap(), "--preset", "medium"]),
        "possible values: low, high",
    );
    assert_user_error(
        &gpuevo(&["eval", g.to_str().unwrap(), "--runs", "0"]),
        "--runs",
    );
}

/// `gpuevo ... | head -1`: a closed stdout ends the command quietly, exit 0.
#[test]
fn broken_pipe_ends_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.scn");
    let fs = f.to_str().unwrap();
    assert!(gpuevo(&["plume", "generate", "--frames", "4", "--out", fs])
        .status
        .success());
    for args in [
        &["plume", "stats", fs][..],
        &["plume", "stats", fs, "--json"][..],
    ] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_gpuevo"))
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader is gone before anything is written
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// Results files carry their provenance.
#[test]
fn results_carry_provenance() {
    let p = gpuevo::provenance::Provenance::now("cpu", "cpu (native)");
    let v = serde_json::to_value(&p).unwrap();
    for k in [
        "gpuevo_version",
        "commit",
        "date",
        "backend_used",
        "adapter",
        "host_cpu",
    ] {
        assert!(
            v.get(k)
                .is_some_and(|x| x.as_str().is_some_and(|s| !s.is_empty())),
            "{k}"
        );
    }
    assert_eq!(v["gpuevo_version"], env!("CARGO_PKG_VERSION"));
}

/// The run folder is the unit of work: `compare --run <a high run>` uses the
/// high preset without `--preset`; an explicit other preset gets a note.
#[test]
fn compare_reads_the_preset_of_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    std::fs::create_dir(&run).unwrap();
    let g = gpuevo::ctrnn::Genome::random(5, 0);
    std::fs::write(
        run.join("champion.json"),
        g.to_json(serde_json::json!({"preset": "high"})).to_string(),
    )
    .unwrap();
    let moth = dir.path().join("moth.json");
    crate::common::write_moth_file(&moth, "high");
    let cache = dir.path().join("cache");
    let base = [
        "compare",
        "--run",
        run.to_str().unwrap(),
        "--moth",
        moth.to_str().unwrap(),
        "--runs",
        "5",
        "--json",
        "--cache",
        cache.to_str().unwrap(),
    ];
    let out = gpuevo(&base);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["preset"], "high");
    assert!(v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .any(|r| r["strategy"] == "fsm-high"));
    let mut low = base.to_vec();
    low.extend(["--preset", "low"]);
    let out = gpuevo(&low);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("note: this was made on preset high"));
}

/// One config schema: a preset file works for `evolve --config`, and a
/// run's config.toml works where a preset file is asked for.
#[test]
fn config_accepts_preset_files_and_run_configs() {
    let dir = tempfile::tempdir().unwrap();
    let preset_file = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/high.toml");
    let f = gpuevo::protocol::run_config::RunConfig::from_file(std::path::Path::new(preset_file))
        .unwrap();
    let c = gpuevo::protocol::run_config::RunConfig::resolve(Some(f), &Default::default()).unwrap();
    assert_eq!((c.preset.name.as_str(), c.preset.c_thr), ("high", 20));
    // a run's config.toml as the preset of another command
    let run_cfg = dir.path().join("config.toml");
    std::fs::write(&run_cfg, c.to_toml()).unwrap();
    let p = gpuevo::protocol::run_config::preset_from_file(&run_cfg).unwrap();
    assert_eq!(p, c.preset);
    let out = gpuevo(&[
        "plume",
        "generate",
        "--config",
        run_cfg.to_str().unwrap(),
        "--frames",
        "3",
        "--out",
        dir.path().join("s.scn").to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let st = gpuevo(&[
        "plume",
        "stats",
        dir.path().join("s.scn").to_str().unwrap(),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    assert_eq!(
        v["threshold"], 20,
        "stats default to the scenario preset's C_thr: {v}"
    );
}

/// Every preset file in configs/, read as `--config` reads it (laid over the
/// built-in preset it names), is the compiled-in preset of its name and
/// model: a filaments file that did not name its model would silently run
/// the field model with the filaments' parameters.
#[test]
fn every_shipped_preset_file_reads_as_its_built_in_twin() {
    use gpuevo::config::{PlumeModelKind, Preset, PresetKind};
    use gpuevo::protocol::run_config::preset_from_file;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut seen = 0;
    for (file, kind, model) in [
        ("low.toml", PresetKind::Low, PlumeModelKind::Field),
        ("high.toml", PresetKind::High, PlumeModelKind::Field),
        (
            "low-filaments.toml",
            PresetKind::Low,
            PlumeModelKind::Filaments,
        ),
        (
            "high-filaments.toml",
            PresetKind::High,
            PlumeModelKind::Filaments,
        ),
    ] {
        let p = preset_from_file(&dir.join(file)).unwrap();
        assert_eq!(p.plume.model, model, "{file}");
        assert_eq!(
            p,
            Preset::builtin_with_model(kind, model).unwrap(),
            "{file}"
        );
        seen += 1;
    }
    let all = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(
        seen, all,
        "a preset file in configs/ that this test does not read"
    );
    // a file that names only the preset and the model gets that model's
    // built-in parameters (not the field table of the default preset)
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("mine.toml");
    std::fs::write(&f, "name = \"high\"\n[plume]\nmodel = \"filaments\"\n").unwrap();
    assert_eq!(
        preset_from_file(&f).unwrap(),
        Preset::builtin_with_model(PresetKind::High, PlumeModelKind::Filaments).unwrap()
    );
    // a filament-only parameter without a model name means filaments (files
    // written before the field model, or a run's config.toml that left the
    // filament model's name out)
    std::fs::write(&f, "name = \"low\"\n[plume]\nfilaments_per_puff = 31\n").unwrap();
    let mut want = Preset::builtin_with_model(PresetKind::Low, PlumeModelKind::Filaments).unwrap();
    want.plume.filaments_per_puff = 31;
    assert_eq!(preset_from_file(&f).unwrap(), want);
    // a run's config.toml names its model, filaments included
    let text = toml::to_string(
        &gpuevo::protocol::run_config::RunConfig::resolve(None, &Default::default())
            .map(|mut c| {
                c.preset = want.clone();
                c
            })
            .unwrap(),
    )
    .unwrap();
    assert!(text.contains("model = \"filaments\""), "{text}");
}

/// A preset file with only a name and scenario seeds (every other value
/// from the built-in preset it names) works with every `--config`: the
/// preset-file commands and `evolve`; a file that mixes run keys with
/// preset keys is refused with both named.
#[test]
fn a_preset_file_with_only_a_name_and_seeds_works_with_every_config() {
    use gpuevo::protocol::run_config::{preset_from_file, RunConfig};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = d.join("mine.toml");
    std::fs::write(
        &file,
        "name = \"low\"\ntrain_seeds = [911, 912, 913]\ntest_seed = 914\n",
    )
    .unwrap();
    let low = gpuevo::config::Preset::builtin(gpuevo::config::PresetKind::Low).unwrap();
    let p = preset_from_file(&file).unwrap();
    assert_eq!((p.train_seeds, p.test_seed), ([911, 912, 913], 914));
    assert_eq!(
        (&p.plume, &p.robot, p.c_thr),
        (&low.plume, &low.robot, low.c_thr)
    );
    let c = RunConfig::resolve(
        Some(RunConfig::from_file(&file).unwrap()),
        &Default::default(),
    )
    .unwrap();
    assert_eq!(c.preset, p);
    let f = file.to_str().unwrap();
    let cache = d.join("cache");
    let cache = cache.to_str().unwrap();
    let genome = d.join("g.json");
    std::fs::write(
        &genome,
        gpuevo::ctrnn::Genome::random(3, 0)
            .to_json(serde_json::json!({}))
            .to_string(),
    )
    .unwrap();
    let g = genome.to_str().unwrap();
    let out = |name: &str| d.join(name).to_str().unwrap().to_string();
    let (scn, moth, fsm, run) = (out("s.scn"), out("m.json"), out("f.json"), out("run"));
    let small = ["--generations", "1", "--runs", "1", "--post-runs", "1"];
    let commands: Vec<Vec<&str>> = vec![
        vec![
            "plume", "generate", "--config", f, "--frames", "4", "--out", &scn,
        ],
        vec!["eval", g, "--config", f, "--runs", "2", "--cache", cache],
        vec![
            "moth", "eval", "--config", f, "--t-m", "1", "--v", "0.5", "--c-m", "10", "--turn",
            "20", "--runs", "2", "--cache", cache,
        ],
        vec![
            "fsm", "eval", "--config", f, "--runs", "2", "--cache", cache,
        ],
        [
            &[
                "moth", "optimize", "--config", f, "--out", &moth, "--cache", cache,
            ],
            &small[..],
        ]
        .concat(),
        [
            &[
                "fsm", "optimize", "--config", f, "--out", &fsm, "--cache", cache,
            ],
            &small[..],
        ]
        .concat(),
        [
            &[
                "evolve",
                "--config",
                f,
                "--pop",
                "6",
                "--test-runs",
                "1",
                "--out",
                &run,
                "--cache",
                cache,
            ],
            &small[..],
        ]
        .concat(),
    ];
    for args in &commands {
        let o = gpuevo(args);
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let cfg = std::fs::read_to_string(d.join("run").join("config.toml")).unwrap();
    assert!(cfg.contains("test_seed = 914"), "{cfg}");
    // the test scenario of the file's seeds was generated (and no other test seed)
    let names: Vec<String> = std::fs::read_dir(cache)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".scn"))
        .collect();
    // (cache names: <preset>-<model>-v<version>-<seed>-<hash>.scn)
    assert!(
        names
            .iter()
            .any(|n| n.starts_with("low-") && n.contains("-914-")),
        "{names:?}"
    );
    assert!(!names.iter().any(|n| n.contains("-104-")), "{names:?}");
    // run keys and preset keys in one file: both named
    let mixed = d.join("mixed.toml");
    std::fs::write(&mixed, "seed = 3\ntest_seed = 914\n").unwrap();
    let o = gpuevo(&[
        "evolve",
        "--config",
        mixed.to_str().unwrap(),
        "--out",
        &out("r2"),
    ]);
    assert_user_error(
        &o,
        "`seed` is a key of a run configuration but `test_seed` one of a preset file",
    );
}

/// `gpuevo compare --run R --cache EMPTY 2>&1 | head -1`: stdout and stderr
/// into one pipe whose reader goes after the first line. The messages that
/// follow (scenarios generated, the moth optimised first) must not panic
/// on the closed stderr; the command finishes its work and ends with exit 0
/// at its first result line, as `head` expects.
#[test]
fn compare_into_a_closed_pipe_with_an_empty_cache_exits_0() {
    use std::io::BufRead;
    let tmp = tempfile::tempdir().unwrap();
    let cfg = crate::evolve::small_config(tmp.path(), 1, 1);
    let run = tmp.path().join("run");
    crate::evolve::ok(&crate::evolve::evolve(
        &cfg,
        &run,
        &tmp.path().join("cache"),
        &[],
    ));
    let empty = tmp.path().join("empty");
    let (reader, writer) = std::io::pipe().unwrap();
    let mut child = crate::evolve::bin()
        .args(["compare", "--runs", "3", "--moth-generations", "3", "--run"])
        .arg(&run)
        .arg("--cache")
        .arg(&empty)
        .stdout(writer.try_clone().unwrap())
        .stderr(writer)
        .spawn()
        .unwrap();
    let mut first = String::new();
    std::io::BufReader::new(reader)
        .read_line(&mut first)
        .unwrap();
    // the reader is gone: `head -1` has exited
    let status = child.wait().unwrap();
    assert!(
        first.contains("optimising the moth first"),
        "first line: {first}"
    );
    assert_eq!(status.code(), Some(0), "exit status {status}");
    // the moth it optimised is cached for the next comparison
    // (under its own name: a moth of 3 generations is not the default's)
    assert!(std::fs::read_dir(&empty).unwrap().any(|e| {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        name.starts_with("moth-low-") && name.ends_with("-g3.json")
    }));
}
