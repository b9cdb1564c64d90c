//! What a run writes: CSV histories, an events table, a JSON summary, ParaView snapshots
//! (`.vtu` + `.pvd`), SVG plots, PNG temperature maps and an MCAP log.

pub mod guard;
pub mod log;
pub mod state;
pub mod summary_file;

use crate::outputs::guard::{write_file, DiskGuard, Guarded};
use crate::outputs::log::McapLog;
use crate::records::fields::{layer_fronts, particle_fields};
use crate::records::{Record, Stop, Summary};
use shearband_core::{EventKind, Sim};
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

// NOTE: re-exported because `plot.rs` names them by these paths.
pub use crate::records::fields::{Layer, ParticleFields};

/// Which outputs to write.
#[derive(Clone, Debug)]
pub struct OutputSpec {
    /// Directory for everything.
    pub dir: PathBuf,
    /// CSV histories and events.
    pub csv: bool,
    /// VTU snapshots every this many seconds of simulated time (None: off).
    pub vtu_every: Option<f64>,
    /// SVG plots and PNG maps.
    pub plots: bool,
    /// MCAP log path (None: off).
    pub mcap: Option<PathBuf>,
    /// JSON summary path (None: `dir/summary.json`).
    pub summary_json: Option<PathBuf>,
    /// The case as TOML text (attached to the MCAP log and copied next to the outputs).
    pub case_toml: String,
    /// A 3D case: also `layers.csv` and the surface temperature map.
    pub dim3: bool,
}

impl OutputSpec {
    /// Whether every output step needs the particle fields (the MCAP log's point cloud, the
    /// temperature maps, a 3D run's layers), snapshots aside.
    pub fn needs_fields(&self) -> bool {
        self.mcap.is_some() || self.plots || (self.csv && self.dim3)
    }
}

/// The open outputs of a run.
pub struct Outputs {
    spec: OutputSpec,
    history: Option<Out>,
    events: Option<Out>,
    layers: Option<Out>,
    snapshots: Vec<(f64, String)>,
    next_vtu: f64,
    series: Vec<[f64; 4]>,
    mcap: Option<McapLog>,
    files: Vec<PathBuf>,
    last_png: Option<crate::plot::FieldMap>,
    last_surface_png: Option<crate::plot::FieldMap>,
    /// 3D: `[t, front x, ΔT ahead, 0]` per output step, mid-plane and surface.
    layer_series: (Vec<[f64; 4]>, Vec<[f64; 4]>),
    guard: DiskGuard,
}

type Out = BufWriter<Guarded<File>>;

fn open(p: &Path, g: &DiskGuard, closing: bool) -> std::io::Result<Out> {
    crate::outputs::guard::create(g, p, closing)
        .map(|f| BufWriter::new(if closing { g.wrap(f) } else { g.wrap_bulk(f) }))
        .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", p.display())))
}

impl Outputs {
    /// Create the directory and open the files.
    pub fn new(spec: OutputSpec) -> std::io::Result<Outputs> {
        fs::create_dir_all(&spec.dir)
            .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", spec.dir.display())))?;
        let guard = DiskGuard::new(&spec.dir)?;
        let mut files = Vec::new();
        let history = if spec.csv {
            let p = spec.dir.join("history.csv");
            files.push(p.clone());
            Some(open(&p, &guard, true)?)
        } else {
            None
        };
        let events = if spec.csv {
            let p = spec.dir.join("events.csv");
            files.push(p.clone());
            Some(open(&p, &guard, true)?)
        } else {
            None
        };
        let layers = if spec.csv && spec.dim3 {
            let p = spec.dir.join("layers.csv");
            files.push(p.clone());
            Some(open(&p, &guard, true)?)
        } else {
            None
        };
        let mcap = match &spec.mcap {
            Some(p) => {
                files.push(p.clone());
                Some(McapLog::create(p, &guard)?)
            }
            None => None,
        };
        let p = spec.dir.join("case.toml");
        write_file(&guard, &p, spec.case_toml.as_bytes(), true)?;
        files.push(p);
        Ok(Outputs {
            spec,
            history,
            events,
            layers,
            snapshots: Vec::new(),
            next_vtu: 0.0,
            series: Vec::new(),
            mcap,
            files,
            last_png: None,
            last_surface_png: None,
            layer_series: (Vec::new(), Vec::new()),
            guard,
        })
    }

