//! Checkpoint files: a run's state, written atomically into its directory, read back by
//! `shearband resume` to continue with the same bits as a run that never stopped.
//!
//! Layout (little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `SBCKPT\0\n` |
//! | 4 | host format ([`HOST_FORMAT`]) |
//! | 4 | core format ([`shearband_core::checkpoint::FORMAT`]) |
//! | 4 | digest scheme ([`shearband_core::digest::SCHEME`]) |
//! | 4 | part: the rank of a split run's part (0 for a single-process run) |
//! | 4 | parts: the split run's rank count (1 for a single-process run) |
//! | 8 | case hash: FNV-1a 64 of the case as `case.toml` text |
//! | 8 | payload length |
//! | 8 | payload checksum (FNV-1a 64 of its bytes) |
//! | … | payload: the run's identity and loop state (`HOST`, `OUTS`), the solver (`SIM1` …, see `shearband_core::sim`), the band tracker (`BAND`) |
//!
//! The file is written to `checkpoint.sbc.tmp`, synced, and renamed over `checkpoint.sbc`:
//! the previous checkpoint stays until the new one is complete.

use crate::outputs::state::OutputState;
use crate::records::FluidStats;
use shearband_core::checkpoint::{CheckpointError, Reader, Writer, FORMAT};
use shearband_core::digest::Fnv;
use shearband_core::{BandTracker, Sim};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The checkpoint's file name in a run directory.
pub const FILE: &str = "checkpoint.sbc";
/// Version of the host's sections and header.
pub const HOST_FORMAT: u32 = 1;
const MAGIC: &[u8; 8] = b"SBCKPT\0\n";
const HEADER: usize = 8 + 5 * 4 + 3 * 8;

/// FNV-1a 64 of `bytes` (the case hash and the payload checksum).
pub fn fnv(bytes: &[u8]) -> u64 {
    let mut h = Fnv::new();
    h.bytes(bytes);
    h.finish()
}

/// What identifies a run and how to start it again: the arguments of its `run` command,
/// the directory they were given in, and its case.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    /// The `run` command's arguments (after `run`).
    pub argv: Vec<String>,
    /// The working directory the run was started in (relative paths in `argv` are from it).
    pub cwd: PathBuf,
    /// FNV-1a 64 of the case's `case.toml` text.
    pub case_hash: u64,
}

/// The step loop's own state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoopState {
    /// Time of the next output step (s).
    pub next_out: f64,
    /// Worst |energy balance| / external work of the output steps so far.
    pub worst: f64,
    /// The band fluid's step ratios so far.
    pub fluid: FluidStats,
    /// Time of the next periodic checkpoint (s).
    pub next_checkpoint: f64,
    /// Set in the final checkpoint of a run that ended (kept by a sweep, so that a resumed
    /// sweep does not run it again).
    pub ended: Option<Ended>,
}

/// How a run whose final checkpoint this is ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ended {
    /// Stopped because the outcome was decided (else it ran to its end time).
    pub decided: bool,
    /// Its wall time stepping and setting up (s).
    pub wall: f64,
    /// Its set-up wall time (s).
    pub setup_wall: f64,
}

/// A checkpoint read back and checked (header, checksum); the solver and tracker sections
/// are read by [`Checkpoint::restore`].
pub struct Checkpoint {
    /// The run.
    pub ident: Ident,
    /// Which part of a split run wrote it (0: a single-process run).
    pub part: u32,
    /// How many parts the run was split into (1: a single-process run).
    pub parts: u32,
    /// The step loop's state.
    pub looped: LoopState,
    /// The outputs' state.
    pub outputs: OutputState,
    /// The solver's digest when it was written (checked after the restore).
    pub digest: (u64, u64),
    /// Simulated time and step of the solver.
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Set by `resume --time-stepping single` before the restore: a multi-rate checkpoint
    /// restored into a single-rate solver ([`shearband_core::Sim::restore_state`]) gets the
    /// accelerations of single-rate impulses, so its digest is not the saved one (the
    /// file's checksum still vouches for the bytes).
    pub switch_stepping: bool,
    payload: Vec<u8>,
    core_at: usize,
}

