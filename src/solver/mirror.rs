//! A span's mirror symmetry as a change of basis (MODEL.md, Time
//! integration): when a reflection `P` (a signed permutation of the DOFs,
//! `P^2 = I`) commutes with `K` and `M`, the orthonormal basis of its even
//! (`P x = x`) and odd (`P x = -x`) vectors makes every matrix of the span,
//! and so the effective matrix `A_b`, block diagonal: `Q^T A Q = diag(A_e,
//! A_o)`. Each block is half the size of `A_b` and, for a deck mirrored
//! across its width, has half its bandwidth, so the two factors together
//! hold about half the values of one and a solve costs about half.
//!
//! Basis vector of a DOF `d` with image `sign * e`: `(e_d + sign e_e)/√2`
//! (even) and `(e_d - sign e_e)/√2` (odd) for a pair `d < e`; `e_d` alone
//! for a DOF that is its own image (even if `sign = 1`, odd if `-1`).
//! Coordinates are numbered even block first, each block in the order of
//! the smaller DOF of each pair, which keeps a banded numbering banded.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Mat, MatMut};

use super::linear::{ColumnSolve, Ordering, SymmetricFactor};
use crate::model::bridge::{InterpolationRow, SpanModel};
use crate::parallel;

/// `P A P^T = A` must hold to this, relative to `max |A|` (rounding of the
/// mirrored Gauss points' shape functions is about 1e-15).
pub const SYMMETRY_TOLERANCE: f64 = 1e-10;

/// At most two `(index, coefficient)` terms.
#[derive(Debug, Clone, Copy)]
struct Terms {
    terms: [(usize, f64); 2],
    len: usize,
}

impl Terms {
    fn one(index: usize, coefficient: f64) -> Self {
        Self {
            terms: [(index, coefficient), (0, 0.0)],
            len: 1,
        }
    }

    fn two(a: (usize, f64), b: (usize, f64)) -> Self {
        Self {
            terms: [a, b],
            len: 2,
        }
    }

    fn iter(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.terms[..self.len].iter().copied()
    }
}

/// The coordinates some DOFs touch ([`MirrorBasis::touched_coordinates`]).
pub struct TouchedCoordinates {
    /// Per block, its coordinates in the order first met.
    pub by_block: Vec<Vec<usize>>,
    /// Per coordinate, where it sits in `by_block`; `None` if untouched.
    pub place: Vec<Option<Place>>,
}

/// A touched coordinate's block and its index among that block's touched
/// coordinates (`by_block[block][column]`).
#[derive(Debug, Clone, Copy)]
pub struct Place {
    pub block: usize,
    pub column: usize,
}

/// The orthonormal basis `Q` of a span's DOFs in which its matrices are
/// block diagonal (the identity, one block, for a span without a mirror).
#[derive(Debug, Clone)]
pub struct MirrorBasis {
    /// Per coordinate `k`: the DOFs of its basis vector `Q e_k` and their coefficients.
    coordinate: Vec<Terms>,
    /// Per DOF `d`: the coordinates whose basis vectors hold it (row `d` of `Q`).
    dof: Vec<Terms>,
    /// Coordinate ranges of the blocks.
    blocks: Vec<std::ops::Range<usize>>,
}

impl MirrorBasis {
    /// The identity: one block of `n` coordinates.
    pub fn identity(n: usize) -> Self {
        let unit: Vec<Terms> = (0..n).map(|i| Terms::one(i, 1.0)).collect();
        Self {
            coordinate: unit.clone(),
            dof: unit,
            blocks: std::iter::once(0..n).collect(),
        }
    }