    /// Open the outputs of a run resumed from a checkpoint: the CSV files cut back to their
    /// length at the checkpoint and appended to, the snapshot series and the plots' series
    /// continued, and the MCAP log rewritten with its first `st.mcap_messages` messages (the
    /// ones written before the checkpoint) to go on from there. Nothing else is written;
    /// the headers are already there ([`Outputs::begin`] is not called).
    pub fn resume(
        spec: OutputSpec,
        st: &state::OutputState,
        case: &str,
        sim: &Sim<'_>,
    ) -> std::io::Result<Outputs> {
        let guard = DiskGuard::new(&spec.dir)?;
        let mut files = Vec::new();
        let mut reopen = |name: &str, len: u64, on: bool| -> std::io::Result<Option<Out>> {
            if !on {
                return Ok(None);
            }
            let p = spec.dir.join(name);
            let f = state::reopen_at(&p, len)?;
            files.push(p);
            Ok(Some(BufWriter::new(guard.wrap(f))))
        };
        let history = reopen("history.csv", st.csv_len[0], spec.csv)?;
        let events = reopen("events.csv", st.csv_len[1], spec.csv)?;
        let layers = reopen("layers.csv", st.csv_len[2], spec.csv && spec.dim3)?;
        // snapshots written after the checkpoint are written again
        for k in st.snapshots.len().. {
            let p = spec.dir.join(format!("snap_{k:06}.vtu"));
            if fs::remove_file(&p).is_err() {
                break;
            }
        }
        files.extend(st.snapshots.iter().map(|(_, n)| spec.dir.join(n)));
        let mcap = match &spec.mcap {
            Some(p) => {
                files.push(p.clone());
                Some(McapLog::resume(
                    p,
                    &guard,
                    case,
                    &spec.case_toml,
                    sim,
                    st.mcap_messages,
                )?)
            }
            None => None,
        };
        files.push(spec.dir.join("case.toml"));
        Ok(Outputs {
            spec,
            history,
            events,
            layers,
            snapshots: st.snapshots.clone(),
            next_vtu: st.next_vtu,
            series: st.series.clone(),
            mcap,
            files,
            last_png: None,
            last_surface_png: None,
            layer_series: st.layer_series.clone(),
            guard,
        })
    }

    /// Flush everything and say where the outputs stand, for a checkpoint.
    pub fn state(&mut self) -> std::io::Result<state::OutputState> {
        let mut csv_len = [0u64; 3];
        for (k, (w, name)) in [
            (&mut self.history, "history.csv"),
            (&mut self.events, "events.csv"),
            (&mut self.layers, "layers.csv"),
        ]
        .into_iter()
        .enumerate()
        {
            if let Some(w) = w {
                w.flush()?;
                csv_len[k] = fs::metadata(self.spec.dir.join(name))?.len();
            }
        }
        let mcap_messages = match &mut self.mcap {
            Some(m) => m.flush()?,
            None => 0,
        };
        Ok(state::OutputState {
            csv_len,
            snapshots: self.snapshots.clone(),
            next_vtu: self.next_vtu,
            series: self.series.clone(),
            layer_series: self.layer_series.clone(),
            mcap_messages,
        })
    }

    /// Whether a write found the disk full (the run should stop and close its outputs).
    pub fn disk_full(&self) -> bool {
        self.guard.tripped()
    }

    /// `[t, band length, tip speed, peak T]` at every output step so far (SI).
    pub fn series(&self) -> &[[f64; 4]] {
        &self.series
    }

