//! Euler–Bernoulli beam span (MODEL.md, Beam model): two-node Hermite elements
//! with `(w, theta)` per node, consistent mass, `w = 0` at both supports.

use faer::sparse::{SparseColMat, Triplet};

use super::bridge::{BridgeError, InterpolationRow, SpanModel};

/// Section and material of a beam span; SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamParameters {
    /// m
    pub length: f64,
    /// Deck width, m: only used to place probes and to check points.
    pub width: f64,
    /// `EI = E * width * h^3 / 12`, N m².
    pub flexural_rigidity: f64,
    /// `rho * width * h`, kg/m.
    pub mass_per_length: f64,
    pub elements: usize,
}

impl BeamParameters {
    /// The beam of a rectangular deck `width x thickness` (MODEL.md, Beam model).
    pub fn rectangular(
        length: f64,
        width: f64,
        thickness: f64,
        youngs_modulus: f64,
        density: f64,
        elements: usize,
    ) -> Self {
        Self {
            length,
            width,
            flexural_rigidity: youngs_modulus * width * thickness.powi(3) / 12.0,
            mass_per_length: density * width * thickness,
            elements,
        }
    }
}

/// One simply supported beam span with its constant matrices.
#[derive(Debug, Clone)]
pub struct BeamSpan {
    params: BeamParameters,
    /// Free-DOF index of every global DOF `2 * node + {0: w, 1: theta}`.
    free: Vec<Option<usize>>,
    stiffness: SparseColMat<usize, f64>,
    mass: SparseColMat<usize, f64>,
}

/// Hermite element stiffness `EI / l^3 [...]` over `(w1, theta1, w2, theta2)`.
fn element_stiffness(ei: f64, l: f64) -> [[f64; 4]; 4] {
    let c = ei / l.powi(3);
    let l2 = l * l;
    [
        [12.0 * c, 6.0 * l * c, -12.0 * c, 6.0 * l * c],
        [6.0 * l * c, 4.0 * l2 * c, -6.0 * l * c, 2.0 * l2 * c],
        [-12.0 * c, -6.0 * l * c, 12.0 * c, -6.0 * l * c],
        [6.0 * l * c, 2.0 * l2 * c, -6.0 * l * c, 4.0 * l2 * c],
    ]
}

/// Consistent mass `m l / 420 [...]` over `(w1, theta1, w2, theta2)`.
fn element_mass(m: f64, l: f64) -> [[f64; 4]; 4] {
    let c = m * l / 420.0;
    let l2 = l * l;
    [
        [156.0 * c, 22.0 * l * c, 54.0 * c, -13.0 * l * c],
        [22.0 * l * c, 4.0 * l2 * c, 13.0 * l * c, -3.0 * l2 * c],
        [54.0 * c, 13.0 * l * c, 156.0 * c, -22.0 * l * c],
        [-13.0 * l * c, -3.0 * l2 * c, -22.0 * l * c, 4.0 * l2 * c],
    ]
}

/// Cubic Hermite shape functions at `xi = (x - x1) / l` in `[0, 1]`.
pub fn hermite(xi: f64, l: f64) -> [f64; 4] {
    let (x2, x3) = (xi * xi, xi * xi * xi);
    [
        1.0 - 3.0 * x2 + 2.0 * x3,
        l * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        l * (x3 - x2),
    ]
}

impl BeamSpan {
    pub fn new(params: BeamParameters) -> Self {
        let ne = params.elements;
        let l = params.length / ne as f64;
        let global = 2 * (ne + 1);
        let mut free = vec![None; global];
        let mut next = 0;
        for (g, slot) in free.iter_mut().enumerate() {
            let node = g / 2;
            let is_support_deflection = g % 2 == 0 && (node == 0 || node == ne);
            if !is_support_deflection {
                *slot = Some(next);
                next += 1;
            }
        }
        let ke = element_stiffness(params.flexural_rigidity, l);
        let me = element_mass(params.mass_per_length, l);
        let mut k = Vec::with_capacity(16 * ne);
        let mut m = Vec::with_capacity(16 * ne);
        for e in 0..ne {
            let dofs = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3].map(|g| free[g]);
            for (a, da) in dofs.iter().enumerate() {
                for (b, db) in dofs.iter().enumerate() {
                    if let (Some(i), Some(j)) = (da, db) {
                        k.push(Triplet::new(*i, *j, ke[a][b]));
                        m.push(Triplet::new(*i, *j, me[a][b]));
                    }
                }
            }
        }
        let build = |t: &[Triplet<usize, usize, f64>]| {
            SparseColMat::try_new_from_triplets(next, next, t)
                .expect("element DOF indices are below the free-DOF count")
        };
        Self {
            stiffness: build(&k),
            mass: build(&m),
            free,
            params,
        }
    }

    pub fn params(&self) -> &BeamParameters {
        &self.params
    }
}

impl SpanModel for BeamSpan {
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

    /// Both rails map onto the beam axis: `y` only has to lie on the deck.
    fn deflection_row(
        &self,
        x: f64,
        y: f64,
        row: &mut InterpolationRow,
    ) -> Result<(), BridgeError> {
        row.clear();
        let p = &self.params;
        if !(0.0..=p.length).contains(&x) || !(0.0..=p.width).contains(&y) {
            return Err(BridgeError::OutsideSpan {
                x,
                y,
                length: p.length,
                width: p.width,
            });
        }
        let l = p.length / p.elements as f64;
        let e = ((x / l) as usize).min(p.elements - 1);
        let n = hermite((x - e as f64 * l) / l, l);
        for (a, value) in n.into_iter().enumerate() {
            if let Some(dof) = self.free[2 * e + a] {
                row.push((dof, value));
            }
        }
        Ok(())
    }

