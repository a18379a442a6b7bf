//! `gpuevo plume generate | stats | render`.

use anyhow::Result;

use super::args::{GenerateArgs, PlumeCmd, RenderArgs, StatsArgs};
use super::common::{check_writable, frames_bar, load_preset};
use crate::error::Error;
use crate::gpu::Backend;
use crate::plume::{self, render, stats, PlumeModel, Scenario};

pub fn run(cmd: PlumeCmd) -> Result<()> {
    match cmd {
        PlumeCmd::Generate(a) => generate(a),
        PlumeCmd::Stats(a) => stats_cmd(a),
        PlumeCmd::Render(a) => render_cmd(a),
    }
}

fn generate(a: GenerateArgs) -> Result<()> {
    let mut preset = load_preset(&a.preset)?;
    if let Some(f) = a.frames {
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
    // the threshold the scenario's preset senses with, unless given
    let threshold = a.threshold.unwrap_or_else(|| {
        crate::config::PresetKind::from_name(&s.info.preset)
            .and_then(|k| crate::config::Preset::builtin(k).ok())
            .map_or(0, |p| p.c_thr)
    });
    let mut st = stats::compute(&s, threshold);
    if a.by_x {
        st.by_x = Some(stats::by_x(&s, threshold, 8.0));
    }
    if let Some(r) = a.near {
        if !(r.is_finite() && r > 0.0) {
            return Err(
                Error::Input(format!("--near must be a positive radius in m, got {r}")).into(),
            );
        }
        st.near = Some(stats::near(&s, threshold, r));
    }
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&st)?);
    } else {
        super::output::out(&st.to_text());
    }
    Ok(())
}

fn render_cmd(a: RenderArgs) -> Result<()> {
    let s = Scenario::load(&a.file)?;
    render::check_frame(&s, a.frame)?;
    check_writable(&a.out)?;
    let gif = a.gif
        || a.out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("gif"));
    if gif {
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
