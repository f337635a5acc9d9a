//! Reissner–Mindlin plate span discretised by RPIM (MODEL.md "Plate model"
//! and "RPIM shape functions"; paper sections 3–4).
//!
//! [`PlateSpan`] is built from plain [`PlateParameters`] (the solver maps the
//! job spec onto them) and implements [`SpanModel`]: bending DOFs
//! `(w, theta_x, theta_y)` per node, the simple supports at `x = 0` and
//! `x = L` removed, stiffness and consistent mass in full symmetric sparse
//! storage.
//!
//! Errata applied (MODEL.md "Known errata"): the twist curvature is
//! `theta_x,y + theta_y,x` (Eq. 12), `B_II`/`B_III` as corrected for
//! Eqs. (36)–(37), section integrals over `[-h/2, h/2]` (Eq. 17).

mod assembly;
mod grid;
mod quadrature;
mod rpim;

use std::collections::HashMap;
use std::sync::{Arc, RwLock};

use faer::sparse::SparseColMat;

pub use assembly::{DofLayout, Field, Supports};
pub use grid::{NodeGrid, SupportWindow};
pub use quadrature::gauss_legendre;
pub use rpim::{Multiquadric, ShapeFunctions};

use crate::model::bridge::{BridgeError, InterpolationRow, SpanModel};
use assembly::{Assembled, AssemblyFailure, Discretisation, Section};
use rpim::{MomentFactor, MomentFailure};

/// Physical and discretisation parameters of one plate span, SI units.
///
/// Preconditions (checked by the job-spec validation, asserted here):
/// positive dimensions and material constants, `0 <= poisson_ratio < 0.5`,
/// `nodes_x, nodes_y >= 2`, `gauss_points >= 1`, `support_factor > 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateParameters {
    /// Span `L` along x, m.
    pub length: f64,
    /// Deck width `b` along y, m.
    pub width: f64,
    /// Plate thickness `h`, m.
    pub thickness: f64,
    /// `E`, Pa.
    pub youngs_modulus: f64,
    /// `nu`.
    pub poisson_ratio: f64,
    /// `rho`, kg/m^3.
    pub density: f64,
    /// Nodes along the span (the paper's "65" of "27 x 65").
    pub nodes_x: usize,
    /// Nodes across the width (the paper's "27").
    pub nodes_y: usize,
    /// `chi`: the support rectangle has half-sizes `chi dx`, `chi dy`.
    pub support_factor: f64,
    /// `alpha_c` of the multiquadric (paper: 1.0).
    pub rbf_alpha: f64,
    /// `q` of the multiquadric (paper: 1.03).
    pub rbf_q: f64,
    /// `n_g`: Gauss points per direction per background cell (paper: 4).
    pub gauss_points: usize,
    /// Selective reduced integration: the shear term with one point per
    /// background cell (bending keeps `n_g x n_g`), against shear locking of
    /// thin decks (MODEL.md; the paper needs none for `W_t <= 7`). `n_g - 1`
    /// points do not relieve locking with RPIM shape functions at `n_g = 4`
    /// (`tests/it/plate.rs`, `thin_deck_locks_and_reduced_shear_integration_relieves_it`).
    pub reduced_shear: bool,
}

impl PlateParameters {
    /// The paper's deck (32 m x 13 m, `W_t = 5`: h = 2.6 m) on its 27 x 65
    /// grid with `chi = 2.4`, `alpha_c = 1`, `q = 1.03`, `n_g = 4`.
    pub fn paper() -> Self {
        Self {
            length: 32.0,
            width: 13.0,
            thickness: 2.6,
            youngs_modulus: 3.451e10,
            poisson_ratio: 0.2,
            density: 2650.0,
            nodes_x: 65,
            nodes_y: 27,
            support_factor: 2.4,
            rbf_alpha: 1.0,
            rbf_q: 1.03,
            gauss_points: 4,
            reduced_shear: false,
        }
    }
}

/// One simply supported RPIM plate span.
///
/// Shape-function cache: `deflection_row` and [`PlateSpan::shape_functions`]
/// look up the LU factorisation of the moment matrix `G` by the support
/// window (the node index rectangle of the point's support), building it on
/// first use under a write lock; every later point with the same support
/// pays only a back-substitution under a read lock. The cache is never
/// evicted: it holds one entry per window actually touched, which for a
/// contact line is about `2 nodes_x` windows (the window changes twice per
/// cell for `chi = 2.4`) of about 8 kB each: roughly 1 MB per rail at
/// 27 x 65. Assembly uses its own short-lived cache, so the Gauss
/// points do not fill this one.
pub struct PlateSpan {
    params: PlateParameters,
    disc: Discretisation,
    stiffness: SparseColMat<usize, f64>,
    mass: SparseColMat<usize, f64>,
    dof_of: Vec<Option<usize>>,
    cache: RwLock<HashMap<SupportWindow, Arc<MomentFactor>>>,
}

