//! `gpuevo adapters` and `gpuevo bench`.

use anyhow::{Context, Result};

use super::args::{BenchArgs, BenchBackends, BenchWhat};
use crate::bench;
use crate::config::Preset;
use crate::eval::Evaluator;
use crate::gpu::{self, Backend, BackendChoice};

pub fn adapters() -> Result<()> {
    let list = gpu::list_adapters();
    if list.is_empty() {
        outln!("no wgpu adapters found");
    }
    for a in &list {
        let i = &a.info;
        outln!(
            "{:<50} {:?} {:?} driver: {} {}",
            i.name,
            i.backend,
            i.device_type,
            i.driver,
            i.driver_info
        );
        for (name, value) in a.limit_lines() {
            outln!("    {name:<40} {value}");
        }
    }
    let auto = Backend::resolve(BackendChoice::Auto)?;
    outln!("--backend auto -> {}", auto.describe());
    Ok(())
}

pub fn bench(a: BenchArgs) -> Result<()> {
    let preset = Preset::builtin(a.preset)?;
    let mut backends = Vec::new();
    if a.backends != BenchBackends::Gpu {
        backends.push(Backend::Cpu);
    }
    if a.backends != BenchBackends::Cpu {
        match Backend::resolve(BackendChoice::Gpu) {
            Ok(b) => backends.push(b),
            Err(e) if a.backends == BenchBackends::All => eprintln!("no gpu rows: {e}"),
            Err(e) => return Err(e.into()),
        }
    }
    let mut rows: Vec<serde_json::Value> = Vec::new();
    if a.what != BenchWhat::Robots {
        use crate::config::PlumeModelKind;
        use crate::plume::gpu::Raster;
        let models: Vec<PlumeModelKind> = match a.model {
            Some(m) => vec![m],
            None => vec![PlumeModelKind::Field, PlumeModelKind::Filaments],
        };
        for model in models {
            let mp = Preset::builtin_with_model(a.preset, model)?;
            for b in &backends {
                let rasters: &[Raster] = match b {
                    Backend::Gpu(_) if a.raster_cull && model == PlumeModelKind::Filaments => {
                        &[Raster::All, Raster::TileCull]
                    }
                    _ => &[Raster::All],
                };
                for &raster in rasters {
                    eprintln!(
                        "measuring plume generation ({model} model) on {} ({raster:?}) ...",
                        b.describe()
                    );
                    let row = bench::plume_generation(b, &mp, a.frames, 12345, raster)
                        .context("plume bench")?;
                    if !a.json {
                        let kernel = row
                            .kernel_seconds
                            .map(|k| format!("; kernels {k:.2} s"))
                            .unwrap_or_default();
                        outln!(
                        "plume   {:<9} {:<6} {:<55} {:>8.1} frames/s {:>10.3e} cell-updates/s ({} frames in {:.2} s, {} CPU-s{kernel}{})",
                        row.model,
                        row.backend,
                        row.adapter,
                        row.frames_per_s,
                        row.cell_updates_per_s,
                        row.frames,
                        row.seconds,
                        row.cpu_seconds.map_or("-".into(), |c| format!("{c:.2}")),
                        row.raster.as_ref().map(|r| format!(", raster {r}")).unwrap_or_default()
                    );
                    }
                    rows.push(serde_json::to_value(row)?);
                }
            }
        }
    }
    if a.what != BenchWhat::Plume {
        let scen = super::common::scenarios(
            &preset,
            &preset.train_seeds,
            a.cache.as_deref(),
            &Backend::Cpu,
        )?;
        let setup = crate::eval::EvalSetup::new(&preset, scen)?;
        // the scalar single-thread baseline, in the same run (batches up to
        // 4096: it is slow by design)
        if a.backends != BenchBackends::Gpu {
            let mut ev = crate::eval::scalar::ScalarEvaluator::new(setup.clone());
            for &batch in a.batches.iter().filter(|&&b| b <= 4096) {
                let batch = batch as usize;
                eprintln!(
                    "measuring robot steps on {} at batch {batch} ...",
                    ev.describe()
                );
                let row =
                    bench::robot_throughput(&mut ev, "cpu-scalar", batch).context("robot bench")?;
                if !a.json {
                    outln!(
                        "robots  {:<10} {:<51} batch {:>7} {:>8.2} M robot-steps/s ({:.2} s{})",
                        row.backend,
                        row.adapter,
                        row.batch,
                        row.robot_steps_per_s / 1e6,
                        row.seconds,
                        per_cpu_s(row.robot_steps_per_cpu_s)
                    );
                }
                rows.push(serde_json::to_value(row)?);
            }
        }
        for b in &backends {
            let mut ev = crate::eval::evaluator(b, setup.clone())?;
            if let (Some(k), false) = (ev.kernel_info(), a.json) {
                outln!(
                    "kernel  robots_step: weights {}, naga loop bounding {}, pipeline and warm-up {:.2} s",
                    k.weights,
                    if k.loop_bounding { "on" } else { "off" },
                    k.pipeline_seconds
                );
            }
            for &batch in &a.batches {
                let batch = batch as usize;
                eprintln!(
                    "measuring robot steps on {} at batch {batch} ...",
                    ev.describe()
                );
                let row =
                    bench::robot_throughput(ev.as_mut(), b.name(), batch).context("robot bench")?;
                if !a.json {
                    let kernel = match (row.kernel_seconds, row.kernel_robot_steps_per_s) {
                        (Some(k), Some(r)) => {
                            format!("; robots_step kernel {k:.3} s, {:.2} M/s", r / 1e6)
                        }
                        _ => String::new(),
                    };
                    outln!(
                        "robots  {:<6} {:<55} batch {:>7} {:>8.2} M robot-steps/s ({:.2} s{}{kernel})",
                        row.backend,
                        row.adapter,
                        row.batch,
                        row.robot_steps_per_s / 1e6,
                        row.seconds,
                        per_cpu_s(row.robot_steps_per_cpu_s)
                    );
                }
                rows.push(serde_json::to_value(row)?);
            }
        }
    }
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&rows)?);
    }
    Ok(())
}

/// `; R M per CPU-second` where the CPU time is known.
fn per_cpu_s(r: Option<f64>) -> String {
    r.map(|r| format!("; {:.2} M per CPU-second", r / 1e6))
        .unwrap_or_default()
}
