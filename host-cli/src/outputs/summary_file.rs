//! `summary.json`: the end of a run as one flat JSON object, written through serde (field order
//! is the struct's; non-finite numbers become `null`, so a failed run's summary stays valid
//! JSON). Times are in µs, lengths in mm, energies in J; the keys name their unit.

use crate::records::{Stop, Summary};
use serde::Serialize;

/// The file's layout, in its key order.
#[derive(Serialize)]
struct SummaryFile<'a> {
    case: &'a str,
    velocity_m_s: f64,
    stop: String,
    outcome: &'static str,
    decided_at_us: Option<f64>,
    band_initiation_us: Option<f64>,
    band_arrest_us: Option<f64>,
    band_arrest_length_mm: Option<f64>,
    first_cleavage_us: Option<f64>,
    first_cleavage_at_mm: Option<[f64; 3]>,
    cleavage_angle_deg: Option<f64>,
    deciding_crack_us: Option<f64>,
    deciding_crack_at_mm: Option<[f64; 3]>,
    crack_reach_mm: Option<f64>,
    crack_angle_deg: Option<f64>,
    crack_kink_deg: Option<f64>,
    off_line_crack_us: Option<f64>,
    off_line_crack_kink_deg: Option<f64>,
    notch_crack_us: Option<f64>,
    notch_crack_growth_mm: Option<f64>,
    edge_tip_cleavage_us: Option<f64>,
    running_tip_cleavage_us: Option<f64>,
    running_tip_cleavage_at_mm: Option<[f64; 3]>,
    pending_crack_us: Option<f64>,
    pending_crack_growth_mm: Option<f64>,
    passed_cracks: u32,
    passed_crack_us: Option<f64>,
    passed_crack_growth_mm: Option<f64>,
    evicted_cracks: u32,
    band_length_mm: f64,
    band_tip_mm: [f64; 2],
    peak_band_speed_m_s: f64,
    #[serde(rename = "peak_temperature_K")]
    peak_temperature: f64,
    #[serde(rename = "energy_J")]
    energy: EnergyFile,
    worst_energy_balance_rel: f64,
    particles: usize,
    gauss_points: usize,
    steps: u64,
    dt_s: f64,
    time_us: f64,
    wall_s: f64,
    setup_wall_s: f64,
    storage_bytes: usize,
    events_dropped: u64,
    peak_fluid_step_ratio: f64,
    fluid_capped_updates: u64,
    band_width_mm: f64,
    track_fluid: bool,
    time_stepping: &'static str,
    max_step_ratio: u64,
    regularisation_length_mm: f64,
    regularisation_length_over_h: f64,
    nonlocal_m: f64,
    /// (0: the paper's local cleavage test)
    sigma_cr_nl_gpa: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    digest: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ranks: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    per_rank: Option<Vec<PerRank>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    projectile: Option<ProjectileFile>,
}

#[derive(Serialize)]
struct EnergyFile {
    kinetic: f64,
    internal: f64,
    dissipated: f64,
    eroded: f64,
    external: f64,
}

#[derive(Serialize)]
struct PerRank {
    particles_kept: u64,
    particles_owned: u64,
    gauss_points_kept: u64,
    storage_bytes: u64,
    halo_bytes_per_step: u64,
}

#[derive(Serialize)]
struct ProjectileFile {
    length_mm: f64,
    diameter_mm: f64,
    velocity_m_s: f64,
    density_kg_m3: f64,
    #[serde(rename = "young_Pa")]
    young: f64,
    rod_elements: u32,
    contact_starts_us: Vec<f64>,
    contact_ends_us: Vec<f64>,
    changes_dropped: u32,
    #[serde(rename = "energy0_J")]
    energy0: f64,
    #[serde(rename = "energy_end_J")]
    energy_end: f64,
    #[serde(rename = "contact_work_J")]
    contact_work: f64,
}

