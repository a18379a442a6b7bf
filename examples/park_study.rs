//! Where a champion stops and what it reads there: why the mean sensed
//! concentration c of Eq. 12 is what it is. For each run folder, its
//! champion (`champion.json`) runs `RUNS` times from random starts on the
//! test scenario with every step recorded; the runs that end within 6 m of
//! the source give where the robot stops (the final offset from the
//! source, x downwind) and what it reads while it is there (the mean
//! reading over the steps within 6 m, and over the last 600 s). Beside
//! them, the plume's own best spot within 6 m (the largest temporal mean
//! reading of a cell, `plume::stats::near`).
//!
//! cargo run --release --example park_study -- RUNS RUN_DIR [RUN_DIR ...]
//!
//! Prints one CSV row per run folder (medians: `analysis::quantile`, which
//! interpolates between the two middle values of an even count).

use std::path::PathBuf;

use gpuevo::analysis::quantile;
use gpuevo::config::ScenarioSet;
use gpuevo::eval::{RunPlan, StartMode};
use gpuevo::gpu::Backend;
use gpuevo::plume::{cache, stats};
use gpuevo::protocol::run_dir;
use gpuevo::rng;
use gpuevo::strategies::{run_all, Controller, CtrnnController, Env};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let runs: u32 = args.next().expect("RUNS RUN_DIR ...").parse()?;
    println!(
        "run,c_mean,p_within_6m,share_of_time_within_6m,reading_within_6m,reading_last_600s_of_enders,\
         stop_dx_median_m,stop_dy_median_m,stop_dist_median_m,plume_best_spot_reading,plume_best_spot_dx_m,plume_best_spot_dy_m"
    );
    let median = |v: &[f64]| quantile(v, 0.5).unwrap_or(f64::NAN);
    for dir in args.map(PathBuf::from) {
        let (cfg, setup) = run_dir::eval_setup(
            &dir,
            ScenarioSet::Test,
            &cache::default_dir(),
            &Backend::Cpu,
        )?;
        let p = &cfg.preset;
        let near = stats::near(&setup.scenarios[0], p.c_thr, p.robot.near_radius);
        let (g, _) = run_dir::champion(&dir, None)?;
        let plan = RunPlan::single(rng::study::PARK, runs, StartMode::Random, &setup.robot);
        let rs = setup.robot_static();
        let make = |_: usize| {
            Box::new(CtrnnController::new(&g, rs, setup.robot.cf_init)) as Box<dyn Controller>
        };
        let out = run_all(&setup, &plan.runs, &make, &Env::standard(), true);
        let src = setup.scenarios[0].info.source;
        let r6 = setup.robot.near_radius;
        let last = (600.0 / setup.robot.dt) as usize;
        let (mut c_sum, mut ended) = (0.0, 0usize);
        let (mut in_steps, mut in_read, mut all_steps) = (0usize, 0.0, 0usize);
        let (mut last_read, mut last_n) = (0.0, 0usize);
        let (mut sx, mut sy, mut sd) = (Vec::new(), Vec::new(), Vec::new());
        for (r, steps) in &out {
            c_sum += r.c_mean;
            all_steps += steps.len();
            for s in steps.iter().filter(|s| s.d <= r6) {
                in_steps += 1;
                in_read += s.c as f64;
            }
            if r.ended {
                ended += 1;
                let f = steps.last().expect("a run has steps");
                sx.push((f.x - src[0]) as f64);
                sy.push((f.y - src[1]) as f64);
                sd.push(f.d as f64);
                for s in &steps[steps.len().saturating_sub(last)..] {
                    last_read += s.c as f64;
                    last_n += 1;
                }
            }
        }
        let n = out.len().max(1) as f64;
        println!(
            "{},{:.2},{:.3},{:.3},{:.2},{:.2},{:.2},{:.2},{:.2},{:.2},{:.2},{:.2}",
            dir.display(),
            c_sum / n,
            ended as f64 / n,
            in_steps as f64 / all_steps.max(1) as f64,
            in_read / in_steps.max(1) as f64,
            last_read / last_n.max(1) as f64,
            median(&sx),
            median(&sy),
            median(&sd),
            near.peak_mean_reading,
            near.peak_offset_m[0],
            near.peak_offset_m[1],
        );
    }
    Ok(())
}
