//! Properties of every warp that need no statistics: inverse round trips, vanishing off the support,
//! exact normalisation of the claimed densities, and valid outputs.

use glam::{DVec2, DVec3};
use mcverify::check::warp_domain;
use mcverify::rng::Counter;
use mcverify::stats::chi2::default_resolution;
use mcverify::stats::domain::{DomainPoint, Grid, cell_integrals};
use mcverify::support::Support;
use mcverify::warp::*;

fn uniforms(n: u64, seed: u64) -> impl Iterator<Item = DVec2> {
    let c = Counter::new(seed, "warps-test", 0);
    (0..n).map(move |i| DVec2::new(c.f64_at(2 * i), c.f64_at(2 * i + 1)))
}

/// Max |u - inverse(sample(u))| over 20k random u, skipping u within 1e-6 of the square's edge where
/// several maps have a seam (phi = 0 = 2 pi) or a pole.
fn worst_round_trip<W: Warp>(w: &W) -> f64 {
    uniforms(20_000, 1)
        .filter(|u| u.min_element() > 1e-6 && u.max_element() < 1.0 - 1e-6)
        .map(|u| {
            let back = w.inverse(w.sample(u)).expect("warp has an inverse");
            let d = back - u;
            if <W::Point as WarpPoint>::KIND == PointKind::Line {
                d.x.abs()
            } else {
                d.abs().max_element()
            }
        })
        .fold(0.0, f64::max)
}

#[test]
fn inverses_round_trip() {
    let light = example_triangle_light();
    let quad = ParallelogramLight::new(
        DVec3::ZERO,
        DVec3::new(0.5, -0.4, 0.8),
        DVec3::new(0.0, 0.9, 0.1),
        DVec3::new(0.6, 0.0, 0.3),
    )
    .unwrap();
    let env = environment_weights(16, 8);
    let checks: Vec<(String, f64)> = vec![
        ("uniform_square".into(), worst_round_trip(&UniformSquare)),
        ("tent".into(), worst_round_trip(&Tent)),
        (
            "bilinear".into(),
            worst_round_trip(&Bilinear::new([0.2, 5.0, 1.0, 0.5]).unwrap()),
        ),
        ("naive_disk_polar".into(), worst_round_trip(&NaiveDiskPolar)),
        (
            "uniform_disk_polar".into(),
            worst_round_trip(&UniformDiskPolar),
        ),
        (
            "uniform_disk_concentric".into(),
            worst_round_trip(&UniformDiskConcentric),
        ),
        (
            "uniform_triangle".into(),
            worst_round_trip(
                &UniformTriangle::new(DVec2::ZERO, DVec2::new(1.0, 0.2), DVec2::new(0.3, 0.9))
                    .unwrap(),
            ),
        ),
        (
            "piecewise_constant_2d".into(),
            worst_round_trip(&PiecewiseConstant2D::new(&env, 16, 8).unwrap()),
        ),
        ("uniform_sphere".into(), worst_round_trip(&UniformSphere)),
        (
            "uniform_hemisphere".into(),
            worst_round_trip(&UniformHemisphere),
        ),
        (
            "cosine_hemisphere".into(),
            worst_round_trip(&CosineHemisphere),
        ),
        (
            "cosine_hemisphere_inversion".into(),
            worst_round_trip(&CosineHemisphereInversion),
        ),
        (
            "uniform_cone".into(),
            worst_round_trip(&UniformCone::new(0.3).unwrap()),
        ),
        (
            "von_mises_fisher".into(),
            worst_round_trip(&VonMisesFisher::new(10.0).unwrap()),
        ),
        (
            "beckmann".into(),
            worst_round_trip(&Beckmann::new(0.2, 0.6).unwrap()),
        ),
        ("ggx".into(), worst_round_trip(&Ggx::new(0.2, 0.6).unwrap())),
        ("light_triangle_area".into(), worst_round_trip(&light)),
        ("light_parallelogram_area".into(), worst_round_trip(&quad)),
        (
            "spherical_triangle".into(),
            worst_round_trip(&SphericalTriangle::from_light(&light).unwrap()),
        ),
        (
            "linear_1d".into(),
            worst_round_trip(&Linear1D::new(1.0, 3.0).unwrap()),
        ),
        (
            "tent_1d".into(),
            worst_round_trip(&Tent1D::new(0.7).unwrap()),
        ),
        (
            "exponential_1d".into(),
            worst_round_trip(&Exponential1D::new(3.0, 2.0).unwrap()),
        ),
        (
            "piecewise_constant_1d".into(),
            worst_round_trip(&PiecewiseConstant1D::new(&[1.0, 0.0, 3.0, 0.5]).unwrap()),
        ),
    ];
    let bad: Vec<_> = checks.iter().filter(|(_, e)| !(*e < 1e-9)).collect();
    assert!(bad.is_empty(), "round trips off by more than 1e-9: {bad:?}");
}

/// The claimed density integrates to 1 over its domain, computed exactly (to quadrature accuracy,
/// 1e-9), and is exactly 0 at random points outside its support.
fn check_density<W: Warp>(w: &W) -> Result<(), String>
where
    W::Point: DomainPoint,
{
    let domain = warp_domain(w);
    let grid = Grid::new(domain, default_resolution(&domain)).unwrap();
    let support = w.support();
    let total: f64 = cell_integrals(&grid, &support, |c| w.pdf(W::Point::from_param(c)))
        .unwrap()
        .map_err(|f| format!("{f:?}"))?
        .values
        .iter()
        .sum();
    if (total - 1.0).abs() > 1e-9 {
        return Err(format!("{}: integrates to {total}", w.name()));
    }
    let (lo, hi) = grid.extent();
    for u in uniforms(20_000, 2) {
        let c = lo + (hi - lo) * u;
        let p = W::Point::from_param(c);
        let inside = match support {
            Support::Whole => true,
            Support::Line(_) => support.contains_1d(c.x),
            Support::Plane(_) => support.contains_2d(c),
            Support::Sphere(_) => support.contains_dir(DVec3::from_param(c)),
        };
        if !inside && w.pdf(p) != 0.0 {
            return Err(format!(
                "{}: pdf {} != 0 off the support at {p:?}",
                w.name(),
                w.pdf(p)
            ));
        }
    }
    Ok(())
}

