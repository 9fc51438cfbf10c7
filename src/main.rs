//! The `mcverify` command line: parse, call a study, write, choose the exit code. Nothing else.
//! The only place that exits the process (the interrupt handler below); the library never does.
//!
//! Exit codes: 0 success, 1 a gate failed, 2 bad usage or bad input, 130 interrupted.

mod cli;

/// Ctrl-C (and SIGTERM, SIGHUP): results are written atomically, so finished files are whole; the
/// temporary files of writes in flight are removed, then the process exits with 130 (128 + SIGINT,
/// the shell's convention). The guard keeps new temporary files from appearing until the exit.
fn on_interrupt() {
    eprintln!("interrupted: removing temporary files");
    let _no_new_temp_files = mcverify::output::remove_temp_files();
    std::process::exit(130)
}

fn main() -> std::process::ExitCode {
    cli::main(on_interrupt)
}
