//! Atomic file writes: every file the crate writes goes through [`write_atomic`] (a temporary
//! file beside the target, renamed into place whole), with a registry of the temporary files in
//! flight so that an interrupt handler can remove them ([`remove_temp_files`]).

use super::OutputError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Create `path` for writing, unlinking an existing file first: overwriting a file in place
/// (truncate, then write) makes ext4 flush its data to disk on close (`auto_da_alloc`), which
/// costs milliseconds per file; a fresh file is written back lazily like any other.
///
/// Not atomic: an interrupted write leaves a partial file. Results use [`write_atomic`].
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

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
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
/// [`remove_temp_files`]) leaves no temporary file behind.
///
/// The target is unlinked just before the rename: replacing an existing file (by truncation or
/// by rename) makes ext4 flush its data to disk at once (`auto_da_alloc`), which costs
/// milliseconds per file, while a fresh name is written back lazily like any other file.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    let file_name = path.file_name().ok_or_else(|| OutputError::Io {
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

/// Remove every temporary file [`write_atomic`] is writing: the body of an interrupt handler
/// (the binary installs one for Ctrl-C and exits after this). Finished files are complete (they
/// were renamed into place whole), so after this nothing corrupt or temporary remains.
///
/// The returned guard keeps the registry locked: while it lives, no write can create a new
/// temporary file (a write in progress blocks before creating or renaming one). Hold it until the
/// process exits (exiting runs no destructors, so the lock is never released).
#[must_use = "drop the guard only after exiting: while it lives no new temporary file appears"]
pub fn remove_temp_files() -> TempFilesRemoved {
    let g = in_flight();
    for p in &g.paths {
        let _ = std::fs::remove_file(p);
    }
    TempFilesRemoved { _registry: g }
}

/// Returned by [`remove_temp_files`]: holds the registry of temporary files locked.
pub struct TempFilesRemoved {
    _registry: std::sync::MutexGuard<'static, InFlight>,
}

impl std::fmt::Debug for TempFilesRemoved {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("TempFilesRemoved")
    }
}

/// Create `dir` (and parents). When a part of the path is an existing regular file, the error
/// says which (the operating system only says "File exists" or "Not a directory").
pub fn ensure_dir(dir: &Path) -> Result<(), OutputError> {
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

/// Write `text` to `path` atomically (see [`write_bytes`]), creating parent directories.
pub fn write_text(path: &Path, text: &str) -> Result<(), OutputError> {
    write_bytes(path, text.as_bytes())
}

/// Write `bytes` to `path` atomically (see [`write_atomic`]), unless `path` already holds exactly
/// these bytes: then the file is left as it is (contents and modification time). Results are
/// reproducible, so a repeated run mostly finds its files unchanged; comparing costs a `stat` and
/// a read from the page cache, far less than creating, renaming and unlinking a file on ext4.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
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