    /// Files written so far.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Headers and static content.
    pub fn begin(&mut self, case: &str, sim: &Sim<'_>) -> std::io::Result<()> {
        if let Some(h) = &mut self.history {
            write!(
                h,
                "time_us,kinetic_J,internal_J,dissipated_J,eroded_J,external_J,balance_rel,band_cells,band_length_mm,tip_x_mm,tip_y_mm,tip_speed_m_s,peak_temperature_K,elastic_points,viscoplastic_points,fluid_points,eroded_points,quiescent_points,fluid_capped_points,fluid_step_ratio"
            )?;
            // a projectile's columns (energies per unit thickness in 2D, as the others; the
            // force is the rod's whole force)
            if sim.projectile_state().is_some() {
                write!(
                    h,
                    ",contact_force_N,face_velocity_m_s,rod_front_velocity_m_s,in_contact,rod_energy_J,contact_work_J,system_balance_rel"
                )?;
            }
            writeln!(h)?;
        }
        if let Some(e) = &mut self.events {
            writeln!(e, "time_us,kind,point,x_mm,y_mm,z_mm")?;
        }
        if let Some(l) = &mut self.layers {
            writeln!(
                l,
                "time_us,mid_tip_x_mm,surface_tip_x_mm,mid_peak_dT_K,surface_peak_dT_K,mid_ahead_dT_K,surface_ahead_dT_K"
            )?;
        }
        if let Some(m) = &mut self.mcap {
            m.begin(case, &self.spec.case_toml, sim)?;
        }
        Ok(())
    }

    /// Append `events` to events.csv and flush it (also after a failed step, whose state is
    /// not recorded but whose earlier steps' events are).
    pub fn record_events(&mut self, events: &[shearband_core::Event]) -> std::io::Result<()> {
        if let Some(f) = &mut self.events {
            for ev in events {
                let k = match ev.kind {
                    EventKind::BandOnset => "band",
                    EventKind::Cleavage => "cleavage",
                    EventKind::Softened => "softened",
                };
                writeln!(
                    f,
                    "{:.6},{k},{},{:.4},{:.4},{:.4}",
                    ev.time * 1e6,
                    ev.point,
                    ev.at[0] * 1e3,
                    ev.at[1] * 1e3,
                    ev.at[2] * 1e3
                )?;
            }
            f.flush()?;
        }
        Ok(())
    }

    /// One output step.
    pub fn record(&mut self, r: &Record<'_, '_>) -> std::io::Result<()> {
        let sim = r.sim;
        let t = sim.time();
        let b = r.band;
        let e = r.energy;
        let pc = r.counts;
        if let Some(h) = &mut self.history {
            let bal = if e.external != 0.0 {
                e.balance() / e.external
            } else {
                0.0
            };
            write!(
                h,
                "{:.6},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.3e},{},{:.4},{:.4},{:.4},{:.2},{:.2},{},{},{},{},{},{},{:.4e}",
                t * 1e6,
                e.kinetic,
                e.internal,
                e.dissipated,
                e.eroded,
                e.external,
                bal,
                b.cells,
                b.length * 1e3,
                b.tip[0] * 1e3,
                b.tip[1] * 1e3,
                b.speed,
                b.peak_temperature,
                pc.elastic,
                pc.viscoplastic,
                pc.fluid,
                pc.eroded,
                pc.quiescent,
                pc.fluid_capped,
                r.fluid_ratio
            )?;
            if let Some(c) = sim.projectile_state() {
                let sys = if e.projectile0 != 0.0 {
                    e.system_balance() / e.projectile0
                } else {
                    0.0
                };
                write!(
                    h,
                    ",{:.6e},{:.6},{:.6},{},{:.6e},{:.6e},{:.3e}",
                    c.force,
                    c.face_velocity,
                    c.front_velocity,
                    c.in_contact as u8,
                    c.energy,
                    c.work,
                    sys
                )?;
            }
            writeln!(h)?;
        }
        // flushed at every output step: a crash or a kill loses nothing already computed
        if let Some(h) = &mut self.history {
            h.flush()?;
        }
        self.record_events(r.events)?;
        self.series.push([t, b.length, b.speed, b.peak_temperature]);
        let want_vtu =
            !self.guard.tripped() && self.spec.vtu_every.is_some_and(|_| sim.due(self.next_vtu));
        if want_vtu || self.spec.needs_fields() {
            match r.fields {
                Some(f) => self.record_fields(r, f, want_vtu)?,
                None => self.record_fields(r, &particle_fields(sim), want_vtu)?,
            }
        }
        Ok(())
    }

