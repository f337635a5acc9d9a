//! RPIM plate span against the Lévy SFSF oracle (`reference::levy`), on
//! coarse grids (MODEL.md "Plate model"; paper section 6). Grids are written
//! as the paper does, `nodes_y x nodes_x` (across x along).

use std::f64::consts::PI;
use std::time::Instant;

use faer::Col;
use faer::linalg::solvers::Solve;
use tbis::model::bridge::{InterpolationRow, SpanModel};
use tbis::model::plate::{PlateParameters, PlateSpan, gauss_legendre};
use tbis::reference::levy::{PatchLoad, Plate, Symmetry, Theory};
use tbis::solver::eigen::{dense_lowest, lowest_circular_frequencies, sparse_lowest};

/// The paper's deck (32 x 13 m, h = 2.6 m, chi = 2.4) on a `nodes_y x nodes_x` grid.
fn deck(nodes_y: usize, nodes_x: usize) -> PlateParameters {
    PlateParameters {
        nodes_x,
        nodes_y,
        ..PlateParameters::paper()
    }
}

fn oracle(p: &PlateParameters) -> Plate {
    Plate {
        length: p.length,
        width: p.width,
        thickness: p.thickness,
        youngs_modulus: p.youngs_modulus,
        poisson_ratio: p.poisson_ratio,
        density: p.density,
    }
}

/// The `count` lowest Lévy modes `(omega, m, symmetry)`.
fn levy_modes(p: &PlateParameters, theory: Theory, count: usize) -> Vec<(f64, usize, Symmetry)> {
    let plate = oracle(p);
    let mut top = 50.0;
    loop {
        let modes = plate.natural_frequencies(theory, top, 8, 4000);
        if modes.len() >= count {
            return modes
                .iter()
                .take(count)
                .map(|m| (m.omega, m.m, m.symmetry))
                .collect();
        }
        top *= 2.0;
    }
}

fn rpim_omegas(p: PlateParameters, count: usize) -> Vec<f64> {
    let span = PlateSpan::new(p).unwrap();
    lowest_circular_frequencies(span.stiffness(), span.mass(), count).expect("eigen")
}

fn relative_errors(rpim: &[f64], levy: &[(f64, usize, Symmetry)]) -> Vec<f64> {
    rpim.iter()
        .zip(levy)
        .map(|(a, b)| (a / b.0 - 1.0).abs())
        .collect()
}

#[test]
fn deck_frequencies_converge_to_levy() {
    // The two lowest modes are the first bending (m = 1, symmetric) and the
    // first torsion (m = 1, antisymmetric), the pair Rayleigh damping uses.
    let levy = levy_modes(&deck(9, 17), Theory::Mindlin, 2);
    assert_eq!((levy[0].1, levy[0].2), (1, Symmetry::Symmetric));
    assert_eq!((levy[1].1, levy[1].2), (1, Symmetry::Antisymmetric));
    let errors: Vec<Vec<f64>> = [(5, 9), (9, 17), (14, 33)]
        .into_iter()
        .map(|(ny, nx)| relative_errors(&rpim_omegas(deck(ny, nx), 2), &levy))
        .collect();
    println!("relative errors 5x9, 9x17, 14x33: {errors:?}");
    // Measured: 5x9 2.3 %, 3.0 %; 9x17 0.60 %, 0.76 %; 14x33 0.16 %, 0.33 %.
    for e in &errors[1] {
        assert!(*e < 0.01, "9x17 errors {:?}", errors[1]);
    }
    for mode in 0..2 {
        assert!(
            errors[0][mode] > errors[1][mode] && errors[1][mode] > errors[2][mode],
            "error does not decrease with refinement: {errors:?}"
        );
    }
}

