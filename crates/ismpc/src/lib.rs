//! Intrinsically stable MPC (IS-MPC, Scianca et al., IEEE T-RO 2020; seed report section 6)
//! of the "ideal biped" whose fictitious feet are the ZMP squares of a quadruped gait.
//!
//! LIP model `x'' = eta^2 (x - z) + d`, ZMP piecewise linear, decision variables the ZMP over
//! the control horizon and up to `F'` footsteps, solved every `dt` by `quadgait-qp` (its
//! bordered-tridiagonal active set from the last tick's set, clarabel when that fails); x and y
//! are independent (feet never rotate). See [`mpc`] for the QP and the discrete stability constraint.

mod config;
mod error;
pub mod lip;
pub mod mpc;
mod plan;

/// clarabel's solver status, as reported in [`MpcSolution::status`] and [`MpcError::Solver`].
pub use clarabel::solver::SolverStatus;
pub use config::{BipedLimits, MpcConfig, QpLayout, SolverOptions, Tail};
pub use error::MpcError;
pub use lip::{integrate, Lip, GRAVITY};
pub use mpc::{Mpc, MpcInput, MpcSolution, QpCounts};
pub use plan::{alpha, square_center, square_half, validate_plan, weight, FictitiousFoot};