fn put_series(w: &mut Writer<'_>, v: &[[f64; 4]]) {
    w.put(&(v.len() as u64));
    for x in v {
        w.put(x);
    }
}

fn get_series(r: &mut Reader<'_>) -> Result<Vec<[f64; 4]>, CheckpointError> {
    let n: u64 = r.get()?;
    if n > r.remaining() as u64 / 32 {
        return r.bad();
    }
    (0..n).map(|_| r.get()).collect()
}

fn get_str(r: &mut Reader<'_>, tag: &[u8; 4]) -> Result<String, CheckpointError> {
    let b = r.bytes_section(tag)?;
    String::from_utf8(b.to_vec()).map_err(|_| CheckpointError::Value { section: *tag })
}

/// Encode the payload.
fn payload(
    ident: &Ident,
    looped: &LoopState,
    outs: &OutputState,
    sim: &Sim<'_>,
    tracker: &BandTracker,
) -> Vec<u8> {
    let mut buf = Vec::new();
    let mut sink = |b: &[u8]| buf.extend_from_slice(b);
    let mut w = Writer::new(&mut sink);
    w.section(b"HOST");
    w.put(&(ident.argv.len() as u32));
    for a in &ident.argv {
        w.bytes_section(b"ARG ", a.as_bytes());
    }
    w.bytes_section(b"CWD ", ident.cwd.to_string_lossy().as_bytes());
    let (n, d) = sim.digest();
    w.put(&n);
    w.put(&d);
    w.put(&sim.time());
    w.put(&sim.steps());
    w.put(&looped.next_out);
    w.put(&looped.worst);
    w.put(&looped.fluid.peak_ratio);
    w.put(&looped.fluid.capped_updates);
    w.put(&looped.next_checkpoint);
    w.put(&looped.ended.is_some());
    if let Some(e) = looped.ended {
        w.put(&e.decided);
        w.put(&e.wall);
        w.put(&e.setup_wall);
    }
    w.section(b"OUTS");
    for l in outs.csv_len {
        w.put(&l);
    }
    w.put(&(outs.snapshots.len() as u32));
    for (t, name) in &outs.snapshots {
        w.put(t);
        w.bytes_section(b"SNAP", name.as_bytes());
    }
    w.put(&outs.next_vtu);
    put_series(&mut w, &outs.series);
    put_series(&mut w, &outs.layer_series.0);
    put_series(&mut w, &outs.layer_series.1);
    w.put(&outs.mcap_messages);
    sim.save_state(&mut w);
    tracker.save_state(&mut w);
    buf
}

/// Write the checkpoint of a run (part `part` of `parts`; 0 of 1 for a single-process run)
/// into `dir` atomically: its size in bytes and the time it took (s).
#[allow(clippy::too_many_arguments)]
pub fn write(
    dir: &Path,
    (part, parts): (u32, u32),
    ident: &Ident,
    looped: &LoopState,
    outs: &OutputState,
    sim: &Sim<'_>,
    tracker: &BandTracker,
) -> std::io::Result<(u64, f64)> {
    let t0 = Instant::now();
    let body = payload(ident, looped, outs, sim, tracker);
    let mut head = Vec::with_capacity(HEADER);
    head.extend_from_slice(MAGIC);
    for v in [
        HOST_FORMAT,
        FORMAT,
        shearband_core::digest::SCHEME,
        part,
        parts,
    ] {
        head.extend_from_slice(&v.to_le_bytes());
    }
    for v in [ident.case_hash, body.len() as u64, fnv(&body)] {
        head.extend_from_slice(&v.to_le_bytes());
    }
    let tmp = dir.join(format!("{}.tmp", file_name(part)));
    let ctx = |e: std::io::Error| std::io::Error::new(e.kind(), format!("{}: {e}", tmp.display()));
    {
        let mut f = std::fs::File::create(&tmp).map_err(ctx)?;
        f.write_all(&head).map_err(ctx)?;
        f.write_all(&body).map_err(ctx)?;
        f.sync_all().map_err(ctx)?;
    }
    if parts == 1 {
        std::fs::rename(&tmp, dir.join(file_name(part))).map_err(ctx)?;
    }
    Ok(((head.len() + body.len()) as u64, t0.elapsed().as_secs_f64()))
}

