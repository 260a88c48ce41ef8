//! clarabel on a QP held in clarabel's own sparse form, its solver kept from one solve to the
//! next.
//!
//! clarabel solves `min ½ xᵀPx + qᵀx  s.t.  A x + s = b, s ∈ K` with `P` given by its upper
//! triangle in CSC form and `K` the zero cone on the first `m_eq` rows (`s = 0`: equalities)
//! times the nonnegative cone on the other `m_in` (`s = b - A x >= 0`: `A_in x <= b_in`). Its
//! dual `z` satisfies `Px + q + Aᵀz = 0`, the sign convention of this crate.
//!
//! Setting a clarabel solver up (the symbolic analysis and storage of its KKT matrix) costs
//! about as much as a few of its iterations, so a caller that solves a QP of the same shape
//! every control tick keeps it: clarabel's `update_P/q/A/b` overwrite values inside the
//! sparsity pattern the solver was set up with. [`ClarabelQp`] owns the data and the solver and
//! enforces that contract: values are written into a fixed pattern ([`ClarabelQp::set_p`],
//! [`ClarabelQp::set_a`]); a nonzero outside it is remembered and [`ClarabelQp::widen`] adds it
//! (the union of all entries seen) and drops the solver, which the next solve sets up anew.
//! A solve's status is read through [`QpStatus::from_clarabel`]; a failure that is not a proof
//! of infeasibility or unboundedness can be solved once more by a fresh solver with other
//! settings ([`ClarabelQp::with_retry`]), and any failure drops the kept solver (its internal
//! state may be poor).
//!
//! The IS-MPC solves its axis QPs this way when its active set does not reach their optimum;
//! the dense fallback of [`crate::Solver`] ([`crate::ClarabelSolver`]) converts its
//! [`crate::QpProblem`] into a [`ClarabelQp`] and solves it once.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::problem::shape_check;
use crate::{QpError, QpStatus};

/// What one [`ClarabelQp::solve`] gave.
#[derive(Debug, Clone, PartialEq)]
pub struct ClarabelOutcome {
    /// [`QpStatus::Solved`] (clarabel's `Solved` or `AlmostSolved` with a finite point) or the
    /// failure clarabel's status maps to ([`QpStatus::from_clarabel`]; a non-finite point is
    /// [`QpStatus::NumericalError`]).
    pub status: QpStatus,
    /// clarabel's own status of the solve that counted (the retry's when there was one);
    /// `NumericalError` when clarabel claimed a solution with non-finite entries.
    pub clarabel_status: SolverStatus,
    /// clarabel's iterations of that solve.
    pub iterations: u32,
    /// The point (`n` entries) when solved, empty otherwise.
    pub x: Vec<f64>,
    /// The point came from the retry with [`ClarabelQp::with_retry`]'s settings.
    pub retried: bool,
}

impl ClarabelOutcome {
    fn new(clarabel_status: SolverStatus, iterations: u32, x: Vec<f64>, retried: bool) -> ClarabelOutcome {
        let status = QpStatus::from_clarabel(clarabel_status);
        if !status.is_solved() {
            return ClarabelOutcome { status, clarabel_status, iterations, x: Vec::new(), retried };
        }
        if x.iter().any(|v| !v.is_finite()) {
            let clarabel_status = SolverStatus::NumericalError;
            return ClarabelOutcome {
                status: QpStatus::NumericalError,
                clarabel_status,
                iterations,
                x: Vec::new(),
                retried,
            };
        }
        ClarabelOutcome { status, clarabel_status, iterations, x, retried }
    }
}

/// A QP in clarabel's form (module docs) with `n` variables, `m_eq` equality and `m_in`
/// inequality rows, and the clarabel solver set up on it, kept between solves.
pub struct ClarabelQp {
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    n_eq: usize,
    settings: DefaultSettings<f64>,
    retry: Option<DefaultSettings<f64>>,
    reuse: bool,
    solver: Option<DefaultSolver<f64>>,
    /// Nonzeros written outside the patterns of `P` and `A` since [`ClarabelQp::clear_values`].
    missing: [Vec<(usize, usize)>; 2],
    rebuilds: usize,
    retries: usize,
}

impl std::fmt::Debug for ClarabelQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClarabelQp")
            .field("n", &self.n())
            .field("n_eq", &self.n_eq)
            .field("n_in", &self.n_in())
            .field("nnz_p", &self.p.nzval.len())
            .field("nnz_a", &self.a.nzval.len())
            .field("solver_kept", &self.solver.is_some())
            .field("rebuilds", &self.rebuilds)
            .field("retries", &self.retries)
            .finish()
    }
}

