//! The island model (PaGMO's archipelago): the evolutions of a run are
//! islands that evolve on their own (island i with seed seed + i, exactly
//! as evolution i of `--evolutions`) and, every `every` generations, send
//! copies of their `migrants` best individuals to their neighbours, where
//! they replace the worst.
//!
//! Migration, after generation g when `(g + 1) % every == 0` and a
//! generation follows:
//! 1. every island's population is ranked by the costs that generation
//!    measured for it (the pygmo variant's next population: the children
//!    on the generation's seed, the best ever in the worst child's slot
//!    with its cost on that seed);
//! 2. each island d takes the `migrants` best of every island it receives
//!    from (`Topology::sources`, by ascending source index; all
//!    selections are made before any replacement, as if every island
//!    migrated at the same instant);
//! 3. the incoming individuals, in that order, replace d's worst (the
//!    first incoming replaces the worst, the second the next worst, ...).
//!
//! A migrant's cost: none is carried over. The sender measured it on the
//! sender's seed, which says nothing on the receiver's; the pygmo variant
//! re-evaluates the whole population (and the best ever) on the next
//! generation's seed before it selects, so the migrant is judged on the
//! receiver's seed like everyone else. On that first generation after a
//! migration the best ever is re-chosen as the best of the population and
//! the old best ever on that seed (a migrant that beats the island's best
//! ever takes its place): PaGMO starts `sga.evolve` anew after every
//! migration, with the population's champion as its best, and this is
//! that restart on a seed where the costs are comparable. Between
//! migrations nothing changes: with migration never due, islands equal
//! `--evolutions` byte for byte (tested).
//!
//! Islands need the pygmo GA variant (the paper-text variant has no costs
//! for its next population before it is evaluated).
//!
//! Distribution: the islands are split into contiguous blocks over the
//! ranks of a [`Transport`] ([`share`]); each rank steps its block in one
//! batch, then every rank receives every island's new state
//! ([`after_generation`]), so every rank holds the whole run and migrates
//! identically. The schedule and the ranking are `super::migration`, the
//! messages `super::transport`.

use std::ops::Range;

use super::migration::{best_indices, worst_indices, Migration};
use super::state::{EvoState, RunState};
use super::transport::{GenerationMessage, IslandUpdate, Transport};
use crate::error::{Error, Result};

/// One migration (see the module docs): `costs[i]` ranks the population
/// of island i.
pub fn migrate(states: &mut [EvoState], costs: &[Vec<f64>], m: &Migration) {
    let n = states.len();
    assert_eq!(costs.len(), n, "one cost vector per island");
    let outgoing: Vec<Vec<Vec<f32>>> = states
        .iter()
        .zip(costs)
        .map(|(st, c)| {
            assert_eq!(c.len(), st.population.len(), "one cost per individual");
            best_indices(c, m.migrants as usize)
                .into_iter()
                .map(|i| st.population[i].clone())
                .collect()
        })
        .collect();
    for d in 0..n {
        let incoming: Vec<&Vec<f32>> = m
            .topology
            .sources(d, n)
            .into_iter()
            .flat_map(|s| outgoing[s].iter())
            .collect();
        let worst = worst_indices(&costs[d], incoming.len());
        for (slot, genes) in worst.into_iter().zip(incoming) {
            states[d].population[slot] = genes.clone();
        }
    }
}

/// The islands of `rank` among `size` ranks: contiguous blocks, the first
/// `n % size` ranks one island more.
pub fn share(n: usize, rank: usize, size: usize) -> Range<usize> {
    let base = n / size;
    let extra = n % size;
    let start = rank * base + rank.min(extra);
    start..start + base + usize::from(rank < extra)
}