impl std::fmt::Debug for PlateSpan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlateSpan")
            .field("params", &self.params)
            .field("dofs", &self.stiffness.nrows())
            .finish_non_exhaustive()
    }
}

/// Relative slack for points on the boundary of the span.
const OUTSIDE_TOLERANCE: f64 = 1e-9;

impl PlateSpan {
    /// Discretises and assembles the span (paper Eqs. 33–43).
    ///
    /// Errors: [`BridgeError::SupportTooSmall`] or
    /// [`BridgeError::SingularMoment`] at the first Gauss point whose support
    /// cannot carry the quadratic basis.
    pub fn new(params: PlateParameters) -> Result<Self, BridgeError> {
        Self::with_supports(params, Supports::SimplySupported)
    }

    /// As [`PlateSpan::new`] with a choice of essential conditions:
    /// [`Supports::Free`] keeps every DOF (rigid-body and free-plate checks).
    pub fn with_supports(params: PlateParameters, supports: Supports) -> Result<Self, BridgeError> {
        assert!(
            params.nodes_x >= 2 && params.nodes_y >= 2,
            "a plate grid needs at least 2 x 2 nodes"
        );
        assert!(
            params.gauss_points >= 1,
            "at least one Gauss point per direction"
        );
        assert!(
            params.length > 0.0
                && params.width > 0.0
                && params.thickness > 0.0
                && params.support_factor > 0.0,
            "plate dimensions and support factor must be positive"
        );
        let grid = NodeGrid::new(params.length, params.width, params.nodes_x, params.nodes_y);
        let disc = Discretisation {
            grid,
            rbf: Multiquadric {
                alpha: params.rbf_alpha,
                q: params.rbf_q,
                // "Average nodal spacing" of a regular grid.
                d_c: 0.5 * (grid.dx + grid.dy),
            },
            support_factor: params.support_factor,
            gauss_points: params.gauss_points,
            shear_gauss_points: if params.reduced_shear {
                1
            } else {
                params.gauss_points
            },
            layout: DofLayout::BENDING,
        };
        let section = Section::new(
            params.thickness,
            params.youngs_modulus,
            params.poisson_ratio,
            params.density,
        );
        let Assembled {
            stiffness,
            mass,
            dof_of,
        } = assembly::assemble(&disc, &section, supports)
            .map_err(|AssemblyFailure { x, y, failure }| bridge_error(failure, x, y))?;
        Ok(Self {
            params,
            disc,
            stiffness,
            mass,
            dof_of,
            cache: RwLock::new(HashMap::new()),
        })
    }

    pub fn parameters(&self) -> &PlateParameters {
        &self.params
    }

    pub fn grid(&self) -> &NodeGrid {
        &self.disc.grid
    }

    /// The free DOF of `field` at `node`, `None` if removed by a support.
    pub fn dof(&self, node: usize, field: Field) -> Option<usize> {
        let layout = self.disc.layout;
        layout
            .offset(field)
            .and_then(|o| self.dof_of[node * layout.per_node() + o])
    }

    /// RPIM shape functions and first derivatives at `(x, y)` (paper Eqs.
    /// 30–32) over the support nodes of the point, in grid order.
    pub fn shape_functions(&self, x: f64, y: f64) -> Result<ShapeFunctions, BridgeError> {
        self.check_inside(x, y)?;
        let factor = self.factor(x, y)?;
        factor
            .shape_functions(x, y, &self.disc.rbf)
            .map_err(|f| bridge_error(f, x, y))
    }

    fn check_inside(&self, x: f64, y: f64) -> Result<(), BridgeError> {
        let (l, b) = (self.params.length, self.params.width);
        let inside = |v: f64, max: f64| {
            v >= -OUTSIDE_TOLERANCE * max && v <= max * (1.0 + OUTSIDE_TOLERANCE)
        };
        if inside(x, l) && inside(y, b) {
            Ok(())
        } else {
            Err(BridgeError::OutsideSpan {
                x,
                y,
                length: l,
                width: b,
            })
        }
    }

