//! `report.md`'s section of one preset, from its [`PresetReport`]: the
//! best robot and the other strategies beside the paper, every evolution,
//! the cost balance of Eq. 12 and its two readings, the typical run, the
//! paper check and the links to the figures. Every table is a
//! `crate::table::Table`.

use super::{EvolutionRow, PresetReport};
use crate::config::PresetKind;
use crate::cost::{Distances, Reading};
use crate::experiments::paper_check;
use crate::paper::paper;
use crate::table::{Cell, Num, Table};

const F2: Num = Num::Fixed(2);
const F3: Num = Num::Fixed(3);

/// The name of the preset's table in the paper.
fn table_name(kind: PresetKind) -> &'static str {
    match kind {
        PresetKind::Low => "Table 1",
        PresetKind::High => "Table 2",
    }
}

/// One preset's section of `report.md`.
pub fn preset_markdown(kind: PresetKind, r: &PresetReport) -> String {
    let name = kind.name();
    let mut s = format!("\n## Preset {name} ({} model)\n\n", r.model);
    s += &summary_table(kind, r).markdown();
    s += &format!(
        "\nEvery evolution (random starts; {}):\n\n",
        paper(kind).evolutions_note
    );
    s += &evolutions_table(r).markdown();
    s += &balance_markdown(kind, r);
    s += &typical_text(r);
    s += &format!(
        "\n### Paper check ({name})\n\n{}\nTables 1-2 as sets (our k-th lowest beside the paper's k-th lowest of each column, \
         beside the rank-paired rows above; not in the share above): {}",
        paper_check::markdown(&r.paper_check),
        paper_check::markdown(&r.paper_check_sets)
    );
    s + &figures_text(name)
}

/// `d (+-s), P`; `- (+--), -` for none.
fn distances(d: Option<&Distances>) -> String {
    let nan = f64::NAN;
    let (m, s, p) = d.map_or((nan, nan, nan), |d| (d.d_t_mean, d.d_t_std, d.p_within_6m));
    format!("{}, {}", F2.pm(m, s), F3.show(p))
}

/// The best robot and the other strategies, ours beside the paper's.
fn summary_table(kind: PresetKind, r: &PresetReport) -> Table {
    let p = &r.paper;
    let pp = paper(kind);
    let nan = f64::NAN;
    let (b, bd, bp) = (&r.best, &r.best.dist, &r.best_plume);
    let paper_moth = distances(Some(&p.moth));
    let rows: [(&str, String, String); 12] = [
        (
            "best evolved robot: C mean",
            F2.show(b.cost_mean),
            F2.show(p.cost),
        ),
        (
            "d_T (+-std), random starts (m)",
            F2.pm(bd.d_t_mean, bd.d_t_std),
            F2.pm(p.random.d_t_mean, p.random.d_t_std),
        ),
        (
            "P(d_T <= 6 m), random starts",
            F3.show(bd.p_within_6m),
            F3.show(p.random.p_within_6m),
        ),
        (
            "I(Q;O4)/H(Q)",
            F3.show(b.mi_norm_mean),
            F3.show(p.mi_norm_mean),
        ),
        (
            "d_T (+-std), plume starts (m)",
            F2.pm(bp.d_t_mean, bp.d_t_std),
            F2.pm(p.plume.d_t_mean, p.plume.d_t_std),
        ),
        (
            "P(d_T <= 6 m), plume starts",
            F3.show(bp.p_within_6m),
            F3.show(p.plume.p_within_6m),
        ),
        (
            "optimised moth, plume starts: d_T, P",
            distances(r.moth.as_ref().map(|m| &m.dist)),
            paper_moth.clone(),
        ),
        (
            "moth with the paper's parameters: d_T, P",
            distances(Some(&r.moth_paper_params.dist)),
            paper_moth,
        ),
        (
            "FSM, random starts: P",
            F3.show(r.fsm.map_or(nan, |f| f.dist.p_within_6m)),
            F3.show(p.fsm_p_within_6m),
        ),
        (
            "bootstrap p (CTRNN closer than moth, plume starts)",
            Num::P.show(r.p_value_ctrnn_vs_moth),
            format!("< {}", p.p_value_below),
        ),
        (
            "wind angle while searching (deg, circular mean +- sd)",
            F2.pm(
                r.wind_angle_mean_deg.unwrap_or(nan),
                r.wind_angle_std_deg.unwrap_or(nan),
            ),
            Num::Fixed(1).pm(pp.wind_angle_deg, pp.analyses.wind_angle_sd_deg),
        ),
        (
            "generalisation map, toroid: mean P",
            F3.show(r.grid_p_mean),
            String::new(),
        ),
    ];
    let mut t = Table::uniform(["", "ours", "paper"], Num::Plain);
    for (what, ours, theirs) in rows {
        t.push(vec![what.into(), ours.into(), theirs.into()]);
    }
    t
}

