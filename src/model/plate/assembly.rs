//! Stiffness and mass of one Reissner–Mindlin span by background-cell
//! Gauss integration (paper Eqs. 33–43, MODEL.md "Plate model" with its
//! errata).
//!
//! `K = sum_gp w |J| (B_b^T D_b B_b + B_s^T D_s B_s)`, `M = sum_gp w |J|
//! N^T rho N`. Pairs of nodes couple only when both lie in one support
//! rectangle, so a node's neighbours are within `floor(2 chi)` grid steps
//! each way: the matrices are accumulated in per-node-pair blocks over that
//! fixed neighbourhood and written straight into CSC storage. Each background
//! cell's integral is computed once per class of cells with the same
//! supports relative to the cell ([`CellIntegral`]) and added into every
//! cell of the class.

use std::collections::HashMap;

use faer::sparse::{SparseColMat, SymbolicSparseColMat};

use super::grid::{NodeGrid, SupportWindow};
use super::quadrature::gauss_legendre;
use super::rpim::{MomentFactor, MomentFailure, Multiquadric, ShapeFunctions};
use crate::parallel;

/// One nodal field of the FSDT displacement (paper Eq. 33).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// In-plane `u_0`, m.
    U,
    /// In-plane `v_0`, m.
    V,
    /// Deflection `w`, m.
    W,
    /// Rotation `theta_x` (about +y), rad.
    ThetaX,
    /// Rotation `theta_y` (about -x), rad.
    ThetaY,
}

/// The fields carried per node, in DOF order.
///
/// The symmetric isotropic plate uses [`DofLayout::BENDING`]: the membrane
/// fields decouple (`B = 0`, `I_1 = 0` in Eqs. 16, 42). The integration
/// kernel (`stiffness_block`) is written out for this layout; a 5-DOF layout
/// (box girders) needs the membrane rows `B_I` (Eq. 35) and the `A` block
/// added there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DofLayout {
    fields: &'static [Field],
}

impl DofLayout {
    /// `(w, theta_x, theta_y)` per node.
    pub const BENDING: DofLayout = DofLayout {
        fields: &[Field::W, Field::ThetaX, Field::ThetaY],
    };

    pub fn per_node(&self) -> usize {
        self.fields.len()
    }

    pub fn fields(&self) -> &'static [Field] {
        self.fields
    }

    /// Position of `field` within a node's DOFs.
    pub fn offset(&self, field: Field) -> Option<usize> {
        self.fields.iter().position(|&f| f == field)
    }
}

/// Section constants of the plate (paper Eqs. 14–17, 42–43).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// `D = E h^3 / (12 (1 - nu^2))`, N m.
    pub bending: f64,
    pub poisson: f64,
    /// `k G h`, `k = 5/6`, N/m.
    pub shear: f64,
    /// `I_0 = rho h`, kg/m^2.
    pub inertia_w: f64,
    /// `I_2 = rho h^3 / 12`, kg.
    pub inertia_theta: f64,
}

impl Section {
    pub fn new(thickness: f64, youngs_modulus: f64, poisson: f64, density: f64) -> Self {
        let h = thickness;
        let shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson));
        Self {
            bending: youngs_modulus * h.powi(3) / (12.0 * (1.0 - poisson * poisson)),
            poisson,
            shear: 5.0 / 6.0 * shear_modulus * h,
            inertia_w: density * h,
            inertia_theta: density * h.powi(3) / 12.0,
        }
    }
}

/// Which essential conditions
/// [`PlateSpan::with_supports`](super::PlateSpan::with_supports) removes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Supports {
    /// `w = theta_y = 0` at the nodes of `x = 0` and `x = L` (MODEL.md).
    SimplySupported,
    /// No DOF removed (rigid-body checks).
    Free,
}

/// Everything the integration needs.
#[derive(Debug, Clone, Copy)]
pub struct Discretisation {
    pub grid: NodeGrid,
    pub rbf: Multiquadric,
    /// `chi`.
    pub support_factor: f64,
    pub gauss_points: usize,
    /// Points per direction for the shear term.
    pub shear_gauss_points: usize,
    pub layout: DofLayout,
}

