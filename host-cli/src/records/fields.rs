//! Per-particle fields of a snapshot (averages over each particle's own background cell)
//! and the layers of a 3D plate they are read on.

use shearband_core::{Scene, Sim};

/// Per-particle fields for snapshots: averages over the particle's own background cell.
pub struct ParticleFields {
    /// Simulated time of the fields (s).
    pub time: f64,
    /// The lattice site of each particle (its background cell).
    pub sites: Vec<u32>,
    /// Reference positions, 3 per particle.
    pub x0: Vec<f64>,
    /// Current positions, 3 per particle.
    pub pos: Vec<f64>,
    /// Temperature rise (K).
    pub dtemp: Vec<f32>,
    /// Effective plastic strain.
    pub ebar: Vec<f32>,
    /// Plastic strain rate (1/s).
    pub rate: Vec<f32>,
    /// Von Mises stress (Pa).
    pub mises: Vec<f32>,
    /// Largest principal Kirchhoff stress of the particle's cell's Gauss points (Pa): the
    /// cleavage measure, erosion at `σ_cr` (in-plane in 2D).
    pub sigma1: Vec<f32>,
    /// Phase: 0 intact, 1 band, 2 cleaved (the highest in the cell).
    pub state: Vec<u8>,
}

/// A layer of particles of a 3D plate (in 2D every particle is in every layer).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layer {
    /// The particles whose cell contains the mid-plane `z = z0 + t/2` (two layers when the
    /// layer count is even).
    Mid,
    /// The particles of the first layer at the `z = z0` free face.
    Surface,
}

impl Layer {
    /// Whether the particle at lattice site `s` belongs to the layer.
    pub fn contains(self, sc: &Scene, s: u32) -> bool {
        if sc.dim() != 3 {
            return true;
        }
        let c = sc.cell_centre(s);
        let hz = sc.cell_size(s)[2];
        let o = sc.spec().origin[2];
        match self {
            Layer::Mid => (c[2] - (o + 0.5 * sc.spec().size[2])).abs() <= 0.5 * hz * (1.0 + 1e-9),
            Layer::Surface => c[2] - o <= 0.5 * hz * (1.0 + 1e-9),
        }
    }
}

/// Band-front data of one layer (3D runs, `layers.csv`): the front is the largest x of the
/// layer's particles heated by at least [`FRONT_DT`] within 5 mm of the tracked tip's y.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LayerFront {
    /// Front x (m), NaN when the layer has no heated particle.
    pub tip_x: f64,
    /// Largest temperature rise of the layer (K).
    pub peak_dt: f64,
    /// Largest temperature rise of the layer's particles in the 3 mm ahead of the given x,
    /// within 1.5 mm of the tip's y (K).
    pub ahead_dt: f64,
}

/// Temperature rise that marks the band front in `layers.csv` (the tracker's default).
pub const FRONT_DT: f64 = 50.0;

/// Front data of the mid-plane and the free-surface layers (in that order). "Ahead" is
/// measured for both from the mid-plane front, so the two layers are compared at the same
/// places. Two passes: the fronts first, then the temperatures ahead of the mid-plane one.
pub fn layer_fronts(sc: &Scene, f: &ParticleFields, tip_y: f64) -> (LayerFront, LayerFront) {
    let x0 = &f.x0;
    let mut r = [LayerFront {
        tip_x: f64::NAN,
        ..Default::default()
    }; 2];
    // bit 0: mid-plane, bit 1: surface (a thin plate's particle can be in both)
    let member: Vec<u8> = f
        .sites
        .iter()
        .map(|&s| Layer::Mid.contains(sc, s) as u8 | (Layer::Surface.contains(sc, s) as u8) << 1)
        .collect();
    for (i, &m) in member.iter().enumerate() {
        let (x, y) = (x0[3 * i], x0[3 * i + 1]);
        let dt = f.dtemp[i] as f64;
        for (k, l) in r.iter_mut().enumerate() {
            if m >> k & 1 == 0 {
                continue;
            }
            l.peak_dt = l.peak_dt.max(dt);
            if dt >= FRONT_DT && (y - tip_y).abs() < 5e-3 && (l.tip_x.is_nan() || x > l.tip_x) {
                l.tip_x = x;
            }
        }
    }
    let a = r[0].tip_x;
    if a.is_finite() {
        for (i, &m) in member.iter().enumerate() {
            let (x, y) = (x0[3 * i], x0[3 * i + 1]);
            if x > a && x <= a + 3e-3 && (y - tip_y).abs() < 1.5e-3 {
                for (k, l) in r.iter_mut().enumerate() {
                    if m >> k & 1 == 1 {
                        l.ahead_dt = l.ahead_dt.max(f.dtemp[i] as f64);
                    }
                }
            }
        }
    }
    (r[0], r[1])
}

/// Gather [`ParticleFields`] from the solver.
pub fn particle_fields(sim: &Sim<'_>) -> ParticleFields {
    let n = sim.particles();
    let x0 = sim.reference_positions();
    let mut f = ParticleFields {
        time: sim.time(),
        sites: (0..n).map(|i| sim.site_of_particle(i)).collect(),
        x0: x0[..3 * n].to_vec(),
        pos: Vec::with_capacity(3 * n),
        dtemp: vec![0.0; n],
        ebar: vec![0.0; n],
        rate: vec![0.0; n],
        mises: vec![0.0; n],
        sigma1: vec![f32::NEG_INFINITY; n],
        state: vec![0; n],
    };
    for i in 0..n {
        f.pos.extend_from_slice(&sim.position(i));
    }
    let mut cnt = vec![0u32; n];
    let t0 = sim.material().t0;
    let cells = sim.qp_cells();
    for q in 0..sim.qpoints() {
        let Some(p) = sim.particle_of_site(cells[q]) else {
            continue;
        };
        let p = p as usize;
        cnt[p] += 1;
        f.dtemp[p] += (sim.temperature()[q] - t0) as f32;
        f.ebar[p] += sim.eff_strain()[q] as f32;
        f.rate[p] += sim.strain_rate()[q] as f32;
        f.mises[p] += sim.von_mises(q) as f32;
        f.sigma1[p] = f.sigma1[p].max(sim.max_principal(q) as f32);
        f.state[p] = f.state[p].max(sim.phases()[q] as u8);
    }
    for p in 0..n {
        if cnt[p] == 0 {
            f.sigma1[p] = 0.0;
        }
        if cnt[p] > 0 {
            let c = cnt[p] as f32;
            f.dtemp[p] /= c;
            f.ebar[p] /= c;
            f.rate[p] /= c;
            f.mises[p] /= c;
        }
    }
    f
}
