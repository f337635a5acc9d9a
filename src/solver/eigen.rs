//! Lowest natural frequencies of a span: the generalized symmetric
//! eigenproblem `K phi = omega^2 M phi` (MODEL.md, Damping).
//!
//! Small systems (`n <= DENSE_LIMIT`) are reduced densely; larger ones use
//! shift-invert Lanczos on the sparse Cholesky factor of `K` (FAER-NOTES:
//! a dense eigendecomposition at 27 x 65 takes 15–60 s).

use faer::linalg::matmul::matmul;
use faer::sparse::SparseColMat;
use faer::{Accum, Mat, MatMut, MatRef, Par, Side};

use super::linear::{ColumnSolve, Ordering, SymmetricFactor, symmetric_spmm};
use super::vector_state;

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

/// The lowest modes of `K phi = omega^2 M phi`, increasing: `omegas[i]`
/// (rad/s) and column `i` of `shapes`, `M`-normalised (`phi^T M phi = 1`).
#[derive(Debug, Clone)]
pub struct Modes {
    pub omegas: Vec<f64>,
    pub shapes: Mat<f64>,
}

/// The `count` lowest modes (see [`lowest_circular_frequencies`]).
pub fn lowest_modes(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    count: usize,
) -> Result<Modes, EigenError> {
    let n = k.nrows();
    if count > n {
        return Err(EigenError::TooFewDofs {
            asked: count,
            dofs: n,
        });
    }
    if n <= DENSE_LIMIT {
        dense_modes(&k.to_dense(), &m.to_dense(), count)
    } else {
        sparse_modes(k, m, count)
    }
}

/// [`lowest_modes`] by shift-invert Lanczos on `factor`, the factor of `K`
/// (any ordering), whatever the size (a block of a mirrored span may be
/// small where the span is not); `None`: [`lowest_modes`].
pub fn lowest_modes_factored(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    factor: Option<&dyn ColumnSolve>,
    count: usize,
) -> Result<Modes, EigenError> {
    match factor {
        Some(factor) => sparse_modes_factored(k, m, factor, Wanted { count, limit: None }),
        None => lowest_modes(k, m, count),
    }
}

/// The factor of `K` the sparse path uses when given none (a banded
/// ordering: less fill than AMD on a deck).
fn stiffness_factor(k: &SparseColMat<usize, f64>) -> Result<SymmetricFactor, EigenError> {
    SymmetricFactor::new(k, Ordering::Banded)
        .map_err(|_| EigenError::NotPositiveDefinite("stiffness"))
}

/// The `count` lowest natural circular frequencies `omega` (rad/s), increasing.
///
/// `k`, `m`: full symmetric storage (both triangles), `K` positive definite
/// (supports removed), `M` positive definite.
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
    Ok(lowest_modes(k, m, count)?.omegas)
}

/// Dense reduction `A = L^-1 M L^-T` with `K = L L^T`, then a symmetric
/// eigensolve: `A`'s largest eigenvalues are `1 / omega^2` of the lowest
/// modes, which a dense solver gets to full relative accuracy however
/// ill-conditioned `M` is (reducing with the Cholesky factor of `M` instead
/// lost the lowest plate modes of thin decks, whose tiny rotary inertia puts
/// `cond(M)` near 1e5).
pub fn dense_lowest(k: &Mat<f64>, m: &Mat<f64>, count: usize) -> Result<Vec<f64>, EigenError> {
    Ok(dense_modes(k, m, count)?.omegas)
}

/// [`dense_lowest`] with the mode shapes: an eigenvector `z` of `A` gives
/// `phi = L^-T z / sqrt(theta)`, `M`-normalised since `z^T A z = theta`.
pub fn dense_modes(k: &Mat<f64>, m: &Mat<f64>, count: usize) -> Result<Modes, EigenError> {
    dense_modes_wanted(k, m, Wanted { count, limit: None })
}