/// Assembled span: matrices over the free DOFs and the node-to-DOF map.
pub struct Assembled {
    pub stiffness: SparseColMat<usize, f64>,
    pub mass: SparseColMat<usize, f64>,
    /// `dof_of[node * per_node + offset]`, `None` for a removed DOF.
    pub dof_of: Vec<Option<usize>>,
}

/// A failed shape-function evaluation at a Gauss point.
pub struct AssemblyFailure {
    pub x: f64,
    pub y: f64,
    pub failure: MomentFailure,
}

/// Fields per node of [`DofLayout::BENDING`], the layout the kernel below
/// integrates.
const P: usize = 3;

/// Per-node-pair values over the fixed neighbourhood `|dix|, |diy| <= reach`:
/// `per_pair` numbers for the pair `(i, j)` at
/// `((i * span + dix + reach) * span + diy + reach) * per_pair`.
struct PairStore {
    reach: usize,
    span: usize,
    per_pair: usize,
    grid: NodeGrid,
    values: Vec<f64>,
}

impl PairStore {
    fn new(grid: NodeGrid, reach: usize, per_pair: usize) -> Self {
        let span = 2 * reach + 1;
        Self {
            reach,
            span,
            per_pair,
            grid,
            values: vec![0.0; grid.node_count() * span * span * per_pair],
        }
    }

    /// Start of the pair `(node, node + offset)`, where `offset` is
    /// `(dix + reach) * span + diy + reach`.
    fn start(&self, node: usize, offset: usize) -> usize {
        (node * self.span * self.span + offset) * self.per_pair
    }

    /// The CSC matrix over the free DOFs. `value(pair, a, b)` is the entry
    /// at field `a` of the row node and field `b` of the column node, read
    /// from the pair's values; both stores are exactly symmetric
    /// (`(i, j)` holds the transpose of `(j, i)`), so column `(j, b)` reads
    /// the pairs `(j, i)`, which are contiguous, and needs no sort.
    fn into_matrix(
        self,
        dof_of: &[Option<usize>],
        dofs: usize,
        value: impl Fn(&[f64], usize, usize) -> f64,
    ) -> SparseColMat<usize, f64> {
        let (grid, span, reach, per_pair) = (self.grid, self.span, self.reach, self.per_pair);
        let mut col_ptr = Vec::with_capacity(dofs + 1);
        let mut row_idx = Vec::with_capacity(dofs * span * span * P);
        let mut values = Vec::with_capacity(dofs * span * span * P);
        col_ptr.push(0);
        for j in 0..grid.node_count() {
            let (jx, jy) = grid.indices(j);
            for b in 0..P {
                if dof_of[j * P + b].is_none() {
                    continue;
                }
                for ox in 0..span {
                    let Some(ix) = (jx + ox).checked_sub(reach).filter(|&i| i < grid.nodes_x)
                    else {
                        continue;
                    };
                    for oy in 0..span {
                        let Some(iy) = (jy + oy).checked_sub(reach).filter(|&i| i < grid.nodes_y)
                        else {
                            continue;
                        };
                        let i = grid.node(ix, iy);
                        let s = self.start(j, ox * span + oy);
                        let pair = &self.values[s..s + per_pair];
                        for a in 0..P {
                            // The pair (j, i) read as (i, j): fields swap.
                            let v = value(pair, b, a);
                            if let (Some(r), true) = (dof_of[i * P + a], v != 0.0) {
                                row_idx.push(r);
                                values.push(v);
                            }
                        }
                    }
                }
                col_ptr.push(row_idx.len());
            }
        }
        let symbolic = SymbolicSparseColMat::new_checked(dofs, dofs, col_ptr, None, row_idx);
        SparseColMat::new(symbolic, values)
    }
}

/// Which terms a Gauss point carries: with selective reduced integration
/// the shear term has points of its own.
#[derive(Debug, Clone, Copy)]
struct Terms {
    bending_and_mass: bool,
    shear: bool,
}

