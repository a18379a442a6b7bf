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
//!    from ([`Topology::sources`], by ascending source index; all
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
//! identically. One process is the [`Solo`] transport; MPI is
//! `cluster::Mpi` (`--features mpi`).

use std::ops::Range;

use serde::{Deserialize, Serialize};

use super::checkpoint::{BestEntry, Checkpoint, EvoState, GenRow};
use crate::error::{Error, Result};

/// Who sends migrants to whom.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Topology {
    /// PaGMO's `ring`: island i exchanges with i - 1 and i + 1 (wrapping),
    /// both directions.
    Ring,
    /// PaGMO's `one_way_ring`: island i sends to i + 1 only (wrapping).
    OneWayRing,
    /// Every island sends to every other.
    FullyConnected,
}

impl std::fmt::Display for Topology {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(match self {
            Topology::Ring => "ring",
            Topology::OneWayRing => "one-way-ring",
            Topology::FullyConnected => "fully-connected",
        })
    }
}

impl Topology {
    /// The islands island `d` of `n` receives migrants from, ascending.
    pub fn sources(self, d: usize, n: usize) -> Vec<usize> {
        if n < 2 {
            return Vec::new();
        }
        let prev = (d + n - 1) % n;
        let next = (d + 1) % n;
        let mut v = match self {
            Topology::Ring => vec![prev, next],
            Topology::OneWayRing => vec![prev],
            Topology::FullyConnected => (0..n).filter(|&s| s != d).collect(),
        };
        v.sort_unstable();
        v.dedup();
        v
    }

    /// The most islands one island receives from.
    pub fn max_in_degree(self, n: usize) -> usize {
        (0..n).map(|d| self.sources(d, n).len()).max().unwrap_or(0)
    }
}

/// The migration schedule of an island run (`[migration]` in config.toml;
/// absent: independent evolutions).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Migration {
    /// Migrate after every this many generations.
    pub every: u32,
    /// Individuals every island sends to each island it sends to.
    pub migrants: u32,
    pub topology: Topology,
}

/// `--islands N` without the other migration flags.
pub const DEFAULT_MIGRATION: Migration = Migration {
    every: 10,
    migrants: 1,
    topology: Topology::Ring,
};

impl Migration {
    /// Whether islands migrate after generation `g` of a run of `generations`.
    pub fn due_after(&self, g: u32, generations: usize) -> bool {
        (g + 1).is_multiple_of(self.every) && ((g + 1) as usize) < generations
    }

    /// Whether generation `g` is the first after a migration.
    pub fn follows(&self, g: u32) -> bool {
        g > 0 && g.is_multiple_of(self.every)
    }

    /// Checks the schedule against the run: every island keeps at least one
    /// individual of its own.
    pub fn validate(&self, islands: u32, pop: usize) -> std::result::Result<(), String> {
        if self.every == 0 {
            return Err("--migrate-every must be at least 1".into());
        }
        if self.migrants == 0 {
            return Err("--migrants must be at least 1".into());
        }
        let incoming = self.migrants as usize * self.topology.max_in_degree(islands as usize);
        if incoming >= pop {
            return Err(format!(
                "{} migrants from each of up to {} neighbours ({}) would replace {incoming} of an island's {pop} individuals: at most {} may arrive (lower --migrants, or use another --topology)",
                self.migrants,
                self.topology.max_in_degree(islands as usize),
                self.topology,
                pop - 1
            ));
        }
        Ok(())
    }
}

/// Indices of the `m` lowest costs, best first (ties: lower index first).
pub fn best_indices(costs: &[f64], m: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]).then(a.cmp(&b)));
    order.truncate(m);
    order
}

/// Indices of the `m` highest costs, worst first (ties: higher index first).
pub fn worst_indices(costs: &[f64], m: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]).then(b.cmp(&a)));
    order.truncate(m);
    order
}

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

/// The collectives the island model needs (one process: [`Solo`]; MPI:
/// `cluster::Mpi`). Every rank calls every collective in the same order.
pub trait Transport {
    fn rank(&self) -> usize;
    fn size(&self) -> usize;
    /// Every rank's `mine`, in rank order.
    fn all_gather(&self, mine: &[u8]) -> Result<Vec<Vec<u8>>>;
    /// Rank 0's `bytes` on every rank (other ranks' argument is ignored).
    fn broadcast(&self, bytes: Vec<u8>) -> Result<Vec<u8>>;
}

