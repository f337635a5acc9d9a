//! Sparse building blocks of the integrator: matrix–vector products and a
//! symmetric positive definite factorisation of one span's effective matrix.

use dyn_stack::{MemBuffer, MemStack};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::perm::Perm;
use faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef;
use faer::sparse::linalg::cholesky::{
    LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Accum, Conj, Mat, MatMut, MatRef, Par, Side};

use super::vector_state;

/// `y += alpha * A x` for a *symmetric* CSC matrix in full storage: column `j`
/// is row `j`, so each entry of `y` is a gathered dot product (sequential
/// writes, no scatter), summed in four interleaved parts so that the
/// additions do not wait on one another.
pub fn symmetric_spmv_add(a: &SparseColMat<usize, f64>, x: &[f64], alpha: f64, y: &mut [f64]) {
    let a = a.as_ref();
    let rows = a.row_idx();
    let vals = a.val();
    for (j, yj) in y.iter_mut().enumerate() {
        let range = a.col_range(j);
        let (rows, vals) = (&rows[range.clone()], &vals[range]);
        let mut parts = [0.0; 4];
        let mut row_chunks = rows.chunks_exact(4);
        let mut val_chunks = vals.chunks_exact(4);
        for (r, v) in (&mut row_chunks).zip(&mut val_chunks) {
            for k in 0..4 {
                parts[k] += v[k] * x[r[k]];
            }
        }
        let tail: f64 = row_chunks
            .remainder()
            .iter()
            .zip(val_chunks.remainder())
            .map(|(&i, &v)| v * x[i])
            .sum();
        *yj += alpha * ((parts[0] + parts[1]) + (parts[2] + parts[3]) + tail);
    }
}

/// A symmetric sparse matrix by its diagonal and its strict lower triangle,
/// row by row with 32-bit column indices: a product reads each stored
/// entry once for both triangles, a third of the bytes of full storage
/// with 64-bit indices, which is what a product this sparse waits on.
pub struct SymmetricLower {
    diagonal: Vec<f64>,
    row_start: Vec<usize>,
    columns: Vec<u32>,
    values: Vec<f64>,
}

impl SymmetricLower {
    /// From full symmetric storage (only the upper triangle is read:
    /// column `i` above the diagonal is row `i` below it).
    pub fn new(a: &SparseColMat<usize, f64>) -> Self {
        let n = a.nrows();
        assert!(u32::try_from(n).is_ok(), "a span of fewer than 2^32 DOFs");
        let a = a.as_ref();
        let mut diagonal = vec![0.0; n];
        let mut row_start = Vec::with_capacity(n + 1);
        let mut columns = Vec::new();
        let mut values = Vec::new();
        row_start.push(0);
        for (i, d) in diagonal.iter_mut().enumerate() {
            let range = a.col_range(i);
            for (&j, &v) in a.row_idx()[range.clone()].iter().zip(&a.val()[range]) {
                match j.cmp(&i) {
                    std::cmp::Ordering::Less => {
                        columns.push(j as u32);
                        values.push(v);
                    }
                    std::cmp::Ordering::Equal => *d += v,
                    std::cmp::Ordering::Greater => {}
                }
            }
            row_start.push(columns.len());
        }
        Self {
            diagonal,
            row_start,
            columns,
            values,
        }
    }

    /// Stored entries (the diagonal and the strict lower triangle).
    pub fn len_values(&self) -> usize {
        self.diagonal.len() + self.values.len()
    }

    /// `y += A x`.
    pub fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        let n = self.diagonal.len();
        assert!(x.len() == n && y.len() == n, "vectors of the matrix's size");
        for i in 0..n {
            let range = self.row_start[i]..self.row_start[i + 1];
            let xi = x[i];
            // Four partial sums, so that the additions do not wait on one another.
            let mut parts = [0.0; 4];
            let mut columns = self.columns[range.clone()].chunks_exact(4);
            let mut values = self.values[range].chunks_exact(4);
            for (c, v) in (&mut columns).zip(&mut values) {
                for k in 0..4 {
                    let j = c[k] as usize;
                    parts[k] += v[k] * x[j];
                    y[j] += v[k] * xi;
                }
            }
            let mut tail = self.diagonal[i] * xi;
            for (&j, &v) in columns.remainder().iter().zip(values.remainder()) {
                let j = j as usize;
                tail += v * x[j];
                y[j] += v * xi;
            }
            y[i] += (parts[0] + parts[1]) + (parts[2] + parts[3]) + tail;
        }
    }
}