/// The integral of one background cell, over the nodes of the union of its
/// Gauss points' supports: for each coupled node pair, the `K` block
/// (row-major `P x P`) and `sum w Phi_I Phi_J` (the mass block is that times
/// `diag(I_0, I_2, I_2)`).
///
/// On the regular grid the integral depends only on where the supports sit
/// relative to the cell: the shape functions are functions of the local
/// coordinates of the point and the support nodes (`rpim.rs`), and the Gauss
/// points sit at the same offsets in every cell. Cells whose Gauss points
/// have the same supports relative to the cell (all interior cells, and the
/// cells at the same distance from an edge) share one [`CellIntegral`], so
/// the RPIM solves and the `B^T D B` products are done once per class
/// (about 50 at 27 x 65 instead of 1,664 cells) and each cell only adds it
/// in. The result equals integrating every cell up to rounding.
struct CellIntegral {
    /// Per pair: the row node relative to the cell's lower-left node
    /// (`dix * nodes_y + diy`), and the column node's offset in the
    /// [`PairStore`] neighbourhood.
    pairs: Vec<(isize, usize)>,
    stiffness: Vec<[f64; P * P]>,
    mass: Vec<f64>,
    /// The smallest and largest row node of the pairs, relative as in `pairs`.
    rows: (isize, isize),
}

/// `w (B_b,I^T D_b B_b,J + B_s,I^T D_s B_s,J)` for the fields
/// `(w, theta_x, theta_y)`, `B_b` and `B_s` as corrected for Eqs. (36)–(37)
/// (curvature `[theta_x,x ; theta_y,y ; theta_x,y + theta_y,x]`, shear
/// `[theta_x + w,x ; theta_y + w,y]`), `D_b` and `D_s = k G h I_2` of
/// [`Section`], written out entry by entry; `si`, `sj` are
/// `(phi, phi_x, phi_y)` of nodes `I` and `J`.
fn stiffness_block(
    section: &Section,
    terms: Terms,
    w: f64,
    si: [f64; 3],
    sj: [f64; 3],
) -> [f64; P * P] {
    let [p_i, x_i, y_i] = si;
    let [p_j, x_j, y_j] = sj;
    let mut k = [0.0; P * P];
    if terms.bending_and_mass {
        let d = section.bending;
        let nu_d = section.poisson * d;
        let g = d * (1.0 - section.poisson) / 2.0;
        k[4] = w * (d * x_i * x_j + g * y_i * y_j);
        k[5] = w * (nu_d * x_i * y_j + g * y_i * x_j);
        k[7] = w * (nu_d * y_i * x_j + g * x_i * y_j);
        k[8] = w * (d * y_i * y_j + g * x_i * x_j);
    }
    if terms.shear {
        let s = w * section.shear;
        k[0] += s * (x_i * x_j + y_i * y_j);
        k[1] += s * x_i * p_j;
        k[2] += s * y_i * p_j;
        k[3] += s * p_i * x_j;
        k[4] += s * p_i * p_j;
        k[6] += s * p_i * y_j;
        k[8] += s * p_i * p_j;
    }
    k
}

