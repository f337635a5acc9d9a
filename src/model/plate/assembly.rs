//! Stiffness and mass of one Reissner–Mindlin span by background-cell
//! Gauss integration (paper Eqs. 33–43, MODEL.md "Plate model" with its
//! errata).
//!
//! `K = sum_gp w |J| (B_b^T D_b B_b + B_s^T D_s B_s)`, `M = sum_gp w |J|
//! N^T rho N`. Pairs of nodes couple only when both lie in one support
//! rectangle, so a node's neighbours are within `floor(2 chi)` grid steps
//! each way: the matrices are accumulated in per-node blocks over that fixed
//! neighbourhood (no triplet per Gauss point, which would be ~10^8 entries at
//! 27 x 65) and turned into triplets once.

use std::collections::HashMap;

use faer::sparse::{SparseColMat, Triplet};

use super::grid::{NodeGrid, SupportWindow};
use super::quadrature::gauss_legendre;
use super::rpim::{MomentFactor, MomentFailure, Multiquadric, ShapeFunctions};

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
/// fields decouple (`B = 0`, `I_1 = 0` in Eqs. 16, 42). The strain rows below
/// place each entry by field, so a 5-DOF layout (box girders) needs only the
/// membrane rows `B_I` (Eq. 35) and the `A` block added.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DofLayout {
    fields: &'static [Field],
}

