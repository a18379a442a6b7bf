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
    // (robot rows only: the plume has no multiply-adds to fuse)
    let fma = a.fma && a.backends != BenchBackends::Gpu;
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
                        outln!("{}", row.text());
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
                    outln!("{}", row.text());
                }
                rows.push(serde_json::to_value(row)?);
            }
        }
        let fused = fma.then_some(Backend::CpuFma);
        for b in backends.iter().chain(&fused) {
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
                    outln!("{}", row.text());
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
