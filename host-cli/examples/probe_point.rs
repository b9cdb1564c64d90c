//! Follow one Gauss point from a run's checkpoint: its state, the regularised band's
//! averages it reads and the temperature and strain its update and band test then read,
//! step by step. A diagnosis tool for a point that misbehaves in a long run (e.g. the
//! temperature limit's report names it).
//!
//! `cargo run --release -p shearband-cli --example probe_point -- RUN_DIR POINT STEPS EVERY [THREADS]`

mod common;

use shearband_cli::Team;

fn main() -> Result<(), String> {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 5 {
        return Err("usage: probe_point RUN_DIR POINT STEPS EVERY [THREADS]".into());
    }
    let dir = std::path::PathBuf::from(&a[1]);
    let q: usize = a[2].parse().map_err(|e| format!("POINT: {e}"))?;
    let steps: u64 = a[3].parse().map_err(|e| format!("STEPS: {e}"))?;
    let every: u64 = a[4].parse().map_err(|e| format!("EVERY: {e}"))?;
    let threads: usize = a
        .get(5)
        .map_or(Ok(2), |t| t.parse())
        .map_err(|e| format!("{e}"))?;
    common::with_restored(&dir, |sim| probe(sim, q, steps, every, threads))
}

fn probe(
    sim: &mut shearband_core::Sim<'_>,
    q: usize,
    steps: u64,
    every: u64,
    threads: usize,
) -> Result<(), String> {
    let m = *sim.material();
    let k = m.nonlocal_m;
    let ex = Team::new(threads);
    let xq = sim.qp_positions();
    println!(
        "point {q} at ({:.4}, {:.4}) mm, cell list of {} cells; T_sat = {:.1} K above T0",
        xq[3 * q] * 1e3,
        xq[3 * q + 1] * 1e3,
        sim.nonlocal_cells(q).count(),
        m.softening_limit()
    );
    println!("t_us phase T_K ebar rate_1/s vm_GPa | T~_K e~ rate~ | T_read_K e_read g_read_GPa g_own_GPa crit");
    sim.refresh_nonlocal();
    for i in 0..=steps {
        if i % every == 0 {
            let nl = sim.nonlocal_average(q).ok_or("no regularised band")?;
            let (t, e, r) = (
                sim.temperature()[q],
                sim.eff_strain()[q],
                sim.strain_rate()[q],
            );
            let t_read = t + k * (nl.temp - t);
            let e_read = e + k * (nl.ebar - e);
            let r_read = ((1.0 - k) * r + k * nl.rate).max(0.0);
            println!(
                "{:.4} {} {:.1} {:.4} {:.3e} {:.3} | {:.1} {:.4} {:.3e} | {:.1} {:.4} {:.3} {:.3} {:.4}",
                sim.time() * 1e6,
                sim.phases()[q],
                t,
                e,
                r,
                sim.von_mises(q) / 1e9,
                nl.temp,
                nl.ebar,
                nl.rate,
                t_read,
                e_read,
                m.flow_stress(e, t_read).0 / 1e9,
                m.flow_stress(e, t).0 / 1e9,
                m.critical_strain(r_read)
            );
        }
        if i < steps {
            sim.step_with(&ex).map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}