/// One process holding every island.
pub struct Solo;

impl Transport for Solo {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_gather(&self, mine: &[u8]) -> Result<Vec<Vec<u8>>> {
        Ok(vec![mine.to_vec()])
    }
    fn broadcast(&self, bytes: Vec<u8>) -> Result<Vec<u8>> {
        Ok(bytes)
    }
}

/// Little-endian bytes of exact values (floats as their bits), for the
/// messages between ranks.
#[derive(Default)]
struct Wire(Vec<u8>);

impl Wire {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn f32s(&mut self, v: &[f32]) {
        self.u64(v.len() as u64);
        for x in v {
            self.0.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for &x in v {
            self.f64(x);
        }
    }
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8]> {
        if self.0.len() < n {
            return Err(Error::Input(
                "a message between MPI ranks is truncated (do all ranks run the same gpuevo?)"
                    .into(),
            ));
        }
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        Ok(a)
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn len(&mut self) -> Result<usize> {
        let n = self.u64()? as usize;
        if n > self.0.len() {
            return Err(Error::Input(
                "a message between MPI ranks is corrupt (a length past its end)".into(),
            ));
        }
        Ok(n)
    }
    fn f32s(&mut self) -> Result<Vec<f32>> {
        let n = self.len()?;
        let b = self.take(4 * n)?;
        Ok(b.chunks_exact(4)
            .map(|c| f32::from_bits(u32::from_le_bytes(c.try_into().expect("4 bytes"))))
            .collect())
    }
    fn f64s(&mut self) -> Result<Vec<f64>> {
        let n = self.len()?;
        (0..n).map(|_| self.f64()).collect()
    }
}

fn put_row(w: &mut Wire, r: &GenRow) {
    w.u64(r.evolution as u64);
    w.u64(r.generation as u64);
    for v in [
        r.best_cost,
        r.mean_cost,
        r.worst_cost,
        r.best_d_t,
        r.best_c_mean,
        r.best_p_passed,
        r.best_p_within_6m,
        r.best_mi_norm,
    ] {
        w.f64(v);
    }
}

fn get_row(r: &mut Reader) -> Result<GenRow> {
    Ok(GenRow {
        evolution: r.u64()? as u32,
        generation: r.u64()? as u32,
        best_cost: r.f64()?,
        mean_cost: r.f64()?,
        worst_cost: r.f64()?,
        best_d_t: r.f64()?,
        best_c_mean: r.f64()?,
        best_p_passed: r.f64()?,
        best_p_within_6m: r.f64()?,
        best_mi_norm: r.f64()?,
    })
}

/// One rank's message after a generation: its robot-steps, whether it was
/// asked to stop, and per island of its block the new population, best
/// ever, the generation's row and best, and the population's costs.
fn encode(
    ck: &Checkpoint,
    active: &Range<usize>,
    costs: &[Vec<f64>],
    steps: u64,
    stop: bool,
) -> Vec<u8> {
    let mut w = Wire::default();
    w.u64(steps);
    w.u64(stop as u64);
    w.u64(active.len() as u64);
    for (e, c) in active.clone().zip(costs) {
        let st = &ck.evolutions[e];
        w.u64(e as u64);
        w.u64(st.population.len() as u64);
        for g in &st.population {
            w.f32s(g);
        }
        match &st.best_ever {
            Some(b) => {
                w.u64(1);
                w.f32s(b);
            }
            None => w.u64(0),
        }
        let row = st.rows.last().expect("a generation was recorded");
        put_row(&mut w, row);
        let best = st.bests.last().expect("a generation was recorded");
        w.u64(best.evolution as u64);
        w.u64(best.generation as u64);
        w.f64(best.cost);
        w.f32s(&best.genes);
        w.f64s(c);
    }
    w.0
}

/// After generation `g` (`ck.evolutions[active]` stepped by this rank,
/// `costs` their populations' costs, `steps` their robot-steps, `stop`:
/// this rank was asked to stop): every other rank's islands are brought
/// into `ck`, then islands migrate if due. Returns the robot-steps of all
/// islands and whether any rank was asked to stop (every rank gets the
/// same answers).
pub fn after_generation(
    t: &dyn Transport,
    ck: &mut Checkpoint,
    g: u32,
    active: Range<usize>,
    costs: Vec<Vec<f64>>,
    steps: u64,
    stop: bool,
) -> Result<(u64, bool)> {
    let n = ck.evolutions.len();
    let (all_costs, steps, stop) = if t.size() == 1 {
        (costs, steps, stop)
    } else {
        let msgs = t.all_gather(&encode(ck, &active, &costs, steps, stop))?;
        let mut all_costs = vec![Vec::new(); n];
        let (mut total, mut any) = (0u64, false);
        for (rank, m) in msgs.iter().enumerate() {
            let mut r = Reader(m);
            total += r.u64()?;
            any |= r.u64()? != 0;
            let k = r.u64()? as usize;
            let theirs = share(n, rank, t.size());
            if k != theirs.len() {
                return Err(Error::Input(format!(
                    "rank {rank} stepped {k} islands, expected {}",
                    theirs.len()
                )));
            }
            for _ in 0..k {
                let e = r.u64()? as usize;
                if !theirs.contains(&e) {
                    return Err(Error::Input(format!(
                        "rank {rank} sent island {e}, not one of its own"
                    )));
                }
                let np = r.u64()? as usize;
                let population = (0..np).map(|_| r.f32s()).collect::<Result<Vec<_>>>()?;
                let best_ever = match r.u64()? {
                    0 => None,
                    _ => Some(r.f32s()?),
                };
                let row = get_row(&mut r)?;
                let best = BestEntry {
                    evolution: r.u64()? as u32,
                    generation: r.u64()? as u32,
                    cost: r.f64()?,
                    genes: r.f32s()?,
                };
                let c = r.f64s()?;
                if row.generation != g || best.generation != g {
                    return Err(Error::Input(format!(
                        "rank {rank} sent generation {} of island {e} while this rank is at {g}",
                        row.generation
                    )));
                }
                if !active.contains(&e) {
                    let st = &mut ck.evolutions[e];
                    st.population = population;
                    st.best_ever = best_ever;
                    st.rows.push(row);
                    st.bests.push(best);
                }
                all_costs[e] = c;
            }
        }
        (all_costs, total, any)
    };
    if let Some(m) = ck.config.migration {
        if m.due_after(g, ck.config.ga.generations) {
            migrate(&mut ck.evolutions, &all_costs, &m);
        }
    }
    Ok((steps, stop))
}

/// Every rank's `items` (JSON-serialisable), concatenated in rank order.
pub fn gather_json<T: Serialize + for<'de> Deserialize<'de>>(
    t: &dyn Transport,
    items: Vec<T>,
) -> Result<Vec<T>> {
    if t.size() == 1 {
        return Ok(items);
    }
    let mine = serde_json::to_vec(&items).expect("serialises");
    let mut out = Vec::new();
    for (rank, m) in t.all_gather(&mine)?.iter().enumerate() {
        let v: Vec<T> = serde_json::from_slice(m).map_err(|e| {
            Error::Input(format!(
                "the message of MPI rank {rank} does not parse: {e}"
            ))
        })?;
        out.extend(v);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(pop: Vec<Vec<f32>>) -> EvoState {
        EvoState {
            population: pop,
            rows: Vec::new(),
            bests: Vec::new(),
            best_ever: None,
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
    fn neighbours_and_schedule() {
        assert_eq!(Topology::Ring.sources(0, 5), vec![1, 4]);
        assert_eq!(Topology::Ring.sources(0, 2), vec![1]);
        assert_eq!(Topology::OneWayRing.sources(0, 5), vec![4]);
        assert_eq!(Topology::FullyConnected.sources(2, 4), vec![0, 1, 3]);
        assert!(Topology::Ring.sources(0, 1).is_empty());
        let m = DEFAULT_MIGRATION;
        assert!(m.due_after(9, 400) && !m.due_after(10, 400) && !m.due_after(399, 400));
        assert!(m.follows(10) && !m.follows(0) && !m.follows(11));
        assert!(m.validate(6, 30).is_ok());
        let full = Migration {
            every: 5,
            migrants: 3,
            topology: Topology::FullyConnected,
        };
        let e = full.validate(12, 30).unwrap_err();
        assert!(e.contains("33 of an island's 30"), "{e}");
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

    #[test]
    fn ties_rank_deterministically() {
        let c = [1.0, 0.0, 1.0, 0.0];
        assert_eq!(best_indices(&c, 3), vec![1, 3, 0]);
        assert_eq!(worst_indices(&c, 3), vec![2, 0, 3]);
    }
}
