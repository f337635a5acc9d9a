//! Radial point interpolation (RPIM) shape functions with a multiquadric
//! radial basis and a complete quadratic polynomial basis (paper Eqs. 18–32,
//! MODEL.md "RPIM shape functions").
//!
//! For a support set `Q` of `n` nodes the moment matrix is
//! `G = [[R_Q, P], [P^T, 0]]` (paper Eq. 24), and `Phi(x)` is the first `n`
//! entries of `G^-1 [R(x); p(x)]` (Eq. 30; `G` is symmetric, so this is
//! Eqs. 27–30 without forming `G_a`, `G_b`). Derivatives use the right-hand
//! side `[R_,x(x); p_,x(x)]` (Eq. 31).
//!
//! Coordinates are local and scaled: shifted to the centroid of the support
//! and divided by `d_c`. MODEL.md asks for the shift to the evaluation point;
//! shifting to any fixed point is the same shape function (a quadratic basis
//! shifted and scaled spans the same space, and `Phi` depends only on that
//! space), and the centroid makes `G` a function of the support set alone, so
//! one factorisation serves every point with that support. Scaling `R` by
//! `d_c^(-2q)` does not change `Phi` either (the `b` part of Eq. 24 scales
//! inversely) and keeps `G` of order one.

use nalgebra::{DMatrix, DVector};

use super::grid::{NodeGrid, SupportWindow};

/// Monomials of the complete quadratic basis `[1, x, y, x^2, xy, y^2]`
/// (paper Eq. 19).
pub const POLY_TERMS: usize = 6;

/// Smallest ratio of the smallest to the largest LU pivot of `G` accepted as
/// non-singular. A rank-deficient `P` (collinear supports) gives ratios of
/// order 1e-16; healthy multiquadric moment matrices are above 1e-8.
const PIVOT_RATIO_LIMIT: f64 = 1e-12;

/// The multiquadric `R(r) = (r^2 + (alpha_c d_c)^2)^q` (paper Eq. 21).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Multiquadric {
    /// `alpha_c`, dimensionless (paper: 1.0).
    pub alpha: f64,
    /// `q`, not an integer (paper: 1.03).
    pub q: f64,
    /// `d_c`, the average nodal spacing, m.
    pub d_c: f64,
}

/// Shape functions of one point over its support nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeFunctions {
    /// Node numbers of the support, grid order (`ix * nodes_y + iy`).
    pub nodes: Vec<usize>,
    /// `Phi_I(x)`, dimensionless.
    pub phi: Vec<f64>,
    /// `Phi_I,x`, 1/m.
    pub dphi_dx: Vec<f64>,
    /// `Phi_I,y`, 1/m.
    pub dphi_dy: Vec<f64>,
}

/// Why a moment matrix could not be built; the caller adds the point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MomentFailure {
    TooFewNodes(usize),
    Singular,
}

/// The LU factorisation of the moment matrix `G` of one support set, with
/// the support's nodes in scaled local coordinates.
#[derive(Debug, Clone)]
pub struct MomentFactor {
    nodes: Vec<usize>,
    /// Scaled local coordinates `((x_I - x_c) / d_c, (y_I - y_c) / d_c)`.
    local: Vec<(f64, f64)>,
    /// Support centroid `(x_c, y_c)`, m.
    centre: (f64, f64),
    lu: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
}

impl MomentFactor {
    /// Builds and factors `G` for the nodes of `window`.
    pub fn new(
        grid: &NodeGrid,
        window: SupportWindow,
        rbf: &Multiquadric,
    ) -> Result<Self, MomentFailure> {
        let nodes = window.nodes(grid);
        let n = nodes.len();
        if n < POLY_TERMS {
            return Err(MomentFailure::TooFewNodes(n));
        }
        let centre = (
            0.5 * (window.ix0 + window.ix1) as f64 * grid.dx,
            0.5 * (window.iy0 + window.iy1) as f64 * grid.dy,
        );
        let local: Vec<(f64, f64)> = nodes
            .iter()
            .map(|&node| {
                let (x, y) = grid.position(node);
                ((x - centre.0) / rbf.d_c, (y - centre.1) / rbf.d_c)
            })
            .collect();
        let a2 = rbf.alpha * rbf.alpha;
        let mut g = DMatrix::<f64>::zeros(n + POLY_TERMS, n + POLY_TERMS);
        for (i, &(xi, yi)) in local.iter().enumerate() {
            for (j, &(xj, yj)) in local.iter().enumerate() {
                let r2 = (xi - xj).powi(2) + (yi - yj).powi(2);
                g[(i, j)] = (r2 + a2).powf(rbf.q);
            }
            for (t, p) in monomials(xi, yi).into_iter().enumerate() {
                g[(i, n + t)] = p;
                g[(n + t, i)] = p;
            }
        }
        let lu = g.lu();
        let pivots = lu.u().diagonal().map(f64::abs);
        let (smallest, largest) = (pivots.min(), pivots.max());
        if !(smallest.is_finite() && largest.is_finite()) || smallest <= PIVOT_RATIO_LIMIT * largest
        {
            return Err(MomentFailure::Singular);
        }
        Ok(Self {
            nodes,
            local,
            centre,
            lu,
        })
    }