/// The end-of-run summary as pretty-printed JSON (two-space indent, a final newline).
pub fn summary_json(s: &Summary) -> String {
    let b = &s.band;
    let at_mm = |p: Option<(f64, [f64; 3])>| p.map(|(_, a)| [a[0] * 1e3, a[1] * 1e3, a[2] * 1e3]);
    let us = |t: Option<f64>| t.map(|t| t * 1e6);
    let mm = |l: Option<f64>| l.map(|l| l * 1e3);
    let file = SummaryFile {
        case: &s.case,
        velocity_m_s: s.velocity,
        stop: match &s.stop {
            Stop::Finished => "finished".into(),
            Stop::Decided => "decided".into(),
            Stop::Interrupted => "interrupted".into(),
            Stop::Failed(e) => format!("failed: {e}"),
            Stop::DiskFull => "disk full".into(),
        },
        outcome: b.outcome.name(),
        decided_at_us: us(b.decided_at),
        band_initiation_us: us(b.initiation),
        band_arrest_us: us(b.arrest.map(|a| a.0)),
        band_arrest_length_mm: mm(b.arrest.map(|a| a.1)),
        first_cleavage_us: us(b.first_cleavage.map(|c| c.0)),
        first_cleavage_at_mm: at_mm(b.first_cleavage),
        cleavage_angle_deg: b.cleavage_angle,
        deciding_crack_us: us(b.deciding_crack.map(|c| c.0)),
        deciding_crack_at_mm: at_mm(b.deciding_crack),
        crack_reach_mm: mm(b.crack_far.map(|c| c.0)),
        crack_angle_deg: b.crack_angle(),
        crack_kink_deg: b.kink_deg,
        off_line_crack_us: us(b.off_line_crack.map(|k| k.start.0)),
        off_line_crack_kink_deg: b.off_line_crack.and_then(|k| k.kink_deg()),
        notch_crack_us: us(b.notch_crack.map(|k| k.start.0)),
        notch_crack_growth_mm: mm(b.notch_crack.map(|k| k.growth)),
        edge_tip_cleavage_us: us(b.edge_tip_cleavage.map(|c| c.0)),
        running_tip_cleavage_us: us(b.running_tip_cleavage.map(|c| c.0)),
        running_tip_cleavage_at_mm: at_mm(b.running_tip_cleavage),
        pending_crack_us: us(b.pending_crack().map(|k| k.start.0)),
        pending_crack_growth_mm: mm(b.pending_crack().map(|k| k.growth)),
        passed_cracks: b.passed_cracks,
        passed_crack_us: us(b.passed_crack.map(|k| k.start.0)),
        passed_crack_growth_mm: mm(b.passed_crack.map(|k| k.growth)),
        evicted_cracks: b.evicted_cracks,
        band_length_mm: b.length * 1e3,
        band_tip_mm: [b.tip[0] * 1e3, b.tip[1] * 1e3],
        peak_band_speed_m_s: b.peak_speed,
        peak_temperature: b.peak_temperature,
        energy: EnergyFile {
            kinetic: s.energy.kinetic,
            internal: s.energy.internal,
            dissipated: s.energy.dissipated,
            eroded: s.energy.eroded,
            external: s.energy.external,
        },
        worst_energy_balance_rel: s.worst_balance,
        particles: s.particles,
        gauss_points: s.qpoints,
        steps: s.steps,
        dt_s: s.dt,
        time_us: s.time * 1e6,
        wall_s: s.wall,
        setup_wall_s: s.setup_wall,
        storage_bytes: s.bytes,
        events_dropped: s.events_dropped,
        peak_fluid_step_ratio: s.fluid.peak_ratio,
        fluid_capped_updates: s.fluid.capped_updates,
        band_width_mm: s.band_width * 1e3,
        track_fluid: b.params.fluid,
        time_stepping: if s.multi_rate { "multi" } else { "single" },
        max_step_ratio: s.step_ratio,
        regularisation_length_mm: s.band_length * 1e3,
        regularisation_length_over_h: s.band_length_over_h,
        nonlocal_m: s.nonlocal_m,
        sigma_cr_nl_gpa: s.sigma_cr_nl * 1e-9,
        digest: s.digest.map(|(n, d)| format!("{n}:{d:016x}")),
        ranks: s.dist.as_ref().map(|d| d.ranks),
        per_rank: s.dist.as_ref().map(|d| {
            d.per_rank
                .iter()
                .map(|r| PerRank {
                    particles_kept: r[0],
                    particles_owned: r[1],
                    gauss_points_kept: r[2],
                    storage_bytes: r[3],
                    halo_bytes_per_step: r[4],
                })
                .collect()
        }),
        projectile: s.contact.as_ref().map(|c| {
            let p = c.projectile;
            let times = |on: bool| {
                c.changes
                    .iter()
                    .filter(|x| x.1 == on)
                    .map(|x| x.0 * 1e6)
                    .collect()
            };
            ProjectileFile {
                length_mm: p.map_or(f64::NAN, |p| p.length * 1e3),
                diameter_mm: p.map_or(f64::NAN, |p| p.diameter * 1e3),
                velocity_m_s: p.map_or(f64::NAN, |p| p.velocity),
                density_kg_m3: p.map_or(f64::NAN, |p| p.density),
                young: p.map_or(f64::NAN, |p| p.young),
                rod_elements: c.elements,
                contact_starts_us: times(true),
                contact_ends_us: times(false),
                changes_dropped: c.dropped,
                energy0: c.energy0,
                energy_end: c.energy_end,
                contact_work: c.work,
            }
        }),
    };
    let mut j = serde_json::to_string_pretty(&file).unwrap_or_else(|e| {
        // (only a non-string map key could fail, and there is none)
        format!("{{\"error\": {:?}}}", e.to_string())
    });
    j.push('\n');
    j
}
