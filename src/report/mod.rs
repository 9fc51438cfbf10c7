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

/// The benchmark's writer, now beside its study; the old path keeps working.
pub use crate::study::bench::report as bench;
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
    /// Experiment kind (one of [`crate::study::KINDS`]).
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
///
/// Not atomic: an interrupted write leaves a partial file. Reports use [`write_atomic`].
pub fn create_fresh(path: &Path) -> std::io::Result<std::fs::File> {
    remove_if_present(path)?;
    std::fs::File::create(path)
}

fn remove_if_present(path: &Path) -> std::io::Result<()> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Temporary files being written by [`write_atomic`], so that an interrupt can remove them.
struct InFlight {
    paths: Vec<PathBuf>,
}

static IN_FLIGHT: std::sync::Mutex<InFlight> =
    std::sync::Mutex::new(InFlight { paths: Vec::new() });
static TEMP_COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

fn in_flight() -> std::sync::MutexGuard<'static, InFlight> {
    // A panic elsewhere while the lock was held leaves the list itself intact.
    IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner())
}

/// The marker in every temporary file name: `.{file name}.tmp.{pid}.{counter}` beside the target.
pub const TEMP_MARKER: &str = ".tmp.";

/// Test hook: with `MCVERIFY_TEST_WRITE_DELAY_MS=n` in the environment, every [`write_atomic`]
/// holds its finished temporary file for `n` ms before renaming it into place, so that the
/// interruption test can be sure an interrupt lands while temporary files exist.
fn test_write_delay() -> Option<std::time::Duration> {
    static DELAY: std::sync::OnceLock<Option<std::time::Duration>> = std::sync::OnceLock::new();
    *DELAY.get_or_init(|| {
        std::env::var("MCVERIFY_TEST_WRITE_DELAY_MS")
            .ok()
            .and_then(|v| v.trim().parse::<u64>().ok())
            .filter(|&ms| ms > 0)
            .map(std::time::Duration::from_millis)
    })
}

/// Write `path` atomically: `write` fills a temporary file in the same directory (creating the
/// directory and its parents), which is then renamed over `path`. Readers see the old file, no
/// file, or the complete new one, never a half-written one; an error (or an interrupt, see
/// [`remove_temp_files_and_exit`]) leaves no temporary file behind.
///
/// The target is unlinked just before the rename: replacing an existing file (by truncation or
/// by rename) makes ext4 flush its data to disk at once (`auto_da_alloc`), which costs
/// milliseconds per file, while a fresh name is written back lazily like any other file.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), ReportError> {
    let file_name = path.file_name().ok_or_else(|| ReportError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"),
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    ensure_dir(dir)?;
    let n = TEMP_COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(
        ".{}{TEMP_MARKER}{}.{n}",
        file_name.to_string_lossy(),
        std::process::id()
    ));
    // Creation and registration happen under the lock, so an interrupt never sees a temporary
    // file that is not registered (the handler holds the lock until the process exits).
    let file = {
        let mut g = in_flight();
        let f = std::fs::File::create_new(&tmp).map_err(io_err(path))?;
        g.paths.push(tmp.clone());
        f
    };
    let unregister = |g: &mut InFlight| g.paths.retain(|p| *p != tmp);
    let mut w = std::io::BufWriter::new(file);
    let written = write(&mut w).and_then(|()| w.flush());
    drop(w);
    if let Err(e) = written {
        let mut g = in_flight();
        let _ = std::fs::remove_file(&tmp);
        unregister(&mut g);
        return Err(io_err(path)(e));
    }
    if let Some(d) = test_write_delay() {
        std::thread::sleep(d);
    }
    let mut g = in_flight();
    let moved = remove_if_present(path).and_then(|()| std::fs::rename(&tmp, path));
    if moved.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    unregister(&mut g);
    moved.map_err(io_err(path))
}

/// Remove every temporary file [`write_atomic`] is writing, then exit with `code`: the body of
/// an interrupt handler (the binary installs one for Ctrl-C). Finished reports are complete files
/// (they were renamed into place whole), so after this nothing corrupt or temporary remains. The
/// registry stays locked until the process is gone, so no new temporary file can appear.
pub fn remove_temp_files_and_exit(code: i32) -> ! {
    let g = in_flight();
    for p in &g.paths {
        let _ = std::fs::remove_file(p);
    }
    std::process::exit(code)
}

