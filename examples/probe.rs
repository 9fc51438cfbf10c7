use glam::*;
use mcverify::stats::domain::*;
use mcverify::warp::*;
use std::sync::atomic::{AtomicU64, Ordering};
fn count<W: Warp<Point = DVec3>>(w: &W) {
    let g = Grid::new(Domain::Sphere, [101, 50]).unwrap();
    let n = AtomicU64::new(0);
    let r = cell_integrals(&g, &w.support(), |c| { n.fetch_add(1, Ordering::Relaxed); w.pdf(DVec3::from_param(c)) }).unwrap().unwrap();
    println!("{:<40} evals {:>10} total {:.15}", &w.name()[..w.name().len().min(40)], n.load(Ordering::Relaxed), r.iter().sum::<f64>());
}
fn main() {
    count(&Beckmann::new(0.1, 0.1).unwrap());
    count(&Ggx::new(0.1, 0.1).unwrap());
    count(&VonMisesFisher::new(1.0).unwrap());
    count(&VonMisesFisher::new(100.0).unwrap());
    count(&CosineHemisphere);
    count(&UniformSphere);
    let l = example_triangle_light();
    count(&l);
    count(&SphericalTriangle::from_light(&l).unwrap());
}
