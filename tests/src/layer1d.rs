//! A resolved 1D reference for the adiabatic shear band (issue 39, item 1): a layer of C-300
//! in simple shear with the core's viscoplastic law and its band-fluid damage model, with and
//! without heat conduction. Plain `std` f64 math: an independent reference, not bit-exact.
//!
//! **Law** ([`Material::c300`]'s constants): flow stress
//! `g = σ₀ (1 + ε̄/ε₀)^N {1 − δ[exp((T − T₀)/κ) − 1]}`, floored at [`G_FLOOR`]·σ₀; rate
//! `ε̄̇ = ε̇₀ (√3|τ|/g)^m` capped at [`RATE_CAP`]; plastic shear rate `γ̇ᵖ = √3 ε̄̇ sign τ`;
//! `τ̇ = G (∂v/∂y − γ̇ᵖ)`; heating `ρc_p Ṫ = χ τ γ̇ᵖ (+ k ∂²T/∂y²)`. A solid cell turns into
//! band fluid once `ε̄ ≥ ε₁ + (ε₂ − ε₁) ε̇_r/(ε̇_r + ε̄̇)`; the fluid carries `τ = μ γ̇/2`
//! (`μ D_xy`), heats at `χ μ γ̇²/2` (`χ μ D:D`) and its `ε̄` grows at `|γ̇|/√3`.
//!
//! **Set-up.** A layer `|y| ≤ H/2`, `H` = 2 mm ([`Setup::thickness`]), between rigid faces
//! moving at `±V/2` in x, `V = γ̇ₙ H`. Only the half `0 ≤ y ≤ H/2` is solved: `v` is odd in
//! `y` (`v(0) = 0`), `τ` and `T` even (no heat flux at `y = 0`); the face is adiabatic. The
//! layer starts stress-free at `T₀` in the homogeneous motion `v = γ̇ₙ y`, so it loads
//! uniformly with no wave: a face velocity ramped from rest would need a rise time well
//! above the shear-wave transit `H/c_s` = 0.64 µs to avoid a plastic shock, longer than the
//! whole 1e6 /s run. Imperfection: a temperature bump `ΔT = 2 K exp(−(y/20 µm)²)`.
//!
//! **Method.** Finite volumes on a staggered graded mesh: nodes `y_j = (H/2) sinh(βj/n) /
//! sinh β` (`cosh β` = [`Setup::stretch`] = face cell / mid-layer cell, 16), velocities at
//! the nodes (lumped mass), `τ, ε̄, T, γᵖ` per cell. Leapfrog in time at
//! `Δt = 0.5 h_min/c_s`. Per step: (1) momentum, with the fluid cells' stress `μγ̇/2` taken
//! at the new velocity (backward Euler; a tridiagonal solve); (2) each solid cell's stress
//! by backward Euler of `τ̇ = G(γ̇ − γ̇ᵖ(τ))` at the start-of-step `g` (a scalar Newton solve
//! safeguarded by bisection: unconditionally stable for the stiff rate `m` = 70), then `ε̄`,
//! `T` and the band criterion; (3) with conduction, backward Euler of `ρc_p Ṫ = k T''` (a
//! tridiagonal solve). The mesh family refines every cell together, so a halved `h_min`
//! halves every cell.
//!
//! **Measured** ([`Measured`]): collapse time `t_c`, the first time after the peak that the
//! face shear stress is ≤ 50 % of its peak; at `t_c` the full widths at half maximum of the
//! inelastic shear rate (`γ̇ᵖ` in the solid, `γ̇` in the fluid) and of `ΔT`, each of its
//! excess over its value at the face ([`Layer::fwhm`]); the work per unit band area `Γ`, the inelastic work
//! (solid plastic + fluid viscous) over the whole layer up to `t_c` minus `H` × the
//! least inelastic work density over the cells (the homogeneous part; not the face cell's,
//! since with inertia the material next to the band, unloaded first by the band's release
//! wave, can have done less than the face): what the band dissipated beyond uniform shear;
//! and the time the first cell turned fluid.

use shearband_core::material::{Material, RATE_CAP};

/// The flow stress floor, a fraction of `σ₀`.
pub const G_FLOOR: f64 = 1e-3;

