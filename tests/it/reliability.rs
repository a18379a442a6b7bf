//! Hostile and faulty inputs (issue "Reliability"): every case exits with a
//! clear message and a non-zero code (or 0 where nothing is wrong), never a
//! panic, and loses or mixes nothing on disk. Files are tampered with as an
//! attacker would, checksums recomputed.

use std::path::Path;
use std::process::Output;

use crate::common::assert_user_error;
use crate::evolve::{bin, config_with, evolve, ok, read, resume, small_config, start_paused};

/// Rewrites a checkpoint's body with `edit`, recomputing its header (size
/// and CRC-32) as an attacker would.
fn tamper_checkpoint(dir: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let p = dir.join("checkpoint.json");
    let bytes = std::fs::read(&p).unwrap();
    let nl = bytes.iter().position(|&b| b == b'\n').unwrap();
    let mut body: serde_json::Value = serde_json::from_slice(&bytes[nl + 1..]).unwrap();
    edit(&mut body);
    let body = serde_json::to_vec(&body).unwrap();
    let header = serde_json::json!({
        "format": "gpuevo-checkpoint",
        "version": 1,
        "crc32": crc32fast::hash(&body),
        "bytes": body.len(),
    });
    let mut out = serde_json::to_vec(&header).unwrap();
    out.push(b'\n');
    out.extend_from_slice(&body);
    std::fs::write(&p, out).unwrap();
}

