//! AO about a shading normal that differs from the geometric one: the hemisphere must be the
//! shading normal's on the side of the surface the camera sees (a property of the point and that
//! side), not the shading normal turned toward the viewer (which flips it into the surface for
//! grazing views where the shading normal faces away from the camera but the face does not).

use super::*;
use glam::UVec2;
use mcverify::render::integrator::AoStrategy;
use mcverify::render::integrator::ao;
use mcverify::sampler::{Independent, Sampler};

/// A 2 x 2 tile in z = 0 (geometric normal +z) whose vertex normals all are `(1, 0, 0.2)`
/// normalised (tilted by beta = acos(0.2 / sqrt(1.04)) ~ 78.7 degrees toward +x), above a large
/// floor at z = -0.05 that blocks every direction below the tile's plane. Nothing is above.
fn tilted_tile() -> World {
    let obj =
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvn 1 0 0.2\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n";
    let dir = dir_with("ao-tilted", &[("tile.obj", obj.as_bytes())]);
    let xml = format!(
        "<scene>{SENSOR}<shape type=\"obj\"><string name=\"filename\" value=\"tile.obj\"/></shape>\
         <shape type=\"rectangle\"><transform name=\"to_world\"><scale value=\"100\"/>\
         <translate z=\"-0.05\"/></transform></shape></scene>"
    );
    World::new(&parse(&xml, &dir).unwrap())
}

/// Mean of `n` cosine-sampled AO estimates at the tile's centre, seen from direction `wo`.
fn ao_at_centre(w: &World, wo: DVec3, n: u64, seed: u64) -> f64 {
    let wo = wo.normalize();
    let ray = Ray {
        o: wo * 10.0,
        d: -wo,
        tmin: 0.0,
        tmax: f64::INFINITY,
    };
    let mut s = Independent::new(1, seed);
    let mut rays = 0;
    let mut sum = 0.0;
    for i in 0..n {
        s.start(UVec2::ZERO, i);
        sum += ao::sample(
            w,
            AoStrategy::Cosine,
            f64::INFINITY,
            &ray,
            &mut s,
            &mut rays,
        )
        .x;
    }
    sum / n as f64
}

/// The cosine-weighted fraction of the hemisphere about a normal tilted by beta from +z that lies
/// above the plane z = 0 is `(1 + cos beta) / 2` (the sky view factor of a tilted plane); below
/// the plane the floor blocks, above nothing does, so that is the AO. From a grazing view on the
/// -x side (the face seen from the front, `ng . wo = 0.1 > 0`, but `ns . wo < 0`) the old code
/// used the hemisphere about `-ns`, giving `(1 - cos beta) / 2 ~ 0.402`; from the +x side it
/// gave the right value, so the AO of one point depended on the viewer.
///
/// 200 000 Bernoulli samples: sd ~ 0.0011; a 5 sd bound has false-alarm rate ~6e-7 per check,
/// and the old value is ~180 sd off. Fixed seeds.
#[test]
fn ao_uses_the_shading_normal_of_the_side_seen_whatever_the_view() {
    let w = tilted_tile();
    let cos_beta = 0.2 / 1.04f64.sqrt();
    let want = 0.5 * (1.0 + cos_beta);
    let n = 200_000;
    let sd = (want * (1.0 - want) / n as f64).sqrt();
    for (wo, seed) in [
        (DVec3::new(-1.0, 0.0, 0.1), 1),
        (DVec3::new(1.0, 0.0, 0.1), 2),
    ] {
        let got = ao_at_centre(&w, wo, n, seed);
        assert!(
            (got - want).abs() < 5.0 * sd,
            "AO seen from {wo}: {got:.5}, want (1 + cos beta) / 2 = {want:.5} (+- {:.5})",
            5.0 * sd
        );
    }
}
