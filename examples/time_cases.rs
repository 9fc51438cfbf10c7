fn main() {
    let cfg = mcverify::stats::chi2::Config { alpha: 1.6e-4, ..Default::default() };
    for c in mcverify::study::catalog::suite() {
        let t = std::time::Instant::now();
        let o = c.run(&cfg).unwrap();
        println!("{:8.1} ms  {:<50} {}", t.elapsed().as_secs_f64() * 1e3, &c.name[..c.name.len().min(50)], o.accepted);
    }
}
