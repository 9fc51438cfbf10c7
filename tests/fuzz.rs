//! Property-based fuzzing of the input parsers, inside `cargo test`.
//!
//! Targets, [`CASES`] = 50,000 generated inputs each (fixed ChaCha seeds, so every run sees the
//! same inputs; no failure files are written):
//! - the Mitsuba-XML scene parser ([`SceneDesc::parse`], then [`World::new`] on what it accepts),
//!   fed mutations of every shipped scene (`experiments/scenes/**/*.xml`);
//! - the experiment spec parser ([`mcverify::study::parse`] and [`Experiment::validate`]), fed
//!   mutations of every shipped spec (`experiments/*.toml`);
//! - the mesh parsers of the files a scene refers to (PLY bytes and OBJ text), fed mutations of
//!   small valid meshes.
//!
//! Mutations, one to four per input: byte flips, truncations, deletion and duplication of byte
//! ranges, insertion of random strings; for XML, deletion and duplication of whole elements and of
//! attributes, and attribute values replaced by hostile ones (NaN, infinities, 1e308, 1e400,
//! negative and zero sizes, integers past u32 and u64, `$undefined` references, lists of the wrong
//! length, random text); for TOML, deletion and duplication of lines, values replaced by hostile
//! ones (the same numbers, wrong types, empty and nested lists, tables) and random `key = value`
//! lines.
//!
//! Properties: parsing returns `Ok` or `Err` and never panics; an error message is not empty;
//! whatever is accepted respects the size limits (film at most `MAX_PIXELS`, spp at most
//! `MAX_SPP`; a spec that validates asks for no more than its documented limits), so nothing
//! absurd is ever allocated. A panic fails the test with the shrunk input.
//!
//! Time: about 4 s in release for all three targets on two cores (`cargo test --release --test fuzz`;
//! 200,000 cases per target took 18 s). `MCVERIFY_FUZZ_CASES=n` and `MCVERIFY_FUZZ_SEED=s` run a
//! deeper or different search by hand; `MCVERIFY_FUZZ_LOG=file` writes each scene and OBJ input
//! there before it runs (to catch an abort).

use mcverify::render::scene::SceneDesc;
use mcverify::render::world::World;
use mcverify::render::{MAX_PIXELS, MAX_SPP, mesh};
use mcverify::study;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::path::{Path, PathBuf};

/// Generated inputs per target.
pub const CASES: u32 = 50_000;

/// Cases per target: [`CASES`], or `MCVERIFY_FUZZ_CASES` for a deeper run by hand.
fn cases() -> u32 {
    std::env::var("MCVERIFY_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(CASES)
}

/// The runner of target `tag`: a fixed seed, unless `MCVERIFY_FUZZ_SEED` picks another (to
/// explore by hand; the default run is always the same).
fn runner(tag: u8) -> TestRunner {
    let config = Config {
        cases: cases(),
        failure_persistence: None,
        max_shrink_iters: 1024,
        ..Config::default()
    };
    let mut seed = [0x5eu8; 32];
    seed[0] = tag;
    if let Some(v) = std::env::var("MCVERIFY_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
    {
        seed[1..9].copy_from_slice(&v.to_le_bytes());
    }
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &seed))
}

/// Hostile attribute and value texts.
const HOSTILE_NUMBERS: &[&str] = &[
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "infinity",
    "1e308",
    "-1e308",
    "1e400",
    "1e-320",
    "0",
    "-0",
    "-1",
    "-48",
    "0.5",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "1000000000",
    "1000000000000000",
    "65536",
    "1048577",
    "16777217",
    "",
    " ",
    "$res",
    "$spp",
    "$undefined",
    "$",
    "$$",
    "1, 2",
    "1 2 3 4",
    "nan, nan, nan",
    "0, 0, 0",
    "1e308, 1e308, 1e308",
    "1e308, -1e308, 1e308",
    "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0",
    "1e308 0 0 0 0 1e308 0 0 0 0 1e308 0 0 0 0 1",
    "1e-300 0 0 0 0 1e-300 0 0 0 0 1e-300 0 0 0 0 1",
    "true",
    "twosided",
    "diffuse",
    "box",
    "gaussian",
    "../../../../etc/passwd",
    "/dev/zero",
    "meshes/nope.obj",
    "\u{0}",
    "é€😀",
];

