//! The regular node grid of one span and the rectangular support domains of
//! RPIM (MODEL.md, "RPIM shape functions").

/// Regular `nodes_x x nodes_y` grid on `[0, length] x [0, width]`.
///
/// Node numbering is `ix * nodes_y + iy` (the short direction fastest), which
/// keeps the bandwidth of the assembled matrices proportional to `nodes_y`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeGrid {
    pub nodes_x: usize,
    pub nodes_y: usize,
    /// m
    pub dx: f64,
    /// m
    pub dy: f64,
}

/// A support domain: the node index rectangle `ix0..=ix1 x iy0..=iy1`.
///
/// Because the grid is regular, the support set of any point is such a
/// rectangle, and the rectangle is the cache key of the RPIM moment matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SupportWindow {
    pub ix0: usize,
    pub ix1: usize,
    pub iy0: usize,
    pub iy1: usize,
}

/// Relative tolerance (in nodal spacings) for a node on the boundary of a
/// support rectangle to count as inside: `chi = 2` would otherwise flip
/// between 4 and 5 nodes per direction with rounding.
const EDGE_TOLERANCE: f64 = 1e-9;

impl NodeGrid {
    pub fn new(length: f64, width: f64, nodes_x: usize, nodes_y: usize) -> Self {
        Self {
            nodes_x,
            nodes_y,
            dx: length / (nodes_x - 1) as f64,
            dy: width / (nodes_y - 1) as f64,
        }
    }

    pub fn node_count(&self) -> usize {
        self.nodes_x * self.nodes_y
    }

    pub fn node(&self, ix: usize, iy: usize) -> usize {
        ix * self.nodes_y + iy
    }

    /// `(ix, iy)` of a node.
    pub fn indices(&self, node: usize) -> (usize, usize) {
        (node / self.nodes_y, node % self.nodes_y)
    }

    /// Coordinates of a node, m.
    pub fn position(&self, node: usize) -> (f64, f64) {
        let (ix, iy) = self.indices(node);
        (ix as f64 * self.dx, iy as f64 * self.dy)
    }

    /// The nodes inside the rectangle of half-sizes `chi dx`, `chi dy`
    /// centred on `(x, y)` (MODEL.md: the support domain).
    pub fn support(&self, x: f64, y: f64, chi: f64) -> SupportWindow {
        let (ix0, ix1) = window_1d(x / self.dx, chi, self.nodes_x);
        let (iy0, iy1) = window_1d(y / self.dy, chi, self.nodes_y);
        SupportWindow { ix0, ix1, iy0, iy1 }
    }
}

/// Index range `ceil(t - chi) ..= floor(t + chi)` clipped to the grid.
fn window_1d(t: f64, chi: f64, count: usize) -> (usize, usize) {
    let lo = (t - chi - EDGE_TOLERANCE).ceil().max(0.0) as usize;
    let hi = ((t + chi + EDGE_TOLERANCE).floor().max(0.0) as usize).min(count - 1);
    (lo.min(count - 1), hi)
}

impl SupportWindow {
    pub fn node_count(&self) -> usize {
        (self.ix1 + 1 - self.ix0) * (self.iy1 + 1 - self.iy0)
    }

    /// Node numbers of the window, in grid order.
    pub fn nodes(&self, grid: &NodeGrid) -> Vec<usize> {
        self.node_iter(grid).collect()
    }

    /// [`Self::nodes`], without collecting them.
    pub fn node_iter<'a>(&self, grid: &'a NodeGrid) -> impl Iterator<Item = usize> + 'a {
        let (iy0, iy1) = (self.iy0, self.iy1);
        (self.ix0..=self.ix1).flat_map(move |ix| (iy0..=iy1).map(move |iy| grid.node(ix, iy)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_support_holds_at_most_25_nodes() {
        // MODEL.md: chi = 2.4 on the paper's 0.5 m grid holds up to 25 nodes.
        let grid = NodeGrid::new(32.0, 13.0, 65, 27);
        let mut largest = 0;
        for i in 0..=640 {
            for j in 0..=260 {
                let w = grid.support(i as f64 * 0.05, j as f64 * 0.05, 2.4);
                largest = largest.max(w.node_count());
            }
        }
        assert_eq!(largest, 25);
        assert_eq!(grid.support(16.0, 6.5, 2.4).node_count(), 25);
        assert_eq!(grid.support(0.0, 0.0, 2.4).node_count(), 9);
    }

    #[test]
    fn boundary_nodes_count_as_inside() {
        let grid = NodeGrid::new(10.0, 10.0, 11, 11);
        let w = grid.support(5.0, 5.0, 2.0);
        assert_eq!((w.ix0, w.ix1, w.iy0, w.iy1), (3, 7, 3, 7));
    }
}
