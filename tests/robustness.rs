//! Bad input through the `mcverify` binary: every input path (spec files, scenes, meshes, point
//! files, command-line values, output locations) with malformed, mistyped, negative, zero, absurd
//! or missing input. Each must end with exit code 2 and a message on stderr that names the field,
//! file or path, never with a panic, a hang or an allocation of the absurd size. Also: an interrupt
//! (SIGINT) leaves no temporary and no corrupt file behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_mcverify");

fn mcverify(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run mcverify")
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mcverify-robust-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Exit 2, stderr names every needle, and nothing panicked.
#[track_caller]
fn assert_refused(o: &Output, what: &str, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{what}: expected exit 2, stderr:\n{err}\nstdout:\n{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(!err.contains("panicked"), "{what}: panicked:\n{err}");
    for n in needles {
        assert!(
            err.contains(n),
            "{what}: stderr does not name '{n}':\n{err}"
        );
    }
}

/// Write `text` to `dir/name` and run `mcverify run` on it (output under `dir/out`).
fn run_spec(dir: &Path, name: &str, text: &str) -> Output {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    mcverify(&["run", s(&p), "--out", s(&dir.join("out"))])
}

#[test]
fn bad_spec_files_name_the_file_and_field() {
    let dir = scratch("specs");
    let render = |extra: &str| {
        format!(
            "kind = \"render\"\nname = \"x\"\nscene = \"experiments/scenes/cornell-box/cornell_box.xml\"\nintegrator = \"direct\"\nstrategies = [\"mis\"]\nseed = 1\n{extra}"
        )
    };
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        // Malformed TOML and structure.
        (
            "malformed.toml",
            "kind = \"chi2\"\nsamples = \n".into(),
            vec!["malformed.toml"],
        ),
        (
            "unclosed.toml",
            "kind = \"chi2\"\nwarps = [\"a\"\n".into(),
            vec!["unclosed.toml"],
        ),
        (
            "nokind.toml",
            "samples = 5\n".into(),
            vec!["nokind.toml", "kind"],
        ),
        (
            "badkind.toml",
            "kind = \"chi3\"\n".into(),
            vec!["badkind.toml", "chi3"],
        ),
        (
            "kindtype.toml",
            "kind = 7\n".into(),
            vec!["kindtype.toml", "kind"],
        ),
        ("empty.toml", String::new(), vec!["empty.toml", "kind"]),
        // Unknown keys.
        (
            "unknown.toml",
            "kind = \"chi2\"\nsampels = 5\n".into(),
            vec!["unknown.toml", "sampels"],
        ),
        (
            "unknown-nested.toml",
            "kind = \"pointsets\"\n[projections]\ndim = 4\n".into(),
            vec!["unknown-nested.toml", "dim"],
        ),
        (
            "unknown-render.toml",
            render("colour = 1\n"),
            vec!["unknown-render.toml", "colour"],
        ),
        // Wrong types.
        (
            "type.toml",
            "kind = \"chi2\"\nsamples = \"many\"\n".into(),
            vec!["type.toml", "samples"],
        ),
        (
            "type-float.toml",
            "kind = \"chi2\"\nsamples = 1.5\n".into(),
            vec!["samples"],
        ),
        (
            "type-list.toml",
            "kind = \"chi2\"\nwarps = \"cosine*\"\n".into(),
            vec!["warps"],
        ),
        (
            "type-conv.toml",
            "kind = \"convergence\"\nreplicates = [4]\n".into(),
            vec!["replicates"],
        ),
        // Negative and zero counts.
        (
            "neg.toml",
            "kind = \"chi2\"\nsamples = -5\n".into(),
            vec!["neg.toml", "samples"],
        ),
        (
            "zero.toml",
            "kind = \"chi2\"\nsamples = 0\n".into(),
            vec!["samples", "2^40"],
        ),
        (
            "fa-zero.toml",
            "kind = \"chi2_false_alarm\"\nseeds = 0\n".into(),
            vec!["seeds", "65536"],
        ),
        (
            "pw-empty.toml",
            "kind = \"chi2_power\"\nsamples = []\nseeds = 2\nalpha = 0.01\n".into(),
            vec!["samples", "non-empty"],
        ),
        (
            "conv-rep.toml",
            "kind = \"convergence\"\nreplicates = 1\n".into(),
            vec!["replicates"],
        ),
        (
            "conv-n0.toml",
            "kind = \"convergence\"\nn = [0, 16]\n".into(),
            vec!["`n`"],
        ),
        (
            "conv-neg.toml",
            "kind = \"convergence\"\nn = [-16]\n".into(),
            vec!["n"],
        ),
        (
            "ps-rep.toml",
            "kind = \"pointsets\"\nreplicates = 0\n".into(),
            vec!["replicates"],
        ),
        ("r-spp0.toml", render("grid_spp = 0\n"), vec!["grid_spp"]),
        ("r-res0.toml", render("res = 0\n"), vec!["res"]),
        ("r-negres.toml", render("res = -48\n"), vec!["res"]),
        // Absurd sizes: refused with the limit before anything is allocated.
        (
            "huge.toml",
            "kind = \"chi2\"\nsamples = 1000000000000000\n".into(),
            vec!["huge.toml", "samples", "2^40"],
        ),
        (
            "huge-res.toml",
            "kind = \"chi2\"\nresolution = [100000, 100000]\n".into(),
            vec!["resolution", "4096"],
        ),
        (
            "fa-seeds.toml",
            "kind = \"chi2_false_alarm\"\nseeds = 1000000000\n".into(),
            vec!["seeds", "65536"],
        ),
        (
            "fa-total.toml",
            "kind = \"chi2_false_alarm\"\nseeds = 60000\nsamples = 1000000000000\n".into(),
            vec!["samples", "2^44"],
        ),
        (
            "pw-huge.toml",
            "kind = \"chi2_power\"\nsamples = [1000000000000000]\nseeds = 2\nalpha = 0.01\n".into(),
            vec!["samples", "2^40"],
        ),
        (
            "conv-reps.toml",
            "kind = \"convergence\"\nreplicates = 1000000000\n".into(),
            vec!["replicates", "65536"],
        ),
        (
            "conv-n.toml",
            "kind = \"convergence\"\nn = [1000000000000000]\n".into(),
            vec!["`n`", "2^24"],
        ),
        (
            "conv-boot.toml",
            "kind = \"convergence\"\nbootstrap = 4000000000\n".into(),
            vec!["bootstrap", "65536"],
        ),
        (
            "conv-errors.toml",
            format!(
                "kind = \"convergence\"\nreplicates = 65536\nn = {:?}\n",
                (1..=64).collect::<Vec<u64>>()
            ),
            vec!["replicates", "2^26"],
        ),
        (
            "ps-n.toml",
            "kind = \"pointsets\"\nn = 1000000000\n".into(),
            vec!["n", "65536"],
        ),
        (
            "ps-reps.toml",
            "kind = \"pointsets\"\nreplicates = 1000000\n".into(),
            vec!["replicates", "1024"],
        ),
        (
            "ps-dims.toml",
            "kind = \"pointsets\"\n[projections]\ndims = 1000000\n".into(),
            vec!["projections.dims", "64"],
        ),
        (
            "ps-ns.toml",
            "kind = \"pointsets\"\n[convergence]\nns = [64, 4294967296]\n".into(),
            vec!["convergence.ns", "65536"],
        ),
        (
            "ps-sobol.toml",
            "kind = \"pointsets\"\n[stratification]\nsobol_m = 70\n".into(),
            vec!["sobol_m", "16"],
        ),
        (
            "ps-halton.toml",
            "kind = \"pointsets\"\n[stratification]\nhalton_j = 100\n".into(),
            vec!["halton_i", "65536"],
        ),
        (
            "ps-lecture.toml",
            "kind = \"pointsets\"\n[lecture]\nn = 100000000\n".into(),
            vec!["lecture.n", "65536"],
        ),
        ("r-res.toml", render("res = 100000\n"), vec!["res", "4096"]),
        (
            "r-maxspp.toml",
            render("max_spp = 1073741824\n"),
            vec!["max_spp", "65536"],
        ),
        (
            "r-grid.toml",
            render("grid_spp = 1000000000\n"),
            vec!["grid_spp", "1048576"],
        ),
        (
            "r-ref.toml",
            render("reference_spp = 4000000000\n"),
            vec!["reference_spp", "1048576"],
        ),
        (
            "r-total.toml",
            render("res = 4096\nreference_spp = 1048576\n"),
            vec!["res", "camera samples", "2^36"],
        ),
        // Missing files referenced by a spec.
        (
            "r-noscene.toml",
            render("").replace(
                "experiments/scenes/cornell-box/cornell_box.xml",
                "/no/such/scene.xml",
            ),
            vec!["/no/such/scene.xml"],
        ),
    ];
    for (name, text, needles) in &cases {
        let o = run_spec(&dir, name, text);
        assert_refused(&o, name, needles);
    }
}

#[test]
fn missing_unreadable_and_non_text_spec_files() {
    let dir = scratch("spec-files");
    let o = mcverify(&["run", "/no/such/spec.toml"]);
    assert_refused(&o, "missing spec", &["/no/such/spec.toml"]);
    let o = mcverify(&["run", s(&dir)]);
    assert_refused(&o, "a directory as spec", &[s(&dir)]);
    let bin = dir.join("binary.toml");
    std::fs::write(&bin, [0xff, 0xfe, 0x00, 0x81]).unwrap();
    let o = mcverify(&["run", s(&bin)]);
    assert_refused(&o, "non-UTF-8 spec", &["binary.toml"]);
    let o = mcverify(&["pointsets", "/no/such/pointsets.toml"]);
    assert_refused(&o, "pointsets: missing spec", &["/no/such/pointsets.toml"]);
    let p = dir.join("ps.toml");
    std::fs::write(&p, "n = 1000000000\n").unwrap();
    let o = mcverify(&["pointsets", s(&p), "--out", s(&dir.join("out"))]);
    assert_refused(&o, "pointsets: absurd n", &["n", "65536"]);
    let o = mcverify(&[
        "report",
        "--experiments",
        "/no/such/dir",
        "--out",
        s(&dir.join("r")),
    ]);
    assert_refused(&o, "report: missing experiments", &["/no/such/dir"]);
}

/// A scene directory with a Cornell box whose walls are shipped meshes, one of them missing.
fn scene_dir(name: &str) -> PathBuf {
    let dir = scratch(name);
    let src = Path::new("experiments/scenes/cornell-box");
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    for e in std::fs::read_dir(src.join("meshes")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), dir.join("meshes").join(e.file_name())).unwrap();
    }
    std::fs::copy(src.join("cornell_box.xml"), dir.join("scene.xml")).unwrap();
    dir
}