/// Every evolution's test numbers, random starts.
fn evolutions_table(r: &PresetReport) -> Table {
    let mut t = Table::new([
        ("evolution", Num::Plain),
        ("P(d_T <= 6 m)", F3),
        ("I/H", F3),
        ("C mean", F2),
        ("P plume", F3),
    ]);
    for e in &r.evolutions {
        t.push(vec![
            e.evolution.into(),
            e.dist.p_within_6m.into(),
            e.mi_norm_mean.into(),
            e.cost_mean.into(),
            e.plume_p_within_6m.into(),
        ]);
    }
    t
}

/// The typical successful run and the pool of successes, in one sentence.
fn typical_text(r: &PresetReport) -> String {
    let t = &r.analyses.typical;
    let of = |x: Option<f32>| x.map_or("-".into(), |v| format!("{v:.1}"));
    format!(
        "\nThe typical successful run ({}){}: start {} of {} ({} successes), d_T {} m, I/H {}, first odor at {} s, \
         within 6 m from {} s; over the pool of {} successes: first odor {} s, within 6 m {} s (median).\n",
        t.rule,
        if t.fallback {
            " - none succeeded, so the run that ends nearest the source"
        } else {
            ""
        },
        t.index.map_or("-".into(), |i| i.to_string()),
        t.candidates,
        t.successes,
        F2.opt(t.d_t),
        F2.opt(t.mi_norm),
        of(t.first_odor_s),
        of(t.first_near_s),
        t.pool_runs,
        F2.opt(t.pool_first_odor_s.median),
        F2.opt(t.pool_first_near_s.median),
    )
}

/// The links to every figure of the preset.
fn figures_text(name: &str) -> String {
    format!(
        "\nFigures: [trajectory]({name}/analyses/trace/trajectory.png) ([animation]({name}/analyses/trace/trajectory.gif)), \
         [activations]({name}/analyses/trace/activations.png), \
         [wind angle]({name}/analyses/wind-angle/wind_angle.png) ([every evolution]({name}/analyses/wind-angle/wind_angle_evolutions.png)), \
         [gradient]({name}/analyses/gradient/gradient.png), \
         generalisation maps: [P]({name}/analyses/grid/grid.png), [d_T]({name}/analyses/grid/grid_d_T.png), [classes]({name}/analyses/grid/grid_class.png), \
         infinite world [P]({name}/analyses/grid-infinite/grid.png), [d_T]({name}/analyses/grid-infinite/grid_d_T.png), [classes]({name}/analyses/grid-infinite/grid_class.png), \
         [replacements]({name}/analyses/replace/pool/replace.png), [interval replacements]({name}/analyses/interval-replace/interval_replace.png), \
         [timed puffs]({name}/analyses/puffs/puffs_timed.png) ([turn rate]({name}/analyses/puffs/puffs_timed_turn.png)), \
         [artificial source c = 30]({name}/analyses/puffs/puffs_c30.png), [c = 75]({name}/analyses/puffs/puffs_c75.png), \
         [correlations]({name}/analyses/correlations/correlations.png), \
         [static snapshot]({name}/analyses/static-plume/static_snapshot.png), [static artificial plume]({name}/analyses/static-plume/static_artificial.png), \
         [o4 histogram]({name}/analyses/o4-histogram/o4_histogram.png) ([pool]({name}/analyses/o4-histogram/o4_histogram_pool.png)), \
         [fitness]({name}/evolve/fitness.png), [d_T of every strategy]({name}/compare_cdf.png).\n"
    )
}

/// The cost balance of every evolution (test scenario, random starts):
/// each term of Eq. 12 in cost points, the components behind them, the
/// training cost that chose the champion; then the concentration that
/// Eq. 12 implies for each row of the paper's table.
pub fn balance_markdown(kind: PresetKind, r: &PresetReport) -> String {
    let mut s = String::from(
        "\nCost balance (Eq. 12, test scenario, random starts; terms in cost points, they add up to C): \
         `c` is the mean reading over a run, `passed` the share of runs that came within 6 m, \
         `post C` the champion's mean cost in post-evaluation on the training scenarios, \
         `rerank C` its cost on the fresh training runs of the re-ranking that chose it.\n\n",
    );
    s += &balance_table(r).markdown();
    s += "\nThe paper's table inverted under both readings of Eq. 12 (as printed: c = (d_T - C - 50 passed - 50 P - \
          150 I/H) / 2, where the paper does not report the share passed: `all` assumes every run passed, `ended` \
          only those that ended within 6 m; without the bonuses B1, B2: c = (d_T - C - 150 I/H) / 2):\n\n";
    s += &implied_table(kind, r).markdown();
    s + &readings_markdown(kind, r)
}

