//! # shearband-core
//!
//! An explicit, total-Lagrangian reproducing-kernel particle method (RKPM) solver for
//! dynamic shear-band propagation and the failure-mode transition in impact-loaded,
//! pre-notched steel plates (Li, Liu, Rosakis, Belytschko & Hao, IJSS 2002), in 2D plane
//! strain and 3D.
//!
//! The crate is `#![no_std]` without `alloc`: the caller owns all storage. A case flows as
//!
//! 1. [`SceneSpec`] → [`Scene::new_checked`] (validation, every error names its field);
//! 2. [`Plan::new`] (how many words the scene needs, computed before anything is built);
//! 3. [`Sim::new`] (carves the caller's two arenas, builds neighbour tables, shape-function
//!    gradients, lumped masses and the boundary blocks once, in the reference configuration);
//! 4. [`Sim::step`] / [`Sim::step_with`] (central-difference steps; chunks run on any
//!    [`Executor`] with identical bits), scheduled by a [`Drive`]: the output steps, the
//!    checkpoints, the end and the stop when decided, the same for every front end.
//!
//! The modules come in two groups. **Physics**, what is computed: [`scene`] (the case and its
//! checks), [`rk`] (the reproducing kernel), [`material`] (the solid, the cleavage and the band
//! fluid), [`band`] (the band tracker and the outcome rules), [`projectile`], [`event`],
//! [`linalg`], [`sim`] (the solver and its step), [`material_point`] (one material point) and
//! [`presets`]. **Machinery**, how it is stored, scheduled, split, checked and kept: [`plan`]
//! and [`arena`] (storage), [`drive`] (the run's schedule), [`exec`] and [`load_balance`] (chunks
//! and their borders), [`part`] (split runs), [`checkpoint`], [`digest`], [`error`] and
//! [`prefetch`].
//!
//! Determinism rules (see `docs/determinism.md`): all transcendental math through `libm`,
//! no fused multiply-add, fixed summation order (each particle's terms in point order, whether
//! gathered or scattered by the one fusion group that owns the particle),
//! `u32` indices in stored state, no hash-map iteration.
#![no_std]
#![deny(unsafe_code)]
#![warn(missing_docs)]
// Index loops mirror the index notation of the equations; `!(a <= b)` is deliberate: it
// is true for NaN, which is how the checks catch non-finite values.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

// The modules in two groups. Physics: what is computed.
pub mod band;
pub mod event;
pub mod linalg;
pub mod material;
pub mod material_point;
pub mod presets;
pub mod projectile;
pub mod rk;
pub mod scene;
pub mod sim;

// Machinery: how it is stored, scheduled, split, checked and kept.
pub mod arena;
pub mod checkpoint;
pub mod digest;
pub mod drive;
pub mod error;
pub mod exec;
pub mod load_balance;
pub mod part;
pub mod plan;
pub mod prefetch;

pub use band::{BandTracker, Criterion, Outcome, TrackParams};
pub use checkpoint::CheckpointError;
pub use drive::{Cadence, Drive, Due};
pub use error::{BuildError, Quantity, StepError, Storage};
pub use event::{Event, EventKind};
pub use exec::{Executor, Serial};
pub use material::{Material, Model, Phase};
pub use part::{Part, Share};
pub use plan::Plan;
pub use projectile::{Projectile, Rod};
pub use rk::Basis;
pub use scene::{
    After, Boundary, Collocation, Disc, Enforcement, Face, KernelParams, Refine, Scene, SceneSpec,
    Shape, Slot, SpecError, TimeStepping,
};
pub use sim::{ContactState, Energy, PathCounts, Sim, NONLOCAL_SUMS};