/// A run stopped by Ctrl-C after generation 2 of 6, with a checkpoint.
fn interrupted_run(tmp: &Path, cache: &Path) -> std::path::PathBuf {
    let cfg = small_config(tmp, 6, 1);
    let out = tmp.join("run");
    let child = start_paused(&cfg, &out, cache, 2);
    let st = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    assert!(out.join("checkpoint.json").exists());
    out
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

// row 1
#[test]
fn two_runs_on_one_folder_exactly_one_proceeds() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = small_config(tmp.path(), 6, 1);
    let other = config_with(tmp.path(), 4, 1, 6, 120);
    let out = tmp.path().join("run");
    let first = start_paused(&cfg, &out, &cache, 1);
    let config_before = read(&out.join("config.toml"));
    for extra in [&["--force"][..], &[][..]] {
        let o = evolve(&other, &out, &cache, extra);
        assert_eq!(o.status.code(), Some(2), "{}", err(&o));
        assert!(!err(&o).contains("panicked"));
        assert!(
            err(&o).contains("in use by another gpuevo process") || err(&o).contains("not empty"),
            "{}",
            err(&o)
        );
    }
    assert_eq!(
        read(&out.join("config.toml")),
        config_before,
        "the second run wrote into the first"
    );
    // and --resume of the running folder is refused too
    let o = resume(&out, &cache);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err(&o).contains("in use by another gpuevo process"),
        "{}",
        err(&o)
    );
    let st = std::process::Command::new("kill")
        .args(["-INT", &first.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    assert_eq!(first.wait_with_output().unwrap().status.code(), Some(130));
    ok(&resume(&out, &cache));
    assert!(out.join("results.json").exists());
}

fn bad_config(tmp: &Path, body: &str) -> Output {
    let p = tmp.join("bad.toml");
    std::fs::write(&p, body).unwrap();
    bin()
        .args([
            "evolve",
            "--config",
            p.to_str().unwrap(),
            "--out",
            tmp.join("o").to_str().unwrap(),
            "--cache",
            tmp.join("cache").to_str().unwrap(),
        ])
        .output()
        .unwrap()
}

// rows 2, 3, 4 (configuration sizes), 17 (partial preset tables, file named)
#[test]
fn physical_and_size_limits_of_configs() {
    let tmp = tempfile::tempdir().unwrap();
    for (body, needle) in [
        (
            "[preset.plume]\nspinup_s = 1e30\n",
            "spinup_s must be at most",
        ),
        (
            "[preset.robot]\nrandom_box = [0.0, 1e7, 0.0, 80.0]\n",
            "inside the world",
        ),
        (
            "[preset.plume]\nframes = 4000000000\n",
            "frames must be at most",
        ),
        ("[preset.plume]\nwind_cell = 1e-4\n", "wind-grid nodes"),
        ("[preset.plume]\nborder = 1e9\n", "border must be at most"),
        (
            "[preset.plume]\nfilaments_per_puff = 4096\npuff_lifetime_s = 1e9\n",
            "puff_lifetime_s must be at most",
        ),
        (
            "[preset.plume]\nfilaments_per_puff = 4096\npuff_lifetime_s = 80000\n",
            "filament slots",
        ),
    ] {
        let o = bad_config(tmp.path(), body);
        assert_user_error(&o, needle);
        assert!(
            err(&o).contains("bad.toml"),
            "the message names the file: {}",
            err(&o)
        );
        assert!(
            !tmp.path().join("o").exists(),
            "{body}: nothing may be written"
        );
    }
    // a partial [preset.plume] table is laid over the built-in preset
    let p = tmp.path().join("partial.toml");
    std::fs::write(
        &p,
        "[preset.plume]\nwind_mean = 1.25\n[ga]\ngenerations = 1\n",
    )
    .unwrap();
    let f = gpuevo::protocol::run_config::RunConfig::from_file(&p).unwrap();
    let c = gpuevo::protocol::run_config::RunConfig::resolve(Some(f), &Default::default()).unwrap();
    assert_eq!(c.preset.plume.wind_mean, 1.25);
    assert_eq!(c.preset.name, "low");
    assert_eq!(c.preset.plume.area, 80.0);
    // a value error in the file names the file
    let o = bad_config(tmp.path(), "[ga]\nlambda = 50\n");
    assert_user_error(&o, "lambda");
    assert!(err(&o).contains("bad.toml"), "{}", err(&o));
}

// row 4 (huge requests are refused before allocation, quickly)
#[test]
fn huge_requests_are_refused_with_the_estimate() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let t0 = std::time::Instant::now();
    let o = bin()
        .args([
            "evolve",
            "--pop",
            "100000000",
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--cache", tmp.path().join("c").to_str().unwrap()])
        .output()
        .unwrap();
    assert_user_error(&o, "needs about");
    assert!(err(&o).contains("available"));
    assert!(
        t0.elapsed().as_secs() < 10,
        "refused only after {:?}",
        t0.elapsed()
    );
    assert!(!out.exists(), "a refused run leaves no folder");
    let g = tmp.path().join("g.json");
    let genes: Vec<f32> = vec![0.1; gpuevo::ctrnn::N_GENES];
    std::fs::write(
        &g,
        serde_json::json!({"format": "gpuevo-genome", "version": 1, "genes": genes}).to_string(),
    )
    .unwrap();
    let o = bin()
        .args(["eval", g.to_str().unwrap(), "--runs", "4294967295"])
        .args(["--cache", tmp.path().join("c").to_str().unwrap()])
        .output()
        .unwrap();
    assert_user_error(&o, "needs about");
    assert!(
        !tmp.path().join("c").exists(),
        "no scenario generated for a refused eval"
    );
}

// rows 5-10: checkpoints whose checksum was recomputed after an edit
#[test]
fn tampered_checkpoints_are_refused_with_what_is_wrong() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let base = interrupted_run(tmp.path(), &cache);
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let cases: Vec<(&str, Edit)> = vec![
        (
            "next generation",
            Box::new(|b| b["next_generation"] = 5.into()),
        ),
        (
            "records 3 generation rows",
            Box::new(|b| b["next_generation"] = 2.into()),
        ),
        (
            "a genome has 204 genes",
            Box::new(|b| {
                let g = &mut b["evolutions"][0]["population"][0];
                *g = serde_json::Value::Array(g.as_array().unwrap()[..10].to_vec());
            }),
        ),
        (
            "outside its bounds",
            Box::new(|b| b["evolutions"][0]["population"][3][7] = 1e30.into()),
        ),
        (
            "has 4 individuals",
            Box::new(|b| {
                let p = &mut b["evolutions"][0]["population"];
                *p = serde_json::Value::Array(p.as_array().unwrap()[..4].to_vec());
            }),
        ),
    ];
    for (needle, edit) in cases {
        let dir = tmp.path().join(format!("case-{}", needle.len()));
        copy_dir(&base, &dir);
        let before = read(&dir.join("generations.csv"));
        tamper_checkpoint(&dir, |b| edit(b));
        let o = resume(&dir, &cache);
        assert_user_error(&o, needle);
        assert_eq!(
            read(&dir.join("generations.csv")),
            before,
            "{needle}: history changed"
        );
        assert!(!dir.join("results.json").exists());
    }
    // row 10: edited without fixing the checksum: "edited", not "truncated"
    let dir = tmp.path().join("edited");
    copy_dir(&base, &dir);
    let p = dir.join("checkpoint.json");
    let mut bytes = std::fs::read(&p).unwrap();
    let at = bytes.len() - 10;
    bytes.remove(at);
    std::fs::write(&p, bytes).unwrap();
    let o = resume(&dir, &cache);
    assert_user_error(&o, "checksum mismatch: the file was edited or is corrupt");
    assert!(!err(&o).contains("truncated"));
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.path().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

// row 11: a scenario whose header disagrees with its own parameters
#[test]
fn inconsistent_scenario_headers_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("s.scn");
    let o = crate::common::gpuevo(&[
        "plume",
        "generate",
        "--frames",
        "4",
        "--out",
        f.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let bytes = std::fs::read(&f).unwrap();
    let hlen = u32::from_le_bytes(bytes[20..24].try_into().unwrap()) as usize;
    for (field, value) in [("nx", 0), ("wnx", 0), ("frames", 3), ("ny", 7)] {
        let mut h: serde_json::Value = serde_json::from_slice(&bytes[24..24 + hlen]).unwrap();
        h[field] = value.into();
        let hb = serde_json::to_vec(&h).unwrap();
        let mut out = bytes[..20].to_vec();
        out.extend_from_slice(&(hb.len() as u32).to_le_bytes());
        out.extend_from_slice(&hb);
        out.extend_from_slice(&bytes[24 + hlen..bytes.len() - 4]);
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        let bad = tmp.path().join(format!("bad-{field}.scn"));
        std::fs::write(&bad, out).unwrap();
        let o = crate::common::gpuevo(&["plume", "stats", bad.to_str().unwrap()]);
        assert_user_error(
            &o,
            &format!("inconsistent scenario header: {field} is {value}"),
        );
    }
}

// row 12: Ctrl-C during post-evaluation stops within a chunk, exit 130
#[test]
fn ctrl_c_during_post_evaluation_stops_and_resume_finishes() {
    use std::io::{BufRead, BufReader};
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = small_config(tmp.path(), 4, 1);
    let text = read(&cfg).replace("post_runs = 3", "post_runs = 60000");
    std::fs::write(&cfg, text).unwrap();
    let out = tmp.path().join("run");
    let mut child = bin()
        .args([
            "evolve",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--cache", cache.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    loop {
        let l = lines
            .next()
            .expect("exited before post-evaluation")
            .unwrap();
        if l.contains("post-evaluating") {
            break;
        }
    }
    let t0 = std::time::Instant::now();
    std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let rest: Vec<String> = lines.map(|l| l.unwrap()).collect();
    let st = child.wait().unwrap();
    assert_eq!(st.code(), Some(130), "{rest:?}");
    assert!(
        t0.elapsed().as_secs() < 20,
        "took {:?} to stop",
        t0.elapsed()
    );
    assert!(rest.iter().any(|l| l.contains("interrupted")), "{rest:?}");
    assert!(!out.join("results.json").exists());
    ok(&resume(&out, &cache));
    assert!(out.join("results.json").exists());
}

// rows 13 and 16: a finished run's files are verified; resuming it is a no-op
#[test]
fn finished_runs_are_verified_and_not_recomputed() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = small_config(tmp.path(), 3, 1);
    let out = tmp.path().join("run");
    ok(&evolve(&cfg, &out, &cache, &[]));
    let results = std::fs::read(out.join("results.json")).unwrap();
    let r: serde_json::Value = serde_json::from_slice(&results).unwrap();
    assert_eq!(r["backend_used"], "cpu");
    for k in [
        "version",
        "gpuevo_version",
        "commit",
        "date",
        "adapter",
        "host_cpu",
    ] {
        assert!(r.get(k).is_some(), "results.json lacks {k}");
    }
    let csv = read(&out.join("results.csv"));
    assert!(csv.starts_with("evolution,seed,start,"), "{csv}");
    assert_eq!(
        csv.lines().count(),
        3,
        "a header and one row per start kind"
    );
    let o = resume(&out, &cache);
    ok(&o);
    assert!(
        err(&o).contains("finished run: nothing to do"),
        "{}",
        err(&o)
    );
    assert_eq!(std::fs::read(out.join("results.json")).unwrap(), results);
    // a tampered line in generations.csv
    let csv = read(&out.join("generations.csv"));
    let manifest = read(&out.join("manifest.json"));
    std::fs::write(out.join("generations.csv"), csv.replacen(",", ",9", 3)).unwrap();
    let o = resume(&out, &cache);
    assert_user_error(&o, "generations.csv: does not match manifest.json");
    let moth = tmp.path().join("moth.json");
    crate::common::write_moth_file(&moth, "low");
    let o = crate::common::gpuevo(&[
        "compare",
        "--run",
        out.to_str().unwrap(),
        "--moth",
        moth.to_str().unwrap(),
        "--runs",
        "5",
    ]);
    assert_user_error(&o, "does not match manifest.json");
    assert_eq!(
        read(&out.join("manifest.json")),
        manifest,
        "nothing was re-signed"
    );
    // a tampered manifest (the csv restored)
    std::fs::write(out.join("generations.csv"), &csv).unwrap();
    let mut m: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    m["files"]["champion.json"]["crc32"] = "00000000".into();
    std::fs::write(out.join("manifest.json"), m.to_string()).unwrap();
    assert_user_error(
        &resume(&out, &cache),
        "champion.json: does not match manifest.json",
    );
    // --force on the finished run recomputes post-evaluation and test
    std::fs::write(out.join("manifest.json"), &manifest).unwrap();
    let o = bin()
        .args(["evolve", "--resume", out.to_str().unwrap(), "--force"])
        .args(["--cache", cache.to_str().unwrap()])
        .output()
        .unwrap();
    ok(&o);
    assert!(err(&o).contains("resuming"), "{}", err(&o));
    assert!(out.join("results.json").exists());
}

// rows 14 and 15: stale temporary files; unwritable folders found up front
#[test]
fn stale_temps_are_cleaned_and_unwritable_folders_found_first() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = small_config(tmp.path(), 2, 1);
    // a scenario write killed half way left its temporary file
    std::fs::create_dir_all(&cache).unwrap();
    let out = tmp.path().join("run");
    ok(&evolve(&cfg, &out, &cache, &[]));
    let scn: Vec<_> = std::fs::read_dir(&cache)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".scn"))
        .collect();
    assert!(!scn.is_empty());
    let stale = cache.join(format!(".{}.99999.tmp", scn[0]));
    std::fs::write(&stale, vec![0u8; 1000]).unwrap();
    std::fs::remove_file(cache.join(&scn[0])).unwrap();
    let out2 = tmp.path().join("run2");
    ok(&evolve(&cfg, &out2, &cache, &[]));
    assert!(!stale.exists(), "the stale temporary file stayed");
    // an unwritable cache or run folder is an error before any work
    let file = tmp.path().join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let o = evolve(&cfg, &tmp.path().join("run3"), &file.join("cache"), &[]);
    assert_user_error(&o, "cannot create folder");
    assert!(
        !tmp.path().join("run3").exists(),
        "nothing is created before the checks"
    );
    let o = evolve(&cfg, &file.join("run"), &cache, &[]);
    assert_user_error(&o, "cannot create folder");
}

