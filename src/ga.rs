//! The simple GA of the paper (PyGMO 1.x `sga`, as section 2.4 describes
//! it). It sees genomes as bounded real vectors and costs as numbers to
//! minimise; it knows nothing about robots.
//!
//! One generation, from a population with measured costs:
//! 1. **elitism**: the individual with the lowest cost is copied unchanged;
//! 2. **roulette selection** of `lambda` parents, with replacement, with
//!    P(i) = (max C - C(i)) / sum_j (max C - C(j)) (the worst is never
//!    picked; all costs equal: uniform);
//! 3. every other offspring: a parent drawn uniformly from the selected,
//!    **exponential crossover** with a different selected parent (PyGMO's
//!    operator: from a random gene, copy a contiguous, wrapping run of the
//!    partner's genes, continuing while U < cr; at least one gene; the
//!    paper's P_c = 0.1 is this cr), then **Gaussian mutation**: each gene
//!    with probability P_m gets N(0, (width (ub - lb))^2) added and is clamped
//!    to its bounds.
//!
//! That is the paper's text (`variant = "paper-text"`). The default,
//! `variant = "pygmo"` (with `selection = "best20"`), follows PyGMO 1.x `sga` as its source does
//! (esa/pagmo, `src/algorithm/sga.cpp`): selection fills all mu slots
//! (roulette, or BEST20: the best mu/5 each copied 5 times); every selected
//! chromosome gets exponential crossover with a random other selected one
//! (in place, in slot order); Gaussian mutation of every child; the
//! children are evaluated and compared with the best ever (`bestX`,
//! strictly better replaces it); the best ever replaces the worst child.
//! For a stochastic problem PyGMO then changes the seed and re-evaluates
//! the whole population and the best ever on it, so the best ever only
//! changes when a child beats it on the same seed. [`pygmo_offspring`] and
//! [`pygmo_reinsert`] are those two halves; `protocol::evolve` evaluates
//! between them.
//!
//! Every random draw is a pure function of `(key, generation, counter)`
//! through the counter-based RNG, so a generation is reproducible from the
//! population alone: resuming needs no RNG state.

use serde::{Deserialize, Serialize};

/// Which GA: the paper's text or PyGMO 1.x `sga` as its source runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// Paper 2.4 as written: elite = generation best, roulette picks
    /// `lambda` parents, offspring bred from them.
    #[default]
    PaperText,
    /// PyGMO 1.x `sga`: selection of all mu slots, crossover of every
    /// selected, best-ever elite in place of the worst child, population and
    /// best ever re-evaluated on each generation's seed.
    Pygmo,
}

/// Selection of the `pygmo` variant (PyGMO's `sga.selection`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Selection {
    /// Roulette over all mu slots, P(i) proportional to (max C - C(i)).
    #[default]
    Roulette,
    /// The best mu/5, each copied into 5 slots.
    Best20,
}

/// GA parameters; defaults are the paper's, run as PyGMO's `sga` runs them
/// (variant pygmo, BEST20 selection: the best measured setting, see
/// docs/GA_STUDY.md).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GaParams {
    /// Population size mu.
    pub pop: usize,
    /// Parents selected by roulette, lambda.
    pub lambda: usize,
    /// Individuals copied unchanged (the best).
    pub elite: usize,
    /// Exponential crossover continuation probability (paper: P_c = 0.1).
    pub crossover_rate: f64,
    /// Per-gene mutation probability P_m.
    pub mutation_rate: f64,
    /// Mutation width as a fraction of each gene's range (PyGMO default 0.1).
    pub mutation_width: f64,
    /// Generations.
    pub generations: usize,
    /// The paper's text or PyGMO's `sga`.
    pub variant: Variant,
    /// Selection of the `pygmo` variant (`lambda` and `elite` are the
    /// paper-text variant's; pygmo keeps exactly one best-ever elite).
    pub selection: Selection,
}

impl Default for GaParams {
    fn default() -> Self {
        GaParams {
            pop: 30,
            lambda: 6,
            elite: 1,
            crossover_rate: 0.1,
            mutation_rate: 0.03,
            mutation_width: 0.1,
            generations: 400,
            variant: Variant::Pygmo,
            selection: Selection::Best20,
        }
    }
}

