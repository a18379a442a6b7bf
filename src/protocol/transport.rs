//! How the ranks of an island run talk (`super::islands`): the
//! [`Transport`] collectives (one process: [`Solo`]; MPI: `cluster::Mpi`),
//! and the wire format of every message between ranks, little-endian bytes
//! of exact values (floats as their bits): the start message rank 0 sends
//! ([`Start`]), a rank's islands after a generation ([`GenerationMessage`]),
//! and any serialisable list gathered in rank order ([`gather_json`]).

use serde::{Deserialize, Serialize};

use super::state::{BestEntry, GenRow, RunState};
use crate::error::{Error, Result};

/// The collectives the island model needs. Every rank calls every
/// collective in the same order.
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

/// What rank 0 tells the others before any work.
#[derive(Debug)]
pub enum Start {
    /// Run (or resume) from this state.
    Run(Box<RunState>),
    /// The run is finished: nothing to do.
    Finished,
    /// Rank 0 met an error with this exit code (and reported it).
    Failed(i32),
}

impl Start {
    /// `R` + the state as JSON, `F`, or `E` + the exit code.
    pub fn encode(&self) -> Vec<u8> {
        match self {
            Start::Run(st) => {
                let mut m = b"R".to_vec();
                m.extend(serde_json::to_vec(st).expect("run state serialises"));
                m
            }
            Start::Finished => b"F".to_vec(),
            Start::Failed(code) => vec![b'E', *code as u8],
        }
    }

    pub fn decode(msg: &[u8]) -> Result<Start> {
        match msg.first() {
            // serde_json parses f32 and f64 exactly (float_roundtrip): every
            // rank starts from rank 0's bits
            Some(b'R') => serde_json::from_slice(&msg[1..])
                .map(|st| Start::Run(Box::new(st)))
                .map_err(|e| {
                    Error::Input(format!("the run state from MPI rank 0 does not parse: {e}"))
                }),
            Some(b'F') => Ok(Start::Finished),
            Some(b'E') => Ok(Start::Failed(msg.get(1).copied().unwrap_or(1) as i32)),
            _ => Err(Error::Input(
                "an unknown first message from MPI rank 0".into(),
            )),
        }
    }
}

/// One island as a rank sends it after a generation.
#[derive(Clone, Debug, PartialEq)]
pub struct IslandUpdate {
    pub island: usize,
    pub population: Vec<Vec<f32>>,
    pub best_ever: Option<Vec<f32>>,
    pub row: GenRow,
    pub best: BestEntry,
    /// The costs of the new population (they rank it for migration).
    pub costs: Vec<f64>,
}

/// One rank's message after a generation: its robot-steps, whether it was
/// asked to stop, and its islands.
#[derive(Clone, Debug, PartialEq)]
pub struct GenerationMessage {
    pub steps: u64,
    pub stop: bool,
    pub islands: Vec<IslandUpdate>,
}

impl GenerationMessage {
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Wire::default();
        w.u64(self.steps);
        w.u64(self.stop as u64);
        w.u64(self.islands.len() as u64);
        for u in &self.islands {
            w.u64(u.island as u64);
            w.u64(u.population.len() as u64);
            for g in &u.population {
                w.f32s(g);
            }
            match &u.best_ever {
                Some(b) => {
                    w.u64(1);
                    w.f32s(b);
                }
                None => w.u64(0),
            }
            put_row(&mut w, &u.row);
            w.u64(u.best.evolution as u64);
            w.u64(u.best.generation as u64);
            w.f64(u.best.cost);
            w.f32s(&u.best.genes);
            w.f64s(&u.costs);
        }
        w.0
    }

    pub fn decode(m: &[u8]) -> Result<GenerationMessage> {
        let mut r = Reader(m);
        let steps = r.u64()?;
        let stop = r.u64()? != 0;
        let k = r.u64()? as usize;
        let mut islands = Vec::with_capacity(k.min(1024));
        for _ in 0..k {
            let island = r.u64()? as usize;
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
            let costs = r.f64s()?;
            islands.push(IslandUpdate {
                island,
                population,
                best_ever,
                row,
                best,
                costs,
            });
        }
        Ok(GenerationMessage {
            steps,
            stop,
            islands,
        })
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

    #[test]
    fn messages_round_trip_and_truncation_is_an_error() {
        let row = GenRow {
            evolution: 2,
            generation: 7,
            best_cost: -1.5,
            mean_cost: 0.25,
            worst_cost: 3.0,
            best_d_t: 4.0,
            best_c_mean: 0.1,
            best_p_passed: 0.5,
            best_p_within_6m: 0.5,
            best_mi_norm: f64::MIN_POSITIVE,
        };
        let m = GenerationMessage {
            steps: 123,
            stop: true,
            islands: vec![IslandUpdate {
                island: 2,
                population: vec![vec![0.1, -2.0], vec![f32::EPSILON, 1.0]],
                best_ever: Some(vec![0.3, 0.7]),
                row,
                best: BestEntry {
                    evolution: 2,
                    generation: 7,
                    cost: -1.5,
                    genes: vec![0.3, 0.7],
                },
                costs: vec![1.0, -1.5],
            }],
        };
        let bytes = m.encode();
        assert_eq!(GenerationMessage::decode(&bytes).unwrap(), m);
        assert!(GenerationMessage::decode(&bytes[..bytes.len() - 3]).is_err());
        assert!(matches!(
            Start::decode(&Start::Failed(2).encode()),
            Ok(Start::Failed(2))
        ));
        assert!(matches!(
            Start::decode(&Start::Finished.encode()),
            Ok(Start::Finished)
        ));
        assert!(Start::decode(b"X").is_err());
    }
}