    /// The even and odd basis of `mirror` (see `SpanModel::mirror`), or
    /// `None` if it is not a signed involution of `n` DOFs.
    pub fn new(mirror: &[(usize, f64)]) -> Option<Self> {
        let n = mirror.len();
        let involution = mirror.iter().enumerate().all(|(d, &(e, sign))| {
            e < n && (sign == 1.0 || sign == -1.0) && mirror[e] == (d, sign)
        });
        if !involution {
            return None;
        }
        let c = std::f64::consts::FRAC_1_SQRT_2;
        let (mut even, mut odd) = (Vec::new(), Vec::new());
        for (d, &(e, sign)) in mirror.iter().enumerate() {
            match d.cmp(&e) {
                std::cmp::Ordering::Less => {
                    even.push(Terms::two((d, c), (e, sign * c)));
                    odd.push(Terms::two((d, c), (e, -sign * c)));
                }
                std::cmp::Ordering::Equal if sign == 1.0 => even.push(Terms::one(d, 1.0)),
                std::cmp::Ordering::Equal => odd.push(Terms::one(d, 1.0)),
                std::cmp::Ordering::Greater => {}
            }
        }
        let blocks = vec![0..even.len(), even.len()..n];
        let coordinate: Vec<Terms> = even.into_iter().chain(odd).collect();
        let mut dof = vec![Terms::one(0, 0.0); n];
        for d in dof.iter_mut() {
            d.len = 0;
        }
        for (k, terms) in coordinate.iter().enumerate() {
            for (d, q) in terms.iter() {
                let slot = &mut dof[d];
                slot.terms[slot.len] = (k, q);
                slot.len += 1;
            }
        }
        Some(Self {
            coordinate,
            dof,
            blocks,
        })
    }

    pub fn dim(&self) -> usize {
        self.dof.len()
    }

    /// Coordinate ranges of the diagonal blocks.
    pub fn blocks(&self) -> &[std::ops::Range<usize>] {
        &self.blocks
    }

    /// The coordinates the DOFs `dofs` touch.
    pub fn touched_coordinates(&self, dofs: &[usize]) -> TouchedCoordinates {
        let mut touched: Vec<Vec<usize>> = vec![Vec::new(); self.blocks.len()];
        let mut place = vec![None; self.dim()];
        for &dof in dofs {
            for (k, _) in self.dof_terms(dof) {
                if place[k].is_none() {
                    let block = self.blocks.partition_point(|r| r.end <= k);
                    place[k] = Some(Place {
                        block,
                        column: touched[block].len(),
                    });
                    touched[block].push(k);
                }
            }
        }
        TouchedCoordinates {
            by_block: touched,
            place,
        }
    }

    /// Diagonal block `block` of `Q^T (sum c A) Q` for the terms `(c, A)`,
    /// numbered from 0. The blocks off the diagonal are zero when `P A P^T
    /// = A` and are left out.
    ///
    /// Column `l` needs one column of each `A`: for a pair `d < e` with `P
    /// e_d = s e_e`, `A Q e_l = (A e_d ± s A e_e) / √2 = (I ± P) A e_d / √2`
    /// (`A P = P A`), and `Q^T P = ± Q^T` on an even or odd block, so `Q^T
    /// A Q e_l = √2 Q^T A e_d`: twice the first DOF's term.
    pub fn diagonal_block(
        &self,
        block: usize,
        terms: &[(f64, &SparseColMat<usize, f64>)],
    ) -> SparseColMat<usize, f64> {
        let range = &self.blocks[block];
        let n = range.len();
        let mut sum = vec![0.0; n];
        let mut seen = vec![false; n];
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        let mut rows = Vec::new();
        col_ptr.push(0);
        for l in range.clone() {
            let coordinate = &self.coordinate[l];
            let (d, q) = coordinate.terms[0];
            let ql = q * coordinate.len as f64;
            for &(c, a) in terms {
                let a = a.as_ref();
                let range_d = a.col_range(d);
                for (&i, &v) in a.row_idx()[range_d.clone()].iter().zip(&a.val()[range_d]) {
                    for (k, qk) in self.dof[i].iter() {
                        if range.contains(&k) {
                            let k = k - range.start;
                            sum[k] += c * qk * ql * v;
                            if !seen[k] {
                                seen[k] = true;
                                rows.push(k);
                            }
                        }
                    }
                }
            }
            rows.sort_unstable();
            for &k in &rows {
                row_idx.push(k);
                values.push(sum[k]);
                sum[k] = 0.0;
                seen[k] = false;
            }
            rows.clear();
            col_ptr.push(row_idx.len());
        }
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        SparseColMat::new(symbolic, values)
    }

