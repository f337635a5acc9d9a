//! A span without [`SpanModel`]'s optional shortcuts: no mirror, and not
//! uniform across. A solver must answer the same on it as on the span
//! itself (the shortcuts change the work, not the result), which tests check.

use faer::sparse::SparseColMat;

use crate::model::bridge::{BridgeError, InterpolationRow, SpanModel};

/// `span` with the defaults of every optional [`SpanModel`] method.
pub struct PlainSpan<'a>(pub &'a dyn SpanModel);

impl SpanModel for PlainSpan<'_> {
    fn dofs(&self) -> usize {
        self.0.dofs()
    }
    fn stiffness(&self) -> &SparseColMat<usize, f64> {
        self.0.stiffness()
    }
    fn mass(&self) -> &SparseColMat<usize, f64> {
        self.0.mass()
    }
    fn length(&self) -> f64 {
        self.0.length()
    }
    fn width(&self) -> f64 {
        self.0.width()
    }
    fn deflection_row(
        &self,
        x: f64,
        y: f64,
        row: &mut InterpolationRow,
    ) -> Result<(), BridgeError> {
        self.0.deflection_row(x, y, row)
    }
    fn line_dofs(&self, y: f64) -> Vec<usize> {
        self.0.line_dofs(y)
    }
    fn default_probe_ys(&self) -> Vec<f64> {
        self.0.default_probe_ys()
    }
}