impl CellIntegral {
    /// Integrates the cell with lower-left node `(cx, cy)` over `points`
    /// `(x, y, weight, terms)`.
    fn new(
        shapes: &mut LocalShapes<'_>,
        section: &Section,
        store_span: usize,
        (cx, cy): (usize, usize),
        points: &[(f64, f64, f64, Terms)],
    ) -> Result<Self, AssemblyFailure> {
        let grid = shapes.disc.grid;
        let chi = shapes.disc.support_factor;
        let evaluated = points
            .iter()
            .map(|&(x, y, w, terms)| Ok((shapes.at(x, y)?, grid.support(x, y, chi), w, terms)))
            .collect::<Result<Vec<_>, AssemblyFailure>>()?;
        let ux0 = evaluated.iter().map(|e| e.1.ix0).min().unwrap_or(cx);
        let uy0 = evaluated.iter().map(|e| e.1.iy0).min().unwrap_or(cy);
        let ux1 = evaluated.iter().map(|e| e.1.ix1).max().unwrap_or(cx);
        let uy1 = evaluated.iter().map(|e| e.1.iy1).max().unwrap_or(cy);
        let ny = uy1 + 1 - uy0;
        let n = (ux1 + 1 - ux0) * ny;
        let local = |node: usize| {
            let (ix, iy) = grid.indices(node);
            (ix - ux0) * ny + iy - uy0
        };
        let mut stiffness = vec![[0.0; P * P]; n * n];
        let mut mass = vec![0.0; n * n];
        let mut coupled = vec![false; n * n];
        for (sf, _, w, terms) in &evaluated {
            let nodes: Vec<(usize, [f64; 3])> = (0..sf.nodes.len())
                .map(|i| {
                    (
                        local(sf.nodes[i]),
                        [sf.phi[i], sf.dphi_dx[i], sf.dphi_dy[i]],
                    )
                })
                .collect();
            for (i, &(li, si)) in nodes.iter().enumerate() {
                for (j, &(lj, sj)) in nodes.iter().enumerate().skip(i) {
                    // Upper pair and its transpose from one block, so that
                    // K and M are exactly symmetric.
                    let mut k = stiffness_block(section, *terms, *w, si, sj);
                    if i == j {
                        // The products round differently in the lower triangle.
                        (k[3], k[6], k[7]) = (k[1], k[2], k[5]);
                    }
                    let upper = &mut stiffness[li * n + lj];
                    for (u, v) in upper.iter_mut().zip(&k) {
                        *u += v;
                    }
                    if i != j {
                        let lower = &mut stiffness[lj * n + li];
                        for a in 0..P {
                            for b in 0..P {
                                lower[b * P + a] += k[a * P + b];
                            }
                        }
                    }
                    if terms.bending_and_mass {
                        let m = w * si[0] * sj[0];
                        mass[li * n + lj] += m;
                        if i != j {
                            mass[lj * n + li] += m;
                        }
                    }
                    coupled[li * n + lj] = true;
                    coupled[lj * n + li] = true;
                }
            }
        }
        let reach = store_span / 2;
        let relative = |l: usize| {
            (
                (ux0 + l / ny) as isize - cx as isize,
                (uy0 + l % ny) as isize - cy as isize,
            )
        };
        let mut out = Self {
            pairs: Vec::new(),
            stiffness: Vec::new(),
            mass: Vec::new(),
            rows: (isize::MAX, isize::MIN),
        };
        for index in (0..n * n).filter(|&index| coupled[index]) {
            let (li, lj) = (index / n, index % n);
            let ((ix, iy), (jx, jy)) = (relative(li), relative(lj));
            let ox = (jx - ix + reach as isize) as usize;
            let oy = (jy - iy + reach as isize) as usize;
            let row = ix * grid.nodes_y as isize + iy;
            out.rows = (out.rows.0.min(row), out.rows.1.max(row));
            out.pairs.push((row, ox * store_span + oy));
            out.stiffness.push(stiffness[index]);
            out.mass.push(mass[index]);
        }
        Ok(out)
    }
}

/// Shape functions at Gauss points, one moment factorisation per support window.
struct LocalShapes<'a> {
    disc: &'a Discretisation,
    factors: HashMap<SupportWindow, MomentFactor>,
}

impl LocalShapes<'_> {
    fn at(&mut self, x: f64, y: f64) -> Result<ShapeFunctions, AssemblyFailure> {
        let disc = self.disc;
        let window = disc.grid.support(x, y, disc.support_factor);
        let fail = |failure| AssemblyFailure { x, y, failure };
        let factor = match self.factors.entry(window) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert(MomentFactor::new(&disc.grid, window, &disc.rbf).map_err(fail)?)
            }
        };
        factor.shape_functions(x, y, &disc.rbf).map_err(fail)
    }
}

