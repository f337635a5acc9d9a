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

use crate::model::bridge::InterpolationRow;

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

    /// The diagonal blocks of `Q^T (sum c A) Q` for the terms `(c, A)`,
    /// each numbered from 0. The blocks off the diagonal are zero when
    /// `P A P^T = A` and are left out.
    pub fn diagonal_blocks(
        &self,
        terms: &[(f64, &SparseColMat<usize, f64>)],
    ) -> Vec<SparseColMat<usize, f64>> {
        let mut sum = Vec::new();
        let mut seen = Vec::new();
        self.blocks
            .iter()
            .map(|range| {
                let n = range.len();
                sum.clear();
                sum.resize(n, 0.0);
                seen.clear();
                seen.resize(n, false);
                let mut col_ptr = Vec::with_capacity(n + 1);
                let mut row_idx = Vec::new();
                let mut values = Vec::new();
                let mut rows = Vec::new();
                col_ptr.push(0);
                for l in range.clone() {
                    for (d, ql) in self.coordinate[l].iter() {
                        for &(c, a) in terms {
                            let a = a.as_ref();
                            let range_d = a.col_range(d);
                            for (&i, &v) in
                                a.row_idx()[range_d.clone()].iter().zip(&a.val()[range_d])
                            {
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
            })
            .collect()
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

/// `max |A - P A P^T| / max |A|` for the signed involution `mirror`
/// (infinite if a column of `A` is not sorted, which the look-up needs).
pub fn symmetry_error(a: &SparseColMat<usize, f64>, mirror: &[(usize, f64)]) -> f64 {
    let a = a.as_ref();
    let column = |j: usize| {
        let range = a.col_range(j);
        (&a.row_idx()[range.clone()], &a.val()[range])
    };
    if !(0..a.ncols()).all(|j| column(j).0.is_sorted()) {
        return f64::INFINITY;
    }
    let mut largest = 0.0f64;
    let mut error = 0.0f64;
    for j in 0..a.ncols() {
        let (image_j, sj) = mirror[j];
        let (image_rows, image_values) = column(image_j);
        for (&i, &v) in column(j).0.iter().zip(column(j).1) {
            let (image_i, si) = mirror[i];
            let image = image_rows
                .binary_search(&image_i)
                .map_or(0.0, |p| image_values[p]);
            largest = largest.max(v.abs());
            error = error.max((v - si * sj * image).abs());
        }
    }
    error / largest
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
            let blocks = basis.diagonal_blocks(&[(1.0, span.stiffness()), (1e5, span.mass())]);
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
}
