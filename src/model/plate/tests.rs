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

#[test]
fn deflection_dofs_are_those_of_the_deflection_row_in_its_order() {
    let span = PlateSpan::new(small_plate(17, 9)).unwrap();
    let (mut row, mut dofs) = (Vec::new(), vec![7]);
    // Every 0.05 m along lines on the edges, between nodes and on a node
    // line: supports near the simply supported ends lose their fixed nodes.
    for y in [0.0, 1.7, 6.5, 13.0] {
        for i in 0..=640 {
            let x = i as f64 * 0.05;
            span.deflection_row(x, y, &mut row).unwrap();
            span.deflection_dofs(x, y, &mut dofs).unwrap();
            let expected: Vec<usize> = row.iter().map(|&(d, _)| d).collect();
            assert_eq!(dofs, expected, "at ({x}, {y})");
        }
    }
    assert!(matches!(
        span.deflection_dofs(32.5, 1.0, &mut dofs),
        Err(BridgeError::OutsideSpan { .. })
    ));
    assert!(dofs.is_empty());
}

/// `K` and `M` by the textbook loop, independent of the assembly's cell
/// classes and written-out kernel: every Gauss point of every cell gets a
/// fresh moment factorisation, dense `B_b` (3 x 3n), `B_s` (2 x 3n) and `N`
/// (3 x 3n) from Eqs. (36)–(37) with the MODEL.md errata, and the dense
/// products `w B^T D B`, `w N^T diag(rho h, rho h^3/12, rho h^3/12) N` with
/// `D_b`, `D_s` from E, nu, h. Over all `3 nodes` DOFs, none removed.
fn reference_matrices(p: &PlateParameters) -> (faer::Mat<f64>, faer::Mat<f64>) {
    let grid = NodeGrid::new(p.length, p.width, p.nodes_x, p.nodes_y);
    let rbf = Multiquadric {
        alpha: p.rbf_alpha,
        q: p.rbf_q,
        d_c: 0.5 * (grid.dx + grid.dy),
    };
    let (e, nu, h) = (p.youngs_modulus, p.poisson_ratio, p.thickness);
    let d = e * h.powi(3) / (12.0 * (1.0 - nu * nu));
    let d_b = faer::mat![
        [d, nu * d, 0.0],
        [nu * d, d, 0.0],
        [0.0, 0.0, d * (1.0 - nu) / 2.0]
    ];
    let ks = 5.0 / 6.0 * e / (2.0 * (1.0 + nu)) * h;
    let d_s = faer::mat![[ks, 0.0], [0.0, ks]];
    let inertia = [
        p.density * h,
        p.density * h.powi(3) / 12.0,
        p.density * h.powi(3) / 12.0,
    ];
    let n = 3 * grid.node_count();
    let mut k = faer::Mat::<f64>::zeros(n, n);
    let mut m = faer::Mat::<f64>::zeros(n, n);
    let shear_points = if p.reduced_shear { 1 } else { p.gauss_points };
    for cx in 0..p.nodes_x - 1 {
        for cy in 0..p.nodes_y - 1 {
            for (rule_points, bending, shear) in [
                (p.gauss_points, true, shear_points == p.gauss_points),
                (shear_points, false, shear_points != p.gauss_points),
            ] {
                if !bending && !shear {
                    continue;
                }
                let (xi, wi) = gauss_legendre(rule_points);
                for (a, wa) in xi.iter().zip(&wi) {
                    for (b, wb) in xi.iter().zip(&wi) {
                        let x = (cx as f64 + 0.5 * (1.0 + a)) * grid.dx;
                        let y = (cy as f64 + 0.5 * (1.0 + b)) * grid.dy;
                        let w = wa * wb * 0.25 * grid.dx * grid.dy;
                        let sf = factor_at(&grid, &rbf, p.support_factor, x, y)
                            .shape_functions(x, y, &rbf)
                            .unwrap();
                        let cols = 3 * sf.nodes.len();
                        let mut bb = faer::Mat::<f64>::zeros(3, cols);
                        let mut bs = faer::Mat::<f64>::zeros(2, cols);
                        let mut nn = faer::Mat::<f64>::zeros(3, cols);
                        for i in 0..sf.nodes.len() {
                            let (phi, px, py) = (sf.phi[i], sf.dphi_dx[i], sf.dphi_dy[i]);
                            // Columns (w, theta_x, theta_y) of node i.
                            bb[(0, 3 * i + 1)] = px;
                            bb[(1, 3 * i + 2)] = py;
                            bb[(2, 3 * i + 1)] = py;
                            bb[(2, 3 * i + 2)] = px;
                            bs[(0, 3 * i)] = px;
                            bs[(0, 3 * i + 1)] = phi;
                            bs[(1, 3 * i)] = py;
                            bs[(1, 3 * i + 2)] = phi;
                            for f in 0..3 {
                                nn[(f, 3 * i + f)] = phi * inertia[f].sqrt();
                            }
                        }
                        let mut local = faer::Mat::<f64>::zeros(cols, cols);
                        if bending {
                            local += bb.transpose() * &d_b * &bb;
                        }
                        if shear {
                            local += bs.transpose() * &d_s * &bs;
                        }
                        let local_m = nn.transpose() * &nn;
                        for (li, &ni) in sf.nodes.iter().enumerate() {
                            for (lj, &nj) in sf.nodes.iter().enumerate() {
                                for f in 0..3 {
                                    for g in 0..3 {
                                        let (r, c) = (3 * ni + f, 3 * nj + g);
                                        let (lr, lc) = (3 * li + f, 3 * lj + g);
                                        k[(r, c)] += w * local[(lr, lc)];
                                        if bending {
                                            m[(r, c)] += w * local_m[(lr, lc)];
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    (k, m)
}

/// The assembled `K` and `M` equal the textbook loop to 1e-12 of their
/// largest entry, on grids with repeated interior cell classes in both
/// directions, for the paper's `chi = 2.4`, a smaller and a larger support
/// (another neighbourhood reach), and selective reduced integration. At
/// `chi = 3.1` (49-node supports) `G` is worse conditioned, and evaluating a
/// cell class at its first cell instead of at each cell moves `K` by about
/// 3e-12 of its largest entry (1e-14 when every cell is its own class), so
/// that case gets 1e-11.
#[test]
fn assembly_matches_the_textbook_gauss_point_loop() {
    let cases = [
        (small_plate(13, 9), 1e-12),
        (
            PlateParameters {
                support_factor: 2.0,
                ..small_plate(12, 10)
            },
            1e-12,
        ),
        (
            PlateParameters {
                support_factor: 3.1,
                ..small_plate(14, 11)
            },
            1e-11,
        ),
        (
            PlateParameters {
                reduced_shear: true,
                thickness: 0.4,
                ..small_plate(13, 9)
            },
            1e-12,
        ),
    ];
    for (params, tolerance) in cases {
        let span = PlateSpan::with_supports(params, Supports::Free).unwrap();
        let (k_ref, m_ref) = reference_matrices(&params);
        for (name, got, want) in [
            ("K", dense(span.stiffness()), k_ref),
            ("M", dense(span.mass()), m_ref),
        ] {
            assert_eq!(got.nrows(), want.nrows());
            let scale = max_abs(&want);
            let error = max_abs(&(&got - &want));
            assert!(
                error <= tolerance * scale,
                "{name} of {params:?}: max error {error:e} vs largest entry {scale:e}"
            );
        }
    }
}

/// Timing harness, not a check: the median of several builds of the span at
/// the paper's 27 x 65 and at 14 x 33. Run with
/// `cargo test --release --lib model::plate::tests::assembly_timing -- --ignored --nocapture`.
#[test]
#[ignore = "timing harness"]
fn assembly_timing() {
    for (nodes_y, nodes_x, builds) in [(14, 33, 9), (27, 65, 7)] {
        let params = small_plate(nodes_x, nodes_y);
        let mut seconds: Vec<f64> = (0..builds)
            .map(|_| {
                let start = std::time::Instant::now();
                let span = PlateSpan::new(params).expect("paper deck assembles");
                std::hint::black_box(&span);
                start.elapsed().as_secs_f64()
            })
            .collect();
        seconds.sort_by(f64::total_cmp);
        println!(
            "{nodes_y} x {nodes_x}: median {:.4} s over {builds} builds (min {:.4}, max {:.4})",
            seconds[builds / 2],
            seconds[0],
            seconds[builds - 1]
        );
    }
}
