//! GA fidelity: the pygmo variant, common random numbers, and
//! their settings in config.toml.

use std::path::Path;

use gpuevo::config::Preset;
use gpuevo::cost::RunResult;
use gpuevo::ctrnn::{self, Genome};
use gpuevo::eval::{EvalSetup, Evaluator, RunPlan};
use gpuevo::ga::{Selection, Variant};
use gpuevo::gpu::Backend;
use gpuevo::protocol::evolve;
use gpuevo::protocol::run_config::{Overrides, RunConfig};
use gpuevo::robot::RobotState;

/// The low preset shortened to runs of `steps` steps, and its config.
fn small(crn: bool, variant: Variant, steps: u32) -> RunConfig {
    let o = Overrides {
        preset: Some(gpuevo::config::PresetKind::Low),
        pop: Some(8),
        runs: Some(3),
        generations: Some(30),
        evolutions: Some(1),
        crn: Some(crn),
        variant: Some(variant),
        ..Default::default()
    };
    let mut cfg = RunConfig::resolve(None, &o).unwrap();
    cfg.preset.plume.frames = steps;
    cfg.preset.robot.steps = steps;
    cfg
}

/// Three copies of one short training scenario.
fn setup(p: &Preset, dir: &Path) -> EvalSetup {
    let s =
        gpuevo::plume::cache::load_or_generate(dir, p, p.train_seeds[0], &Backend::Cpu, |_, _| {})
            .unwrap();
    EvalSetup::new(p, vec![s.clone(), s.clone(), s]).unwrap()
}

fn genome(key: u32) -> Vec<f32> {
    gpuevo::ga::initial_population(1, &ctrnn::all_bounds(), key).remove(0)
}

#[test]
fn crn_gives_identical_genomes_identical_costs() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = small(true, Variant::PaperText, 240);
    let mut ev = gpuevo::eval::cpu::CpuEvaluator::new(setup(&cfg.preset, tmp.path()));
    let (a, b) = (genome(1), genome(2));
    let sets = vec![
        vec![a.clone(), b.clone(), a.clone()],
        vec![a.clone(), a.clone()],
    ];
    let keys = evolve::generation_keys(&cfg, 2, 5);
    let (c, _) = evolve::evaluate_sets(&mut ev, &cfg, &sets, &keys, &Default::default())
        .unwrap()
        .unwrap();
    assert_eq!(c[0][0], c[0][2], "CRN: identical genomes, identical costs");
    assert_eq!(c[1][0], c[1][1]);
    assert_ne!(c[0][0], c[0][1], "different genomes should differ");
    // the plan itself: every genome's run r has the same start, scenario and stream
    let p = RunPlan::common(
        keys[0],
        0..3,
        &[0, 1, 2],
        6,
        gpuevo::eval::StartMode::Random,
        &cfg.preset.robot,
    );
    for (i, r) in p.runs.iter().enumerate() {
        let q = &p.runs[i % 6];
        assert_eq!(
            (r.x0, r.y0, r.psi0, r.scenario, r.stream),
            (q.x0, q.y0, q.psi0, q.scenario, q.stream)
        );
    }
    // without CRN the two copies of a run on their own starts
    let mut cfg2 = cfg.clone();
    cfg2.crn = false;
    let (c, _) = evolve::evaluate_sets(&mut ev, &cfg2, &sets, &keys, &Default::default())
        .unwrap()
        .unwrap();
    assert_ne!(
        c[0][0], c[0][2],
        "without CRN every individual has its own starts"
    );
}

/// A stand-in evaluator: run cost = f(genome) + noise(run), the noise a
/// function of the run's start only, so under CRN all individuals of a
/// generation share it and comparisons are exact.
struct Noisy(EvalSetup);

fn f(g: &Genome) -> f64 {
    g.genes().iter().map(|x| (*x as f64 - 0.5).powi(2)).sum()
}