fn dense_modes_wanted(k: &Mat<f64>, m: &Mat<f64>, wanted: Wanted) -> Result<Modes, EigenError> {
    let n = k.nrows();
    if wanted.count > n {
        return Err(EigenError::TooFewDofs {
            asked: wanted.count,
            dofs: n,
        });
    }
    let llt = k
        .llt(Side::Lower)
        .map_err(|_| EigenError::NotPositiveDefinite("stiffness"))?;
    let l = llt.L();
    // X = L^-1 M, then A = L^-1 X^T (M symmetric, so A = L^-1 M L^-T).
    let mut x = m.to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), faer::Par::Seq);
    let mut a = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, a.as_mut(), faer::Par::Seq);
    let a = Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let eig = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| EigenError::NoConvergence(format!("{e:?}")))?;
    vector_state::clear();
    let s = eig.S();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&p, &q| s[q].total_cmp(&s[p]));
    let count = wanted.needed(
        order.iter().map(|&i| {
            if s[i] > 0.0 {
                1.0 / s[i].sqrt()
            } else {
                f64::INFINITY
            }
        }),
        n,
    );
    order.truncate(count);
    if order.iter().any(|&i| s[i] <= 0.0) {
        return Err(EigenError::NotPositiveDefinite("mass"));
    }
    let mut shapes = Mat::<f64>::from_fn(n, count, |r, c| eig.U()[(r, order[c])]);
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(
        l.transpose(),
        shapes.as_mut(),
        faer::Par::Seq,
    );
    vector_state::clear();
    for (c, &i) in order.iter().enumerate() {
        let scale = 1.0 / s[i].sqrt();
        for r in 0..n {
            shapes[(r, c)] *= scale;
        }
    }
    Ok(Modes {
        omegas: order.iter().map(|&i| 1.0 / s[i].sqrt()).collect(),
        shapes,
    })
}

/// Relative Ritz-value accuracy at which Lanczos stops: `|beta_j s_ji| <=
/// LANCZOS_TOLERANCE theta_i`.
const LANCZOS_TOLERANCE: f64 = 1e-12;

/// Largest accepted normwise backward error `||K phi - omega^2 M phi|| /
/// ((||K||_1 + omega^2 ||M||_1) ||phi||)` of a returned mode: a failed check
/// means a wrong answer, not a slow one. (The plain ratio `|| . || / ||K
/// phi||` reached 1e-5 for accurate modes of a b/h = 1300 plate, where
/// `cond(K)` is near 1e12, so it cannot tell wrong from ill-conditioned.)
const BACKWARD_ERROR_LIMIT: f64 = 1e-10;

/// Shift-invert block Lanczos for the `count` lowest modes (sparse path).
///
/// The operator `A = K^-1 M` is self-adjoint in the `M` inner product and
/// its largest eigenvalues `theta = 1 / omega^2` are the lowest modes, so
/// Lanczos converges to them first. `K = L L^T` by the sparse Cholesky of
/// `linear.rs` (a banded ordering: less fill than AMD on a deck); zero
/// shift, since `K` is positive definite once the supports are removed.
/// The basis grows by blocks of [`LANCZOS_BLOCK`] vectors (one solve with
/// several right-hand sides costs far less than as many single ones); the
/// projection of `A` on it is block tridiagonal. Every block is
/// re-orthogonalised twice against the whole basis in the `M` inner
/// product (block classical Gram–Schmidt as matrix products, each pass
/// followed by an orthonormalisation of the block from its Gram matrix:
/// cheap next to the solves for the Krylov sizes used here, and it
/// prevents ghost copies). The start block is a fixed smooth-plus-
/// oscillating set, so results are deterministic. Each returned mode is
/// checked by its backward error.
pub fn sparse_lowest(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    count: usize,
) -> Result<Vec<f64>, EigenError> {
    Ok(sparse_modes(k, m, count)?.omegas)
}

/// [`sparse_lowest`] with the mode shapes: the Ritz vectors, `M`-normalised
/// because the Lanczos basis is `M`-orthonormal and the tridiagonal's
/// eigenvectors are orthonormal.
pub fn sparse_modes(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    count: usize,
) -> Result<Modes, EigenError> {
    sparse_modes_wanted(k, m, Wanted { count, limit: None })
}

/// Extra modes above `limit` that must converge too, so that a mode just
/// below it that Lanczos finds late is not missed.
const MODES_PAST_LIMIT: usize = 2;

