use mcverify::study::chi2::*;
fn main() {
    let alpha = mcverify::stats::chi2::sidak(0.01, 61);
    for res in [[4u32, 64u32], [2, 128], [8, 64], [101, 50]] {
        let cases = select(&["planted_ggx_alpha_1pct".into()], true).unwrap();
        let c = &cases[0];
        let mut det = 0;
        let mut minstat = f64::INFINITY;
        for s in 0..100 {
            let cfg = mcverify::stats::chi2::Config { samples: 1_000_000, seed: s, alpha, resolution: Some(res), keep_points: 0, ..Default::default() };
            let o = c.run(&cfg).unwrap();
            if !o.accepted { det += 1; }
            minstat = minstat.min(-o.p_value.unwrap().log10());
        }
        println!("{res:?}: {det}/100 detected, min -log10 p = {minstat:.2} (need {:.2})", -alpha.log10());
    }
}
