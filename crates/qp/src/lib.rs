//! The small dense QP solver of the torque-level whole-body controller (WBC), called every
//! 1 ms physics step, with the discipline of the project's IS-MPC: warm-started active set on
//! the last solve's working set, clarabel when that fails, a typed status checked after every
//! solve.
//!
//! # Problem
//!
//! ```text
//! minimize    ½ xᵀ H x + gᵀ x
//! subject to  A_eq x  = b_eq
//!             A_in x <= b_in
//! ```
//!
//! dense and small (`n` up to about 60 variables, about 100 inequality and 30 equality rows),
//! `H` symmetric positive semidefinite ([`QpProblem`]). The active set needs `H` positive
//! definite on the null space of `A_eq` (the WBC's usual case: a regularized task cost under
//! the dynamics equalities); no regularization is added — a problem outside that class fails
//! the active set's factorization ([`ActiveSetExit::NotPositiveDefinite`]) and clarabel solves
//! it (an interior-point method, indifferent to a singular `H`).
//!
//! # Method
//!
//! Optimality (KKT) conditions, with `λ` the equality and `μ` the inequality multipliers:
//!
//! ```text
//! H x + g + A_eqᵀ λ + A_inᵀ μ = 0      (stationarity)
//! A_eq x = b_eq,  A_in x <= b_in       (primal feasibility)
//! μ >= 0                               (dual feasibility)
//! μ_i (b_in - A_in x)_i = 0            (complementarity)
//! ```
//!
//! For a guessed working set `W` of rows held with equality, the conditions become the linear
//! system
//!
//! ```text
//! [ H     A_eqᵀ  A_Wᵀ ] [ x   ]   [ -g   ]
//! [ A_eq  0      0    ] [ λ   ] = [ b_eq ]
//! [ A_W   0      0    ] [ μ_W ]   [ b_W  ]
//! ```
//!
//! and the guess is right when the solution satisfies the other rows and `μ_W >= 0`. The
//! [`ActiveSetSolver`] solves this system by a null-space reduction of the equalities and a
//! Cholesky factor of the held rows' Gram matrix that grows by one row per added row, adds the
//! most violated row and releases rows whose multiplier would turn negative (the dual method
//! of Goldfarb and Idnani, started from the last solve's set made dual feasible by dropping its
//! most negative multipliers), detects infeasibility by a checked Farkas certificate, guards
//! against cycling and bounds the iterations, and checks the final point against the KKT
//! conditions on the original data. The [`active_set`] module docs give the equations.
//!
//! # Warm start
//!
//! Consecutive control steps solve nearly the same QP; its optimal working set rarely changes
//! from one step to the next. Started on the last set, the active set usually needs one KKT
//! solve (the check that the guess holds) instead of one per active row.
//!
//! # Fallback
//!
//! [`Solver`] is the entry point: when the active set does not reach a verified optimum, it
//! hands the QP to clarabel (equalities as a zero cone, inequalities as a nonnegative cone, see
//! [`fallback`]), maps clarabel's status ([`QpStatus::Infeasible`] only ever from clarabel's
//! `PrimalInfeasible`/`AlmostPrimalInfeasible`), takes the rows whose multiplier exceeds
//! their slack as the next warm start, and by default polishes clarabel's point to the exact
//! optimum of that set. [`SolveCounters`] count both paths.
//!
//! ```
//! use nalgebra::{dmatrix, dvector};
//! use quadgait_qp::{QpProblem, QpStatus, Solver};
//!
//! // min (x0 - 1)² + (x1 - 2)²  s.t.  x0 + x1 = 1,  x1 <= 0.25
//! let p = QpProblem::unconstrained(dmatrix![2.0, 0.0; 0.0, 2.0], dvector![-2.0, -4.0])?
//!     .with_equalities(dmatrix![1.0, 1.0], dvector![1.0])?
//!     .with_inequalities(dmatrix![0.0, 1.0], dvector![0.25])?;
//! let mut solver = Solver::default();
//! let res = solver.solve(&p);
//! assert_eq!(res.status, QpStatus::Solved);
//! let x = res.x().expect("solved");
//! assert!((x[0] - 0.75).abs() < 1e-12 && (x[1] - 0.25).abs() < 1e-12);
//! assert_eq!(solver.active_set().map(|s| s.rows().to_vec()), Some(vec![0]));
//! # Ok::<(), quadgait_qp::QpError>(())
//! ```

#![warn(missing_docs)]

pub mod active_set;
pub mod bordered;
mod dense;
mod error;
pub mod fallback;
mod problem;
mod result;
mod solver;
pub mod sparse;

pub use active_set::{ActiveSet, ActiveSetSettings, ActiveSetSolver};
pub use bordered::{BorderedQp, BorderedRow, BorderedSet, BorderedSettings, BorderedSolution, HeldRow, Side};
pub use error::QpError;
pub use fallback::{default_clarabel_settings, ClarabelSolver};
pub use problem::{KktResiduals, QpProblem, SYMMETRY_TOLERANCE};
pub use result::{ActiveSetExit, Iterations, Method, QpResult, QpSolution, QpStatus, SolveInfo};
pub use solver::{SolveCounters, Solver, SolverSettings};
pub use sparse::{ClarabelOutcome, ClarabelQp};

/// clarabel's solver status, as reported in [`SolveInfo::clarabel_status`].
pub use clarabel::solver::SolverStatus;