#[test]
fn bad_scenes_and_meshes_name_file_and_element() {
    let dir = scene_dir("scenes");
    let good = std::fs::read_to_string(dir.join("scene.xml")).unwrap();
    let out = dir.join("out.png");
    let render = |scene: &Path, extra: &[&str]| {
        let mut a = vec!["render", s(scene), "--spp", "1", "-o", s(&out)];
        a.extend_from_slice(extra);
        mcverify(&a)
    };
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    // Missing scene file.
    let o = render(Path::new("/no/such/scene.xml"), &[]);
    assert_refused(&o, "missing scene", &["/no/such/scene.xml"]);
    // Malformed XML.
    let p = write("malformed.xml", &good[..good.len() / 2]);
    assert_refused(
        &render(&p, &[]),
        "truncated XML",
        &["malformed.xml", "malformed XML"],
    );
    // A mesh the scene refers to is missing.
    let p = write(
        "nomesh.xml",
        &good.replace("meshes/floor.obj", "meshes/no-such-floor.obj"),
    );
    assert_refused(
        &render(&p, &[]),
        "missing mesh",
        &["nomesh.xml", "no-such-floor.obj"],
    );
    let p = write("noply.xml", &good.replace("type=\"obj\"", "type=\"ply\""));
    assert_refused(
        &render(&p, &[]),
        "mesh of the wrong format",
        &["noply.xml", "PLY"],
    );
    // A corrupt mesh file.
    std::fs::write(dir.join("meshes/broken.obj"), "v 0 0 0\nv 1 0\nf 1 2 3\n").unwrap();
    let p = write(
        "broken.xml",
        &good.replace("meshes/floor.obj", "meshes/broken.obj"),
    );
    assert_refused(
        &render(&p, &[]),
        "corrupt mesh",
        &["broken.xml", "broken.obj"],
    );
    std::fs::write(
        dir.join("meshes/nan.obj"),
        "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let p = write(
        "nan.xml",
        &good.replace("meshes/floor.obj", "meshes/nan.obj"),
    );
    assert_refused(&render(&p, &[]), "NaN vertex", &["nan.xml", "not finite"]);
    // Absurd film and sample count in the scene, and through -D.
    let p = write(
        "huge.xml",
        &good.replace("value=\"$res\"", "value=\"1000000000\""),
    );
    assert_refused(
        &render(&p, &[]),
        "huge film",
        &["huge.xml", "film", "too large"],
    );
    assert_refused(
        &render(&dir.join("scene.xml"), &["-D", "res=1000000"]),
        "huge film by -D",
        &["film", "too large"],
    );
    assert_refused(
        &render(&dir.join("scene.xml"), &["-D", "res=-3"]),
        "negative film by -D",
        &["width", "positive"],
    );
    assert_refused(
        &render(&dir.join("scene.xml"), &["-D", "res=abc"]),
        "non-numeric film by -D",
        &["width", "not an integer"],
    );
    let p = write(
        "spp.xml",
        &good.replace("value=\"$spp\"", "value=\"4000000000\""),
    );
    let o = mcverify(&["render", s(&p), "-o", s(&dir.join("o.png"))]);
    assert_refused(
        &o,
        "huge sample_count",
        &["spp.xml", "sample_count", "1048576"],
    );
    let p = write(
        "fov.xml",
        &good.replace("name=\"fov\" value=\"", "name=\"fov\" value=\"nan"),
    );
    assert_refused(&render(&p, &[]), "NaN fov", &["fov.xml", "fov"]);
    let p = write("nested.xml", &nested_bsdfs(100_000));
    assert_refused(
        &render(&p, &[]),
        "deeply nested BSDFs",
        &["nested.xml", "one-sided"],
    );
}

