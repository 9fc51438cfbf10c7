//! The output layer, at the bottom of the crate beside `math` and `support`: everything that turns
//! values into files. Atomic writes with interrupt cleanup ([`atomic`]), JSON and the
//! `result.json` envelope ([`json`]), the volatile `run.json` facts ([`run_info`]), PNG encoding
//! ([`png`]), plots ([`plot`]) and rasters ([`raster`]), and HTML pieces ([`html`]).
//!
//! It knows nothing of experiments: `render` and every experiment kind call it; nothing here calls
//! back up. (EXR encoding stays in `render::film`, the only place that writes float images.)

pub mod atomic;
pub mod html;
pub mod json;
pub mod plot;
pub mod png;
pub mod raster;
pub mod run_info;

pub use atomic::{
    TEMP_MARKER, TempFilesRemoved, create_fresh, ensure_dir, remove_temp_files, write_atomic,
    write_bytes, write_text,
};
pub use json::{Envelope, write_json};
pub use png::{encode_png_rgb, write_png_indexed, write_png_rgb};
pub use run_info::{RunInfo, iso8601};

use std::path::PathBuf;

/// Errors while writing output files; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("mcverify-output-{}-{name}", std::process::id()));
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
}