/// A run's choices.
#[derive(Clone, Copy, Debug)]
pub struct Setup {
    /// Material constants (C-300).
    pub mat: Material,
    /// Nominal shear rate `V/H` (1/s).
    pub rate: f64,
    /// Target mid-layer cell size (m); the mesh's is at most this.
    pub h_min: f64,
    /// Layer thickness `H` (m). 2 mm.
    pub thickness: f64,
    /// Face cell / mid-layer cell. 16.
    pub stretch: f64,
    /// Heat conduction on.
    pub conduction: bool,
    /// Thermal conductivity `k` (W/(m K)). 34.6.
    pub conductivity: f64,
    /// Amplitude of the temperature bump at mid-layer (K). 2.
    pub bump: f64,
    /// Its 1/e half-width (m). 20 µm.
    pub bump_width: f64,
    /// `Δt c_s / h_min`. 0.5.
    pub cfl: f64,
    /// Stop after this nominal shear strain `γ̇ₙ t` if the stress has not collapsed. 1
    /// (over 10× the strain at which the first cell turns fluid at every rate here).
    pub max_strain: f64,
}

impl Setup {
    /// The defaults above at `rate`, `h_min`, conduction on or off.
    pub fn new(rate: f64, h_min: f64, conduction: bool) -> Self {
        Self {
            mat: Material::c300(),
            rate,
            h_min,
            thickness: 2e-3,
            stretch: 16.0,
            conduction,
            conductivity: 34.6,
            bump: 2.0,
            bump_width: 20e-6,
            cfl: 0.5,
            max_strain: 1.0,
        }
    }
}

/// The layer's state (half layer `0 ≤ y ≤ H/2`).
pub struct Layer {
    /// Its set-up.
    pub s: Setup,
    /// Node positions (m), `n + 1`.
    pub y: Vec<f64>,
    /// Cell sizes (m), `n`.
    pub h: Vec<f64>,
    /// Node velocities (m/s) at the half step.
    pub v: Vec<f64>,
    /// Cell shear stress (Pa).
    pub tau: Vec<f64>,
    /// Cell effective plastic strain.
    pub ebar: Vec<f64>,
    /// Cell temperature (K).
    pub temp: Vec<f64>,
    /// Cell inelastic shear rate of the last step (1/s).
    pub rate: Vec<f64>,
    /// Cell inelastic work density (J/m³).
    pub work: Vec<f64>,
    /// Whether the cell is band fluid.
    pub fluid: Vec<bool>,
    /// Time (s).
    pub t: f64,
    /// Step (s).
    pub dt: f64,
    /// Work done by the face on the half layer (J/m²).
    pub w_ext: f64,
    /// Elastic energy of the half layer's cells when they turned fluid (J/m²): the fluid
    /// stress `μγ̇/2` replaces the elastic stress, so it leaves the balance there.
    pub w_conv: f64,
    mass: Vec<f64>,
}

fn thomas(a: &[f64], b: &mut [f64], c: &[f64], d: &mut [f64]) {
    // a sub-, b main, c super-diagonal; solution into d
    let n = b.len();
    for i in 1..n {
        let w = a[i] / b[i - 1];
        b[i] -= w * c[i - 1];
        d[i] -= w * d[i - 1];
    }
    d[n - 1] /= b[n - 1];
    for i in (0..n - 1).rev() {
        d[i] = (d[i] - c[i] * d[i + 1]) / b[i];
    }
}

