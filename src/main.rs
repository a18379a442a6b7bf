//! The `gpuevo` binary: parses arguments, runs the command, prints the cause
//! chain of an error and returns its exit code (2 for bad input, files or
//! configuration; 1 for GPU or internal failures).

use clap::Parser;

fn main() {
    let cli = gpuevo::cli::Cli::parse();
    if let Err(err) = gpuevo::cli::run(cli) {
        eprintln!("error: {err}");
        for cause in err.chain().skip(1) {
            eprintln!("  caused by: {cause}");
        }
        let code = err
            .chain()
            .find_map(|e| e.downcast_ref::<gpuevo::Error>())
            .map(|e| e.exit_code())
            .unwrap_or(1);
        std::process::exit(code);
    }
}