impl GaParams {
    pub fn validate(&self) -> Result<(), String> {
        if self.pop < 2 {
            return Err(format!(
                "the population needs at least 2 individuals (--pop), got {}",
                self.pop
            ));
        }
        if self.lambda < 1 || self.lambda > self.pop {
            return Err(format!(
                "lambda (selected parents) must be in 1..=pop ({}), got {}",
                self.pop, self.lambda
            ));
        }
        if self.elite >= self.pop {
            return Err(format!(
                "elite ({}) must be smaller than the population ({})",
                self.elite, self.pop
            ));
        }
        for (n, v) in [
            ("crossover_rate", self.crossover_rate),
            ("mutation_rate", self.mutation_rate),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(format!("{n} must be a probability in [0, 1], got {v}"));
            }
        }
        if !(self.mutation_width.is_finite() && self.mutation_width >= 0.0) {
            return Err(format!(
                "mutation_width must be >= 0, got {}",
                self.mutation_width
            ));
        }
        if self.generations == 0 {
            return Err("generations must be at least 1".into());
        }
        if self.variant == Variant::Pygmo && self.selection == Selection::Best20 && self.pop < 5 {
            return Err(format!(
                "best20 selection needs a population of at least 5, got {}",
                self.pop
            ));
        }
        Ok(())
    }
}

pub use crate::rng::Draws;

/// Roulette selection of `n` indices (with replacement).
pub fn roulette(costs: &[f64], n: usize, d: &mut Draws) -> Vec<usize> {
    let max = costs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = costs.iter().map(|c| max - c).collect();
    let total: f64 = w.iter().sum();
    (0..n)
        .map(|_| {
            if total.is_nan() || total <= 0.0 {
                return d.below(costs.len());
            }
            let r = d.uniform() * total;
            let mut acc = 0.0;
            for (i, wi) in w.iter().enumerate() {
                acc += wi;
                if r < acc && *wi > 0.0 {
                    return i;
                }
            }
            // rounding at the very end of the wheel: the last individual with weight
            w.iter().rposition(|&x| x > 0.0).unwrap()
        })
        .collect()
}

/// PyGMO's exponential crossover: copies into `child` a contiguous wrapping
/// run of `partner`'s genes from a random start, continuing while U < cr.
/// Returns the run length (at least 1, at most the genome length).
pub fn exponential_crossover(child: &mut [f32], partner: &[f32], cr: f64, d: &mut Draws) -> usize {
    let n = child.len();
    let mut g = d.below(n);
    let mut len = 0;
    loop {
        child[g] = partner[g];
        g = (g + 1) % n;
        len += 1;
        if !(d.uniform() < cr && len < n) {
            break;
        }
    }
    len
}

/// Gaussian mutation with clamping; returns how many genes were mutated.
pub fn gaussian_mutation(
    child: &mut [f32],
    bounds: &[(f32, f32)],
    rate: f64,
    width: f64,
    d: &mut Draws,
) -> usize {
    let mut m = 0;
    for (g, (lo, hi)) in child.iter_mut().zip(bounds) {
        if d.uniform() < rate {
            let sigma = width * (*hi - *lo) as f64;
            *g = ((*g as f64 + d.normal() * sigma) as f32).clamp(*lo, *hi);
            m += 1;
        }
    }
    m
}

/// Index of the lowest cost (first on ties).
pub fn best_index(costs: &[f64]) -> usize {
    let mut b = 0;
    for (i, c) in costs.iter().enumerate() {
        if *c < costs[b] {
            b = i;
        }
    }
    b
}

