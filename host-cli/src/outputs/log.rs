//! The MCAP log of a run, readable by Foxglove and Lichtblick.
//!
//! Channels (JSON encoding; Foxglove's well-known schemas where one fits):
//!
//! | topic | schema | content |
//! |---|---|---|
//! | `/particles` | `foxglove.PointCloud` | current positions (m) + temperature rise, ε̄, ε̄̇, von Mises, state |
//! | `/plate` | `foxglove.SceneUpdate` | plate outline, notch/crack lines, impact segment (once) |
//! | `/log` | `foxglove.Log` | solver messages and failure events |
//! | `/energy` | `shearband.Energy` (JSON schema) | energy budget |
//! | `/band` | `shearband.BandTip` (JSON schema) | band tip, length, speed, outcome |
//! | `/projectile` | `shearband.Projectile` (JSON schema) | contact force, face and rod-front velocity, contact flag, rod energy (only runs loaded by a projectile write it) |
//!
//! Log time maps 1 µs of simulated time to 1 s; every payload also carries the true
//! simulated time in `sim_time_s`. A metadata record holds version, case and sizes; the case
//! TOML is attached.

use crate::outputs::guard::{DiskGuard, Guarded};
use crate::records::fields::ParticleFields;
use crate::records::{Record, Stop, Summary};
use base64::Engine as _;
use serde_json::json;
use shearband_core::Sim;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// Nanoseconds of log time per second of simulated time (1 µs → 1 s).
pub const LOG_NS_PER_SIM_S: f64 = 1e15;

const POINTCLOUD: &str = include_str!("../../schemas/foxglove.PointCloud.json");
const LOG: &str = include_str!("../../schemas/foxglove.Log.json");
const SCENE: &str = include_str!("../../schemas/foxglove.SceneUpdate.json");
const ENERGY_SCHEMA: &str = r#"{"title":"shearband.Energy","type":"object","properties":{"sim_time_s":{"type":"number"},"kinetic_J":{"type":"number"},"internal_J":{"type":"number"},"dissipated_J":{"type":"number"},"eroded_J":{"type":"number"},"external_J":{"type":"number"},"balance_rel":{"type":"number"}},"required":["sim_time_s","kinetic_J","internal_J","external_J"]}"#;
const BAND_SCHEMA: &str = r#"{"title":"shearband.BandTip","type":"object","properties":{"sim_time_s":{"type":"number"},"tip_m":{"type":"array","items":{"type":"number"}},"length_m":{"type":"number"},"speed_m_s":{"type":"number"},"cells":{"type":"integer"},"peak_temperature_K":{"type":"number"},"outcome":{"type":"string"}},"required":["sim_time_s","length_m","speed_m_s","outcome"]}"#;

const PROJECTILE_SCHEMA: &str = r#"{"title":"shearband.Projectile","type":"object","properties":{"sim_time_s":{"type":"number"},"contact_force_N":{"type":"number"},"face_velocity_m_s":{"type":"number"},"rod_front_velocity_m_s":{"type":"number"},"in_contact":{"type":"boolean"},"rod_energy_J":{"type":"number"},"contact_work_J":{"type":"number"}},"required":["sim_time_s","contact_force_N","face_velocity_m_s","rod_front_velocity_m_s","in_contact"]}"#;

/// The run's particles and Gauss points (a split run's over all its parts).
fn sizes(sim: &Sim<'_>) -> [usize; 2] {
    let sh = sim.share();
    [sh.global_particles as usize, sh.global_qpoints as usize]
}

fn mcap_err(e: mcap::McapError) -> std::io::Error {
    std::io::Error::other(format!("mcap: {e}"))
}

/// An open MCAP log.
pub struct McapLog {
    w: mcap::Writer<BufWriter<Guarded<File>>>,
    ch_points: u16,
    ch_scene: u16,
    ch_log: u16,
    ch_energy: u16,
    ch_band: u16,
    ch_projectile: u16,
    seq: u32,
    finished: bool,
}

