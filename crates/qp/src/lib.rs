//! The project's QP solvers, with one discipline: a warm-started active set on the last
//! solve's working set, clarabel when that does not reach a verified optimum, a typed status
//! ([`QpStatus`]) checked after every solve. Two active sets, one per problem shape, share the
//! clarabel side ([`ClarabelQp`]: setup, reuse, retry, [`QpStatus::from_clarabel`]) and the
//! rule that reads a working set off clarabel's point (multiplier above slack,
//! [`ActiveSet::from_multipliers_and_slacks`]):
//!
//! - **Dense**: [`Solver`] on a [`QpProblem`] (general, `n` up to about 60 variables, about 100
//!   inequality and 30 equality rows): the dual active set of Goldfarb and Idnani
//!   ([`ActiveSetSolver`]), the clarabel fallback ([`ClarabelSolver`]) and the polish of its point
//!   built in. Used by the torque-level whole-body controller (`quadgait-control::wbc`) every
//!   1 ms physics step. The sections below are this solver's.
//! - **Bordered tridiagonal**: [`BorderedQp::solve`] on a [`BorderedQp`] (a long tridiagonal
//!   block with boxes, a few dense border variables with their own rows, one equality row;
//!   `O(n)` per step where a dense method is `O(n²)`): a primal-dual active set from a guessed
//!   [`BorderedSet`] with its sensitivity to the equality row's right-hand side ([`bordered`]).
//!   Used by the IS-MPC (`quadgait-ismpc`) for each axis's QP (160 ZMP offsets and 3 footsteps)
//!   every 10 ms tick; when it fails the IS-MPC solves its own sparse problem (one or both
//!   axes, in a ring order that keeps the sparsity pattern fixed as the horizon slides) with a
//!   [`ClarabelQp`] ([`sparse`]) and polishes from [`BorderedSet::from_multipliers_and_slacks`].
//!
//! # Problem (dense)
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
//! # Method (dense)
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
//! # Fallback (dense)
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
