//! The commands of `shearband`, one module each: its clap arguments (`Args`) and `exec`,
//! which does its work and returns its exit code (or the [`Fail`](crate::exit::Fail) that
//! ends it). Below, the helpers more than one command needs.

pub mod bands;
pub mod bench;
pub mod case;
pub mod check;
pub mod classify;
pub mod compare;
pub mod info;
pub mod layers;
pub mod point;
pub mod preset;
pub mod profile;
pub mod resume;
pub mod run;
pub mod summary;
pub mod sweep;

use shearband_cli::run::INTERRUPTED;

/// Stop cleanly on Ctrl-C (SIGINT) and SIGTERM: set [`INTERRUPTED`], which the step loops
/// read. ctrlc's handler also takes SIGHUP, which would end a run started under `nohup`
/// (which ignores SIGHUP so that closing the terminal does not end it) when the terminal
/// closes: an ignored SIGHUP is put back to ignored.
pub fn on_interrupt() {
    let nohup = sighup_ignored();
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst));
    if nohup {
        // SAFETY: `signal` with `SIG_IGN` installs no handler code; it only sets the
        // disposition of SIGHUP back to what it was when the process started.
        #[allow(unsafe_code)]
        unsafe {
            libc::signal(libc::SIGHUP, libc::SIG_IGN);
        }
    }
}

/// Whether SIGHUP is ignored, from the `SigIgn` mask in `/proc/self/status` (Linux; false
/// where it cannot be read).
fn sighup_ignored() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|t| {
            let l = t.lines().find(|l| l.starts_with("SigIgn:"))?;
            u64::from_str_radix(l.split_whitespace().nth(1)?, 16).ok()
        })
        .is_some_and(|mask| mask & (1 << (libc::SIGHUP - 1)) != 0)
}
