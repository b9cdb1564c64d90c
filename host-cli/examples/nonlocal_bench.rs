//! Time the regularised band's averaging stage alone on a run's checkpoint (the state a long
//! run is in, with its plastic zone grown), on one thread, and print a digest of the averages
//! every Gauss point reads (two builds of the stage must print the same digest), then the
//! mean of three whole steps on one thread from there, for scale.
//!
//! `cargo run --release -p shearband-cli --example nonlocal_bench -- RUN_DIR [REPEATS]`

mod common;

use shearband_core::Sim;

fn main() -> Result<(), String> {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 2 {
        return Err("usage: nonlocal_bench RUN_DIR [REPEATS]".into());
    }
    let dir = std::path::PathBuf::from(&a[1]);
    let repeats: u32 = a
        .get(2)
        .map_or(Ok(5), |t| t.parse())
        .map_err(|e| format!("REPEATS: {e}"))?;
    common::with_restored(&dir, |sim| bench(sim, repeats))
}

fn bench(sim: &mut Sim<'_>, repeats: u32) -> Result<(), String> {
    let plan = *sim.plan();
    let team2 = shearband_cli::Team::new(2);
    let (mut best, mut best2) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..repeats {
        let t = std::time::Instant::now();
        sim.refresh_nonlocal();
        best = best.min(t.elapsed().as_secs_f64());
        let t = std::time::Instant::now();
        sim.refresh_nonlocal_on(&team2);
        best2 = best2.min(t.elapsed().as_secs_f64());
    }
    println!(
        "the averages on two threads: best {:.1} ms, {:.2}x one",
        best2 * 1e3,
        best / best2
    );
    // whole steps on one thread, for scale (after the digest's state: the digest is taken
    // first)
    let digest = digest_of(sim)?;
    let team = shearband_cli::Team::new(1);
    let steps = 3;
    let t = std::time::Instant::now();
    for _ in 0..steps {
        sim.step_with(&team).map_err(|e| e.to_string())?;
    }
    let step = t.elapsed().as_secs_f64() / steps as f64;
    println!(
        "t = {:.2} us, {} cells, {} pairs: the averages best of {repeats} {:.1} ms ({:.2} ns a pair); a whole step {:.1} ms (mean of {steps}); digest {digest:016x}",
        sim.time() * 1e6,
        plan.nl_cells,
        plan.nl_pairs,
        best * 1e3,
        best * 1e9 / plan.nl_pairs as f64,
        step * 1e3,
    );
    Ok(())
}

/// FNV-1a over the bits of what every point reads.
fn digest_of(sim: &Sim) -> Result<u64, String> {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for q in 0..sim.qpoints() {
        let nl = sim.nonlocal_average(q).ok_or("no regularised band")?;
        for v in [nl.temp, nl.ebar, nl.rate] {
            for b in v.to_bits().to_le_bytes() {
                h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    Ok(h)
}