/// Create `dir` (and parents). When a part of the path is an existing regular file, the error
/// says which (the operating system only says "File exists" or "Not a directory").
pub fn ensure_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        let file = dir
            .ancestors()
            .find(|a| a.exists())
            .filter(|a| !a.as_os_str().is_empty() && !a.is_dir());
        match file {
            Some(f) => io_err(dir)(std::io::Error::other(format!(
                "{} is a file, not a directory",
                f.display()
            ))),
            None => io_err(dir)(e),
        }
    })
}

/// Serialise `value` as pretty JSON (with a final newline) to `path` atomically (see
/// [`write_atomic`]), creating parent directories.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), ReportError> {
    let mut text = serde_json::to_string_pretty(value).expect("result structs always serialise");
    text.push('\n');
    write_text(path, &text)
}

/// Write `text` to `path` atomically (see [`write_bytes`]), creating parent directories.
pub fn write_text(path: &Path, text: &str) -> Result<(), ReportError> {
    write_bytes(path, text.as_bytes())
}

/// Write `bytes` to `path` atomically (see [`write_atomic`]), unless `path` already holds exactly
/// these bytes: then the file is left as it is (contents and modification time). Results are
/// reproducible, so a repeated run mostly finds its files unchanged; comparing costs a `stat` and
/// a read from the page cache, far less than creating, renaming and unlinking a file on ext4.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    if holds(path, bytes) {
        return Ok(());
    }
    write_atomic(path, |w| w.write_all(bytes))
}

/// Whether the regular file at `path` holds exactly `bytes` (false on any error).
fn holds(path: &Path, bytes: &[u8]) -> bool {
    use std::io::Read;
    let Ok(mut f) = std::fs::File::open(path) else {
        return false;
    };
    match f.metadata() {
        Ok(m) if m.is_file() && m.len() == bytes.len() as u64 => {}
        _ => return false,
    }
    // Compared piece by piece (no copy of a large file in memory); the file must end where
    // `bytes` ends, in case it grew since the `stat`.
    let mut buf = [0u8; 16 * 1024];
    let mut rest = bytes;
    loop {
        match f.read(&mut buf) {
            Ok(0) => return rest.is_empty(),
            Ok(n) if n <= rest.len() && buf[..n] == rest[..n] => rest = &rest[n..],
            Ok(_) => return false,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(_) => return false,
        }
    }
}

