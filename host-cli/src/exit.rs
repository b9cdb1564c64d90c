//! The exit codes of `shearband`, all in one place: the codes, the error that carries one
//! ([`Fail`]), the mapping from a run's ending and its errors to a code, and the stdout
//! macros that end the program when stdout has been closed.
//!
//! | code | meaning |
//! |---|---|
//! | 0 | done (also a run stopped early because its outcome was decided) |
//! | 1 | the run stopped on a numerical failure (outputs are complete up to it) |
//! | 2 | bad input (case file, option, unknown preset; clap's own usage errors too) |
//! | 3 | an output could not be written, or the disk filled up during the run (the log, histories and summary are still closed properly, from a reserve held for that) |
//! | 130 | interrupted by Ctrl-C or SIGTERM (outputs finished) |
//! | 141 | stdout was closed (e.g. by `\| head`), as a shell reports a process ended by SIGPIPE |

use shearband_cli::records::Stop;
use std::process::ExitCode;

/// How the program ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exit {
    /// 0: done.
    Done = 0,
    /// 1: a numerical failure.
    Numerical = 1,
    /// 2: bad input.
    BadInput = 2,
    /// 3: an output or disk failure.
    Output = 3,
    /// 130: interrupted.
    Interrupted = 130,
    /// 141: stdout closed.
    StdoutClosed = 141,
}

impl Exit {
    /// The process exit code.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The code of a run that ended with `stop`.
    pub fn of_stop(stop: &Stop) -> Exit {
        match stop {
            Stop::Finished | Stop::Decided => Exit::Done,
            Stop::Interrupted => Exit::Interrupted,
            Stop::Failed(_) => Exit::Numerical,
            Stop::DiskFull => Exit::Output,
        }
    }

    /// The code of an error returned by a run (`run::run`, `dist::run`): those that start
    /// with `invalid case` are bad input, every other (set-up, output) is an output failure.
    pub fn of_run_error(e: &str) -> Exit {
        if e.starts_with("invalid case") {
            Exit::BadInput
        } else {
            Exit::Output
        }
    }
}

impl From<Exit> for ExitCode {
    fn from(e: Exit) -> ExitCode {
        ExitCode::from(e.code())
    }
}

/// A user-facing error with its exit code (printed as `error: <message>`).
pub struct Fail {
    /// The exit code.
    pub exit: Exit,
    /// The message.
    pub msg: String,
}

impl Fail {
    /// Bad input (exit code 2).
    pub fn input(msg: impl Into<String>) -> Fail {
        Fail {
            exit: Exit::BadInput,
            msg: msg.into(),
        }
    }

    /// An output that could not be written (exit code 3).
    pub fn output(msg: impl Into<String>) -> Fail {
        Fail {
            exit: Exit::Output,
            msg: msg.into(),
        }
    }

    /// A numerical failure (exit code 1).
    pub fn numerical(msg: impl Into<String>) -> Fail {
        Fail {
            exit: Exit::Numerical,
            msg: msg.into(),
        }
    }

    /// An error returned by a run, with the code [`Exit::of_run_error`] gives it.
    pub fn run(msg: String) -> Fail {
        Fail {
            exit: Exit::of_run_error(&msg),
            msg,
        }
    }
}

/// `println!` that ends the program quietly (exit code 141, as a shell reports a process
/// ended by SIGPIPE) when stdout has been closed, e.g. by `| head`, instead of panicking.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if writeln!(std::io::stdout(), $($t)*).is_err() {
            std::process::exit($crate::exit::Exit::StdoutClosed.code().into());
        }
    }};
}

/// `print!` with the same handling as [`say!`].
macro_rules! say_raw {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if write!(std::io::stdout(), $($t)*).is_err() {
            std::process::exit($crate::exit::Exit::StdoutClosed.code().into());
        }
    }};
}
