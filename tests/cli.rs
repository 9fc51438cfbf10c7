//! The `mcverify` binary: exit codes, messages, the JSON interface, byte-stable results.

use std::process::Command;

fn mcverify(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mcverify"))
        .args(args)
        .output()
        .expect("run mcverify")
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mcverify-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Each subcommand's help starts with the one-line description `mcverify --help` lists (its
/// arguments are built only when invoked, and a doc comment on an `Args` struct would replace it).
#[test]
fn subcommand_help_starts_with_its_listed_description() {
    let top = String::from_utf8_lossy(&mcverify(&["--help"]).stdout).to_string();
    let mut checked = 0;
    for line in top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
    {
        let Some((name, about)) = line.trim().split_once(char::is_whitespace) else {
            break;
        };
        if name == "help" {
            continue;
        }
        let o = mcverify(&[name, "--help"]);
        assert_eq!(o.status.code(), Some(0), "{name}");
        let help = String::from_utf8_lossy(&o.stdout);
        assert!(
            help.starts_with(about.trim()),
            "{name}: {about:?} vs {:?}",
            help.lines().next()
        );
        checked += 1;
    }
    assert!(checked >= 10, "{top}");
}

#[test]
fn bad_usage_exits_2_with_a_message() {
    for args in [
        vec!["chi2", "--samples", "abc"],
        vec!["chi2", "--samples", "0"],
        vec!["chi2", "--warp", "no_such_warp"],
        vec!["chi2", "--alpha", "1.5"],
        vec!["run", "/no/such/spec.toml"],
        vec!["frobnicate"],
    ] {
        let o = mcverify(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("error"), "{args:?}: {err}");
    }
    let o = mcverify(&["chi2", "--warp", "no_such_warp"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("no_such_warp"));
}

#[test]
fn a_malformed_spec_names_the_field() {
    let dir = tmp("spec");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("bad.toml");
    std::fs::write(&p, "kind = \"chi2\"\nsampels = 10\n").unwrap();
    let o = mcverify(&["run", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("sampels"));
    std::fs::write(&p, "kind = \"chi2\"\nsamples = \"many\"\n").unwrap();
    let o = mcverify(&["run", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("samples"));
}

#[test]
fn json_interface_carries_the_promised_fields() {
    let out = tmp("json");
    let o = mcverify(&[
        "chi2",
        "--warp",
        "cosine_hemisphere",
        "--warp",
        "planted_cosine_claimed_uniform",
        "--samples",
        "200000",
        "--json",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON");
    let cases = v["cases"].as_array().expect("cases array");
    assert_eq!(cases.len(), 2);
    for c in cases {
        for key in [
            "name",
            "planted",
            "accepted",
            "p_value",
            "statistic",
            "dof",
            "samples",
            "reason",
        ] {
            assert!(c.get(key).is_some(), "missing {key} in {c}");
        }
        assert_eq!(c["samples"], 200000);
        assert_eq!(
            c["accepted"].as_bool().unwrap(),
            !c["planted"].as_bool().unwrap()
        );
    }
    assert!(out.join("result.json").exists() && out.join("run.json").exists());
}

#[test]
fn a_planted_bug_accepted_fails_the_gate_with_exit_1() {
    // At 2000 samples the density's NaN at the disk's centre is never drawn (nor is it a
    // quadrature node): the bug goes unseen, and the gate must say so. (The 1 % GGX roughness
    // error this test used is now caught at any N by the pointwise Jacobian check.)
    let out = tmp("gate");
    let o = mcverify(&[
        "chi2",
        "--warp",
        "planted_disk_nan_at_center",
        "--samples",
        "2000",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("FAIL"));
}

#[test]
fn result_json_is_byte_identical_across_thread_counts() {
    let run = |threads: &str, name: &str| {
        let out = tmp(name);
        let o = Command::new(env!("CARGO_BIN_EXE_mcverify"))
            .args([
                "chi2",
                "--warp",
                "*disk*",
                "--warp",
                "light*",
                "--samples",
                "300000",
                "--seed",
                "4",
                "--out",
                out.to_str().unwrap(),
            ])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0));
        std::fs::read(out.join("result.json")).unwrap()
    };
    assert!(
        run("1", "t1") == run("2", "t2"),
        "result.json differs between 1 and 2 threads"
    );
}

/// `--time-limit` stops a run that takes too long (a CI watchdog) with exit 124 and says so,
/// and leaves no temporary file.
#[test]
fn a_time_limit_stops_a_long_run_with_its_own_exit_code() {
    let out = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("time-limit");
    let _ = std::fs::remove_dir_all(&out);
    let t0 = std::time::Instant::now();
    let o = mcverify(&[
        "chi2",
        "--samples",
        "1000000000",
        "--time-limit",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(124), "{err}");
    assert!(err.contains("time limit of 0.5 s"), "{err}");
    assert!(t0.elapsed().as_secs_f64() < 10.0);
    let o = mcverify(&["chi2", "--time-limit", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("time limit"));
}
