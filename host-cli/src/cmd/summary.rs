//! The end-of-run report on stdout (`run`, single-process and split) and its classification
//! lines (also `classify`).

use shearband_cli::records::Summary;

/// The end-of-run report on stdout (shared by single-process and distributed runs).
pub fn print_summary(s: &Summary) {
    let e = &s.energy;
    say!(
        "case        {} ({}D), V = {} m/s",
        s.case,
        s.dim,
        s.velocity
    );
    print_band(&s.band);
    if s.band_width > 0.0 {
        say!(
            "criteria    band width {} mm: crack-band scaling of the band damage where cells are wider (experimental); the band counts fluid points",
            s.band_width * 1e3
        );
    } else if s.band_length > 0.0 {
        say!(
            "criteria    regularised band: length {} mm ({:.1} cells on the band path), m = {}",
            s.band_length * 1e3,
            s.band_length_over_h,
            s.nonlocal_m
        );
        if s.sigma_cr_nl > 0.0 {
            say!(
                "criteria    cleavage with a length: σ₁ ≥ σ_cr at a point and ≥ {:.3} GPa averaged over the band's length, one cell of a neighbourhood at a time",
                s.sigma_cr_nl * 1e-9
            );
        }
    } else if s.band.params.fluid {
        say!("criteria    the paper's; the band counts fluid points whatever their temperature");
    }
    if s.multi_rate {
        say!(
            "stepping    multi-rate: the coarsest points step every {} steps (outputs at those steps)",
            s.step_ratio
        );
    }
    say!(
        "energy      external {:.3e} J = kinetic {:.3e} + internal {:.3e} (dissipated {:.3e}, eroded {:.3e}); balance {:.2e} (worst {:.2e})",
        e.external,
        e.kinetic,
        e.internal,
        e.dissipated,
        e.eroded,
        if e.external != 0.0 { e.balance() / e.external } else { 0.0 },
        s.worst_balance
    );
    say!(
        "run         {} particles, {} Gauss points, {} steps of {:.3e} s, wall {:.1} s (set-up {:.1} s), {:.2} M particle-steps/s",
        s.particles,
        s.qpoints,
        s.steps,
        s.dt,
        s.wall,
        s.setup_wall,
        s.particles as f64 * (s.steps - s.steps_before) as f64 / s.wall.max(1e-9) / 1e6
    );
    if let Some((n, d)) = s.digest {
        say!("digest      {n}:{d:016x} (state bits at the end; the same for any thread or rank count)");
    }
    if let Some(di) = &s.dist {
        let halo: u64 = di.per_rank.iter().map(|r| r[4]).sum();
        say!(
            "ranks       {} parts; halo {:.1} kB sent per step in all; per rank: {}",
            di.ranks,
            halo as f64 / 1e3,
            di.per_rank
                .iter()
                .map(|r| format!(
                    "{} own / {} kept particles, {:.1} MiB",
                    r[1],
                    r[0],
                    r[3] as f64 / 1048576.0
                ))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
}

/// The classification lines of a report (a run's end or `shearband classify`).
pub fn print_band(b: &shearband_core::BandTracker) {
    say!(
        "outcome     {}{}",
        b.outcome.name(),
        b.decided_at
            .map(|t| format!(" (decided at {:.1} us)", t * 1e6))
            .unwrap_or_default()
    );
    say!(
        "band        initiation {}, length {:.1} mm, tip ({:.1}, {:.1}) mm, peak speed {:.0} m/s",
        b.initiation
            .map(|t| format!("{:.1} us", t * 1e6))
            .unwrap_or("none".into()),
        b.length * 1e3,
        b.tip[0] * 1e3,
        b.tip[1] * 1e3,
        b.peak_speed
    );
    if let Some((t, at)) = b.first_cleavage {
        say!(
            "cleavage    first at {:.1} us, ({:.1}, {:.1}) mm{}",
            t * 1e6,
            at[0] * 1e3,
            at[1] * 1e3,
            b.cleavage_angle
                .map(|a| format!(", angle {a:.0} deg"))
                .unwrap_or_default()
        );
    }
    if let Some((t, at)) = b.deciding_crack {
        say!(
            "            deciding crack at {:.1} us, ({:.1}, {:.1}) mm{}",
            t * 1e6,
            at[0] * 1e3,
            at[1] * 1e3,
            match (b.crack_far, b.crack_angle()) {
                (Some((d, _)), Some(a)) => format!(
                    "; the crack reaches {:.1} mm from the band tip, at {a:.0} deg{}",
                    d * 1e3,
                    b.kink_deg
                        .map(|k| format!(" ({k:.0} deg off the band's line)"))
                        .unwrap_or_default()
                ),
                _ => String::new(),
            }
        );
    }
    if b.outcome == shearband_core::Outcome::Undecided {
        if let Some(k) = b.off_line_crack {
            say!(
                "            a crack from {:.1} us, ({:.1}, {:.1}) mm, grew {:.2} mm but {:.0} deg off the band's line (a mode switch runs {:.0}-{:.0} deg off it)",
                k.start.0 * 1e6,
                k.start.1[0] * 1e3,
                k.start.1[1] * 1e3,
                k.growth * 1e3,
                k.kink_deg().unwrap_or(0.0),
                b.params.kink_min_deg,
                b.params.kink_max_deg
            );
        }
        let short = b.length <= b.params.near;
        if let (Some((t, at)), None, true) = (b.notch_cleavage, b.notch_crack, short) {
            say!(
                "            cleavage at the notch from {:.1} us, ({:.1}, {:.1}) mm, that did not grow {:.1} mm (not brittle)",
                t * 1e6,
                at[0] * 1e3,
                at[1] * 1e3,
                b.params.grow * 1e3
            );
        }
    }
    if let Some((t, at)) = b.edge_tip_cleavage {
        say!(
            "            at the tip of a band {:.1} mm from the far edge from {:.1} us, ({:.1}, {:.1}) mm (starts nothing: the ligament left is within {:.1} mm)",
            (b.far_edge() - b.tip[0]) * 1e3,
            t * 1e6,
            at[0] * 1e3,
            at[1] * 1e3,
            b.params.near * 1e3
        );
    }
    if let Some((t, at)) = b.running_tip_cleavage {
        say!(
            "            at the tip of the running band from {:.1} us, ({:.1}, {:.1}) mm (the band went on)",
            t * 1e6,
            at[0] * 1e3,
            at[1] * 1e3
        );
    }
    if let Some(k) = b.pending_crack() {
        say!(
            "            pending: a crack at the arrested tip from {:.1} us, ({:.1}, {:.1}) mm, grown {:.2} mm of the {:.1} mm a mode switch needs",
            k.start.0 * 1e6,
            k.start.1[0] * 1e3,
            k.start.1[1] * 1e3,
            k.growth * 1e3,
            b.params.grow * 1e3
        );
    }
    if let Some(k) = b.passed_crack {
        say!(
            "            the band ran past {} crack{} at its arrested tip (the last from {:.1} us, ({:.1}, {:.1}) mm, grown {:.2} mm; followed: it decides if it outgrows the band's run)",
            b.passed_cracks,
            if b.passed_cracks == 1 { "" } else { "s" },
            k.start.0 * 1e6,
            k.start.1[0] * 1e3,
            k.start.1[1] * 1e3,
            k.growth * 1e3
        );
    }
    if b.evicted_cracks > 0 && b.outcome == shearband_core::Outcome::Undecided {
        say!(
            "            {} crack{} at the arrested tip dropped for room (the one grown least)",
            b.evicted_cracks,
            if b.evicted_cracks == 1 { "" } else { "s" }
        );
    }
    say!(
        "temperature peak {:.0} K (rise {:.0} K)",
        b.peak_temperature,
        b.peak_temperature - 293.0
    );
}
