//! Small file helpers every writer uses: atomic writes (temporary file,
//! fsync, rename), CRC-32 checksums in the project's hex form, advisory
//! locks on run folders and cache entries (released by the OS when the
//! process ends, however it ends), and messages to stderr that never panic
//! ([`stderr_write`], behind the crate's `eprintln!`), and framed files
//! ([`write_framed`], [`read_framed`]): a JSON header line and a body the
//! header's CRC-32 covers (run checkpoints, reproduce's stage files).

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// Writes a message to stderr and ignores a failure: a closed stderr
/// (`gpuevo ... 2>&1 | head -1`) must not end a computation with a panic,
/// as `std::eprintln!` would. Every `eprintln!` of the crate is this
/// (the macro of `src/lib.rs`).
pub fn stderr_write(args: std::fmt::Arguments<'_>) {
    let _ = std::io::stderr().lock().write_fmt(args);
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, fsync,
/// then rename over the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(Error::io(
            path,
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("folder {} does not exist", dir.display()),
            ),
        ));
    }
    let name = path
        .file_name()
        .ok_or_else(|| Error::Input(format!("{} is not a file path", path.display())))?;
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// The lock file of a run folder.
pub const DIR_LOCK: &str = ".gpuevo.lock";

/// An exclusive advisory lock, held while the value lives.
#[derive(Debug)]
pub struct Lock {
    _file: std::fs::File,
}

fn open_lock_file(path: &Path) -> Result<std::fs::File> {
    std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(path)
        .map_err(|e| Error::io(path, e))
}

/// Locks run folder `dir` (which must exist) for this process, or says who
/// holds it. The lock file records the holder's pid.
pub fn lock_dir(dir: &Path) -> Result<Lock> {
    let path = dir.join(DIR_LOCK);
    let mut file = open_lock_file(&path)?;
    match file.try_lock() {
        Ok(()) => {
            let _ = file.set_len(0);
            let _ = writeln!(file, "{}", std::process::id());
            Ok(Lock { _file: file })
        }
        Err(std::fs::TryLockError::WouldBlock) => {
            let holder = std::fs::read_to_string(&path).unwrap_or_default();
            Err(Error::Input(format!(
                "{} is in use by another gpuevo process (pid {}): wait for it to finish, or choose another --out",
                dir.display(),
                holder.trim()
            )))
        }
        Err(std::fs::TryLockError::Error(e)) => Err(Error::io(&path, e)),
    }
}

/// Locks `path` (a lock file beside a shared file, e.g. a cache entry),
/// waiting while another process holds it.
pub fn lock_file_blocking(path: &Path) -> Result<Lock> {
    let file = open_lock_file(path)?;
    file.lock().map_err(|e| Error::io(path, e))?;
    Ok(Lock { _file: file })
}

/// Removes temporary files `write_atomic` left in `dir` for `name` (every
/// name when `None`); call it only while holding the lock that guards those
/// files, so no live writer owns them. Returns how many were removed.
pub fn remove_stale_temps(dir: &Path, name: Option<&str>) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut n = 0;
    for e in entries.flatten() {
        let f = e.file_name().to_string_lossy().to_string();
        let ours = f.starts_with('.')
            && f.ends_with(".tmp")
            && name.is_none_or(|nm| f.starts_with(&format!(".{nm}.")));
        if ours && std::fs::remove_file(e.path()).is_ok() {
            n += 1;
        }
    }
    n
}

/// Checks up front that files can be created in `dir` (creating it), so a
/// long computation is not lost to a permission error at its end.
pub fn check_dir_writable(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::Input(format!("cannot create folder {}: {e}", dir.display())))?;
    let probe = dir.join(format!(".gpuevo-write-test.{}", std::process::id()));
    std::fs::write(&probe, b"")
        .map_err(|e| Error::Input(format!("cannot write into {}: {e}", dir.display())))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// CRC-32 of `bytes` as 8 lowercase hex digits.