impl Evaluator for Noisy {
    fn describe(&self) -> String {
        "noisy".into()
    }
    fn setup(&self) -> &EvalSetup {
        &self.0
    }
    fn run_states(&mut self, _: &[Genome], _: &RunPlan) -> gpuevo::Result<Vec<RobotState>> {
        unreachable!()
    }
    fn evaluate(&mut self, genomes: &[Genome], plan: &RunPlan) -> gpuevo::Result<Vec<RunResult>> {
        Ok(plan
            .runs
            .iter()
            .map(|r| RunResult {
                cost: f(&genomes[r.genome as usize]) + 1000.0 * r.x0 as f64,
                d_t: 0.0,
                c_mean: 0.0,
                passed: false,
                ended: false,
                mi_norm: 0.0,
            })
            .collect())
    }
}

#[test]
fn pygmo_best_ever_is_kept_until_a_paired_comparison_beats_it() {
    let tmp = tempfile::tempdir().unwrap();
    for crn in [true, false] {
        let cfg = small(crn, Variant::Pygmo, 120);
        let mut ev = Noisy(setup(&cfg.preset, tmp.path()));
        let mut ck = evolve::initial_state(&cfg);
        let stop = std::sync::atomic::AtomicBool::new(false);
        let done = evolve::run_generations(
            &mut ck,
            &mut ev,
            &stop,
            &mut |_| Ok(()),
            &mut |_, _, _, _, _| {},
        )
        .unwrap();
        assert!(done);
        let st = &ck.evolutions[0];
        let fs: Vec<f64> = st
            .bests
            .iter()
            .map(|b| f(&Genome::new(b.genes.clone()).unwrap()))
            .collect();
        let changes = st
            .bests
            .windows(2)
            .filter(|w| w[0].genes != w[1].genes)
            .count();
        let best_ever = st.best_ever.clone().unwrap();
        assert_eq!(best_ever, st.bests.last().unwrap().genes);
        assert!(
            st.population.contains(&best_ever),
            "the best ever is in the population"
        );
        if crn {
            // paired: the best ever only ever gives way to a truly better genome
            for w in fs.windows(2) {
                assert!(w[1] <= w[0], "best ever got worse under CRN: {fs:?}");
            }
            assert!(changes > 0 && fs.last() < fs.first(), "no progress: {fs:?}");
        }
    }
}

#[test]
fn ga_settings_round_trip_through_config_toml() {
    let o = Overrides {
        variant: Some(Variant::Pygmo),
        selection: Some(Selection::Best20),
        crn: Some(true),
        ..Default::default()
    };
    let cfg = RunConfig::resolve(None, &o).unwrap();
    let text = cfg.to_toml();
    assert!(text.contains("crn = true"), "{text}");
    assert!(text.contains("variant = \"pygmo\""), "{text}");
    assert!(text.contains("selection = \"best20\""), "{text}");
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("c.toml");
    std::fs::write(&p, &text).unwrap();
    let back = RunConfig::resolve(
        Some(RunConfig::from_file(&p).unwrap()),
        &Overrides::default(),
    )
    .unwrap();
    assert_eq!(back, cfg);
    // an old run's config.toml (no such keys) reads as the paper-text GA
    // without CRN, the behaviour it was made with; a user's partial config
    // file without them gets today's defaults
    let old = text
        .lines()
        .filter(|l| {
            !l.starts_with("crn") && !l.starts_with("variant") && !l.starts_with("selection")
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&p, old).unwrap();
    let back = RunConfig::resolve(
        Some(RunConfig::from_run_file(&p).unwrap()),
        &Overrides::default(),
    )
    .unwrap();
    assert_eq!(
        (back.crn, back.ga.variant, back.ga.selection),
        (false, Variant::PaperText, Selection::Roulette)
    );
    let fresh = RunConfig::resolve(
        Some(RunConfig::from_file(&p).unwrap()),
        &Overrides::default(),
    )
    .unwrap();
    assert_eq!(
        (fresh.crn, fresh.ga.variant, fresh.ga.selection),
        (true, Variant::Pygmo, Selection::Best20)
    );
}