/// Gauss points `(x, y, weight, terms)` of one background cell (the cell
/// of the node grid with lower-left node `(cx, cy)`): the `n_g x n_g` points
/// with bending and mass (and shear unless it has its own rule), then the
/// shear rule's points if it has one.
fn cell_points(
    disc: &Discretisation,
    cx: usize,
    cy: usize,
    full: &(Vec<f64>, Vec<f64>),
    shear: Option<&(Vec<f64>, Vec<f64>)>,
) -> Vec<(f64, f64, f64, Terms)> {
    let grid = disc.grid;
    let jacobian = 0.25 * grid.dx * grid.dy;
    let mut out = Vec::new();
    let mut add = |(xi, wi): &(Vec<f64>, Vec<f64>), terms: Terms| {
        for (a, wa) in xi.iter().zip(wi) {
            for (b, wb) in xi.iter().zip(wi) {
                let x = (cx as f64 + 0.5 * (1.0 + a)) * grid.dx;
                let y = (cy as f64 + 0.5 * (1.0 + b)) * grid.dy;
                out.push((x, y, wa * wb * jacobian, terms));
            }
        }
    };
    add(
        full,
        Terms {
            bending_and_mass: true,
            shear: shear.is_none(),
        },
    );
    if let Some(rule) = shear {
        add(
            rule,
            Terms {
                bending_and_mass: false,
                shear: true,
            },
        );
    }
    out
}

/// The class of each cell along one direction: cells whose Gauss points
/// have the same support index ranges relative to the cell share a class.
/// `range(cell, abscissa)` is the support range of an abscissa of the cell.
fn cell_classes(
    cells: usize,
    abscissae: &[f64],
    range: impl Fn(usize, f64) -> (usize, usize),
) -> (Vec<usize>, usize) {
    let mut ids: HashMap<Vec<(isize, isize)>, usize> = HashMap::new();
    let classes = (0..cells)
        .map(|c| {
            let key = abscissae
                .iter()
                .map(|&a| {
                    let (lo, hi) = range(c, a);
                    (lo as isize - c as isize, hi as isize - c as isize)
                })
                .collect();
            let next = ids.len();
            *ids.entry(key).or_insert(next)
        })
        .collect();
    (classes, ids.len())
}

