//! Byte-identical results: a small spec of every kind, run with `RAYON_NUM_THREADS=1`, then twice
//! with `RAYON_NUM_THREADS=2`, must write the same `result.json` bytes each time (the volatile
//! facts live in `run.json`, which is not compared). The bench kind measures time and is
//! excluded by design.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mcverify-repro-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(spec: &Path, out: &Path, threads: &str) -> Vec<u8> {
    let o = Command::new(env!("CARGO_BIN_EXE_mcverify"))
        .arg("run")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .env("RAYON_NUM_THREADS", threads)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        o.status.code() == Some(0) || o.status.code() == Some(1),
        "{}: {}",
        spec.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::read(out.join("result.json")).unwrap()
}

fn check(kind: &str, text: &str) {
    let dir = tmp(kind);
    let spec = dir.join(format!("{kind}.toml"));
    std::fs::write(&spec, text).unwrap();
    let a = run(&spec, &dir.join("t1"), "1");
    // The same output directory twice: a render study reuses its cached reference the second time.
    let b = run(&spec, &dir.join("t2"), "2");
    let c = run(&spec, &dir.join("t2"), "2");
    assert!(
        a == b,
        "{kind}: result.json differs between 1 and 2 threads"
    );
    assert!(b == c, "{kind}: result.json differs between two runs");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn chi2() {
    check(
        "chi2",
        "kind = \"chi2\"\nsamples = 200000\nseed = 3\nwarps = [\"*disk*\", \"ggx*\", \"piecewise*\"]\nplanted = true\n",
    );
}

#[test]
fn chi2_false_alarm() {
    check(
        "chi2_false_alarm",
        "kind = \"chi2_false_alarm\"\nsamples = 100000\nseed = 5\nseeds = 3\nwarps = [\"tent\", \"cosine_hemisphere\"]\n",
    );
}

#[test]
fn chi2_power() {
    check(
        "chi2_power",
        "kind = \"chi2_power\"\nalpha = 0.001\nsamples = [1000, 30000]\nseed = 5\nseeds = 3\nwarps = [\"planted_pdf_times_two\", \"planted_cosine_claimed_uniform\"]\n",
    );
}

#[test]
fn convergence() {
    check(
        "convergence",
        "kind = \"convergence\"\nseed = 2\nreplicates = 16\nn = [4, 16, 64, 256]\nfit_min_n = 16\nbootstrap = 20\nsamplers = [{ sampler = \"independent\" }, { sampler = \"sobol\", randomize = \"owen\" }, { sampler = \"halton\", randomize = \"permute\" }]\nintegrands = [\"gaussian\", \"random_heaviside\", \"hemisphere/cos^4/cosine\"]\n",
    );
}

#[test]
fn pointsets() {
    check(
        "pointsets",
        "kind = \"pointsets\"\nseed = 9\nn = 256\nreplicates = 2\nspectrum_k = 8\nscatter_points = 64\nsamplers = [{ sampler = \"independent\" }, { sampler = \"halton\", randomize = \"owen\" }, { sampler = \"sobol\", randomize = \"owen\" }]\n[convergence]\nns = [16, 64]\n[projections]\ndims = 4\nn = 64\n[stratification]\nsobol_m = 6\nhalton_i = 3\nhalton_j = 2\nreplicates = 1\n[lecture]\nn = 128\n",
    );
}

#[test]
fn render() {
    check(
        "render",
        "kind = \"render\"\nname = \"tiny\"\nscene = \"experiments/scenes/cornell-box/cornell_box.xml\"\nintegrator = \"direct\"\nstrategies = [\"mis\", \"uniform\"]\nsamplers = [\"independent\", \"sobol\"]\nres = 8\nmax_spp = 8\nfit_from_spp = 1\ngrid_spp = 4\nreference_spp = 64\nseed = 5\n",
    );
}

#[test]
fn lecture() {
    check(
        "lecture",
        "kind = \"lecture\"\nseed = 4\nsamples = 20000\nhistogram_samples = 20000\nscatter_points = 100\n",
    );
}