    /// `Q^T x`: the coordinates of the DOF vector `x`.
    pub fn to_coordinates(&self, x: &[f64], out: &mut [f64]) {
        for (o, terms) in out.iter_mut().zip(&self.coordinate) {
            *o = terms.iter().map(|(d, q)| q * x[d]).sum();
        }
    }

    /// `Q t`: the DOF vector of the coordinates `t`.
    pub fn to_dofs(&self, t: &[f64], out: &mut [f64]) {
        for (o, terms) in out.iter_mut().zip(&self.dof) {
            *o = terms.iter().map(|(k, q)| q * t[k]).sum();
        }
    }

    /// `row Q`: a row over DOFs as a row over coordinates (`out` cleared first).
    pub fn map_row(&self, row: &InterpolationRow, out: &mut Vec<(usize, f64)>) {
        out.clear();
        for &(d, v) in row {
            out.extend(self.dof[d].iter().map(|(k, q)| (k, q * v)));
        }
    }

    /// The coordinates holding DOF `d` and their coefficients (row `d` of `Q`).
    pub fn dof_terms(&self, d: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.dof[d].iter()
    }
}

/// `max |A - P A P^T| / max |A|` for the signed involution `mirror`.
pub fn symmetry_error(a: &SparseColMat<usize, f64>, mirror: &[(usize, f64)]) -> f64 {
    let a = a.as_ref();
    let column = |j: usize| {
        let range = a.col_range(j);
        (&a.row_idx()[range.clone()], &a.val()[range])
    };
    // Two halves of the columns side by side: (largest |A|, largest error).
    // Each column's image is scattered into a dense column, so that every
    // entry finds its image by one read.
    let n = a.ncols();
    let halves = [0..n / 2, n / 2..n];
    let parts = parallel::map(&halves, |columns| {
        let (mut largest, mut error) = (0.0f64, 0.0f64);
        let mut image = vec![0.0; a.nrows()];
        for j in columns.clone() {
            let (image_j, sj) = mirror[j];
            let (image_rows, image_values) = column(image_j);
            for (&r, &v) in image_rows.iter().zip(image_values) {
                image[r] = v;
            }
            for (&i, &v) in column(j).0.iter().zip(column(j).1) {
                let (image_i, si) = mirror[i];
                largest = largest.max(v.abs());
                error = error.max((v - si * sj * image[image_i]).abs());
            }
            for &r in image_rows {
                image[r] = 0.0;
            }
        }
        (largest, error)
    });
    let (largest, error) = parts
        .into_iter()
        .fold((0.0f64, 0.0f64), |(l, e), (pl, pe)| (l.max(pl), e.max(pe)));
    error / largest
}

/// The mirror basis of `span` if it has a mirror that its `K` and `M`
/// keep, else the identity.
pub fn span_basis(span: &dyn SpanModel) -> MirrorBasis {
    span.mirror()
        .filter(|mirror| {
            mirror.len() == span.dofs()
                && symmetry_error(span.stiffness(), mirror) <= SYMMETRY_TOLERANCE
                && symmetry_error(span.mass(), mirror) <= SYMMETRY_TOLERANCE
        })
        .and_then(|mirror| MirrorBasis::new(&mirror))
        .unwrap_or_else(|| MirrorBasis::identity(span.dofs()))
}

/// The Cholesky factor of a symmetric positive definite `A` that a mirror
/// keeps, one factor per diagonal block of `Q^T A Q`: `A^-1 = Q
/// diag(A_e^-1, A_o^-1) Q^T`. On the paper's plate the two factors hold
/// 1.03 M values against 1.94 M for one of `K`, and a solve with four
/// right-hand sides costs a third of one with that factor.
pub struct MirrorFactor {
    basis: MirrorBasis,
    blocks: Vec<SymmetricFactor>,
}

/// Fill-reducing ordering of each block (see `Ordering`).
const ORDERING: Ordering = Ordering::Banded;