/// Encode an 8-bit RGB image (`rgb.len() == 3 * width * height`) as PNG bytes.
pub fn encode_png_rgb(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, String> {
    if rgb.len() != 3 * width as usize * height as usize {
        return Err(format!(
            "RGB buffer of {} bytes for a {width} x {height} image",
            rgb.len()
        ));
    }
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // Heat maps and thumbnails (up to 2^18 pixels; one per case on every gate run): speed over
    // size. Anti-aliased plots compress 3-5x better at the balanced level and are few.
    enc.set_compression(if width as u64 * height as u64 <= 1 << 18 {
        png::Compression::Fastest
    } else {
        png::Compression::Balanced
    });
    let mut writer = enc.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

/// Encode an 8-bit RGB image (`rgb.len() == 3 * width * height`) as PNG and write it atomically
/// (see [`write_atomic`]).
pub fn write_png_rgb(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), ReportError> {
    let bytes = encode_png_rgb(width, height, rgb).map_err(|msg| ReportError::Png {
        path: path.to_path_buf(),
        msg,
    })?;
    write_bytes(path, &bytes)
}

/// Encode an 8-bit palette image (`px.len() == width * height`, every index below
/// `palette.len() <= 256`) as PNG and write it atomically (see [`write_atomic`]). Adaptive row
/// filters with fdeflate's fastest mode: on the heat maps (rows repeat, cells span runs of
/// pixels) this is 10x smaller than unfiltered and about as fast.
pub fn write_png_indexed(
    path: &Path,
    width: u32,
    height: u32,
    palette: &[[u8; 3]],
    px: &[u8],
) -> Result<(), ReportError> {
    let png_err = |msg: String| ReportError::Png {
        path: path.to_path_buf(),
        msg,
    };
    if px.len() != width as usize * height as usize || palette.is_empty() || palette.len() > 256 {
        return Err(png_err(format!(
            "{} indices and {} colours for a {width} x {height} palette image",
            px.len(),
            palette.len()
        )));
    }
    // The largest index first (a fold vectorises; `find` runs byte by byte), then the culprit.
    if px.iter().fold(0u8, |a, &b| a.max(b)) as usize >= palette.len()
        && let Some(&i) = px.iter().find(|&&i| i as usize >= palette.len())
    {
        return Err(png_err(format!(
            "index {i} outside a palette of {} colours",
            palette.len()
        )));
    }
    let mut out = Vec::with_capacity(px.len() / 8);
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Indexed);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_palette(palette.concat());
        enc.set_compression(png::Compression::Fastest);
        enc.set_filter(png::Filter::Adaptive);
        let mut writer = enc.write_header().map_err(|e| png_err(e.to_string()))?;
        writer
            .write_image_data(px)
            .map_err(|e| png_err(e.to_string()))?;
        writer.finish().map_err(|e| png_err(e.to_string()))?;
    }
    write_bytes(path, &out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("mcverify-report-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn leftovers(dir: &Path) -> Vec<PathBuf> {
        std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.to_string_lossy().contains(TEMP_MARKER))
            .collect()
    }

    #[test]
    fn atomic_writes_replace_whole_files_and_leave_no_temporary_file() {
        let d = scratch("atomic");
        let p = d.join("sub/a.json");
        write_json(&p, &[1, 2, 3]).unwrap();
        write_text(&p, "new\n").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new\n");
        // A writer that fails half-way leaves the old file and no temporary file.
        let e = write_atomic(&p, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("disk on fire"))
        })
        .unwrap_err();
        assert!(e.to_string().contains("disk on fire"), "{e}");
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new\n");
        assert!(leftovers(&d.join("sub")).is_empty());
        // A path under a regular file names that file.
        let e = write_text(&p.join("x.txt"), "x").unwrap_err().to_string();
        assert!(e.contains("a.json is a file, not a directory"), "{e}");
        // A bad PNG buffer is an error, not a panic.
        assert!(write_png_rgb(&d.join("x.png"), 4, 4, &[0; 5]).is_err());
        assert!(leftovers(&d).is_empty());
    }

    #[test]
    fn unchanged_files_are_left_alone_and_changed_ones_rewritten() {
        let d = scratch("unchanged");
        let p = d.join("r.json");
        let ino = |p: &Path| {
            use std::os::unix::fs::MetadataExt;
            std::fs::metadata(p).unwrap().ino()
        };
        write_text(&p, "same\n").unwrap();
        let first = ino(&p);
        // Same bytes: the very same file stays (a rewrite would rename a new inode into place).
        write_text(&p, "same\n").unwrap();
        assert_eq!(ino(&p), first);
        // Same length, other bytes; a prefix; a longer text: each is written.
        for text in ["SAME\n", "sam", "same\nmore\n"] {
            write_text(&p, text).unwrap();
            assert_eq!(std::fs::read_to_string(&p).unwrap(), text);
        }
        assert_ne!(ino(&p), first);
        // Larger than one comparison block, differing only in its last byte.
        let mut big = vec![7u8; 40_000];
        write_bytes(&p, &big).unwrap();
        let before = ino(&p);
        write_bytes(&p, &big).unwrap();
        assert_eq!(ino(&p), before);
        *big.last_mut().unwrap() = 8;
        write_bytes(&p, &big).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), big);
        // A directory where the file should be is not "unchanged": the write reports it.
        assert!(write_text(&d, "x").is_err());
        assert!(leftovers(&d).is_empty());
    }

    #[test]
    fn palette_png_round_trips_and_rejects_bad_indices() {
        let d = scratch("palette");
        let palette = [[255, 255, 255], [10, 20, 30], [200, 0, 0]];
        let px: Vec<u8> = (0..6 * 4).map(|i| (i % 3) as u8).collect();
        let p = d.join("p.png");
        write_png_indexed(&p, 6, 4, &palette, &px).unwrap();
        let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&p).unwrap()));
        let mut r = dec.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (6, 4));
        assert_eq!(info.color_type, png::ColorType::Indexed);
        assert_eq!(&buf[..info.buffer_size()], &px[..]);
        assert_eq!(r.info().palette.as_deref().unwrap(), &palette.concat()[..]);
        // An index past the palette, or a buffer of the wrong size, is an error naming the file.
        let e = write_png_indexed(&d.join("q.png"), 6, 4, &palette[..2], &px).unwrap_err();
        assert!(e.to_string().contains("q.png"), "{e}");
        assert!(write_png_indexed(&d.join("q.png"), 5, 4, &palette, &px).is_err());
        assert!(!d.join("q.png").exists() && leftovers(&d).is_empty());
    }

    #[test]
    fn iso8601_known_dates() {
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(0);
        assert_eq!(iso8601(t), "1970-01-01T00:00:00Z");
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_796_771_045);
        assert_eq!(iso8601(t), "2026-12-08T23:04:05Z");
    }
}