/// Which of the lowest modes a search needs: at least `count`, and with a
/// `limit` (rad/s) every mode up to it and [`MODES_PAST_LIMIT`] beyond.
#[derive(Debug, Clone, Copy)]
struct Wanted {
    count: usize,
    limit: Option<f64>,
}

impl Wanted {
    /// How many of the lowest modes are needed, given estimates of the
    /// circular frequencies (increasing), capped at the system size `n`.
    fn needed(&self, omegas: impl Iterator<Item = f64>, n: usize) -> usize {
        let past = match self.limit {
            Some(limit) => omegas.take_while(|&w| w <= limit).count() + MODES_PAST_LIMIT,
            None => 0,
        };
        self.count.max(past).min(n)
    }
}

/// The lowest `min_count` modes and every mode up to `max_omega` (rad/s),
/// with at least one mode above `max_omega` unless the system has no more
/// (so that a caller sees the limit was passed): one eigensolve, where
/// asking [`lowest_modes`] for more and more modes would repeat the work.
pub fn modes_through(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    min_count: usize,
    max_omega: f64,
) -> Result<Modes, EigenError> {
    let n = k.nrows();
    let wanted = Wanted {
        count: min_count,
        limit: Some(max_omega),
    };
    if n <= DENSE_LIMIT {
        dense_modes_wanted(&k.to_dense(), &m.to_dense(), wanted)
    } else {
        sparse_modes_wanted(k, m, wanted)
    }
}

/// [`modes_through`] by shift-invert Lanczos on `factor`, the factor of
/// `K` (any ordering), whatever the size; `None`: [`modes_through`].
pub fn modes_through_factored(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    factor: Option<&dyn ColumnSolve>,
    min_count: usize,
    max_omega: f64,
) -> Result<Modes, EigenError> {
    match factor {
        Some(factor) => {
            let wanted = Wanted {
                count: min_count,
                limit: Some(max_omega),
            };
            sparse_modes_factored(k, m, factor, wanted)
        }
        None => modes_through(k, m, min_count, max_omega),
    }
}

fn sparse_modes_wanted(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    wanted: Wanted,
) -> Result<Modes, EigenError> {
    if wanted.count > k.nrows() {
        return Err(EigenError::TooFewDofs {
            asked: wanted.count,
            dofs: k.nrows(),
        });
    }
    sparse_modes_factored(k, m, &stiffness_factor(k)?, wanted)
}

