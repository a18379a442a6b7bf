//! MPI transport of the island model (`--features mpi`; rsmpi over the
//! system's MPI, OpenMPI on Debian): the world communicator as a
//! [`Transport`] — all-gather of byte messages, broadcast from rank 0 —
//! and the abort that ends every rank when one fails alone.
//!
//! MPI starts only when the process was launched by an MPI launcher
//! (`mpirun`, `srun` with PMI/PMIx): [`Mpi::from_env`] looks for the
//! variables they set. Otherwise a `--features mpi` build runs as one
//! process, exactly as the default build.

use mpi::datatype::PartitionMut;
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::*;
use mpi::Count;

use crate::error::{Error, Result};
use crate::protocol::transport::Transport;

/// Environment variables MPI launchers set in every rank.
const LAUNCHER_VARS: [&str; 4] = [
    "OMPI_COMM_WORLD_SIZE",
    "PMI_SIZE",
    "PMIX_RANK",
    "MPI_LOCALNRANKS",
];

/// Whether this process was started by an MPI launcher.
pub fn launched_by_mpi() -> bool {
    LAUNCHER_VARS.iter().any(|v| std::env::var_os(v).is_some())
}

/// The MPI world of this process (finalised when dropped).
pub struct Mpi {
    world: SimpleCommunicator,
    // dropped last: MPI_Finalize
    _universe: mpi::environment::Universe,
}

/// Largest piece one collective moves (MPI counts are 32-bit).
const PIECE: usize = 1 << 30;

impl Mpi {
    /// MPI's world when launched by an MPI launcher, else `None`.
    pub fn from_env() -> Result<Option<Mpi>> {
        if !launched_by_mpi() {
            return Ok(None);
        }
        // only the main thread calls MPI (rayon's workers never do)
        let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Funneled)
            .ok_or_else(|| Error::Input("MPI was already initialised in this process".into()))?;
        let world = universe.world();
        Ok(Some(Mpi {
            world,
            _universe: universe,
        }))
    }

    /// Ends every rank of the job with `code` (one rank failed alone; the
    /// others would wait for it forever).
    pub fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }
}

fn count(n: usize) -> Result<Count> {
    Count::try_from(n).map_err(|_| {
        Error::Input(format!(
            "a message of {n} bytes between MPI ranks is too large"
        ))
    })
}

impl Transport for Mpi {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    fn all_gather(&self, mine: &[u8]) -> Result<Vec<Vec<u8>>> {
        let size = self.size();
        let mut counts = vec![0 as Count; size];
        self.world
            .all_gather_into(&count(mine.len())?, &mut counts[..]);
        let total: usize = counts.iter().map(|&c| c as usize).sum();
        let mut displs = Vec::with_capacity(size);
        let mut at = 0usize;
        for &c in &counts {
            displs.push(count(at)?);
            at += c as usize;
        }
        count(total)?;
        let mut buf = vec![0u8; total];
        {
            let mut part = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
            self.world.all_gather_varcount_into(mine, &mut part);
        }
        let mut out = Vec::with_capacity(size);
        let mut at = 0usize;
        for &c in &counts {
            out.push(buf[at..at + c as usize].to_vec());
            at += c as usize;
        }
        Ok(out)
    }

    fn broadcast(&self, bytes: Vec<u8>) -> Result<Vec<u8>> {
        let root = self.world.process_at_rank(0);
        let mut len = bytes.len() as u64;
        root.broadcast_into(&mut len);
        let mut buf = if self.rank() == 0 {
            bytes
        } else {
            vec![0u8; len as usize]
        };
        for piece in buf.chunks_mut(PIECE) {
            root.broadcast_into(piece);
        }
        Ok(buf)
    }
}