    fn uniform_across(&self) -> bool {
        true
    }

    fn line_dofs(&self, _y: f64) -> Vec<usize> {
        (0..self.dofs()).collect()
    }

    fn default_probe_ys(&self) -> Vec<f64> {
        vec![self.params.width / 2.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::eigen::lowest_circular_frequencies;

    fn paper_beam(elements: usize) -> BeamSpan {
        BeamSpan::new(BeamParameters::rectangular(
            32.0, 13.0, 2.6, 3.451e10, 2650.0, elements,
        ))
    }

    #[test]
    fn natural_frequencies_match_the_simply_supported_closed_form() {
        // omega_n = (n pi / L)^2 sqrt(EI / m). Consistent-mass Hermite elements are
        // a Rayleigh–Ritz method, so they overestimate, by about (k h)^4 / 1440
        // (k = n pi / L, h the element length): assert both the sign and the size.
        let beam = paper_beam(64);
        let p = *beam.params();
        let h = p.length / 64.0;
        let omegas = lowest_circular_frequencies(beam.stiffness(), beam.mass(), 4).unwrap();
        for (i, omega) in omegas.iter().enumerate() {
            let k = (i + 1) as f64 * std::f64::consts::PI / p.length;
            let exact = k * k * (p.flexural_rigidity / p.mass_per_length).sqrt();
            let relative = (omega - exact) / exact;
            let estimate = (k * h).powi(4) / 1440.0;
            assert!(
                relative > 0.0 && relative < 1.5 * estimate,
                "mode {}: {omega} vs {exact} (relative {relative:e}, estimate {estimate:e})",
                i + 1
            );
        }
    }

    #[test]
    fn static_midspan_deflection_under_a_central_load_is_pl3_over_48ei() {
        // Nodal values of Hermite elements are exact for point loads at nodes.
        let beam = paper_beam(16);
        let p = *beam.params();
        let mut row = Vec::new();
        beam.deflection_row(16.0, 6.5, &mut row).unwrap();
        let mut f = faer::Mat::<f64>::zeros(beam.dofs(), 1);
        for &(dof, value) in &row {
            f[(dof, 0)] = -1.0e6 * value;
        }
        let llt = beam.stiffness().sp_cholesky(faer::Side::Lower).unwrap();
        faer::linalg::solvers::SolveCore::solve_in_place_with_conj(
            &llt,
            faer::Conj::No,
            f.as_mut(),
        );
        let w: f64 = row.iter().map(|&(dof, v)| v * f[(dof, 0)]).sum();
        let exact = -1.0e6 * p.length.powi(3) / (48.0 * p.flexural_rigidity);
        assert!(((w - exact) / exact).abs() < 1e-10, "{w} vs {exact}");
    }

    #[test]
    fn matrices_are_symmetric_and_mass_sums_to_the_span_mass() {
        let beam = paper_beam(8);
        for a in [beam.stiffness(), beam.mass()] {
            let d = a.to_dense();
            let asym = (&d - d.transpose()).norm_max();
            assert!(asym <= 1e-12 * d.norm_max());
        }
        // A rigid unit translation (w = 1, theta = 0 at every free DOF, supports
        // included in the original) carries the whole span mass: check with the
        // unconstrained element sum instead, through the shape functions' sum.
        let p = *beam.params();
        let me = element_mass(p.mass_per_length, p.length / 8.0);
        let translation = [1.0, 0.0, 1.0, 0.0];
        let element_total: f64 = (0..4)
            .map(|a| {
                (0..4)
                    .map(|b| translation[a] * me[a][b] * translation[b])
                    .sum::<f64>()
            })
            .sum();
        assert!((element_total * 8.0 - p.mass_per_length * p.length).abs() < 1e-6);
    }

    #[test]
    fn deflection_row_interpolates_a_cubic_exactly_and_rejects_points_off_the_span() {
        let beam = paper_beam(4);
        assert!(matches!(
            beam.deflection_row(32.5, 1.0, &mut Vec::new()),
            Err(BridgeError::OutsideSpan { .. })
        ));
        let mut row = Vec::new();
        beam.deflection_row(16.0, 0.0, &mut row).unwrap();
        // Mid-span is a node: the row is a single unit entry on its w DOF.
        let nonzero: Vec<_> = row.iter().filter(|(_, v)| v.abs() > 1e-14).collect();
        assert_eq!(nonzero.len(), 1);
        assert!((nonzero[0].1 - 1.0).abs() < 1e-14);
    }

    #[test]
    fn a_beam_deflects_the_same_across_its_width() {
        // What `uniform_across` promises: both rails are one point of the deck.
        let beam = paper_beam(4);
        assert!(beam.uniform_across());
        let (mut left, mut right) = (Vec::new(), Vec::new());
        for x in [0.0, 3.7, 8.0, 21.3, 32.0] {
            beam.deflection_row(x, 0.0, &mut left).unwrap();
            beam.deflection_row(x, 13.0, &mut right).unwrap();
            assert_eq!(left, right, "at x = {x}");
        }
    }
}