/// `A X` for a *symmetric* CSC matrix in full storage and a block of
/// vectors: as [`symmetric_spmv_add`], row by row, up to 16 vectors at a
/// time copied row-major, so that `A` (which does not fit in cache) is read
/// once for all of them.
pub fn symmetric_spmm(a: &SparseColMat<usize, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
    let mut y = Mat::<f64>::zeros(x.nrows(), x.ncols());
    for first in (0..x.ncols()).step_by(16) {
        let count = (x.ncols() - first).min(16);
        let (x, y) = (x.subcols(first, count), y.subcols_mut(first, count));
        match count {
            1..=4 => spmm_chunk::<4>(a, x, y),
            5..=8 => spmm_chunk::<8>(a, x, y),
            _ => spmm_chunk::<16>(a, x, y),
        }
    }
    y
}

/// [`symmetric_spmm`] of at most `W` vectors.
fn spmm_chunk<const W: usize>(
    a: &SparseColMat<usize, f64>,
    x: MatRef<'_, f64>,
    mut y: MatMut<'_, f64>,
) {
    let count = x.ncols();
    let mut rows_of_x = vec![[0.0; W]; x.nrows()];
    for (r, row) in rows_of_x.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate().take(count) {
            *v = x[(r, c)];
        }
    }
    let a = a.as_ref();
    let (rows, vals) = (a.row_idx(), a.val());
    for j in 0..x.nrows() {
        let range = a.col_range(j);
        let mut out = [0.0; W];
        for (&r, &v) in rows[range.clone()].iter().zip(&vals[range]) {
            let xr = &rows_of_x[r];
            for c in 0..W {
                out[c] += v * xr[c];
            }
        }
        for (c, o) in out.iter().enumerate().take(count) {
            y[(j, c)] = *o;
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

/// Fill-reducing ordering of a sparse Cholesky factorisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ordering {
    /// Approximate minimum degree (faer's default).
    Amd,
    /// Reverse Cuthill–McKee: a banded numbering, which for the long, narrow
    /// grids of a bridge deck gives less fill than AMD (FAER-NOTES).
    ReverseCuthillMckee,
    /// The matrix's own numbering or reverse Cuthill–McKee, whichever has
    /// the smaller envelope. A deck numbered across its width first is
    /// already banded, and tighter than RCM's numbering: on the paper's
    /// plate 1.94 M stored factor values against 2.06 M (AMD: 2.55 M), and
    /// a solve about 15 % faster.
    Banded,
}

/// Sum over the columns of `P A P^T` of the distance from the diagonal to
/// the first entry of the column (the envelope, which bounds the fill of a
/// banded factor), with `inverse[old] = new`.
pub fn envelope(a: &SparseColMat<usize, f64>, inverse: &[usize]) -> usize {
    let a = a.as_ref();
    let rows = a.row_idx();
    (0..a.ncols())
        .map(|old| {
            let new = inverse[old];
            let first = rows[a.col_range(old)]
                .iter()
                .map(|&i| inverse[i])
                .min()
                .unwrap_or(new);
            new.saturating_sub(first)
        })
        .sum()
}

/// `A^-1` applied to columns: what the shift-invert eigensolver needs of
/// a factor of `A`.
pub trait ColumnSolve {
    /// Overwrites every column of `b` with `A^-1` of it.
    fn solve_columns_in_place(&self, b: MatMut<'_, f64>);
}

impl ColumnSolve for SymmetricFactor {
    fn solve_columns_in_place(&self, b: MatMut<'_, f64>) {
        SymmetricFactor::solve_columns_in_place(self, b);
    }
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
        let inverse_of = |forward: &[usize]| {
            let mut inverse = vec![0; n];
            for (new, &old) in forward.iter().enumerate() {
                inverse[old] = new;
            }
            inverse
        };
        let forward = match ordering {
            Ordering::Amd => None,
            Ordering::ReverseCuthillMckee => Some(reverse_cuthill_mckee(a)),
            Ordering::Banded => {
                let rcm = reverse_cuthill_mckee(a);
                let natural: Vec<usize> = (0..n).collect();
                Some(if envelope(a, &inverse_of(&rcm)) < envelope(a, &natural) {
                    rcm
                } else {
                    natural
                })
            }
        };
        // A custom permutation even for the natural numbering: faer's
        // identity ordering misreported pivots (FAER-NOTES, pitfall 2).
        let permutation = forward.map(|forward| {
            let inverse = inverse_of(&forward);
            Perm::new_checked(forward.into_boxed_slice(), inverse.into_boxed_slice(), n)
        });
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
        vector_state::clear();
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
        vector_state::clear();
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
        vector_state::clear();
    }

    /// `(A^-1)[dofs, dofs]`, the block of the inverse on a set of DOFs
    /// (symmetric, exactly).
    ///
    /// With `P A P^T = L L^T`, entry `(i, j)` is `y_i . y_j` with `y_i = L^-1
    /// e_(p_i)`, `p_i` the position of `dofs[i]` in the factor's order. `y_i`
    /// is zero above `p_i`, so on a supernodal factor only the forward solve
    /// is done, each block of [`INVERSE_BLOCK_COLUMNS`] columns (by position)
    /// from the supernode of its first row, then the Gram products over the
    /// rows two blocks share: on a banded deck about a third of the flops of
    /// solving every column forward and back, and cache-sized blocks.
    pub fn inverse_block(&self, dofs: &[usize]) -> Mat<f64> {
        let nb = dofs.len();
        let SymbolicCholeskyRaw::Supernodal(symbolic) = self.symbolic.raw() else {
            // A simplicial factor (small systems): solve the columns.
            let mut z = Mat::<f64>::zeros(self.n, nb);
            for (c, &dof) in dofs.iter().enumerate() {
                z[(dof, c)] = 1.0;
            }
            self.solve_columns_in_place(z.as_mut());
            return Mat::from_fn(nb, nb, |i, j| {
                // Either triangle of the solves, mirrored.
                let (i, j) = (i.max(j), i.min(j));
                z[(dofs[i], j)]
            });
        };
        let position = |dof: usize| match self.symbolic.perm() {
            Some(perm) => perm.arrays().1[dof],
            None => dof,
        };
        let mut order: Vec<usize> = (0..nb).collect();
        order.sort_by_key(|&c| position(dofs[c]));
        let llt = SupernodalLltRef::new(symbolic, &self.values);
        let begin = symbolic.supernode_begin();
        // Forward solves: (first row of the block, L^-1 E of its columns).
        let blocks: Vec<(usize, Mat<f64>)> = order
            .chunks(INVERSE_BLOCK_COLUMNS)
            .map(|columns| {
                let first = position(dofs[columns[0]]);
                let s0 = begin.partition_point(|&b| b <= first) - 1;
                let r0 = begin[s0];
                let mut y = Mat::<f64>::zeros(self.n - r0, columns.len());
                for (c, &col) in columns.iter().enumerate() {
                    y[(position(dofs[col]) - r0, c)] = 1.0;
                }
                let mut tmp = Mat::<f64>::zeros(0, columns.len());
                for s in s0..symbolic.n_supernodes() {
                    let node = llt.supernode(s);
                    let l = node.val();
                    let size = l.ncols();
                    let (top, bottom) = l.split_at_row(size);
                    let mut x_top = y.as_mut().subrows_mut(node.start() - r0, size);
                    solve_lower_triangular_in_place(top, x_top.as_mut(), Par::Seq);
                    let pattern = node.pattern();
                    tmp.resize_with(pattern.len(), columns.len(), |_, _| 0.0);
                    matmul(
                        tmp.as_mut(),
                        Accum::Replace,
                        bottom,
                        x_top.as_ref(),
                        1.0,
                        Par::Seq,
                    );
                    for c in 0..columns.len() {
                        let (t, yc) = (tmp.col(c), y.col_mut(c));
                        let yc = yc.try_as_col_major_mut().expect("a column of a Mat");
                        let yc = yc.as_slice_mut();
                        for (&i, v) in pattern.iter().zip(t.iter()) {
                            yc[i - r0] -= v;
                        }
                    }
                }
                (r0, y)
            })
            .collect();
        let mut out = Mat::<f64>::zeros(nb, nb);
        let mut gram = Mat::<f64>::zeros(0, 0);
        for (a, (ra, ya)) in blocks.iter().enumerate() {
            for (b, (rb, yb)) in blocks.iter().enumerate().skip(a) {
                // Blocks are sorted by first row: block b's rows start later.
                let ya = ya.subrows(rb - ra, self.n - rb);
                gram.resize_with(ya.ncols(), yb.ncols(), |_, _| 0.0);
                matmul(
                    gram.as_mut(),
                    Accum::Replace,
                    ya.transpose(),
                    yb.as_ref(),
                    1.0,
                    Par::Seq,
                );
                let ca = &order[a * INVERSE_BLOCK_COLUMNS..][..ya.ncols()];
                let cb = &order[b * INVERSE_BLOCK_COLUMNS..][..yb.ncols()];
                for (i, &ci) in ca.iter().enumerate() {
                    for (j, &cj) in cb.iter().enumerate() {
                        // Within a diagonal block, one triangle of the products.
                        if a != b || j >= i {
                            out[(ci, cj)] = gram[(i, j)];
                            out[(cj, ci)] = gram[(i, j)];
                        }
                    }
                }
            }
        }
        vector_state::clear();
        out
    }
}

/// `sum a[k] b[k]` over their common length, in eight interleaved parts,
/// so that the additions do not wait on one another and the compiler can
/// keep them in vector lanes (the order of the additions is not that of a
/// plain sum).
#[inline(always)]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut parts = [0.0; 8];
    let mut a_chunks = a.chunks_exact(8);
    let mut b_chunks = b.chunks_exact(8);
    for (x, y) in (&mut a_chunks).zip(&mut b_chunks) {
        for k in 0..8 {
            parts[k] += x[k] * y[k];
        }
    }
    let tail: f64 = a_chunks
        .remainder()
        .iter()
        .zip(b_chunks.remainder())
        .map(|(x, y)| x * y)
        .sum();
    ((parts[0] + parts[1]) + (parts[2] + parts[3]))
        + ((parts[4] + parts[5]) + (parts[6] + parts[7]))
        + tail
}