/// Consistent load vector of a uniform pressure (N/m^2, downward) on a
/// patch: `f = -p int_patch Phi_w dA`, 4 x 4 Gauss points on cells of at
/// most 0.25 m.
fn patch_load_vector(span: &PlateSpan, load: &PatchLoad) -> Col<f64> {
    let mut f = Col::<f64>::zeros(span.dofs());
    let (xi, wi) = gauss_legendre(4);
    let cells_x = ((load.x1 - load.x0) / 0.25).ceil() as usize;
    let cells_y = ((load.y1 - load.y0) / 0.25).ceil() as usize;
    let (hx, hy) = (
        (load.x1 - load.x0) / cells_x as f64,
        (load.y1 - load.y0) / cells_y as f64,
    );
    let mut row = InterpolationRow::new();
    for cx in 0..cells_x {
        for cy in 0..cells_y {
            for (a, wa) in xi.iter().zip(&wi) {
                for (b, wb) in xi.iter().zip(&wi) {
                    let x = load.x0 + (cx as f64 + 0.5 * (1.0 + a)) * hx;
                    let y = load.y0 + (cy as f64 + 0.5 * (1.0 + b)) * hy;
                    span.deflection_row(x, y, &mut row).unwrap();
                    let weight = 0.25 * wa * wb * hx * hy * load.pressure;
                    for &(dof, phi) in &row {
                        f[dof] -= weight * phi;
                    }
                }
            }
        }
    }
    f
}

fn static_solution(span: &PlateSpan, f: &Col<f64>) -> Col<f64> {
    let llt = span.stiffness().sp_cholesky(faer::Side::Upper).unwrap();
    llt.solve(f)
}

fn deflection(span: &PlateSpan, u: &Col<f64>, x: f64, y: f64) -> f64 {
    let mut row = InterpolationRow::new();
    span.deflection_row(x, y, &mut row).unwrap();
    row.iter().map(|&(d, v)| v * u[d]).sum()
}

#[test]
fn static_patch_load_matches_levy_away_from_the_load() {
    // A 2 m x 2 m patch of 1 MPa at mid-span, centred on the deck (about the
    // weight of a bogie pair spread by the track).
    let params = deck(14, 33);
    let span = PlateSpan::new(params).unwrap();
    let load = PatchLoad {
        x0: 15.0,
        x1: 17.0,
        y0: 5.5,
        y1: 7.5,
        pressure: 1.0e6,
    };
    let u = static_solution(&span, &patch_load_vector(&span, &load));
    let plate = oracle(&params);
    for (x, y) in [
        (16.0, 0.0),
        (16.0, 13.0),
        (8.0, 6.5),
        (24.0, 2.0),
        (4.0, 11.0),
    ] {
        let rpim = deflection(&span, &u, x, y);
        let levy = plate.static_deflection(&load, x, y, 120, 120);
        println!("({x}, {y}): RPIM {rpim:e} Lévy {levy:e}");
        // Measured at 14x33: 0.24–0.39 % (RPIM slightly stiff).
        assert!(
            (rpim / levy - 1.0).abs() < 0.01,
            "({x}, {y}): RPIM {rpim:e} vs Lévy {levy:e}"
        );
    }
}

#[test]
fn thin_deck_locks_and_reduced_shear_integration_relieves_it() {
    // b / h = 260 on a coarse 9x17 grid, against the Kirchhoff Lévy values
    // (the Mindlin ones differ by < 0.11 % here). Measured errors of the two
    // lowest modes with n_g = 4 for bending:
    //   shear 4x4 (full)     +5.0 %  +7.0 %   <- locking
    //   shear 3x3            +7.1 %  +12.5 %  (n_g - 1 does not help)
    //   shear 1x1 (reduced)  ~0.3 %           (selective reduced integration)
    // The RPIM shape functions are not polynomials, so the shear rule has to
    // be coarse (one point per cell) before the constraint count drops enough.
    let thin = |reduced_shear| PlateParameters {
        thickness: 0.05,
        reduced_shear,
        ..deck(9, 17)
    };
    let kirchhoff = levy_modes(&thin(false), Theory::Kirchhoff, 2);
    let locked = relative_errors(&rpim_omegas(thin(false), 2), &kirchhoff);
    assert!(
        locked.iter().all(|&e| e > 0.03),
        "expected locking with full integration: {locked:?}"
    );
    let reduced = relative_errors(&rpim_omegas(thin(true), 2), &kirchhoff);
    assert!(
        reduced.iter().all(|&e| e < 0.01),
        "reduced shear integration must relieve locking: {reduced:?}"
    );
    // On the thick paper deck reduced integration must not add spurious soft
    // modes: its six lowest frequencies stay within 2 % of full integration.
    let full = rpim_omegas(deck(9, 17), 6);
    let reduced = rpim_omegas(
        PlateParameters {
            reduced_shear: true,
            ..deck(9, 17)
        },
        6,
    );
    for (f, r) in full.iter().zip(&reduced) {
        assert!(
            ((r - f) / f).abs() < 0.02,
            "full {full:?}, reduced {reduced:?}"
        );
    }
}

