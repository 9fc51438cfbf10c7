//! The `mcverify` command line: parse, call a study, write, choose the exit code. Nothing else.
//!
//! Exit codes: 0 success, 1 a gate failed, 2 bad usage or bad input.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
