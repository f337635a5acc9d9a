//! What the coupled solver needs of a bridge model (MODEL.md, Bridge): one
//! span's constant matrices and the interpolation of its deflection. A bridge
//! is `spans` identical, unconnected copies of that span, so the solver factors
//! one span and reuses it (the beam and the plate both implement `SpanModel`).

use faer::sparse::SparseColMat;

/// Errors a bridge model reports for points it cannot interpolate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BridgeError {
    #[error(
        "point (x = {x} m, y = {y} m) is outside the span (length {length} m, width {width} m)"
    )]
    OutsideSpan {
        x: f64,
        y: f64,
        length: f64,
        width: f64,
    },
    #[error(
        "the support domain of point (x = {x} m, y = {y} m) holds {nodes} nodes; RPIM with a quadratic basis needs at least 6: increase support_factor"
    )]
    SupportTooSmall { x: f64, y: f64, nodes: usize },
    #[error(
        "the RPIM moment matrix at point (x = {x} m, y = {y} m) is singular: change support_factor, rbf_alpha or rbf_q"
    )]
    SingularMoment { x: f64, y: f64 },
    #[error("the {matrix} matrix of a span is not positive definite: {detail}")]
    NotPositiveDefinite {
        matrix: &'static str,
        detail: String,
    },
}

/// A row of interpolation coefficients over a span's free DOFs:
/// `w(x, y) = sum of value * u[dof]`.
pub type InterpolationRow = Vec<(usize, f64)>;

/// One simply supported span, its essential conditions already removed.
pub trait SpanModel: Send + Sync {
    /// Free DOFs of one span.
    fn dofs(&self) -> usize;
    /// Stiffness `K` of one span, full symmetric storage (both triangles), N/m.
    fn stiffness(&self) -> &SparseColMat<usize, f64>;
    /// Consistent mass `M` of one span, same storage, kg.
    fn mass(&self) -> &SparseColMat<usize, f64>;
    /// Span length, m.
    fn length(&self) -> f64;
    /// Deck width, m.
    fn width(&self) -> f64;
    /// Coefficients of the vertical deflection at `(x, y)` of the span
    /// (`0 <= x <= length`, `0 <= y <= width`); `row` is cleared first.
    fn deflection_row(&self, x: f64, y: f64, row: &mut InterpolationRow)
    -> Result<(), BridgeError>;
    /// The DOFs of [`Self::deflection_row`] at `(x, y)`, in its order,
    /// without its values (`dofs` is cleared first): where the
    /// interpolation's support changes is found from these alone.
    fn deflection_dofs(&self, x: f64, y: f64, dofs: &mut Vec<usize>) -> Result<(), BridgeError> {
        let mut row = InterpolationRow::new();
        self.deflection_row(x, y, &mut row)?;
        dofs.clear();
        dofs.extend(row.iter().map(|&(d, _)| d));
        Ok(())
    }
    /// Whether [`Self::deflection_row`] is the same at every `y` (a beam:
    /// both rails map onto its axis), so that two points at one `x` are one
    /// point of the deck.
    fn uniform_across(&self) -> bool {
        false
    }
    /// Every DOF a deflection row on the line `y = const` can touch, sorted:
    /// the solver precomputes the response to unit loads on these DOFs.
    fn line_dofs(&self, y: f64) -> Vec<usize>;
    /// Lateral positions of the default probes on the mid-span line, increasing.
    fn default_probe_ys(&self) -> Vec<f64>;
    /// A reflection of the span onto itself that its discretisation keeps,
    /// if it has one: `mirror[d] = (e, sign)` when the reflection carries
    /// DOF `d` onto `sign` (±1) times DOF `e`, an involution. The solver
    /// checks `P K P^T = K` and `P M P^T = M` itself before it splits its
    /// systems into their symmetric and antisymmetric parts.
    fn mirror(&self) -> Option<Vec<(usize, f64)>> {
        None
    }
}