/// A scene whose only BSDF nests `depth` two-sided BSDFs (must be refused, not recurse).
fn nested_bsdfs(depth: usize) -> String {
    let mut s = String::from("<scene version=\"3.0.0\">");
    s.push_str("<bsdf type=\"twosided\" id=\"x\">");
    s.push_str(&"<bsdf type=\"twosided\">".repeat(depth));
    s.push_str(&"</bsdf>".repeat(depth + 1));
    s.push_str("</scene>");
    s
}

#[test]
fn bad_command_line_values_are_named() {
    let dir = scratch("args");
    let cornell = "experiments/scenes/cornell-box/cornell_box.xml";
    let png = dir.join("x.png");
    let png = s(&png);
    let txt = dir.join("x.txt");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["chi2", "--samples", "0"], vec!["samples", "2^40"]),
        (
            vec!["chi2", "--samples", "1000000000000000"],
            vec!["samples", "2^40"],
        ),
        (vec!["chi2", "--samples=-3"], vec!["--samples"]),
        (vec!["chi2", "--samples", "abc"], vec!["--samples"]),
        (
            vec!["chi2", "--warp", "no_such_warp"],
            vec!["no_such_warp", "known ids"],
        ),
        (vec!["chi2", "--alpha", "1.5"], vec!["alpha"]),
        (vec!["chi2", "--alpha", "nan"], vec!["alpha"]),
        (
            vec!["render", cornell, "--spp", "0", "-o", png],
            vec!["--spp", "1048576"],
        ),
        (
            vec!["render", cornell, "--spp", "4000000000", "-o", png],
            vec!["--spp", "1048576"],
        ),
        (
            vec!["render", cornell, "--spp", "100000000000", "-o", png],
            vec!["--spp"],
        ),
        (
            vec![
                "render", cornell, "--spp", "1000000", "-D", "res=512", "-o", png,
            ],
            vec!["--spp", "camera samples", "2^36"],
        ),
        (
            vec!["render", cornell, "--sampler", "magic", "-o", png],
            vec!["magic"],
        ),
        (
            vec!["render", cornell, "--integrator", "path", "-o", png],
            vec!["path"],
        ),
        (
            vec!["render", cornell, "--strategy", "magic", "-o", png],
            vec!["magic"],
        ),
        (
            vec!["render", cornell, "-D", "novalue", "-o", png],
            vec!["-D", "novalue"],
        ),
        (
            vec!["render", cornell, "-o", s(&txt)],
            vec!["x.txt", ".exr or .png"],
        ),
        (
            vec![
                "render",
                cornell,
                "--spp",
                "1",
                "-D",
                "res=8",
                "-o",
                png,
                "--reference",
                "/no/ref.exr",
                "--reference-spp",
                "4",
            ],
            vec!["/no/ref.exr"],
        ),
        (
            vec!["points", "--sampler", "halton", "--n", "0"],
            vec!["n = 0"],
        ),
        (
            vec!["points", "--sampler", "halton", "--n", "1000000000000000"],
            vec!["n = 1000000000000000", "limit"],
        ),
        (
            vec![
                "points",
                "--sampler",
                "independent",
                "--n",
                "100000000",
                "--dims",
                "8",
            ],
            vec!["limit"],
        ),
        (
            vec!["points", "--sampler", "halton", "--n", "4", "--dims", "0"],
            vec!["dims = 0"],
        ),
        (
            vec!["points", "--sampler", "nope", "--n", "4"],
            vec!["nope"],
        ),
        (
            vec![
                "points",
                "--sampler",
                "sobol",
                "--randomize",
                "nope",
                "--n",
                "4",
            ],
            vec!["nope"],
        ),
        (
            vec![
                "points",
                "--sampler",
                "stratified",
                "--strata",
                "0x0",
                "--n",
                "4",
            ],
            vec!["strata"],
        ),
        (vec!["discrepancy", "/no/such.csv"], vec!["/no/such.csv"]),
        (vec!["analyze", "/no/such.csv"], vec!["/no/such.csv"]),
        (vec!["analyze", "/no/such.csv", "--k", "0"], vec!["--k"]),
        (
            vec!["bench", "render", "--spp", "0"],
            vec!["--spp", "1048576"],
        ),
        (
            vec!["bench", "render", "--res", "100000"],
            vec!["--res", "4096"],
        ),
        (
            vec!["bench", "render", "--big-mesh", "1000000000000"],
            vec!["--big-mesh"],
        ),
        (
            vec!["bench", "points", "--values", "1000000000000000"],
            vec!["--values"],
        ),
        (vec!["frobnicate"], vec!["frobnicate"]),
    ];
    for (args, needles) in &cases {
        let o = mcverify(args);
        assert_refused(&o, &format!("{args:?}"), needles);
    }
}

