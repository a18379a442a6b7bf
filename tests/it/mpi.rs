//! `--features mpi`: island runs under `mpirun` (OpenMPI on loopback)
//! equal one process byte for byte, resume under MPI and without it, and
//! refuse more ranks than islands. CI installs OpenMPI and runs these
//! (`.ci/run`); they need `mpirun` on PATH.

use std::path::Path;
use std::process::{Child, Command, Output};

use gpuevo::protocol::run_config::Overrides;

use super::evolve::ok;
use super::islands::{island_config, same_results};

/// `mpirun -np <np> gpuevo ARGS` on this machine: as root if need be, more
/// ranks than cores allowed, shared-memory and loopback transports only.
fn mpirun(np: u32, args: &[&str]) -> Command {
    let mut c = Command::new("mpirun");
    c.args(["--oversubscribe", "--mca", "btl", "self,vader,tcp"])
        .args(["--mca", "btl_tcp_if_include", "lo"])
        .args(["--mca", "oob_tcp_if_include", "lo"])
        .args(["-np", &np.to_string()])
        .arg(env!("CARGO_BIN_EXE_gpuevo"))
        .args(args)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("GPUEVO_BACKEND", "cpu")
        .env_remove("GPUEVO_TEST_PAUSE_AT_GENERATION");
    c
}

fn run_args<'a>(cfg: &'a Path, out: &'a Path, cache: &'a Path) -> Vec<&'a str> {
    vec![
        "evolve",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
        "--threads",
        "1",
    ]
}

fn output(mut c: Command) -> Output {
    c.output()
        .expect("mpirun runs (apt-get install openmpi-bin)")
}

/// One process, one thread (the backend's description names its threads).
fn single(cfg: &Path, out: &Path, cache: &Path) -> Output {
    super::evolve::bin()
        .args(run_args(cfg, out, cache))
        .output()
        .unwrap()
}

fn islands(n: u32, every: u32, crn: bool) -> Overrides {
    Overrides {
        islands: Some(n),
        migrate_every: Some(every),
        crn: Some(crn),
        generations: Some(10),
        ..Default::default()
    }
}

#[test]
fn mpirun_np_2_equals_one_process_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    for crn in [true, false] {
        let cfg = island_config(tmp.path(), &format!("mpi-{crn}"), islands(4, 3, crn));
        let one = tmp.path().join(format!("one-{crn}"));
        ok(&single(&cfg, &one, &cache));
        for np in [2, 3] {
            let many = tmp.path().join(format!("np{np}-{crn}"));
            let o = output(mpirun(np, &run_args(&cfg, &many, &cache)));
            ok(&o);
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(err.contains(&format!("MPI: {np} ranks")), "{err}");
            same_results(&one, &many);
        }
    }
}

/// Starts an MPI run that pauses (rank 0) after generation `g`.
fn start_paused(cfg: &Path, out: &Path, cache: &Path, g: u32) -> Child {
    crate::evolve::spawn_paused(mpirun(2, &run_args(cfg, out, cache)), g)
}

/// Ends an MPI run as a scheduler does (SIGTERM to mpirun, which passes it
/// on to every rank).
fn terminate(mut child: Child) {
    let st = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let st = child.wait().unwrap();
    assert!(!st.success(), "a terminated run exits non-zero");
}

#[test]
fn an_mpi_run_resumes_under_mpi_and_in_one_process() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = island_config(tmp.path(), "resume", islands(4, 3, true));
    let one = tmp.path().join("one");
    ok(&single(&cfg, &one, &cache));
    // killed after generation 7 (checkpoint at 5, a migration after 5)
    let a = tmp.path().join("mpi-mpi");
    terminate(start_paused(&cfg, &a, &cache, 7));
    assert!(!a.join("results.json").exists());
    let ck = gpuevo::protocol::checkpoint::load(&a).unwrap();
    assert_eq!(ck.next_generation, 5);
    let o = output(mpirun(
        2,
        &[
            "evolve",
            "--resume",
            a.to_str().unwrap(),
            "--cache",
            cache.to_str().unwrap(),
            "--threads",
            "1",
        ],
    ));
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("resuming"));
    same_results(&one, &a);
    // an MPI run's checkpoint resumes in one process too
    let b = tmp.path().join("mpi-one");
    terminate(start_paused(&cfg, &b, &cache, 7));
    ok(&super::evolve::bin()
        .args(["evolve", "--resume", b.to_str().unwrap()])
        .args(["--cache", cache.to_str().unwrap(), "--threads", "1"])
        .output()
        .unwrap());
    same_results(&one, &b);
    // a finished run: every rank has nothing to do
    let o = output(mpirun(
        2,
        &[
            "evolve",
            "--resume",
            a.to_str().unwrap(),
            "--cache",
            cache.to_str().unwrap(),
        ],
    ));
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing to do"));
}

#[test]
fn mpi_bad_input_ends_every_rank_with_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let cfg = island_config(tmp.path(), "small", islands(2, 3, true));
    let out = tmp.path().join("o");
    let o = output(mpirun(3, &run_args(&cfg, &out, &cache)));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("3 MPI ranks for 2 islands"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.join("config.toml").exists());
    // a flag every rank rejects
    let mut args = run_args(&cfg, &out, &cache);
    args.extend(["--migrants", "9"]);
    let o = output(mpirun(2, &args));
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("at most 7 may arrive"), "{err}");
    assert_eq!(
        err.matches("at most 7 may arrive").count(),
        1,
        "one rank speaks: {err}"
    );
}
