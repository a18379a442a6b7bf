//! `gpuevo plume ...`, `gpuevo adapters` and `gpuevo bench`.

use anyhow::{Context, Result};

use super::common::{check_writable, frames_bar, load_preset};

use super::args::{BenchArgs, GenerateArgs, PlumeCmd, RenderArgs, StatsArgs};
use crate::bench;
use crate::config::Preset;
use crate::error::Error;
use crate::gpu::{self, Backend, BackendChoice};
use crate::plume::{self, render, stats, PlumeModel, Scenario};

pub fn run(cmd: PlumeCmd) -> Result<()> {
    match cmd {
        PlumeCmd::Generate(a) => generate(a),
        PlumeCmd::Stats(a) => stats_cmd(a),
        PlumeCmd::Render(a) => render_cmd(a),
    }
}

fn generate(a: GenerateArgs) -> Result<()> {
    let mut preset = load_preset(&a.preset, a.config.as_deref())?;
    if let Some(f) = a.frames {
        if f == 0 {
            return Err(Error::Input("--frames must be at least 1".into()).into());
        }
        preset.plume.frames = f;
    }
    check_writable(&a.out)?;
    let backend = Backend::resolve(a.backend.backend)?;
    eprintln!("backend: {}", backend.describe());
    let model = PlumeModel::new(&preset, a.seed);
    let pb = frames_bar(
        model.frames() as u64,
        &format!("plume {} seed {}", preset.name, a.seed),
    );
    let t0 = std::time::Instant::now();
    let scenario = match &backend {
        Backend::Cpu => plume::cpu::generate(&model, |f| pb.set_position(f as u64)),
        Backend::Gpu(ctx) => {
            let g = plume::gpu::generate(ctx, &model, |f| pb.set_position(f as u64))?;
            g.download(ctx)?
        }
    };
    pb.finish_and_clear();
    let secs = t0.elapsed().as_secs_f64();
    scenario.save(&a.out)?;
    let st = stats::compute(&scenario, preset.c_thr);
    eprintln!(
        "wrote {} ({} frames of {}x{} in {:.1} s, {:.0} frames/s); sensed fraction at C_thr={}: {:.4}",
        a.out.display(),
        scenario.info.frames,
        scenario.info.nx,
        scenario.info.ny,
        secs,
        scenario.info.frames as f64 / secs,
        preset.c_thr,
        st.sensed_fraction
    );
    Ok(())
}

fn stats_cmd(a: StatsArgs) -> Result<()> {
    let s = Scenario::load(&a.file)?;
    let st = stats::compute(&s, a.threshold);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&st)?);
    } else {
        print!("{}", st.to_text());
    }
    Ok(())
}

fn render_cmd(a: RenderArgs) -> Result<()> {
    let s = Scenario::load(&a.file)?;
    render::check_frame(&s, a.frame)?;
    check_writable(&a.out)?;
    if a.gif {
        render::write_gif(
            &s,
            a.frame,
            a.every,
            a.max_frames,
            a.threshold,
            a.scale,
            &a.out,
        )?;
    } else {
        render::write_png(&s, a.frame, a.threshold, a.scale, &a.out)?;
    }
    eprintln!("wrote {}", a.out.display());
    Ok(())
}

pub fn adapters() -> Result<()> {
    let list = gpu::list_adapters();
    if list.is_empty() {
        println!("no wgpu adapters found");
    }
    for i in &list {
        println!(
            "{:<50} {:?} {:?} driver: {} {}",
            i.name, i.backend, i.device_type, i.driver, i.driver_info
        );
    }
    let auto = Backend::resolve(BackendChoice::Auto)?;
    println!("--backend auto -> {}", auto.describe());
    Ok(())
}

pub fn bench(a: BenchArgs) -> Result<()> {
    let preset = Preset::builtin(&a.preset)?;
    if a.frames == 0 || a.batches.contains(&0) {
        return Err(
            Error::Input("--frames and every --batches value must be at least 1".into()).into(),
        );
    }
    let mut backends = Vec::new();
    if a.backends != "gpu" {
        backends.push(Backend::Cpu);
    }
    if a.backends != "cpu" {
        match Backend::resolve(BackendChoice::Gpu) {
            Ok(b) => backends.push(b),
            Err(e) if a.backends == "all" => eprintln!("no gpu rows: {e}"),
            Err(e) => return Err(e.into()),
        }
    }
    let mut rows: Vec<serde_json::Value> = Vec::new();
    if a.what != "robots" {
        for b in &backends {
            eprintln!("measuring plume generation on {} ...", b.describe());
            let row =
                bench::plume_generation(b, &preset, a.frames, 12345).context("plume bench")?;
            if !a.json {
                println!(
                    "plume   {:<6} {:<55} {:>8.1} frames/s {:>10.3e} cell-updates/s ({} frames in {:.2} s)",
                    row.backend, row.adapter, row.frames_per_s, row.cell_updates_per_s, row.frames, row.seconds
                );
            }
            rows.push(serde_json::to_value(row)?);
        }
    }
    if a.what != "plume" {
        let scen = super::common::scenarios(
            &preset,
            &preset.train_seeds,
            a.cache.as_deref(),
            &Backend::Cpu,
        )?;
        let setup = crate::eval::EvalSetup::new(&preset, scen)?;
        for b in &backends {
            let mut ev = crate::eval::evaluator(b, setup.clone())?;
            for &batch in &a.batches {
                eprintln!(
                    "measuring robot steps on {} at batch {batch} ...",
                    ev.describe()
                );
                let row =
                    bench::robot_throughput(ev.as_mut(), b.name(), batch).context("robot bench")?;
                if !a.json {
                    println!(
                        "robots  {:<6} {:<55} batch {:>7} {:>8.2} M robot-steps/s ({:.2} s)",
                        row.backend,
                        row.adapter,
                        row.batch,
                        row.robot_steps_per_s / 1e6,
                        row.seconds
                    );
                }
                rows.push(serde_json::to_value(row)?);
            }
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    }
    Ok(())
}