fn random_text() -> impl Strategy<Value = String> {
    prop::collection::vec(any::<char>(), 0..16).prop_map(String::from_iter)
}

fn hostile_value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::sample::select(HOSTILE_NUMBERS).prop_map(str::to_string),
        1 => any::<f64>().prop_map(|v| v.to_string()),
        1 => any::<i64>().prop_map(|v| v.to_string()),
        1 => random_text(),
    ]
}

/// One mutation; positions and indices are taken modulo the current input's size.
#[derive(Debug, Clone)]
enum Mutation {
    FlipByte(usize, u8),
    Truncate(usize),
    DeleteRange(usize, usize),
    DuplicateRange(usize, usize),
    Insert(usize, String),
    /// Structural (XML: element / attribute; TOML: line), by index.
    DeleteUnit(usize),
    DuplicateUnit(usize),
    DeleteAttribute(usize),
    DuplicateAttribute(usize),
    SetValue(usize, String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let pos = any::<usize>();
    prop_oneof![
        2 => (pos, 1u8..=255).prop_map(|(a, b)| Mutation::FlipByte(a, b)),
        1 => pos.prop_map(Mutation::Truncate),
        1 => (pos, 1usize..64).prop_map(|(a, b)| Mutation::DeleteRange(a, b)),
        1 => (pos, 1usize..64).prop_map(|(a, b)| Mutation::DuplicateRange(a, b)),
        1 => (pos, prop_oneof![random_text(), hostile_value()])
            .prop_map(|(a, t)| Mutation::Insert(a, t)),
        2 => pos.prop_map(Mutation::DeleteUnit),
        2 => pos.prop_map(Mutation::DuplicateUnit),
        1 => pos.prop_map(Mutation::DeleteAttribute),
        1 => pos.prop_map(Mutation::DuplicateAttribute),
        6 => (pos, hostile_value()).prop_map(|(a, v)| Mutation::SetValue(a, v)),
    ]
}

fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(mutation(), 1..=4)
}

