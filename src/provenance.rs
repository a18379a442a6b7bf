//! Where a result came from: the tool's version and git commit (stamped at
//! build time), the date, and the host. Every results file carries it,
//! together with the backend and adapter that actually ran.

use serde::{Deserialize, Serialize};

/// Provenance of a results file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Provenance {
    pub gpuevo_version: String,
    pub commit: String,
    /// UTC, ISO 8601.
    pub date: String,
    /// The backend that ran (`cpu` or `gpu`) and its adapter description.
    pub backend_used: String,
    pub adapter: String,
    /// The host's CPU model and logical core count.
    pub host_cpu: String,
    pub host_os: String,
}

impl Provenance {
    /// Provenance now, for a run on `backend_used` (`cpu`/`gpu`) described as `adapter`.
    pub fn now(backend_used: &str, adapter: &str) -> Provenance {
        Provenance {
            gpuevo_version: env!("CARGO_PKG_VERSION").into(),
            commit: env!("GPUEVO_COMMIT").into(),
            date: utc_now(),
            backend_used: backend_used.into(),
            adapter: adapter.into(),
            host_cpu: host_cpu(),
            host_os: std::env::consts::OS.into(),
        }
    }
}

fn host_cpu() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let n = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{model} ({n} logical cores)")
}

/// The current UTC time as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc(secs)
}

/// Seconds since 1970 as `YYYY-MM-DDTHH:MM:SSZ` (proleptic Gregorian).
pub fn utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // civil-from-days (H. Hinnant)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = if m <= 2 { y + 1 } else { y };
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_dates() {
        assert_eq!(super::utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(super::utc(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(super::utc(1_765_714_262), "2025-12-14T12:11:02Z");
    }
}