fn sparse_modes_factored(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    factor: &dyn ColumnSolve,
    wanted: Wanted,
) -> Result<Modes, EigenError> {
    let n = k.nrows();
    if wanted.count > n {
        return Err(EigenError::TooFewDofs {
            asked: wanted.count,
            dofs: n,
        });
    }
    if wanted.needed(std::iter::empty(), n) == 0 {
        return Ok(Modes {
            omegas: Vec::new(),
            shapes: Mat::zeros(n, 0),
        });
    }
    let width = LANCZOS_BLOCK.min(n);
    // The Lanczos basis Q and M Q, block after block, and the projection
    // T = (M Q)^T K^-1 M Q: block tridiagonal, `diagonal[j]` and
    // `below[j]` (block j + 1 against block j).
    let mut q = Mat::<f64>::zeros(n, 0);
    let mut mq = Mat::<f64>::zeros(n, 0);
    let mut starts = vec![0usize];
    let mut diagonal: Vec<Mat<f64>> = Vec::new();
    let mut below: Vec<Mat<f64>> = Vec::new();

    // A fixed smooth-plus-oscillating start block: deterministic results.
    let start = Mat::<f64>::from_fn(n, width, |i, c| {
        let c = c as f64;
        1.0 + 0.5 * ((0.7 + 0.31 * c) * i as f64 + 0.3 + 1.7 * c).sin()
    });
    let m_start = symmetric_spmm(m, start.as_ref());
    let first = m_orthonormalise(start, m_start, &q, &mq, None)?;
    if first.basis.ncols() == 0 {
        return Err(EigenError::NotPositiveDefinite("mass"));
    }
    append_columns(&mut q, first.basis.as_ref());
    append_columns(&mut mq, first.m_basis.as_ref());

    // The modes needed, as far as the Ritz values so far tell.
    let mut need = wanted.needed(std::iter::empty(), n);
    let (theta, s) = loop {
        let j = diagonal.len();
        let (from, to) = (starts[j], q.ncols());
        // W = K^-1 M Q_j.
        let mut w = mq.subcols(from, to - from).to_owned();
        factor.solve_columns_in_place(w.as_mut());
        let mut a = Mat::<f64>::zeros(to - from, to - from);
        matmul(
            a.as_mut(),
            Accum::Replace,
            mq.subcols(from, to - from).transpose(),
            w.as_ref(),
            1.0,
            Par::Seq,
        );
        vector_state::clear();
        let a = Mat::from_fn(a.nrows(), a.ncols(), |r, c| 0.5 * (a[(r, c)] + a[(c, r)]));
        let scale = a.norm_max();
        diagonal.push(a);
        // Classical Gram–Schmidt in the M inner product against the whole
        // basis, W -= Q (M Q)^T W; `m_orthonormalise` does the second pass.
        let _ = project_out(w.as_mut(), &q, &mq);
        let mw = symmetric_spmm(m, w.as_ref());
        let Orthonormalised {
            basis: next,
            m_basis: m_next,
            coefficients: b,
        } = m_orthonormalise(w, mw, &q, &mq, Some(scale))?;
        let dim = q.ncols();
        // An invariant subspace (or the whole space) makes the Ritz values exact.
        let invariant = next.ncols() == 0 || dim == n;
        // A block basis reaches a given polynomial degree `width` times
        // later than a single-vector one.
        let max_dim = n.min(width * (10 * need).max(100));
        let last = invariant || dim + next.ncols() > max_dim;
        if dim >= need {
            let t = block_tridiagonal(&starts, dim, &diagonal, &below);
            let (theta, s) = symmetric_eigen(t);
            // Ritz values increase with the index: the largest theta are last.
            let ritz_omegas = theta.iter().rev().map(|&t| {
                if t > 0.0 {
                    1.0 / t.sqrt()
                } else {
                    f64::INFINITY
                }
            });
            need = wanted.needed(ritz_omegas, n);
            // The residual of a Ritz pair (theta, Q y) is Q_next B y_last:
            // its M norm is |B y_last|.
            let converged = need <= dim
                && (invariant
                    || (0..need).all(|i| {
                        let idx = dim - 1 - i;
                        let residual = (0..b.nrows())
                            .map(|r| {
                                (0..b.ncols())
                                    .map(|c| b[(r, c)] * s[(from + c, idx)])
                                    .sum::<f64>()
                                    .powi(2)
                            })
                            .sum::<f64>()
                            .sqrt();
                        residual <= LANCZOS_TOLERANCE * theta[idx].abs()
                    }));
            if converged {
                break (theta, s);
            }
        }
        if last {
            return Err(EigenError::NoConvergence(format!(
                "Lanczos did not converge to {need} modes with a basis of {dim}"
            )));
        }
        below.push(b);
        append_columns(&mut q, next.as_ref());
        append_columns(&mut mq, m_next.as_ref());
        starts.push(dim);
    };
    let count = need;
    let (k_norm, m_norm) = (norm_1(k), norm_1(m));
    let dim = q.ncols();
    // Ritz vectors Q S of the `count` largest theta, largest first.
    let selected = Mat::<f64>::from_fn(dim, count, |r, i| s[(r, dim - 1 - i)]);
    let mut shapes = Mat::<f64>::zeros(n, count);
    matmul(
        shapes.as_mut(),
        Accum::Replace,
        q.as_ref(),
        selected.as_ref(),
        1.0,
        Par::Seq,
    );
    vector_state::clear();
    drop((q, mq));
    let kphi = symmetric_spmm(k, shapes.as_ref());
    let mphi = symmetric_spmm(m, shapes.as_ref());
    let mut omegas = Vec::with_capacity(count);
    for i in 0..count {
        let t = theta[dim - 1 - i];
        if t <= 0.0 {
            return Err(EigenError::NotPositiveDefinite("stiffness"));
        }
        let omega2 = 1.0 / t;
        let r2: f64 = (0..n)
            .map(|r| (kphi[(r, i)] - mphi[(r, i)] * omega2).powi(2))
            .sum();
        let residual = r2.sqrt() / ((k_norm + omega2 * m_norm) * shapes.col(i).norm_l2());
        if residual.is_nan() || residual > BACKWARD_ERROR_LIMIT {
            return Err(EigenError::NoConvergence(format!(
                "mode {i}: backward error {residual:e} with a Lanczos basis of {dim}"
            )));
        }
        omegas.push(omega2.sqrt());
    }
    Ok(Modes { omegas, shapes })
}

