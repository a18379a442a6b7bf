//! `gpuevo merge`: finished runs into one table; bad input exits 2.

use gpuevo::protocol::run_config::Overrides;

use super::common::assert_user_error;
use super::evolve::{bin, evolve, ok, read, start_paused};
use super::islands::island_config;

#[test]
fn merge_tables_finished_runs_and_refuses_bad_ones() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = island_config(tmp.path(), "m", Overrides::default());
    let isl = tmp.path().join("isl");
    ok(&evolve(
        &cfg,
        &isl,
        &cache,
        &["--islands", "3", "--migrate-every", "4"],
    ));
    let evo = tmp.path().join("evo");
    ok(&evolve(
        &cfg,
        &evo,
        &cache,
        &["--evolutions", "2", "--seed", "9"],
    ));
    let out = tmp.path().join("merged");
    let r = bin()
        .args(["merge"])
        .args([&isl, &evo])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    ok(&r);
    let printed = String::from_utf8_lossy(&r.stdout);
    assert!(
        printed.contains("| 3 (ring, every 4, 1 migrant) |"),
        "{printed}"
    );
    assert!(printed.contains("best P(d_T <= 6 m)"), "{printed}");
    let csv = read(&out.join("merged.csv"));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 3 + 2, "{csv}");
    assert!(lines[0].starts_with("run,preset,seed,evolution,evolutions,islands,migrate_every"));
    let head: Vec<&str> = lines[0].split(',').collect();
    let col = |row: &str, name: &str| -> String {
        let i = head.iter().position(|h| *h == name).unwrap();
        row.split(',').nth(i).unwrap().to_string()
    };
    assert_eq!(col(lines[1], "islands"), "true");
    assert_eq!(col(lines[1], "topology"), "ring");
    assert_eq!(col(lines[4], "islands"), "false");
    assert_eq!(col(lines[4], "topology"), "");
    assert_eq!(col(lines[5], "seed"), "10");
    // the numbers are the runs' own
    let res: serde_json::Value = serde_json::from_str(&read(&isl.join("results.json"))).unwrap();
    let p: f64 = col(lines[2], "p_within_6m").parse().unwrap();
    assert_eq!(
        p,
        res["evolutions"][1]["test_random"]["p_within_6m"]
            .as_f64()
            .unwrap()
    );
    for l in &lines {
        assert_eq!(l.split(',').count(), head.len(), "{l}");
    }
    let doc: serde_json::Value = serde_json::from_str(&read(&out.join("merged.json"))).unwrap();
    assert_eq!(doc["format"], "gpuevo-merge");
    assert_eq!(doc["version"], 1);
    assert_eq!(doc["rows"].as_array().unwrap().len(), 5);
    gpuevo::protocol::run_dir::verify_manifest(&out, &|_, _| false).unwrap();
    // again into the same folder: replaced
    ok(&bin()
        .args(["merge"])
        .arg(&isl)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap());
    assert_eq!(read(&out.join("merged.csv")).lines().count(), 4);

    let bad = |args: &[&std::path::Path], needle: &str| {
        let r = bin().arg("merge").args(args).output().unwrap();
        assert_user_error(&r, needle);
    };
    bad(&[&isl, &tmp.path().join("nothing")], "not a folder");
    bad(&[&cache], "not a gpuevo evolve run folder");
    // the same run twice (by another path) would count its evolutions twice
    let again = tmp.path().join(".").join("isl");
    bad(&[&isl, &evo, &again], "are the same run folder");
    // an unfinished run (killed after generation 6)
    let half = tmp.path().join("half");
    let mut child = start_paused(&cfg, &half, &cache, 6);
    child.kill().unwrap();
    child.wait().unwrap();
    bad(&[&isl, &half], "unfinished run");
    // an edited result
    let text = read(&evo.join("results.json")).replacen("\"seed\": 9", "\"seed\": 8", 1);
    std::fs::write(evo.join("results.json"), text).unwrap();
    bad(&[&evo], "does not match manifest.json");
    // a folder with someone else's files
    let other = tmp.path().join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let r = bin()
        .args(["merge"])
        .arg(&isl)
        .arg("--out")
        .arg(&other)
        .output()
        .unwrap();
    assert_user_error(&r, "which gpuevo merge did not write");
    assert_eq!(read(&other.join("notes.txt")), "mine");
    // no run at all: clap's usage error
    let r = bin().arg("merge").output().unwrap();
    assert_eq!(r.status.code(), Some(2));
}
