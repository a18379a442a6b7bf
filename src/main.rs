//! The `gpuevo` binary: parses arguments, runs the command, prints the cause
//! chain of an error (a closed stderr ignored) and returns its exit code (2
//! for bad input, files or configuration; 1 for GPU or internal failures).

use clap::Parser;

fn main() {
    let cli = gpuevo::cli::Cli::parse();
    if let Err(err) = gpuevo::cli::run(cli) {
        // a closed stderr must not turn the error into a panic
        gpuevo::cli::output::print_error("error", &err);
        let code = err
            .chain()
            .find_map(|e| e.downcast_ref::<gpuevo::Error>())
            .map(|e| e.exit_code())
            .unwrap_or(1);
        std::process::exit(code);
    }
}
