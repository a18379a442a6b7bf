//! Memory estimates, checked before anything large is allocated: a request
//! that would not fit is refused with the estimate and the limit (exit 2)
//! instead of aborting in the allocator after minutes of work.

use crate::config::PlumeParams;
use crate::error::{Error, Result};

/// Bytes of memory the system can still give (Linux `MemAvailable`;
/// `GPUEVO_MEMORY_LIMIT` in bytes overrides it). `None` where unknown.
pub fn available_bytes() -> Option<u64> {
    if let Some(v) = std::env::var("GPUEVO_MEMORY_LIMIT")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        return Some(v);
    }
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Bytes of one scenario in memory: its u8 frames and wind grids, and the
/// CPU backend's tiled copy of them (`eval::frames`: the same bytes of
/// concentration, each wind node with its neighbour, 16 bytes a node).
pub fn scenario_bytes(p: &PlumeParams) -> u64 {
    let n = (p.area as f64 / p.cell as f64).round().max(1.0);
    let span = (p.area + 2.0 * p.border) as f64;
    let wn = (span / p.wind_cell as f64).ceil() + 1.0;
    (p.frames as f64 * (2.0 * n * n + wn * wn * 24.0)) as u64
}

/// Bytes per run of a batch (plan entry, robot state, result, staging).
pub const PER_RUN_BYTES: u64 = 40 + 96 * 3 + 48;

/// Refuses `what` when it needs more than the available memory.
pub fn check(what: &str, need: u64) -> Result<()> {
    if let Some(avail) = available_bytes() {
        if need > avail {
            return Err(Error::Input(format!(
                "{what} needs about {} of memory but {} are available; use a smaller size",
                human(need),
                human(avail)
            )));
        }
    }
    Ok(())
}

/// `1.5 GiB`, `320 MiB`, ...
pub fn human(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= (1u64 << 30) as f64 {
        format!("{:.1} GiB", b / (1u64 << 30) as f64)
    } else {
        format!("{:.0} MiB", b / (1u64 << 20) as f64)
    }
}
