//! The binary: `mcverify render` and its input errors, and the render study through `mcverify run`.

use super::*;

// ---------------------------------------------------------------------------------------------
// The binary

fn bin() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_mcverify"));
    c.current_dir(root());
    c
}

#[test]
fn cli_renders_and_reports_bad_input_with_exit_2() {
    let out = std::env::temp_dir().join(format!("mcverify-cli-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let exr = out.join("a.exr");
    let st = bin()
        .args(["render", CORNELL, "-D", "res=16", "--spp", "2", "-o"])
        .arg(&exr)
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(0));
    assert_eq!(Image::read_exr(&exr).unwrap().width, 16);
    let png = out.join("a.png");
    let st = bin()
        .args([
            "render",
            CORNELL_AO,
            "--integrator",
            "ao",
            "--strategy",
            "uniform",
            "-D",
            "res=8",
            "--spp",
            "1",
            "--seed",
            "3",
            "-o",
        ])
        .arg(&png)
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(0));
    assert!(png.is_file());
    // Bad input: exit 2, a message naming the problem, no panic.
    let dir = dir_with(
        "cli",
        &[
            (
                "noemit.xml",
                format!("<scene>{SENSOR}<shape type=\"cube\"/></scene>").as_bytes(),
            ),
            ("bad.xml", b"<scene><oops></scene>"),
        ],
    );
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "render".into(),
                dir.join("noemit.xml").display().to_string(),
            ],
            "no emitter",
        ),
        (
            vec!["render".into(), dir.join("bad.xml").display().to_string()],
            "malformed XML",
        ),
        (
            vec!["render".into(), "does/not/exist.xml".into()],
            "cannot read scene",
        ),
        (
            vec![
                "render".into(),
                CORNELL.into(),
                "--integrator".into(),
                "path".into(),
            ],
            "unknown integrator",
        ),
        (
            vec![
                "render".into(),
                CORNELL.into(),
                "--strategy".into(),
                "magic".into(),
            ],
            "unknown direct strategy",
        ),
        (
            vec![
                "render".into(),
                CORNELL.into(),
                "--sampler".into(),
                "magic".into(),
            ],
            "unknown sampler",
        ),
    ];
    for (args, needle) in cases {
        let o = bin()
            .args(&args)
            .arg("-o")
            .arg(out.join("x.exr"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let o = bin()
        .args(["render", CORNELL, "-o"])
        .arg(out.join("x.jpg"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    // A failed gate: compare a 1-spp AO image with the direct reference -> exit 1.
    let o = bin()
        .args([
            "render",
            CORNELL_AO,
            "--integrator",
            "ao",
            "-D",
            "res=64",
            "--spp",
            "2",
            "--reference",
            "tests/data/cornell_direct_mitsuba_64px.exr",
            "--reference-spp",
            "65536",
            "-o",
        ])
        .arg(out.join("g.exr"))
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::remove_dir_all(out).ok();
}

/// `mcverify run` on a tiny render spec: report files exist, result.json is byte-identical across
/// runs and thread counts, and the second run reuses the cached reference.
#[test]
fn render_study_is_reproducible_and_caches_its_reference() {
    let base = std::env::temp_dir().join(format!("mcverify-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).unwrap();
    let spec = base.join("render-tiny.toml");
    let scene = root().join(CORNELL);
    std::fs::write(
        &spec,
        format!(
            "kind = \"render\"\nname = \"tiny\"\nscene = {:?}\nintegrator = \"direct\"\nstrategies = [\"light\", \"cosine\"]\nres = 8\nmax_spp = 8\nfit_from_spp = 1\ngrid_spp = 4\nreference_spp = 64\nseed = 5\n",
            scene.display().to_string()
        ),
    )
    .unwrap();
    let run = |threads: &str, out: &str| {
        let o = bin()
            .env("RAYON_NUM_THREADS", threads)
            .args(["run"])
            .arg(&spec)
            .arg("--out")
            .arg(base.join(out))
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        base.join(out)
    };
    let a = run("1", "a");
    for f in [
        "result.json",
        "run.json",
        "reference.exr",
        "reference_variance.exr",
        "grid.png",
        "rmse.png",
        "relmse.svg",
        "direct-light-independent-4spp.png",
    ] {
        assert!(a.join(f).is_file(), "{f}");
    }
    let first = std::fs::read(a.join("result.json")).unwrap();
    let run_json = |d: &Path| std::fs::read_to_string(d.join("run.json")).unwrap();
    assert!(run_json(&a).contains("\"reference_reused\": 0.0"));
    let a2 = run("2", "a");
    assert!(run_json(&a2).contains("\"reference_reused\": 1.0"));
    assert_eq!(first, std::fs::read(a2.join("result.json")).unwrap());
    let b = run("2", "b");
    assert_eq!(
        first,
        std::fs::read(b.join("result.json")).unwrap(),
        "fresh reference, other thread count"
    );
    let v: serde_json::Value = serde_json::from_slice(&first).unwrap();
    assert_eq!(v["kind"], "render");
    assert_eq!(v["result"]["curves"].as_array().unwrap().len(), 2);
    // A bad field: exit 2 naming it.
    std::fs::write(&spec, "kind = \"render\"\nname = \"tiny\"\nscene = \"x.xml\"\nintegrator = \"direct\"\nstrategies = [\"light\"]\nseed = 1\nspp = 3\n").unwrap();
    let o = bin()
        .args(["run"])
        .arg(&spec)
        .arg("--out")
        .arg(base.join("c"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("spp"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::remove_dir_all(base).ok();
}
