//! Sparse building blocks of the integrator: matrix–vector products and a
//! symmetric positive definite factorisation of one span's effective matrix.

use dyn_stack::{MemBuffer, MemStack};
use faer::perm::Perm;
use faer::sparse::linalg::cholesky::{
    LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par, Side};

/// `y += alpha * A x` for a *symmetric* CSC matrix in full storage: column `j`
/// is row `j`, so each entry of `y` is a gathered dot product (sequential
/// writes, no scatter).
pub fn symmetric_spmv_add(a: &SparseColMat<usize, f64>, x: &[f64], alpha: f64, y: &mut [f64]) {
    let a = a.as_ref();
    let rows = a.row_idx();
    let vals = a.val();
    for (j, yj) in y.iter_mut().enumerate() {
        let range = a.col_range(j);
        let dot: f64 = rows[range.clone()]
            .iter()
            .zip(&vals[range])
            .map(|(&i, &v)| v * x[i])
            .sum();
        *yj += alpha * dot;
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

/// Fill-reducing ordering of a sparse Cholesky factorisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ordering {
    /// Approximate minimum degree (faer's default).
    Amd,
    /// Reverse Cuthill–McKee: a banded numbering, which for the long, narrow
    /// grids of a bridge deck gives less fill than AMD (FAER-NOTES).
    ReverseCuthillMckee,
}

/// Sparse `L L^T` of a symmetric positive definite matrix, with the solve
/// workspace allocated once (FAER-NOTES, pitfall 7).
pub struct SymmetricFactor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    scratch: std::sync::Mutex<MemBuffer>,
    n: usize,
}

impl SymmetricFactor {
    /// Factors `a` (full symmetric storage; only its lower triangle is read).
    pub fn new(a: &SparseColMat<usize, f64>, ordering: Ordering) -> Result<Self, String> {
        let n = a.nrows();
        let permutation = match ordering {
            Ordering::Amd => None,
            Ordering::ReverseCuthillMckee => {
                let forward = reverse_cuthill_mckee(a);
                let mut inverse = vec![0; n];
                for (new, &old) in forward.iter().enumerate() {
                    inverse[old] = new;
                }
                Some(Perm::new_checked(
                    forward.into_boxed_slice(),
                    inverse.into_boxed_slice(),
                    n,
                ))
            }
        };
        let order = match &permutation {
            Some(p) => SymmetricOrdering::Custom(p.as_ref()),
            None => SymmetricOrdering::Amd,
        };
        let symbolic =
            factorize_symbolic_cholesky(a.symbolic(), Side::Lower, order, Default::default())
                .map_err(|e| format!("{e:?}"))?;
        let mut values = vec![0.0; symbolic.len_val()];
        let par = Par::Seq;
        let mut buffer =
            MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()));
        symbolic
            .factorize_numeric_llt(
                &mut values,
                a.as_ref(),
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut buffer),
                Default::default(),
            )
            .map_err(|e| format!("{e:?}"))?;
        let scratch = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
        Ok(Self {
            symbolic,
            values,
            scratch: std::sync::Mutex::new(scratch),
            n,
        })
    }

    /// Stored values of the factor (its memory is about 8 bytes each).
    pub fn len_values(&self) -> usize {
        self.values.len()
    }

    /// Overwrites `b` with `A^-1 b`.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.n;
        let mut scratch = self.scratch.lock().unwrap_or_else(|e| e.into_inner());
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(b, n, 1),
            Par::Seq,
            MemStack::new(&mut scratch),
        );
    }

    /// Overwrites every column of `b` with `A^-1` of it.
    pub fn solve_columns_in_place(&self, b: MatMut<'_, f64>) {
        let mut buffer = MemBuffer::new(
            self.symbolic
                .solve_in_place_scratch::<f64>(b.ncols(), Par::Seq),
        );
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            b,
            Par::Seq,
            MemStack::new(&mut buffer),
        );
    }
}

/// Reverse Cuthill–McKee numbering of the graph of a symmetric pattern:
/// breadth-first from a pseudo-peripheral node of each component, neighbours
/// by increasing degree, then reversed. Returns `forward[new] = old`.
pub fn reverse_cuthill_mckee(a: &SparseColMat<usize, f64>) -> Vec<usize> {
    let n = a.nrows();
    let a = a.as_ref();
    let rows = a.row_idx();
    let neighbours = |j: usize| {
        rows[a.col_range(j)]
            .iter()
            .copied()
            .filter(move |&i| i != j)
    };
    let degree: Vec<usize> = (0..n).map(|j| neighbours(j).count()).collect();
    let mut visited = vec![false; n];
    let mut order = Vec::with_capacity(n);
    // Breadth-first levels from `start`; returns the visit order.
    let bfs = |start: usize, visited: &mut [bool]| {
        let mut queue = std::collections::VecDeque::from([start]);
        let mut out = Vec::new();
        visited[start] = true;
        while let Some(j) = queue.pop_front() {
            out.push(j);
            let mut next: Vec<usize> = neighbours(j).filter(|&i| !visited[i]).collect();
            next.sort_by_key(|&i| degree[i]);
            for i in next {
                visited[i] = true;
                queue.push_back(i);
            }
        }
        out
    };
    while let Some(seed) = (0..n).filter(|&j| !visited[j]).min_by_key(|&j| degree[j]) {
        // Two sweeps towards the far end of the component find a peripheral start.
        let mut start = seed;
        for _ in 0..2 {
            let mut probe = visited.clone();
            start = *bfs(start, &mut probe)
                .last()
                .expect("the component holds its start");
        }
        order.extend(bfs(start, &mut visited));
    }
    order.reverse();
    order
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
        symmetric_spmv_add(&a, &x, 2.0, &mut y);
        let dense = a.to_dense();
        for i in 0..7 {
            let expected: f64 = (0..7).map(|j| 2.0 * dense[(i, j)] * x[j]).sum();
            assert!((y[i] - expected).abs() < 1e-12);
        }
        for ordering in [Ordering::Amd, Ordering::ReverseCuthillMckee] {
            let f = SymmetricFactor::new(&a, ordering).unwrap();
            let mut b = y.clone();
            f.solve_in_place(&mut b);
            for i in 0..7 {
                assert!((b[i] - 2.0 * x[i]).abs() < 1e-12, "{ordering:?}");
            }
        }
        let c = linear_combination(1.0, &a, -0.5, &a).to_dense();
        assert!((&c - &dense * 0.5).norm_max() < 1e-14);
    }
}
