//! `gpuevo reproduce` on a tiny budget: every stage runs, report.json has
//! the keys the issue names with numbers in range, a second call skips
//! the finished stages, and `--seeds` writes one single run's folder per
//! seed.

use crate::evolve::{bin, ok};

#[test]
fn reproduce_writes_the_report_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    // over seeds: one folder per seed, one table, the moth optimised once;
    // each seed's folder is a single run's (resumed below by `--seed 3`)
    let multi = tmp.path().join("seeds");
    let seeds = |list: &str| {
        bin()
            .args(["reproduce", "--presets", "low", "--evolutions", "2"])
            .args(["--generations", "2", "--test-runs", "20", "--seeds", list])
            .args([
                "--out",
                multi.to_str().unwrap(),
                "--cache",
                cache.to_str().unwrap(),
            ])
            .output()
            .unwrap()
    };
    let dup = seeds("3,3");
    assert_eq!(dup.status.code(), Some(2), "{dup:?}");
    assert!(
        String::from_utf8_lossy(&dup.stderr).contains("twice"),
        "{dup:?}"
    );
    ok(&seeds("3,4"));
    let out = multi.join("seed-3");
    let run = || {
        bin()
            .args([
                "reproduce",
                "--presets",
                "low",
                "--evolutions",
                "2",
                "--generations",
                "2",
            ])
            .args(["--test-runs", "20", "--seed", "3"])
            .args([
                "--out",
                out.to_str().unwrap(),
                "--cache",
                cache.to_str().unwrap(),
            ])
            .output()
            .unwrap()
    };
    let report = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(name)).unwrap()).unwrap()
    };
    let r = report("report.json");
    let low = &r["presets"]["low"];
    for path in [
        &low["best"]["p_within_6m"],
        &low["best"]["mi_norm_mean"],
        &low["best_plume"]["p_within_6m"],
        &low["moth"]["p_within_6m"],
        &low["moth_paper_params"]["p_within_6m"],
        &low["fsm"]["p_within_6m"],
        &low["p_value_ctrnn_vs_moth"],
    ] {
        let v = path
            .as_f64()
            .unwrap_or_else(|| panic!("missing number in {low}"));
        assert!((0.0..=1.0).contains(&v), "{v}");
    }
    assert!(r["wall_s"].as_f64().unwrap() > 0.0);
    // every stage that ran counts its robot-steps and their rate
    for st in r["stages"].as_array().unwrap() {
        if st["skipped"] == false {
            assert!(st["robot_steps"].as_u64().unwrap() > 0, "{st}");
            assert!(st["robot_steps_per_s"].as_f64().unwrap() > 0.0, "{st}");
        }
    }
    assert!(
        r["stages"][0]["robot_steps"].as_u64().unwrap() > 0,
        "the evolution ran"
    );
    assert_eq!(low["evolutions"].as_array().unwrap().len(), 2);
    assert_eq!(low["paper"]["p_within_6m"], 0.974);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("| P(d_T <= 6 m), random starts |"), "{md}");
    for f in [
        "low/evolve/results.json",
        "low/moth.json",
        "low/compare.json",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    for f in [
        "trace/trajectory.png",
        "trace/trajectory.gif",
        "wind-angle/wind_angle.json",
        "wind-angle/wind_angle_evolutions.csv",
        "gradient/gradient.json",
        "grid/grid.json",
        "grid/grid_class.png",
        "grid-infinite/grid_d_T.png",
        "replace/typical/replace.json",
        "replace/pool/replace.csv",
        "interval-replace/interval_replace.csv",
        "puffs/puffs.json",
        "puffs/puffs_timed.png",
        "correlations/correlations.csv",
        "static-plume/static_plume.json",
        "o4-histogram/o4_histogram.png",
    ] {
        assert!(out.join("low/analyses").join(f).exists(), "{f}");
    }
    // the paper check: every row has the paper's value, a tolerance and a
    // verdict, and the counts add up
    let rows = low["paper_check"].as_array().unwrap();
    assert!(rows.len() > 50, "{} rows", rows.len());
    for r in rows {
        assert!(r["paper"].is_string() && r["tolerance"].is_string(), "{r}");
        let v = r["verdict"].as_str().unwrap();
        assert!(["matched", "differs", "missing"].contains(&v), "{r}");
    }
    let n = |k: &str| low[k].as_u64().unwrap() as usize;
    assert_eq!(
        n("paper_check_matched") + n("paper_check_differs") + n("paper_check_missing"),
        rows.len()
    );
    let boot = rows
        .iter()
        .find(|r| r["quantity"].as_str().unwrap().starts_with("bootstrap"))
        .unwrap();
    assert_eq!(boot["paper"], "< 0.001");
    assert!(md.contains("### Paper check (low)"), "{md}");
    assert!(md.contains("| < 0.001 |"), "the paper's bound as printed");
    assert!(low["analyses"]["typical"]["candidates"].as_u64() == Some(200));
    // every verdict follows from its value and tolerance
    let typed: gpuevo::experiments::reproduce::Report =
        serde_json::from_value(r.clone()).expect("report.json reads back as the typed report");
    crate::golden::assert_verdicts_consistent("low", &typed.presets["low"], 40);
    same_numbers_as_the_commands(&out, &cache, low);
    let before = std::fs::read(out.join("low/evolve/results.json")).unwrap();
    ok(&run());
    let again = report("report.json");
    let skipped: Vec<bool> = again["stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["skipped"].as_bool().unwrap())
        .collect();
    assert_eq!(
        skipped,
        [true, true, true, true],
        "evolve, moth, comparison and analyses are done: {again}"
    );
    for st in again["stages"].as_array().unwrap() {
        assert_eq!(st["robot_steps"], 0, "nothing ran again: {st}");
    }
    assert_eq!(
        std::fs::read(out.join("low/evolve/results.json")).unwrap(),
        before
    );
    // every number reloaded, none recomputed differently
    assert_eq!(again["presets"], r["presets"], "same numbers");
    let md2 = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert_eq!(
        md2,
        md.replace(&wall_line(&md), &wall_line(&md2)),
        "the same report but its wall-time line"
    );
    // an output edited after the fact: the two stages run again, and say why
    let grid = out.join("low/analyses/grid/grid.json");
    let mut text = std::fs::read_to_string(&grid).unwrap();
    text.push(' ');
    std::fs::write(&grid, text).unwrap();
    let rerun = run();
    ok(&rerun);
    assert!(
        String::from_utf8_lossy(&rerun.stderr).contains("grid.json was changed"),
        "{}",
        String::from_utf8_lossy(&rerun.stderr)
    );
    let third = report("report.json");
    let skipped: Vec<bool> = third["stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["skipped"].as_bool().unwrap())
        .collect();
    assert_eq!(skipped, [true, true, false, false], "{third}");
    assert_eq!(
        third["presets"], r["presets"],
        "recomputed: the same numbers"
    );

    // the cost balance of every evolution adds up to its test cost
    for e in low["evolutions"].as_array().unwrap() {
        let b = &e["balance"];
        let sum: f64 = [
            "distance",
            "concentration",
            "passed",
            "ended",
            "identification",
        ]
        .iter()
        .map(|k| b[k].as_f64().unwrap())
        .sum();
        assert!((sum - e["cost_mean"].as_f64().unwrap()).abs() < 1e-6, "{e}");
        assert!(
            (b["concentration"].as_f64().unwrap() + 2.0 * e["c_mean_mean"].as_f64().unwrap()).abs()
                < 1e-9
        );
    }
    assert_eq!(low["paper_implied_c_mean"].as_array().unwrap().len(), 6);
    assert!(md.contains("Cost balance (Eq. 12"), "{md}");

    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(multi.join("seeds.json")).unwrap()).unwrap();
    assert_eq!(t["format"], "gpuevo-seeds");
    let rows = t["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["seed"], 3);
    assert_eq!(rows[0]["champion_p"], low["best"]["p_within_6m"]);
    assert_eq!(rows[1]["p"].as_array().unwrap().len(), 2);
    assert_eq!(t["spread"][0]["seeds"], 2);
    assert_eq!(
        std::fs::read(multi.join("seed-3/low/moth.json")).unwrap(),
        std::fs::read(multi.join("seed-4/low/moth.json")).unwrap(),
        "the moth is optimised once"
    );
    let csv = std::fs::read_to_string(multi.join("seeds.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 2, "{csv}");
    let md = std::fs::read_to_string(multi.join("seeds.md")).unwrap();
    assert!(md.contains("## Preset low") && md.contains("| 4 |"), "{md}");
}

/// `--model filaments` runs every stage, the evolution included, on the
/// filament presets (the evolution once ran on the built-in field preset
/// while the moth and the FSM ran on the filaments).
#[test]
fn reproduce_with_the_filament_model_evolves_on_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rep");
    let cache = tmp.path().join("cache");
    ok(&bin()
        .args(["reproduce", "--presets", "high", "--model", "filaments"])
        .args([
            "--evolutions",
            "1",
            "--generations",
            "1",
            "--test-runs",
            "10",
        ])
        .args([
            "--out",
            out.to_str().unwrap(),
            "--cache",
            cache.to_str().unwrap(),
        ])
        .output()
        .unwrap());
    let cfg = gpuevo::protocol::run_config::preset_from_file(&out.join("high/evolve/config.toml"))
        .unwrap();
    let want = gpuevo::config::Preset::builtin_with_model(
        gpuevo::config::PresetKind::High,
        gpuevo::config::PlumeModelKind::Filaments,
    )
    .unwrap();
    assert_eq!(cfg, want, "the evolution's preset");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(r["presets"]["high"]["model"], "filaments");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Preset high (filaments model)"), "{md}");
    // the cache holds filament scenarios only
    for e in std::fs::read_dir(&cache).unwrap() {
        let n = e.unwrap().file_name().into_string().unwrap();
        assert!(!n.contains("-field-"), "{n}");
    }
}

/// The report's numbers against the commands a user would run on the
/// same folder: `gpuevo compare` on the champion and the optimised moth
/// with the same seed and runs gives compare.json's rows exactly (what ran
/// them included), and the report's moth and FSM rows are those rows;
/// `gpuevo eval` of the champion on 400 fresh test runs gives its P and
/// d_T within sampling error of the report's 20.
fn same_numbers_as_the_commands(
    out: &std::path::Path,
    cache: &std::path::Path,
    low: &serde_json::Value,
) {
    let cmp = bin()
        .args(["compare", "--run"])
        .arg(out.join("low/evolve"))
        .arg("--moth")
        .arg(out.join("low/moth.json"))
        .args([
            "--runs",
            "20",
            "--seed",
            "3",
            "--json",
            "--backend",
            "cpu",
            "--cache",
        ])
        .arg(cache)
        .output()
        .unwrap();
    ok(&cmp);
    let mut by_cmd: serde_json::Value = serde_json::from_slice(&cmp.stdout).unwrap();
    let mut in_dir: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("low/compare.json")).unwrap())
            .unwrap();
    for v in [&mut by_cmd, &mut in_dir] {
        let prov = v.as_object_mut().unwrap().remove("provenance").unwrap();
        assert_eq!(prov["backend_used"], "cpu", "{prov}");
    }
    assert_eq!(by_cmd, in_dir, "compare --json and compare.json");
    let row = |strategy: &str, start: &str| {
        in_dir["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["strategy"] == strategy && r["start"] == start)
            .unwrap_or_else(|| panic!("{strategy} {start} in {in_dir}"))
            .clone()
    };
    let ran_on = |r: &serde_json::Value| r["ran_on"].as_str().unwrap().to_string();
    assert!(ran_on(&row("ctrnn", "plume")).contains("cpu"), "{in_dir}");
    assert_eq!(
        ran_on(&row("moth", "plume")),
        "cpu runner (strategies::run_one)"
    );
    for (key, strategy, start) in [
        ("moth", "moth", "plume"),
        ("ctrnn_plume", "ctrnn", "plume"),
        ("fsm", "fsm-low", "random"),
    ] {
        for k in ["d_T_mean", "d_T_std", "p_within_6m", "runs"] {
            assert_eq!(low[key][k], row(strategy, start)[k], "{key}.{k}");
        }
    }
    // the champion on fresh runs: the same robot within sampling error
    let ev = bin()
        .arg("eval")
        .arg(out.join("low/evolve/champion.json"))
        .args([
            "--runs",
            "400",
            "--seed",
            "11",
            "--json",
            "--backend",
            "cpu",
            "--cache",
        ])
        .arg(cache)
        .output()
        .unwrap();
    ok(&ev);
    let e: serde_json::Value = serde_json::from_slice(&ev.stdout).unwrap();
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    let best = &low["best"];
    let (p1, p2) = (f(best, "p_within_6m"), f(&e, "p_within_6m"));
    let pp = 0.5 * (p1 + p2);
    let se = (pp * (1.0 - pp) * (1.0 / 20.0 + 1.0 / 400.0))
        .sqrt()
        .max(0.02);
    assert!((p1 - p2).abs() <= 4.0 * se, "P: report {p1}, eval {p2}");
    let (d1, d2) = (f(best, "d_T_mean"), f(&e, "d_T_mean"));
    let sd = f(best, "d_T_std").max(f(&e, "d_T_std")).max(1.0);
    let se = sd * (1.0 / 20.0 + 1.0 / 400.0f64).sqrt();
    assert!((d1 - d2).abs() <= 4.0 * se, "d_T: report {d1}, eval {d2}");
}

/// The report's wall-time line ("Wall time ..."), which differs between runs.
fn wall_line(md: &str) -> String {
    md.lines()
        .find(|l| l.starts_with("Wall time"))
        .unwrap_or_default()
        .to_string()
}