/// Vectors per block of the Lanczos basis. A solve with 4 right-hand sides
/// costs about 1.5 times one with a single one, so the basis costs fewer
/// solves though it needs more vectors (76 against 45 for the paper's
/// plate, 14 modes): the eigensolve about 20 % faster than one vector at a
/// time; 8 needs 120 vectors and is slower again, the re-orthogonalisation
/// growing with the basis.
const LANCZOS_BLOCK: usize = 4;

/// Relative size (of the projection's scale) below which a new direction
/// is taken as already in the basis (deflated).
const DEFLATION_TOLERANCE: f64 = 1e-14;

/// `W -= Q (M Q)^T W`: one pass of classical Gram–Schmidt in the `M` inner
/// product as two matrix products; returns the coefficients `(M Q)^T W`.
fn project_out(mut w: MatMut<'_, f64>, q: &Mat<f64>, mq: &Mat<f64>) -> Mat<f64> {
    let mut c = Mat::<f64>::zeros(q.ncols(), w.ncols());
    matmul(
        c.as_mut(),
        Accum::Replace,
        mq.transpose(),
        w.as_ref(),
        1.0,
        Par::Seq,
    );
    matmul(
        w.as_mut(),
        Accum::Add,
        q.as_ref(),
        c.as_ref(),
        -1.0,
        Par::Seq,
    );
    vector_state::clear();
    c
}

/// An `M`-orthonormal basis `V` (with `M V`) of the columns of `w`
/// (already orthogonal to `Q`), and `B` with `W = V B`: twice the
/// eigendecomposition of the `M` Gram matrix (the second pass, after one
/// more Gram–Schmidt pass against `Q`, restores the orthogonality the first
/// loses on small directions). Directions smaller than
/// [`DEFLATION_TOLERANCE`] `scale` (without one, than that of the largest
/// direction) are dropped: they are in `Q` already.
/// `M W` is carried along by linearity, not recomputed.
fn m_orthonormalise(
    mut w: Mat<f64>,
    mut mw: Mat<f64>,
    q: &Mat<f64>,
    mq: &Mat<f64>,
    scale: Option<f64>,
) -> Result<Orthonormalised, EigenError> {
    let mut b = Mat::<f64>::identity(w.ncols(), w.ncols());
    for pass in 0..2 {
        if w.ncols() == 0 {
            break;
        }
        if pass == 1 && q.ncols() > 0 {
            let c = project_out(w.as_mut(), q, mq);
            matmul(
                mw.as_mut(),
                Accum::Add,
                mq.as_ref(),
                c.as_ref(),
                -1.0,
                Par::Seq,
            );
        }
        let mut g = Mat::<f64>::zeros(w.ncols(), w.ncols());
        matmul(
            g.as_mut(),
            Accum::Replace,
            w.transpose(),
            mw.as_ref(),
            1.0,
            Par::Seq,
        );
        vector_state::clear();
        let g = nalgebra::DMatrix::<f64>::from_fn(g.nrows(), g.ncols(), |r, c| {
            0.5 * (g[(r, c)] + g[(c, r)])
        });
        if g.iter().any(|v| !v.is_finite()) {
            return Err(EigenError::NoConvergence(
                "a non-finite Lanczos vector".into(),
            ));
        }
        let eig = nalgebra::SymmetricEigen::new(g);
        let largest = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
        // The first pass measures against the projection's scale (without
        // one, the largest direction), the second against the unit length
        // the first gave.
        let reference = match (pass, scale) {
            (0, Some(scale)) => scale * scale,
            (0, None) => largest,
            _ => 1.0,
        };
        // A Gram matrix in the M inner product is positive semidefinite.
        if eig.eigenvalues.iter().any(|&l| l < -1e-8 * reference) {
            return Err(EigenError::NotPositiveDefinite("mass"));
        }
        let limit = if pass == 0 {
            DEFLATION_TOLERANCE.powi(2) * reference
        } else {
            0.5
        };
        let kept: Vec<usize> = (0..eig.eigenvalues.len())
            .filter(|&i| eig.eigenvalues[i] > limit)
            .collect();
        // V = W U L^-1/2 and B_pass = L^1/2 U^T over the kept directions.
        let to_basis = Mat::<f64>::from_fn(w.ncols(), kept.len(), |r, c| {
            eig.eigenvectors[(r, kept[c])] / eig.eigenvalues[kept[c]].sqrt()
        });
        let step = Mat::<f64>::from_fn(kept.len(), w.ncols(), |r, c| {
            eig.eigenvalues[kept[r]].sqrt() * eig.eigenvectors[(c, kept[r])]
        });
        w = &w * &to_basis;
        mw = &mw * &to_basis;
        b = &step * &b;
        vector_state::clear();
    }
    Ok(Orthonormalised {
        basis: w,
        m_basis: mw,
        coefficients: b,
    })
}