#[test]
fn bad_point_files_are_named() {
    let dir = scratch("points");
    let cases: &[(&str, &str, &[&str])] = &[
        ("empty.csv", "", &["empty.csv"]),
        ("text.csv", "x,y\nhello,world\n", &["text.csv"]),
        ("ragged.csv", "0.1,0.2\n0.3\n", &["ragged.csv", "line 2"]),
        ("range.csv", "0.1,0.2\n1.5,0.3\n", &["range.csv", "line 2"]),
        ("nan.csv", "0.1,0.2\nnan,0.3\n", &["nan.csv", "line 2"]),
    ];
    for (name, text, needles) in cases {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        assert_refused(&mcverify(&["discrepancy", s(&p)]), name, needles);
        let o = mcverify(&["analyze", s(&p), "--out", s(&dir.join("out"))]);
        assert_refused(&o, name, needles);
    }
    let p = dir.join("ok.csv");
    std::fs::write(&p, "0.1,0.2\n0.3,0.4\n").unwrap();
    let o = mcverify(&["discrepancy", s(&p), "--method", "l3"]);
    assert_refused(&o, "unknown method", &["l3"]);
}

#[test]
fn unwritable_output_locations_are_named() {
    let dir = scratch("out");
    let file = dir.join("regular-file");
    std::fs::write(&file, "not a directory\n").unwrap();
    let under = file.join("sub");
    let u = s(&under);
    let cornell = "experiments/scenes/cornell-box/cornell_box.xml";
    let spec = dir.join("chi2.toml");
    std::fs::write(
        &spec,
        "kind = \"chi2\"\nsamples = 20000\nwarps = [\"cosine_hemisphere\"]\n",
    )
    .unwrap();
    let png = format!("{u}/x.png");
    let exr = format!("{u}/x.exr");
    let csv = format!("{u}/x.csv");
    let cases: Vec<Vec<&str>> = vec![
        vec![
            "chi2",
            "--warp",
            "cosine_hemisphere",
            "--samples",
            "20000",
            "--out",
            u,
        ],
        vec!["run", s(&spec), "--out", u],
        vec!["render", cornell, "--spp", "1", "-D", "res=8", "-o", &png],
        vec!["render", cornell, "--spp", "1", "-D", "res=8", "-o", &exr],
        vec!["points", "--sampler", "halton", "--n", "16", "--out", &csv],
        vec![
            "points",
            "--sampler",
            "halton",
            "--n",
            "16",
            "--format",
            "json",
            "--out",
            &csv,
        ],
    ];
    for args in &cases {
        let o = mcverify(args);
        assert_refused(
            &o,
            &format!("{args:?}"),
            &[s(&file), "is a file, not a directory"],
        );
    }
    // The output path is a directory.
    let adir = dir.join("adir.png");
    std::fs::create_dir_all(&adir).unwrap();
    let o = mcverify(&[
        "render",
        cornell,
        "--spp",
        "1",
        "-D",
        "res=8",
        "-o",
        s(&adir),
    ]);
    assert_refused(&o, "output is a directory", &[s(&adir)]);
    // A read-only directory: refused with the path, unless we run as root (which may write it).
    let ro = dir.join("read-only");
    std::fs::create_dir_all(&ro).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    let target = ro.join("x.csv");
    let o = mcverify(&[
        "points",
        "--sampler",
        "halton",
        "--n",
        "16",
        "--out",
        s(&target),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    match o.status.code() {
        Some(0) => assert!(target.exists(), "exit 0 but nothing written"),
        _ => assert_refused(&o, "read-only dir", &[s(&target)]),
    }
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    // Nothing half-written or temporary was left anywhere.
    assert_no_temp_files(&dir);
}

/// Every file under `dir` (recursively).
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out
}

#[track_caller]
fn assert_no_temp_files(dir: &Path) {
    let tmp: Vec<PathBuf> = files(dir)
        .into_iter()
        .filter(|p| p.file_name().unwrap().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(tmp.is_empty(), "temporary files left: {tmp:?}");
}

#[track_caller]
fn assert_json_parses(dir: &Path) -> usize {
    let mut n = 0;
    for p in files(dir) {
        if p.extension().is_some_and(|e| e == "json") {
            let text = std::fs::read_to_string(&p).unwrap();
            serde_json::from_str::<serde_json::Value>(&text)
                .unwrap_or_else(|e| panic!("{} does not parse: {e}", p.display()));
            n += 1;
        }
    }
    n
}

fn interrupt(pid: u32) {
    let st = Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status()
        .expect("run kill");
    assert!(st.success(), "kill -INT failed");
}

/// Wait for the child, at most `limit`; kill it (and fail) on a hang.
fn wait(child: &mut std::process::Child, limit: Duration) -> std::process::ExitStatus {
    let t0 = Instant::now();
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            return st;
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            panic!("mcverify did not exit within {limit:?} of the interrupt");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn an_interrupt_during_report_writing_leaves_no_temporary_or_corrupt_file() {
    // Each report file is held as a temporary file for 3 s before its rename (a test hook), so the
    // interrupt surely lands while temporary files exist; they must be removed.
    let dir = scratch("interrupt-writes");
    let out = dir.join("out");
    // A first, complete run: its result.json must survive the interrupted second run intact.
    let o = mcverify(&[
        "chi2",
        "--warp",
        "cosine_hemisphere",
        "--samples",
        "20000",
        "--no-plots",
        "--out",
        s(&out),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut child = Command::new(BIN)
        .args([
            "chi2",
            "--warp",
            "*disk*",
            "--samples",
            "20000",
            "--out",
            s(&out),
        ])
        .env("MCVERIFY_TEST_WRITE_DELAY_MS", "3000")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let seen = loop {
        let tmp = files(&out)
            .into_iter()
            .any(|p| p.file_name().unwrap().to_string_lossy().contains(".tmp"));
        if tmp || t0.elapsed() > Duration::from_secs(60) {
            break tmp;
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    assert!(seen, "no temporary file appeared");
    interrupt(child.id());
    let st = wait(&mut child, Duration::from_secs(20));
    let mut err = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert_eq!(st.code(), Some(130), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_no_temp_files(&dir);
    assert!(
        assert_json_parses(&dir) >= 1,
        "the first run's JSON files are gone"
    );
}

#[test]
fn an_interrupt_during_a_long_run_leaves_no_partial_output() {
    // Interrupt a long render and a long chi-square run at several moments, without the hook.
    let dir = scratch("interrupt-runs");
    for (k, delay_ms) in [300u64, 900, 1500].into_iter().enumerate() {
        let out = dir.join(format!("run{k}"));
        let img = out.join("img.exr");
        let runs: [Vec<&str>; 2] = [
            vec![
                "render",
                "experiments/scenes/cornell-box/cornell_box.xml",
                "--spp",
                "100000",
                "-D",
                "res=64",
                "-o",
                s(&img),
            ],
            vec!["chi2", "--samples", "100000000", "--out", s(&out)],
        ];
        for args in runs {
            let mut child = Command::new(BIN)
                .args(&args)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap();
            std::thread::sleep(Duration::from_millis(delay_ms));
            interrupt(child.id());
            let st = wait(&mut child, Duration::from_secs(20));
            assert_eq!(st.code(), Some(130), "{args:?}");
        }
        assert!(!img.exists(), "an interrupted render wrote its image");
    }
    assert_no_temp_files(&dir);
    assert_json_parses(&dir);
}