/// Each evolution's terms of Eq. 12 and the components behind them.
fn balance_table(r: &PresetReport) -> Table {
    let mut t = Table::new([
        ("evolution", Num::Plain),
        ("C", F2),
        ("d_T", F2),
        ("-2 c", F2),
        ("-50 passed", F2),
        ("-50 P", F2),
        ("-150 I/H", F2),
        ("c", F2),
        ("passed", F3),
        ("P", F3),
        ("I/H", F3),
        ("post C", F2),
        ("rerank C", F2),
        ("c, plume starts", F2),
    ]);
    for e in &r.evolutions {
        let b = &e.balance;
        t.push(vec![
            e.evolution.into(),
            e.cost_mean.into(),
            b.distance.into(),
            b.concentration.into(),
            b.passed.into(),
            b.ended.into(),
            b.identification.into(),
            e.c_mean_mean.into(),
            e.p_passed.into(),
            e.dist.p_within_6m.into(),
            e.mi_norm_mean.into(),
            e.post_cost_mean.into(),
            e.selection_cost_mean.unwrap_or(f64::NAN).into(),
            e.plume_c_mean_mean.into(),
        ]);
    }
    t
}

/// The concentration each row of the paper's table implies.
fn implied_table(kind: PresetKind, r: &PresetReport) -> Table {
    let mut t = Table::new([
        ("paper evolution", Num::Plain),
        ("C", Num::Plain),
        ("d_T", Num::Plain),
        ("P", Num::Plain),
        ("I/H", Num::Plain),
        ("c (all passed)", F2),
        ("c (passed = P)", F2),
        ("c >= 0 possible", Num::Plain),
        ("c without B1, B2", F2),
        ("c >= 0 possible without B1, B2", Num::Plain),
    ]);
    let yes = |b: bool| Cell::from(if b { "yes" } else { "no" });
    for (row, c) in crate::paper::table(kind)
        .iter()
        .zip(&r.paper_implied_c_mean)
    {
        t.push(vec![
            row.robot.into(),
            row.cost.into(),
            row.d_t_mean.into(),
            row.p_within_6m.into(),
            row.mi_norm_mean.into(),
            c.passed_all.into(),
            c.passed_ended.into(),
            yes(c.consistent),
            c.no_bonuses.into(),
            yes(c.consistent_no_bonuses),
        ]);
    }
    t
}

/// Eq. 12's two readings row by row: the paper's rows ranked by C beside
/// our evolution of the same rank, our C as printed and without B1, B2,
/// the c the paper's row implies under each, ours, and the paper check's
/// verdict of that C (which reading it matches).
pub fn readings_markdown(kind: PresetKind, r: &PresetReport) -> String {
    let mut t = Table::new([
        ("rank", Num::Plain),
        ("paper robot", Num::Plain),
        ("paper C", Num::Plain),
        ("our evolution", Num::Plain),
        ("our C as printed", F2),
        ("our C without B1, B2", F2),
        ("paper's c as printed (all passed..passed = P)", Num::Plain),
        ("paper's c without B1, B2", F2),
        ("our c", F2),
        ("verdict", Num::Plain),
    ]);
    let mut pt = crate::paper::table(kind).to_vec();
    pt.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    let mut ev: Vec<&EvolutionRow> = r.evolutions.iter().collect();
    ev.sort_by(|a, b| a.cost_mean.total_cmp(&b.cost_mean));
    for (k, row) in pt.iter().enumerate() {
        let imp = r.paper_implied_c_mean.iter().find(|c| c.robot == row.robot);
        let e = ev.get(k);
        let src = format!("{}, robot {}", table_name(kind), row.robot);
        let verdict = r
            .paper_check
            .iter()
            .find(|c| c.source == src && c.quantity == "C mean")
            .map_or("-".to_string(), |c| match (c.verdict, &c.reading) {
                (paper_check::Verdict::Matched, Some(rd)) => format!("matched ({rd})"),
                (paper_check::Verdict::Inconsistent, _) => "inconsistent in the paper".into(),
                (v, _) => format!("{v:?}").to_lowercase(),
            });
        t.push(vec![
            (k + 1).into(),
            row.robot.into(),
            row.cost.into(),
            e.map(|e| e.evolution).into(),
            e.map(|e| e.balance.total_under(Reading::Printed)).into(),
            e.map(|e| e.balance.total_under(Reading::NoBonuses)).into(),
            imp.map(|c| format!("{}..{}", F2.show(c.passed_all), F2.show(c.passed_ended)))
                .into(),
            imp.map(|c| c.no_bonuses).into(),
            e.map(|e| e.c_mean_mean).into(),
            verdict.into(),
        ]);
    }
    format!(
        "\nEq. 12's two readings (the paper's rows ranked by C beside our evolution of the same rank; \
         evolution minimises the printed form):\n\n{}",
        t.markdown()
    )
}