/// After generation `g` (`st.evolutions[active]` stepped by this rank,
/// `costs` their populations' costs, `steps` their robot-steps, `stop`:
/// this rank was asked to stop): every other rank's islands are brought
/// into `st`, then islands migrate if due. Returns the robot-steps of all
/// islands and whether any rank was asked to stop (every rank gets the
/// same answers).
pub fn after_generation(
    t: &dyn Transport,
    st: &mut RunState,
    g: u32,
    active: Range<usize>,
    costs: Vec<Vec<f64>>,
    steps: u64,
    stop: bool,
) -> Result<(u64, bool)> {
    let n = st.evolutions.len();
    let (all_costs, steps, stop) = if t.size() == 1 {
        (costs, steps, stop)
    } else {
        let mine = GenerationMessage {
            steps,
            stop,
            islands: active
                .clone()
                .zip(costs)
                .map(|(e, costs)| {
                    let s = &st.evolutions[e];
                    IslandUpdate {
                        island: e,
                        population: s.population.clone(),
                        best_ever: s.best_ever.clone(),
                        row: s.rows.last().expect("a generation was recorded").clone(),
                        best: s.bests.last().expect("a generation was recorded").clone(),
                        costs,
                    }
                })
                .collect(),
        };
        let msgs = t.all_gather(&mine.encode())?;
        let mut all_costs = vec![Vec::new(); n];
        let (mut total, mut any) = (0u64, false);
        for (rank, m) in msgs.iter().enumerate() {
            let m = GenerationMessage::decode(m)?;
            total += m.steps;
            any |= m.stop;
            let theirs = share(n, rank, t.size());
            if m.islands.len() != theirs.len() {
                return Err(Error::Input(format!(
                    "rank {rank} stepped {} islands, expected {}",
                    m.islands.len(),
                    theirs.len()
                )));
            }
            for u in m.islands {
                let e = u.island;
                if !theirs.contains(&e) {
                    return Err(Error::Input(format!(
                        "rank {rank} sent island {e}, not one of its own"
                    )));
                }
                if u.row.generation != g || u.best.generation != g {
                    return Err(Error::Input(format!(
                        "rank {rank} sent generation {} of island {e} while this rank is at {g}",
                        u.row.generation
                    )));
                }
                if !active.contains(&e) {
                    let s = &mut st.evolutions[e];
                    s.population = u.population;
                    s.best_ever = u.best_ever;
                    s.rows.push(u.row);
                    s.bests.push(u.best);
                }
                all_costs[e] = u.costs;
            }
        }
        (all_costs, total, any)
    };
    if let Some(m) = st.config.migration {
        if m.due_after(g, st.config.ga.generations) {
            migrate(&mut st.evolutions, &all_costs, &m);
        }
    }
    Ok((steps, stop))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::migration::Topology;

    fn state(pop: Vec<Vec<f32>>) -> EvoState {
        EvoState {
            population: pop,
            rows: Vec::new(),
            bests: Vec::new(),
            best_ever: None,
            restarts: Vec::new(),
        }
    }

    /// A toy cost: the squared distance from the origin.
    fn sphere(g: &[f32]) -> f64 {
        g.iter().map(|&x| (x as f64) * (x as f64)).sum()
    }

    fn toy_islands(n: usize, pop: usize) -> Vec<EvoState> {
        (0..n)
            .map(|i| {
                let key = crate::rng::key_from_seed(100 + i as u64);
                state(crate::ga::initial_population(pop, &[(-2.0, 2.0); 5], key))
            })
            .collect()
    }

    fn costs_of(states: &[EvoState]) -> Vec<Vec<f64>> {
        states
            .iter()
            .map(|s| s.population.iter().map(|g| sphere(g)).collect())
            .collect()
    }

    #[test]
    fn the_best_of_island_i_replaces_the_worst_of_island_i_plus_1() {
        for topology in [
            Topology::Ring,
            Topology::OneWayRing,
            Topology::FullyConnected,
        ] {
            let mut states = toy_islands(4, 8);
            let before = states.clone();
            let costs = costs_of(&states);
            let m = Migration {
                every: 1,
                migrants: 1,
                topology,
            };
            migrate(&mut states, &costs, &m);
            for i in 0..4 {
                let d = (i + 1) % 4;
                let best = &before[i].population[best_indices(&costs[i], 1)[0]];
                assert!(
                    states[d].population.contains(best),
                    "{topology}: the best of island {i} is not in island {d}"
                );
                // the migrants took the worst slots; every other slot is as it was
                let sources = topology.sources(d, 4);
                let worst = worst_indices(&costs[d], sources.len());
                for (k, g) in states[d].population.iter().enumerate() {
                    if !worst.contains(&k) {
                        assert_eq!(g, &before[d].population[k]);
                    }
                }
                // in source order: the first source's best took the worst slot
                let first = &before[sources[0]].population[best_indices(&costs[sources[0]], 1)[0]];
                assert_eq!(&states[d].population[worst[0]], first);
                // the island's own best stays
                let own = &before[d].population[best_indices(&costs[d], 1)[0]];
                assert!(states[d].population.contains(own));
            }
        }
    }

    #[test]
    fn after_a_migration_the_best_cost_spreads_along_the_ring() {
        // island 0 holds a perfect individual; a one-way ring carries it one
        // island further per migration
        let mut states = toy_islands(4, 6);
        states[0].population[3] = vec![0.0; 5];
        let m = Migration {
            every: 1,
            migrants: 1,
            topology: Topology::OneWayRing,
        };
        for step in 1..4 {
            let costs = costs_of(&states);
            migrate(&mut states, &costs, &m);
            for (i, s) in states.iter().enumerate() {
                let has = s.population.iter().any(|g| sphere(g) == 0.0);
                assert_eq!(has, i <= step, "after {step} migrations, island {i}");
            }
        }
    }

    #[test]
    fn shares_cover_every_island_once() {
        for n in 1..20 {
            for size in 1..=n {
                let mut next = 0;
                for r in 0..size {
                    let s = share(n, r, size);
                    assert_eq!(s.start, next);
                    assert!(!s.is_empty());
                    next = s.end;
                }
                assert_eq!(next, n);
            }
        }
    }
}
