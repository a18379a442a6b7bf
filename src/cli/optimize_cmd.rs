//! `gpuevo moth optimize` and `gpuevo fsm optimize`: the GA over a
//! hand-coded strategy's parameters (`experiments::optimize`), written as a
//! parameter file (`strategies::params`).

use std::path::{Path, PathBuf};

use anyhow::Result;

use super::args::OptimizeArgs;
use super::common::{bar, check_writable, load_preset, scenarios};
use crate::config::Preset;
use crate::eval::EvalSetup;
use crate::experiments::optimize::{self, Objective, OptimizeSettings};
use crate::gpu::Backend;
use crate::strategies::params::{FsmBody, FsmFile, MothFile};
use crate::strategies::StrategyKind;

/// What one optimisation runs, and where missing scenarios are generated.
pub struct Optimize {
    pub settings: OptimizeSettings,
    pub backend: crate::gpu::BackendChoice,
}

impl From<&OptimizeArgs> for Optimize {
    fn from(a: &OptimizeArgs) -> Self {
        Optimize {
            settings: OptimizeSettings {
                generations: a.generations,
                runs: a.runs,
                post_runs: a.post_runs,
                seed: a.seed,
            },
            backend: a.backend,
        }
    }
}

fn training_setup(preset: &Preset, o: &Optimize, cache: Option<&Path>) -> Result<EvalSetup> {
    let train = scenarios(
        preset,
        &preset.train_seeds,
        cache,
        &Backend::resolve(o.backend)?,
    )?;
    Ok(EvalSetup::new(preset, train)?)
}

/// Runs `f` with a progress bar of the GA's generations (`what`: moth, FSM).
fn with_ga_bar<T>(
    what: &str,
    generations: u32,
    f: impl FnOnce(&mut dyn FnMut(usize, f64)) -> T,
) -> T {
    let pb = bar(
        generations as u64,
        &format!("{what} gen {{pos}}/{{len}} [{{bar:20}}] {{msg}} eta {{eta}}"),
        "",
    );
    let out = f(&mut |g, best| {
        pb.set_position(g as u64);
        pb.set_message(format!("best {best:.2}"));
    });
    pb.finish_and_clear();
    out
}

/// Optimises the moth on `preset`'s training scenarios.
pub fn optimize_moth(preset: &Preset, o: &Optimize, cache: Option<&Path>) -> Result<MothFile> {
    let setup = training_setup(preset, o, cache)?;
    Ok(with_ga_bar("moth", o.settings.generations, |progress| {
        optimize::moth_file(&setup, &preset.name, &o.settings, progress)
    }))
}

pub fn print_moth(f: &MothFile) {
    let p = &f.body.params;
    eprintln!(
        "moth ({}): t_m = {:.2} s, v = {:.2} m/s, C_m = {:.1}, turn = {:.1} deg/s (training mean d_T {:.2} m)",
        f.preset, p.t_m, p.v, p.c_m, p.turn_deg_s, f.train_d_t_mean
    );
}

pub fn moth(a: OptimizeArgs) -> Result<()> {
    let preset = load_preset(&a.preset)?;
    if matches!(a.objective, Some(o) if o != optimize::Objective::DT) {
        return Err(crate::error::Error::Input(
            "the moth only follows plumes (paper 2.5): it is optimised for d-t from plume starts"
                .into(),
        )
        .into());
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("moth-{}.json", preset.name)));
    check_writable(&out)?;
    let f = optimize_moth(&preset, &Optimize::from(&a), a.cache.as_deref())?;
    f.save(&out)?;
    print_moth(&f);
    eprintln!("wrote {}", out.display());
    Ok(())
}

pub fn fsm(a: OptimizeArgs) -> Result<()> {
    let preset = load_preset(&a.preset)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("fsm-{}.json", preset.name)));
    check_writable(&out)?;
    let o = Optimize::from(&a);
    let setup = training_setup(&preset, &o, a.cache.as_deref())?;
    let kind = StrategyKind::fsm_for(preset.kind());
    let st = &o.settings;
    let objective = a.objective.unwrap_or(optimize::Objective::P);
    let r = with_ga_bar("FSM", st.generations, |progress| {
        optimize::optimize_fsm(
            &setup,
            kind,
            objective,
            &st.ga(),
            st.runs,
            st.post_runs,
            st.seed,
            progress,
        )
    });
    let d = r.d_t_mean;
    let f = FsmFile::new(
        &preset.name,
        FsmBody::new(kind, r.genes),
        d,
        st.generations as usize,
        st.seed,
    );
    f.save(&out)?;
    let pairs: Vec<String> = f
        .body
        .names
        .iter()
        .zip(&f.body.genes)
        .map(|(n, g)| format!("{n} = {g:.3}"))
        .collect();
    // the objective is minimised; for P it is 1 - P(d_T <= 6 m) + mean d_T / 1000 m
    let score = match objective {
        Objective::P => format!("P(d_T <= 6 m) {:.3}", 1.0 - (r.objective - d / 1000.0)),
        Objective::Cost => format!("mean cost {:.2}", r.objective),
        Objective::DT => format!("mean d_T {:.2} m", r.objective),
    };
    eprintln!(
        "{kind} ({}): {} (training post-evaluation: {score}, mean d_T {d:.2} m)",
        preset.name,
        pairs.join(", "),
    );
    eprintln!("wrote {}", out.display());
    Ok(())
}
