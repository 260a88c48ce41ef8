//! The two small dense factorizations the active set needs, written out because each must
//! report rank the way the method uses it:
//!
//! - [`PivotedQr`]: Householder QR with column pivoting of `A_eqᵀ`, giving an orthonormal
//!   basis of the range of `A_eqᵀ` and of its complement (the null space `Z` of `A_eq`), and
//!   the numerical rank (redundant equality rows are detected, not factored).
//! - [`GrowingCholesky`]: a lower Cholesky factor `L Lᵀ = G` grown one row at a time, which
//!   refuses a row whose new pivot is below a threshold: for the Gram matrix of the held
//!   constraint normals this is the test "is the new normal linearly independent of the held
//!   ones"; for the reduced Hessian it is the positive-definiteness test.

use nalgebra::{DMatrix, DVector};

/// `M P = Q R` for an `n x k` matrix `M` (here `A_eqᵀ`, one column per equality row), `Q`
/// orthogonal `n x n` kept as its Householder reflectors (`Q = H₀ H₁ … H_{rank-1}`), `P` a
/// column permutation, `R` upper trapezoidal. Columns are pivoted by the largest remaining norm
/// relative to their original norm, so the rank test does not depend on how each equality row
/// is scaled.
#[derive(Debug, Clone)]
pub(crate) struct PivotedQr {
    n: usize,
    /// Reflector `j` is `I - beta_j v_j v_jᵀ` acting on rows `j..` (`v_j` has `n - j` entries).
    vs: Vec<Vec<f64>>,
    betas: Vec<f64>,
    /// `R₁₁`, the leading `rank x rank` upper-triangular block of `R`.
    pub(crate) r11: DMatrix<f64>,
    /// `perm[j]` is the column of `M` moved to position `j`.
    pub(crate) perm: Vec<usize>,
    /// Numerical rank: the columns `perm[..rank]` are independent, the rest dependent on them.
    pub(crate) rank: usize,
}

/// `aᵀb` with four partial sums (lets the compiler vectorize).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..4 {
            acc[i] += x[i] * y[i];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `x <- x - beta (vᵀx) v` on equal-length slices.
fn reflect(x: &mut [f64], v: &[f64], beta: f64) {
    let s = dot(x, v) * beta;
    x.iter_mut().zip(v).for_each(|(a, b)| *a -= s * b);
}

impl PivotedQr {
    /// Factors `m`; a column counts as dependent once its norm orthogonal to the columns
    /// already taken is at most `rel_tol` times its own norm (a zero column is dependent).
    pub(crate) fn new(m: &DMatrix<f64>, rel_tol: f64) -> PivotedQr {
        let (n, k) = m.shape();
        // Column-major storage: column c of `a` is a[c n .. (c + 1) n].
        let mut a: Vec<f64> = m.as_slice().to_vec();
        let mut perm: Vec<usize> = (0..k).collect();
        let norm2 = |col: &[f64]| dot(col, col);
        let mut orig: Vec<f64> = (0..k).map(|c| norm2(&a[c * n..(c + 1) * n]).sqrt()).collect();
        let (mut vs, mut betas) = (Vec::new(), Vec::new());
        for j in 0..n.min(k) {
            // Pivot: the largest remaining (rows j..) norm relative to the original norm.
            let mut best = (0.0, j);
            for c in j..k {
                if orig[c] > 0.0 {
                    let rem = norm2(&a[c * n + j..(c + 1) * n]).sqrt() / orig[c];
                    if rem > best.0 {
                        best = (rem, c);
                    }
                }
            }
            if best.0 <= rel_tol {
                break;
            }
            let c = best.1;
            if c != j {
                for i in 0..n {
                    a.swap(j * n + i, c * n + i);
                }
                perm.swap(j, c);
                orig.swap(j, c);
            }
            // Householder vector v = x - alpha e1, alpha = -sign(x0) |x| (no cancellation).
            let x = &a[j * n + j..(j + 1) * n];
            let xnorm = norm2(x).sqrt();
            let alpha = if x[0] >= 0.0 { -xnorm } else { xnorm };
            let mut v = x.to_vec();
            v[0] -= alpha;
            let vv = norm2(&v);
            let beta = if vv > 0.0 { 2.0 / vv } else { 0.0 };
            for col in j + 1..k {
                reflect(&mut a[col * n + j..(col + 1) * n], &v, beta);
            }
            a[j * n + j] = alpha;
            a[j * n + j + 1..(j + 1) * n].iter_mut().for_each(|t| *t = 0.0);
            vs.push(v);
            betas.push(beta);
        }
        let rank = vs.len();
        let r11 = DMatrix::from_fn(rank, rank, |r, c| if r <= c { a[c * n + r] } else { 0.0 });
        PivotedQr { n, vs, betas, r11, perm, rank }
    }

