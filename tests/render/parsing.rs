//! The scene subset: every element parses, every error names file, line, element and attribute.

use super::*;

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