/// Largest char boundary <= `i` (inputs stay valid UTF-8 for the text parsers).
fn floor_boundary(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The byte-level mutations, shared by every target; `None` for a structural one.
fn apply_raw(text: &str, m: &Mutation) -> Option<String> {
    let n = text.len().max(1);
    let at = |a: usize| floor_boundary(text, a % n);
    let span = |a: usize, l: usize| {
        let s = at(a);
        (s, floor_boundary(text, s + l))
    };
    Some(match m {
        Mutation::FlipByte(a, x) => {
            let mut b = text.as_bytes().to_vec();
            if !b.is_empty() {
                let i = a % b.len();
                b[i] ^= x;
            }
            String::from_utf8_lossy(&b).into_owned()
        }
        Mutation::Truncate(a) => text[..at(*a)].to_string(),
        Mutation::DeleteRange(a, l) => {
            let (s, e) = span(*a, *l);
            format!("{}{}", &text[..s], &text[e..])
        }
        Mutation::DuplicateRange(a, l) => {
            let (s, e) = span(*a, *l);
            format!("{}{}{}", &text[..e], &text[s..e], &text[e..])
        }
        Mutation::Insert(a, t) => {
            let s = at(*a);
            format!("{}{t}{}", &text[..s], &text[s..])
        }
        _ => return None,
    })
}

fn splice(text: &str, r: std::ops::Range<usize>, with: &str) -> String {
    format!("{}{with}{}", &text[..r.start], &text[r.end..])
}

/// XML mutations: structural ones work on the element and attribute ranges of the current text
/// (when it still parses; otherwise they fall back to a byte flip).
fn apply_xml(text: &str, m: &Mutation) -> String {
    if let Some(t) = apply_raw(text, m) {
        return t;
    }
    let Ok(doc) = roxmltree::Document::parse(text) else {
        return apply_raw(text, &Mutation::FlipByte(text.len() / 2, 0x20)).unwrap();
    };
    let elements: Vec<_> = doc
        .descendants()
        .filter(|n| n.is_element() && n.parent().is_some_and(|p| p.is_element()))
        .collect();
    let attrs: Vec<_> = doc
        .descendants()
        .filter(|n| n.is_element())
        .flat_map(|n| {
            n.attributes()
                .map(|a| (a.range(), a.range_value()))
                .collect::<Vec<_>>()
        })
        .collect();
    match m {
        Mutation::DeleteUnit(i) if !elements.is_empty() => {
            splice(text, elements[i % elements.len()].range(), "")
        }
        Mutation::DuplicateUnit(i) if !elements.is_empty() => {
            let r = elements[i % elements.len()].range();
            let copy = text[r.clone()].to_string();
            splice(text, r.end..r.end, &copy)
        }
        Mutation::DeleteAttribute(i) if !attrs.is_empty() => {
            splice(text, attrs[i % attrs.len()].0.clone(), "")
        }
        Mutation::DuplicateAttribute(i) if !attrs.is_empty() => {
            let r = attrs[i % attrs.len()].0.clone();
            let copy = format!(" {}", &text[r.clone()]);
            splice(text, r.end..r.end, &copy)
        }
        Mutation::SetValue(i, v) if !attrs.is_empty() => {
            let escaped = v
                .replace('&', "&amp;")
                .replace('"', "&quot;")
                .replace('<', "&lt;");
            splice(text, attrs[i % attrs.len()].1.clone(), &escaped)
        }
        _ => text.to_string(),
    }
}

/// TOML mutations: structural ones work on lines; `SetValue` replaces what follows the `=` of an
/// assignment line.
fn apply_toml(text: &str, m: &Mutation) -> String {
    if let Some(t) = apply_raw(text, m) {
        return t;
    }
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        lines.push(String::new());
    }
    let n = lines.len();
    let assignments: Vec<usize> = (0..n).filter(|&i| lines[i].contains('=')).collect();
    match m {
        Mutation::DeleteUnit(i) => {
            lines.remove(i % n);
        }
        Mutation::DuplicateUnit(i) => {
            let l = lines[i % n].clone();
            lines.insert(i % n, l);
        }
        Mutation::DeleteAttribute(i) | Mutation::DuplicateAttribute(i) => {
            // A random assignment of a known key, somewhere.
            const KEYS: &[&str] = &[
                "samples",
                "seed",
                "seeds",
                "alpha",
                "resolution",
                "warps",
                "planted",
                "n",
                "replicates",
                "bootstrap",
                "fit_min_n",
                "samplers",
                "integrands",
                "res",
                "max_spp",
                "grid_spp",
                "reference_spp",
                "spectrum_k",
                "scatter_points",
                "dims",
                "sobol_m",
                "halton_i",
                "halton_j",
                "halton_pair",
                "ns",
                "kind",
                "scene",
                "strategies",
                "name",
                "[projections]",
                "[lecture]",
                "[stratification]",
                "[convergence]",
            ];
            let k = KEYS[i % KEYS.len()];
            let v = HOSTILE_NUMBERS[(i / KEYS.len()) % HOSTILE_NUMBERS.len()];
            let line = if k.starts_with('[') {
                k.to_string()
            } else {
                format!("{k} = {v}")
            };
            lines.insert((i / 7) % (n + 1), line);
        }
        Mutation::SetValue(i, v) if !assignments.is_empty() => {
            let li = assignments[i % assignments.len()];
            let eq = lines[li].find('=').unwrap();
            const SHAPES: &[&str] = &[
                "{v}",
                "\"{v}\"",
                "[{v}]",
                "[{v}, {v}]",
                "[]",
                "{}",
                "{ a = {v} }",
                "[[{v}]]",
                "[\"{v}\"]",
                "[{ sampler = \"{v}\" }]",
            ];
            let shape = SHAPES[(i / 3) % SHAPES.len()];
            lines[li] = format!("{}= {}", &lines[li][..eq], shape.replace("{v}", v));
        }
        _ => {}
    }
    lines.join("\n")
}

