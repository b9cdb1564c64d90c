//! The cost and accuracy of the viscoplastic update's variants on the material test's paths
//! (issue 41): the sub-stepped default, and the implicit step where the sub-steps would be
//! more than `N` (`Material::implicit_above`), against the reference integration of
//! `tests/src/material_ref.rs`. The cost is counted (flow-stress evaluations, each a `pow` and
//! an `exp`; sub-steps) and timed (ns per update, the whole path repeated for 0.2 s: a
//! reading of this machine, not a benchmark of record).
//!
//! `cargo run --release -p shearband-tests --example update_study [N ...]` (default 4)

use shearband_core::linalg::Sym;
use shearband_core::material::{update_cached, Material, PointState};
use shearband_core::material_point::PathKind;
use shearband_tests::material_ref::{dw, path_errors, solver_cases};
use std::time::Instant;

fn steel() -> Material {
    let mut m = Material::c300();
    m.band_damage = false;
    m.sigma_cr = f64::INFINITY;
    m
}

/// The path's states `(τ, ε̄, T)` at every step, and the flow-stress evaluations and
/// sub-steps it took.
fn drive(
    m: &Material,
    path: PathKind,
    r: f64,
    dt: f64,
    until: f64,
) -> (Vec<(Sym, f64, f64)>, u64, u64) {
    let (d, w) = dw(path, r);
    let mut s = PointState::initial(m);
    let mut g = f64::NAN;
    let mut out = vec![(s.tau, s.ebar, s.temp)];
    let steps = (until / (r * dt)).ceil().max(1.0) as u64;
    let (mut flows, mut subs) = (0u64, 0u64);
    let mut t = 0.0;
    for _ in 0..steps {
        let jac = path.jacobian(r, t + dt);
        let (_, _, e) = update_cached(m, &mut s, &d, &w, jac, dt, 2, &mut g);
        flows += u64::from(e.flows);
        subs += u64::from(e.substeps);
        t += dt;
        out.push((s.tau, s.ebar, s.temp));
    }
    (out, flows, subs)
}

fn ns_per_update(m: &Material, path: PathKind, r: f64, dt: f64, until: f64) -> f64 {
    let mut n = 0u64;
    let t0 = Instant::now();
    while t0.elapsed().as_secs_f64() < 0.2 {
        let v = drive(m, path, r, dt, until);
        n += v.0.len() as u64 - 1;
        std::hint::black_box(&v);
    }
    t0.elapsed().as_secs_f64() * 1e9 / n as f64
}

fn main() {
    let ns: Vec<u32> = std::env::args()
        .skip(1)
        .map(|a| {
            a.parse()
                .expect("N: sub-steps above which the implicit step runs")
        })
        .collect();
    let ns = if ns.is_empty() { vec![4] } else { ns };
    println!("| N | path | rate /s | Δt ns | stress | ε̄ | ΔT | flow evaluations / step | sub-steps / step | ns / update |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (path, until, r, dt) in solver_cases() {
        for n in std::iter::once(0).chain(ns.iter().copied()) {
            let mut m = steel();
            m.implicit_above = n;
            let (sol, flows, subs) = drive(&m, path, r, dt, until);
            let e = path_errors(&m, path, r, dt, &sol);
            let steps = (sol.len() - 1) as f64;
            let label = if n == 0 {
                "sub-steps".to_string()
            } else {
                n.to_string()
            };
            println!(
                "| {label} | {path:?} | {r:.0e} | {:.1} | {:.2e} | {:.2e} | {:.2e} | {:.2} | {:.2} | {:.0} |",
                dt * 1e9,
                e.0,
                e.1,
                e.2,
                flows as f64 / steps,
                subs as f64 / steps,
                ns_per_update(&m, path, r, dt, until)
            );
        }
    }
}
