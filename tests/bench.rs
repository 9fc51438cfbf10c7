//! The benchmark through the binary: a tiny spec writes bench.json with every part's
//! measurements, the plots and summary.md. Timings are only checked to be positive, never
//! compared with thresholds.

use serde_json::Value;
use std::process::Command;

fn mcverify(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mcverify"))
        .args(args)
        .output()
        .expect("run mcverify")
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mcverify-bench-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn positive(v: &Value, what: &str) -> f64 {
    let x = v
        .as_f64()
        .unwrap_or_else(|| panic!("{what} is not a number: {v}"));
    assert!(x > 0.0 && x.is_finite(), "{what} = {x}");
    x
}

#[test]
fn a_tiny_bench_writes_every_measurement() {
    let dir = tmp("tiny");
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/experiments/scenes/cornell-box/cornell_box.xml"
    );
    let spec = format!(
        r#"kind = "bench"
repeats = 1
min_seconds = 0
[chi2]
samples = 20000
warps = ["cosine_hemisphere", "uniform_disk_*"]
[chi2_scaling]
n = [2000, 20000]
cells = [100, 1000]
cells_samples = 20000
[samplers]
values = 8192
dims = [2]
materialised = false
[convergence]
gate = false
default_replicates = 4
[render]
scene = "{scene}"
res = 16
spp = 1
[render_scaling]
triangles = [100, 1000]
res = 8
spp = 1
"#
    );
    let p = dir.join("bench.toml");
    std::fs::write(&p, spec).unwrap();
    let out = dir.join("out");
    let o = mcverify(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    assert_eq!(j["kind"], "bench");
    assert_eq!(j["version"], env!("CARGO_PKG_VERSION"));
    assert!(j["run"]["host"].is_string() && j["run"]["started_utc"].is_string());
    let r = &j["result"];
    let m = &r["machine"];
    assert!(m["rayon_threads"].as_u64().unwrap() >= 1);
    assert!(m["available_parallelism"].as_u64().unwrap() >= 1);
    positive(&r["total_seconds"], "total_seconds");
    let parts: Vec<&str> = r["parts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["part"].as_str().unwrap())
        .collect();
    assert_eq!(
        parts,
        [
            "chi2",
            "chi2_scaling",
            "samplers",
            "convergence",
            "render",
            "render_scaling"
        ]
    );

    let chi2 = r["chi2"].as_array().unwrap();
    let ids: Vec<&str> = chi2.iter().map(|w| w["id"].as_str().unwrap()).collect();
    assert!(ids.contains(&"cosine_hemisphere") && ids.contains(&"uniform_disk_concentric"));
    for w in chi2 {
        positive(&w["whole_test"]["best"], "whole_test");
        positive(&w["sampling_binning"]["best"], "sampling_binning");
        positive(&w["sampling_binning_samples_per_s"], "samples/s");
        assert_eq!(w["samples"], 20000);
    }

    let s = &r["chi2_scaling"];
    assert_eq!(s["vs_samples"].as_array().unwrap().len(), 2);
    assert_eq!(s["vs_cells"].as_array().unwrap().len(), 2);
    for key in [
        "whole_test_vs_samples",
        "sampling_binning_vs_samples",
        "whole_test_vs_cells",
        "sampling_binning_vs_cells",
    ] {
        assert!(s[key]["slope"].is_f64(), "{key}: {}", s[key]);
    }

    let samplers = r["samplers"].as_array().unwrap();
    assert!(samplers.iter().any(|v| v["sampler"] == "sobol-owen"));
    for v in samplers {
        positive(&v["values_per_second"], "values_per_second");
        assert!(v["materialised"].is_null());
    }

    let conv = r["convergence"].as_array().unwrap();
    assert_eq!(conv.len(), 1);
    assert_eq!(conv[0]["study"], "default");
    positive(&conv[0]["time"]["best"], "convergence time");

    let render = r["render"].as_array().unwrap();
    assert_eq!(render.len(), 2, "ao and direct on the Cornell box");
    for l in render {
        positive(&l["camera_samples_per_s"], "camera_samples_per_s");
        positive(&l["rays_per_s"], "rays_per_s");
    }

    let t = &r["render_scaling"];
    let pts = t["points"].as_array().unwrap();
    assert_eq!(pts.len(), 2);
    for p in pts {
        positive(&p["triangles"], "triangles");
        positive(&p["bvh_build"]["best"], "bvh_build");
        positive(&p["render"]["best"], "render");
    }
    assert!(t["bvh_build_vs_triangles"]["slope"].is_f64());
    assert!(t["render_vs_triangles"]["slope"].is_f64());

    for f in [
        "summary.md",
        "run.json",
        "chi2_time_vs_samples.png",
        "chi2_time_vs_samples.svg",
        "chi2_time_vs_cells.png",
        "render_time_vs_triangles.png",
        "render_time_vs_triangles.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(
        !out.join("result.json").exists(),
        "a bench is not reproducible"
    );
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("| `cosine_hemisphere` |"), "{md}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_bench_specs_name_the_field() {
    let dir = tmp("bad");
    let p = dir.join("bench.toml");
    for (text, field) in [
        ("kind = \"bench\"\nrepeats = 0\n", "repeats"),
        ("kind = \"bench\"\n[chi2]\nsampels = 10\n", "sampels"),
        (
            "kind = \"bench\"\n[render_scaling]\ntriangles = [100]\n",
            "render_scaling.triangles",
        ),
        ("kind = \"bench\"\nparts = [\"gpu\"]\n", "parts"),
    ] {
        std::fs::write(&p, text).unwrap();
        let o = mcverify(&["run", p.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{text}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(field), "{text}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
