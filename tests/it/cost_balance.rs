//! Eq. 12 adds up: for every run the cost is the weighted sum of its
//! components, each component is what the run's steps give (the mean
//! reading, ever within 6 m, within 6 m at T, I(Q;O4)/H(Q) from the steps'
//! (Q, O4) counts), and a batch's mean cost is the sum of the terms of
//! `cost::Balance` (Eq. 11 is linear), on the CPU and the WGSL backends;
//! under both readings of Eq. 12 (`cost::Reading`: as printed, and without
//! the bonuses B1, B2).

use gpuevo::config::{CostParams, Preset, PresetKind};
use gpuevo::cost::{self, Reading, RunResult};
use gpuevo::ctrnn::random_genomes;
use gpuevo::eval::{
    self, cpu::CpuEvaluator, gpu::GpuEvaluator, EvalSetup, Evaluator, RunPlan, RunSpec,
};
use gpuevo::plume;
use gpuevo::strategies::{run_one, CtrnnController, Env};

use crate::common::{gpu, short_model};

const STEPS: u32 = 240;

fn setup() -> EvalSetup {
    let mut p = Preset::builtin(PresetKind::Low).unwrap();
    p.robot.steps = STEPS;
    let s = plume::cpu::generate(&short_model("low", 31, STEPS), |_| {});
    EvalSetup::new(&p, vec![s]).unwrap()
}

/// Runs that start around the source (some inside 6 m, some outside), so
/// every component takes both values over the batch.
fn plan(setup: &EvalSetup, genomes: u32) -> RunPlan {
    let src = setup.scenarios[0].info.source;
    let mut runs = Vec::new();
    for g in 0..genomes {
        for r in 0..8u32 {
            let i = g * 8 + r;
            runs.push(RunSpec {
                key: 77,
                genome: g,
                scenario: 0,
                x0: src[0] + 1.0 + r as f32 * 1.5,
                y0: src[1] + (r as f32 - 3.5) * 0.8,
                psi0: (i as f32 * 0.7) % std::f32::consts::TAU - std::f32::consts::PI,
                stream: i,
            });
        }
    }
    RunPlan { runs }
}

fn eq12(p: &CostParams, r: &RunResult) -> f64 {
    eq12_no_bonuses(p, r)
        - if r.passed { p.b1 as f64 } else { 0.0 }
        - if r.ended { p.b2 as f64 } else { 0.0 }
}

fn eq12_no_bonuses(p: &CostParams, r: &RunResult) -> f64 {
    p.w_d as f64 * r.d_t - p.w_c as f64 * r.c_mean - p.w_s as f64 * r.mi_norm
}

fn check_batch(setup: &EvalSetup, res: &[RunResult], what: &str) {
    let p = &setup.cost;
    for (i, r) in res.iter().enumerate() {
        assert!(
            (r.cost - eq12(p, r)).abs() < 1e-9,
            "{what} run {i}: cost {} against Eq. 12 of its components {}",
            r.cost,
            eq12(p, r)
        );
        for (reading, want) in [
            (Reading::Printed, eq12(p, r)),
            (Reading::NoBonuses, eq12_no_bonuses(p, r)),
        ] {
            assert!(
                (r.cost_under(p, reading) - want).abs() < 1e-9,
                "{what} run {i}: cost {} under {reading:?} against its components {want}",
                r.cost_under(p, reading)
            );
        }
        assert!(
            !r.ended || r.passed,
            "{what} run {i}: ended without passing"
        );
        assert!((0.0..=1.0).contains(&r.mi_norm) && r.c_mean >= 0.0);
    }
    let s = eval::summarize(res);
    let b = s.balance(p);
    assert!(
        (s.cost_mean - b.total()).abs() < 1e-9 * s.cost_mean.abs().max(1.0),
        "{what}: mean cost {} against the balance {b:?} = {}",
        s.cost_mean,
        b.total()
    );
    let n = res.len() as f64;
    let no_bonuses = res
        .iter()
        .map(|r| r.cost_under(p, Reading::NoBonuses))
        .sum::<f64>()
        / n;
    assert!(
        (no_bonuses - b.total_under(Reading::NoBonuses)).abs() < 1e-9 * no_bonuses.abs().max(1.0),
        "{what}: mean cost without the bonuses {no_bonuses} against the balance's {}",
        b.total_under(Reading::NoBonuses)
    );
    assert_eq!(b.total_under(Reading::Printed), b.total());
    // the batch exercises every term
    assert!(
        s.p_passed > 0.0 && s.p_passed < 1.0,
        "{what}: passed {}",
        s.p_passed
    );
    assert!(s.p_within_6m > 0.0, "{what}: none ended within 6 m");
    assert!(s.c_mean_mean > 0.0 && s.mi_norm_mean > 0.0, "{what}: {s:?}");
}

#[test]
fn cost_components_add_up_for_every_run() {
    let setup = setup();
    let genomes = random_genomes(12, 5);
    let plan = plan(&setup, 12);

    // the scalar runner: every component from the run's own steps
    let env = Env::standard();
    let mut scalar = Vec::new();
    for spec in &plan.runs {
        let mut c = CtrnnController::new(
            &genomes[spec.genome as usize],
            setup.robot_static(),
            setup.robot.cf_init,
        );
        let (r, steps) = run_one(&setup, spec, &mut c, &env, true);
        assert_eq!(steps.len(), STEPS as usize);
        let c_mean = steps.iter().map(|s| s.c as f64).sum::<f64>() / STEPS as f64;
        assert!(
            (r.c_mean - c_mean).abs() < 1e-9,
            "c_mean {} against the steps' {c_mean}",
            r.c_mean
        );
        let r6 = setup.robot.near_radius;
        let mut n = [0u32; 4];
        for s in &steps {
            let q = (s.d <= r6) as usize;
            n[q * 2 + s.o4 as usize] += 1;
        }
        assert!((r.mi_norm - cost::mi_normalised(n)).abs() < 1e-12);
        assert_eq!(r.ended, r.d_t <= r6 as f64);
        assert_eq!(r.passed, r.ended || steps.iter().any(|s| s.d <= r6));
        scalar.push(r);
    }
    check_batch(&setup, &scalar, "scalar runner");

    let mut cpu = CpuEvaluator::new(setup.clone());
    let res = cpu.evaluate(&genomes, &plan).unwrap();
    check_batch(&setup, &res, "CPU backend");

    let ctx = gpu();
    let mut g = GpuEvaluator::new(ctx.clone(), setup.clone()).unwrap();
    let res = g.evaluate(&genomes, &plan).unwrap();
    check_batch(&setup, &res, "WGSL backend");
}