    /// `x <- Qᵀ x`.
    pub(crate) fn apply_qt(&self, x: &mut [f64]) {
        for (j, (v, &beta)) in self.vs.iter().zip(&self.betas).enumerate() {
            reflect(&mut x[j..], v, beta);
        }
    }

    /// `x <- Q x`.
    pub(crate) fn apply_q(&self, x: &mut [f64]) {
        for (j, (v, &beta)) in self.vs.iter().zip(&self.betas).enumerate().rev() {
            reflect(&mut x[j..], v, beta);
        }
    }

    /// `Q [c; 0]`, a combination of the first `rank` columns of `Q` (`c.len() == rank`).
    pub(crate) fn range_combination(&self, c: &[f64]) -> DVector<f64> {
        let mut x = DVector::zeros(self.n);
        x.as_mut_slice()[..self.rank].copy_from_slice(c);
        self.apply_q(x.as_mut_slice());
        x
    }

    /// The first `rank` entries of `Qᵀ x`.
    pub(crate) fn range_coordinates(&self, x: &DVector<f64>) -> DVector<f64> {
        let mut y = x.clone();
        self.apply_qt(y.as_mut_slice());
        y.rows(0, self.rank).into_owned()
    }

    /// The last `n - rank` columns of `Q`: an orthonormal basis of `null(Mᵀ)`.
    pub(crate) fn null_basis(&self) -> DMatrix<f64> {
        let nr = self.n - self.rank;
        let mut z = DMatrix::zeros(self.n, nr);
        for i in 0..nr {
            let mut col = z.column_mut(i);
            col[self.rank + i] = 1.0;
            self.apply_q(col.as_mut_slice());
        }
        z
    }
}

/// Lower-triangular `L` with `L Lᵀ = G` for a symmetric positive definite `G` built up one
/// row/column at a time (`G` itself is never stored). Capacity fixed at creation; rows stored
/// contiguously (row `i` at `l[i cap .. i cap + i + 1]`), so both triangular solves run along rows.
#[derive(Debug, Clone)]
pub(crate) struct GrowingCholesky {
    l: Vec<f64>,
    cap: usize,
    k: usize,
}

impl GrowingCholesky {
    /// An empty factor able to hold `cap` rows.
    pub(crate) fn new(cap: usize) -> GrowingCholesky {
        GrowingCholesky { l: vec![0.0; cap * cap], cap, k: 0 }
    }

    /// Rows held.
    pub(crate) fn len(&self) -> usize {
        self.k
    }

    /// Rows that fit.
    pub(crate) fn capacity(&self) -> usize {
        self.cap
    }

    /// Keeps the first `k` rows (the factor of a leading principal block is that block's
    /// factor, so nothing is recomputed).
    pub(crate) fn truncate(&mut self, k: usize) {
        self.k = self.k.min(k);
    }

    /// Row `i` of `L` up to the diagonal (`i + 1` entries).
    pub(crate) fn row(&self, i: usize) -> &[f64] {
        &self.l[i * self.cap..i * self.cap + i + 1]
    }

    /// `b <- L⁻¹ b` (`b.len() == len()`).
    pub(crate) fn forward(&self, b: &mut [f64]) {
        for i in 0..self.k {
            let row = self.row(i);
            b[i] = (b[i] - dot(&row[..i], &b[..i])) / row[i];
        }
    }

    /// `b <- L⁻ᵀ b` (`b.len() == len()`).
    pub(crate) fn backward(&self, b: &mut [f64]) {
        for i in (0..self.k).rev() {
            let row = self.row(i);
            b[i] /= row[i];
            let bi = b[i];
            b[..i].iter_mut().zip(&row[..i]).for_each(|(x, l)| *x -= l * bi);
        }
    }

