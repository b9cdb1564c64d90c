//! What runs many cases or reads finished runs: velocity sweeps ([`sweep`]), the outcome
//! classifier of a kept run ([`classify`]), strain-rate profiles ([`profile`]), the
//! benchmarks ([`bench`](mod@bench)), the plane-wave analysis ([`analysis`]) and the reader of
//! a run's CSV files ([`table`]).

pub mod analysis;
pub mod bench;
pub mod classify;
pub mod profile;
pub mod sweep;
pub mod table;