/// Shipped files under `dir` whose name ends in `ext` (recursively), with their text.
fn shipped(dir: &str, ext: &str) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![PathBuf::from(dir)];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.to_string_lossy().ends_with(ext) {
                out.push((p.clone(), std::fs::read_to_string(&p).unwrap()));
            }
        }
    }
    out.sort();
    assert!(!out.is_empty(), "no {ext} files under {dir}");
    out
}

/// A small ASCII PLY (a unit square of two triangles, with normals).
const SMALL_PLY: &str = "ply\nformat ascii 1.0\ncomment fuzz seed\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n3 0 2 3\n";

/// The same square as binary little-endian PLY.
fn small_binary_ply() -> Vec<u8> {
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
    for (x, y) in [(0.0f32, 0.0f32), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
        for v in [x, y, 0.0] {
            b.extend_from_slice(&v.to_le_bytes());
        }
    }
    for f in [[0i32, 1, 2], [0, 2, 3]] {
        b.push(3);
        for i in f {
            b.extend_from_slice(&i.to_le_bytes());
        }
    }
    b
}

/// A scratch directory laid out like the shipped scenes' (the Cornell meshes, and a small
/// `greebles.ply` standing in for the 130 kB one), so that accepted scenes load real meshes fast.
fn scene_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mcverify-fuzz-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    for e in std::fs::read_dir("experiments/scenes/cornell-box/meshes")
        .unwrap()
        .flatten()
    {
        std::fs::copy(e.path(), dir.join("meshes").join(e.file_name())).unwrap();
    }
    std::fs::write(dir.join("greebles.ply"), SMALL_PLY).unwrap();
    dir
}

fn check_scene(text: &str, path: &Path, defines: &[(String, String)]) -> Result<(), TestCaseError> {
    match SceneDesc::parse(text, path, defines) {
        Ok(desc) => {
            let px = desc.film.width as u64 * desc.film.height as u64;
            prop_assert!(px <= MAX_PIXELS, "film of {px} pixels accepted");
            prop_assert!(desc.sampler.sample_count <= MAX_SPP);
            // What the parser accepts must also build (BVH, light distributions, camera).
            let _world = World::new(&desc);
        }
        Err(e) => prop_assert!(!e.to_string().is_empty()),
    }
    Ok(())
}

#[test]
fn fuzz_scene_parser() {
    let dir = scene_dir();
    let path = dir.join("scene.xml");
    let scenes = shipped("experiments/scenes", ".xml");
    // Every shipped scene parses as is (the fuzzer starts from valid inputs).
    for (p, text) in &scenes {
        SceneDesc::parse(text, &path, &[]).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    }
    let t0 = std::time::Instant::now();
    let strategy = (
        0..scenes.len(),
        mutations(),
        prop::option::of((
            prop::sample::select(vec!["res", "spp", "nope"]),
            hostile_value(),
        )),
    );
    let result = runner(1).run(&strategy, |(k, ms, define)| {
        let mut text = scenes[k].1.clone();
        for m in &ms {
            text = apply_xml(&text, m);
        }
        let defines: Vec<(String, String)> = define
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect();
        if let Ok(log) = std::env::var("MCVERIFY_FUZZ_LOG") {
            // Debugging aid: the input about to run (survives an abort).
            std::fs::write(log, format!("{defines:?}\n{text}")).unwrap();
        }
        check_scene(&text, &path, &defines)
    });
    let _ = std::fs::remove_dir_all(&dir);
    if let Err(e) = result {
        panic!("{e}");
    }
    println!(
        "fuzz_scene_parser: {} cases over {} scenes in {:.1} s",
        cases(),
        scenes.len(),
        t0.elapsed().as_secs_f64()
    );
}