/// A block orthonormalised in the `M` inner product: `V`, `M V` and `B`
/// with `W = V B`.
struct Orthonormalised {
    basis: Mat<f64>,
    m_basis: Mat<f64>,
    coefficients: Mat<f64>,
}

/// Appends the columns of `x` to `a`, its capacity grown by doubling.
fn append_columns(a: &mut Mat<f64>, x: MatRef<'_, f64>) {
    let from = a.ncols();
    a.reserve(a.nrows(), (from + x.ncols()).next_power_of_two());
    a.resize_with(a.nrows(), from + x.ncols(), |_, _| 0.0);
    a.subcols_mut(from, x.ncols()).copy_from(x);
}

/// The dense projection of dimension `dim` from its blocks: block `j`
/// spans `starts[j]..starts[j + 1]` (the last up to `dim`).
fn block_tridiagonal(
    starts: &[usize],
    dim: usize,
    diagonal: &[Mat<f64>],
    below: &[Mat<f64>],
) -> nalgebra::DMatrix<f64> {
    let mut t = nalgebra::DMatrix::<f64>::zeros(dim, dim);
    for (j, a) in diagonal.iter().enumerate() {
        let s = starts[j];
        for r in 0..a.nrows() {
            for c in 0..a.ncols() {
                t[(s + r, s + c)] = a[(r, c)];
            }
        }
    }
    for (j, b) in below.iter().enumerate() {
        let (s, next) = (starts[j], starts[j + 1]);
        for r in 0..b.nrows() {
            for c in 0..b.ncols() {
                t[(next + r, s + c)] = b[(r, c)];
                t[(s + c, next + r)] = b[(r, c)];
            }
        }
    }
    t
}

/// Eigenvalues (increasing) and eigenvectors of a symmetric matrix.
fn symmetric_eigen(t: nalgebra::DMatrix<f64>) -> (Vec<f64>, nalgebra::DMatrix<f64>) {
    let n = t.nrows();
    let eig = nalgebra::SymmetricEigen::new(t);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let values = order.iter().map(|&i| eig.eigenvalues[i]).collect();
    let vectors = nalgebra::DMatrix::from_fn(n, n, |r, c| eig.eigenvectors[(r, order[c])]);
    (values, vectors)
}

