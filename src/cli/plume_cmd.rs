//! `gpuevo plume generate | stats | render | calibrate | import`.

use anyhow::Result;

use super::args::{CalibrateArgs, GenerateArgs, ImportArgs, PlumeCmd, RenderArgs, StatsArgs};
use super::common::{check_writable, frames_bar, load_preset, scenarios};
use crate::error::Error;
use crate::gpu::Backend;
use crate::plume::{self, render, stats, PlumeModel, Scenario};

pub fn run(cmd: PlumeCmd) -> Result<()> {
    match cmd {
        PlumeCmd::Generate(a) => generate(a),
        PlumeCmd::Stats(a) => stats_cmd(a),
        PlumeCmd::Render(a) => render_cmd(a),
        PlumeCmd::Calibrate(a) => calibrate(a),
        PlumeCmd::Import(a) => import_cmd(a),
    }
}

fn import_cmd(a: ImportArgs) -> Result<()> {
    use crate::plume::import::{import, read_npy, Conc, Movie, Npy, Wind};
    let preset = load_preset(&a.preset)?;
    check_writable(&a.out)?;
    let conc = read_npy(&a.conc)?;
    let shape: [usize; 3] = conc.shape().try_into().map_err(|_| {
        Error::Input(format!(
            "{}: the concentration movie must have shape (frames, H, W), got {:?}",
            a.conc.display(),
            conc.shape()
        ))
    })?;
    let pair = |flag: &str, v: &[f32]| -> Result<[f32; 2]> {
        match v {
            [a, b] => Ok([*a, *b]),
            _ => Err(Error::Input(format!("--{flag}: expected two numbers A,B")).into()),
        }
    };
    let source = pair("source", &a.source)?;
    let wind_origin = a
        .wind_origin
        .as_deref()
        .map(|v| pair("wind-origin", v))
        .transpose()?;
    let wind_mean = a
        .wind_mean
        .as_deref()
        .map(|v| pair("wind-mean", v))
        .transpose()?;
    let wind_arr = a.wind.as_deref().map(read_npy).transpose()?;
    let wind_vals = wind_arr.as_ref().map(Npy::to_f32);
    let wind = match (&wind_arr, &wind_vals) {
        (Some(w), Some(v)) => match w.shape() {
            [f, h, ww, 2] => Wind::Grid {
                data: v,
                shape: [*f, *h, *ww],
            },
            s => {
                return Err(Error::Input(format!(
                    "{}: the wind must have shape (frames, H', W', 2), got {s:?}",
                    a.wind.as_ref().expect("given").display()
                ))
                .into())
            }
        },
        _ => Wind::Constant(wind_mean.unwrap_or([preset.plume.wind_mean, 0.0])),
    };
    let c = match &conc {
        Npy::U8(_, v) => Conc::U8(v),
        Npy::F32(_, v) => Conc::F32(v),
        Npy::F64(_, v) => Conc::F64(v),
    };
    let mut origin = a.conc.display().to_string();
    if let Some(w) = &a.wind {
        origin += &format!(", wind {}", w.display());
    }
    let movie = Movie {
        conc: c,
        shape,
        wind,
        dt: a.dt,
        cell: a.cell,
        source,
        scale: a.scale,
        looped: a.looped,
        resample: a.resample,
        pad: a.pad,
        border: a.border,
        wind_origin,
        wind_cell: a.wind_cell,
        seed: a.seed,
        origin,
    };
    let s = import(&movie, &preset)?;
    s.save(&a.out)?;
    let imp = s.info.imported.as_ref().expect("imported");
    eprintln!(
        "{}: {} frames of {}x{} cells of {} m (plume area {} m, border {} m), source ({}, {}); time: {}; sensor: u8 = min(255, round(value * {})) (max {}); wind: {}",
        a.out.display(),
        s.info.frames,
        s.info.nx,
        s.info.ny,
        s.info.cell,
        s.info.area,
        s.info.border,
        s.info.source[0],
        s.info.source[1],
        imp.time,
        imp.scale,
        imp.max_in,
        imp.wind
    );
    Ok(())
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
        Backend::Cpu | Backend::CpuFma => {
            plume::cpu::generate(&model, |f| pb.set_position(f as u64))
        }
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
    if a.edge {
        st.edge = Some(stats::edge(&s, threshold, 4.0));
        st.source_sides = Some(stats::source_sides(&s, threshold));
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

/// `301-308,104` -> [301, ..., 308, 104].
pub fn parse_seeds(text: &str) -> std::result::Result<Vec<u64>, String> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let bad =
            || format!("--seeds: cannot read '{part}' (give seeds and ranges like 301-308,104)");
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b): (u64, u64) = (
                    a.trim().parse().map_err(|_| bad())?,
                    b.trim().parse().map_err(|_| bad())?,
                );
                if b < a || b - a > 10_000 {
                    return Err(bad());
                }
                out.extend(a..=b);
            }
            None => out.push(part.parse().map_err(|_| bad())?),
        }
    }
    if out.is_empty() {
        return Err("--seeds: no seed given".into());
    }
    Ok(out)
}

fn calibrate(a: CalibrateArgs) -> Result<()> {
    use crate::experiments::calibrate::{seed_row, Calibration};
    let preset = load_preset(&a.preset)?;
    let seeds = match &a.seeds {
        Some(t) => parse_seeds(t).map_err(Error::Input)?,
        None => vec![preset.test_seed],
    };
    let fsm_genes = match &a.fsm_params {
        Some(p) => {
            let f = crate::strategies::params::FsmFile::load(p)?;
            let want = crate::strategies::StrategyKind::fsm_for(preset.kind());
            if f.body.strategy != want {
                return Err(Error::Input(format!(
                    "{} holds {} parameters but preset {} uses {want}",
                    p.display(),
                    f.body.strategy,
                    preset.name
                ))
                .into());
            }
            Some(f.body.genes)
        }
        None => None,
    };
    let backend = Backend::resolve(a.backend.backend)?;
    let mut rows = Vec::new();
    for &seed in &seeds {
        let s = scenarios(&preset, &[seed], a.cache.as_deref(), &backend)?
            .pop()
            .expect("one scenario");
        let row = seed_row(&preset, s, a.runs, a.seed, fsm_genes.as_deref())?;
        if !super::output::quiet() {
            eprintln!(
                "seed {seed}: moth P {:.3} d_T {:.2} +- {:.2} m, FSM P {:.3}, sensed {:.4} / {:.4}",
                row.moth_p,
                row.moth_d_t_mean,
                row.moth_d_t_std,
                row.fsm_p,
                row.sensed_fraction_area,
                row.sensed_fraction_world
            );
        }
        rows.push(row);
    }
    let cal = Calibration::new(&preset, a.runs, rows);
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&cal)?);
    } else {
        super::output::out(&cal.to_markdown());
    }
    Ok(())
}