fn check_spec(text: &str) -> Result<(), TestCaseError> {
    match study::parse("fuzz.toml", text) {
        Ok(exp) => {
            if exp.validate().is_ok() {
                // What validates respects the documented limits.
                use mcverify::study::{chi2, convergence, lecture, pointsets, render};
                if let Some(s) = exp.spec::<chi2::Chi2>() {
                    prop_assert!(s.samples >= 1 && s.samples <= 1 << 40)
                }
                if let Some(s) = exp.spec::<chi2::Chi2FalseAlarm>() {
                    prop_assert!(s.samples.saturating_mul(s.seeds as u64) <= 1 << 44)
                }
                if let Some(s) = exp.spec::<chi2::Chi2Power>() {
                    prop_assert!(s.seeds <= 1 << 16)
                }
                if let Some(s) = exp.spec::<convergence::Convergence>() {
                    prop_assert!(s.replicates <= 1 << 16 && s.n.iter().all(|&n| n <= 1 << 24))
                }
                if let Some(s) = exp.spec::<pointsets::Pointsets>() {
                    prop_assert!(s.n <= 1 << 16)
                }
                if let Some(s) = exp.spec::<render::Render>() {
                    prop_assert!(s.res <= 4096 && s.max_spp <= 1 << 16)
                }
                if let Some(s) = exp.spec::<lecture::Lecture>() {
                    prop_assert!(
                        s.samples <= mcverify::study::lecture::MAX_SAMPLES
                            && s.scatter_points <= 1_000_000
                    )
                }
            }
        }
        Err(e) => prop_assert!(!e.to_string().is_empty()),
    }
    // The full scale's overrides go through the same parser.
    if let Ok(exp) = study::parse_scaled("fuzz.toml", text, study::Scale::Full) {
        let _ = exp.validate();
    }
    Ok(())
}