    /// With `l = L⁻¹ c` for the new column's off-diagonal part `c` (as from [`Self::forward`])
    /// and its diagonal entry `diag`, the new pivot `diag - |l|²`: the squared norm of the new
    /// vector orthogonal to the span of the held ones (for a Gram matrix).
    pub(crate) fn pivot(l: &[f64], diag: f64) -> f64 {
        diag - dot(l, l)
    }

    /// Appends the row `[lᵀ, sqrt(pivot)]`; false (and nothing changed) when full or when
    /// `pivot <= min_pivot` (not positive definite / dependent) or not finite.
    pub(crate) fn push(&mut self, l: &[f64], pivot: f64, min_pivot: f64) -> bool {
        let k = self.k;
        if k == self.cap || !pivot.is_finite() || pivot <= min_pivot.max(0.0) {
            return false;
        }
        let row = &mut self.l[k * self.cap..k * self.cap + k + 1];
        row[..k].copy_from_slice(&l[..k]);
        row[k] = pivot.sqrt();
        self.k += 1;
        true
    }

    /// `L` as a dense `len x len` matrix.
    #[cfg(test)]
    pub(crate) fn factor(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.k, self.k, |r, c| if c <= r { self.row(r)[c] } else { 0.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qr_reconstructs_and_finds_rank() {
        // Third column = first + second: rank 2.
        let m = DMatrix::from_row_slice(4, 3, &[1.0, 2.0, 3.0, 0.0, 1.0, 1.0, 2.0, -1.0, 1.0, 1.0, 0.5, 1.5]);
        let qr = PivotedQr::new(&m, 1e-10);
        assert_eq!(qr.rank, 2);
        let mut q = DMatrix::identity(4, 4);
        for c in 0..4 {
            qr.apply_q(q.column_mut(c).as_mut_slice());
        }
        assert!((q.transpose() * &q - DMatrix::identity(4, 4)).abs().max() < 1e-14);
        for j in 0..qr.rank {
            let col = m.column(qr.perm[j]);
            let rebuilt = q.columns(0, qr.rank) * qr.r11.column(j);
            assert!((col - rebuilt).abs().max() < 1e-13);
        }
        // Null space of mᵀ.
        let z = qr.null_basis();
        assert!((&z - q.columns(2, 2)).abs().max() < 1e-15);
        assert!((m.transpose() * z).abs().max() < 1e-13);
        let x = DVector::from_vec(vec![1.0, -2.0, 0.5, 3.0]);
        let c = qr.range_coordinates(&x);
        assert!((c - q.columns(0, 2).tr_mul(&x)).abs().max() < 1e-14);
    }

    #[test]
    fn cholesky_grows_and_refuses_dependent_rows() {
        let g = DMatrix::from_row_slice(3, 3, &[4.0, 2.0, 2.0, 2.0, 3.0, 2.0, 2.0, 2.0, 2.0]);
        let mut c = GrowingCholesky::new(3);
        for j in 0..3 {
            let mut l: Vec<f64> = (0..j).map(|i| g[(i, j)]).collect();
            c.forward(&mut l);
            let p = GrowingCholesky::pivot(&l, g[(j, j)]);
            assert!(c.push(&l, p, 1e-12 * g[(j, j)]));
        }
        let l = c.factor();
        assert!((&l * l.transpose() - &g).abs().max() < 1e-14);
        let mut b = vec![1.0, 2.0, 3.0];
        c.forward(&mut b);
        c.backward(&mut b);
        let x = nalgebra::DVector::from_vec(b);
        assert!((&g * x - nalgebra::DVector::from_vec(vec![1.0, 2.0, 3.0])).abs().max() < 1e-13);
        // Gram matrix of (1,0), (0,1), (1,1): the third is dependent.
        let mut c = GrowingCholesky::new(3);
        assert!(c.push(&[], 1.0, 1e-12));
        let mut l = vec![0.0];
        c.forward(&mut l);
        assert!(c.push(&l, GrowingCholesky::pivot(&l, 1.0), 1e-12));
        let mut l = vec![1.0, 1.0];
        c.forward(&mut l);
        assert!(!c.push(&l, GrowingCholesky::pivot(&l, 2.0), 1e-12 * 2.0));
    }
}