    pub fn nodes(&self) -> &[usize] {
        &self.nodes
    }

    /// `Phi(x, y)` over the support nodes (paper Eq. 30), back-substitution only.
    pub fn phi(&self, x: f64, y: f64, rbf: &Multiquadric) -> Result<Vec<f64>, MomentFailure> {
        let (xi, eta) = self.to_local(x, y, rbf);
        let n = self.nodes.len();
        let a2 = rbf.alpha * rbf.alpha;
        let mut rhs = DVector::<f64>::zeros(n + POLY_TERMS);
        for (i, &(xn, yn)) in self.local.iter().enumerate() {
            rhs[i] = ((xi - xn).powi(2) + (eta - yn).powi(2) + a2).powf(rbf.q);
        }
        for (t, p) in monomials(xi, eta).into_iter().enumerate() {
            rhs[n + t] = p;
        }
        if !self.lu.solve_mut(&mut rhs) {
            return Err(MomentFailure::Singular);
        }
        finite(rhs.as_slice()[..n].to_vec())
    }

    /// `Phi`, `Phi_,x`, `Phi_,y` at `(x, y)` (paper Eqs. 30–32).
    pub fn shape_functions(
        &self,
        x: f64,
        y: f64,
        rbf: &Multiquadric,
    ) -> Result<ShapeFunctions, MomentFailure> {
        let (xi, eta) = self.to_local(x, y, rbf);
        let n = self.nodes.len();
        let a2 = rbf.alpha * rbf.alpha;
        let mut rhs = DMatrix::<f64>::zeros(n + POLY_TERMS, 3);
        for (i, &(xn, yn)) in self.local.iter().enumerate() {
            let s = (xi - xn).powi(2) + (eta - yn).powi(2) + a2;
            let r = s.powf(rbf.q);
            // dR/dxi = 2 q s^(q-1) (xi - xi_I), Eq. 32 with r_,x = (x - x_I) / r.
            let dr = 2.0 * rbf.q * r / s;
            rhs[(i, 0)] = r;
            rhs[(i, 1)] = dr * (xi - xn);
            rhs[(i, 2)] = dr * (eta - yn);
        }
        let p = monomials(xi, eta);
        let p_xi = [0.0, 1.0, 0.0, 2.0 * xi, eta, 0.0];
        let p_eta = [0.0, 0.0, 1.0, 0.0, xi, 2.0 * eta];
        for t in 0..POLY_TERMS {
            rhs[(n + t, 0)] = p[t];
            rhs[(n + t, 1)] = p_xi[t];
            rhs[(n + t, 2)] = p_eta[t];
        }
        if !self.lu.solve_mut(&mut rhs) {
            return Err(MomentFailure::Singular);
        }
        // d/dx = (1 / d_c) d/dxi.
        let scale = 1.0 / rbf.d_c;
        Ok(ShapeFunctions {
            nodes: self.nodes.clone(),
            phi: finite(rhs.column(0).rows(0, n).iter().copied().collect())?,
            dphi_dx: finite(rhs.column(1).rows(0, n).iter().map(|v| v * scale).collect())?,
            dphi_dy: finite(rhs.column(2).rows(0, n).iter().map(|v| v * scale).collect())?,
        })
    }

    fn to_local(&self, x: f64, y: f64, rbf: &Multiquadric) -> (f64, f64) {
        ((x - self.centre.0) / rbf.d_c, (y - self.centre.1) / rbf.d_c)
    }
}

fn monomials(x: f64, y: f64) -> [f64; POLY_TERMS] {
    [1.0, x, y, x * x, x * y, y * y]
}

/// A last guard: a non-finite shape function is reported, never returned.
fn finite(values: Vec<f64>) -> Result<Vec<f64>, MomentFailure> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(values)
    } else {
        Err(MomentFailure::Singular)
    }
}