/// CSC pattern (zero values) of the `(row, col)` entries of an `m x n` matrix (duplicates merged;
/// every entry in range). The IS-MPC hands its pattern over once per ring offset, so most entries
/// are repeats: they are bucketed by column (a counting sort), each column's repeats dropped with
/// a per-row stamp and only its distinct rows sorted, `O(entries + m + n)` plus the sorts.
fn csc_pattern(m: usize, n: usize, ent: Vec<(usize, usize)>) -> CscMatrix<f64> {
    let mut start = vec![0usize; n + 1];
    for &(_, c) in &ent {
        start[c + 1] += 1;
    }
    for j in 0..n {
        start[j + 1] += start[j];
    }
    let mut fill = start.clone();
    let mut rows_by_col = vec![0usize; ent.len()];
    for &(r, c) in &ent {
        rows_by_col[fill[c]] = r;
        fill[c] += 1;
    }
    let mut stamp = vec![usize::MAX; m];
    let mut colptr = vec![0usize; n + 1];
    let mut rowval = Vec::with_capacity(ent.len().min(m.saturating_mul(n)));
    for c in 0..n {
        let first = rowval.len();
        for &r in &rows_by_col[start[c]..start[c + 1]] {
            if stamp[r] != c {
                stamp[r] = c;
                rowval.push(r);
            }
        }
        rowval[first..].sort_unstable();
        colptr[c + 1] = rowval.len();
    }
    let nnz = rowval.len();
    CscMatrix::new(m, n, colptr, rowval, vec![0.0; nnz])
}

/// `(row, col)` of every stored entry of `m`.
fn entries(m: &CscMatrix<f64>) -> impl Iterator<Item = (usize, usize)> + '_ {
    (0..m.n).flat_map(move |c| (m.colptr[c]..m.colptr[c + 1]).map(move |k| (m.rowval[k], c)))
}

/// Writes the nonzero `v` at `(r, c)` of `m`'s pattern; an entry outside it goes to `missing`.
fn put(m: &mut CscMatrix<f64>, r: usize, c: usize, v: f64, missing: &mut Vec<(usize, usize)>) {
    if v == 0.0 {
        return;
    }
    if c >= m.n {
        missing.push((r, c));
        return;
    }
    let (lo, hi) = (m.colptr[c], m.colptr[c + 1]);
    match m.rowval[lo..hi].binary_search(&r) {
        Ok(k) => m.nzval[lo + k] = v,
        Err(_) => missing.push((r, c)),
    }
}

/// The first of `ent` outside an `m x n` matrix, as an error naming `matrix`.
fn out_of_range(matrix: &'static str, m: usize, n: usize, ent: &[(usize, usize)]) -> Result<(), QpError> {
    match ent.iter().find(|&&(r, c)| r >= m || c >= n) {
        Some(&(row, col)) => Err(QpError::EntryOutOfRange { matrix, row, col, rows: m, cols: n }),
        None => Ok(()),
    }
}

fn setup_error(e: impl std::fmt::Display) -> QpError {
    QpError::Clarabel { reason: e.to_string() }
}

impl ClarabelQp {
    /// A QP with zero values on the given patterns: `p_pattern` the entries of the symmetric `P`
    /// (either triangle; stored in the upper one), `a_pattern` those of `A` (rows `0..m_eq` the
    /// equalities, `m_eq..m_eq + m_in` the inequalities), `q = b = 0`. The solver is set up at
    /// the first solve with `settings`, kept ([`ClarabelQp::with_reuse`]) and not retried
    /// ([`ClarabelQp::with_retry`]). [`QpError::EntryOutOfRange`] for an entry outside its matrix.
    pub fn new(
        n: usize,
        n_eq: usize,
        n_in: usize,
        p_pattern: Vec<(usize, usize)>,
        a_pattern: Vec<(usize, usize)>,
        settings: DefaultSettings<f64>,
    ) -> Result<ClarabelQp, QpError> {
        let m = n_eq + n_in;
        out_of_range("P", n, n, &p_pattern)?;
        out_of_range("A", m, n, &a_pattern)?;
        let p_pattern = p_pattern.into_iter().map(|(r, c)| (r.min(c), r.max(c))).collect();
        let (p, a) = (csc_pattern(n, n, p_pattern), csc_pattern(m, n, a_pattern));
        ClarabelQp::from_csc(p, vec![0.0; n], a, vec![0.0; m], n_eq, settings)
    }

