//! The one entry point: warm-started active set, clarabel when it fails.

use std::time::Instant;

use clarabel::solver::DefaultSettings;

use crate::active_set::run;
use crate::fallback::{checked_solution, default_clarabel_settings, run_clarabel};
use crate::{
    ActiveSet, ActiveSetExit, ActiveSetSettings, Iterations, Method, QpError, QpProblem, QpResult, QpStatus, SolveInfo,
};

/// Settings of [`Solver`].
#[derive(Debug, Clone)]
pub struct SolverSettings {
    /// The active set's settings (see [`ActiveSetSettings`]).
    pub active_set: ActiveSetSettings,
    /// clarabel's settings for the fallback. Default: clarabel's defaults with
    /// `verbose = false` (`max_iter` 200, gap and feasibility tolerances `1e-8`).
    pub clarabel: DefaultSettings<f64>,
    /// After clarabel solved, restart the active set from the set clarabel's point holds
    /// (multiplier above slack) and return that exact, verified vertex of the working set when
    /// it gets there within [`ActiveSetSettings::max_iterations`]. Default `true`: the fallback
    /// then returns the same point (to rounding) the active set returns on the next steps, so
    /// a switch of method does not show as a jump in the controller's torques; `false`
    /// returns clarabel's interior point (accurate to its tolerances).
    pub polish: bool,
    /// Relative KKT tolerance clarabel's own point must pass when it is returned unpolished
    /// (scaled as in [`ActiveSetSettings`], for both the primal and the dual conditions). Default
    /// `1e-6`. A point failing it is not returned ([`QpStatus::NumericalError`]).
    pub fallback_tolerance: f64,
}

impl Default for SolverSettings {
    fn default() -> SolverSettings {
        SolverSettings {
            active_set: ActiveSetSettings::default(),
            clarabel: default_clarabel_settings(),
            polish: true,
            fallback_tolerance: 1e-6,
        }
    }
}

impl SolverSettings {
    /// Checks the active set's settings and `fallback_tolerance` (finite, in `(0, 1)`).
    pub fn validate(&self) -> Result<(), QpError> {
        self.active_set.validate()?;
        if !(self.fallback_tolerance > 0.0 && self.fallback_tolerance < 1.0) {
            return Err(QpError::InvalidSettings {
                name: "fallback_tolerance",
                value: self.fallback_tolerance,
                reason: "must be in (0, 1)",
            });
        }
        Ok(())
    }
}

/// How often each path ran since creation or [`Solver::reset_counters`]: instrumentation,
/// apart from the settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SolveCounters {
    /// Calls to [`Solver::solve`].
    pub solves: u64,
    /// Solves the active set finished alone ([`QpStatus::Solved`]).
    pub active_set_solved: u64,
    /// Solves of those that started from a non-empty warm-start set.
    pub warm_started: u64,
    /// clarabel runs (each active-set failure on valid data).
    pub clarabel_runs: u64,
    /// clarabel runs that ended [`QpStatus::SolvedByFallback`].
    pub clarabel_solved: u64,
    /// Of those, the ones the active set polished ([`Method::ClarabelPolished`]).
    pub polished: u64,
    /// Solves ending [`QpStatus::Infeasible`].
    pub infeasible: u64,
    /// Solves ending without a solution for any other reason (invalid data included).
    pub failed: u64,
    /// Active-set iterations, summed (polishes included).
    pub active_set_iterations: u64,
    /// clarabel iterations, summed.
    pub clarabel_iterations: u64,
}

/// The QP solver of the whole-body controller: the active set ([`crate::ActiveSetSolver`]'s
/// method) started from the last solve's working set; when it does not reach a verified
/// optimum (iteration limit, cycling, singular or inconsistent data, a failed KKT check, or a
/// suspected infeasibility) clarabel solves the QP, and the set clarabel's point holds becomes
/// the next warm start (after polishing, see [`SolverSettings::polish`]).
///
/// Infeasibility is only ever reported from clarabel's `PrimalInfeasible` /
/// `AlmostPrimalInfeasible`, so an active-set suspicion costs one clarabel run; unboundedness
/// from its `DualInfeasible` / `AlmostDualInfeasible`.
#[derive(Debug, Clone, Default)]
pub struct Solver {
    settings: SolverSettings,
    warm: Option<ActiveSet>,
    counters: SolveCounters,
}

impl Solver {
    /// A solver with validated `settings`, no warm start, zero counters.
    pub fn new(settings: SolverSettings) -> Result<Solver, QpError> {
        settings.validate()?;
        Ok(Solver { settings, warm: None, counters: SolveCounters::default() })
    }

    /// The settings.
    pub fn settings(&self) -> &SolverSettings {
        &self.settings
    }