impl Layer {
    /// The initial state.
    pub fn new(s: Setup) -> Self {
        let half = s.thickness / 2.0;
        let beta = s.stretch.acosh();
        let n = (half * beta / (beta.sinh() * s.h_min)).ceil() as usize;
        let y: Vec<f64> = (0..=n)
            .map(|j| half * (beta * j as f64 / n as f64).sinh() / beta.sinh())
            .collect();
        let h: Vec<f64> = y.windows(2).map(|w| w[1] - w[0]).collect();
        let rho = s.mat.density;
        let mut mass = vec![0.0; n + 1];
        for (c, hc) in h.iter().enumerate() {
            mass[c] += rho * hc / 2.0;
            mass[c + 1] += rho * hc / 2.0;
        }
        let temp = (0..n)
            .map(|c| {
                let yc = (y[c] + y[c + 1]) / 2.0;
                s.mat.t0 + s.bump * (-(yc / s.bump_width).powi(2)).exp()
            })
            .collect();
        let cs = (s.mat.shear_modulus() / rho).sqrt();
        Self {
            v: y.iter().map(|yj| s.rate * yj).collect(),
            dt: s.cfl * h[0] / cs,
            tau: vec![0.0; n],
            ebar: vec![0.0; n],
            rate: vec![0.0; n],
            work: vec![0.0; n],
            fluid: vec![false; n],
            temp,
            y,
            h,
            mass,
            s,
            t: 0.0,
            w_ext: 0.0,
            w_conv: 0.0,
        }
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.h.len()
    }

    /// Flow stress at a cell's state, floored.
    pub fn flow(&self, c: usize) -> f64 {
        let m = &self.s.mat;
        let g = m.sigma0
            * (1.0 + self.ebar[c] / m.eps0).powf(m.hardening)
            * (1.0 - m.softening * (((self.temp[c] - m.t0) / m.softening_temp).exp() - 1.0));
        g.max(G_FLOOR * m.sigma0)
    }

    /// Backward Euler of `τ̇ = G(γ̇ − √3 ε̄̇(τ))` over `dt` from `tau0` at flow stress `g`:
    /// returns the new `τ` and `ε̄̇`.
    fn solid_stress(&self, tau0: f64, gdot: f64, g: f64) -> (f64, f64) {
        let m = &self.s.mat;
        let gm = m.shear_modulus();
        let trial = tau0 + self.dt * gm * gdot;
        let (sg, tr) = (trial.signum(), trial.abs());
        let r3 = 3f64.sqrt();
        let rate = |x: f64| (m.rate_ref * (r3 * x / g).powf(m.rate_exponent)).min(RATE_CAP);
        let k = self.dt * gm * r3;
        if tr == 0.0 || k * rate(tr) < 1e-14 * tr {
            return (trial, 0.0);
        }
        // f(x) = x + k rate(x) − tr, increasing in x on [0, tr]
        let (mut lo, mut hi) = (0.0, tr);
        let mut x = tau0.abs().clamp(0.5 * tr, tr);
        for _ in 0..100 {
            let r = rate(x);
            let f = x + k * r - tr;
            if f > 0.0 {
                hi = x;
            } else {
                lo = x;
            }
            if f.abs() <= 1e-13 * tr || hi - lo <= 1e-14 * tr {
                break;
            }
            // (the capped rate is flat in x)
            let slope = k * r * m.rate_exponent / x;
            let xn = x - f / if r < RATE_CAP { 1.0 + slope } else { 1.0 };
            let mid = 0.5 * (lo + hi);
            x = if xn > lo && xn < hi { xn } else { mid };
        }
        (sg * x, rate(x))
    }