pub fn crc32_hex(bytes: &[u8]) -> String {
    format!("{:08x}", crc32fast::hash(bytes))
}

/// CRC-32 (hex) of parameter values as little-endian f32 bytes: the checksum
/// of genome, moth and FSM files.
pub fn f32s_checksum(values: &[f32]) -> String {
    let bytes: Vec<u8> = values.iter().flat_map(|g| g.to_le_bytes()).collect();
    crc32_hex(&bytes)
}

/// The header line of a framed file.
#[derive(serde::Serialize, serde::Deserialize)]
struct FrameHeader {
    format: String,
    version: u32,
    crc32: u32,
    bytes: u64,
}

/// Writes `body` to `path` atomically as a framed file: one JSON header
/// line `{"format", "version", "crc32", "bytes"}`, then the body.
pub fn write_framed(path: &Path, format: &str, version: u32, body: &[u8]) -> Result<()> {
    let header = FrameHeader {
        format: format.into(),
        version,
        crc32: crc32fast::hash(body),
        bytes: body.len() as u64,
    };
    let mut out = serde_json::to_vec(&header).expect("header serialises");
    out.push(b'\n');
    out.extend_from_slice(body);
    write_atomic(path, &out)
}

/// The body of framed file `bytes` of `format` and `version` (`noun`
/// names the kind of file in the messages), or why it cannot be used.
pub fn read_framed<'a>(
    bytes: &'a [u8],
    format: &str,
    version: u32,
    noun: &str,
) -> std::result::Result<&'a [u8], String> {
    let nl = bytes
        .iter()
        .position(|&b| b == b'\n')
        .ok_or("no header line")?;
    let h: FrameHeader =
        serde_json::from_slice(&bytes[..nl]).map_err(|_| format!("not a gpuevo {noun}"))?;
    if h.format != format {
        return Err(format!("not a gpuevo {noun}"));
    }
    if h.version != version {
        return Err(format!(
            "{noun} version {} is not supported (expected {version})",
            h.version
        ));
    }
    let body = &bytes[nl + 1..];
    // the checksum first: an edited file is "edited", not "truncated"
    if crc32fast::hash(body) != h.crc32 {
        return Err(format!(
            "checksum mismatch: the file was edited or is corrupt ({} bytes; the header records {})",
            body.len(),
            h.bytes
        ));
    }
    if body.len() as u64 != h.bytes {
        return Err(format!(
            "the header records {} bytes but the body has {}",
            h.bytes,
            body.len()
        ));
    }
    Ok(body)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "only the target remains");
        assert!(write_atomic(&dir.path().join("missing/b.txt"), b"x").is_err());
    }

    #[test]
    fn a_locked_folder_refuses_a_second_lock_until_released() {
        let dir = tempfile::tempdir().unwrap();
        let a = lock_dir(dir.path()).unwrap();
        let e = lock_dir(dir.path()).unwrap_err().to_string();
        assert!(e.contains("in use by another gpuevo process"), "{e}");
        drop(a);
        lock_dir(dir.path()).unwrap();
    }

    #[test]
    fn stale_temps_are_removed_by_name() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(".a.scn.123.tmp"), b"x").unwrap();
        std::fs::write(dir.path().join(".b.scn.9.tmp"), b"x").unwrap();
        std::fs::write(dir.path().join("a.scn"), b"keep").unwrap();
        assert_eq!(remove_stale_temps(dir.path(), Some("a.scn")), 1);
        assert_eq!(remove_stale_temps(dir.path(), None), 1);
        assert!(dir.path().join("a.scn").exists());
    }

    #[test]
    fn checksums_are_crc32_hex() {
        // CRC-32 of "123456789" is the standard check value cbf43926
        assert_eq!(crc32_hex(b"123456789"), "cbf43926");
        assert_eq!(f32s_checksum(&[1.0]), crc32_hex(&1.0f32.to_le_bytes()));
    }
}