/// Largest absolute column sum.
fn norm_1(a: &SparseColMat<usize, f64>) -> f64 {
    let col_ptr = a.symbolic().col_ptr();
    (0..a.ncols())
        .map(|j| {
            a.val()[col_ptr[j]..col_ptr[j + 1]]
                .iter()
                .map(|v| v.abs())
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;
    use rand::{Rng, SeedableRng};

    /// A banded random SPD pair: `K` diagonally dominant, `M` a positive
    /// diagonal plus a small symmetric coupling.
    fn random_pair(n: usize, seed: u64) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut kt = Vec::new();
        let mut mt = Vec::new();
        let mut kdiag = vec![0.0; n];
        for i in 0..n {
            for d in 1..=7usize {
                let j = i + d * d;
                if j < n {
                    let v: f64 = rng.random_range(-1.0..1.0);
                    kt.push(Triplet::new(i, j, v));
                    kt.push(Triplet::new(j, i, v));
                    kdiag[i] += v.abs();
                    kdiag[j] += v.abs();
                }
            }
            if i + 1 < n {
                let v = 0.05 * rng.random_range(0.0..1.0);
                mt.push(Triplet::new(i, i + 1, v));
                mt.push(Triplet::new(i + 1, i, v));
            }
            mt.push(Triplet::new(i, i, 1.0 + rng.random_range(0.0..1.0)));
        }
        for (i, d) in kdiag.into_iter().enumerate() {
            kt.push(Triplet::new(i, i, d + 0.01 + 0.1 * (i as f64 / n as f64)));
        }
        (
            SparseColMat::try_new_from_triplets(n, n, &kt).unwrap(),
            SparseColMat::try_new_from_triplets(n, n, &mt).unwrap(),
        )
    }

    #[test]
    fn sparse_path_matches_dense_on_random_spd() {
        for seed in [1, 2] {
            let (k, m) = random_pair(400, seed);
            let sparse = sparse_lowest(&k, &m, 12).unwrap();
            let dense = dense_lowest(&k.to_dense(), &m.to_dense(), 12).unwrap();
            for (s, d) in sparse.iter().zip(&dense) {
                assert!((s - d).abs() <= 1e-8 * d, "seed {seed}: {s} vs {d}");
            }
        }
    }

    #[test]
    fn mode_shapes_solve_the_eigenproblem_and_are_mass_orthonormal() {
        for n in [300, DENSE_LIMIT + 100] {
            let (k, m) = random_pair(n, 7);
            let modes = lowest_modes(&k, &m, 8).unwrap();
            let (kd, md) = (k.to_dense(), m.to_dense());
            let phi = &modes.shapes;
            let gram = phi.transpose() * &md * phi;
            let residual = &kd * phi
                - &md
                    * phi
                    * Mat::from_fn(
                        8,
                        8,
                        |i, j| {
                            if i == j { modes.omegas[i].powi(2) } else { 0.0 }
                        },
                    );
            for i in 0..8 {
                for j in 0..8 {
                    let expected = if i == j { 1.0 } else { 0.0 };
                    assert!((gram[(i, j)] - expected).abs() < 1e-9, "n {n} ({i}, {j})");
                }
                let scale = modes.omegas[i].powi(2) * (&md * phi.col(i)).norm_l2();
                assert!(residual.col(i).norm_l2() < 1e-8 * scale, "n {n} mode {i}");
            }
        }
    }

    #[test]
    fn modes_through_a_limit_are_the_lowest_modes_up_to_it_and_past_it() {
        for n in [300, DENSE_LIMIT + 100] {
            let (k, m) = random_pair(n, 5);
            let reference = dense_lowest(&k.to_dense(), &m.to_dense(), 40).unwrap();
            let limit = 0.5 * (reference[11] + reference[12]);
            let modes = modes_through(&k, &m, 3, limit).unwrap();
            let below = modes.omegas.iter().filter(|&&w| w <= limit).count();
            assert_eq!(below, 12, "n {n}");
            assert!(modes.omegas.len() > below, "n {n}: a mode past the limit");
            for (w, r) in modes.omegas.iter().zip(&reference) {
                assert!((w - r).abs() <= 1e-9 * r, "n {n}: {w} vs {r}");
            }
            // A minimum count above the modes under the limit wins.
            let modes = modes_through(&k, &m, 20, limit).unwrap();
            assert!(modes.omegas.len() >= 20, "n {n}");
        }
    }

    #[test]
    fn indefinite_stiffness_is_reported() {
        let (k, m) = random_pair(50, 3);
        let neg =
            SparseColMat::try_new_from_triplets(50, 50, &[Triplet::new(0, 0, -10.0)]).unwrap();
        let k = &k + &neg;
        assert_eq!(
            sparse_lowest(&k, &m, 2),
            Err(EigenError::NotPositiveDefinite("stiffness"))
        );
    }

    #[test]
    fn asking_too_much_is_an_error() {
        let (k, m) = random_pair(10, 4);
        assert!(matches!(
            lowest_circular_frequencies(&k, &m, 11),
            Err(EigenError::TooFewDofs { .. })
        ));
    }
}
