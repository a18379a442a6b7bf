//! The island model's migration schedule and who sends to whom: the
//! [`Topology`], the [`Migration`] of a run's `[migration]` table (absent:
//! independent evolutions) and the ranking of a population by cost that
//! picks the migrants and the individuals they replace. The migration
//! itself is `super::islands::migrate`.

use serde::{Deserialize, Serialize};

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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn ties_rank_deterministically() {
        let c = [1.0, 0.0, 1.0, 0.0];
        assert_eq!(best_indices(&c, 3), vec![1, 3, 0]);
        assert_eq!(worst_indices(&c, 3), vec![2, 0, 3]);
    }
}