#[test]
fn densities_integrate_to_one_and_vanish_off_support() {
    let light = example_triangle_light();
    let quad = ParallelogramLight::new(
        DVec3::ZERO,
        DVec3::new(0.5, -0.4, 0.8),
        DVec3::new(0.0, 0.9, 0.1),
        DVec3::new(0.6, 0.0, 0.3),
    )
    .unwrap();
    let env = environment_weights(16, 8);
    let results = [
        check_density(&UniformSquare),
        check_density(&Tent),
        check_density(&Bilinear::new([1.0, 2.0, 3.0, 4.0]).unwrap()),
        check_density(&NaiveDiskPolar),
        check_density(&UniformDiskPolar),
        check_density(&UniformDiskConcentric),
        check_density(
            &UniformTriangle::new(
                DVec2::new(-0.9, -0.8),
                DVec2::new(0.7, -0.3),
                DVec2::new(0.1, 0.95),
            )
            .unwrap(),
        ),
        check_density(&PiecewiseConstant2D::new(&env, 16, 8).unwrap()),
        check_density(&UniformSphere),
        check_density(&UniformHemisphere),
        check_density(&CosineHemisphere),
        check_density(&CosineHemisphereInversion),
        check_density(&UniformCone::new(0.5).unwrap()),
        check_density(&VonMisesFisher::new(0.0).unwrap()),
        check_density(&VonMisesFisher::new(100.0).unwrap()),
        check_density(&Beckmann::new(0.2, 0.6).unwrap()),
        check_density(&Ggx::new(0.1, 0.1).unwrap()),
        check_density(&GgxVisible::new(DVec3::new(0.9, 0.0, 0.19f64.sqrt()), 0.2, 0.6).unwrap()),
        check_density(&light),
        check_density(&quad),
        check_density(&SphericalTriangle::from_light(&light).unwrap()),
        check_density(&Linear1D::new(2.0, 0.0).unwrap()),
        check_density(&Tent1D::new(0.7).unwrap()),
        check_density(&Exponential1D::new(3.0, 2.0).unwrap()),
        check_density(&PiecewiseConstant1D::new(&[1.0, 0.0, 3.0]).unwrap()),
    ];
    let bad: Vec<_> = results.iter().filter_map(|r| r.as_ref().err()).collect();
    assert!(bad.is_empty(), "{bad:#?}");
}

#[test]
fn outputs_are_valid_points_of_their_domains() {
    for u in uniforms(10_000, 3) {
        for w in [
            square_to_uniform_sphere(u),
            square_to_uniform_hemisphere(u),
            square_to_cosine_hemisphere(u),
            square_to_ggx(u, 0.2, 0.6),
            square_to_beckmann(u, 0.3, 0.3),
        ] {
            assert!((w.length() - 1.0).abs() < 1e-12, "{w}");
        }
        assert!(square_to_uniform_disk_concentric(u).length() <= 1.0);
        let b = square_to_uniform_triangle(u);
        assert!(b.min_element() >= 0.0 && (b.element_sum() - 1.0).abs() < 1e-15);
    }
    // Corners of the square map inside the domain too.
    for u in [
        DVec2::ZERO,
        DVec2::new(0.0, 1.0 - f64::EPSILON),
        DVec2::splat(1.0 - f64::EPSILON),
    ] {
        assert!(square_to_uniform_disk_concentric(u).is_finite());
        assert!(square_to_cosine_hemisphere(u).z >= 0.0);
        assert!(square_to_ggx(u, 0.3, 0.3).is_finite());
    }
}

#[test]
fn invalid_parameters_are_errors() {
    assert!(UniformCone::new(1.0).is_err());
    assert!(VonMisesFisher::new(-1.0).is_err());
    assert!(Ggx::new(0.0, 0.3).is_err());
    assert!(GgxVisible::new(DVec3::new(1.0, 0.0, -0.1), 0.3, 0.3).is_err());
    assert!(Bilinear::new([0.0; 4]).is_err());
    assert!(PiecewiseConstant2D::new(&[1.0, 2.0], 2, 2).is_err());
    assert!(PiecewiseConstant1D::new(&[f64::NAN]).is_err());
    assert!(UniformTriangle::new(DVec2::ZERO, DVec2::ONE, DVec2::splat(2.0)).is_err());
    let e = UniformCone::new(2.0).unwrap_err().to_string();
    assert!(e.contains("cos_max") && e.contains('2'), "{e}");
}

#[test]
fn pinned_values() {
    // Known points of the maps, computed by hand from their formulas.
    let c = square_to_uniform_disk_concentric(DVec2::new(1.0, 0.5));
    assert!((c - DVec2::new(1.0, 0.0)).length() < 1e-15);
    let w = square_to_cosine_hemisphere(DVec2::splat(0.5));
    assert_eq!(w, DVec3::Z);
    let t = square_to_tent(DVec2::new(0.5, 0.125));
    assert!((t - DVec2::new(0.0, -0.5)).length() < 1e-15);
    assert!(
        (square_to_von_mises_fisher_pdf(DVec3::Z, 1.0)
            - 1.0 / (std::f64::consts::TAU * (1.0 - (-2.0f64).exp())))
        .abs()
            < 1e-15
    );
}
