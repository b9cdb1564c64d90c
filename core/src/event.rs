//! Failure events, recorded in a fixed-capacity log that the caller drains.

/// What happened.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum EventKind {
    /// A Gauss point reached the critical strain and became band fluid.
    BandOnset = 1,
    /// A Gauss point reached the cleavage stress; its cell is eroded.
    Cleavage = 2,
    /// A solid Gauss point of the regularised band reached full thermal softening before its
    /// band test passed and became band fluid (`material::update_nonlocal`).
    Softened = 3,
}

impl EventKind {
    /// The kind of a stored or sent code (`kind as u32`), `None` for any other.
    pub const fn from_code(code: u32) -> Option<Self> {
        match code {
            1 => Some(Self::BandOnset),
            2 => Some(Self::Cleavage),
            3 => Some(Self::Softened),
            _ => None,
        }
    }
}

/// One state change of one Gauss point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    /// Simulated time at the end of the step (s).
    pub time: f64,
    /// Gauss point index.
    pub point: u32,
    /// Kind.
    pub kind: EventKind,
    /// Reference position of the point (m).
    pub at: [f64; 3],
}

/// Capacity of the solver's event log between drains.
pub const EVENT_LOG: usize = 1024;
/// Capacity of the per-chunk event buffer within one step.
pub const CHUNK_EVENTS: usize = 32;