/// Whether every value is finite: `x * 0` is zero for a finite `x` and
/// NaN for an infinite or NaN one, summed in eight independent parts that
/// vectorise (a per-value `is_finite` with an early exit does not).
#[inline(always)]
pub fn all_finite(x: &[f64]) -> bool {
    let mut parts = [0.0; 8];
    let mut chunks = x.chunks_exact(8);
    for c in &mut chunks {
        for k in 0..8 {
            parts[k] += c[k] * 0.0;
        }
    }
    parts.iter().all(|p| *p == 0.0) && chunks.remainder().iter().all(|v| v.is_finite())
}

/// A [`ProfileFactor`] solve compiled for the machine's widest SIMD: pulp's
/// dispatch calls `with_simd` inside a function with those features, and
/// everything it inlines vectorises with them (a closure's body would not:
/// it is compiled on its own, for the baseline).
struct Solve<'a> {
    factor: &'a ProfileFactor,
    y: &'a mut [f64],
    zeros: usize,
    /// `GROUP` interleaved right-hand sides, not one.
    interleaved: bool,
}

impl pulp::WithSimd for Solve<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        if self.interleaved {
            self.factor.solve_interleaved(self.y, self.zeros);
        } else {
            self.factor.solve_numbered_inline(self.y, self.zeros);
        }
    }
}

