//! The point-set commands end to end (`points`, `discrepancy`, `analyze`, `pointsets`), their exit
//! codes and error messages, and the study's determinism across thread counts.

use mcverify::sampler::{SamplerKind, points, points::parse_csv};
use mcverify::stats::discrepancy::{Method, discrepancy};
use mcverify::study::pointsets::{Pointsets, PointsetsSpec, run};
use mcverify::study::{self, SpecError};
use std::path::PathBuf;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mcverify"))
}

fn run_cli(args: &[&str]) -> Output {
    bin().args(args).output().expect("run mcverify")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mcverify-pointsets-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

#[test]
fn points_csv_and_json() {
    let o = run_cli(&[
        "points",
        "--sampler",
        "halton",
        "--randomize",
        "owen",
        "--n",
        "1024",
        "--dims",
        "2",
        "--seed",
        "7",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert_eq!(text.lines().count(), 1024);
    let ps = parse_csv(&text).unwrap();
    let expect = points(
        &SamplerKind::parse("halton", Some("owen"), None).unwrap(),
        1024,
        2,
        7,
        0,
    )
    .unwrap();
    assert_eq!(ps, expect, "CSV round-trips the exact values");

    let dir = tmp("json");
    let out = dir.join("p.json");
    let o = run_cli(&[
        "points",
        "--sampler",
        "sobol",
        "--n",
        "8",
        "--dims",
        "3",
        "--format",
        "json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["sampler"], "sobol-owen");
    assert_eq!(v["points"].as_array().unwrap().len(), 8);
    assert_eq!(v["points"][0].as_array().unwrap().len(), 3);
}

#[test]
fn discrepancy_prints_the_value_last() {
    let dir = tmp("disc");
    let file = dir.join("pts.csv");
    let ps = points(&SamplerKind::Independent, 300, 3, 1, 0).unwrap();
    std::fs::write(&file, format!("x,y,z\n{}", ps.to_csv())).unwrap();
    for (name, m) in [
        ("l2-star", Method::L2Star),
        ("cd", Method::Centered),
        ("wd", Method::WrapAround),
        ("md", Method::Mixture),
    ] {
        let o = run_cli(&["discrepancy", file.to_str().unwrap(), "--method", name]);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = String::from_utf8(o.stdout).unwrap();
        let last: f64 = text.split_whitespace().last().unwrap().parse().unwrap();
        assert_eq!(last, discrepancy(&ps, m), "{name}");
    }
}

#[test]
fn analyze_writes_plots_and_finds_the_net() {
    let dir = tmp("analyze");
    let file = dir.join("sobol.csv");
    let o = run_cli(&[
        "points",
        "--sampler",
        "sobol",
        "--randomize",
        "owen",
        "--n",
        "256",
        "--dims",
        "4",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("report");
    let o = run_cli(&[
        "analyze",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--k",
        "16",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("(t=0, m=8, 2)-net"), "{text}");
    for f in ["analysis.json", "scatter.png", "spectrum.png", "radial.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(v["n"], 256);
    assert!(v["worst_projection"]["value"].as_f64().unwrap() > 0.0);
}

#[test]
fn analyze_averages_spectra_over_files_and_reads_stdin() {
    let dir = tmp("analyze-many");
    let mut files = Vec::new();
    for seed in ["1", "2", "3"] {
        let file = dir.join(format!("sobol-{seed}.csv"));
        let o = run_cli(&[
            "points",
            "--sampler",
            "sobol",
            "--randomize",
            "owen",
            "--n",
            "64",
            "--dims",
            "3",
            "--seed",
            seed,
            "--out",
            file.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        files.push(file);
    }
    let out = dir.join("report");
    let mut args = vec!["analyze"];
    args.extend(files.iter().map(|f| f.to_str().unwrap()));
    args.extend(["--out", out.to_str().unwrap(), "--k", "8"]);
    let o = run_cli(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("averaged over 3 of 3 files"), "{text}");
    assert!(text.contains("star D*"), "{text}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(v["mean_spectrum"]["averaged"], 3);
    assert_eq!(v["files"].as_array().unwrap().len(), 3);
    // Owen-scrambled Sobol keeps the (0, m, 2)-net property of dims 0-1.
    assert_eq!(v["files"][0]["projection_t"][0]["t"], 0);
    assert!(v["files"][0]["star_discrepancy"].as_f64().unwrap() > 0.0);
    for f in ["analysis.json", "scatter.png", "spectrum.png", "radial.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
    // Standard input.
    let mut child = bin()
        .args(["analyze", "-", "--out", dir.join("stdin").to_str().unwrap()])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write as _;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(&std::fs::read(&files[0]).unwrap())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success());
    assert!(
        String::from_utf8(o.stdout)
            .unwrap()
            .contains("(t=0, m=6, 2)-net")
    );
}

#[test]
fn bad_input_exits_2_and_names_the_value() {
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["points", "--sampler", "hammersley", "--n", "4"],
            &["hammersley", "halton"],
        ),
        (
            &[
                "points",
                "--sampler",
                "halton",
                "--randomize",
                "shuffle",
                "--n",
                "4",
            ],
            &["shuffle", "permute"],
        ),
        (&["points", "--sampler", "sobol", "--n", "0"], &["n = 0"]),
        (
            &["points", "--sampler", "sobol", "--n", "4", "--dims", "0"],
            &["dims = 0"],
        ),
        (
            &["points", "--sampler", "sobol", "--n", "4", "--dims", "5000"],
            &["5000", "1024"],
        ),
        (
            &[
                "points",
                "--sampler",
                "halton",
                "--n",
                "4",
                "--dims",
                "1025",
            ],
            &["1025", "1024"],
        ),
        (
            &[
                "points",
                "--sampler",
                "stratified",
                "--strata",
                "4x4",
                "--n",
                "20",
            ],
            &["20", "4x4", "16"],
        ),
        (
            &["points", "--sampler", "stratified", "--n", "1000"],
            &["1000", "square"],
        ),
        (
            &[
                "points",
                "--sampler",
                "stratified",
                "--strata",
                "4by4",
                "--n",
                "16",
            ],
            &["4by4"],
        ),
        (
            &[
                "points",
                "--sampler",
                "sobol",
                "--n",
                "4",
                "--format",
                "xml",
            ],
            &["xml"],
        ),
        (
            &["discrepancy", "/nonexistent/points.csv"],
            &["/nonexistent/points.csv"],
        ),
    ];
    for (args, needles) in cases {
        let o = run_cli(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        for n in *needles {
            assert!(e.contains(n), "{args:?}: '{e}' lacks '{n}'");
        }
    }
    let dir = tmp("bad");
    let f = dir.join("bad.csv");
    std::fs::write(&f, "0.1,0.2\n0.3,1.5\n").unwrap();
    let o = run_cli(&["discrepancy", f.to_str().unwrap(), "--method", "cd"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("line 2, column 2") && stderr(&o).contains("1.5"),
        "{}",
        stderr(&o)
    );
    let o = run_cli(&["discrepancy", f.to_str().unwrap(), "--method", "star-ish"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("star-ish"));
}

/// A spec as `mcverify run` reads it: through the registry, at the quick scale.
fn parse_spec(text: &str) -> Result<Box<PointsetsSpec>, SpecError> {
    let exp = study::parse("x.toml", &format!("kind = \"pointsets\"\n{text}"))?;
    Ok(exp.spec::<Pointsets>().expect("a pointsets spec").clone())
}

fn quick_spec() -> &'static str {
    r#"
seed = 3
n = 64
replicates = 2
spectrum_k = 8
samplers = [
  { sampler = "independent" },
  { sampler = "stratified" },
  { sampler = "halton", randomize = "permute" },
  { sampler = "halton", randomize = "none" },
  { sampler = "sobol", randomize = "owen" },
]
[convergence]
ns = [16, 64]
[projections]
dims = 12
n = 128
samplers = [{ sampler = "halton", randomize = "none" }, { sampler = "sobol" }]
[stratification]
sobol_m = 6
halton_i = 2
halton_j = 2
replicates = 1
[lecture]
n = 256
"#
}

#[test]
fn study_is_identical_for_any_thread_count() {
    let spec = parse_spec(quick_spec()).unwrap();
    let with = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| serde_json::to_string(&run(&spec).unwrap()).unwrap())
    };
    let one = with(1);
    assert_eq!(one, with(2));
    assert_eq!(one, with(3));
    let r = run(&spec).unwrap();
    assert!(r.passed(), "{:?}", r.gates);
}

#[test]
fn spec_errors_name_the_field() {
    let e = parse_spec("seed = 1\nreplicate = 4\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("replicate") && e.contains("replicates"), "{e}");
    let e = parse_spec("[projections]\ndim = 4\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("dim"), "{e}");
    let e = parse_spec("samplers = [{ sampler = \"sobol\", scramble = \"owen\" }]\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("scramble"), "{e}");
    // A count a sampler cannot take is a validation error naming the field, the sampler and why.
    let spec = parse_spec("n = 1000\n").unwrap();
    let e = spec.validate().unwrap_err().to_string();
    assert!(
        e.contains("`n` = 1000") && e.contains("sampler") && e.contains("square"),
        "{e}"
    );
    let e = run(&spec).unwrap_err().to_string();
    assert!(e.contains("1000") && e.contains("square"), "{e}");
    // Out-of-range values name the field and the limit.
    let e = parse_spec("replicates = 0\n")
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(
        matches!(
            e,
            SpecError::Field {
                field: "replicates",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("1..=1024"), "{e}");
    let e = parse_spec("[projections]\nsamplers = [{ sampler = \"hammersley\" }]\n")
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("projections.samplers") && e.contains("hammersley"),
        "{e}"
    );
}

#[test]
fn pointsets_command_writes_the_report() {
    let dir = tmp("study");
    let spec = dir.join("quick.toml");
    std::fs::write(&spec, quick_spec()).unwrap();
    let out = dir.join("report");
    let o = run_cli(&[
        "pointsets",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "result.json",
        "run.json",
        "README.md",
        "scatter_all.png",
        "radial_spectra.png",
        "discrepancy_convergence.png",
        "spectrum_sobol-owen.png",
        "lecture_rng_vs_halton23.png",
        "lecture_halton_29_31.png",
        "worst_projections.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // A gate that cannot pass exits 1.
    std::fs::write(&spec, format!("{}artefact_factor = 1e9\n", quick_spec())).unwrap();
    let o = run_cli(&[
        "pointsets",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    std::fs::write(&spec, "bogus = 1\n").unwrap();
    let o = run_cli(&[
        "pointsets",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("bogus"));
}
