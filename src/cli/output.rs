//! What every command shares about its output: the `--quiet` and
//! `--verbose` switches, and results on stdout that end the process quietly
//! when stdout is a closed pipe ([`out`], behind the `outln!` macro of
//! `cli`).

/// `--quiet`: no progress bars or lines.
pub static QUIET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
/// `--verbose`: resolved configurations and stage commands.
pub static VERBOSE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

pub fn quiet() -> bool {
    QUIET.load(std::sync::atomic::Ordering::Relaxed)
}

pub fn verbose() -> bool {
    VERBOSE.load(std::sync::atomic::Ordering::Relaxed)
}

/// Writes `text` to stdout (see the `outln!` macro of `cli`).
pub fn out(text: &str) {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    if let Err(e) = o.write_all(text.as_bytes()).and_then(|_| o.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to stdout: {e}");
        std::process::exit(1);
    }
}

/// Prints `err` and its cause chain to stderr as `{label}: {err}` then one
/// `  caused by:` line per cause (a closed stderr ignored): the binary's
/// error report, and each MPI rank's.
pub fn print_error(label: &str, err: &anyhow::Error) {
    crate::io::stderr_write(format_args!("{label}: {err}\n"));
    for cause in err.chain().skip(1) {
        crate::io::stderr_write(format_args!("  caused by: {cause}\n"));
    }
}
