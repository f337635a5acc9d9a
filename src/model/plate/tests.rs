use super::*;
use proptest::prelude::*;

fn small_plate(nodes_x: usize, nodes_y: usize) -> PlateParameters {
    PlateParameters {
        nodes_x,
        nodes_y,
        ..PlateParameters::paper()
    }
}

fn factor_at(grid: &NodeGrid, rbf: &Multiquadric, chi: f64, x: f64, y: f64) -> MomentFactor {
    MomentFactor::new(grid, grid.support(x, y, chi), rbf).expect("healthy support")
}

fn rbf_for(grid: &NodeGrid) -> Multiquadric {
    Multiquadric {
        alpha: 1.0,
        q: 1.03,
        d_c: 0.5 * (grid.dx + grid.dy),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Partition of unity and exact reproduction of the quadratic basis and
    /// its first derivatives (RPIM with a complete quadratic basis, paper
    /// Eq. 19): for f in {1, x, y, x^2, xy, y^2}, sum Phi_I f(x_I) = f(x).
    #[test]
    fn reproduces_quadratics(
        nodes_x in 4usize..12,
        nodes_y in 4usize..9,
        length in 3.0f64..40.0,
        width in 2.0f64..15.0,
        chi in 2.0f64..3.2,
        s in 0.0f64..=1.0,
        t in 0.0f64..=1.0,
    ) {
        let grid = NodeGrid::new(length, width, nodes_x, nodes_y);
        let rbf = rbf_for(&grid);
        let (x, y) = (s * length, t * width);
        let sf = factor_at(&grid, &rbf, chi, x, y).shape_functions(x, y, &rbf).unwrap();
        // Fields in units of the plate size so that the 1e-8 is relative.
        let (lx, ly) = (length, width);
        type Field = fn(f64, f64) -> [f64; 3];
        let fields: [Field; 6] = [
            |_, _| [1.0, 0.0, 0.0],
            |x, _| [x, 1.0, 0.0],
            |_, y| [y, 0.0, 1.0],
            |x, _| [x * x, 2.0 * x, 0.0],
            |x, y| [x * y, y, x],
            |_, y| [y * y, 0.0, 2.0 * y],
        ];
        for (k, f) in fields.iter().enumerate() {
            let mut sum = [0.0; 3];
            for (i, &node) in sf.nodes.iter().enumerate() {
                let (xn, yn) = grid.position(node);
                let v = f(xn / lx, yn / ly)[0];
                sum[0] += sf.phi[i] * v;
                sum[1] += sf.dphi_dx[i] * lx * v;
                sum[2] += sf.dphi_dy[i] * ly * v;
            }
            let exact = f(x / lx, y / ly);
            for c in 0..3 {
                prop_assert!((sum[c] - exact[c]).abs() < 1e-8, "field {k} component {c}: {} vs {}", sum[c], exact[c]);
            }
        }
    }

    /// Kronecker delta at the nodes (MODEL.md: what makes the supports a
    /// plain DOF elimination).
    #[test]
    fn kronecker_delta_at_nodes(
        nodes_x in 4usize..12,
        nodes_y in 4usize..9,
        chi in 2.0f64..3.2,
        ix in 0usize..12,
        iy in 0usize..9,
    ) {
        let grid = NodeGrid::new(20.0, 8.0, nodes_x, nodes_y);
        let rbf = rbf_for(&grid);
        let node = grid.node(ix.min(nodes_x - 1), iy.min(nodes_y - 1));
        let (x, y) = grid.position(node);
        let factor = factor_at(&grid, &rbf, chi, x, y);
        let phi = factor.phi(x, y, &rbf).unwrap();
        for (&n, v) in factor.nodes().iter().zip(&phi) {
            let expected = if n == node { 1.0 } else { 0.0 };
            prop_assert!((v - expected).abs() < 1e-9, "node {n}: {v}");
        }
    }
}

#[test]
fn phi_only_path_matches_full_evaluation() {
    let span = PlateSpan::new(small_plate(9, 5)).unwrap();
    let (x, y) = (13.3, 4.1);
    let sf = span.shape_functions(x, y).unwrap();
    let mut row = Vec::new();
    span.deflection_row(x, y, &mut row).unwrap();
    let by_dof: HashMap<usize, f64> = row.into_iter().collect();
    for (i, &node) in sf.nodes.iter().enumerate() {
        let dof = span.dof(node, Field::W).unwrap();
        assert!((by_dof[&dof] - sf.phi[i]).abs() < 1e-13);
    }
}

#[test]
fn too_small_support_is_an_error_not_a_nan() {
    let params = PlateParameters {
        support_factor: 0.6,
        ..small_plate(9, 5)
    };
    assert!(matches!(
        PlateSpan::new(params),
        Err(BridgeError::SupportTooSmall { .. })
    ));
}

#[test]
fn collinear_support_is_singular() {
    // Two node lines cannot carry y^2: P^T is rank deficient.
    let params = small_plate(9, 2);
    assert!(matches!(
        PlateSpan::new(params),
        Err(BridgeError::SingularMoment { .. })
    ));
}

#[test]
fn points_off_the_span_are_rejected() {
    let span = PlateSpan::new(small_plate(9, 5)).unwrap();
    let mut row = vec![(0, 1.0)];
    assert!(matches!(
        span.deflection_row(32.5, 1.0, &mut row),
        Err(BridgeError::OutsideSpan { .. })
    ));
    assert!(row.is_empty());
    assert!(span.deflection_row(32.0, 13.0, &mut row).is_ok());
}

fn dense(m: &SparseColMat<usize, f64>) -> faer::Mat<f64> {
    m.to_dense()
}

fn max_abs(m: &faer::Mat<f64>) -> f64 {
    (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| (i, j)))
        .map(|(i, j)| m[(i, j)].abs())
        .fold(0.0, f64::max)
}