/// `L L^T` of a symmetric positive definite matrix in profile (envelope,
/// "skyline") storage: row `i` of `L` is stored densely from its first
/// entry in `A` to the diagonal. A Cholesky factor fills only inside that
/// envelope, so for a banded numbering this holds about `n x bandwidth`
/// values, each read exactly once per triangular solve, in order: the
/// forward solve is a dot product per row, the backward one an update
/// along the row, both over contiguous memory. On a deck numbered across
/// its width this beats the general supernodal solve, whose many narrow
/// supernodes each pay a dense kernel's dispatch.
pub struct ProfileFactor {
    /// `forward[new] = old` of the numbering factored; `None` for the matrix's own.
    forward: Option<Vec<usize>>,
    /// Column of the first stored entry of each row (new numbering).
    first: Vec<usize>,
    /// Start of each row's values; row `i` ends with its diagonal at `start[i + 1] - 1`.
    start: Vec<usize>,
    values: Vec<f64>,
}

impl ProfileFactor {
    /// Factors `a` (full symmetric storage; only its lower triangle is
    /// read) in the numbering of `ordering`: [`Ordering::Banded`] takes the
    /// matrix's own or the reverse Cuthill–McKee numbering, whichever has
    /// the smaller envelope; AMD is not a profile ordering and falls back
    /// to `Banded`.
    pub fn new(a: &SparseColMat<usize, f64>, ordering: Ordering) -> Result<Self, String> {
        let n = a.nrows();
        let natural: Vec<usize> = (0..n).collect();
        let rcm = reverse_cuthill_mckee(a);
        let rcm_inverse = inverse_permutation(&rcm);
        let forward = match ordering {
            Ordering::ReverseCuthillMckee => Some(rcm),
            Ordering::Amd | Ordering::Banded => {
                (envelope(a, &rcm_inverse) < envelope(a, &natural)).then_some(rcm)
            }
        };
        let inverse = forward.as_deref().map_or(natural, inverse_permutation);
        let a = a.as_ref();
        let rows = a.row_idx();
        let vals = a.val();
        // Envelope of the lower triangle in the new numbering.
        let mut first: Vec<usize> = (0..n).collect();
        for old_col in 0..n {
            let col = inverse[old_col];
            for &old_row in &rows[a.col_range(old_col)] {
                let row = inverse[old_row];
                if row >= col {
                    first[row] = first[row].min(col);
                }
            }
        }
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        for (i, &f) in first.iter().enumerate() {
            start.push(start[i] + i + 1 - f);
        }
        let mut values = vec![0.0; start[n]];
        for old_col in 0..n {
            let col = inverse[old_col];
            for (&old_row, &v) in rows[a.col_range(old_col)]
                .iter()
                .zip(&vals[a.col_range(old_col)])
            {
                let row = inverse[old_row];
                if row >= col {
                    values[start[row] + col - first[row]] += v;
                }
            }
        }
        // Row by row (Crout): L[i, j] = (A[i, j] - L[i, ..j] . L[j, ..j]) / L[j, j].
        for i in 0..n {
            let (done, rest) = values.split_at_mut(start[i]);
            let row = &mut rest[..i + 1 - first[i]];
            for j in first[i]..i {
                let k0 = first[i].max(first[j]);
                let row_j = &done[start[j]..start[j + 1]];
                let s = dot(
                    &row[k0 - first[i]..j - first[i]],
                    &row_j[k0 - first[j]..j - first[j]],
                );
                let diagonal = row_j[j - first[j]];
                row[j - first[i]] = (row[j - first[i]] - s) / diagonal;
            }
            let (off, diagonal) = row.split_at_mut(i - first[i]);
            let pivot = diagonal[0] - dot(off, off);
            if pivot.is_nan() || pivot <= 0.0 {
                return Err(format!("non-positive pivot {pivot:e} at row {i}"));
            }
            diagonal[0] = pivot.sqrt();
        }
        Ok(Self {
            forward,
            first,
            start,
            values,
        })
    }

