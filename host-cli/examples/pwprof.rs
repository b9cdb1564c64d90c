use shearband_core::{
    presets::{preset, PresetOptions},
    Scene, Sim,
};
use shearband_host::analysis;
fn main() {
    let dx: f64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let spec = preset(
        "plane-wave",
        PresetOptions {
            spacing: Some(dx),
            ..Default::default()
        },
    )
    .unwrap();
    let mut spec = spec;
    spec.bulk_viscosity = std::env::args().nth(2).map(|a| a.parse().unwrap()).unwrap_or(0.0);
    if let Some(a) = std::env::args().nth(3) {
        spec.dt_safety = a.parse().unwrap();
    }
    if let Some(a) = std::env::args().nth(4) {
        spec.kernel.dilation = a.parse().unwrap();
    }
    let scene = Scene::new_checked(spec).unwrap();
    let mut b = shearband_host::Buffers::for_scene(&scene);
    let mut sim = Sim::new(scene, &mut b.f64s, &mut b.u32s).unwrap();
    let end = sim.scene().spec().end_time;
    while sim.time() < end - 0.5 * sim.dt() {
        sim.step().unwrap();
    }
    let m = *sim.material();
    let exact = analysis::plane_wave_shock(&m, 10.0).tau_xx;
    let prof = analysis::profile_xx(&sim);
    let (sx, _) = analysis::plateau(&sim, 0.010, 0.050);
    let front = analysis::front(&prof, 0.5 * exact).unwrap();
    let want = m.dilatational_speed() * (sim.time() - 0.25e-6);
    eprintln!(
        "dx {dx} b1 {} cfl {} a {} steps {:.0} plateau {:+.4} % ringing {:.3} % front {:+.3} mm",
        sim.scene().spec().bulk_viscosity,
        sim.scene().spec().dt_safety,
        sim.scene().spec().kernel.dilation,
        sim.time() / sim.dt(),
        100.0 * (sx / exact - 1.0),
        100.0 * analysis::ringing(&prof, 0.010, 0.050),
        1e3 * (front - want)
    );
    let f10 = analysis::front(&prof, 0.1 * exact).unwrap();
    let f90 = analysis::front(&prof, 0.9 * exact).unwrap();
    let over = prof.iter().map(|p| p.1 / exact).fold(0.0f64, f64::max) - 1.0;
    let sh = analysis::plane_wave_shock(&m, 10.0);
    let t = sim.time();
    let l1 = analysis::profile_l1(&prof, |x| analysis::ramped_wave(&sh, 0.5e-6, t, x), 0.0, 0.1, exact);
    eprintln!("   L1 {:.3} %", 100.0 * l1);
    eprintln!("   rise 10-90 {:.2} mm overshoot {:.1} %", 1e3 * (f10 - f90), 100.0 * over);
    for (x, s) in prof {
        println!("{:.5} {:.6}", x * 1e3, s / exact - 1.0);
    }
}
