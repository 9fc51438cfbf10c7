//! Writing results: a deterministic `result.json` per experiment (spec, seed, crate version and the
//! result struct, nothing volatile), a separate `run.json` (time, host, git revision, threads,
//! timings), PNG encoding, and plots.
//!
//! Byte-stability: result structs contain only `Vec`s, `BTreeMap`s and numbers computed in a fixed
//! order; `serde_json` prints floats with the shortest round-trip representation, so equal values
//! give equal bytes.

use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

pub mod bench;
pub mod chi2;
pub mod chi2_studies;
pub mod convergence;
pub mod index;
pub mod lecture;
pub mod plot;

/// Errors while writing reports.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file or directory could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// PNG encoding failed.
    #[error("cannot encode PNG {path}: {msg}")]
    Png {
        /// The path.
        path: PathBuf,
        /// The cause.
        msg: String,
    },
    /// A plot could not be drawn.
    #[error("cannot draw plot {path}: {msg}")]
    Plot {
        /// The path.
        path: PathBuf,
        /// The cause.
        msg: String,
    },
}

/// The envelope of every `result.json`: what was run and with which seed, by which version.
#[derive(Debug, Clone, Serialize)]
pub struct Envelope<'a, S: Serialize, R: Serialize> {
    /// Always `"mcverify"`.
    pub tool: &'static str,
    /// Crate version that produced the file.
    pub version: &'static str,
    /// Experiment kind (`"chi2"`, `"pointsets"`, `"convergence"`, `"render"`).
    pub kind: &'a str,
    /// Master seed.
    pub seed: u64,
    /// The spec that was run, after defaults were filled in.
    pub spec: &'a S,
    /// The result.
    pub result: &'a R,
}

impl<'a, S: Serialize, R: Serialize> Envelope<'a, S, R> {
    /// Envelope for `kind` with the current crate version.
    pub fn new(kind: &'a str, seed: u64, spec: &'a S, result: &'a R) -> Self {
        Envelope {
            tool: "mcverify",
            version: env!("CARGO_PKG_VERSION"),
            kind,
            seed,
            spec,
            result,
        }
    }
}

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

/// Create `path` for writing, unlinking an existing file first: overwriting a file in place
/// (truncate, then write) makes ext4 flush its data to disk on close (`auto_da_alloc`), which
/// costs milliseconds per file; a fresh file is written back lazily like any other.
pub fn create_fresh(path: &Path) -> std::io::Result<std::fs::File> {
    match std::fs::remove_file(path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(e),
    }
    std::fs::File::create(path)
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Create `dir` (and parents).
pub fn ensure_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))
}

/// Serialise `value` as pretty JSON (with a final newline) to `path`, creating parent directories.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), ReportError> {
    if let Some(parent) = path.parent() {
        ensure_dir(parent)?;
    }
    let mut text = serde_json::to_string_pretty(value).expect("result structs always serialise");
    text.push('\n');
    create_fresh(path)
        .and_then(|mut f| f.write_all(text.as_bytes()))
        .map_err(io_err(path))
}

/// Write `text` to `path`, creating parent directories.
pub fn write_text(path: &Path, text: &str) -> Result<(), ReportError> {
    if let Some(parent) = path.parent() {
        ensure_dir(parent)?;
    }
    create_fresh(path)
        .and_then(|mut f| f.write_all(text.as_bytes()))
        .map_err(io_err(path))
}

/// Encode an 8-bit RGB image (`rgb.len() == 3 * width * height`) as PNG.
pub fn write_png_rgb(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), ReportError> {
    assert_eq!(
        rgb.len(),
        3 * width as usize * height as usize,
        "RGB buffer size"
    );
    if let Some(parent) = path.parent() {
        ensure_dir(parent)?;
    }
    let file = create_fresh(path).map_err(io_err(path))?;
    let mut w = std::io::BufWriter::new(file);
    let png_err = |e: png::EncodingError| ReportError::Png {
        path: path.to_path_buf(),
        msg: e.to_string(),
    };
    {
        let mut enc = png::Encoder::new(&mut w, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        // Report images are small and written often (every gate run): speed over size.
        enc.set_compression(png::Compression::Fastest);
        let mut writer = enc.write_header().map_err(png_err)?;
        writer.write_image_data(rgb).map_err(png_err)?;
    }
    w.flush().map_err(io_err(path))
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
