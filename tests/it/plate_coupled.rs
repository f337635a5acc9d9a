//! The plate span in the solver's terms: plate against beam, symmetry of a
//! coupled run, default probes (MODEL.md, Plate model; issue "The plate bridge").

use tbis::model::beam::{BeamParameters, BeamSpan};
use tbis::model::bridge::SpanModel;
use tbis::model::plate::{PlateParameters, PlateSpan};
use tbis::solver::linear::{Ordering, SymmetricFactor};
use tbis::solver::{Control, simulate};
use tbis::spec::Spec;

const E: f64 = 3.451e10;
const NU: f64 = 0.2;

fn paper_plate(nodes_y: usize, nodes_x: usize) -> PlateSpan {
    PlateSpan::new(PlateParameters {
        length: 32.0,
        width: 13.0,
        thickness: 2.6,
        youngs_modulus: E,
        poisson_ratio: NU,
        density: 2650.0,
        nodes_x,
        nodes_y,
        support_factor: 2.4,
        rbf_alpha: 1.0,
        rbf_q: 1.03,
        gauss_points: 4,
        reduced_shear: false,
    })
    .unwrap()
}

/// Static mid-span deflection of `span` under `total` N spread uniformly over
/// the mid-span line (trapezoidal weights on `n` points), averaged over the
/// same points.
fn width_averaged_midspan_deflection(span: &dyn SpanModel, n: usize, total: f64) -> f64 {
    let ys: Vec<f64> = (0..n)
        .map(|i| span.width() * i as f64 / (n - 1) as f64)
        .collect();
    let weight = |i: usize| if i == 0 || i + 1 == n { 0.5 } else { 1.0 } / (n - 1) as f64;
    let mut f = vec![0.0; span.dofs()];
    let mut row = Vec::new();
    for (i, &y) in ys.iter().enumerate() {
        span.deflection_row(span.length() / 2.0, y, &mut row)
            .unwrap();
        for &(dof, v) in &row {
            f[dof] -= total * weight(i) * v;
        }
    }
    SymmetricFactor::new(span.stiffness(), Ordering::Amd)
        .unwrap()
        .solve_in_place(&mut f);
    ys.iter()
        .enumerate()
        .map(|(i, &y)| {
            span.deflection_row(span.length() / 2.0, y, &mut row)
                .unwrap();
            weight(i) * row.iter().map(|&(d, v)| v * f[d]).sum::<f64>()
        })
        .sum()
}

#[test]
fn plate_under_a_line_load_deflects_like_the_beam_plus_shear_minus_poisson() {
    // Beam: w = F L^3 / (48 EI). The Mindlin plate adds shear deflection,
    // w_s / w_b = E h^2 / (k G L^2) = 1.9 % here, and its plate rigidity
    // E h^3 / (12 (1 - nu^2)) stiffens it by up to 1 / (1 - nu^2) = 4.2 %
    // (fully in cylindrical bending; less, as free edges curl anticlastically).
    // So plate / beam must lie in [(1 - nu^2)(1 + s), 1 + s].
    let total = 1.0e6;
    let beam = BeamSpan::new(BeamParameters::rectangular(32.0, 13.0, 2.6, E, 2650.0, 64));
    let w_beam = width_averaged_midspan_deflection(&beam, 2, total);
    let exact_beam = -total * 32f64.powi(3) / (48.0 * beam.params().flexural_rigidity);
    assert!(((w_beam - exact_beam) / exact_beam).abs() < 1e-10);

    let plate = paper_plate(14, 33);
    let w_plate = width_averaged_midspan_deflection(&plate, 14, total);
    let g = E / (2.0 * (1.0 + NU));
    let shear = E * 2.6f64.powi(2) / (5.0 / 6.0 * g * 32f64.powi(2));
    let ratio = w_plate / w_beam;
    let (low, high) = ((1.0 - NU * NU) * (1.0 + shear), 1.0 + shear);
    assert!(
        (low - 0.005..=high + 0.005).contains(&ratio),
        "plate/beam = {ratio:.4}, expected in [{low:.4}, {high:.4}]"
    );
}

#[test]
fn a_train_on_the_centre_line_gives_a_response_symmetric_across_the_width() {
    // Both rails on y = b/2 and identical profiles: every mid-span probe at y must
    // match its mirror at b - y at every step, to round-off of the solver.
    let spec = Spec::parse(
        br#"{"bridge": {"model": "plate", "plate": {"nodes_y": 7, "nodes_x": 17}},
             "track": {"rail_y": [6.5, 6.5]},
             "train": {"cars": 2},
             "analysis": {"dx": 0.25, "lead_in": 5, "lead_out": 5}}"#,
    )
    .unwrap();
    let out = simulate(&spec, &mut |_| Control::Continue).unwrap();
    let displacement = &out.series[0];
    let n = displacement.columns.len();
    assert_eq!(n, 7, "default probes: one per node line across the width");
    let peak = out.results.summary.min_bridge_displacement.abs();
    for i in 0..n / 2 {
        let (a, b) = (&displacement.columns[i], &displacement.columns[n - 1 - i]);
        assert!((a.probe.unwrap().y + b.probe.unwrap().y - 13.0).abs() < 1e-12);
        let worst = a
            .values
            .iter()
            .zip(&b.values)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9 * peak,
            "probes {i} and {}: {worst} m",
            n - 1 - i
        );
    }
}