/// The file a split run's part keeps its previous checkpoint in while a new set is put in
/// place ([`commit`]).
pub fn previous_name(part: u32) -> String {
    format!("{}.prev", file_name(part))
}

/// Put a split run's new checkpoint of `part` in place, once every part has written its own
/// ([`write`](fn@write) leaves a part's as `<name>.tmp` when there are several): the current
/// one is kept as the previous one (a second name for the same file), then the new one
/// replaces the current one in one rename, so a current one exists at every moment. A kill
/// between two parts' commits leaves every part with the older step as its current or its
/// previous checkpoint, which is what [`choose_set`] resumes from. [`drop_previous`] removes
/// the previous one once every part has committed.
pub fn commit(dir: &Path, part: u32) -> std::io::Result<()> {
    let (cur, tmp, prev) = (
        dir.join(file_name(part)),
        dir.join(format!("{}.tmp", file_name(part))),
        dir.join(previous_name(part)),
    );
    let ctx = |p: &Path, e: std::io::Error| {
        std::io::Error::new(e.kind(), format!("{}: {e}", p.display()))
    };
    if cur.exists() {
        // (a previous one left by an earlier kill is older than the current one)
        let _ = std::fs::remove_file(&prev);
        std::fs::hard_link(&cur, &prev)
            .or_else(|_| std::fs::copy(&cur, &prev).map(|_| ()))
            .map_err(|e| ctx(&prev, e))?;
    }
    std::fs::rename(&tmp, &cur).map_err(|e| ctx(&tmp, e))
}

/// Remove `part`'s previous checkpoint (every part has committed its new one).
pub fn drop_previous(dir: &Path, part: u32) {
    let _ = std::fs::remove_file(dir.join(previous_name(part)));
}

/// The newest step every part of a split run can resume from: each part offers the steps of
/// its current and previous checkpoints (`offers[k]`, `None` for one it does not have); the
/// newest step all offer, and for each part whether that is its previous one.
pub fn choose_set(offers: &[[Option<u64>; 2]]) -> Option<(u64, Vec<bool>)> {
    let mut steps: Vec<u64> = offers.iter().flatten().flatten().copied().collect();
    steps.sort_unstable();
    steps.dedup();
    let s = steps
        .into_iter()
        .rev()
        .find(|s| offers.iter().all(|o| o.contains(&Some(*s))))?;
    Some((s, offers.iter().map(|o| o[0] != Some(s)).collect()))
}

/// The checkpoint file of part `part` (`checkpoint.sbc`, or `checkpoint_rK.sbc` for the
/// parts of a split run).
pub fn file_name(part: u32) -> String {
    if part == 0 {
        FILE.to_string()
    } else {
        format!("checkpoint_r{part}.sbc")
    }
}