fn stamp(t: f64) -> serde_json::Value {
    let ns = (t * LOG_NS_PER_SIM_S).round().max(0.0) as u64;
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

impl McapLog {
    /// Create the file and register schemas and channels.
    pub fn create(p: &Path, guard: &DiskGuard) -> std::io::Result<McapLog> {
        let f = File::create(p)
            .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", p.display())))?;
        let mut w = mcap::Writer::new(BufWriter::new(guard.wrap(f))).map_err(mcap_err)?;
        let none = BTreeMap::new();
        let s_pc = w
            .add_schema("foxglove.PointCloud", "jsonschema", POINTCLOUD.as_bytes())
            .map_err(mcap_err)?;
        let s_sc = w
            .add_schema("foxglove.SceneUpdate", "jsonschema", SCENE.as_bytes())
            .map_err(mcap_err)?;
        let s_lg = w
            .add_schema("foxglove.Log", "jsonschema", LOG.as_bytes())
            .map_err(mcap_err)?;
        let s_en = w
            .add_schema("shearband.Energy", "jsonschema", ENERGY_SCHEMA.as_bytes())
            .map_err(mcap_err)?;
        let s_bd = w
            .add_schema("shearband.BandTip", "jsonschema", BAND_SCHEMA.as_bytes())
            .map_err(mcap_err)?;
        let s_pj = w
            .add_schema(
                "shearband.Projectile",
                "jsonschema",
                PROJECTILE_SCHEMA.as_bytes(),
            )
            .map_err(mcap_err)?;
        Ok(McapLog {
            ch_projectile: w
                .add_channel(s_pj, "/projectile", "json", &none)
                .map_err(mcap_err)?,
            ch_points: w
                .add_channel(s_pc, "/particles", "json", &none)
                .map_err(mcap_err)?,
            ch_scene: w
                .add_channel(s_sc, "/plate", "json", &none)
                .map_err(mcap_err)?,
            ch_log: w
                .add_channel(s_lg, "/log", "json", &none)
                .map_err(mcap_err)?,
            ch_energy: w
                .add_channel(s_en, "/energy", "json", &none)
                .map_err(mcap_err)?,
            ch_band: w
                .add_channel(s_bd, "/band", "json", &none)
                .map_err(mcap_err)?,
            w,
            seq: 0,
            finished: false,
        })
    }

    fn put(&mut self, ch: u16, t: f64, v: &serde_json::Value) -> std::io::Result<()> {
        let ns = (t * LOG_NS_PER_SIM_S).round().max(0.0) as u64;
        self.seq += 1;
        let data = serde_json::to_vec(v).map_err(std::io::Error::other)?;
        self.w
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: ch,
                    sequence: self.seq,
                    log_time: ns,
                    publish_time: ns,
                },
                &data,
            )
            .map_err(mcap_err)
    }

    /// Metadata, attachment, the static scene and a first log line.
    pub fn begin(&mut self, case: &str, case_toml: &str, sim: &Sim<'_>) -> std::io::Result<()> {
        self.header(case, case_toml, sim)?;
        self.scene(case, sim)
    }

    /// Create the log of a run resumed from a checkpoint at `p`: the metadata and the
    /// attachment, then the first `messages` messages of the log already at `p` (those
    /// written before the checkpoint, copied with their times and sequence numbers), then a
    /// line saying where it resumed. One file, as one run: Foxglove and `shearband info`
    /// open it as they open an uninterrupted run's. A log cut short by a kill keeps what it
    /// holds, and the line says how many messages were lost. The old log is kept as
    /// `<p>.before-resume` until the new one holds its messages.
    pub fn resume(
        p: &Path,
        guard: &DiskGuard,
        case: &str,
        case_toml: &str,
        sim: &Sim<'_>,
        messages: u64,
    ) -> std::io::Result<McapLog> {
        let old_path = p.with_extension("mcap.before-resume");
        let ctx = |q: &Path, e: std::io::Error| {
            std::io::Error::new(e.kind(), format!("{}: {e}", q.display()))
        };
        // the old log is streamed from its kept copy, never read whole (a 3D log is gigabytes)
        let old = if p.exists() {
            std::fs::rename(p, &old_path).map_err(|e| ctx(p, e))?;
            Some(std::io::BufReader::new(
                std::fs::File::open(&old_path).map_err(|e| ctx(&old_path, e))?,
            ))
        } else {
            None
        };
        let mut log = McapLog::create(p, guard)?;
        log.header(case, case_toml, sim)?;
        let topics: BTreeMap<&str, u16> = [
            ("/projectile", log.ch_projectile),
            ("/particles", log.ch_points),
            ("/plate", log.ch_scene),
            ("/log", log.ch_log),
            ("/energy", log.ch_energy),
            ("/band", log.ch_band),
        ]
        .into_iter()
        .collect();
        let mut copied = 0u64;
        if let Some(old) = old {
            // (a log cut short by a kill ends in an error: what came before it is kept)
            for m in mcap::io::MessageReader::new(old).map_while(Result::ok) {
                if copied == messages {
                    break;
                }
                let Some(&ch) = topics.get(m.channel.topic.as_str()) else {
                    continue;
                };
                log.w
                    .write_to_known_channel(
                        &mcap::records::MessageHeader {
                            channel_id: ch,
                            sequence: m.sequence,
                            log_time: m.log_time,
                            publish_time: m.publish_time,
                        },
                        &m.data,
                    )
                    .map_err(mcap_err)?;
                copied += 1;
            }
        }
        log.seq = copied as u32;
        let t = sim.time();
        let mut msg = format!(
            "resumed from the checkpoint at t = {:.3} us (step {})",
            t * 1e6,
            sim.steps()
        );
        if copied < messages {
            use std::fmt::Write as _;
            let _ = write!(
                msg,
                "; the log before it lost {} of its {messages} messages (the file was cut short)",
                messages - copied
            );
        }
        log.log(t, if copied < messages { 3 } else { 2 }, &msg)?;
        log.w.flush().map_err(mcap_err)?;
        let _ = std::fs::remove_file(&old_path);
        Ok(log)
    }

    /// Finish the current chunk and flush the file: every message so far is on disk. The
    /// number of messages written.
    pub fn flush(&mut self) -> std::io::Result<u64> {
        if !self.finished {
            self.w.flush().map_err(mcap_err)?;
        }
        Ok(self.seq as u64)
    }

    /// The metadata record and the case attachment.
    fn header(&mut self, case: &str, case_toml: &str, sim: &Sim<'_>) -> std::io::Result<()> {
        let sizes = sizes(sim);
        let spec = sim.scene().spec();
        let mut md = BTreeMap::new();
        md.insert(
            "program".to_string(),
            format!("shearband {}", env!("CARGO_PKG_VERSION")),
        );
        md.insert("case".to_string(), case.to_string());
        md.insert("dim".to_string(), spec.dim.to_string());
        md.insert("spacing_m".to_string(), spec.spacing.to_string());
        md.insert("particles".to_string(), sizes[0].to_string());
        md.insert("gauss_points".to_string(), sizes[1].to_string());
        md.insert("dt_s".to_string(), sim.dt().to_string());
        md.insert("end_time_s".to_string(), spec.end_time.to_string());
        md.insert(
            "log_time_scale".to_string(),
            "1 us of simulated time = 1 s of log time".to_string(),
        );
        self.w
            .write_metadata(&mcap::records::Metadata {
                name: "shearband.run".to_string(),
                metadata: md,
            })
            .map_err(mcap_err)?;
        self.w
            .attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: "case.toml".to_string(),
                media_type: "application/toml".to_string(),
                data: std::borrow::Cow::Borrowed(case_toml.as_bytes()),
            })
            .map_err(mcap_err)?;
        Ok(())
    }

    /// The static scene and the first log line.
    fn scene(&mut self, case: &str, sim: &Sim<'_>) -> std::io::Result<()> {
        let sizes = sizes(sim);
        let spec = sim.scene().spec();
        // Scene: plate outline, slots, impact segments, as line primitives (z = 0 plane).
        let (x0, y0) = (spec.origin[0], spec.origin[1]);
        let (x1, y1) = (x0 + spec.size[0], y0 + spec.size[1]);
        let pt = |x: f64, y: f64| json!({"x": x, "y": y, "z": 0.0});
        let line = |pts: Vec<serde_json::Value>, r: f64, g: f64, b: f64| json!({"type": 0, "pose": {"position": pt(0.0, 0.0), "orientation": {"x":0.0,"y":0.0,"z":0.0,"w":1.0}}, "thickness": 2.0, "scale_invariant": true, "points": pts, "color": {"r": r, "g": g, "b": b, "a": 1.0}, "colors": [], "indices": []});
        let mut lines = vec![line(
            vec![pt(x0, y0), pt(x1, y0), pt(x1, y1), pt(x0, y1), pt(x0, y0)],
            0.8,
            0.8,
            0.8,
        )];
        for s in &spec.slots {
            lines.push(line(
                vec![pt(s.a[0], s.a[1]), pt(s.b[0], s.b[1])],
                1.0,
                0.3,
                0.3,
            ));
        }
        for b in &spec.boundaries {
            if b.amplitude != 0.0 {
                let (lo, hi) = (b.range[0].max(y0), b.range[1].min(y1));
                lines.push(line(vec![pt(x0, lo), pt(x0, hi)], 0.2, 0.6, 1.0));
            }
        }
        let scene = json!({"deletions": [], "entities": [{"timestamp": stamp(0.0), "frame_id": "plate", "id": "plate", "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false, "metadata": [], "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": lines, "triangles": [], "texts": [], "models": []}]});
        self.put(self.ch_scene, 0.0, &scene)?;
        let msg = format!(
            "{case}: {} particles, {} Gauss points, dt = {:.3e} s",
            sizes[0],
            sizes[1],
            sim.dt()
        );
        self.log(0.0, 2, &msg)
    }

    /// A `foxglove.Log` line (level 2 info, 3 warning, 4 error).
    pub fn log(&mut self, t: f64, level: u8, msg: &str) -> std::io::Result<()> {
        let v = json!({"timestamp": stamp(t), "level": level, "message": msg, "name": "shearband", "file": "", "line": 0, "sim_time_s": t});
        self.put(self.ch_log, t, &v)
    }

    /// One output step.
    pub fn record(&mut self, r: &Record<'_, '_>, f: &ParticleFields) -> std::io::Result<()> {
        let t = r.sim.time();
        let n = f.dtemp.len();
        const STRIDE: usize = 32;
        let mut data = Vec::with_capacity(n * STRIDE);
        for i in 0..n {
            for d in 0..3 {
                data.extend_from_slice(&(f.pos[3 * i + d] as f32).to_le_bytes());
            }
            for v in [f.dtemp[i], f.ebar[i], f.rate[i], f.mises[i]] {
                data.extend_from_slice(&v.to_le_bytes());
            }
            data.push(f.state[i]);
            data.extend_from_slice(&[0, 0, 0]);
        }
        let field =
            |name: &str, offset: usize, ty: u8| json!({"name": name, "offset": offset, "type": ty});
        let pc = json!({
            "timestamp": stamp(t),
            "frame_id": "plate",
            "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
            "point_stride": STRIDE,
            "fields": [field("x", 0, 7), field("y", 4, 7), field("z", 8, 7), field("temperature_rise", 12, 7), field("eff_plastic_strain", 16, 7), field("strain_rate", 20, 7), field("von_mises", 24, 7), field("state", 28, 1)],
            "data": base64::engine::general_purpose::STANDARD.encode(&data),
        });
        self.put(self.ch_points, t, &pc)?;
        let e = r.energy;
        let bal = if e.external != 0.0 {
            e.balance() / e.external
        } else {
            0.0
        };
        let ev = json!({"sim_time_s": t, "kinetic_J": e.kinetic, "internal_J": e.internal, "dissipated_J": e.dissipated, "eroded_J": e.eroded, "external_J": e.external, "balance_rel": bal});
        self.put(self.ch_energy, t, &ev)?;
        let b = r.band;
        let bv = json!({"sim_time_s": t, "tip_m": [b.tip[0], b.tip[1]], "length_m": b.length, "speed_m_s": b.speed, "cells": b.cells, "peak_temperature_K": b.peak_temperature, "outcome": b.outcome.name()});
        self.put(self.ch_band, t, &bv)?;
        if let Some(c) = r.sim.projectile_state() {
            let pv = json!({"sim_time_s": t, "contact_force_N": c.force, "face_velocity_m_s": c.face_velocity, "rod_front_velocity_m_s": c.front_velocity, "in_contact": c.in_contact, "rod_energy_J": c.energy, "contact_work_J": c.work});
            self.put(self.ch_projectile, t, &pv)?;
        }
        for ev in r.events {
            let what = match ev.kind {
                shearband_core::EventKind::BandOnset => "band onset",
                shearband_core::EventKind::Cleavage => "cleavage (cell eroded)",
                shearband_core::EventKind::Softened => "band onset at full softening",
            };
            let msg = format!(
                "{what} at point {} ({:.3}, {:.3}, {:.3}) mm, t = {:.3} us",
                ev.point,
                ev.at[0] * 1e3,
                ev.at[1] * 1e3,
                ev.at[2] * 1e3,
                ev.time * 1e6
            );
            self.log(ev.time, 2, &msg)?;
        }
        Ok(())
    }

    /// Final log line and the summary index. Safe to call once.
    pub fn finish(&mut self, s: &Summary) -> std::io::Result<()> {
        if self.finished {
            return Ok(());
        }
        let (level, msg) = match &s.stop {
            Stop::Finished => (2, format!("finished: outcome {}", s.band.outcome.name())),
            Stop::Decided => (
                2,
                format!(
                    "stopped at t = {:.3} us: outcome {} decided",
                    s.time * 1e6,
                    s.band.outcome.name()
                ),
            ),
            Stop::Interrupted => (
                3,
                format!(
                    "interrupted at t = {:.3} us: outcome so far {}",
                    s.time * 1e6,
                    s.band.outcome.name()
                ),
            ),
            Stop::Failed(e) => (4, format!("stopped: {e}")),
            Stop::DiskFull => (
                4,
                format!("stopped at t = {:.3} us: the disk is full", s.time * 1e6),
            ),
        };
        self.log(s.time, level, &msg)?;
        self.finished = true;
        self.w.finish().map_err(mcap_err)?;
        Ok(())
    }
}

/// One message of a log, decoded: topic, sequence, log time (ns) and payload.
pub type Message = (String, u32, u64, Vec<u8>);

/// Every message of the log at `p`, in file order. Streamed, not read whole; a log cut short
/// ends at its last whole message.
pub fn messages(p: &Path) -> std::io::Result<Vec<Message>> {
    let f = std::io::BufReader::new(File::open(p)?);
    Ok(mcap::io::MessageReader::new(f)
        .map_while(Result::ok)
        .map(|m| {
            (
                m.channel.topic.clone(),
                m.sequence,
                m.log_time,
                m.data.into_owned(),
            )
        })
        .collect())
}

/// A human summary of a log written by [`McapLog`]: metadata, channels with message counts,
/// simulated duration, and the outcome from the last `/band` message.
pub fn info(p: &Path) -> Result<String, String> {
    use std::fmt::Write as _;
    let buf = std::fs::read(p).map_err(|e| e.to_string())?;
    let summary = mcap::Summary::read(&buf)
        .map_err(|e| format!("not a readable MCAP file: {e}"))?
        .ok_or("no summary section: the log was not finished")?;
    let mut out = String::new();
    let mut counts: BTreeMap<String, (u64, String)> = BTreeMap::new();
    let (mut t_end, mut outcome, mut length, mut log_lines) =
        (0.0f64, String::from("?"), 0.0f64, Vec::new());
    for m in mcap::MessageStream::new(&buf).map_err(|e| e.to_string())? {
        let m = m.map_err(|e| e.to_string())?;
        let e = counts.entry(m.channel.topic.clone()).or_insert((
            0,
            m.channel
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default(),
        ));
        e.0 += 1;
        if let Ok(v) = serde_json::from_slice::<serde_json::Value>(&m.data) {
            if let Some(t) = v.get("sim_time_s").and_then(|t| t.as_f64()) {
                t_end = t_end.max(t);
            }
            if m.channel.topic == "/band" {
                outcome = v["outcome"].as_str().unwrap_or("?").to_string();
                length = v["length_m"].as_f64().unwrap_or(0.0);
            }
            if m.channel.topic == "/log" {
                log_lines.push(v["message"].as_str().unwrap_or("").to_string());
            }
        }
    }
    for mi in &summary.metadata_indexes {
        let _ = writeln!(out, "metadata record: {}", mi.name);
    }
    // metadata content
    let mut reader = mcap::read::LinearReader::new(&buf).map_err(|e| e.to_string())?;
    for rec in reader.by_ref() {
        if let Ok(mcap::records::Record::Metadata(md)) = rec {
            for (k, v) in md.metadata {
                let _ = writeln!(out, "  {k}: {v}");
            }
        }
    }
    let _ = writeln!(
        out,
        "attachments: {}",
        summary
            .attachment_indexes
            .iter()
            .map(|a| a.name.clone())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(out, "channels:");
    for (topic, (n, schema)) in &counts {
        let _ = writeln!(out, "  {topic:<12} {schema:<22} {n} messages");
    }
    let _ = writeln!(
        out,
        "simulated time: {:.2} us (log time {:.2} s)",
        t_end * 1e6,
        t_end * 1e6
    );
    let _ = writeln!(
        out,
        "outcome: {outcome}, band length {:.2} mm",
        length * 1e3
    );
    if let Some(last) = log_lines.last() {
        let _ = writeln!(out, "last log line: {last}");
    }
    Ok(out)
}