/// The next population from `pop` with measured `costs`.
pub fn next_generation(
    p: &GaParams,
    pop: &[Vec<f32>],
    costs: &[f64],
    bounds: &[(f32, f32)],
    key: u32,
    generation: u32,
) -> Vec<Vec<f32>> {
    let mut d = Draws::new(key, generation);
    let mut order: Vec<usize> = (0..pop.len()).collect();
    order.sort_by(|&a, &b| {
        costs[a]
            .partial_cmp(&costs[b])
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut next: Vec<Vec<f32>> = order
        .iter()
        .take(p.elite)
        .map(|&i| pop[i].clone())
        .collect();
    let parents = roulette(costs, p.lambda, &mut d);
    while next.len() < p.pop {
        let a = d.below(parents.len());
        let mut child = pop[parents[a]].clone();
        if parents.len() > 1 {
            let mut b = d.below(parents.len() - 1);
            if b >= a {
                b += 1;
            }
            exponential_crossover(&mut child, &pop[parents[b]], p.crossover_rate, &mut d);
        }
        gaussian_mutation(
            &mut child,
            bounds,
            p.mutation_rate,
            p.mutation_width,
            &mut d,
        );
        next.push(child);
    }
    next
}

/// PyGMO `sga` steps 1-3 (selection, crossover, mutation): `pop.len()`
/// children of `pop` with measured `costs`. Draws keyed like
/// [`next_generation`]'s.
pub fn pygmo_offspring(
    p: &GaParams,
    pop: &[Vec<f32>],
    costs: &[f64],
    bounds: &[(f32, f32)],
    key: u32,
    generation: u32,
) -> Vec<Vec<f32>> {
    let mut d = Draws::new(key, generation);
    let np = pop.len();
    let selected: Vec<usize> = match p.selection {
        Selection::Roulette => roulette(costs, np, &mut d),
        Selection::Best20 => {
            let mut order: Vec<usize> = (0..np).collect();
            order.sort_by(|&a, &b| {
                costs[a]
                    .partial_cmp(&costs[b])
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
            let k = (np / 5).max(1);
            (0..np).map(|i| order[i % k]).collect()
        }
    };
    let mut x: Vec<Vec<f32>> = selected.iter().map(|&i| pop[i].clone()).collect();
    // every selected chromosome mates with a uniformly drawn other slot of
    // the selected set, in place and in slot order, as PyGMO does
    for i in 0..np {
        let mut r = d.below(np - 1);
        if r >= i {
            r += 1;
        }
        let mate = x[r].clone();
        exponential_crossover(&mut x[i], &mate, p.crossover_rate, &mut d);
    }
    for child in x.iter_mut() {
        gaussian_mutation(child, bounds, p.mutation_rate, p.mutation_width, &mut d);
    }
    x
}

/// The best individual ever, with its cost measured on the current
/// generation's seed.
#[derive(Clone, Debug, PartialEq)]
pub struct BestEver {
    pub genes: Vec<f32>,
    pub cost: f64,
}

/// PyGMO `sga` steps 4-5: `costs` are the children's, measured on the same
/// seed as `best.cost`. A child strictly better than the best ever replaces
/// it (in slot order); then the best ever replaces the worst child (the
/// first of equal worsts). Returns the next population and the child that
/// became the best ever, if one did.
pub fn pygmo_reinsert(
    mut children: Vec<Vec<f32>>,
    costs: &[f64],
    best: &mut BestEver,
) -> (Vec<Vec<f32>>, Option<usize>) {
    let mut new_best = None;
    for (i, &c) in costs.iter().enumerate() {
        if c < best.cost {
            best.cost = c;
            best.genes = children[i].clone();
            new_best = Some(i);
        }
    }
    children[worst_index(costs)] = best.genes.clone();
    (children, new_best)
}

/// The slot [`pygmo_reinsert`] gives the best ever: the first of equal
/// worst costs.
pub fn worst_index(costs: &[f64]) -> usize {
    let mut worst = 0;
    for (i, &c) in costs.iter().enumerate().skip(1) {
        if costs[worst] < c {
            worst = i;
        }
    }
    worst
}

/// A random initial population within bounds.
pub fn initial_population(n: usize, bounds: &[(f32, f32)], key: u32) -> Vec<Vec<f32>> {
    let mut d = Draws::new(key, u32::MAX);
    (0..n)
        .map(|_| {
            bounds
                .iter()
                .map(|(lo, hi)| lo + (hi - lo) * d.uniform() as f32)
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roulette_distribution() {
        let costs = [10.0, 0.0, 5.0, 10.0]; // weights 0, 10, 5, 0
        let mut d = Draws::new(1, 0);
        let n = 60_000;
        let picks = roulette(&costs, n, &mut d);
        let mut count = [0usize; 4];
        for p in picks {
            count[p] += 1;
        }
        assert_eq!(count[0], 0, "the worst is never picked");
        assert_eq!(count[3], 0, "the worst is never picked");
        let f1 = count[1] as f64 / n as f64;
        assert!((f1 - 2.0 / 3.0).abs() < 0.01, "P(best) {f1}");
        // equal costs: uniform
        let picks = roulette(&[3.0; 5], 50_000, &mut d);
        let mut c = [0usize; 5];
        for p in picks {
            c[p] += 1;
        }
        for v in c {
            assert!((v as f64 / 50_000.0 - 0.2).abs() < 0.01, "{c:?}");
        }
    }

    #[test]
    fn crossover_run_lengths_are_geometric() {
        for cr in [0.1, 0.9] {
            let mut d = Draws::new(2, 0);
            let n = 40_000;
            let mut hist = vec![0usize; 205];
            for _ in 0..n {
                let mut child = vec![0.0f32; 204];
                let partner = vec![1.0f32; 204];
                let len = exponential_crossover(&mut child, &partner, cr, &mut d);
                assert_eq!(
                    child.iter().filter(|&&g| g == 1.0).count(),
                    len,
                    "a contiguous run of the partner's genes"
                );
                hist[len] += 1;
            }
            // P(L = l) = cr^(l-1) (1 - cr)
            for (l, &h) in hist.iter().enumerate().take(5).skip(1) {
                let want = cr.powi(l as i32 - 1) * (1.0 - cr);
                let got = h as f64 / n as f64;
                assert!(
                    (got - want).abs() < 0.01,
                    "cr {cr}: P(L={l}) = {got}, expected {want}"
                );
            }
            let mean = hist.iter().enumerate().map(|(l, c)| l * c).sum::<usize>() as f64 / n as f64;
            assert!(
                (mean - 1.0 / (1.0 - cr)).abs() < 0.05 * (1.0 / (1.0 - cr)),
                "cr {cr}: mean run {mean}"
            );
        }
        // the run wraps around the end of the genome
        let mut d = Draws::new(3, 0);
        let mut wrapped = false;
        for _ in 0..2000 {
            let mut child = vec![0.0f32; 10];
            exponential_crossover(&mut child, &[1.0; 10], 0.9, &mut d);
            if child[0] == 1.0 && child[9] == 1.0 && child.contains(&0.0) {
                wrapped = true;
            }
        }
        assert!(wrapped);
    }

    #[test]
    fn mutation_rate_and_clamping() {
        let bounds = vec![(-2.0f32, 2.0f32); 204];
        let mut d = Draws::new(4, 0);
        let mut mutated = 0;
        let trials = 500;
        for _ in 0..trials {
            let mut g = vec![1.99f32; 204];
            mutated += gaussian_mutation(&mut g, &bounds, 0.03, 0.1, &mut d);
            assert!(
                g.iter().all(|v| (-2.0..=2.0).contains(v)),
                "clamped to bounds"
            );
        }
        let rate = mutated as f64 / (trials * 204) as f64;
        assert!((rate - 0.03).abs() < 0.003, "mutation rate {rate}");
        // width: sigma = 0.1 * 4 = 0.4
        let mut diffs = Vec::new();
        for _ in 0..2000 {
            let mut g = vec![0.0f32; 1];
            gaussian_mutation(&mut g, &bounds[..1], 1.0, 0.1, &mut d);
            diffs.push(g[0] as f64);
        }
        let sd = (diffs.iter().map(|x| x * x).sum::<f64>() / diffs.len() as f64).sqrt();
        assert!((sd - 0.4).abs() < 0.03, "sigma {sd}");
    }

    #[test]
    fn elitism_and_determinism() {
        let p = GaParams {
            pop: 10,
            lambda: 3,
            ..Default::default()
        };
        let bounds = vec![(-2.0f32, 2.0f32); 8];
        let pop = initial_population(10, &bounds, 9);
        let costs: Vec<f64> = (0..10).map(|i| (i as f64 - 4.0).abs()).collect();
        let next = next_generation(&p, &pop, &costs, &bounds, 9, 0);
        assert_eq!(next.len(), 10);
        assert_eq!(next[0], pop[4], "the best is copied unchanged");
        assert_eq!(next, next_generation(&p, &pop, &costs, &bounds, 9, 0));
        assert_ne!(next, next_generation(&p, &pop, &costs, &bounds, 9, 1));
        // GA improves a simple noisy-free quadratic
        let mut pop = initial_population(30, &bounds, 11);
        let f = |g: &Vec<f32>| g.iter().map(|x| (*x as f64 - 1.0).powi(2)).sum::<f64>();
        let start = pop.iter().map(f).fold(f64::INFINITY, f64::min);
        let gp = GaParams {
            generations: 150,
            ..Default::default()
        };
        for gen in 0..150 {
            let c: Vec<f64> = pop.iter().map(f).collect();
            pop = next_generation(&gp, &pop, &c, &bounds, 11, gen);
        }
        let end = pop.iter().map(f).fold(f64::INFINITY, f64::min);
        assert!(end < start * 0.3, "GA did not improve: {start} -> {end}");
    }

    #[test]
    fn pygmo_best_ever_is_kept_until_strictly_beaten() {
        let genes = |v: f32| vec![v; 4];
        let mut best = BestEver {
            genes: genes(9.0),
            cost: 5.0,
        };
        // no child strictly better (a tie does not count): kept, and it
        // replaces the worst child (the first of equal worsts)
        let ch = vec![genes(0.0), genes(1.0), genes(2.0), genes(3.0)];
        let (next, nb) = pygmo_reinsert(ch, &[6.0, 8.0, 5.0, 8.0], &mut best);
        assert_eq!(nb, None);
        assert_eq!(best.genes, genes(9.0));
        assert_eq!(next, vec![genes(0.0), genes(9.0), genes(2.0), genes(3.0)]);
        // a strictly better child becomes the best ever (the first of equal bests)
        let ch = vec![genes(0.0), genes(1.0), genes(2.0), genes(3.0)];
        let (next, nb) = pygmo_reinsert(ch, &[4.0, 4.5, 4.0, 7.0], &mut best);
        assert_eq!(nb, Some(0));
        assert_eq!(
            best,
            BestEver {
                genes: genes(0.0),
                cost: 4.0
            }
        );
        assert_eq!(next[3], genes(0.0), "the best ever replaces the worst");
        assert_eq!(next[0], genes(0.0));
    }

    #[test]
    fn pygmo_offspring_selection() {
        let bounds = vec![(-2.0f32, 2.0f32); 6];
        let pop: Vec<Vec<f32>> = (0..30).map(|i| vec![i as f32 / 20.0; 6]).collect();
        let costs: Vec<f64> = (0..30).map(|i| i as f64).collect();
        // without mutation, children are made of the selected genes only:
        // under best20, those of the best 6
        let p = GaParams {
            variant: Variant::Pygmo,
            selection: Selection::Best20,
            mutation_rate: 0.0,
            ..Default::default()
        };
        let ch = pygmo_offspring(&p, &pop, &costs, &bounds, 5, 0);
        assert_eq!(ch.len(), 30);
        for c in &ch {
            for g in c {
                assert!(*g <= 5.0 / 20.0 + 1e-6, "best20 keeps the best mu/5: {g}");
            }
        }
        assert_eq!(ch, pygmo_offspring(&p, &pop, &costs, &bounds, 5, 0));
        // roulette over all slots: the worst is never selected (nor a mate)
        let p = GaParams {
            variant: Variant::Pygmo,
            mutation_rate: 0.0,
            ..Default::default()
        };
        let ch = pygmo_offspring(&p, &pop, &costs, &bounds, 6, 3);
        for c in &ch {
            assert!(
                c.iter().all(|g| *g < 29.0 / 20.0),
                "the worst is never selected"
            );
        }
    }

    #[test]
    fn validation() {
        assert!(GaParams::default().validate().is_ok());
        assert!(GaParams {
            pop: 1,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .contains("at least 2"));
        assert!(GaParams {
            lambda: 31,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .contains("lambda"));
        assert!(GaParams {
            mutation_rate: f64::NAN,
            ..Default::default()
        }
        .validate()
        .is_err());
        assert!(GaParams {
            crossover_rate: 1.5,
            ..Default::default()
        }
        .validate()
        .is_err());
        assert!(GaParams {
            generations: 0,
            ..Default::default()
        }
        .validate()
        .is_err());
    }
}