#[test]
fn centre_line_load_gives_a_symmetric_response() {
    let span = PlateSpan::new(deck(9, 17)).unwrap();
    let mut row = InterpolationRow::new();
    span.deflection_row(11.3, 6.5, &mut row).unwrap();
    let mut f = Col::<f64>::zeros(span.dofs());
    for &(d, v) in &row {
        f[d] = -1.0e5 * v;
    }
    let u = static_solution(&span, &f);
    for (x, y) in [(11.3, 0.0), (5.0, 2.2), (20.0, 4.9), (30.0, 1.0)] {
        let (a, b) = (
            deflection(&span, &u, x, y),
            deflection(&span, &u, x, 13.0 - y),
        );
        assert!(
            a < 0.0 && (a - b).abs() < 1e-9 * a.abs(),
            "({x}, {y}): {a:e} vs {b:e}"
        );
    }
}

#[test]
fn sparse_lanczos_matches_dense_on_a_small_plate() {
    // 9 x 17 deck: 423 DOFs, below DENSE_LIMIT, so both paths can run.
    let span = PlateSpan::new(deck(9, 17)).unwrap();
    let sparse = sparse_lowest(span.stiffness(), span.mass(), 10).unwrap();
    let dense = dense_lowest(&span.stiffness().to_dense(), &span.mass().to_dense(), 10).unwrap();
    for (s, d) in sparse.iter().zip(&dense) {
        assert!(
            (s / d - 1.0).abs() < 1e-8,
            "sparse {sparse:?}\ndense {dense:?}"
        );
    }
}

/// The paper's 27 x 65 deck: assembly and eigen timings and the lowest
/// frequencies against Lévy. Run in release:
/// `cargo test --release --test plate -- --ignored --nocapture`.
#[test]
#[ignore = "timing at paper size; run in release"]
fn paper_deck_timing_and_frequencies() {
    let params = deck(27, 65);
    let t = Instant::now();
    let span = PlateSpan::new(params).unwrap();
    let assembly = t.elapsed();
    let t = Instant::now();
    let rpim = lowest_circular_frequencies(span.stiffness(), span.mass(), 6).unwrap();
    let eigen = t.elapsed();
    let levy = levy_modes(&params, Theory::Mindlin, 6);
    println!(
        "27x65: {} DOFs, nnz(K) = {}, assembly {assembly:?}, 6 modes {eigen:?}",
        span.dofs(),
        span.stiffness().compute_nnz()
    );
    for (w, l) in rpim.iter().zip(&levy) {
        println!(
            "RPIM {:8.4} Hz  Lévy {:8.4} Hz (m = {}, {:?})  error {:+.3} %",
            w / (2.0 * PI),
            l.0 / (2.0 * PI),
            l.1,
            l.2,
            100.0 * (w / l.0 - 1.0)
        );
    }
    let t = Instant::now();
    let mut row = InterpolationRow::new();
    let mut sum = 0.0;
    for step in 0..8500 {
        for k in 0..32 {
            let x = (step as f64 * 0.05 + k as f64 * 0.7) % 32.0;
            let y = if k % 2 == 0 { 2.5 } else { 4.0 };
            span.deflection_row(x, y, &mut row).unwrap();
            sum += row[0].1;
        }
    }
    println!("32 x 8500 deflection rows: {:?} ({sum:.3})", t.elapsed());
}
