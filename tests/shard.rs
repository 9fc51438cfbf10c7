//! Sharding end to end, as a job array runs it: every kind that shards, split into n in
//! {1, 2, 3, 7} separate processes and merged, writes the unsharded run's `result.json` (and
//! plots and images) byte for byte, and so do `mcverify render --shard` and `mcverify report
//! --shard` / `--merge`; a missing, duplicate, mismatched or corrupted partial is refused with
//! exit 2 and the file's name; an interrupted shard leaves no partial behind.
//!
//! Deterministic: fixed seeds and sizes, no statistical claim (so no false-alarm rate).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mcverify(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mcverify"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn ok(o: &Output) {
    assert!(
        o.status.code() == Some(0),
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("shard")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Small specs of every kind that shards. The chi-square suite's 2.5 million samples are three
/// blocks of 2^20 per case, so shards split inside a test; the planted NaN bug puts an invalid
/// sample into the counts, and the rejection-sampled disk is a stream source. The render study's
/// images have 1 to 7 blocks of 16 samples per pixel (61 units), so shards split inside images,
/// the Mitsuba comparison image included (at 24 spp it disagrees: the gate's exit 1 must survive
/// the merge too). The BSDF gate's units are (model, direction) then (planted bug, detection rung,
/// seed); a chi-square gate matching BSDFs has its warps' blocks, then the BSDF units. A subtle
/// planted bug is tested at its own gate N, so its case has more blocks than the others.
const SPECS: &[(&str, &str)] = &[
    (
        "chi2",
        "kind = \"chi2\"\nsamples = 2500000\nseed = 5\nwarps = [\"cosine_hemisphere\", \"uniform_disk_rejection\", \"planted_disk_nan_at_center\", \"tent_1d\"]\n",
    ),
    (
        "false_alarm",
        "kind = \"chi2_false_alarm\"\nsamples = 20000\nseed = 9\nseeds = 5\nwarps = [\"uniform_disk_concentric\", \"uniform_sphere\"]\n",
    ),
    (
        "power",
        "kind = \"chi2_power\"\nsamples = [1000, 20000]\nseed = 3\nseeds = 4\nalpha = 0.001\nwarps = [\"planted_cosine*\", \"planted_disk*\"]\n",
    ),
    (
        "convergence",
        "kind = \"convergence\"\nseed = 4\nreplicates = 13\nn = [16, 64, 256]\nfit_min_n = 16\nbootstrap = 20\nsamplers = [{ sampler = \"independent\" }, { sampler = \"sobol\", randomize = \"owen\" }]\nintegrands = [\"quarter_disk\", \"gaussian\"]\n",
    ),
    ("render", RENDER),
    (
        "bsdf",
        "kind = \"bsdf\"\nmodels = [\"lambertian*\", \"rough_conductor(ggx, alpha=0.3*\", \"planted_weight*\", \"planted_energy*\"]\nsamples = 3000\nchecks = 500\nseed = 2\n[detection]\nladder = [50, 500]\nseeds = 2\n",
    ),
    (
        "chi2_gate_n",
        "kind = \"chi2\"\nsamples = 300000\nseed = 8\nwarps = [\"tent_1d\", \"planted_ggx_alpha_0p8pct_no_inverse\"]\n",
    ),
    (
        "chi2_bsdf",
        "kind = \"chi2\"\nsamples = 1100000\nseed = 6\nwarps = [\"cosine_hemisphere\", \"lambertian(albedo=0.5)\", \"planted_weight*\"]\n",
    ),
];

const RENDER: &str = "kind = \"render\"\nname = \"t\"\nscene = \"experiments/scenes/cornell-box/cornell_box.xml\"\nintegrator = \"direct\"\nstrategies = [\"mis\", \"light\"]\nsamplers = [\"independent\", \"sobol\"]\nres = 12\nmax_spp = 64\ngrid_spp = 20\nreference_spp = 100\nseed = 7\n[mitsuba]\nreference = \"tests/data/cornell_direct_mitsuba_64px.exr\"\nreference_spp = 65536\nres = 64\nspp = 24\nstrategy = \"mis\"\n";

/// The exit code, which must be 0 (pass) or 1 (a gate failed).
fn code(o: &Output) -> i32 {
    let c = o.status.code().unwrap_or(-1);
    assert!(
        c == 0 || c == 1,
        "exit {c}\nstdout: {}\nstderr: {}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    c
}

/// Every file of `dir` but `run.json` (volatile), by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.file_name().unwrap() != "run.json")
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().to_string(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

fn write_spec(dir: &Path, text: &str) -> String {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("spec.toml");
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn run_shards(spec: &str, parts: &Path, n: u32) -> Vec<String> {
    (0..n)
        .map(|m| {
            let o = mcverify(&[
                "run",
                spec,
                "--out",
                parts.to_str().unwrap(),
                "--shard",
                &format!("{m}/{n}"),
            ]);
            ok(&o);
            parts
                .join(format!("partial-{m:05}-of-{n:05}.json"))
                .display()
                .to_string()
        })
        .collect()
}

#[test]
fn every_kind_merges_to_the_unsharded_bytes() {
    for (name, text) in SPECS {
        let dir = scratch(name);
        let spec = write_spec(&dir, text);
        let whole = dir.join("whole");
        let verdict = code(&mcverify(&["run", &spec, "--out", whole.to_str().unwrap()]));
        let expected = files(&whole);
        assert!(expected.iter().any(|(f, _)| f == "result.json"));
        for n in [1u32, 2, 3, 7] {
            let parts = dir.join(format!("parts{n}"));
            let mut paths = run_shards(&spec, &parts, n);
            // Any order on the command line: the merge orders them by shard.
            paths.reverse();
            let merged = dir.join(format!("merged{n}"));
            let mut args = vec!["merge"];
            args.extend(paths.iter().map(String::as_str));
            args.extend(["-o", merged.to_str().unwrap()]);
            let o = mcverify(&args);
            assert_eq!(code(&o), verdict, "{name} at n = {n}: the same verdict");
            let said = String::from_utf8_lossy(&o.stdout);
            assert!(said.contains(&format!("read {n} partials")), "{said}");
            let got = files(&merged);
            assert_eq!(
                got.iter().map(|f| &f.0).collect::<Vec<_>>(),
                expected.iter().map(|f| &f.0).collect::<Vec<_>>(),
                "{name} at n = {n}: the same files"
            );
            for ((f, a), (_, b)) in got.iter().zip(&expected) {
                assert!(
                    a == b,
                    "{name} at n = {n}: {f} differs from the unsharded run's"
                );
            }
        }
    }
}

/// Every file under `dir` but `run.json`, by relative path.
fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for (f, bytes) in files(dir) {
        out.push((f, bytes));
    }
    let mut subdirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    subdirs.sort();
    for d in subdirs {
        let name = d.file_name().unwrap().to_string_lossy().to_string();
        out.extend(
            tree(&d)
                .into_iter()
                .map(|(f, b)| (format!("{name}/{f}"), b)),
        );
    }
    out
}

fn same_tree(got: &Path, expected: &Path, what: &str) {
    let (g, e) = (tree(got), tree(expected));
    assert_eq!(
        g.iter().map(|f| &f.0).collect::<Vec<_>>(),
        e.iter().map(|f| &f.0).collect::<Vec<_>>(),
        "{what}: the same files"
    );
    for ((f, a), (_, b)) in g.iter().zip(&e) {
        assert!(a == b, "{what}: {f} differs from the unsharded run's");
    }
}

#[test]
fn a_sharded_render_merges_to_the_unsharded_image() {
    let dir = scratch("image");
    let scene = "experiments/scenes/cornell-box/cornell_box.xml";
    let common = [
        "-D",
        "res=10",
        "--spp",
        "150",
        "--sampler",
        "sobol",
        "--seed",
        "3",
    ];
    let whole = dir.join("whole");
    std::fs::create_dir_all(&whole).unwrap();
    let mut args = vec!["render", scene];
    args.extend(common);
    let (img, var) = (whole.join("ref.exr"), whole.join("variance.exr"));
    args.extend([
        "-o",
        img.to_str().unwrap(),
        "--variance-out",
        var.to_str().unwrap(),
    ]);
    ok(&mcverify(&args));
    for n in [1u32, 2, 3, 7] {
        let out = dir.join(format!("n{n}"));
        let parts = dir.join(format!("parts{n}"));
        let mut names = Vec::new();
        for m in 0..n {
            let mut args = vec!["render", scene];
            args.extend(common);
            let shard = format!("{m}/{n}");
            args.extend(["-o", "x/ref.exr", "--shard", &shard, "--parts"]);
            args.push(parts.to_str().unwrap());
            ok(&mcverify(&args));
            names.push(parts.join(format!("partial-{m:05}-of-{n:05}.json")));
        }
        let mut args = vec!["merge"];
        args.extend(names.iter().map(|p| p.to_str().unwrap()));
        args.extend(["-o", out.to_str().unwrap()]);
        ok(&mcverify(&args));
        for f in ["ref.exr", "variance.exr"] {
            assert!(
                std::fs::read(out.join(f)).unwrap() == std::fs::read(whole.join(f)).unwrap(),
                "n = {n}: {f} differs from the unsharded render's"
            );
        }
    }
}

#[test]
fn a_sharded_report_merges_to_the_unsharded_report() {
    let dir = scratch("report");
    let exp = dir.join("experiments");
    std::fs::create_dir_all(&exp).unwrap();
    for (name, text) in [
        ("chi2.toml", SPECS[0].1),
        ("convergence.toml", SPECS[3].1),
        ("render-t.toml", RENDER),
        ("lecture.toml", "kind = \"lecture\"\n"),
    ] {
        std::fs::write(exp.join(name), text).unwrap();
    }
    let e = exp.to_str().unwrap();
    let whole = dir.join("whole");
    let verdict = code(&mcverify(&[
        "report",
        "--experiments",
        e,
        "--out",
        whole.to_str().unwrap(),
    ]));
    let parts = dir.join("parts");
    let p = parts.to_str().unwrap();
    for m in 0..3 {
        let s = format!("{m}/3");
        ok(&mcverify(&[
            "report",
            "--experiments",
            e,
            "--shard",
            &s,
            "--parts",
            p,
        ]));
    }
    let merged = dir.join("merged");
    let o = mcverify(&[
        "report",
        "--experiments",
        e,
        "--merge",
        "--parts",
        p,
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), verdict);
    same_tree(&merged, &whole, "report --merge");
    // A shard missing from one experiment is named.
    std::fs::remove_file(
        parts
            .join("convergence")
            .join("partial-00001-of-00003.json"),
    )
    .unwrap();
    let o = mcverify(&[
        "report",
        "--experiments",
        e,
        "--merge",
        "--parts",
        p,
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing shard(s) 1/3"));
}

fn refused(args: &[&str], names: &[&str]) {
    let o = mcverify(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    for n in names {
        assert!(err.contains(n), "{args:?}: the message names {n}: {err}");
    }
}

#[test]
fn bad_partial_sets_are_refused_with_the_file_named() {
    let dir = scratch("refusals");
    let spec = write_spec(&dir, SPECS[1].1);
    let p = run_shards(&spec, &dir.join("a"), 3);
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    // A missing shard.
    refused(
        &["merge", &p[0], &p[2], "-o", out],
        &["missing shard(s) 1/3"],
    );
    // A duplicate.
    let dup = dir.join("copy.json");
    std::fs::copy(&p[1], &dup).unwrap();
    let dup = dup.display().to_string();
    refused(
        &["merge", &p[0], &p[1], &dup, &p[2], "-o", out],
        &[&p[1], &dup, "both shard 1/3"],
    );
    // Another seed, another shard count, another kind.
    let other = write_spec(&dir.join("b"), &SPECS[1].1.replace("seed = 9", "seed = 10"));
    let q = run_shards(&other, &dir.join("b"), 3);
    refused(&["merge", &p[0], &q[1], &p[2], "-o", out], &[&q[1], "seed"]);
    let r = run_shards(&spec, &dir.join("c"), 2);
    refused(&["merge", &p[0], &r[1], "-o", out], &[&r[1], "shard count"]);
    let s = run_shards(&write_spec(&dir.join("d"), SPECS[2].1), &dir.join("d"), 3);
    refused(&["merge", &p[0], &s[1], &p[2], "-o", out], &[&s[1], "kind"]);
    // A corrupted partial: truncated, and one whose spec was edited.
    let text = std::fs::read_to_string(&p[1]).unwrap();
    let cut = dir.join("cut.json");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    let cut = cut.display().to_string();
    refused(
        &["merge", &p[0], &cut, &p[2], "-o", out],
        &[&cut, "not a complete"],
    );
    let edited = dir.join("edited.json");
    std::fs::write(&edited, text.replace("\"seeds\":5", "\"seeds\":6")).unwrap();
    let edited = edited.display().to_string();
    refused(
        &["merge", &p[0], &edited, &p[2], "-o", out],
        &[&edited, "spec hash"],
    );
    // A shard of a kind that does not shard, and a bad shard argument.
    let lecture = write_spec(&dir.join("e"), "kind = \"pointsets\"\n");
    refused(&["run", &lecture, "--shard", "0/2"], &["does not shard"]);
    refused(&["run", &spec, "--shard", "3/3"], &["shard"]);
    let o = Command::new(env!("CARGO_BIN_EXE_mcverify"))
        .args(["run", &spec, "--shard", "auto", "--out", out])
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("SLURM_ARRAY_TASK_ID"));
}

#[test]
fn array_variables_pick_the_shard() {
    let dir = scratch("auto");
    let spec = write_spec(&dir, SPECS[1].1);
    let parts = dir.join("parts");
    for task in 4..7 {
        let o = Command::new(env!("CARGO_BIN_EXE_mcverify"))
            .args([
                "run",
                &spec,
                "--shard",
                "auto",
                "--out",
                parts.to_str().unwrap(),
            ])
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "4")
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .env("SLURM_ARRAY_TASK_STEP", "1")
            .output()
            .unwrap();
        ok(&o);
    }
    let k8s = dir.join("k8s");
    for idx in 0..3 {
        let o = Command::new(env!("CARGO_BIN_EXE_mcverify"))
            .args([
                "run",
                &spec,
                "--shard",
                "auto/3",
                "--out",
                k8s.to_str().unwrap(),
            ])
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env("JOB_COMPLETION_INDEX", idx.to_string())
            .output()
            .unwrap();
        ok(&o);
    }
    for m in 0..3 {
        let f = format!("partial-{m:05}-of-00003.json");
        assert_eq!(
            std::fs::read(parts.join(&f)).unwrap(),
            std::fs::read(k8s.join(&f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn an_interrupted_shard_leaves_no_partial() {
    let dir = scratch("interrupted");
    let spec = write_spec(&dir, SPECS[1].1);
    let parts = dir.join("parts");
    // The partial's write is held open (the output layer's test delay), so the signal lands
    // while the temporary file exists: the case atomicity is for.
    let mut child = Command::new(env!("CARGO_BIN_EXE_mcverify"))
        .args([
            "run",
            &spec,
            "--shard",
            "0/2",
            "--out",
            parts.to_str().unwrap(),
        ])
        .env("MCVERIFY_TEST_WRITE_DELAY_MS", "20000")
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let listing = || -> Vec<String> {
        std::fs::read_dir(&parts)
            .map(|r| {
                r.filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().to_string())
                    .collect()
            })
            .unwrap_or_default()
    };
    let t0 = std::time::Instant::now();
    while listing().is_empty() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let writing = listing();
    assert!(
        writing.len() == 1 && !writing[0].starts_with("partial-"),
        "a temporary file while the partial is written: {writing:?}"
    );
    // SIGTERM, as Slurm sends on a time limit or scancel.
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let status = child.wait().unwrap();
    assert!(!status.success());
    assert!(listing().is_empty(), "left behind: {:?}", listing());
}
