//! The `mcverify` command line: parse, call a study, write, choose the exit code. Nothing else.
//! The only place that exits the process (the interrupt handler below); the library never does.
//!
//! Exit codes: 0 success, 1 a gate failed, 2 bad usage or bad input, 124 out of time
//! (`--time-limit`), 130 interrupted.

mod cli;

/// Ctrl-C (and SIGTERM, SIGHUP): results are written atomically, so finished files are whole; the
/// temporary files of writes in flight are removed, then the process exits with 130 (128 + SIGINT,
/// the shell's convention). The guard keeps new temporary files from appearing until the exit.
fn on_interrupt() {
    eprintln!("interrupted: removing temporary files");
    let _no_new_temp_files = mcverify::output::remove_temp_files();
    std::process::exit(130)
}

/// `--time-limit` ran out: the same cleanup as an interrupt, then exit 124 (`timeout(1)`'s code).
/// A watchdog thread calls it, so it ends a run whatever the run is doing, even a callback that
/// never returns.
fn on_timeout(seconds: f64) {
    eprintln!(
        "error: time limit of {seconds} s reached (--time-limit): stopped; removing temporary files"
    );
    let _no_new_temp_files = mcverify::output::remove_temp_files();
    std::process::exit(124)
}

fn main() -> std::process::ExitCode {
    cli::main(on_interrupt, on_timeout)
}
