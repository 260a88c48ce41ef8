//! The one error type of the crate.

use thiserror::Error;

use crate::QpStatus;

/// Everything the crate refuses: malformed problem data (dense [`crate::QpProblem`], bordered
/// [`crate::BorderedQp`] or sparse [`crate::ClarabelQp`]), dimension changes through the
/// `update_*` methods, bad settings, an out-of-range warm-start set, clarabel refusing its
/// setup, and (through [`crate::QpResult::into_solution`]) a solve that did not end solved.
///
/// Matrix names are the ones of the problem form `min ½ xᵀHx + gᵀx  s.t.  A_eq x = b_eq,
/// A_in x <= b_in`: `"H"`, `"g"`, `"A_eq"`, `"b_eq"`, `"A_in"`, `"b_in"`.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum QpError {
    /// A matrix or vector does not have the size the others imply (`n = g.len()` variables,
    /// `b_eq.len()` equality rows, `b_in.len()` inequality rows; vectors are `rows x 1`).
    #[error("{matrix} is {rows}x{cols}, expected {expected_rows}x{expected_cols}")]
    DimensionMismatch {
        /// Which matrix or vector.
        matrix: &'static str,
        /// Rows it should have.
        expected_rows: usize,
        /// Columns it should have.
        expected_cols: usize,
        /// Rows it has.
        rows: usize,
        /// Columns it has.
        cols: usize,
    },
    /// An `update_*` call would change the size of a matrix or vector; the problem is left
    /// unchanged. Build a new [`crate::QpProblem`] to change the problem's shape.
    #[error("update of {matrix} would change its size from {rows}x{cols} to {new_rows}x{new_cols}")]
    DimensionChanged {
        /// Which matrix or vector.
        matrix: &'static str,
        /// Its rows now.
        rows: usize,
        /// Its columns now.
        cols: usize,
        /// Rows of the data offered.
        new_rows: usize,
        /// Columns of the data offered.
        new_cols: usize,
    },
    /// An entry is NaN or infinite (infinite bounds are not supported: leave such a row out).
    #[error("{matrix}[{row}, {col}] = {value} is not finite")]
    NonFinite {
        /// Which matrix or vector.
        matrix: &'static str,
        /// Row of the first offending entry.
        row: usize,
        /// Column of the first offending entry (0 for vectors).
        col: usize,
        /// The entry.
        value: f64,
    },
    /// `H` differs from its transpose by more than [`crate::SYMMETRY_TOLERANCE`] times
    /// `max(1, max |H_ij|)` (only the symmetric part of `H` enters the objective; an
    /// asymmetric `H` is taken for a bug in the caller).
    #[error("H is not symmetric: H[{row}, {col}] = {value} but H[{col}, {row}] = {transposed}")]
    NotSymmetric {
        /// Row of the first offending pair.
        row: usize,
        /// Column of the first offending pair.
        col: usize,
        /// `H[row, col]`.
        value: f64,
        /// `H[col, row]`.
        transposed: f64,
    },
    /// A settings field is outside its domain.
    #[error("setting `{name}` = {value} is invalid: {reason}")]
    InvalidSettings {
        /// Field name, e.g. `"primal_tolerance"`.
        name: &'static str,
        /// The value given (integers converted).
        value: f64,
        /// What the field must satisfy.
        reason: &'static str,
    },
    /// An [`crate::ActiveSet`] names an inequality row that does not exist.
    #[error("active set names inequality row {row} but the problem has {rows} inequality rows")]
    ActiveSetOutOfRange {
        /// The offending row index.
        row: usize,
        /// Number of inequality rows.
        rows: usize,
    },
    /// An entry written into a [`crate::ClarabelQp`]'s pattern, or one of the patterns it is
    /// built from, lies outside its matrix (`"P"` is `n x n`, `"A"` is `(m_eq + m_in) x n`).
    #[error("entry ({row}, {col}) of {matrix} lies outside its {rows}x{cols} shape")]
    EntryOutOfRange {
        /// Which matrix.
        matrix: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// Rows of the matrix.
        rows: usize,
        /// Columns of the matrix.
        cols: usize,
    },
    /// clarabel refused to set up the problem (should not happen for validated data).
    #[error("clarabel setup failed: {reason}")]
    Clarabel {
        /// clarabel's message.
        reason: String,
    },
    /// The solve ended without a solution.
    #[error("QP not solved: status {status:?}")]
    NotSolved {
        /// The final status.
        status: QpStatus,
    },
}