#[test]
fn fuzz_spec_parser() {
    let specs = shipped("experiments", ".toml");
    for (p, text) in &specs {
        // Both scales of every shipped spec parse and validate (a typo in `[scale.full]` would
        // otherwise pass every quick-scale run).
        for scale in [study::Scale::Quick, study::Scale::Full] {
            let e = study::parse_scaled(&p.display().to_string(), text, scale)
                .unwrap_or_else(|e| panic!("{} ({scale:?}): {e}", p.display()));
            e.validate()
                .unwrap_or_else(|e| panic!("{} ({scale:?}): {e}", p.display()));
        }
        // `mcverify pointsets` reads its spec through the registry too: it is a pointsets spec.
        if text.contains("kind = \"pointsets\"") {
            let e = study::parse(&p.display().to_string(), text).unwrap();
            assert!(
                e.spec::<study::pointsets::Pointsets>().is_some(),
                "{}",
                p.display()
            );
        }
    }
    let t0 = std::time::Instant::now();
    let result = runner(2).run(&(0..specs.len(), mutations()), |(k, ms)| {
        let mut text = specs[k].1.clone();
        for m in &ms {
            text = apply_toml(&text, m);
        }
        check_spec(&text)
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    println!(
        "fuzz_spec_parser: {} cases over {} specs in {:.1} s",
        cases(),
        specs.len(),
        t0.elapsed().as_secs_f64()
    );
}

fn check_mesh(m: Result<mesh::TriMesh, String>) -> Result<(), TestCaseError> {
    match m {
        Ok(mut m) => {
            // Validation (as the scene loader does) must not panic either.
            let _ = m.validate();
        }
        Err(e) => prop_assert!(!e.is_empty()),
    }
    Ok(())
}

#[test]
fn fuzz_mesh_parsers() {
    let ascii_ply = SMALL_PLY.as_bytes().to_vec();
    let binary_ply = small_binary_ply();
    let objs = shipped("experiments/scenes/cornell-box/meshes", ".obj");
    let t0 = std::time::Instant::now();
    let strategy = (0..2 + objs.len(), mutations(), any::<bool>());
    let result = runner(3).run(&strategy, |(k, ms, as_bytes)| {
        match k {
            0 | 1 => {
                let base = if k == 0 { &ascii_ply } else { &binary_ply };
                // Binary files are mutated as bytes (not via UTF-8 text) half of the time.
                let bytes = if as_bytes && k == 1 {
                    let mut b = base.clone();
                    for m in &ms {
                        if let Mutation::FlipByte(a, x) = m
                            && !b.is_empty()
                        {
                            let i = a % b.len();
                            b[i] ^= x;
                        } else if let Mutation::Truncate(a) = m {
                            b.truncate(a % (b.len() + 1));
                        }
                    }
                    b
                } else {
                    let mut t = String::from_utf8_lossy(base).into_owned();
                    for m in &ms {
                        t = apply_toml(&t, m);
                    }
                    t.into_bytes()
                };
                check_mesh(mesh::parse_ply(&bytes))
            }
            _ => {
                let mut t = objs[k - 2].1.clone();
                for m in &ms {
                    t = apply_toml(&t.replace(' ', " = "), m).replace(" = ", " ");
                }
                if let Ok(log) = std::env::var("MCVERIFY_FUZZ_LOG") {
                    std::fs::write(log, &t).unwrap();
                }
                check_mesh(mesh::parse_obj(t.as_bytes()))
            }
        }
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    println!(
        "fuzz_mesh_parsers: {} cases over 2 PLY and {} OBJ files in {:.1} s",
        cases(),
        objs.len(),
        t0.elapsed().as_secs_f64()
    );
}

// Regressions: each panic the fuzzer found, reduced to its input.

/// `small_light.xml` with `old` replaced by `new`, parsed (and built when accepted).
fn small_light_with(old: &str, new: &str) -> Result<World, String> {
    let text = std::fs::read_to_string("experiments/scenes/small-light/small_light.xml").unwrap();
    assert!(text.contains(old), "{old}");
    let text = text.replace(old, new);
    let desc =
        SceneDesc::parse(&text, Path::new("small_light.xml"), &[]).map_err(|e| e.to_string())?;
    Ok(World::new(&desc))
}

#[test]
fn regression_coordinates_beyond_f32_are_refused_not_a_bvh_panic() {
    // Found by fuzz_scene_parser: a translation of 1.09e302 is finite in f64 but infinite in the
    // BVH's f32, and obvhs indexed out of bounds building it.
    let huge = "1087320066057005700000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000";
    for (old, new) in [
        ("x=\"-0.6\"", format!("x=\"{huge}\"")),
        (
            "<scale value=\"3\"/>",
            "<scale value=\"1e300\"/>".to_string(),
        ),
        ("x=\"0.6\" y=\"0.4\"", "x=\"1e300\" y=\"0.4\"".to_string()),
        (
            "name=\"radius\" value=\"0.4\"",
            "name=\"radius\" value=\"1e200\"".to_string(),
        ),
        (
            "origin=\"0, 1.6, 4.2\"",
            "origin=\"1e20, 1.6, 4.2\"".to_string(),
        ),
    ] {
        let e = small_light_with(old, &new)
            .err()
            .unwrap_or_else(|| panic!("{new} accepted"));
        assert!(e.contains("f32") && e.contains("1e15"), "{new}: {e}");
    }
    // Just inside the limit still builds.
    assert!(small_light_with("x=\"-0.6\"", "x=\"1e14\"").is_ok());
}

#[test]
fn regression_tiny_scales_build_without_panic() {
    // Geometry that underflows to zero in f32 must not panic the BVH build either.
    for s in ["1e-30", "1e-45", "1e-60", "1e-99"] {
        let _ = small_light_with("<scale value=\"3\"/>", &format!("<scale value=\"{s}\"/>"));
        let _ = small_light_with(
            "name=\"radius\" value=\"0.4\"",
            &format!("name=\"radius\" value=\"{s}\""),
        );
    }
}
