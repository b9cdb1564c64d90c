//! The 2D shear layer's convergence table (issue 39): band width, collapse time and work per
//! unit band area against the spacing, for the regularised band at `ℓ` and the local model.
//!
//! `cargo run --release -p shearband-tests --example layer2d [RATE [ELL_MM [M [BUMP_K]]]]`
//! (defaults 1e5 /s, 1 mm, 1, 20 K). `LAYER2D_EPS_SCALE=k` scales both critical strains of the
//! fluid transition (`ε₁`, `ε₂`) by `k` (the tie of the band's work to the 1D reference);
//! `LAYER_H_MM` sets the strip's height H (8 mm), so `V = γ̇ₙ H`.

use shearband_tests::layer2d::{run, Setup};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let rate: f64 = a.first().map_or(1e5, |s| s.parse().expect("RATE"));
    let ell: f64 = a.get(1).map_or(1.0, |s| s.parse().expect("ELL_MM")) * 1e-3;
    let m: f64 = a.get(2).map_or(1.0, |s| s.parse().expect("M"));
    let bump: f64 = a.get(3).map_or(20.0, |s| s.parse().expect("BUMP_K"));
    println!(
        "2D shear layer, nominal rate {rate:e} /s, l = {} mm, m = {m}, bump {bump} K",
        ell * 1e3
    );
    println!();
    println!("| model | h (mm) | l/h | Gauss points | steps | peak (MPa) | t_c (us) | FWHM rate (mm) | FWHM dT (mm) | work (kJ/m^2) | first fluid (us) | at first fluid: FWHM rate / dT (mm) | wall (s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let models: &[(&str, f64)] = if std::env::var_os("LAYER2D_NO_LOCAL").is_some() {
        &[("regularised", ell)]
    } else {
        &[("regularised", ell), ("local", 0.0)]
    };
    for &(label, l) in models {
        // (`LAYER2D_K=2,4,8,16` adds ℓ/16)
        let ks: Vec<f64> = std::env::var("LAYER2D_K")
            .map(|v| {
                v.split(',')
                    .map(|k| k.parse().expect("LAYER2D_K"))
                    .collect()
            })
            .unwrap_or_else(|_| vec![2.0, 4.0, 8.0]);
        for &k in &ks {
            let h = ell / k;
            let mut s = Setup::new(rate, h, l);
            s.mat.nonlocal_m = m;
            if let Ok(k) = std::env::var("LAYER2D_EPS_SCALE") {
                let k: f64 = k.parse().expect("LAYER2D_EPS_SCALE");
                s.mat.eps1 *= k;
                s.mat.eps2 *= k;
            }
            s.bump = bump;
            if let Ok(v) = std::env::var("LAYER_H_MM") {
                s.height = v.parse::<f64>().expect("LAYER_H_MM") * 1e-3;
            }
            let t = std::time::Instant::now();
            let r = run(s);
            let us = |v: Option<f64>| v.map_or("-".to_string(), |t| format!("{:.3}", t * 1e6));
            println!(
                "| {label} | {:.4} | {} | {} | {} | {:.0} | {} | {:.3} | {:.3} | {:.2} | {} | {:.3} / {:.3} | {:.1} |",
                h * 1e3,
                if l > 0.0 { format!("{k}") } else { "-".into() },
                r.qpoints,
                r.steps,
                r.peak / 1e6,
                us(r.collapse),
                r.width_rate * 1e3,
                r.width_temp * 1e3,
                r.work / 1e3,
                us(r.first_fluid),
                r.fluid_width_rate * 1e3,
                r.fluid_width_temp * 1e3,
                t.elapsed().as_secs_f64()
            );
        }
    }
}
