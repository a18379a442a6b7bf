//! The live state of a run: after every generation, the populations of
//! every evolution, their per-generation rows and best genomes so far, the
//! next generation to run and the robot-steps simulated. The GA's
//! randomness is a pure function of (seed, evolution, generation), so this
//! is all a resumed run needs to continue exactly as an uninterrupted one.
//! Its file format is `super::checkpoint`; the island model
//! (`super::islands`) brings every rank's islands into it.

use serde::{Deserialize, Serialize};

use super::run_config::RunConfig;
use crate::ctrnn::Genome;

/// One row of `generations.csv`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GenRow {
    pub evolution: u32,
    pub generation: u32,
    pub best_cost: f64,
    pub mean_cost: f64,
    pub worst_cost: f64,
    #[serde(rename = "best_d_T")]
    pub best_d_t: f64,
    pub best_c_mean: f64,
    pub best_p_passed: f64,
    pub best_p_within_6m: f64,
    pub best_mi_norm: f64,
}

/// A generation's best individual (one line of `best_per_generation.jsonl`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct BestEntry {
    pub evolution: u32,
    pub generation: u32,
    pub cost: f64,
    pub genes: Vec<f32>,
}

/// One evolution (island) of a run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EvoState {
    pub population: Vec<Vec<f32>>,
    pub rows: Vec<GenRow>,
    pub bests: Vec<BestEntry>,
    /// The `pygmo` variant's best ever (`bestX`), re-evaluated with the
    /// population every generation; `None` before generation 0 and for the
    /// paper-text variant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best_ever: Option<Vec<f32>>,
    /// Generations after which the evolution started again from a fresh
    /// population (`super::restart`; empty without restarts).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub restarts: Vec<u32>,
}

/// The whole run between two generations.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunState {
    pub next_generation: u32,
    pub config: RunConfig,
    pub evolutions: Vec<EvoState>,
    /// Robot-steps simulated so far (for the summary).
    pub robot_steps: u64,
}

impl RunState {
    /// The contents agree with each other and the configuration: every
    /// evolution has `pop` valid genomes (length and bounds) and exactly one
    /// row and one best per finished generation, in order.
    pub fn validate(&self) -> std::result::Result<(), String> {
        let cfg = &self.config;
        cfg.validate().map_err(|e| e.to_string())?;
        let g = self.next_generation as usize;
        if g > cfg.ga.generations {
            return Err(format!(
                "next generation {g} is past the run's {} generations",
                cfg.ga.generations
            ));
        }
        if self.evolutions.len() != cfg.evolutions as usize {
            return Err(format!(
                "it holds {} evolutions but the configuration has {}",
                self.evolutions.len(),
                cfg.evolutions
            ));
        }
        for (e, st) in self.evolutions.iter().enumerate() {
            if st.population.len() != cfg.ga.pop {
                return Err(format!(
                    "the population of evolution {e} has {} individuals but the configuration says pop = {}",
                    st.population.len(),
                    cfg.ga.pop
                ));
            }
            for (i, genes) in st.population.iter().enumerate() {
                Genome::new(genes.clone())
                    .map_err(|m| format!("evolution {e}, individual {i}: {m}"))?;
            }
            if st.rows.len() != g || st.bests.len() != g {
                return Err(format!(
                    "evolution {e} records {} generation rows and {} bests, but the next generation is {g}",
                    st.rows.len(),
                    st.bests.len()
                ));
            }
            for (k, (r, b)) in st.rows.iter().zip(&st.bests).enumerate() {
                if r.generation as usize != k
                    || b.generation as usize != k
                    || r.evolution as usize != e
                    || b.evolution as usize != e
                {
                    return Err(format!(
                        "evolution {e}: entry {k} is labelled evolution {} generation {}",
                        r.evolution, r.generation
                    ));
                }
                Genome::new(b.genes.clone())
                    .map_err(|m| format!("evolution {e}, best of generation {k}: {m}"))?;
            }
        }
        Ok(())
    }

    /// Whether every generation has run.
    pub fn evolved(&self) -> bool {
        self.next_generation as usize == self.config.ga.generations
    }
}