    /// Stored values of the factor.
    pub fn len_values(&self) -> usize {
        self.values.len()
    }

    pub fn dim(&self) -> usize {
        self.first.len()
    }

    /// Overwrites `b` with `A^-1 b`.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        match &self.forward {
            None => self.solve_numbered(b, 0),
            Some(forward) => {
                let mut y: Vec<f64> = forward.iter().map(|&old| b[old]).collect();
                self.solve_numbered(&mut y, 0);
                for (&old, &v) in forward.iter().zip(&y) {
                    b[old] = v;
                }
            }
        }
    }

    /// `(L L^T)^-1 y` in the factor's numbering, where `y[..zeros]` is
    /// known to be zero (the forward solve starts after it).
    fn solve_numbered(&self, y: &mut [f64], zeros: usize) {
        pulp::Arch::new().dispatch(Solve {
            factor: self,
            y,
            zeros,
            interleaved: false,
        });
    }

    #[inline(always)]
    fn solve_numbered_inline(&self, y: &mut [f64], zeros: usize) {
        let n = self.dim();
        for i in zeros..n {
            let row = &self.values[self.start[i]..self.start[i + 1]];
            let (off, diagonal) = row.split_at(row.len() - 1);
            let (before, at) = y.split_at_mut(i);
            at[0] = (at[0] - dot(off, &before[self.first[i]..])) / diagonal[0];
        }
        for i in (0..n).rev() {
            let row = &self.values[self.start[i]..self.start[i + 1]];
            let (off, diagonal) = row.split_at(row.len() - 1);
            let (before, at) = y.split_at_mut(i);
            at[0] /= diagonal[0];
            let yi = at[0];
            for (x, l) in before[self.first[i]..].iter_mut().zip(off) {
                *x -= yi * l;
            }
        }
    }

    /// The columns `A^-1 e_k` for every `k` of `ks`, into `out` (column-major,
    /// `dim() x ks.len()`). Sixteen columns are solved together, interleaved,
    /// so that each row of the factor is read once per sixteen.
    pub fn unit_responses(&self, ks: &[usize], out: &mut [f64]) {
        let n = self.dim();
        let mut y = vec![0.0; n * GROUP];
        let inverse = self.forward.as_deref().map(inverse_permutation);
        let new_of = |k: usize| inverse.as_ref().map_or(k, |inverse| inverse[k]);
        for (group, out) in ks.chunks(GROUP).zip(out.chunks_mut(n * GROUP)) {
            y.fill(0.0);
            for (c, &k) in group.iter().enumerate() {
                y[new_of(k) * GROUP + c] = 1.0;
            }
            let zeros = group.iter().map(|&k| new_of(k)).min().unwrap_or(n);
            pulp::Arch::new().dispatch(Solve {
                factor: self,
                y: &mut y,
                zeros,
                interleaved: true,
            });
            for (c, column) in out.chunks_exact_mut(n).enumerate() {
                for (old, value) in column.iter_mut().enumerate() {
                    *value = y[new_of(old) * GROUP + c];
                }
            }
        }
    }

    /// `solve_numbered` of `GROUP` interleaved right-hand sides (`y[i *
    /// GROUP + c]` is row `i` of column `c`).
    #[inline(always)]
    fn solve_interleaved(&self, y: &mut [f64], zeros: usize) {
        let n = self.dim();
        for i in zeros..n {
            let row = &self.values[self.start[i]..self.start[i + 1]];
            let (off, diagonal) = row.split_at(row.len() - 1);
            let (before, at) = y.split_at_mut(i * GROUP);
            let mut sum = [0.0; GROUP];
            for (l, yk) in off
                .iter()
                .zip(before[self.first[i] * GROUP..].chunks_exact(GROUP))
            {
                for c in 0..GROUP {
                    sum[c] += l * yk[c];
                }
            }
            for c in 0..GROUP {
                at[c] = (at[c] - sum[c]) / diagonal[0];
            }
        }
        for i in (0..n).rev() {
            let row = &self.values[self.start[i]..self.start[i + 1]];
            let (off, diagonal) = row.split_at(row.len() - 1);
            let (before, at) = y.split_at_mut(i * GROUP);
            let mut yi = [0.0; GROUP];
            for (a, y) in at[..GROUP].iter_mut().zip(&mut yi) {
                *a /= diagonal[0];
                *y = *a;
            }
            for (l, yk) in off
                .iter()
                .zip(before[self.first[i] * GROUP..].chunks_exact_mut(GROUP))
            {
                for c in 0..GROUP {
                    yk[c] -= l * yi[c];
                }
            }
        }
    }
}