    /// The counters.
    pub fn counters(&self) -> &SolveCounters {
        &self.counters
    }

    /// Zeroes the counters.
    pub fn reset_counters(&mut self) {
        self.counters = SolveCounters::default();
    }

    /// Starts the next solve from `set` (ignored, cold start, if the next problem has another
    /// number of inequality rows).
    pub fn warm_start(&mut self, set: &ActiveSet) {
        self.warm = Some(set.clone());
    }

    /// Starts the next solve cold.
    pub fn clear_warm_start(&mut self) {
        self.warm = None;
    }

    /// The set the next solve starts from: that of the last solve that ended with a solution
    /// (or the one given). Failed solves leave it unchanged.
    pub fn active_set(&self) -> Option<&ActiveSet> {
        self.warm.as_ref()
    }

    /// Validates and solves `problem`; check [`QpResult::status`].
    pub fn solve(&mut self, problem: &QpProblem) -> QpResult {
        let (res, clarabel_ran) = self.solve_inner(problem);
        let c = &mut self.counters;
        c.solves += 1;
        c.clarabel_runs += u64::from(clarabel_ran);
        c.warm_started += u64::from(res.info.warm_started);
        c.active_set_iterations += res.iterations.active_set as u64;
        c.clarabel_iterations += u64::from(res.iterations.clarabel);
        match res.status {
            QpStatus::Solved => c.active_set_solved += 1,
            QpStatus::SolvedByFallback => {
                c.clarabel_solved += 1;
                c.polished += u64::from(res.method == Method::ClarabelPolished);
            }
            QpStatus::Infeasible => c.infeasible += 1,
            _ => c.failed += 1,
        }
        if let Some(sol) = &res.solution {
            self.warm = Some(sol.active_set.clone());
        }
        res
    }

    /// The result, and whether clarabel ran.
    fn solve_inner(&mut self, problem: &QpProblem) -> (QpResult, bool) {
        let t0 = Instant::now();
        let mut info = SolveInfo::default();
        if let Err(e) = problem.validate() {
            info.active_set_exit = Some(ActiveSetExit::InvalidData);
            info.error = Some(e);
            info.total_time = t0.elapsed();
            return (QpResult::failed(QpStatus::InvalidData, info, Iterations::default()), false);
        }
        let s = &self.settings;
        let guess = self.warm.as_ref().filter(|g| g.n_in() == problem.n_in());
        let out = run(problem, guess, &s.active_set);
        info.warm_started = out.warm_started;
        info.active_set_exit = Some(out.exit);
        info.kkt = out.kkt;
        info.active_set_time = t0.elapsed();
        let mut iterations = Iterations { active_set: out.iterations, clarabel: 0 };
        if let Some(sol) = out.solution {
            info.total_time = t0.elapsed();
            let res =
                QpResult { status: QpStatus::Solved, solution: Some(sol), method: Method::ActiveSet, iterations, info };
            return (res, false);
        }
        // Fallback.
        let run_c = match run_clarabel(problem, &s.clarabel) {
            Ok(r) => r,
            Err(e) => {
                info.error = Some(e);
                info.total_time = t0.elapsed();
                return (QpResult::failed(QpStatus::NumericalError, info, iterations), true);
            }
        };
        info.clarabel_status = Some(run_c.status);
        info.clarabel_time = run_c.time;
        iterations.clarabel = run_c.iterations;
        let status = QpStatus::from_clarabel(run_c.status);
        if !status.is_solved() {
            // clarabel's verdict, not the active set's (e.g. its iteration limit when clarabel
            // finds the problem infeasible).
            info.kkt = None;
            info.total_time = t0.elapsed();
            return (QpResult::failed(status, info, iterations), true);
        }
        let set = run_c.active_set();
        if s.polish {
            let tp = Instant::now();
            let pol = run(problem, Some(&set), &s.active_set);
            info.active_set_time += tp.elapsed();
            iterations.active_set += pol.iterations;
            info.polish_exit = Some(pol.exit);
            if let Some(sol) = pol.solution {
                info.kkt = pol.kkt;
                info.total_time = t0.elapsed();
                let res = QpResult {
                    status: QpStatus::SolvedByFallback,
                    solution: Some(sol),
                    method: Method::ClarabelPolished,
                    iterations,
                    info,
                };
                return (res, true);
            }
        }
        let sol = checked_solution(problem, &run_c, s.fallback_tolerance, &mut info);
        info.total_time = t0.elapsed();
        let res = match sol {
            Some(sol) => QpResult {
                status: QpStatus::SolvedByFallback,
                solution: Some(sol),
                method: Method::Clarabel,
                iterations,
                info,
            },
            None => QpResult::failed(QpStatus::NumericalError, info, iterations),
        };
        (res, true)
    }
}
