//! Sparse building blocks of the integrator: matrix–vector products and a
//! symmetric positive definite factorisation of one span's effective matrix.

use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::Llt;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Side};

/// `y += alpha * A x` for a CSC matrix with full symmetric (or general) storage.
pub fn spmv_add(a: &SparseColMat<usize, f64>, x: &[f64], alpha: f64, y: &mut [f64]) {
    let a = a.as_ref();
    let rows = a.row_idx();
    let vals = a.val();
    for (j, &xj) in x.iter().enumerate() {
        if xj == 0.0 {
            continue;
        }
        let s = alpha * xj;
        for p in a.col_range(j) {
            y[rows[p]] += vals[p] * s;
        }
    }
}

/// `alpha A + beta B` of two matrices of the same shape.
pub fn linear_combination(
    alpha: f64,
    a: &SparseColMat<usize, f64>,
    beta: f64,
    b: &SparseColMat<usize, f64>,
) -> SparseColMat<usize, f64> {
    let mut triplets = Vec::with_capacity(a.compute_nnz() + b.compute_nnz());
    for (scale, m) in [(alpha, a), (beta, b)] {
        triplets.extend(
            m.triplet_iter()
                .map(|t| Triplet::new(t.row, t.col, scale * *t.val)),
        );
    }
    SparseColMat::try_new_from_triplets(a.nrows(), a.ncols(), &triplets)
        .expect("indices come from matrices of the same shape")
}

/// Sparse `L L^T` (AMD ordering) of a symmetric positive definite matrix.
pub struct SymmetricFactor {
    llt: Llt<usize, f64>,
    n: usize,
}

impl SymmetricFactor {
    /// Factors `a` (full symmetric storage; only its lower triangle is read).
    pub fn new(a: &SparseColMat<usize, f64>) -> Result<Self, String> {
        let llt = a.sp_cholesky(Side::Lower).map_err(|e| format!("{e:?}"))?;
        Ok(Self { llt, n: a.nrows() })
    }

    pub fn dim(&self) -> usize {
        self.n
    }

    /// Overwrites `b` with `A^-1 b`.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.n;
        self.llt
            .solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(b, n, 1));
    }

    /// Overwrites every column of `b` with `A^-1` of it.
    pub fn solve_columns_in_place(&self, b: MatMut<'_, f64>) {
        self.llt.solve_in_place_with_conj(Conj::No, b);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tridiagonal(n: usize) -> SparseColMat<usize, f64> {
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 4.0));
            if i + 1 < n {
                t.push(Triplet::new(i, i + 1, -1.0));
                t.push(Triplet::new(i + 1, i, -1.0));
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    #[test]
    fn spmv_matches_dense_product_and_factor_solves() {
        let a = tridiagonal(7);
        let x: Vec<f64> = (0..7).map(|i| (i as f64).sin() + 0.3).collect();
        let mut y = vec![0.0; 7];
        spmv_add(&a, &x, 2.0, &mut y);
        let dense = a.to_dense();
        for i in 0..7 {
            let expected: f64 = (0..7).map(|j| 2.0 * dense[(i, j)] * x[j]).sum();
            assert!((y[i] - expected).abs() < 1e-12);
        }
        let f = SymmetricFactor::new(&a).unwrap();
        let mut b = y.clone();
        f.solve_in_place(&mut b);
        for i in 0..7 {
            assert!((b[i] - 2.0 * x[i]).abs() < 1e-12);
        }
        let c = linear_combination(1.0, &a, -0.5, &a).to_dense();
        assert!((&c - &dense * 0.5).norm_max() < 1e-14);
    }
}
