//! Where a run's outputs stood at a checkpoint, and how a resumed run's files are reopened
//! there. The checkpoint saves the state ([`crate::run::checkpoint`]); the outputs make and
//! read it.

use std::path::Path;

/// Where the outputs stood.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OutputState {
    /// Bytes of history.csv, events.csv and layers.csv written (0 when not written).
    pub csv_len: [u64; 3],
    /// Snapshots written: time and file name.
    pub snapshots: Vec<(f64, String)>,
    /// Time of the next snapshot (s).
    pub next_vtu: f64,
    /// `[t, band length, tip speed, peak T]` per output step.
    pub series: Vec<[f64; 4]>,
    /// 3D: the mid-plane and surface series of layers.csv.
    pub layer_series: (Vec<[f64; 4]>, Vec<[f64; 4]>),
    /// Messages in the MCAP log.
    pub mcap_messages: u64,
}

/// Open the output file `p` of a resumed run for appending, cut back to the `len` bytes it
/// had at the checkpoint (an error names the file, also when it is shorter than that: it was
/// changed since).
pub fn reopen_at(p: &Path, len: u64) -> std::io::Result<std::fs::File> {
    let ctx = |e: std::io::Error| std::io::Error::new(e.kind(), format!("{}: {e}", p.display()));
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .open(p)
        .map_err(ctx)?;
    let have = f.metadata().map_err(ctx)?.len();
    if have < len {
        return Err(ctx(std::io::Error::other(format!(
            "{have} bytes, shorter than the {len} written by the checkpoint (the file was changed)"
        ))));
    }
    f.set_len(len).map_err(ctx)?;
    std::io::Seek::seek(&mut f, std::io::SeekFrom::End(0)).map_err(ctx)?;
    Ok(f)
}
