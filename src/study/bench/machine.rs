//! Facts about the machine the benchmark runs on, read from `/proc` (Linux; `None` elsewhere):
//! this process's CPU time, the load averages and the CPU model.

use serde::Serialize;

/// CPU time of this process (user + system, all threads) from `/proc/self/stat`, in seconds
/// (Linux; clock ticks of 1/100 s, so only meaningful over tenths of a second). `None` elsewhere.
pub fn process_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

pub(super) fn load_average() -> Option<[f64; 3]> {
    let s = std::fs::read_to_string("/proc/loadavg").ok()?;
    let v: Vec<f64> = s
        .split_whitespace()
        .take(3)
        .filter_map(|t| t.parse().ok())
        .collect();
    (v.len() == 3).then(|| [v[0], v[1], v[2]])
}

pub(super) fn cpu_model() -> Option<String> {
    let s = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    s.lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, v)| v.trim().to_string())
}

/// The machine the benchmark ran on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Machine {
    /// Rayon worker threads (`RAYON_NUM_THREADS`, else the core count).
    pub rayon_threads: usize,
    /// `std::thread::available_parallelism` (cores available to this process).
    pub available_parallelism: Option<usize>,
    /// CPU model from `/proc/cpuinfo`.
    pub cpu_model: Option<String>,
    /// 1, 5 and 15 minute load averages when the benchmark started (other load slows it).
    pub load_average_start: Option<[f64; 3]>,
    /// The load averages when it ended.
    pub load_average_end: Option<[f64; 3]>,
}
