//! The convergence table of the resolved 1D shear layer (issue 39):
//! `cargo run --release -p shearband-tests --example layer1d [h_min µm ...]`
//! (default 8 4 2 1 0.5 0.25). Set-up and definitions: `shearband_tests::layer1d`.

use shearband_tests::layer1d::{run, Measured, Setup};
use std::time::Instant;

fn us(t: Option<f64>) -> String {
    t.map_or("—".into(), |t| format!("{:.4}", t * 1e6))
}

/// Not a band: the mid-plane rate under twice the face's, or fluid over more than half the
/// layer (of thickness `hh`).
fn spread(m: &Measured, hh: f64) -> bool {
    m.contrast < 2.0 || m.w_fluid > 0.5 * hh
}

/// A width (µm), or "—" where [`spread`].
fn width(m: &Measured, w: f64, hh: f64) -> String {
    if spread(m, hh) {
        "—".into()
    } else {
        format!("{:.1}", w * 1e6)
    }
}

/// `Γ` (kJ/m²), or "—" without a collapse, with more than one fluid region (it would count
/// the others) or where [`spread`].
fn work(m: &Measured, hh: f64) -> String {
    if spread(m, hh) || m.t_c.is_none() || m.regions > 1 {
        "—".into()
    } else {
        format!("{:.1}", m.gamma * 1e-3)
    }
}

fn main() {
    let mut hs: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("h_min in µm"))
        .collect();
    if hs.is_empty() {
        hs = vec![8.0, 4.0, 2.0, 1.0, 0.5, 0.25];
    }
    let s = Setup::new(1e4, 1e-6, true);
    println!(
        "H = {} mm, k = {} W/(m K), bump {} K × exp(−(y/{} µm)²), stretch {}, CFL {}, stop at γ = {}\n",
        s.thickness * 1e3,
        s.conductivity,
        s.bump,
        s.bump_width * 1e6,
        s.stretch,
        s.cfl,
        s.max_strain
    );
    println!(
        "| conduction | rate /s | h_min µm | cells | peak τ GPa | t fluid µs | t_c µs | τ end GPa \
         | rate FWHM at first fluid µm | rate FWHM at t_c µm | ΔT FWHM at t_c µm \
         | fluid width µm | fluid regions | ΔT max K | Γ kJ/m² | energy error | run s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let total = Instant::now();
    for cond in [false, true] {
        for rate in [1e4, 1e5, 1e6] {
            for &h in &hs {
                let t0 = Instant::now();
                let m = run(Setup::new(rate, h * 1e-6, cond));
                println!(
                    "| {} | {:.0e} | {:.3} | {} | {:.3} | {} | {} | {:.3} | {:.1} | {} | {} | {:.1} | {} | {:.0} | {} | {:.1e} | {:.1} |",
                    if cond { "on" } else { "off" },
                    rate,
                    m.h_min * 1e6,
                    m.cells,
                    m.tau_peak * 1e-9,
                    us(m.t_fluid),
                    us(m.t_c),
                    m.tau_end * 1e-9,
                    m.w_rate_fluid * 1e6,
                    width(&m, m.w_rate, s.thickness),
                    width(&m, m.w_temp, s.thickness),
                    m.w_fluid * 1e6,
                    m.regions,
                    m.dt_max,
                    work(&m, s.thickness),
                    m.energy_error,
                    t0.elapsed().as_secs_f64()
                );
            }
        }
    }
    // The imperfection's width at 1 µm: does the band width depend on it?
    println!(
        "\n| conduction | rate /s | bump 1/e half-width µm | t fluid µs | t_c µs \
         | rate FWHM at first fluid µm | ΔT FWHM at first fluid µm | rate FWHM at t_c µm \
         | ΔT FWHM at t_c µm | run s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for cond in [false, true] {
        for rate in [1e4, 1e5] {
            for bw in [10.0, 20.0, 40.0] {
                let t0 = Instant::now();
                let mut s = Setup::new(rate, 1e-6, cond);
                s.bump_width = bw * 1e-6;
                let m = run(s);
                println!(
                    "| {} | {:.0e} | {bw} | {} | {} | {:.1} | {:.1} | {} | {} | {:.1} |",
                    if cond { "on" } else { "off" },
                    rate,
                    us(m.t_fluid),
                    us(m.t_c),
                    m.w_rate_fluid * 1e6,
                    m.w_temp_fluid * 1e6,
                    width(&m, m.w_rate, s.thickness),
                    width(&m, m.w_temp, s.thickness),
                    t0.elapsed().as_secs_f64()
                );
            }
        }
    }
    // The layer's thickness at 1 µm, i.e. the face velocity V = γ̇ₙH the band must carry.
    println!(
        "\n| conduction | rate /s | H mm | V m/s | t_c µs | τ end GPa | rate FWHM at t_c µm \
         | ΔT FWHM at t_c µm | fluid width µm | fluid regions | μV/(2τ_end) µm | Γ kJ/m² | run s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (cond, rate) in [(false, 1e4), (true, 1e4), (true, 1e5)] {
        for hh in [1e-3, 2e-3, 4e-3] {
            let t0 = Instant::now();
            let mut s = Setup::new(rate, 1e-6, cond);
            s.thickness = hh;
            let m = run(s);
            let v = rate * hh;
            println!(
                "| {} | {:.0e} | {} | {v:.0} | {} | {:.3} | {} | {} | {:.1} | {} | {:.1} | {} | {:.1} |",
                if cond { "on" } else { "off" },
                rate,
                hh * 1e3,
                us(m.t_c),
                m.tau_end * 1e-9,
                width(&m, m.w_rate, hh),
                width(&m, m.w_temp, hh),
                m.w_fluid * 1e6,
                m.regions,
                s.mat.viscosity * v / (2.0 * m.tau_end) * 1e6,
                work(&m, hh),
                t0.elapsed().as_secs_f64()
            );
        }
    }
    println!("\ntotal {:.0} s", total.elapsed().as_secs_f64());
}