/// Read and check the checkpoint at `p`: the header, the formats and the checksum, then the
/// host's sections. The message says what is wrong and which file.
pub fn read(p: &Path) -> Result<Checkpoint, String> {
    let shown = p.display();
    let bytes = std::fs::read(p).map_err(|e| format!("{shown}: {e}"))?;
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err(format!("{shown}: not a shearband checkpoint"));
    }
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap_or_default());
    let u64_at = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().unwrap_or_default());
    let (host, core, scheme) = (u32_at(8), u32_at(12), u32_at(16));
    let (part, parts) = (u32_at(20), u32_at(24));
    if host != HOST_FORMAT || core != FORMAT || scheme != shearband_core::digest::SCHEME {
        return Err(format!(
            "{shown}: written in checkpoint format {host}.{core} with digest scheme {scheme}; this shearband reads format {HOST_FORMAT}.{FORMAT}, scheme {}",
            shearband_core::digest::SCHEME
        ));
    }
    let (case_hash, len, sum) = (u64_at(28), u64_at(36), u64_at(44));
    let payload = bytes[HEADER..].to_vec();
    if payload.len() as u64 != len {
        return Err(format!(
            "{shown}: truncated: {} payload bytes of {len}",
            payload.len()
        ));
    }
    if fnv(&payload) != sum {
        return Err(format!("{shown}: corrupted (the checksum does not match)"));
    }
    let bad = |e: CheckpointError| format!("{shown}: {e}");
    let mut r = Reader::new(&payload);
    r.section(b"HOST").map_err(bad)?;
    let n: u32 = r.get().map_err(bad)?;
    let mut argv = Vec::new();
    for _ in 0..n {
        argv.push(get_str(&mut r, b"ARG ").map_err(bad)?);
    }
    let cwd = PathBuf::from(get_str(&mut r, b"CWD ").map_err(bad)?);
    let head = (|| -> Result<_, CheckpointError> {
        let digest = (r.get()?, r.get()?);
        let (time, step) = (r.get()?, r.get()?);
        let looped = LoopState {
            next_out: r.get()?,
            worst: r.get()?,
            fluid: FluidStats {
                peak_ratio: r.get()?,
                capped_updates: r.get()?,
            },
            next_checkpoint: r.get()?,
            ended: if r.get::<bool>()? {
                Some(Ended {
                    decided: r.get()?,
                    wall: r.get()?,
                    setup_wall: r.get()?,
                })
            } else {
                None
            },
        };
        r.section(b"OUTS")?;
        let csv_len = [r.get()?, r.get()?, r.get()?];
        let ns: u32 = r.get()?;
        let mut snapshots = Vec::new();
        for _ in 0..ns {
            let t = r.get()?;
            snapshots.push((t, get_str(&mut r, b"SNAP")?));
        }
        let outputs = OutputState {
            csv_len,
            snapshots,
            next_vtu: r.get()?,
            series: get_series(&mut r)?,
            layer_series: (get_series(&mut r)?, get_series(&mut r)?),
            mcap_messages: r.get()?,
        };
        Ok((digest, time, step, looped, outputs))
    })()
    .map_err(bad)?;
    let (digest, time, step, looped, outputs) = head;
    let core_at = payload.len() - r.remaining();
    Ok(Checkpoint {
        ident: Ident {
            argv,
            cwd,
            case_hash,
        },
        part,
        parts,
        looped,
        outputs,
        digest,
        time,
        step,
        switch_stepping: false,
        payload,
        core_at,
    })
}

impl Checkpoint {
    /// Read the solver's and the tracker's sections into `sim` and `tracker` (built from the
    /// same case), then check the solver's digest against the one saved with it.
    pub fn restore(&self, sim: &mut Sim<'_>, tracker: &mut BandTracker) -> Result<(), String> {
        let mut r = Reader::new(&self.payload[self.core_at..]);
        sim.restore_state(&mut r).map_err(|e| e.to_string())?;
        tracker.restore_state(&mut r).map_err(|e| e.to_string())?;
        if r.remaining() != 0 {
            return Err(format!(
                "{} bytes after the last section (another format)",
                r.remaining()
            ));
        }
        if !self.switch_stepping && sim.digest() != self.digest {
            return Err(
                "the restored state's digest differs from the one saved with it".to_string(),
            );
        }
        Ok(())
    }
}