/// Most fields a node can carry.
const MAX_FIELDS: usize = 5;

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

    /// `D_b` (MODEL.md), N m.
    fn d_bending(&self) -> [[f64; 3]; 3] {
        let (d, nu) = (self.bending, self.poisson);
        [
            [d, nu * d, 0.0],
            [nu * d, d, 0.0],
            [0.0, 0.0, d * (1.0 - nu) / 2.0],
        ]
    }

    /// `D_s = k G h I_2`, N/m.
    fn d_shear(&self) -> [[f64; 2]; 2] {
        [[self.shear, 0.0], [0.0, self.shear]]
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

/// Per-node blocks over the fixed neighbourhood `|dix|, |diy| <= reach`.
struct BlockStore {
    reach: usize,
    span: usize,
    per_node: usize,
    grid: NodeGrid,
    values: Vec<f64>,
}

impl BlockStore {
    fn new(grid: NodeGrid, reach: usize, per_node: usize) -> Self {
        let span = 2 * reach + 1;
        Self {
            reach,
            span,
            per_node,
            grid,
            values: vec![0.0; grid.node_count() * span * span * per_node * per_node],
        }
    }

    fn block_start(&self, i: usize, j: usize) -> usize {
        let (ix, iy) = self.grid.indices(i);
        let (jx, jy) = self.grid.indices(j);
        let ox = jx + self.reach - ix;
        let oy = jy + self.reach - iy;
        debug_assert!(
            ox < self.span && oy < self.span,
            "node pair outside the coupling reach"
        );
        ((i * self.span + ox) * self.span + oy) * self.per_node * self.per_node
    }

    /// Adds `block` (row-major, `per_node^2`) at `(i, j)` and its transpose at `(j, i)`.
    fn add_symmetric(&mut self, i: usize, j: usize, block: &[f64]) {
        let p = self.per_node;
        let s = self.block_start(i, j);
        for (v, b) in self.values[s..s + p * p].iter_mut().zip(block) {
            *v += b;
        }
        if i != j {
            let t = self.block_start(j, i);
            for a in 0..p {
                for b in 0..p {
                    self.values[t + b * p + a] += block[a * p + b];
                }
            }
        }
    }

    fn into_matrix(self, dof_of: &[Option<usize>], dofs: usize) -> SparseColMat<usize, f64> {
        let p = self.per_node;
        let mut triplets = Vec::new();
        for i in 0..self.grid.node_count() {
            let (ix, iy) = self.grid.indices(i);
            for ox in 0..self.span {
                for oy in 0..self.span {
                    let (Some(jx), Some(jy)) = (
                        (ix + ox).checked_sub(self.reach),
                        (iy + oy).checked_sub(self.reach),
                    ) else {
                        continue;
                    };
                    if jx >= self.grid.nodes_x || jy >= self.grid.nodes_y {
                        continue;
                    }
                    let j = self.grid.node(jx, jy);
                    let s = ((i * self.span + ox) * self.span + oy) * p * p;
                    for a in 0..p {
                        for b in 0..p {
                            let v = self.values[s + a * p + b];
                            if let (Some(r), Some(c), true) =
                                (dof_of[i * p + a], dof_of[j * p + b], v != 0.0)
                            {
                                triplets.push(Triplet::new(r, c, v));
                            }
                        }
                    }
                }
            }
        }
        SparseColMat::try_new_from_triplets(dofs, dofs, &triplets)
            .expect("unique, in-range triplets")
    }
}

/// Strain rows of one node: `rows[r][column]`, columns in layout order.
type Rows<const R: usize> = [[f64; MAX_FIELDS]; R];

/// `B_II` of node `I` with the Eq. (12)/(36) errata: curvature
/// `[theta_x,x ; theta_y,y ; theta_x,y + theta_y,x]`.
fn curvature_rows(layout: &DofLayout, phi_x: f64, phi_y: f64) -> Rows<3> {
    let mut rows = [[0.0; MAX_FIELDS]; 3];
    if let Some(tx) = layout.offset(Field::ThetaX) {
        rows[0][tx] = phi_x;
        rows[2][tx] = phi_y;
    }
    if let Some(ty) = layout.offset(Field::ThetaY) {
        rows[1][ty] = phi_y;
        rows[2][ty] = phi_x;
    }
    rows
}

/// `B_III` of node `I` with the Eq. (37) errata: shear
/// `[theta_x + w,x ; theta_y + w,y]`.
fn shear_rows(layout: &DofLayout, phi: f64, phi_x: f64, phi_y: f64) -> Rows<2> {
    let mut rows = [[0.0; MAX_FIELDS]; 2];
    if let Some(w) = layout.offset(Field::W) {
        rows[0][w] = phi_x;
        rows[1][w] = phi_y;
    }
    if let Some(tx) = layout.offset(Field::ThetaX) {
        rows[0][tx] = phi;
    }
    if let Some(ty) = layout.offset(Field::ThetaY) {
        rows[1][ty] = phi;
    }
    rows
}

/// Adds `weight * B_I^T D B_J` for every pair `I <= J` of the support.
fn add_btdb<const R: usize>(
    store: &mut BlockStore,
    nodes: &[usize],
    rows: &[Rows<R>],
    d: &[[f64; R]; R],
    weight: f64,
) {
    let p = store.per_node;
    let db: Vec<Rows<R>> = rows
        .iter()
        .map(|b| {
            let mut out = [[0.0; MAX_FIELDS]; R];
            for r in 0..R {
                for c in 0..p {
                    out[r][c] = weight * (0..R).map(|s| d[r][s] * b[s][c]).sum::<f64>();
                }
            }
            out
        })
        .collect();
    let mut block = vec![0.0; p * p];
    for i in 0..nodes.len() {
        for j in i..nodes.len() {
            for a in 0..p {
                // The diagonal block is filled from its upper triangle so that
                // K is exactly symmetric.
                let first = if i == j { a } else { 0 };
                for b in first..p {
                    let v: f64 = (0..R).map(|r| rows[i][r][a] * db[j][r][b]).sum();
                    block[a * p + b] = v;
                    if i == j {
                        block[b * p + a] = v;
                    }
                }
            }
            store.add_symmetric(nodes[i], nodes[j], &block);
        }
    }
}

/// Adds `weight * N_I^T rho N_J` (paper Eqs. 40–42 with `I_1 = 0`).
fn add_mass(
    store: &mut BlockStore,
    layout: &DofLayout,
    section: &Section,
    sf: &ShapeFunctions,
    weight: f64,
) {
    let p = layout.per_node();
    let inertia: Vec<f64> = layout
        .fields()
        .iter()
        .map(|f| match f {
            Field::U | Field::V | Field::W => section.inertia_w,
            Field::ThetaX | Field::ThetaY => section.inertia_theta,
        })
        .collect();
    let mut block = vec![0.0; p * p];
    for i in 0..sf.nodes.len() {
        for j in i..sf.nodes.len() {
            let pp = weight * sf.phi[i] * sf.phi[j];
            for a in 0..p {
                block[a * p + a] = inertia[a] * pp;
            }
            store.add_symmetric(sf.nodes[i], sf.nodes[j], &block);
        }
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

/// Gauss points `(x, y, weight)` of one background cell (the cell of the
/// node grid with lower-left node `(cx, cy)`), `n x n` points.
fn cell_points(
    grid: &NodeGrid,
    cx: usize,
    cy: usize,
    rule: &(Vec<f64>, Vec<f64>),
) -> Vec<(f64, f64, f64)> {
    let (xi, wi) = rule;
    let jacobian = 0.25 * grid.dx * grid.dy;
    let mut out = Vec::with_capacity(xi.len() * xi.len());
    for (a, wa) in xi.iter().zip(wi) {
        for (b, wb) in xi.iter().zip(wi) {
            let x = (cx as f64 + 0.5 * (1.0 + a)) * grid.dx;
            let y = (cy as f64 + 0.5 * (1.0 + b)) * grid.dy;
            out.push((x, y, wa * wb * jacobian));
        }
    }
    out
}

/// Assembles `K` and `M` of one span and removes the essential DOFs.
pub fn assemble(
    disc: &Discretisation,
    section: &Section,
    supports: Supports,
) -> Result<Assembled, AssemblyFailure> {
    let grid = disc.grid;
    let layout = disc.layout;
    let p = layout.per_node();
    // Two nodes of one support are at most floor(2 chi) steps apart.
    let reach = (2.0 * disc.support_factor + 1e-6).floor() as usize;
    let mut k = BlockStore::new(grid, reach, p);
    let mut m = BlockStore::new(grid, reach, p);
    let mut shapes = LocalShapes {
        disc,
        factors: HashMap::new(),
    };
    let full_rule = gauss_legendre(disc.gauss_points);
    let shear_rule = gauss_legendre(disc.shear_gauss_points);
    let separate_shear = disc.shear_gauss_points != disc.gauss_points;
    let (d_b, d_s) = (section.d_bending(), section.d_shear());
    for cx in 0..grid.nodes_x - 1 {
        for cy in 0..grid.nodes_y - 1 {
            for (x, y, weight) in cell_points(&grid, cx, cy, &full_rule) {
                let sf = shapes.at(x, y)?;
                let bending: Vec<Rows<3>> = (0..sf.nodes.len())
                    .map(|i| curvature_rows(&layout, sf.dphi_dx[i], sf.dphi_dy[i]))
                    .collect();
                add_btdb(&mut k, &sf.nodes, &bending, &d_b, weight);
                if !separate_shear {
                    let shear: Vec<Rows<2>> = (0..sf.nodes.len())
                        .map(|i| shear_rows(&layout, sf.phi[i], sf.dphi_dx[i], sf.dphi_dy[i]))
                        .collect();
                    add_btdb(&mut k, &sf.nodes, &shear, &d_s, weight);
                }
                add_mass(&mut m, &layout, section, &sf, weight);
            }
            if separate_shear {
                for (x, y, weight) in cell_points(&grid, cx, cy, &shear_rule) {
                    let sf = shapes.at(x, y)?;
                    let shear: Vec<Rows<2>> = (0..sf.nodes.len())
                        .map(|i| shear_rows(&layout, sf.phi[i], sf.dphi_dx[i], sf.dphi_dy[i]))
                        .collect();
                    add_btdb(&mut k, &sf.nodes, &shear, &d_s, weight);
                }
            }
        }
    }
    let dof_of = dof_map(&grid, &layout, supports);
    let dofs = dof_of.iter().flatten().count();
    Ok(Assembled {
        stiffness: k.into_matrix(&dof_of, dofs),
        mass: m.into_matrix(&dof_of, dofs),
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
