//! Build facts for the sharding fingerprint (`study::shard::Fingerprint`): the git revision the
//! crate is built from and the compiler's version, so that partials of different builds are told
//! apart. Reads `.git` directly (no `git` process, no network); outside a checkout, `unknown`.

use std::path::{Path, PathBuf};

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default());
    let rev = git_revision(&root).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=MCVERIFY_GIT_REVISION={rev}");
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let version = std::process::Command::new(rustc)
        .arg("--version")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=MCVERIFY_RUSTC_VERSION={version}");
}

/// `HEAD`, or the commit of the ref it names (loose or packed); tells cargo to rerun when they move.
fn git_revision(root: &Path) -> Option<String> {
    let git = root.join(".git");
    let dir = if git.is_file() {
        let text = std::fs::read_to_string(&git).ok()?;
        PathBuf::from(text.trim().strip_prefix("gitdir: ")?)
    } else {
        git
    };
    let head_path = dir.join("HEAD");
    println!("cargo:rerun-if-changed={}", head_path.display());
    let head = std::fs::read_to_string(&head_path).ok()?;
    let head = head.trim();
    let Some(r) = head.strip_prefix("ref: ") else {
        return Some(head.to_string());
    };
    let common = std::fs::read_to_string(dir.join("commondir"))
        .map(|c| dir.join(c.trim()))
        .unwrap_or_else(|_| dir.clone());
    let loose = common.join(r);
    let packed = common.join("packed-refs");
    // Watch only paths that exist: cargo treats a missing one as changed, so the crate would be
    // rebuilt on every cargo command. The loose ref's folder sees the ref created, moved or
    // packed away.
    for watched in [loose.parent().map(Path::to_path_buf), Some(packed.clone())]
        .into_iter()
        .flatten()
        .filter(|p| p.exists())
    {
        println!("cargo:rerun-if-changed={}", watched.display());
    }
    if let Ok(id) = std::fs::read_to_string(&loose) {
        return Some(id.trim().to_string());
    }
    let text = std::fs::read_to_string(packed).ok()?;
    text.lines()
        .find_map(|l| l.strip_suffix(r).map(|id| id.trim().to_string()))
}