#[test]
fn matrices_are_symmetric_and_positive_definite() {
    let span = PlateSpan::new(small_plate(9, 5)).unwrap();
    for (name, m) in [("K", span.stiffness()), ("M", span.mass())] {
        let d = dense(m);
        let asym = max_abs(&(&d - d.transpose()));
        assert_eq!(asym, 0.0, "{name} is not exactly symmetric");
        assert!(
            d.llt(faer::Side::Lower).is_ok(),
            "{name} is not positive definite"
        );
    }
}

#[test]
fn free_plate_has_zero_energy_rigid_motions() {
    // With no supports, w = a + b x + c y, theta_x = -b, theta_y = -c has no
    // curvature and no shear: K u = 0.
    let span = PlateSpan::with_supports(small_plate(9, 5), Supports::Free).unwrap();
    let k = dense(span.stiffness());
    let scale = max_abs(&k);
    let grid = *span.grid();
    for (a, b, c) in [(1.0, 0.0, 0.0), (0.3, 0.05, 0.0), (-0.2, 0.0, 0.1)] {
        let u = faer::Col::<f64>::from_fn(span.dofs(), |_| 0.0);
        let mut u = u;
        for node in 0..grid.node_count() {
            let (x, y) = grid.position(node);
            u[span.dof(node, Field::W).unwrap()] = a + b * x + c * y;
            u[span.dof(node, Field::ThetaX).unwrap()] = -b;
            u[span.dof(node, Field::ThetaY).unwrap()] = -c;
        }
        let f = &k * &u;
        let unorm = u.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let residual = f.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(
            residual < 1e-9 * scale * unorm,
            "rigid motion ({a}, {b}, {c}): |K u| = {residual:e}, |K| = {scale:e}"
        );
    }
}

#[test]
fn line_dofs_cover_every_deflection_row_on_the_line() {
    let span = PlateSpan::new(small_plate(17, 9)).unwrap();
    for y in [0.0, 1.7, 6.5, 13.0] {
        let dofs = span.line_dofs(y);
        assert!(dofs.windows(2).all(|p| p[0] < p[1]));
        let mut row = Vec::new();
        for i in 0..=320 {
            span.deflection_row(i as f64 * 0.1, y, &mut row).unwrap();
            assert!(row.iter().all(|(d, _)| dofs.binary_search(d).is_ok()));
        }
    }
    let ys = span.default_probe_ys();
    assert_eq!(ys.len(), 9);
    assert!((ys[8] - 13.0).abs() < 1e-12 && ys.windows(2).all(|p| p[0] < p[1]));
}
