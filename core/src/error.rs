//! Typed errors of the core: building a solver and stepping it.

use crate::scene::SpecError;

/// A storage array that was too small.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Storage {
    /// The `f64` arena.
    F64Words,
    /// The `u32` arena.
    U32Words,
    /// Neighbour slot indices do not fit in `u32` (Gauss points × table width).
    SlotIndex,
}

/// Why a solver could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BuildError {
    /// The scene spec is invalid.
    Spec(SpecError),
    /// A caller-provided array is too small: which, how many words are needed and given.
    Capacity {
        /// The array.
        what: Storage,
        /// Words needed.
        needed: u64,
        /// Words provided.
        available: u64,
    },
    /// The reproducing-kernel moment matrix is singular at Gauss point `qp` (too few
    /// visible neighbours: the spacing is too coarse next to a cut or a corner).
    SingularMoment {
        /// Position of the point (m).
        at: [f64; 3],
    },
    /// The lumped mass of a particle is not positive.
    Mass {
        /// Particle index.
        particle: u32,
    },
    /// The constraint system of boundary group `group` cannot be solved: its in-group block
    /// is singular (boundary rows), or `C M⁻¹ Cᵀ` is not positive definite or exceeds its band
    /// (projection).
    Boundary {
        /// Group index in the spec.
        group: u32,
    },
    /// The projectile's contact face (boundary group `group`) shares particles with another
    /// group of the same velocity component.
    ContactCoupled {
        /// Group index in the spec.
        group: u32,
    },
    /// A distributed run asked for more parts than the scene has particle chunks (or for an
    /// invalid rank).
    Partition {
        /// Parts asked for.
        ranks: u32,
        /// Ownership blocks of the scene (the most parts it can be split into).
        chunks: u32,
    },
    /// The scratch given to [`crate::Plan::new_part`] is shorter than two words per site.
    Scratch {
        /// Words needed.
        needed: u64,
    },
}

impl core::fmt::Display for BuildError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            BuildError::Spec(e) => write!(f, "{e}"),
            BuildError::Capacity { what, needed, available } => {
                write!(f, "{what:?}: the scene needs {needed} words but {available} were provided")
            }
            BuildError::SingularMoment { at } => write!(
                f,
                "moment matrix singular at ({:.4e}, {:.4e}, {:.4e}) m: too few visible particles (refine the spacing)",
                at[0], at[1], at[2]
            ),
            BuildError::Mass { particle } => write!(f, "particle {particle}: lumped mass is not positive"),
            BuildError::Boundary { group } => {
                write!(f, "boundaries[{group}]: transformation matrix is singular")
            }
            BuildError::ContactCoupled { group } => write!(
                f,
                "boundaries[{group}]: the projectile's contact face shares particles with another boundary of the same component (make their ranges apart by two kernel supports)"
            ),
            BuildError::Partition { ranks, chunks } => write!(
                f,
                "cannot split the scene into {ranks} parts: a part owns whole blocks of {} particles and this scene has {chunks} blocks (use at most {chunks} parts)",
                crate::exec::PARTICLE_CHUNK
            ),
            BuildError::Scratch { needed } => {
                write!(f, "the partition scratch needs {needed} words")
            }
        }
    }
}

impl core::error::Error for BuildError {}

impl From<SpecError> for BuildError {
    fn from(e: SpecError) -> Self {
        BuildError::Spec(e)
    }
}

/// The quantity that went wrong in a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// A particle acceleration (force / mass) is not finite.
    Acceleration,
    /// A Gauss point's stress or state is not finite.
    Stress,
    /// `det F ≤ 0` at a Gauss point (material inverted).
    Jacobian,
    /// A particle velocity exceeds the bound (a sign of instability).
    Velocity,
    /// The energy balance `|K + W_int − W_ext| / max W_ext` exceeds its tolerance (the value);
    /// the index is the fastest particle.
    Energy,
    /// A Gauss point's temperature exceeds the limit (the value; see `sim::T_LIMIT`).
    Temperature,
    /// A boundary group's projection system `C M⁻¹ Cᵀ` could not be factored with the masses
    /// the host supplied (the index is the group; a split run factors it at its first step).
    Boundary,
}

/// Why a step stopped. The state is left as it was at the failing stage, so what was
/// already written stays valid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepError {
    /// Step number (the one being computed).
    pub step: u64,
    /// Simulated time at the start of that step (s).
    pub time: f64,
    /// What failed.
    pub quantity: Quantity,
    /// Particle or Gauss-point index (the group for [`Quantity::Boundary`]).
    pub index: u32,
    /// Reference position of that particle or point (m; zero for [`Quantity::Boundary`]).
    pub at: [f64; 3],
    /// The offending value.
    pub value: f64,
}

impl core::fmt::Display for StepError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let what = match self.quantity {
            Quantity::Acceleration => "non-finite acceleration at particle",
            Quantity::Stress => "non-finite stress at Gauss point",
            Quantity::Jacobian => "det F <= 0 (inverted material) at Gauss point",
            Quantity::Velocity => "runaway velocity (unstable) at particle",
            Quantity::Energy => "energy balance lost (unstable); fastest particle",
            Quantity::Temperature => "non-physical temperature (local runaway) at Gauss point",
            Quantity::Boundary => "singular boundary projection (check the masses) in group",
        };
        write!(
            f,
            "step {} (t = {:.4e} s): {} {} at ({:.4e}, {:.4e}, {:.4e}) m, value {:.4e}",
            self.step, self.time, what, self.index, self.at[0], self.at[1], self.at[2], self.value
        )
    }
}

impl core::error::Error for StepError {}