    /// A QP from clarabel's data as is: `p` the upper triangle of `P` (`n x n`, `n = q.len()`),
    /// `a` (`b.len() x n`), the first `n_eq` rows equalities. [`QpError::DimensionMismatch`]
    /// when the sizes disagree. Settings, reuse and retry as in [`ClarabelQp::new`].
    pub fn from_csc(
        p: CscMatrix<f64>,
        q: Vec<f64>,
        a: CscMatrix<f64>,
        b: Vec<f64>,
        n_eq: usize,
        settings: DefaultSettings<f64>,
    ) -> Result<ClarabelQp, QpError> {
        let n = q.len();
        shape_check("P", (p.m, p.n), (n, n))?;
        shape_check("A", (a.m, a.n), (b.len(), n))?;
        if n_eq > b.len() {
            // Fewer rows than equalities.
            shape_check("b", (b.len(), 1), (n_eq, 1))?;
        }
        Ok(ClarabelQp {
            p,
            q,
            a,
            b,
            n_eq,
            settings,
            retry: None,
            reuse: true,
            solver: None,
            missing: [Vec::new(), Vec::new()],
            rebuilds: 0,
            retries: 0,
        })
    }

    /// A failed solve whose status does not prove the QP infeasible or unbounded
    /// ([`QpStatus::is_proven_unsolvable`]) is solved once more by a fresh solver with
    /// `settings` (e.g. equilibration and iterative refinement on when the tuned settings have
    /// them off); that solver is not kept.
    pub fn with_retry(mut self, settings: DefaultSettings<f64>) -> ClarabelQp {
        self.retry = Some(settings);
        self
    }

    /// `true` (default): keep the solver after a successful solve and update its data next
    /// time; `false`: set a new one up at every solve (then no slacks or multipliers are kept).
    pub fn with_reuse(mut self, reuse: bool) -> ClarabelQp {
        self.reuse = reuse;
        self
    }

    /// Variables.
    pub fn n(&self) -> usize {
        self.q.len()
    }

    /// Equality rows (the first rows of `A`).
    pub fn n_eq(&self) -> usize {
        self.n_eq
    }

    /// Inequality rows.
    pub fn n_in(&self) -> usize {
        self.b.len() - self.n_eq
    }

    /// Zeroes the values of `P` and `A` (their patterns stay) and forgets the entries
    /// written outside them: the start of writing a new QP of the same shape.
    pub fn clear_values(&mut self) {
        self.p.nzval.iter_mut().for_each(|v| *v = 0.0);
        self.a.nzval.iter_mut().for_each(|v| *v = 0.0);
        self.missing.iter_mut().for_each(Vec::clear);
    }

    /// Sets entry `(r, c)` (and `(c, r)`) of the symmetric `P` to `v`. A zero is not written; a
    /// nonzero outside the pattern is remembered for [`ClarabelQp::widen`].
    pub fn set_p(&mut self, r: usize, c: usize, v: f64) {
        put(&mut self.p, r.min(c), r.max(c), v, &mut self.missing[0]);
    }

    /// Sets entry `(r, c)` of `A` to `v`, as [`ClarabelQp::set_p`].
    pub fn set_a(&mut self, r: usize, c: usize, v: f64) {
        put(&mut self.a, r, c, v, &mut self.missing[1]);
    }

    /// `q`, to overwrite in place.
    pub fn q_mut(&mut self) -> &mut [f64] {
        &mut self.q
    }

    /// `b`, to overwrite in place.
    pub fn b_mut(&mut self) -> &mut [f64] {
        &mut self.b
    }

    /// When nonzeros were written outside the patterns since [`ClarabelQp::clear_values`]:
    /// adds them to the patterns (all values zeroed: write the QP again), drops the solver and
    /// returns `true`; else `false`. [`QpError::EntryOutOfRange`] (and no change) for an entry
    /// outside its matrix.
    pub fn widen(&mut self) -> Result<bool, QpError> {
        if self.missing.iter().all(Vec::is_empty) {
            return Ok(false);
        }
        let (n, m) = (self.n(), self.b.len());
        out_of_range("P", n, n, &self.missing[0])?;
        out_of_range("A", m, n, &self.missing[1])?;
        let [mp, ma] = std::mem::take(&mut self.missing);
        self.p = csc_pattern(n, n, entries(&self.p).chain(mp).collect());
        self.a = csc_pattern(m, n, entries(&self.a).chain(ma).collect());
        self.solver = None;
        self.rebuilds += 1;
        Ok(true)
    }