/// Right-hand sides [`ProfileFactor::unit_responses`] solves together.
const GROUP: usize = 16;

/// `inverse[old] = new` of `forward[new] = old`.
fn inverse_permutation(forward: &[usize]) -> Vec<usize> {
    let mut inverse = vec![0; forward.len()];
    for (new, &old) in forward.iter().enumerate() {
        inverse[old] = new;
    }
    inverse
}

#[cfg(test)]
impl SymmetricFactor {
    fn is_supernodal(&self) -> bool {
        matches!(self.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_))
    }
}

/// Columns per block of [`SymmetricFactor::inverse_block`]'s forward solves.
const INVERSE_BLOCK_COLUMNS: usize = 32;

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

    use faer::linalg::solvers::Solve;

    #[test]
    fn all_finite_finds_one_infinite_or_nan_value_anywhere() {
        let mut x: Vec<f64> = (0..37).map(|i| (i as f64 - 18.0) * 1e300).collect();
        assert!(all_finite(&x), "large finite values and -0 * 0 are finite");
        assert!(all_finite(&[]));
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            for at in [0, 7, 8, 31, 32, 36] {
                let kept = x[at];
                x[at] = bad;
                assert!(!all_finite(&x), "{bad} at {at}");
                x[at] = kept;
            }
        }
    }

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
        for ordering in [
            Ordering::Amd,
            Ordering::ReverseCuthillMckee,
            Ordering::Banded,
        ] {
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

    /// An SPD matrix with the pattern of a deck: 3 DOFs per node of an
    /// `nx x ny` grid numbered across first, every node coupled to those
    /// within `reach` nodes in each direction, irregular values.
    fn deck_like(nx: usize, ny: usize, reach: usize) -> SparseColMat<usize, f64> {
        let node = |ix: usize, iy: usize| ix * ny + iy;
        let n = 3 * nx * ny;
        let mut t = Vec::new();
        let mut diagonal = vec![1.0; n];
        for ix in 0..nx {
            for iy in 0..ny {
                for jx in ix..(ix + reach + 1).min(nx) {
                    for jy in iy.saturating_sub(reach)..(iy + reach + 1).min(ny) {
                        let (a, b) = (node(ix, iy), node(jx, jy));
                        if b <= a {
                            continue;
                        }
                        for (da, db) in [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (2, 0)] {
                            let (i, j) = (3 * a + da, 3 * b + db);
                            let v = ((i * 7 + j * 13) % 17) as f64 / 17.0 - 0.5;
                            t.push(Triplet::new(i, j, v));
                            t.push(Triplet::new(j, i, v));
                            diagonal[i] += v.abs();
                            diagonal[j] += v.abs();
                        }
                    }
                }
            }
        }
        t.extend(
            diagonal
                .iter()
                .enumerate()
                .map(|(i, &d)| Triplet::new(i, i, d)),
        );
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    #[test]
    fn every_ordering_solves_like_a_dense_cholesky() {
        let a = deck_like(20, 7, 2);
        let n = a.nrows();
        let b: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).cos()).collect();
        let dense = a.to_dense();
        let reference = dense
            .llt(Side::Lower)
            .unwrap()
            .solve(faer::Mat::from_fn(n, 1, |i, _| b[i]));
        let norm = reference.norm_l2();
        for ordering in [
            Ordering::Amd,
            Ordering::ReverseCuthillMckee,
            Ordering::Banded,
        ] {
            let f = SymmetricFactor::new(&a, ordering).unwrap();
            let mut x = b.clone();
            f.solve_in_place(&mut x);
            let error = (0..n)
                .map(|i| (x[i] - reference[(i, 0)]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(error <= 1e-10 * norm, "{ordering:?}: {error:e} of {norm:e}");
        }
    }

    #[test]
    fn the_profile_factor_solves_like_a_dense_cholesky_and_the_lower_triangle_multiplies_like_the_matrix()
     {
        let a = deck_like(20, 7, 2);
        let n = a.nrows();
        let dense = a.to_dense();
        let inverse = dense
            .llt(Side::Lower)
            .unwrap()
            .solve(faer::Mat::<f64>::identity(n, n));
        let b: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).cos()).collect();
        let reference: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| inverse[(i, j)] * b[j]).sum())
            .collect();
        let norm = reference.iter().map(|v| v * v).sum::<f64>().sqrt();
        let ks = [0, 5, 17, n / 2, n - 1];
        for ordering in [Ordering::Banded, Ordering::ReverseCuthillMckee] {
            let f = ProfileFactor::new(&a, ordering).unwrap();
            let mut x = b.clone();
            f.solve_in_place(&mut x);
            let error = x
                .iter()
                .zip(&reference)
                .map(|(x, r)| (x - r).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(error <= 1e-12 * norm, "{ordering:?}: {error:e} of {norm:e}");
            let mut columns = vec![0.0; n * ks.len()];
            f.unit_responses(&ks, &mut columns);
            for (c, &k) in ks.iter().enumerate() {
                for i in 0..n {
                    let (got, want) = (columns[c * n + i], inverse[(i, k)]);
                    assert!(
                        (got - want).abs() <= 1e-12 * inverse.norm_max(),
                        "{ordering:?}"
                    );
                }
            }
        }
        // The shuffled numbering of a deck is RCM's to undo.
        let f = ProfileFactor::new(&a, Ordering::Banded).unwrap();
        let values = f.len_values();
        assert!(
            values < n * n / 4,
            "an envelope, not a dense triangle: {values}"
        );
        let not_spd = linear_combination(-1.0, &a, 0.0, &a);
        assert!(ProfileFactor::new(&not_spd, Ordering::Banded).is_err());

        let lower = SymmetricLower::new(&a);
        let mut y = vec![1.0; n];
        lower.mul_add(&b, &mut y);
        for i in 0..n {
            let expected = 1.0 + (0..n).map(|j| dense[(i, j)] * b[j]).sum::<f64>();
            assert!((y[i] - expected).abs() < 1e-12 * expected.abs().max(1.0));
        }
    }

    #[test]
    fn a_deck_numbered_across_keeps_its_banded_numbering() {
        let a = deck_like(30, 6, 2);
        let n = a.nrows();
        let natural: Vec<usize> = (0..n).collect();
        let rcm = reverse_cuthill_mckee(&a);
        let mut inverse = vec![0; n];
        for (new, &old) in rcm.iter().enumerate() {
            inverse[old] = new;
        }
        // A shuffled numbering has a far larger envelope than either.
        let shuffled: Vec<usize> = (0..n).map(|i| (i * 7919) % n).collect();
        let natural_envelope = envelope(&a, &natural);
        assert!(natural_envelope <= envelope(&a, &inverse));
        assert!(4 * natural_envelope < envelope(&a, &shuffled));
        let banded = SymmetricFactor::new(&a, Ordering::Banded).unwrap();
        let amd = SymmetricFactor::new(&a, Ordering::Amd).unwrap();
        assert!(banded.len_values() <= amd.len_values());
    }

    /// `inverse_block` against the columns of the inverse from a dense
    /// Cholesky of the same matrix: supernodal (several blocks, DOFs in no
    /// particular order, repeated rows of the grid) and simplicial factors,
    /// every ordering.
    #[test]
    fn inverse_block_matches_a_dense_inverse() {
        for (a, supernodal) in [(deck_like(30, 9, 4), true), (tridiagonal(40), false)] {
            let n = a.nrows();
            let inverse = a
                .to_dense()
                .llt(Side::Lower)
                .unwrap()
                .solve(faer::Mat::<f64>::identity(n, n));
            let scale = inverse.norm_max();
            let dofs: Vec<usize> = (0..n).map(|i| (i * 37 + 5) % n).step_by(3).collect();
            assert!(dofs.len() > 2 * INVERSE_BLOCK_COLUMNS || !supernodal);
            for ordering in [
                Ordering::Amd,
                Ordering::ReverseCuthillMckee,
                Ordering::Banded,
            ] {
                let f = SymmetricFactor::new(&a, ordering).unwrap();
                if ordering == Ordering::Banded {
                    // Both paths of `inverse_block` are exercised.
                    assert_eq!(f.is_supernodal(), supernodal);
                }
                let block = f.inverse_block(&dofs);
                for (i, &di) in dofs.iter().enumerate() {
                    for (j, &dj) in dofs.iter().enumerate() {
                        let error = (block[(i, j)] - inverse[(di, dj)]).abs();
                        assert!(
                            error <= 1e-12 * scale,
                            "{ordering:?} ({di}, {dj}): {error:e}"
                        );
                        assert_eq!(block[(i, j)], block[(j, i)]);
                    }
                }
            }
        }
    }

    /// `symmetric_spmm` against the dense product, for block widths on
    /// either side of its chunk sizes.
    #[test]
    fn block_product_matches_the_dense_product() {
        let a = deck_like(6, 5, 2);
        let n = a.nrows();
        let dense = a.to_dense();
        for width in [1, 4, 5, 14, 20] {
            let x = faer::Mat::<f64>::from_fn(n, width, |i, j| ((i * 3 + j * 7) as f64).sin());
            let y = symmetric_spmm(&a, x.as_ref());
            let reference = &dense * &x;
            let error = (&y - &reference).norm_max();
            assert!(
                error <= 1e-13 * reference.norm_max(),
                "width {width}: {error:e}"
            );
        }
    }
}