    /// The outputs of an output step that need the particle fields `f`: the layers row, the
    /// snapshot (when `snapshot`), the log's point cloud and the temperature maps.
    fn record_fields(
        &mut self,
        r: &Record<'_, '_>,
        f: &ParticleFields,
        snapshot: bool,
    ) -> std::io::Result<()> {
        let (sim, b) = (r.sim, r.band);
        let t = sim.time();
        if let Some(l) = &mut self.layers {
            let (mid, sur) = layer_fronts(sim.scene(), f, b.tip[1]);
            writeln!(
                l,
                "{:.6},{:.4},{:.4},{:.2},{:.2},{:.2},{:.2}",
                t * 1e6,
                mid.tip_x * 1e3,
                sur.tip_x * 1e3,
                mid.peak_dt,
                sur.peak_dt,
                mid.ahead_dt,
                sur.ahead_dt
            )?;
            l.flush()?;
            self.layer_series.0.push([t, mid.tip_x, mid.ahead_dt, 0.0]);
            self.layer_series.1.push([t, sur.tip_x, sur.ahead_dt, 0.0]);
        }
        if snapshot {
            let name = format!("snap_{:06}.vtu", self.snapshots.len());
            let p = self.spec.dir.join(&name);
            match write_vtu(&p, f, &self.guard) {
                Ok(()) => {
                    self.files.push(p);
                    self.snapshots.push((t, name));
                }
                // a snapshot that does not fit is dropped, the log and histories go on
                Err(_) if self.guard.tripped() => {
                    let _ = fs::remove_file(&p);
                }
                Err(e) => return Err(e),
            }
            self.next_vtu += self.spec.vtu_every.unwrap_or(f64::INFINITY);
        }
        // once the disk is full the log gets no more point clouds (the bulkiest record):
        // the reserve is for its summary and footer
        if let Some(m) = self.mcap.as_mut().filter(|_| !self.guard.tripped()) {
            m.record(r, f)?;
        }
        if self.spec.plots {
            self.last_png = Some(crate::plot::temperature_map(sim.scene(), f, b));
            if self.spec.dim3 {
                self.last_surface_png = Some(crate::plot::temperature_map_at(
                    sim.scene(),
                    f,
                    b,
                    Layer::Surface,
                ));
            }
        }
        Ok(())
    }

