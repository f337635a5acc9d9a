//! Lowest natural frequencies of a span: the generalized symmetric
//! eigenproblem `K phi = omega^2 M phi` (MODEL.md, Damping).

use faer::sparse::SparseColMat;
use faer::{Mat, Side};

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EigenError {
    #[error("the {0} matrix is not positive definite")]
    NotPositiveDefinite(&'static str),
    #[error("asked for {asked} modes of a system with {dofs} DOFs")]
    TooFewDofs { asked: usize, dofs: usize },
    #[error("the eigensolver did not converge: {0}")]
    NoConvergence(String),
}

/// Largest system solved densely; larger ones go to the sparse path.
pub const DENSE_LIMIT: usize = 800;

/// The `count` lowest natural circular frequencies `omega` (rad/s), increasing.
pub fn lowest_circular_frequencies(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    count: usize,
) -> Result<Vec<f64>, EigenError> {
    let n = k.nrows();
    if count > n {
        return Err(EigenError::TooFewDofs {
            asked: count,
            dofs: n,
        });
    }
    dense_lowest(&k.to_dense(), &m.to_dense(), count)
}

/// Dense reduction `L^-1 K L^-T` with `M = L L^T`, then a symmetric eigensolve.
pub fn dense_lowest(k: &Mat<f64>, m: &Mat<f64>, count: usize) -> Result<Vec<f64>, EigenError> {
    let llt = m
        .llt(Side::Lower)
        .map_err(|_| EigenError::NotPositiveDefinite("mass"))?;
    let l = llt.L();
    let n = k.nrows();
    // X = L^-1 K, then A = L^-1 X^T (K symmetric, so A = L^-1 K L^-T).
    let mut x = k.to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), faer::Par::Seq);
    let mut a = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, a.as_mut(), faer::Par::Seq);
    let a = Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let eig = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| EigenError::NoConvergence(format!("{e:?}")))?;
    let s = eig.S();
    let mut values: Vec<f64> = (0..n).map(|i| s[i]).collect();
    values.sort_by(f64::total_cmp);
    if values[0] <= 0.0 {
        return Err(EigenError::NotPositiveDefinite("stiffness"));
    }
    Ok(values.into_iter().take(count).map(f64::sqrt).collect())
}
