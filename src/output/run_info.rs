//! [`RunInfo`]: the volatile facts of one run (time, host, git revision, threads, timings), written
//! to `run.json` beside a `result.json` and kept out of version control.

use serde::Serialize;
use std::path::Path;

/// Volatile facts about one run; written to `run.json`, never to `result.json`.
#[derive(Debug, Clone, Serialize)]
pub struct RunInfo {
    /// Command line.
    pub command: Vec<String>,
    /// UTC start time, ISO 8601.
    pub started_utc: String,
    /// Wall time of the run in seconds.
    pub elapsed_seconds: f64,
    /// Rayon worker threads.
    pub threads: usize,
    /// Host name.
    pub host: String,
    /// `git rev-parse HEAD` of the working directory, or `"unknown"`.
    pub git_revision: String,
    /// Named timings in seconds (phase -> seconds).
    pub timings: std::collections::BTreeMap<String, f64>,
}

impl RunInfo {
    /// Collect the run facts now; `started` is when the run began.
    pub fn collect(started: std::time::SystemTime, elapsed_seconds: f64) -> RunInfo {
        RunInfo {
            command: std::env::args().collect(),
            started_utc: iso8601(started),
            elapsed_seconds,
            threads: rayon::current_num_threads(),
            host: host_name(),
            git_revision: git_revision(),
            timings: Default::default(),
        }
    }
}

fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}

/// The commit checked out in the working directory, read from `.git` directly (spawning `git`
/// would cost milliseconds, more than a small test takes): `HEAD`, then the ref it names, loose or
/// packed. In a linked worktree, `HEAD` is in the worktree's git directory and the refs are in the
/// common directory its `commondir` file names.
fn git_revision() -> String {
    fn read(dir: &Path) -> Option<String> {
        let head = std::fs::read_to_string(dir.join("HEAD")).ok()?;
        let head = head.trim();
        let Some(r) = head.strip_prefix("ref: ") else {
            return Some(head.to_string());
        };
        if let Ok(id) = std::fs::read_to_string(dir.join(r)) {
            return Some(id.trim().to_string());
        }
        let common = std::fs::read_to_string(dir.join("commondir"))
            .map(|c| dir.join(c.trim()))
            .unwrap_or_else(|_| dir.to_path_buf());
        if let Ok(id) = std::fs::read_to_string(common.join(r)) {
            return Some(id.trim().to_string());
        }
        let packed = std::fs::read_to_string(common.join("packed-refs")).ok()?;
        packed
            .lines()
            .find_map(|l| l.strip_suffix(r).map(|id| id.trim().to_string()))
    }
    let mut dir = std::env::current_dir().ok();
    while let Some(d) = dir {
        let git = d.join(".git");
        if git.is_dir() {
            return read(&git).unwrap_or_else(|| "unknown".into());
        }
        if git.is_file() {
            // A worktree: `.git` is a file "gitdir: <path>".
            let text = std::fs::read_to_string(&git).unwrap_or_default();
            if let Some(p) = text.trim().strip_prefix("gitdir: ") {
                return read(Path::new(p)).unwrap_or_else(|| "unknown".into());
            }
        }
        dir = d.parent().map(Path::to_path_buf);
    }
    "unknown".into()
}

/// Format a time as `YYYY-MM-DDTHH:MM:SSZ` (UTC), using the civil-from-days algorithm of
/// H. Hinnant, "chrono-Compatible Low-Level Date Algorithms".
pub fn iso8601(t: std::time::SystemTime) -> String {
    let secs = t
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86400), secs.rem_euclid(86400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso8601_known_dates() {
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(0);
        assert_eq!(iso8601(t), "1970-01-01T00:00:00Z");
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_796_771_045);
        assert_eq!(iso8601(t), "2026-12-08T23:04:05Z");
    }
}