impl MirrorFactor {
    /// Factors `a` in `basis`, each block on its own thread (one block:
    /// `a` itself).
    pub fn new(a: &SparseColMat<usize, f64>, basis: MirrorBasis) -> Result<Self, String> {
        let blocks = if basis.blocks().len() == 1 {
            vec![SymmetricFactor::new(a, ORDERING)?]
        } else {
            let blocks: Vec<usize> = (0..basis.blocks().len()).collect();
            parallel::map(&blocks, |&b| Self::factored_block(&basis, b, a))
                .into_iter()
                .map(|block| block.map(|(_, factor)| factor))
                .collect::<Result<_, _>>()?
        };
        Ok(Self { basis, blocks })
    }

    /// Block `b` of `Q^T A Q` in `basis` and its factor, as [`Self::new`]
    /// factors it.
    pub fn factored_block(
        basis: &MirrorBasis,
        b: usize,
        a: &SparseColMat<usize, f64>,
    ) -> Result<(SparseColMat<usize, f64>, SymmetricFactor), String> {
        let block = basis.diagonal_block(b, &[(1.0, a)]);
        let factor = SymmetricFactor::new(&block, ORDERING)?;
        Ok((block, factor))
    }

    /// The factor of the blocks' factors, `blocks[b]` that of block `b` of
    /// `basis` (from [`Self::factored_block`]).
    pub fn from_blocks(basis: MirrorBasis, blocks: Vec<SymmetricFactor>) -> Self {
        assert_eq!(basis.blocks().len(), blocks.len(), "one factor per block");
        Self { basis, blocks }
    }

    /// Stored values of the factors (about 8 bytes each).
    pub fn len_values(&self) -> usize {
        self.blocks.iter().map(SymmetricFactor::len_values).sum()
    }

    /// `(A^-1)[dofs, dofs]` (symmetric, exactly): the blocks' inverses on
    /// the coordinates the DOFs touch ([`SymmetricFactor::inverse_block`],
    /// each block on its own thread), taken back to the DOFs, `Q_d C Q_d^T`.
    pub fn inverse_block(&self, dofs: &[usize]) -> Mat<f64> {
        if self.blocks.len() == 1 {
            return self.blocks[0].inverse_block(dofs);
        }
        let ranges = self.basis.blocks();
        // The coordinates each block needs, and where each sits there.
        let TouchedCoordinates { by_block, place } = self.basis.touched_coordinates(dofs);
        let local: Vec<Vec<usize>> = by_block
            .iter()
            .zip(ranges)
            .map(|(ks, range)| ks.iter().map(|&k| k - range.start).collect())
            .collect();
        let blocks: Vec<usize> = (0..self.blocks.len()).collect();
        let inverses = parallel::map(&blocks, |&b| self.blocks[b].inverse_block(&local[b]));
        let terms: Vec<Vec<(usize, usize, f64)>> = dofs
            .iter()
            .map(|&dof| {
                self.basis
                    .dof_terms(dof)
                    .map(|(k, q)| {
                        let at = place[k].expect("a coordinate of the DOFs");
                        (at.block, at.column, q)
                    })
                    .collect()
            })
            .collect();
        let n = dofs.len();
        let mut out = Mat::<f64>::zeros(n, n);
        for i in 0..n {
            for j in 0..=i {
                let mut value = 0.0;
                for &(bi, ki, qi) in &terms[i] {
                    for &(bj, kj, qj) in &terms[j] {
                        if bi == bj {
                            value += qi * qj * inverses[bi][(ki, kj)];
                        }
                    }
                }
                out[(i, j)] = value;
                out[(j, i)] = value;
            }
        }
        out
    }
}