// row 17: the smaller ones
#[test]
fn smaller_cases() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("s.scn");
    let fs = f.to_str().unwrap();
    assert!(
        crate::common::gpuevo(&["plume", "generate", "--frames", "4", "--out", fs])
            .status
            .success()
    );
    let gif = tmp.path().join("a.gif");
    let gs = gif.to_str().unwrap();
    assert_user_error(
        &crate::common::gpuevo(&["plume", "render", fs, "--out", gs, "--gif", "--every", "0"]),
        "--every",
    );
    assert_user_error(
        &crate::common::gpuevo(&[
            "plume",
            "render",
            fs,
            "--out",
            gs,
            "--gif",
            "--max-frames",
            "0",
        ]),
        "--max-frames",
    );
    assert!(!gif.exists());
    // a moth file without a checksum (hand-written) loads, as genome files do
    let moth = tmp.path().join("moth.json");
    crate::common::write_moth_file(&moth, "low");
    gpuevo::strategies::params::MothFile::load(&moth).unwrap();
    // a huge generation shows progress inside the generation
    let cache = tmp.path().join("cache");
    let cfg = config_with(tmp.path(), 1, 1, 3000, 20);
    let o = evolve(&cfg, &tmp.path().join("big"), &cache, &[]);
    ok(&o);
    assert!(
        err(&o).contains("8192 of 9000 runs of this generation"),
        "{}",
        err(&o)
    );
}