/// Assembles `K` and `M` of one span and removes the essential DOFs.
pub fn assemble(
    disc: &Discretisation,
    section: &Section,
    supports: Supports,
) -> Result<Assembled, AssemblyFailure> {
    assert_eq!(
        disc.layout,
        DofLayout::BENDING,
        "the integration kernel is the bending one"
    );
    let grid = disc.grid;
    let chi = disc.support_factor;
    // Two nodes of one support are at most floor(2 chi) steps apart.
    let reach = (2.0 * chi + 1e-6).floor() as usize;
    let mut k = PairStore::new(grid, reach, P * P);
    let mut m = PairStore::new(grid, reach, 1);
    let span = k.span;
    let mut shapes = LocalShapes {
        disc,
        factors: HashMap::new(),
    };
    let full_rule = gauss_legendre(disc.gauss_points);
    let shear_rule = (disc.shear_gauss_points != disc.gauss_points)
        .then(|| gauss_legendre(disc.shear_gauss_points));
    let abscissae: Vec<f64> = full_rule
        .0
        .iter()
        .chain(shear_rule.iter().flat_map(|r| &r.0))
        .map(|a| 0.5 * (1.0 + a))
        .collect();
    let (class_x, count_x) = cell_classes(grid.nodes_x - 1, &abscissae, |c, a| {
        let w = grid.support((c as f64 + a) * grid.dx, 0.0, chi);
        (w.ix0, w.ix1)
    });
    let (class_y, count_y) = cell_classes(grid.nodes_y - 1, &abscissae, |c, a| {
        let w = grid.support(0.0, (c as f64 + a) * grid.dy, chi);
        (w.iy0, w.iy1)
    });
    let cells: Vec<(usize, usize)> = (0..grid.nodes_x - 1)
        .flat_map(|cx| (0..grid.nodes_y - 1).map(move |cy| (cx, cy)))
        .collect();
    let class = |(cx, cy): (usize, usize)| class_x[cx] * count_y + class_y[cy];
    let mut integrals: Vec<Option<CellIntegral>> = (0..count_x * count_y).map(|_| None).collect();
    for &(cx, cy) in &cells {
        let slot = &mut integrals[class((cx, cy))];
        if slot.is_none() {
            let points = cell_points(disc, cx, cy, &full_rule, shear_rule.as_ref());
            *slot = Some(CellIntegral::new(
                &mut shapes,
                section,
                span,
                (cx, cy),
                &points,
            )?);
        }
    }
    // Every cell adds its class's integral in, on two threads: one adds the
    // pairs whose row node is in the first half of the nodes, the other the
    // rest, so that they write to disjoint halves of the stores.
    let half = (grid.nodes_x / 2) * grid.nodes_y;
    let (mut k_values, mut m_values) =
        (std::mem::take(&mut k.values), std::mem::take(&mut m.values));
    let add_cells = |nodes: std::ops::Range<usize>, k_part: &mut [f64], m_part: &mut [f64]| {
        for &(cx, cy) in &cells {
            let cell = integrals[class((cx, cy))]
                .as_ref()
                .expect("integrated above");
            let base = grid.node(cx, cy) as isize;
            // Saturating: a cell without pairs has (isize::MAX, isize::MIN).
            let (first, last) = (
                base.saturating_add(cell.rows.0),
                base.saturating_add(cell.rows.1),
            );
            if last < nodes.start as isize || first >= nodes.end as isize {
                continue;
            }
            for ((&(row, offset), block), &mass) in
                cell.pairs.iter().zip(&cell.stiffness).zip(&cell.mass)
            {
                let node = (base + row) as usize;
                if !nodes.contains(&node) {
                    continue;
                }
                let s = k.start(node - nodes.start, offset);
                for (v, b) in k_part[s..s + P * P].iter_mut().zip(block) {
                    *v += b;
                }
                m_part[m.start(node - nodes.start, offset)] += mass;
            }
        }
    };
    {
        let (k_low, k_high) = k_values.split_at_mut(k.start(half, 0));
        let (m_low, m_high) = m_values.split_at_mut(m.start(half, 0));
        parallel::join(
            || add_cells(0..half, k_low, m_low),
            || add_cells(half..grid.node_count(), k_high, m_high),
        );
    }
    (k.values, m.values) = (k_values, m_values);
    let dof_of = dof_map(&grid, &disc.layout, supports);
    let dofs = dof_of.iter().flatten().count();
    let inertia = [
        section.inertia_w,
        section.inertia_theta,
        section.inertia_theta,
    ];
    let (stiffness, mass) = parallel::join(
        || k.into_matrix(&dof_of, dofs, |pair, a, b| pair[a * P + b]),
        || {
            m.into_matrix(&dof_of, dofs, |pair, a, b| {
                if a == b { inertia[a] * pair[0] } else { 0.0 }
            })
        },
    );
    Ok(Assembled {
        stiffness,
        mass,
        dof_of,
    })
}

/// Numbers the free DOFs node by node. With simple supports, `w` and
/// `theta_y` of the nodes on `x = 0` and `x = L` are removed: the
/// Kronecker-delta property of RPIM makes the nodal value the field value.
fn dof_map(grid: &NodeGrid, layout: &DofLayout, supports: Supports) -> Vec<Option<usize>> {
    let mut next = 0;
    let mut map = Vec::with_capacity(grid.node_count() * layout.per_node());
    for node in 0..grid.node_count() {
        let (ix, _) = grid.indices(node);
        let on_support =
            supports == Supports::SimplySupported && (ix == 0 || ix == grid.nodes_x - 1);
        for &field in layout.fields() {
            if on_support && matches!(field, Field::W | Field::ThetaY) {
                map.push(None);
            } else {
                map.push(Some(next));
                next += 1;
            }
        }
    }
    map
}
