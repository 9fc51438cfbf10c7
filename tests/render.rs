//! Renderer tests: the scene subset and its errors, transforms, intersections, the AO identity,
//! light-sampling densities, reproducibility, and agreement with committed Mitsuba 3 references.
//! Run with `cargo test --release` (ray tracing is ~20x slower in debug builds).
//!
//! Statistical tests use fixed seeds, so each is deterministic; the stated false-alarm rates are
//! what the bounds would give for fresh random seeds.

use glam::{DVec2, DVec3};
use mcverify::render::RenderError;
use mcverify::render::bvh::Ray;
use mcverify::render::film::{self, Image};
use mcverify::render::integrator::{self, Integrator, RenderOptions};
use mcverify::render::scene::{FovAxis, Geometry, SceneDesc};
use mcverify::render::world::World;
use std::path::{Path, PathBuf};

const CORNELL: &str = "experiments/scenes/cornell-box/cornell_box.xml";
const CORNELL_AO: &str = "experiments/scenes/cornell-box/cornell_box_ao.xml";
const CORNELL_PRIM: &str = "experiments/scenes/cornell-box/cornell_box_primitives.xml";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load(rel: &str, res: u32) -> SceneDesc {
    SceneDesc::load(&root().join(rel), &[("res".into(), res.to_string())]).unwrap()
}

/// A fresh directory with the given files.
fn dir_with(name: &str, files: &[(&str, &[u8])]) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mcverify-render-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    for (f, c) in files {
        std::fs::write(d.join(f), c).unwrap();
    }
    d
}

fn render(
    world: &World,
    integ: &str,
    strategy: &str,
    spp: u32,
    seed: u64,
) -> integrator::RenderOutput {
    let i = Integrator::from_names(integ, Some(strategy), f64::INFINITY).unwrap();
    let s = mcverify::render::samplers::build("independent", spp, seed).unwrap();
    let out = integrator::render(world, &i, &s, &RenderOptions::default());
    assert_eq!(out.stats.nonfinite_samples, 0);
    out
}

/// A camera block for hand-written scenes.
const SENSOR: &str = r#"<sensor type="perspective"><float name="fov" value="60"/>
  <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
  <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/><rfilter type="box"/></film></sensor>"#;

fn parse(xml: &str, dir: &Path) -> Result<SceneDesc, RenderError> {
    SceneDesc::parse(xml, &dir.join("scene.xml"), &[])
}

// ---------------------------------------------------------------------------------------------
// Parsing

#[test]
fn cornell_box_parses_with_defaults_and_overrides() {
    let d = load(CORNELL, 256);
    assert_eq!(d.shapes.len(), 8);
    assert_eq!(d.film.width, 256);
    assert_eq!(d.sampler.kind, "independent");
    assert_eq!(d.sampler.sample_count, 64);
    assert!((d.camera.fov_deg - 39.3077).abs() < 1e-12);
    assert_eq!(d.camera.fov_axis, FovAxis::X);
    assert_eq!(d.shapes.iter().filter(|s| s.emitter.is_some()).count(), 1);
    let small = SceneDesc::load(
        &root().join(CORNELL),
        &[("res".into(), "32".into()), ("spp".into(), "3".into())],
    )
    .unwrap();
    assert_eq!(
        (
            small.film.width,
            small.film.height,
            small.sampler.sample_count
        ),
        (32, 32, 3)
    );
}

#[test]
fn primitives_scene_matches_the_obj_scene() {
    // The same box from rectangle/cube shapes with 4x4 matrices: equal areas shape by shape.
    let (a, b) = (load(CORNELL, 16), load(CORNELL_PRIM, 16));
    assert_eq!(a.shapes.len(), b.shapes.len());
    for (sa, sb) in a.shapes.iter().zip(&b.shapes) {
        let (Geometry::Mesh(ma), Geometry::Mesh(mb)) = (&sa.geometry, &sb.geometry) else {
            panic!("meshes")
        };
        let (aa, ab) = (ma.area(), mb.area());
        assert!((aa - ab).abs() < 1e-5 * aa, "area {aa} vs {ab}");
        let bounds = |m: &mcverify::render::mesh::TriMesh| {
            m.positions
                .iter()
                .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(*p), hi.max(*p))
                })
        };
        let (la, ha) = bounds(ma);
        let (lb, hb) = bounds(mb);
        assert!((la - lb).abs().max_element() < 1e-5 && (ha - hb).abs().max_element() < 1e-5);
        assert_eq!(sa.bsdf, sb.bsdf);
        assert_eq!(sa.emitter, sb.emitter);
    }
}