    /// One step.
    pub fn step(&mut self) {
        let n = self.cells();
        let dt = self.dt;
        let m = self.s.mat;
        let mu = m.viscosity;
        let vface = self.s.rate * self.s.thickness / 2.0;
        let r3 = 3f64.sqrt();
        // face work, with the face cell's stress at the step's middle (below)
        let tau_face = self.tau[n - 1];
        // (1) momentum at nodes 1..n-1; fluid stress μ/(2h) (v'_{c+1} − v'_c) implicit
        let fl = |c: usize| {
            if self.fluid[c] {
                mu / (2.0 * self.h[c])
            } else {
                0.0
            }
        };
        let k = n - 1;
        let (mut a, mut b, mut cc, mut d) =
            (vec![0.0; k], vec![0.0; k], vec![0.0; k], vec![0.0; k]);
        for i in 1..n {
            let r = i - 1;
            let (al, ar) = (fl(i - 1), fl(i));
            b[r] = self.mass[i] / dt + al + ar;
            a[r] = -al;
            cc[r] = -ar;
            d[r] = self.mass[i] / dt * self.v[i];
            if !self.fluid[i] {
                d[r] += self.tau[i];
            }
            if !self.fluid[i - 1] {
                d[r] -= self.tau[i - 1];
            }
        }
        d[k - 1] += fl(n - 1) * vface;
        thomas(&a, &mut b, &cc, &mut d);
        self.v[1..n].copy_from_slice(&d);
        self.v[0] = 0.0;
        self.v[n] = vface;
        // (2) cells
        let heat = m.taylor_quinney / (m.density * m.specific_heat);
        for c in 0..n {
            let gdot = (self.v[c + 1] - self.v[c]) / self.h[c];
            if self.fluid[c] {
                let tau = mu * gdot / 2.0;
                let p = tau * gdot;
                self.tau[c] = tau;
                self.work[c] += dt * p;
                self.temp[c] += dt * heat * p;
                self.ebar[c] += dt * gdot.abs() / r3;
                self.rate[c] = gdot.abs();
            } else {
                let g = self.flow(c);
                let (tau, er) = self.solid_stress(self.tau[c], gdot, g);
                let gp = r3 * er * tau.signum();
                let p = 0.5 * (tau + self.tau[c]) * gp;
                self.tau[c] = tau;
                self.work[c] += dt * p;
                self.temp[c] += dt * heat * p;
                self.ebar[c] += dt * er;
                self.rate[c] = gp.abs();
                if m.band_damage
                    && self.ebar[c] >= m.eps1 + (m.eps2 - m.eps1) * m.rate_r / (m.rate_r + er)
                {
                    self.fluid[c] = true;
                    self.w_conv += self.h[c] * tau * tau / (2.0 * m.shear_modulus());
                }
            }
        }
        self.w_ext += dt * 0.5 * (tau_face + self.tau[n - 1]) * vface;
        // (3) conduction, backward Euler, no flux at y = 0 and at the face
        if self.s.conduction {
            let rc = m.density * m.specific_heat;
            let (mut a, mut cc) = (vec![0.0; n], vec![0.0; n]);
            let mut b: Vec<f64> = self.h.iter().map(|h| rc * h / dt).collect();
            let mut d: Vec<f64> = (0..n).map(|c| b[c] * self.temp[c]).collect();
            for c in 0..n - 1 {
                let q = self.s.conductivity / ((self.h[c] + self.h[c + 1]) / 2.0);
                b[c] += q;
                b[c + 1] += q;
                cc[c] = -q;
                a[c + 1] = -q;
            }
            thomas(&a, &mut b, &cc, &mut d);
            self.temp.copy_from_slice(&d);
        }
        self.t += dt;
    }

    /// Energies of the half layer per unit area (J/m²): (inelastic work, elastic, kinetic
    /// change since the start). Kinetic at the half step, face node excluded (its velocity
    /// is held).
    pub fn energies(&self) -> (f64, f64, f64) {
        let (gm, n) = (self.s.mat.shear_modulus(), self.cells());
        let wi = (0..n).map(|c| self.h[c] * self.work[c]).sum();
        let solid = (0..n).filter(|&c| !self.fluid[c]);
        let el = solid
            .map(|c| self.h[c] * self.tau[c].powi(2) / (2.0 * gm))
            .sum();
        let v0 = |j: usize| self.s.rate * self.y[j];
        let ke = (1..n).map(|j| 0.5 * self.mass[j] * (self.v[j].powi(2) - v0(j).powi(2)));
        (wi, el, ke.sum())
    }

    /// `T − T₀` per cell.
    pub fn dtemp(&self) -> Vec<f64> {
        self.temp.iter().map(|t| t - self.s.mat.t0).collect()
    }

    /// Full width at half maximum (m) of `f` over the cells: where the excess of `f` over
    /// the face cell's value first falls to half the mid-plane cell's excess, walking out
    /// from `y = 0` (linear between cell centres; the full width is twice the half layer's).
    pub fn fwhm(&self, f: &[f64]) -> f64 {
        let n = self.cells();
        let yc = |c: usize| (self.y[c] + self.y[c + 1]) / 2.0;
        let half = f[n - 1] + 0.5 * (f[0] - f[n - 1]);
        for c in 0..n - 1 {
            if f[c + 1] <= half {
                let s = (f[c] - half) / (f[c] - f[c + 1]);
                return 2.0 * (yc(c) + s * (yc(c + 1) - yc(c)));
            }
        }
        2.0 * yc(n - 1)
    }