    /// Solves the QP with the kept solver (its data updated) or a new one. A failure drops the
    /// kept solver, and is retried once when [`ClarabelQp::with_retry`] asks for it; check
    /// [`ClarabelOutcome::status`]. `Err` only when clarabel refuses the data
    /// ([`QpError::Clarabel`]).
    pub fn solve(&mut self) -> Result<ClarabelOutcome, QpError> {
        let solver = match self.solver.take() {
            Some(mut s) => {
                s.update_P(&self.p).map_err(setup_error)?;
                s.update_q(&self.q).map_err(setup_error)?;
                s.update_A(&self.a).map_err(setup_error)?;
                s.update_b(&self.b).map_err(setup_error)?;
                s
            }
            None => self.new_solver(&self.settings)?,
        };
        let s = self.solver.insert(solver);
        s.solve();
        let (status, iterations) = (s.solution.status, s.solution.iterations);
        let first = QpStatus::from_clarabel(status);
        if first.is_solved() {
            let x = s.solution.x.clone();
            if !self.reuse {
                self.solver = None;
            }
            return Ok(ClarabelOutcome::new(status, iterations, x, false));
        }
        // A failed solve may leave the solver's internal state poor: set up afresh next time.
        self.solver = None;
        match &self.retry {
            Some(settings) if !first.is_proven_unsolvable() => {
                let mut s = self.new_solver(settings)?;
                s.solve();
                let out = ClarabelOutcome::new(s.solution.status, s.solution.iterations, s.solution.x, true);
                self.retries += usize::from(QpStatus::from_clarabel(s.solution.status).is_solved());
                Ok(out)
            }
            _ => Ok(ClarabelOutcome::new(status, iterations, Vec::new(), false)),
        }
    }

    fn new_solver(&self, settings: &DefaultSettings<f64>) -> Result<DefaultSolver<f64>, QpError> {
        let mut cones = Vec::with_capacity(2);
        if self.n_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(self.n_eq));
        }
        if self.n_in() > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(self.n_in()));
        }
        DefaultSolver::new(&self.p, &self.q, &self.a, &self.b, &cones, settings.clone()).map_err(setup_error)
    }

    /// clarabel's slacks `s = b - A x` (all rows, equalities first) of the last solve, when its
    /// solver was kept (a success with reuse on; not a retry's).
    pub fn slacks(&self) -> Option<&[f64]> {
        self.solver.as_ref().map(|s| s.solution.s.as_slice())
    }

    /// clarabel's multipliers `z` (all rows, `Px + q + Aᵀz = 0`) of the last solve, when kept
    /// (as [`ClarabelQp::slacks`]).
    pub fn multipliers(&self) -> Option<&[f64]> {
        self.solver.as_ref().map(|s| s.solution.z.as_slice())
    }

    /// Diagnostics: `(nnz of the KKT matrix, nnz of its LDL factor)` of the kept solver.
    pub fn kkt_nnz(&self) -> Option<(usize, usize)> {
        self.solver.as_ref().map(|s| (s.info.linsolver.nnzA, s.info.linsolver.nnzL))
    }

    /// Times [`ClarabelQp::widen`] widened the patterns (each drops the solver).
    pub fn rebuilds(&self) -> usize {
        self.rebuilds
    }

    /// Failed solves the retry solved.
    pub fn retries(&self) -> usize {
        self.retries
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bucketed pattern equals the plain one (sort by column then row, drop repeats) on
    /// entries with many repeats, empty columns and rows.
    #[test]
    fn the_pattern_of_repeated_entries_is_the_sorted_distinct_one() {
        let mut seed = 7u64;
        let mut next = |k: usize| {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 33) as usize) % k
        };
        for (m, n, len) in [(1, 1, 5), (7, 3, 40), (40, 25, 3000), (5, 9, 0)] {
            let ent: Vec<(usize, usize)> = (0..len).map(|_| (next(m), next(n))).collect();
            let mut want = ent.clone();
            want.sort_unstable_by_key(|&(r, c)| (c, r));
            want.dedup();
            let p = csc_pattern(m, n, ent);
            assert_eq!((p.m, p.n), (m, n));
            assert_eq!(entries(&p).collect::<Vec<_>>(), want, "{m} x {n}, {len} entries");
            assert_eq!(p.nzval.len(), want.len());
        }
    }
}