    fn factor(&self, x: f64, y: f64) -> Result<Arc<MomentFactor>, BridgeError> {
        let window = self.disc.grid.support(x, y, self.disc.support_factor);
        if let Some(f) = self
            .cache
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .get(&window)
        {
            return Ok(Arc::clone(f));
        }
        let factor = Arc::new(
            MomentFactor::new(&self.disc.grid, window, &self.disc.rbf)
                .map_err(|f| bridge_error(f, x, y))?,
        );
        self.cache
            .write()
            .unwrap_or_else(|e| e.into_inner())
            .insert(window, Arc::clone(&factor));
        Ok(factor)
    }
}

fn bridge_error(failure: MomentFailure, x: f64, y: f64) -> BridgeError {
    match failure {
        MomentFailure::TooFewNodes(nodes) => BridgeError::SupportTooSmall { x, y, nodes },
        MomentFailure::Singular => BridgeError::SingularMoment { x, y },
    }
}

impl SpanModel for PlateSpan {
    fn dofs(&self) -> usize {
        self.stiffness.nrows()
    }

    fn stiffness(&self) -> &SparseColMat<usize, f64> {
        &self.stiffness
    }

    fn mass(&self) -> &SparseColMat<usize, f64> {
        &self.mass
    }

    fn length(&self) -> f64 {
        self.params.length
    }

    fn width(&self) -> f64 {
        self.params.width
    }

    /// `Phi` of the point on the `w` DOFs of its support nodes; the removed
    /// `w` of supported nodes are zero and left out.
    fn deflection_row(
        &self,
        x: f64,
        y: f64,
        row: &mut InterpolationRow,
    ) -> Result<(), BridgeError> {
        row.clear();
        self.check_inside(x, y)?;
        let factor = self.factor(x, y)?;
        let phi = factor
            .phi(x, y, &self.disc.rbf)
            .map_err(|f| bridge_error(f, x, y))?;
        row.extend(
            factor
                .nodes()
                .iter()
                .zip(phi)
                .filter_map(|(&node, v)| self.dof(node, Field::W).map(|d| (d, v))),
        );
        Ok(())
    }

    /// The support window's free `w` DOFs, in the order of `deflection_row`
    /// (the window's nodes), without the shape functions.
    fn deflection_dofs(&self, x: f64, y: f64, dofs: &mut Vec<usize>) -> Result<(), BridgeError> {
        dofs.clear();
        self.check_inside(x, y)?;
        let grid = &self.disc.grid;
        let window = grid.support(x, y, self.disc.support_factor);
        dofs.extend(
            window
                .node_iter(grid)
                .filter_map(|node| self.dof(node, Field::W)),
        );
        Ok(())
    }

    /// The free `w` DOFs of every node within `chi dy` of the line.
    fn line_dofs(&self, y: f64) -> Vec<usize> {
        let grid = &self.disc.grid;
        let window = grid.support(0.0, y, self.disc.support_factor);
        let mut dofs: Vec<usize> = (0..grid.nodes_x)
            .flat_map(|ix| (window.iy0..=window.iy1).map(move |iy| grid.node(ix, iy)))
            .filter_map(|node| self.dof(node, Field::W))
            .collect();
        dofs.sort_unstable();
        dofs
    }

    /// The reflection across the centre line `y = width / 2`: node
    /// `(ix, iy)` onto `(ix, nodes_y - 1 - iy)`. The deflection `w`, the
    /// in-plane `u` and `theta_x` (about +y, paired with the slope along x)
    /// keep their sign; `v` and `theta_y` (about -x, paired with the slope
    /// across) change it. The grid, its support rectangles, the Gauss points
    /// and the supports are all symmetric about that line.
    fn mirror(&self) -> Option<Vec<(usize, f64)>> {
        let grid = &self.disc.grid;
        let mut mirror = vec![(usize::MAX, 0.0); self.dofs()];
        for node in 0..grid.node_count() {
            let (ix, iy) = grid.indices(node);
            let image = grid.node(ix, grid.nodes_y - 1 - iy);
            for &field in self.disc.layout.fields() {
                let sign = match field {
                    Field::W | Field::U | Field::ThetaX => 1.0,
                    Field::V | Field::ThetaY => -1.0,
                };
                match (self.dof(node, field), self.dof(image, field)) {
                    (Some(d), Some(e)) => mirror[d] = (e, sign),
                    (None, None) => {}
                    _ => return None,
                }
            }
        }
        Some(mirror)
    }

    /// The y of every node line across the width.
    fn default_probe_ys(&self) -> Vec<f64> {
        let grid = &self.disc.grid;
        (0..grid.nodes_y).map(|iy| iy as f64 * grid.dy).collect()
    }
}

#[cfg(test)]
mod tests;