    /// Contiguous runs of fluid cells in the half layer (1: one band at mid-layer).
    pub fn fluid_regions(&self) -> usize {
        (0..self.cells())
            .filter(|&c| self.fluid[c] && (c == 0 || !self.fluid[c - 1]))
            .count()
    }
}

/// What one run measured. Times in s, widths in m, `Γ` in J/m².
#[derive(Clone, Copy, Debug, Default)]
pub struct Measured {
    /// Mid-layer cell size (m).
    pub h_min: f64,
    /// Cells of the half layer.
    pub cells: usize,
    /// Steps taken.
    pub steps: u64,
    /// Peak face stress (Pa).
    pub tau_peak: f64,
    /// Time of the peak face stress.
    pub t_peak: f64,
    /// First fluid cell.
    pub t_fluid: Option<f64>,
    /// Collapse time (face stress ≤ 50 % of the peak).
    pub t_c: Option<f64>,
    /// FWHM of the inelastic rate at `t_c`.
    pub w_rate: f64,
    /// FWHM of ΔT at `t_c`.
    pub w_temp: f64,
    /// Peak ΔT at `t_c` (K).
    pub dt_max: f64,
    /// Width of the fluid region at `t_c` (m, full layer).
    pub w_fluid: f64,
    /// Work per unit band area.
    pub gamma: f64,
    /// Face stress at the end (Pa): at `t_c`, or at `max_strain` if it did not collapse.
    pub tau_end: f64,
    /// Contiguous fluid regions of the half layer at the end ([`Layer::fluid_regions`]).
    pub regions: usize,
    /// Rate contrast at the end: the mid-plane inelastic rate over the face cell's. Below 2 the
    /// deformation is not localised and the widths mean nothing.
    pub contrast: f64,
    /// Energy balance error at the end, `|W_ext − W_i − E_el − ΔE_k − W_conv| / W_ext`
    /// ([`Layer::w_conv`]).
    pub energy_error: f64,
    /// FWHM of the inelastic rate when the first cell turned fluid.
    pub w_rate_fluid: f64,
    /// FWHM of ΔT then.
    pub w_temp_fluid: f64,
}

/// Run `s` to stress collapse (or `max_strain`) and measure.
pub fn run(s: Setup) -> Measured {
    let mut l = Layer::new(s);
    let n = l.cells();
    let t_end = s.max_strain / s.rate;
    let mut out = Measured {
        h_min: l.h[0],
        cells: n,
        ..Default::default()
    };
    while l.t < t_end {
        l.step();
        out.steps += 1;
        let tf = l.tau[n - 1];
        if tf > out.tau_peak {
            out.tau_peak = tf;
            out.t_peak = l.t;
        }
        if out.t_fluid.is_none() && l.fluid.iter().any(|&f| f) {
            out.t_fluid = Some(l.t);
            out.w_rate_fluid = l.fwhm(&l.rate);
            out.w_temp_fluid = l.fwhm(&l.dtemp());
        }
        if tf <= 0.5 * out.tau_peak {
            out.t_c = Some(l.t);
            break;
        }
    }
    let dtemp = l.dtemp();
    out.w_rate = l.fwhm(&l.rate);
    out.w_temp = l.fwhm(&dtemp);
    out.dt_max = dtemp.iter().cloned().fold(0.0, f64::max);
    out.w_fluid = 2.0 * (0..n).filter(|&c| l.fluid[c]).map(|c| l.h[c]).sum::<f64>();
    let (wi, el, ke) = l.energies();
    let wmin = l.work.iter().cloned().fold(f64::INFINITY, f64::min);
    out.gamma = 2.0 * (wi - s.thickness / 2.0 * wmin);
    out.tau_end = l.tau[n - 1];
    out.regions = l.fluid_regions();
    out.contrast = l.rate[0] / l.rate[n - 1];
    out.energy_error = (l.w_ext - wi - el - ke - l.w_conv).abs() / l.w_ext;
    out
}

/// [`run`] of [`Setup::new`].
pub fn measure(rate: f64, h_min: f64, conduction: bool) -> Measured {
    run(Setup::new(rate, h_min, conduction))
}