impl ColumnSolve for MirrorFactor {
    /// `A^-1 b` per column: to coordinates, a solve per block, back.
    fn solve_columns_in_place(&self, mut b: MatMut<'_, f64>) {
        if self.blocks.len() == 1 {
            return self.blocks[0].solve_columns_in_place(b);
        }
        let n = self.basis.dim();
        let (mut x, mut t) = (vec![0.0; n], vec![0.0; n]);
        let mut coordinates = Mat::<f64>::zeros(n, b.ncols());
        for c in 0..b.ncols() {
            x.iter_mut().enumerate().for_each(|(r, v)| *v = b[(r, c)]);
            self.basis.to_coordinates(&x, &mut t);
            coordinates
                .col_mut(c)
                .iter_mut()
                .zip(&t)
                .for_each(|(o, v)| *o = *v);
        }
        for (range, factor) in self.basis.blocks().iter().zip(&self.blocks) {
            factor
                .solve_columns_in_place(coordinates.as_mut().subrows_mut(range.start, range.len()));
        }
        for c in 0..b.ncols() {
            t.iter_mut()
                .zip(coordinates.col(c).iter())
                .for_each(|(o, v)| *o = *v);
            self.basis.to_dofs(&t, &mut x);
            x.iter().enumerate().for_each(|(r, v)| b[(r, c)] = *v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::bridge::SpanModel;
    use crate::model::plate::{PlateParameters, PlateSpan};
    use faer::linalg::solvers::Solve;

    fn plate(nodes_x: usize, nodes_y: usize) -> PlateSpan {
        PlateSpan::new(PlateParameters {
            nodes_x,
            nodes_y,
            ..PlateParameters::paper()
        })
        .unwrap()
    }

    #[test]
    fn the_paper_plate_keeps_its_mirror_across_the_width_and_a_wrong_sign_breaks_it() {
        let span = PlateSpan::new(PlateParameters::paper()).unwrap();
        let mirror = span.mirror().unwrap();
        let k = symmetry_error(span.stiffness(), &mirror);
        let m = symmetry_error(span.mass(), &mirror);
        assert!(k < 1e-12 && m < 1e-12, "K {k:e}, M {m:e}");
        // theta_y taken as even: the check must fail by far.
        let wrong: Vec<(usize, f64)> = mirror.iter().map(|&(e, _)| (e, 1.0)).collect();
        assert!(symmetry_error(span.stiffness(), &wrong) > 1e-3);
    }

    /// An entry whose mirror image is not stored counts in full: on a 3 x 3
    /// matrix mirrored by `0 <-> 2`, `A[0, 1] = 2` has no `A[2, 1]`.
    #[test]
    fn an_entry_without_its_image_breaks_the_symmetry() {
        let matrix = |entries: &[(usize, usize, f64)]| {
            let triplets: Vec<_> = entries
                .iter()
                .map(|&(i, j, v)| faer::sparse::Triplet::new(i, j, v))
                .collect();
            SparseColMat::<usize, f64>::try_new_from_triplets(3, 3, &triplets).unwrap()
        };
        let mirror = [(2, 1.0), (1, 1.0), (0, 1.0)];
        let mut entries = vec![
            (0, 0, 4.0),
            (2, 2, 4.0),
            (1, 1, 1.0),
            (0, 1, 2.0),
            (1, 0, 2.0),
        ];
        assert_eq!(symmetry_error(&matrix(&entries), &mirror), 0.5);
        entries.extend([(2, 1, 2.0), (1, 2, 2.0)]);
        assert_eq!(symmetry_error(&matrix(&entries), &mirror), 0.0);
    }

    #[test]
    fn the_mirror_basis_is_orthonormal_and_its_blocks_solve_like_the_full_matrix() {
        for (nodes_x, nodes_y) in [(9, 7), (9, 6)] {
            let span = plate(nodes_x, nodes_y);
            let n = span.dofs();
            let mirror = span.mirror().unwrap();
            let basis = MirrorBasis::new(&mirror).unwrap();
            assert_eq!(basis.blocks().len(), 2);
            assert_eq!(basis.blocks().iter().map(|r| r.len()).sum::<usize>(), n);
            // Q^T Q = I: to coordinates and back is the identity.
            let x: Vec<f64> = (0..n).map(|i| (0.7 * i as f64).sin()).collect();
            let (mut t, mut back) = (vec![0.0; n], vec![0.0; n]);
            basis.to_coordinates(&x, &mut t);
            basis.to_dofs(&t, &mut back);
            let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
            assert!((norm(&t) - norm(&x)).abs() < 1e-13 * norm(&x));
            assert!(x.iter().zip(&back).all(|(a, b)| (a - b).abs() < 1e-14));
            // (Q diag(A_e, A_o)^-1 Q^T) b = A^-1 b against a dense LU of A.
            let a =
                crate::solver::linear::linear_combination(1.0, span.stiffness(), 1e5, span.mass());
            let terms = [(1.0, span.stiffness()), (1e5, span.mass())];
            let blocks: Vec<_> = (0..2).map(|b| basis.diagonal_block(b, &terms)).collect();
            let b = x;
            basis.to_coordinates(&b, &mut t);
            for (range, block) in basis.blocks().iter().zip(&blocks) {
                let dense = block.to_dense();
                let solved =
                    dense
                        .partial_piv_lu()
                        .solve(faer::Mat::from_fn(range.len(), 1, |i, _| {
                            t[range.start + i]
                        }));
                for i in 0..range.len() {
                    t[range.start + i] = solved[(i, 0)];
                }
            }
            let mut split = vec![0.0; n];
            basis.to_dofs(&t, &mut split);
            let full = a
                .to_dense()
                .partial_piv_lu()
                .solve(faer::Mat::from_fn(n, 1, |i, _| b[i]));
            let full: Vec<f64> = (0..n).map(|i| full[(i, 0)]).collect();
            let error: Vec<f64> = split.iter().zip(&full).map(|(s, f)| s - f).collect();
            assert!(
                norm(&error) < 1e-10 * norm(&full),
                "{nodes_x} x {nodes_y}: {:e} of {:e}",
                norm(&error),
                norm(&full)
            );
        }
    }

    /// `MirrorFactor` against a dense inverse of `K`: solves, and the block
    /// of the inverse on two mirrored lines' DOFs, on a plate with a centre
    /// row (self-mirrored DOFs) and one whose blocks are factored supernodally.
    #[test]
    fn the_mirror_factor_solves_and_inverts_on_a_band_like_a_dense_inverse() {
        for (nodes_x, nodes_y) in [(9, 7), (33, 14)] {
            let span = plate(nodes_x, nodes_y);
            let n = span.dofs();
            let basis = span_basis(&span);
            assert_eq!(
                basis.blocks().len(),
                2,
                "{nodes_x} x {nodes_y} has a mirror"
            );
            let factor = MirrorFactor::new(span.stiffness(), basis).unwrap();
            let inverse = span
                .stiffness()
                .to_dense()
                .partial_piv_lu()
                .solve(Mat::<f64>::identity(n, n));
            let scale = inverse.norm_max();

            let b = Mat::<f64>::from_fn(n, 3, |i, c| ((0.3 + c as f64) * i as f64).sin());
            let mut x = b.clone();
            factor.solve_columns_in_place(x.as_mut());
            let error = (&x - &inverse * &b).norm_max();
            assert!(
                error < 1e-9 * (&inverse * &b).norm_max(),
                "solve: {error:e}"
            );

            let width = PlateParameters::paper().width;
            let mut dofs: Vec<usize> = [0.3 * width, 0.7 * width]
                .iter()
                .flat_map(|&y| span.line_dofs(y))
                .collect();
            dofs.sort_unstable();
            dofs.dedup();
            let block = factor.inverse_block(&dofs);
            for (i, &di) in dofs.iter().enumerate() {
                for (j, &dj) in dofs.iter().enumerate() {
                    assert_eq!(block[(i, j)], block[(j, i)], "exactly symmetric");
                    let error = (block[(i, j)] - inverse[(di, dj)]).abs();
                    assert!(error < 1e-9 * scale, "({di}, {dj}): {error:e} of {scale:e}");
                }
            }
            // Two factors of about half the size and bandwidth each.
            let whole = SymmetricFactor::new(span.stiffness(), ORDERING).unwrap();
            assert!(factor.len_values() < whole.len_values() * 3 / 5);
        }
    }
}