fn ascii_ply() -> &'static [u8] {
    b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n4 0 1 2 3\n"
}

fn binary_ply() -> Vec<u8> {
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n".to_vec();
    for v in [[0.0f64, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in v {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    b.push(3);
    for i in 0..3u32 {
        b.extend_from_slice(&i.to_le_bytes());
    }
    b
}

#[test]
fn every_supported_element_parses() {
    let obj = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n";
    let bin = binary_ply();
    let dir = dir_with(
        "all",
        &[("q.obj", obj), ("a.ply", ascii_ply()), ("b.ply", &bin)],
    );
    let xml = r#"<?xml version="1.0"?>
<scene version="3.0.0">
  <default name="w" value="10"/>
  <default name="albedo" value="0.25"/>
  <integrator type="direct"><integer name="emitter_samples" value="1"/><integer name="bsdf_samples" value="1"/></integrator>
  <sensor type="perspective">
    <float name="fov" value="50"/>
    <string name="fov_axis" value="smaller"/>
    <float name="near_clip" value="0.1"/>
    <float name="far_clip" value="100"/>
    <transform name="to_world">
      <scale x="-1" y="1" z="1"/>
      <rotate y="1" angle="90"/>
      <translate value="1, 2, 3"/>
      <matrix value="1 0 0 0  0 1 0 0  0 0 1 0  0 0 0 1"/>
      <lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/>
    </transform>
    <sampler type="independent"><integer name="sample_count" value="7"/><integer name="seed" value="11"/></sampler>
    <film type="hdrfilm"><integer name="width" value="$w"/><integer name="height" value="4"/><string name="pixel_format" value="rgb"/><rfilter type="box"/></film>
  </sensor>
  <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="$albedo"/></bsdf>
  <bsdf type="twosided" id="two"><bsdf type="diffuse"><rgb name="reflectance" value="0.1 0.2 0.3"/></bsdf><bsdf type="diffuse"><float name="reflectance" value="0.9"/></bsdf></bsdf>
  <shape type="obj"><string name="filename" value="q.obj"/><ref id="grey"/></shape>
  <shape type="obj"><string name="filename" value="q.obj"/><boolean name="face_normals" value="true"/><bsdf type="twosided"><ref id="grey"/></bsdf></shape>
  <shape type="ply"><string name="filename" value="a.ply"/><ref name="bsdf" id="two"/></shape>
  <shape type="ply"><string name="filename" value="b.ply"/><transform name="to_world"><scale value="2"/></transform></shape>
  <shape type="rectangle"><emitter type="area"><rgb name="radiance" value="1, 2, 3"/></emitter></shape>
  <shape type="cube"><transform name="to_world"><translate x="5"/></transform></shape>
  <shape type="sphere"><point name="center" x="0" y="1" z="2"/><float name="radius" value="0.5"/>
    <transform name="to_world"><scale value="2"/><translate z="1"/></transform></shape>
  <emitter type="constant"><rgb name="radiance" value="0.5"/></emitter>
</scene>"#;
    let d = parse(xml, &dir).unwrap();
    assert_eq!((d.film.width, d.film.height), (10, 4));
    assert_eq!(d.camera.fov_axis, FovAxis::Smaller);
    assert_eq!((d.camera.near_clip, d.camera.far_clip), (0.1, 100.0));
    assert_eq!((d.sampler.sample_count, d.sampler.seed), (7, Some(11)));
    // Operations apply in the order written (each left-multiplies): scale(-1, 1, 1), then a
    // rotation of 90 degrees about +y, then the translation, then the lookat L: (x, y, z) ->
    // (-x, y, 5 - z). So 0 -> L(1, 2, 3), +z -> L(+x) = -x, +x -> L(R(-x)) = L(+z) = -z.
    let m = &d.camera.to_world;
    let close = |a: DVec3, b: DVec3| (a - b).length() < 1e-12;
    assert!(close(
        mcverify::render::transform::point(m, DVec3::ZERO),
        DVec3::new(-1.0, 2.0, 2.0)
    ));
    assert!(close(
        mcverify::render::transform::vector(m, DVec3::Z),
        -DVec3::X
    ));
    assert!(close(
        mcverify::render::transform::vector(m, DVec3::X),
        -DVec3::Z
    ));
    assert_eq!(d.shapes.len(), 7);
    assert_eq!(d.shapes[0].bsdf.front, DVec3::splat(0.25));
    assert_eq!(d.shapes[0].bsdf.back, None);
    assert_eq!(d.shapes[1].bsdf.back, Some(DVec3::splat(0.25)));
    assert_eq!(d.shapes[2].bsdf.front, DVec3::new(0.1, 0.2, 0.3));
    assert_eq!(d.shapes[2].bsdf.back, Some(DVec3::splat(0.9)));
    assert_eq!(
        d.shapes[3].bsdf.front,
        DVec3::splat(0.5),
        "Mitsuba's default BSDF"
    );
    let Geometry::Mesh(m0) = &d.shapes[0].geometry else {
        panic!()
    };
    let Geometry::Mesh(m1) = &d.shapes[1].geometry else {
        panic!()
    };
    assert_eq!(m0.normals.len(), 4, "file normals kept");
    assert!(m1.normals.is_empty(), "face_normals drops them");
    let Geometry::Mesh(m2) = &d.shapes[2].geometry else {
        panic!()
    };
    assert_eq!((m2.triangles.len(), m2.normals.len()), (2, 4));
    let Geometry::Mesh(m3) = &d.shapes[3].geometry else {
        panic!()
    };
    assert!(
        (m3.area() - 2.0).abs() < 1e-12,
        "binary PLY scaled by 2: area 0.5 * 4"
    );
    assert_eq!(m3.normals.len(), 3, "vertex normals recomputed");
    assert_eq!(d.shapes[4].emitter, Some(DVec3::new(1.0, 2.0, 3.0)));
    let Geometry::Mesh(m5) = &d.shapes[5].geometry else {
        panic!()
    };
    assert!(
        m5.positions
            .iter()
            .all(|p| p.x >= 4.0 - 1e-12 && p.x <= 6.0 + 1e-12)
    );
    let Geometry::Sphere { center, radius } = d.shapes[6].geometry else {
        panic!()
    };
    assert!((center - DVec3::new(0.0, 2.0, 5.0)).length() < 1e-12 && (radius - 1.0).abs() < 1e-12);
    assert_eq!(d.environment, Some(DVec3::splat(0.5)));
}

/// Each bad scene must fail with a message containing `needle` at `line`.
#[test]
fn every_error_names_file_line_element_and_attribute() {
    let nan_obj = b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n";
    let dir = dir_with(
        "errors",
        &[
            ("nan.obj", nan_obj),
            (
                "bad.ply",
                b"ply\nformat binary_big_endian 1.0\nend_header\n",
            ),
        ],
    );
    let shape = |s: &str| format!("<scene version=\"3.0.0\">\n{SENSOR}\n{s}\n</scene>");
    let cases: Vec<(String, &str, u32)> = vec![
        ("<scene><shape type=\"obj\"></scene>".into(), "malformed XML", 1),
        ("<scenery/>".into(), "expected <scene>", 1),
        (shape("<light type=\"point\"/>"), "unknown element <light>", 5),
        (shape("<shape type=\"teapot\"/>"), "unknown plugin type 'teapot'", 5),
        (shape("<shape type=\"cube\" colour=\"red\"/>"), "unknown attribute 'colour'", 5),
        (shape("<shape type=\"cube\"><float name=\"size\" value=\"2\"/></shape>"), "unsupported parameter 'size'", 5),
        (shape("<shape type=\"obj\"><string name=\"filename\" value=\"missing.obj\"/></shape>"), "missing.obj not found", 5),
        (shape("<shape type=\"obj\"><string name=\"filename\" value=\"nan.obj\"/></shape>"), "vertex 1 is not finite", 5),
        (shape("<shape type=\"ply\"><string name=\"filename\" value=\"bad.ply\"/></shape>"), "binary_big_endian", 5),
        (shape("<shape type=\"sphere\"><float name=\"radius\" value=\"$r\"/></shape>"), "undefined parameter $r", 5),
        (shape("<shape type=\"sphere\"><float name=\"radius\" value=\"abc\"/></shape>"), "'abc' is not a number", 5),
        (shape("<shape type=\"sphere\"><rgb name=\"radius\" value=\"1\"/></shape>"), "must be given as <float>", 5),
        (shape("<shape type=\"sphere\"><transform name=\"to_world\"><scale x=\"2\"/></transform></shape>"), "similarity", 5),
        (shape("<shape type=\"cube\"><ref id=\"nope\"/></shape>"), "no BSDF with id 'nope'", 5),
        (shape("<shape type=\"cube\"><bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"1, -1, 0\"/></bsdf></shape>"), "negative colour", 5),
        (shape("<shape type=\"cube\"><bsdf type=\"roughplastic\"/></shape>"), "unknown plugin type 'roughplastic'", 5),
        (shape("<shape type=\"cube\"><bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"1, 2\"/></bsdf></shape>"), "expected 1 or 3 numbers", 5),
        (shape("<shape type=\"cube\"><transform name=\"to_world\"><shear value=\"1\"/></transform></shape>"), "<shear> is not a transform operation", 5),
        (shape("<shape type=\"cube\"><transform name=\"to_world\"><matrix value=\"1 2 3\"/></transform></shape>"), "expected 16 (or 9) numbers", 5),
        (shape("<emitter type=\"area\"><rgb name=\"radiance\" value=\"1\"/></emitter>"), "must be inside a <shape>", 5),
        (shape("<shape type=\"cube\"><emitter type=\"area\"/></shape>"), "missing parameter 'radiance'", 5),
        (shape("<shape type=\"cube\"><emitter type=\"spot\"/></shape>"), "unknown plugin type 'spot'", 5),
        (shape("<integrator type=\"path\"/>"), "unknown plugin type 'path'", 5),
        (shape("<integrator type=\"direct\"><integer name=\"emitter_samples\" value=\"4\"/></integrator>"), "only 1 is supported", 5),
        ("<scene>\n<sensor type=\"perspective\"><float name=\"fov\" value=\"0\"/><film type=\"hdrfilm\"><rfilter type=\"box\"/></film></sensor>\n</scene>".into(), "degenerate camera: fov 0", 2),
        ("<scene>\n<sensor type=\"perspective\"><float name=\"fov\" value=\"45\"/>\n<transform name=\"to_world\"><lookat origin=\"1, 1, 1\" target=\"1, 1, 1\" up=\"0, 1, 0\"/></transform><film type=\"hdrfilm\"><rfilter type=\"box\"/></film></sensor>\n</scene>".into(), "target equals origin", 3),
        ("<scene>\n<sensor type=\"perspective\"><float name=\"fov\" value=\"45\"/>\n<transform name=\"to_world\"><lookat origin=\"0, 0, 0\" target=\"0, 1, 0\" up=\"0, 1, 0\"/></transform><film type=\"hdrfilm\"><rfilter type=\"box\"/></film></sensor>\n</scene>".into(), "parallel to the view direction", 3),
        ("<scene>\n<sensor type=\"perspective\"><float name=\"fov\" value=\"45\"/><film type=\"hdrfilm\"/></sensor>\n</scene>".into(), "missing <rfilter type=\"box\"/>", 2),
        ("<scene>\n<sensor type=\"thinlens\"/>\n</scene>".into(), "unknown plugin type 'thinlens'", 2),
        ("<scene>\n<sensor type=\"perspective\"><float name=\"fov\" value=\"45\"/><sampler type=\"magic\"/><film type=\"hdrfilm\"><rfilter type=\"box\"/></film></sensor>\n</scene>".into(), "unknown plugin type 'magic'", 2),
        ("<scene>\n<sensor type=\"perspective\"><float name=\"fov\" value=\"45\"/><film type=\"hdrfilm\"><integer name=\"width\" value=\"0\"/><rfilter type=\"box\"/></film></sensor>\n</scene>".into(), "must be a positive integer", 2),
        ("<scene>\n<shape type=\"cube\"/>\n</scene>".into(), "has no <sensor>", 1),
    ];
    for (xml, needle, line) in cases {
        let e = parse(&xml, &dir).expect_err(&xml).to_string();
        assert!(e.contains(needle), "{e:?} lacks {needle:?}\n{xml}");
        let prefix = format!("{}:{line}:", dir.join("scene.xml").display());
        assert!(
            e.starts_with(&prefix),
            "{e:?} does not start with {prefix:?}"
        );
    }
}

#[test]
fn zero_area_triangles_are_dropped_and_counted() {
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\nf 3 3 3\n";
    let dir = dir_with("degenerate", &[("d.obj", obj)]);
    let d = parse(&format!("<scene>{SENSOR}<shape type=\"obj\"><string name=\"filename\" value=\"d.obj\"/></shape></scene>"), &dir).unwrap();
    let Geometry::Mesh(m) = &d.shapes[0].geometry else {
        panic!()
    };
    assert_eq!((m.triangles.len(), m.dropped_degenerate), (1, 2));
    assert_eq!(World::new(&d).dropped_degenerate, 2);
    // Only degenerate triangles: an error naming the mesh.
    let dir = dir_with(
        "degenerate2",
        &[("d.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")],
    );
    let e = parse(&format!("<scene>{SENSOR}<shape type=\"obj\"><string name=\"filename\" value=\"d.obj\"/></shape></scene>"), &dir).unwrap_err();
    assert!(
        e.to_string().contains("no triangle of non-zero area"),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------------
// Geometry

#[test]
fn camera_rays_hit_where_the_scene_says() {
    // Sphere of radius 1 at the origin, camera at z = 5 looking at it: the centre ray hits at
    // distance 4 with normal +z; one-sidedness: a ray from inside sees the back side.
    let dir = dir_with("sphere", &[]);
    let d = parse(
        &format!("<scene>{SENSOR}<shape type=\"sphere\"/></scene>"),
        &dir,
    )
    .unwrap();
    let w = World::new(&d);
    let r = Ray {
        o: DVec3::new(0.0, 0.0, 5.0),
        d: -DVec3::Z,
        tmin: 0.0,
        tmax: f64::INFINITY,
    };
    let s = w.intersect(&r).unwrap();
    assert!((s.p - DVec3::Z).length() < 1e-12 && (s.ns - DVec3::Z).length() < 1e-12);
    assert!(w.shading(&s, DVec3::Z).is_some());
    let inside = Ray {
        o: DVec3::ZERO,
        d: DVec3::X,
        tmin: 0.0,
        tmax: f64::INFINITY,
    };
    let s = w.intersect(&inside).unwrap();
    assert!((s.p - DVec3::X).length() < 1e-12);
    assert!(
        w.shading(&s, -DVec3::X).is_none(),
        "one-sided diffuse is black from behind"
    );
    // The pixel-centre ray of the camera goes through the image centre.
    let c = w.camera.ray(DVec2::new(4.0, 3.0));
    assert!((c.d + DVec3::Z).length() < 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Light sampling: the area-to-solid-angle conversion

/// For light sampling from point x, E[1 / p_w] over the sampled directions is the solid angle the
/// light subtends, and E[cos / p_w] its projected solid angle; both are also estimated with
/// uniform-sphere directions and ray casting, which does not use the Jacobian at all. Agreement
/// within 5 standard errors (false-alarm rate ~6e-7 per comparison for Gaussian errors).
#[test]
fn light_sampling_density_converts_area_to_solid_angle() {
    let d = load(CORNELL, 8);
    let w = World::new(&d);
    let mut pts = vec![DVec3::new(0.0, -0.99, 0.0), DVec3::new(-0.9, 0.5, -0.5)];
    // A point of the small-light scene, seeing the sphere light.
    let sl = load("experiments/scenes/small-light/small_light.xml", 8);
    let wsl = World::new(&sl);
    pts.push(DVec3::new(0.1, 0.01, 0.2));
    let n = 200_000;
    for (k, x) in pts.into_iter().enumerate() {
        let world = if k < 2 { &w } else { &wsl };
        let rng = mcverify::rng::Counter::new(3, "light-pdf", k as u64);
        let (mut s1, mut s2) = (0.0, 0.0);
        let (mut h1, mut h2) = (0.0, 0.0);
        for i in 0..n {
            let u = |j: u64| rng.f64_at(5 * i + j);
            if let Some(ls) = world.sample_light(x, u(0), DVec2::new(u(1), u(2))) {
                // Visible light only, as ray casting sees it.
                let hit = world
                    .intersect(&Ray {
                        o: x,
                        d: ls.wi,
                        tmin: 0.0,
                        tmax: f64::INFINITY,
                    })
                    .unwrap();
                if world.emitted(&hit, -ls.wi) != DVec3::ZERO {
                    let inv = 1.0 / ls.pdf;
                    s1 += inv;
                    s2 += inv * inv;
                    // The same direction traced: the surface hit must give the same density
                    // (what MIS relies on).
                    let p2 = world.light_pdf_surface(x, ls.wi, &hit);
                    assert!((p2 / ls.pdf - 1.0).abs() < 1e-3, "pdf {} vs {p2}", ls.pdf);
                }
            }
            let wdir = mcverify::warp::square_to_uniform_sphere(DVec2::new(u(3), u(4)));
            if let Some(hit) = world.intersect(&Ray {
                o: x,
                d: wdir,
                tmin: 0.0,
                tmax: f64::INFINITY,
            }) && world.emitted(&hit, -wdir) != DVec3::ZERO
            {
                let v = 4.0 * std::f64::consts::PI;
                h1 += v;
                h2 += v * v;
            }
        }
        let nf = n as f64;
        let (m1, m2) = (s1 / nf, h1 / nf);
        let se = ((s2 / nf - m1 * m1) / nf + (h2 / nf - m2 * m2) / nf).sqrt();
        assert!(m2 > 0.0, "the point sees the light");
        assert!(
            (m1 - m2).abs() < 5.0 * se,
            "point {k}: solid angle by light sampling {m1} vs by ray casting {m2} (se {se})"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Integrators

/// AO with cosine-weighted directions on a white scene under a constant environment of radiance 1
/// is, sample for sample, the `direct` integrator with cosine (BSDF) sampling: albedo 1 times
/// L = 1 times (cos / pi) / (cos / pi). Both consume the same sampler dimensions, so the images
/// agree to round-off.
#[test]
fn ao_equals_direct_lighting_of_a_white_scene_under_a_unit_sky() {
    let w = World::new(&load(CORNELL_AO, 24));
    let ao = render(&w, "ao", "cosine", 16, 9);
    let di = render(&w, "direct", "cosine", 16, 9);
    let worst = ao
        .image
        .data
        .iter()
        .zip(&di.image.data)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "max difference {worst}");
    // An open plane under the sky: every cosine sample is visible, AO is exactly 1.
    let dir = dir_with("plane", &[]);
    let d = parse(&format!("<scene>{SENSOR}<shape type=\"rectangle\"><transform name=\"to_world\"><scale value=\"100\"/></transform></shape></scene>"), &dir).unwrap();
    let out = render(&World::new(&d), "ao", "cosine", 4, 1);
    assert!(out.image.data.iter().all(|v| *v == DVec3::ONE));
}

/// Cornell-box AO (unbounded alpha) against Mitsuba 3's `direct` on the same white scene with a
/// unit sky (committed reference, 64 x 64, 65536 spp, llvm_ad_rgb). Channel mean within 0.5 %
/// and per-pixel z-scores consistent with noise (reference variance from ours, scaled by spp).
#[test]
fn ao_agrees_with_mitsuba_reference() {
    let w = World::new(&load(CORNELL_AO, 64));
    let out = render(&w, "ao", "uniform", 256, 21);
    check_against(&out, "tests/data/cornell_ao_mitsuba_64px.exr", 256, 65536);
}

fn check_against(out: &integrator::RenderOutput, reference: &str, spp: u64, ref_spp: u64) {
    let r = Image::read_exr(&root().join(reference)).unwrap();
    let scale = spp as f64 / ref_spp as f64;
    let rv = Image {
        width: r.width,
        height: r.height,
        data: out.variance.data.iter().map(|v| *v * scale).collect(),
    };
    let ag = film::agreement(&out.image, &out.variance, &r, &rv);
    // The same judgement the render study's `[mitsuba]` check makes.
    assert!(ag.failures().is_empty(), "{:?}: {ag:?}", ag.failures());
}

/// mcverify's `direct` (MIS, power heuristic) on the Cornell box against Mitsuba 3's converged
/// image (committed 64 x 64 reference rendered by scripts/mitsuba_reference.py). At 4096 spp: the
/// image mean's relative sd is 0.34 % at 256 spp (64 seeds) and so 0.085 % here, which puts the
/// 0.5 % bound 5.9 sd away (false-alarm rate < 1e-8 if Gaussian); 8 seeds at 4096 spp gave mean
/// diffs within 0.2 % and mean z^2 in [0.97, 1.03].
#[test]
fn direct_agrees_with_mitsuba_reference() {
    let w = World::new(&load(CORNELL, 64));
    let out = render(&w, "direct", "mis", 4096, 5);
    check_against(
        &out,
        "tests/data/cornell_direct_mitsuba_64px.exr",
        4096,
        65536,
    );
}

/// Every direct-lighting strategy estimates the same integral: channel means agree within 5
/// combined standard errors (false-alarm rate ~6e-7 per comparison).
#[test]
fn all_direct_strategies_agree() {
    let w = World::new(&load(CORNELL, 32));
    let base = render(&w, "direct", "mis", 64, 1);
    for (s, spp) in [
        ("uniform", 512),
        ("cosine", 256),
        ("light", 64),
        ("mis-balance", 64),
    ] {
        let o = render(&w, "direct", s, spp, 2);
        let n = (w.camera.width * w.camera.height) as f64;
        let (ma, mb) = (o.image.mean(), base.image.mean());
        let se = ((o.variance.mean() + base.variance.mean()) / n).powf(0.5);
        // Pixel means are independent, so the variance of the image mean is mean(var) / n.
        for c in 0..3 {
            assert!(
                (ma[c] - mb[c]).abs() < 5.0 * se[c],
                "{s}: {ma} vs {mb} (se {se})"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Reproducibility

#[test]
fn same_seed_same_image_for_any_thread_count() {
    let w = World::new(&load(CORNELL, 24));
    let pool = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let a = pool(1).install(|| render(&w, "direct", "mis", 4, 42));
    let b = pool(3).install(|| render(&w, "direct", "mis", 4, 42));
    assert_eq!(a.image, b.image);
    assert_eq!(a.variance, b.variance);
    let c = render(&w, "direct", "mis", 4, 43);
    assert_ne!(a.image, c.image);
    // Per-pixel decorrelation: neighbouring pixels of a flat, evenly lit wall do not repeat
    // each other's noise (identical values would betray shared samples).
    let same = a
        .image
        .data
        .windows(2)
        .filter(|p| p[0] == p[1] && p[0] != DVec3::ZERO)
        .count();
    assert!(same < a.image.data.len() / 20, "{same} equal neighbours");
}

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

/// Chi-square test (the crate's `stats::chi2` harness) of the directions that light sampling
/// produces toward the Cornell box's ceiling light, against the solid-angle density the
/// integrators divide by (`World::light_pdf_surface`, found by tracing each direction). The
/// histogram lives on the sphere in a frame that puts the light on the equator, where the
/// (phi, z) cells are fine enough to resolve it; the support is the spherical quadrilateral the
/// light subtends. One test per shading point at alpha = 1 % (fixed seeds: deterministic). A
/// density that forgets the `cos(theta_y)` of the Jacobian must be rejected.
#[test]
fn light_direction_sampling_passes_chi_square() {
    use mcverify::math::Frame;
    use mcverify::stats::chi2::{Config, StreamSource, run};
    use mcverify::stats::domain::Domain;
    use mcverify::warp::{SphericalPiece, Support, spherical_polygon_normals};
    use rand::Rng;
    let d = load(CORNELL, 8);
    let w = World::new(&d);
    let light = d.shapes.iter().find(|s| s.emitter.is_some()).unwrap();
    let Geometry::Mesh(m) = &light.geometry else {
        panic!()
    };
    let centre = m.positions.iter().copied().sum::<DVec3>() / m.positions.len() as f64;
    for (k, x) in [DVec3::new(0.0, 0.5, 0.0), DVec3::new(-0.8, 0.6, 0.7)]
        .into_iter()
        .enumerate()
    {
        let f = Frame::from_z((centre - x).normalize());
        // World -> histogram frame: the light's centre goes to +x (the equator).
        let to_h = |v: DVec3| {
            let l = f.to_local(v);
            DVec3::new(l.z, l.x, l.y)
        };
        let from_h = |h: DVec3| f.to_world(DVec3::new(h.y, h.z, h.x));
        let corners: Vec<DVec3> = m
            .positions
            .iter()
            .map(|p| to_h((*p - x).normalize()))
            .collect();
        let support = Support::Sphere(vec![SphericalPiece::Polygon {
            normals: spherical_polygon_normals(&corners),
        }]);
        let src = StreamSource::new(
            mcverify::rng::key(7, "light-chi2", k as u64),
            |r: &mut rand_pcg::Pcg64Mcg| {
                let u = |r: &mut rand_pcg::Pcg64Mcg| mcverify::rng::u64_to_unit(r.next_u64());
                let (a, b, c) = (u(r), u(r), u(r));
                w.sample_light(x, a, DVec2::new(b, c))
                    .map_or(DVec3::ZERO, |ls| to_h(ls.wi))
            },
        );
        let pdf = |h: DVec3| {
            let wi = from_h(h);
            match w.intersect(&Ray {
                o: x,
                d: wi,
                tmin: 0.0,
                tmax: f64::INFINITY,
            }) {
                Some(s) => w.light_pdf_surface(x, wi, &s),
                None => 0.0,
            }
        };
        let cfg = Config {
            samples: 400_000,
            seed: 11,
            ..Config::default()
        };
        let out = run(
            &format!("cornell_light_from_{k}"),
            Domain::Sphere,
            &support,
            &src,
            pdf,
            None::<fn(DVec3) -> Option<DVec2>>,
            &cfg,
        )
        .unwrap();
        assert!(out.accepted, "point {k}: {}", out.reason);
        // The same samples against a density without cos(theta_y) (renormalised by its own
        // integral, so only the shape is wrong): rejected.
        let wrong = |h: DVec3| {
            let wi = from_h(h);
            match w.intersect(&Ray {
                o: x,
                d: wi,
                tmin: 0.0,
                tmax: f64::INFINITY,
            }) {
                Some(s) if w.emitter_of(&s).is_some() => {
                    (s.p - x).length_squared() * s.ng.dot(wi).abs().powi(0)
                }
                _ => 0.0,
            }
        };
        let norm = {
            // Integral of `wrong` over the sphere, by the light-sampling estimator E[wrong / p].
            let n = 200_000;
            let c = mcverify::rng::Counter::new(1, "norm", k as u64);
            (0..n)
                .filter_map(|i| {
                    w.sample_light(
                        x,
                        c.f64_at(3 * i),
                        DVec2::new(c.f64_at(3 * i + 1), c.f64_at(3 * i + 2)),
                    )
                })
                .map(|ls| wrong(to_h(ls.wi)) / ls.pdf)
                .sum::<f64>()
                / n as f64
        };
        let bad = run(
            &format!("cornell_light_wrong_{k}"),
            Domain::Sphere,
            &support,
            &src,
            |h| wrong(h) / norm,
            None::<fn(DVec3) -> Option<DVec2>>,
            &cfg,
        )
        .unwrap();
        assert!(
            !bad.accepted && bad.p_value.unwrap_or(0.0) < 1e-6,
            "point {k}: {}",
            bad.reason
        );
    }
}

/// The emitter shortcut of `World::intersect_emitter` (test the few emissive primitives, then
/// an any-hit query in front of the nearest) answers exactly as a closest-hit query would, on
/// scenes with a mesh light, a sphere light, and an environment.
#[test]
fn emitter_shortcut_agrees_with_closest_hit() {
    for (scene, origin) in [
        (CORNELL, DVec3::new(0.0, 0.0, 0.0)),
        (
            "experiments/scenes/small-light/small_light.xml",
            DVec3::new(0.0, 0.3, 0.8),
        ),
        (CORNELL_AO, DVec3::new(0.0, 0.0, 0.5)),
    ] {
        let w = World::new(&load(scene, 8));
        let c = mcverify::rng::Counter::new(4, "shortcut", 0);
        let (mut hits, mut rays) = (0, 0u64);
        for i in 0..200_000u64 {
            let d = mcverify::warp::square_to_uniform_sphere(DVec2::new(
                c.f64_at(2 * i),
                c.f64_at(2 * i + 1),
            ));
            let ray = Ray {
                o: origin,
                d,
                tmin: 0.0,
                tmax: f64::INFINITY,
            };
            let full = match w.intersect(&ray) {
                Some(s) if w.emitter_of(&s).is_some() => Some(s.p),
                Some(_) => None,
                // Escaping counts as reaching the environment only if there is one.
                None if w.environment() != DVec3::ZERO => Some(DVec3::INFINITY),
                None => None,
            };
            let fast = match w.intersect_emitter(&ray, &mut rays) {
                Ok(s) => Some(s.p),
                Err(true) => None,
                Err(false) => Some(DVec3::INFINITY),
            };
            match (full, fast) {
                (Some(a), Some(b)) if a.is_finite() => {
                    assert!((a - b).length() < 1e-6, "{scene}: {a} vs {b}");
                    hits += 1;
                }
                (a, b) => assert_eq!(a, b, "{scene}: ray {i} {d}"),
            }
        }
        assert!(
            hits > 0 || scene == CORNELL_AO,
            "{scene}: the light is never hit"
        );
    }
}