    /// Close everything: flush CSVs, write the `.pvd`, plots and the JSON summary, finish the
    /// MCAP log (valid even after an interruption or a failed step).
    pub fn finish(&mut self, s: &Summary) -> std::io::Result<()> {
        if let Some(h) = &mut self.history {
            h.flush()?;
        }
        if let Some(e) = &mut self.events {
            e.flush()?;
        }
        if let Some(l) = &mut self.layers {
            l.flush()?;
        }
        if !self.snapshots.is_empty() {
            let p = self.spec.dir.join("snapshots.pvd");
            let mut w = open(&p, &self.guard, true)?;
            writeln!(w, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>")?;
            for (t, name) in &self.snapshots {
                writeln!(
                    w,
                    "    <DataSet timestep=\"{:.6}\" group=\"\" part=\"0\" file=\"{name}\"/>",
                    t * 1e6
                )?;
            }
            writeln!(w, "  </Collection>\n</VTKFile>")?;
            w.flush()?;
            self.files.push(p);
        }
        // plots are skipped once the disk is full: the reserve is for the log and summary
        if self.spec.plots && self.series.len() > 1 && !self.guard.tripped() {
            let p = self.spec.dir.join("band.svg");
            let label = crate::plot::RunLabel {
                case: &s.case,
                velocity: s.velocity,
                outcome: s.band.outcome.name(),
                stop: match s.stop {
                    Stop::Interrupted => Some("interrupted"),
                    Stop::Failed(_) => Some("step failed"),
                    Stop::DiskFull => Some("disk full"),
                    Stop::Finished | Stop::Decided => None,
                },
            };
            let title = label.title(None);
            let runs = [(String::new(), self.series.clone())];
            let svg = crate::plot::band_svg(&title, &runs, Some(&s.band));
            if self.bulk(&p, svg.as_bytes())? {
                self.files.push(p);
            }
            if self.spec.dim3 && self.layer_series.0.len() > 1 {
                let p = self.spec.dir.join("layers.svg");
                let svg = crate::plot::layers_svg(
                    &title,
                    self.layer_series.0.clone(),
                    self.layer_series.1.clone(),
                );
                if self.bulk(&p, svg.as_bytes())? {
                    self.files.push(p);
                }
            }
            // 3D: temperature.png is the mid-plane, temperature_surface.png the z = z0 face
            for (png, name) in [
                (&self.last_png, "temperature.png"),
                (&self.last_surface_png, "temperature_surface.png"),
            ] {
                if let Some(map) = png {
                    let p = self.spec.dir.join(name);
                    let bytes = map.png(&label)?;
                    if self.bulk(&p, &bytes)? {
                        self.files.push(p);
                    }
                }
            }
        }
        if let Some(m) = &mut self.mcap {
            m.finish(s)?;
        }
        let p = self
            .spec
            .summary_json
            .clone()
            .unwrap_or_else(|| self.spec.dir.join("summary.json"));
        write_file(&self.guard, &p, summary_json(s).as_bytes(), true)?;
        self.files.push(p);
        self.guard.close();
        Ok(())
    }

    /// Write a droppable file; `Ok(false)` when it was dropped for lack of space.
    fn bulk(&self, p: &Path, bytes: &[u8]) -> std::io::Result<bool> {
        match write_file(&self.guard, p, bytes, false) {
            Ok(()) => Ok(true),
            Err(_) if self.guard.tripped() => {
                let _ = fs::remove_file(p);
                Ok(false)
            }
            Err(e) => Err(e),
        }
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        // the reserve never outlives the run, whatever path it ends by
        self.guard.close();
    }
}

pub use crate::outputs::summary_file::summary_json;

/// A ParaView `.vtu` of the particles (vertex cells) with their fields, ASCII.
pub fn write_vtu(p: &Path, f: &ParticleFields, g: &DiskGuard) -> std::io::Result<()> {
    let n = f.dtemp.len();
    let mut w = open(p, g, false)?;
    writeln!(w, "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">")?;
    writeln!(w, "      <PointData Scalars=\"temperature_rise\">")?;
    let scalar = |w: &mut Out, name: &str, v: &[f32]| -> std::io::Result<()> {
        writeln!(
            w,
            "        <DataArray type=\"Float32\" Name=\"{name}\" format=\"ascii\">"
        )?;
        for x in v {
            write!(w, "{x} ")?;
        }
        writeln!(w, "\n        </DataArray>")
    };
    scalar(&mut w, "temperature_rise", &f.dtemp)?;
    scalar(&mut w, "eff_plastic_strain", &f.ebar)?;
    scalar(&mut w, "strain_rate", &f.rate)?;
    scalar(&mut w, "von_mises", &f.mises)?;
    scalar(&mut w, "max_principal_stress", &f.sigma1)?;
    writeln!(
        w,
        "        <DataArray type=\"UInt8\" Name=\"state\" format=\"ascii\">"
    )?;
    for x in &f.state {
        write!(w, "{x} ")?;
    }
    writeln!(w, "\n        </DataArray>\n      </PointData>\n      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">")?;
    for x in &f.pos {
        write!(w, "{x:e} ")?;
    }
    writeln!(w, "\n        </DataArray>\n      </Points>\n      <Cells>\n        <DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">")?;
    for i in 0..n {
        write!(w, "{i} ")?;
    }
    writeln!(w, "\n        </DataArray>\n        <DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">")?;
    for i in 0..n {
        write!(w, "{} ", i + 1)?;
    }
    writeln!(w, "\n        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">")?;
    for _ in 0..n {
        write!(w, "1 ")?;
    }
    writeln!(
        w,
        "\n        </DataArray>\n      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>"
    )?;
    w.flush()
}
