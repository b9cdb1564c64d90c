//! The 1D reference at the 2D shear layer's set-up (`shearband_tests::layer2d`: H = 8 mm, a
//! 20 K bump of 0.5 mm half-width), with heat conduction: the physical band's work per unit
//! area, widths and collapse time, to set beside the 2D layer's regularised band.
//!
//! `cargo run --release -p shearband-tests --example layer_compare [RATE [h_min µm ...]]`
//! (defaults 1e4 /s; 4 2 µm). `LAYER_H_MM` sets the layer's height H (8 mm), so `V = γ̇ₙ H`.

use shearband_tests::layer1d::{run, Setup};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let rate: f64 = a.first().map_or(1e4, |s| s.parse().expect("RATE"));
    let mut hs: Vec<f64> = a
        .iter()
        .skip(1)
        .map(|s| s.parse().expect("h_min µm"))
        .collect();
    if hs.is_empty() {
        hs = vec![4.0, 2.0];
    }
    let height: f64 =
        std::env::var("LAYER_H_MM").map_or(8.0, |v| v.parse().expect("LAYER_H_MM")) * 1e-3;
    println!(
        "1D layer, H = {} mm, bump 20 K over 0.5 mm, rate {rate:e} /s, conduction on",
        height * 1e3
    );
    println!();
    println!("| h_min (µm) | cells | first fluid (µs) | t_c (µs) | FWHM rate (µm) | FWHM ΔT (µm) | fluid width (µm) | Γ (kJ/m²) | wall (s) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for h in hs {
        let mut s = Setup::new(rate, h * 1e-6, true);
        s.thickness = height;
        s.bump = 20.0;
        s.bump_width = 0.5e-3;
        let t = std::time::Instant::now();
        let m = run(s);
        let us = |v: Option<f64>| v.map_or("—".into(), |t| format!("{:.3}", t * 1e6));
        println!(
            "| {h} | {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} |",
            m.cells,
            us(m.t_fluid),
            us(m.t_c),
            m.w_rate * 1e6,
            m.w_temp * 1e6,
            m.w_fluid * 1e6,
            m.gamma * 1e-3,
            t.elapsed().as_secs_f64()
        );
    }
}
