//! Deflection rows along a rail line, tabulated once per deck.
//!
//! Contact points move along fixed lines `y = rail_y`, so the row `N(x)` of
//! a wheel (and everything linear in it, such as `N Φ`) is a function of `x`
//! alone. It is smooth between the positions where the interpolation's
//! support changes (a new node set: RPIM is discontinuous there, a beam
//! element boundary is not smooth), so the table is piecewise: each piece is
//! a maximal interval with one support (found from the rows' DOF lists,
//! boundaries bisected down to adjacent floats), holding the
//! Chebyshev interpolant of the row on that interval. A piece is accepted
//! only if the interpolant matches the exact row at interleaved check
//! points to [`TOLERANCE`] of the largest row value; otherwise it is refit
//! at a higher degree, then split. A piece narrowed down to [`MIN_PIECE`]
//! that still fails holds a support change that keeps the DOF list (a jump
//! of the row): it is split at the jump, found down to adjacent floats.
//! Whatever stays uncovered is left to the exact evaluation by the caller.
//!
//! The error bound is checked against `SpanModel::deflection_row` when the
//! table is built, and tested at random points (`rail_rows_match_the_exact_rows`).

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use foldhash::HashMap;

use crate::model::bridge::{InterpolationRow, SpanModel};
use crate::parallel;
use crate::solver::SolveError;
use crate::solver::deck::Band;
use crate::solver::linear::dot;
use crate::solver::vector_state;

/// Largest accepted difference between a tabulated and an exact row entry,
/// relative to the largest row entry on the line.
pub const TOLERANCE: f64 = 1e-10;

/// Points of the first scan for changes of support.
const SCAN_POINTS: usize = 1024;

/// Chebyshev degrees tried before a piece is split.
const DEGREES: [usize; 3] = [7, 15, 31];

/// Pieces narrower than this (relative to the span) that still fail the
/// check are left to exact evaluation.
const MIN_PIECE: f64 = 1e-6;

/// One interval of one support.
#[derive(Debug, Clone)]
struct Piece {
    a: f64,
    b: f64,
    /// Index of the piece's DOF list among the line's distinct ones.
    pattern: usize,
    /// Band columns of the row, in the row's order.
    columns: Vec<usize>,
    /// Chebyshev coefficients, `coefficients[k * columns + c]`.
    coefficients: Vec<f64>,
    /// Those of `N Φ`, `phi[k * modes + i]`.
    phi: Vec<f64>,
    /// Those of `R N^T` on the whole band, `residual[c * (degree + 1) + k]`
    /// (empty without the residual).
    residual: Vec<f64>,
}

impl Piece {
    fn degree(&self) -> usize {
        self.coefficients.len() / self.columns.len().max(1) - 1
    }

    /// The local coordinate of `x` in `[-1, 1]`.
    fn local(&self, x: f64) -> f64 {
        (2.0 * x - self.a - self.b) / (self.b - self.a)
    }

    /// Appends `C V[cols]`: the piece's Chebyshev coefficients (`terms x
    /// cols`) times the rows at its columns of `v` (`band x width`,
    /// row-major), `terms x width` row-major with rows `stride` apart (the
    /// padding zero); `gathered` is scratch for `V[cols]`.
    fn times_rows(
        &self,
        v: &[f64],
        width: usize,
        stride: usize,
        gathered: &mut Vec<f64>,
        out: &mut Vec<f64>,
    ) {
        let (n, cols) = (self.degree() + 1, self.columns.len());
        gathered.clear();
        for &c in &self.columns {
            gathered.extend_from_slice(&v[c * width..(c + 1) * width]);
        }
        let start = out.len();
        out.resize(start + n * stride, 0.0);
        // Row-major with a stride as the transpose of column-major:
        // `MatMut::from_row_major_slice_with_stride_mut` of faer 0.24 lays the
        // slice out column-major (faer-rs pull request 267).
        matmul(
            MatMut::from_column_major_slice_with_stride_mut(&mut out[start..], width, n, stride)
                .transpose_mut(),
            Accum::Replace,
            MatRef::from_row_major_slice(&self.coefficients, n, cols),
            MatRef::from_row_major_slice(gathered, cols, width),
            1.0,
            Par::Seq,
        );
        vector_state::clear();
    }

    /// The row in band columns for Chebyshev weights `t`.
    fn row(&self, t: &[f64], out: &mut Vec<(usize, f64)>) {
        let cols = self.columns.len();
        out.clear();
        out.extend(self.columns.iter().map(|&c| (c, 0.0)));
        for (k, &w) in t.iter().enumerate() {
            for (o, v) in out
                .iter_mut()
                .zip(&self.coefficients[k * cols..(k + 1) * cols])
            {
                o.1 += w * v;
            }
        }
    }
}

/// `T_0(s) .. T_degree(s)` into `out`.
fn chebyshev(s: f64, degree: usize, out: &mut Vec<f64>) {
    out.clear();
    out.resize(degree + 1, s);
    out[0] = 1.0;
    // The recurrence on two running values, not on `out` (a push per term
    // cost more than the term).
    let (mut before, mut last) = (1.0, s);
    for o in out.iter_mut().skip(2) {
        let next = 2.0 * s * last - before;
        *o = next;
        (before, last) = (last, next);
    }
}

/// The rows along one rail line.
#[derive(Debug, Clone)]
pub struct RailLine {
    y: f64,
    length: f64,
    pieces: Vec<Piece>,
    modes: usize,
}

/// A point of a rail line located in its table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Located {
    piece: usize,
    s: f64,
}

impl RailLine {
    /// Tabulates the rows of `span` along `y` in `band` columns, with `N Φ`
    /// from `phi_band` (`band x modes`, row-major) and, given the residual
    /// flexibility `R` on the band (row-major), `R N^T`.
    pub fn new(
        span: &dyn SpanModel,
        y: f64,
        band: &Band,
        phi_band: &[f64],
        modes: usize,
        residual: Option<&[f64]>,
    ) -> Result<Self, SolveError> {
        let length = span.length();
        let mut builder = Builder {
            span,
            y,
            band,
            row: InterpolationRow::new(),
            dofs: Vec::new(),
            patterns: Vec::new(),
            scale: 0.0,
            last: 0,
        };
        // Scan for changes of the DOF list, then bisect each.
        let xs: Vec<f64> = (0..=SCAN_POINTS)
            .map(|k| length * k as f64 / SCAN_POINTS as f64)
            .collect();
        let mut scanned = Vec::with_capacity(xs.len());
        for &x in &xs {
            scanned.push(builder.support_at(x)?);
        }
        // Intervals [start, end] of one pattern.
        let mut intervals: Vec<(f64, f64)> = Vec::new();
        let mut start = 0.0;
        for k in 0..SCAN_POINTS {
            if scanned[k] != scanned[k + 1] {
                let pattern = scanned[k];
                // Down to adjacent floats: every x is then on a piece, and on
                // the side `deflection_row` puts it (wheels at multiples of
                // one step's travel land on these boundaries exactly).
                let (lo, hi) = bisect(xs[k], xs[k + 1], |mid| {
                    Ok(Some(builder.support_at(mid)? == pattern))
                })?
                .expect("the predicate always answers");
                if lo > start {
                    intervals.push((start, lo));
                }
                start = hi;
            }
        }
        intervals.push((start, length));
        let mut pieces = Vec::new();
        for (a, b) in intervals {
            builder.fit(a, b, length, &mut pieces)?;
        }
        // The check ran against the scale of the rows seen.
        let tolerance = TOLERANCE * builder.scale;
        pieces.retain(|p: &Fitted| p.error <= tolerance);
        let pieces = pieces
            .into_iter()
            .map(|f| {
                let mut piece = f.piece;
                let n = piece.degree() + 1;
                let cols = piece.columns.len();
                let mut phi = Vec::new();
                piece.times_rows(phi_band, modes, modes, &mut Vec::new(), &mut phi);
                piece.phi = phi;
                if let Some(r) = residual {
                    // (R N^T)[c] = sum over the row's columns a of R[c, a] N[a],
                    // and R is symmetric: R[c, a] is row a of R at c. One
                    // product, band x row columns by row columns x degree + 1.
                    let nb = band.len();
                    let rows_of_r =
                        Mat::<f64>::from_fn(nb, cols, |c, a| r[piece.columns[a] * nb + c]);
                    piece.residual = vec![0.0; nb * n];
                    matmul(
                        MatMut::from_row_major_slice_mut(&mut piece.residual, nb, n),
                        Accum::Replace,
                        rows_of_r.as_ref(),
                        MatRef::from_column_major_slice(&piece.coefficients, cols, n),
                        1.0,
                        Par::Seq,
                    );
                    vector_state::clear();
                }
                piece
            })
            .collect();
        Ok(Self {
            y,
            length,
            pieces,
            modes,
        })
    }

    /// Where `x` is in the table: `None` outside the span or on a support
    /// boundary (exact evaluation there).
    pub fn locate(&self, x: f64) -> Option<Located> {
        if !(0.0..=self.length).contains(&x) {
            return None;
        }
        let k = self.pieces.partition_point(|p| p.b < x);
        let p = self.pieces.get(k)?;
        (p.a <= x).then(|| Located {
            piece: k,
            s: p.local(x),
        })
    }

    /// [`Self::locate`] of a point near `near` (a stencil point, or where
    /// the point was a step before): the same answer, without the
    /// bisection if `x` is on `near`'s piece.
    pub fn locate_near(&self, near: Located, x: f64) -> Option<Located> {
        let k = near.piece;
        let Some(p) = self.pieces.get(k) else {
            return self.locate(x);
        };
        // The first piece ending at or after `x`, as `locate` finds it.
        let first = k == 0 || self.pieces[k - 1].b < x;
        if first && p.a <= x && x <= p.b && (0.0..=self.length).contains(&x) {
            return Some(Located {
                piece: k,
                s: p.local(x),
            });
        }
        self.locate(x)
    }

    /// Whether two located points share one support (the same DOF list).
    pub fn same_support(&self, a: Located, b: Located) -> bool {
        self.pieces[a.piece].pattern == self.pieces[b.piece].pattern
    }

    /// Whether two located points are on one piece (one interpolant).
    pub fn same_piece(&self, a: Located, b: Located) -> bool {
        a.piece == b.piece
    }

    /// The Chebyshev values of a located point.
    pub fn basis(&self, at: Located, out: &mut Vec<f64>) {
        chebyshev(at.s, self.pieces[at.piece].degree(), out);
    }

    /// The row in band columns for Chebyshev weights `t` on `at`'s piece
    /// (a point's [`Self::basis`], or a combination of several on that piece).
    pub fn row(&self, at: Located, t: &[f64], out: &mut Vec<(usize, f64)>) {
        self.pieces[at.piece].row(t, out);
    }

    /// `N Φ` for Chebyshev weights `t` on `at`'s piece.
    pub fn phi(&self, at: Located, t: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.resize(self.modes, 0.0);
        add_terms(t, &self.pieces[at.piece].phi, self.modes, 1.0, out);
    }

    /// `R N^T` for Chebyshev weights `t` on `at`'s piece, on the columns of
    /// `row` (`out[k]` on `row[k].0`); false without the residual.
    pub fn residual(
        &self,
        at: Located,
        t: &[f64],
        row: &[(usize, f64)],
        out: &mut Vec<f64>,
    ) -> bool {
        let p = &self.pieces[at.piece];
        if p.residual.is_empty() {
            return false;
        }
        let n = p.degree() + 1;
        out.clear();
        out.extend(
            row.iter()
                .map(|&(c, _)| dot(&p.residual[c * n..(c + 1) * n], t)),
        );
        true
    }

    /// [`LineProducts`] of `vectors`, each over the band.
    pub fn products(&self, vectors: &[&[f64]]) -> LineProducts {
        let count = vectors.len();
        // The vectors side by side, `band x count`.
        let band = vectors.first().map_or(0, |v| v.len());
        let side_by_side: Vec<f64> = (0..band)
            .flat_map(|c| vectors.iter().map(move |g| g[c]))
            .collect();
        let mut gathered = Vec::new();
        let pieces = self
            .pieces
            .iter()
            .map(|p| {
                let mut values = Vec::new();
                let stride = count.next_multiple_of(LANES);
                p.times_rows(&side_by_side, count, stride, &mut gathered, &mut values);
                values
            })
            .collect();
        LineProducts { pieces, count }
    }

    /// Memory held, bytes.
    pub fn bytes(&self) -> usize {
        self.pieces
            .iter()
            .map(|p| {
                8 * (p.columns.len() + p.coefficients.len() + p.phi.len() + p.residual.len()) + 40
            })
            .sum()
    }
}

/// Fixed band vectors `g_p` (the probes' residual rows) against the rows
/// along a rail line, tabulated on its pieces: `g_p . N(x)^T = sum over k
/// of T_k(s) values[k * stride + p]`, the vectors side by side (`stride`
/// their count padded to [`LANES`]). A moving row then meets every vector in
/// `terms x count` products, not in a dot over the band per vector.
#[derive(Debug, Clone)]
pub struct LineProducts {
    /// Per piece, `terms x stride`, row-major, the padding zero.
    pieces: Vec<Vec<f64>>,
    count: usize,
}

/// The vectors [`LineProducts::add`] sums at a time, in registers.
const LANES: usize = 8;

impl LineProducts {
    /// `out[p] += scale g_p . N^T` for the row of Chebyshev weights `t` on
    /// `at`'s piece (a point's [`RailLine::basis`], or a combination of
    /// several on that piece).
    pub fn add(&self, at: Located, t: &[f64], scale: f64, out: &mut [f64]) {
        let terms = &self.pieces[at.piece];
        let stride = self.count.next_multiple_of(LANES);
        for (lane, out) in out[..self.count].chunks_mut(LANES).enumerate() {
            let mut sum = [0.0; LANES];
            for (&w, term) in t.iter().zip(terms.chunks_exact(stride)) {
                let values: &[f64; LANES] = term[lane * LANES..(lane + 1) * LANES]
                    .try_into()
                    .expect("rows padded to LANES");
                for (s, v) in sum.iter_mut().zip(values) {
                    *s += w * v;
                }
            }
            for (o, s) in out.iter_mut().zip(sum) {
                *o += scale * s;
            }
        }
    }
}

/// `out += scale sum over k of t[k] terms[k]`, `terms` a piece's table of
/// `width` values per Chebyshev term.
fn add_terms(t: &[f64], terms: &[f64], width: usize, scale: f64, out: &mut [f64]) {
    for (&w, term) in t.iter().zip(terms.chunks_exact(width.max(1))) {
        for (o, v) in out.iter_mut().zip(term) {
            *o += scale * w * v;
        }
    }
}

/// A fitted piece and its largest error at the check points.
struct Fitted {
    piece: Piece,
    error: f64,
}

impl Fitted {
    /// Drops the highest coefficients while the error bound (the check's
    /// error plus the dropped coefficients, `|T_k| <= 1`) stays within
    /// `tolerance`: fewer terms per evaluation.
    fn chop(&mut self, tolerance: f64) {
        let p = &mut self.piece;
        let cols = p.columns.len().max(1);
        let (n, error) = kept_terms(p.degree() + 1, self.error, tolerance, |k| {
            p.coefficients[k * cols..(k + 1) * cols]
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()))
        });
        self.error = error;
        p.coefficients.truncate(n * cols);
    }
}

/// How many of `n` terms stay, and the bound after dropping the rest: the
/// last terms go, at least one staying, while `bound` plus what each adds
/// (`size(k)` for term `k`) stays within `limit`.
fn kept_terms(
    mut n: usize,
    mut bound: f64,
    limit: f64,
    size: impl Fn(usize) -> f64,
) -> (usize, f64) {
    while n > 1 {
        let last = size(n - 1);
        if bound + last > limit {
            break;
        }
        bound += last;
        n -= 1;
    }
    (n, bound)
}

struct Builder<'a> {
    span: &'a dyn SpanModel,
    y: f64,
    band: &'a Band,
    row: InterpolationRow,
    dofs: Vec<usize>,
    /// The distinct DOF lists seen.
    patterns: Vec<Vec<usize>>,
    /// The largest row entry seen.
    scale: f64,
    /// The index of the last pattern matched.
    last: usize,
}

impl Builder<'_> {
    /// The exact row at `x` (kept in `self.row`) and the index of its DOF list.
    fn pattern_at(&mut self, x: f64) -> Result<usize, SolveError> {
        self.span.deflection_row(x, self.y, &mut self.row)?;
        for &(_, v) in &self.row {
            self.scale = self.scale.max(v.abs());
        }
        self.dofs.clear();
        self.dofs.extend(self.row.iter().map(|&(d, _)| d));
        Ok(self.pattern_index())
    }

    /// The index of the DOF list at `x`, without the row's values (the scan
    /// for support changes and their bisection need no more).
    fn support_at(&mut self, x: f64) -> Result<usize, SolveError> {
        self.span.deflection_dofs(x, self.y, &mut self.dofs)?;
        Ok(self.pattern_index())
    }

    /// The index of `self.dofs` among the distinct DOF lists seen (added if new).
    fn pattern_index(&mut self) -> usize {
        // The scan and the fits move along the line: the pattern is nearly
        // always the last one matched.
        if self.patterns.get(self.last) != Some(&self.dofs) {
            self.last = match self.patterns.iter().rposition(|p| *p == self.dofs) {
                Some(k) => k,
                None => {
                    self.patterns.push(self.dofs.clone());
                    self.patterns.len() - 1
                }
            };
        }
        self.last
    }

    /// Fits `[a, b]` (one support at its ends) and pushes the pieces that
    /// cover it; a piece with another support inside, or whose interpolant
    /// misses the check at every degree, is split in two.
    fn fit(
        &mut self,
        a: f64,
        b: f64,
        length: f64,
        out: &mut Vec<Fitted>,
    ) -> Result<(), SolveError> {
        let tolerance = TOLERANCE * self.scale.max(f64::MIN_POSITIVE);
        let mut best: Option<Fitted> = None;
        for &degree in &DEGREES {
            match self.fit_degree(a, b, degree)? {
                Some(mut f) if f.error <= tolerance => {
                    f.chop(tolerance);
                    out.push(f);
                    return Ok(());
                }
                Some(f) => best = Some(f),
                None => {
                    best = None;
                    break;
                }
            }
        }
        if b - a > MIN_PIECE * length {
            let mid = 0.5 * (a + b);
            self.fit(a, mid, length, out)?;
            return self.fit(mid, b, length, out);
        }
        // Too narrow to split in halves: a jump of the interpolation inside
        // (its node set changes, its DOF list does not), split at the jump.
        if self.split_at_jump(a, b, tolerance, out)? {
            return Ok(());
        }
        // Kept only if the check passes (it did not), so the caller
        // evaluates exactly here.
        if let Some(f) = best {
            out.push(f);
        }
        Ok(())
    }

    /// Fits `[a, b]` (one DOF list) as two pieces either side of the point
    /// where its row jumps, found by bisection down to adjacent floats (a
    /// point is on the side of the end whose row it is nearer): the jump is
    /// where `deflection_row` puts it, so every `x` (wheels land on such
    /// points exactly, e.g. x = 1.2 m on the paper's plate) is on the piece
    /// of its own row. False, pushing nothing, if either piece fails the
    /// check (no single jump inside).
    fn split_at_jump(
        &mut self,
        a: f64,
        b: f64,
        tolerance: f64,
        out: &mut Vec<Fitted>,
    ) -> Result<bool, SolveError> {
        let values_at = |this: &mut Self, x: f64| -> Result<(usize, Vec<f64>), SolveError> {
            let pattern = this.pattern_at(x)?;
            Ok((pattern, this.row.iter().map(|&(_, v)| v).collect()))
        };
        let ((pattern, left), (_, right)) = (values_at(self, a)?, values_at(self, b)?);
        let distance = |row: &[f64], end: &[f64]| {
            row.iter()
                .zip(end)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
        };
        let Some((lo, hi)) = bisect(a, b, |mid| {
            let (p, row) = values_at(self, mid)?;
            Ok((p == pattern).then(|| distance(&row, &left) <= distance(&row, &right)))
        })?
        else {
            return Ok(false);
        };
        if lo <= a || hi >= b {
            return Ok(false);
        }
        let mut halves = Vec::with_capacity(2);
        for (p, q) in [(a, lo), (hi, b)] {
            match self.fit_degree(p, q, DEGREES[0])? {
                Some(mut f) if f.error <= tolerance => {
                    f.chop(tolerance);
                    halves.push(f);
                }
                _ => return Ok(false),
            }
        }
        out.extend(halves);
        Ok(true)
    }

    /// The interpolant of degree `degree` on `[a, b]` at the Chebyshev
    /// points of the first kind, and its error at the points between them;
    /// `None` if the support is not one across the piece.
    fn fit_degree(&mut self, a: f64, b: f64, degree: usize) -> Result<Option<Fitted>, SolveError> {
        let n = degree + 1;
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        let theta = |k: f64| std::f64::consts::PI * k / n as f64;
        let mut pattern = None;
        let mut values: Vec<Vec<f64>> = Vec::with_capacity(n);
        let mut columns: Vec<usize> = Vec::new();
        for k in 0..n {
            // Clamped: `mid ± half` may round past an end, and across a jump there.
            let x = (mid + half * theta(k as f64 + 0.5).cos()).clamp(a, b);
            let p = self.pattern_at(x)?;
            match pattern {
                None => {
                    pattern = Some(p);
                    columns.clear();
                    for &(dof, _) in &self.row {
                        columns.push(self.band.column(dof)?);
                    }
                }
                Some(q) if q != p => return Ok(None),
                Some(_) => {}
            }
            values.push(self.row.iter().map(|&(_, v)| v).collect());
        }
        let cols = columns.len();
        let mut coefficients = vec![0.0; n * cols];
        // T_j at the nodes, cos(j theta_k) = T_j(s_k), by the recurrence.
        let mut t = Vec::with_capacity(n);
        for (k, row) in values.iter().enumerate() {
            chebyshev(theta(k as f64 + 0.5).cos(), degree, &mut t);
            for (j, &tj) in t.iter().enumerate() {
                let w = if j == 0 { 1.0 } else { 2.0 } / n as f64 * tj;
                for (c, &v) in row.iter().enumerate() {
                    coefficients[j * cols + c] += w * v;
                }
            }
        }
        let piece = Piece {
            a,
            b,
            pattern: pattern.expect("n >= 1"),
            columns,
            coefficients,
            phi: Vec::new(),
            residual: Vec::new(),
        };
        // Check between the nodes and at both ends.
        let mut error: f64 = 0.0;
        let mut row = Vec::with_capacity(cols);
        let checks = (0..=n).map(|k| theta(k as f64).cos());
        for s in checks {
            let x = (mid + half * s).clamp(a, b);
            if self.pattern_at(x)? != piece.pattern {
                return Ok(None);
            }
            chebyshev(s, degree, &mut t);
            piece.row(&t, &mut row);
            for (r, &(_, exact)) in row.iter().zip(&self.row) {
                error = error.max((r.1 - exact).abs());
            }
        }
        Ok(Some(Fitted { piece, error }))
    }
}

/// The adjacent floats `lo < hi` in `[a, b]` between which `left` turns
/// from true to false, by bisection (`a` taken as left of it, `b` as right);
/// `None` as soon as `left` answers `None`.
fn bisect(
    a: f64,
    b: f64,
    mut left: impl FnMut(f64) -> Result<Option<bool>, SolveError>,
) -> Result<Option<(f64, f64)>, SolveError> {
    let (mut lo, mut hi) = (a, b);
    loop {
        let mid = lo + 0.5 * (hi - lo);
        if mid <= lo || mid >= hi {
            return Ok(Some((lo, hi)));
        }
        match left(mid)? {
            Some(true) => lo = mid,
            Some(false) => hi = mid,
            None => return Ok(None),
        }
    }
}

/// A contact's curvature row `c` (a second difference of rows), as the
/// rail tables give it.
#[derive(Debug, Clone, Copy)]
pub enum Curvature<'a> {
    /// No curvature.
    None,
    /// Chebyshev weights on the contact's own piece (the stencil on one
    /// interpolant).
    OnPiece(&'a [f64]),
    /// `sum of w N(x_k)` over stencil points on other pieces of the line.
    Points(&'a [(Located, f64)]),
}

impl<'a> Curvature<'a> {
    /// From weights on the point's piece if any, else its stencil points if
    /// any, else none.
    pub fn of(on_piece: &'a [f64], points: &'a [(Located, f64)]) -> Self {
        if !on_piece.is_empty() {
            Curvature::OnPiece(on_piece)
        } else if !points.is_empty() {
            Curvature::Points(points)
        } else {
            Curvature::None
        }
    }
}

/// A point on a rail line with its Chebyshev values and its curvature.
#[derive(Debug, Clone, Copy)]
pub struct RailPoint<'a> {
    pub line: usize,
    pub at: Located,
    pub t: &'a [f64],
    pub curvature: Curvature<'a>,
}

impl RailPoint<'_> {
    /// The curvature's weights on the point's own piece (empty if none).
    fn on_piece(&self) -> &[f64] {
        match self.curvature {
            Curvature::OnPiece(t) => t,
            _ => &[],
        }
    }
}

/// The residual between pairs of rail points from blocks per pair of
/// pieces, each built when a run first meets it and kept for later runs
/// on the same deck.
///
/// On piece `p`, `N(x) = t(x)^T C_p` (on the piece's columns) and `R N(x)^T
/// = T_p t(x)` (the piece's residual table), so for `x'` on piece `q`
/// `N(x') R N(x)^T = t(x')^T G_qp t(x)` with `G_qp = C_q T_p[cols_q]`, of
/// `terms_q x terms_p`. Wheels at fixed spacings meet the same pairs of
/// pieces step after step: a pair then costs `2 terms²` products, not
/// `row x terms` and two dots over the row. `G_pq = G_qp^T`, so one block
/// serves both orders. A block keeps the leading terms that matter
/// ([`trimmed`]): the residual between pieces metres apart is smooth, and
/// its Chebyshev coefficients fall off fast.
#[derive(Debug)]
pub struct ResidualPairs {
    /// The global number of each line's first piece.
    starts: Vec<usize>,
    /// `(lo, hi)` global piece numbers to the block `G_hi,lo`; hashed
    /// with foldhash, as SipHash cost more than the look-up it served.
    index: HashMap<(usize, usize), Block>,
    blocks: Vec<f64>,
    /// Per caller's slot, the last `(lo, hi, block)` met there.
    recent: Vec<(usize, usize, Block)>,
    /// The most values `blocks` holds before it starts again.
    max_values: usize,
    /// What a block may leave out of a pair's value ([`trimmed`]):
    /// [`TOLERANCE`] of the largest at the pieces' midpoints.
    budget: f64,
    /// Scratch: `G^T` times two vectors, Chebyshev values, the rows
    /// `T_p[cols_q]` a new block is built from.
    y: [Vec<f64>; 2],
    t: Vec<f64>,
    gathered: Vec<f64>,
}

impl ResidualPairs {
    /// `None` if the tables hold no residual.
    pub fn new(rows: &RailRows) -> Option<Self> {
        let mut starts = Vec::with_capacity(rows.lines.len());
        let mut total = 0;
        for line in &rows.lines {
            if line.pieces.iter().any(|p| p.residual.is_empty()) {
                return None;
            }
            starts.push(total);
            total += line.pieces.len();
        }
        Some(Self {
            starts,
            index: HashMap::default(),
            blocks: Vec::new(),
            recent: Vec::new(),
            max_values: MAX_BLOCK_VALUES,
            budget: TOLERANCE * midpoint_scale(rows),
            y: Default::default(),
            t: Vec::new(),
            gathered: Vec::new(),
        })
    }

    /// The values its blocks hold.
    pub fn values(&self) -> usize {
        self.blocks.len()
    }

    /// `[N_a R N_b^T, N_a R c_b^T, N_b R c_a^T]` (`c` a point's curvature
    /// row) for two points of `rows`, the tables this was made for. `slot`
    /// is the caller's number for this pair of points: a slot that meets the
    /// same pieces as at its last call skips the look-up.
    pub fn pair(
        &mut self,
        rows: &RailRows,
        slot: usize,
        a: RailPoint<'_>,
        b: RailPoint<'_>,
    ) -> [f64; 3] {
        let ga = self.starts[a.line] + a.at.piece;
        let gb = self.starts[b.line] + b.at.piece;
        // Rows of the block belong to `hi`, its columns to `lo`.
        let (lo, hi, swapped) = if ga <= gb {
            (a, b, false)
        } else {
            (b, a, true)
        };
        let key = (ga.min(gb), ga.max(gb));
        if self.recent.len() <= slot {
            self.recent
                .resize(slot + 1, (usize::MAX, usize::MAX, Block::NONE));
        }
        let block = match self.recent[slot] {
            (l, h, block) if (l, h) == key => block,
            _ => {
                let block = self.block(rows, (lo.line, lo.at), (hi.line, hi.at));
                self.recent[slot] = (key.0, key.1, block);
                block
            }
        };
        let [value, mut hi_on_lo, mut lo_on_hi] = fused(
            &self.blocks[block.offset..],
            block.rows([hi.t, hi.on_piece()]),
            block.columns([lo.t, lo.on_piece()]),
            &mut self.y,
        );
        // Stencil points on other pieces, one block each.
        for (point, other, out) in [(hi, lo, &mut hi_on_lo), (lo, hi, &mut lo_on_hi)] {
            if let Curvature::Points(stencil) = other.curvature {
                for &(at, w) in stencil {
                    *out +=
                        w * self.product(rows, (point.line, point.at, point.t), (other.line, at));
                }
            }
        }
        if swapped {
            [value, hi_on_lo, lo_on_hi]
        } else {
            [value, lo_on_hi, hi_on_lo]
        }
    }

    /// `N_u R N(x)^T` between the row of weights `u` on a point's piece
    /// and the row at `x`.
    fn product(
        &mut self,
        rows: &RailRows,
        (line, at, u): (usize, Located, &[f64]),
        (x_line, x): (usize, Located),
    ) -> f64 {
        rows.lines[x_line].basis(x, &mut self.t);
        let t = std::mem::take(&mut self.t);
        let ga = self.starts[line] + at.piece;
        let gb = self.starts[x_line] + x.piece;
        let value = if ga <= gb {
            let b = self.block(rows, (line, at), (x_line, x));
            let (r, c) = (b.rows([&t, &[]]), b.columns([u, &[]]));
            fused(&self.blocks[b.offset..], r, c, &mut self.y)[0]
        } else {
            let b = self.block(rows, (x_line, x), (line, at));
            let (r, c) = (b.rows([u, &[]]), b.columns([&t, &[]]));
            fused(&self.blocks[b.offset..], r, c, &mut self.y)[0]
        };
        self.t = t;
        value
    }

    /// The block `G_hi,lo`, built if new (after dropping every block
    /// if they would pass `max_values`).
    fn block(&mut self, rows: &RailRows, lo: (usize, Located), hi: (usize, Located)) -> Block {
        let key = (
            self.starts[lo.0] + lo.1.piece,
            self.starts[hi.0] + hi.1.piece,
        );
        let (q, p) = (
            &rows.lines[hi.0].pieces[hi.1.piece],
            &rows.lines[lo.0].pieces[lo.1.piece],
        );
        let len = (q.degree() + 1) * block_width(p.degree() + 1);
        if self.blocks.len() + len > self.max_values && !self.index.contains_key(&key) {
            self.index.clear();
            self.blocks.clear();
            self.recent.fill((usize::MAX, usize::MAX, Block::NONE));
        }
        *self.index.entry(key).or_insert_with(|| {
            let offset = self.blocks.len();
            let (rows, columns) =
                pair_block(q, p, self.budget, &mut self.gathered, &mut self.blocks);
            Block {
                offset,
                rows,
                columns,
            }
        })
    }
}

/// The most values a [`ResidualPairs`] holds (64 MiB; the paper's train
/// on its plate builds about 10 MiB): a finer deck builds its blocks again
/// rather than grow without bound.
const MAX_BLOCK_VALUES: usize = 8 << 20;

/// `[t_r^T G t_c, t_r^T G c_c, c_r^T G t_c]` for a block `G` (at the start
/// of `block`, as [`pair_block`] lays it out) with rows on the piece of
/// `[t_r, c_r]` and columns on that of `[t_c, c_c]`; a `c` may be empty (no
/// curvature).
fn fused(
    block: &[f64],
    [t_r, c_r]: [&[f64]; 2],
    [t_c, c_c]: [&[f64]; 2],
    y: &mut [Vec<f64>; 2],
) -> [f64; 3] {
    let nc = t_c.len();
    match block_width(nc) {
        8 => fused_fixed::<8>(block, [t_r, c_r], [t_c, c_c]),
        12 => fused_fixed::<12>(block, [t_r, c_r], [t_c, c_c]),
        14 => fused_fixed::<14>(block, [t_r, c_r], [t_c, c_c]),
        16 => fused_fixed::<16>(block, [t_r, c_r], [t_c, c_c]),
        _ => {
            // y1 = G^T t_r, y2 = G^T c_r.
            let [y1, y2] = y;
            for (y, weights) in [(&mut *y1, t_r), (&mut *y2, c_r)] {
                y.clear();
                y.resize(nc, 0.0);
                for (row, &w) in block.chunks_exact(nc).zip(weights) {
                    for (o, &g) in y.iter_mut().zip(row) {
                        *o += w * g;
                    }
                }
            }
            [dot(y1, t_c), dot(y1, c_c), dot(y2, t_c)]
        }
    }
}

/// [`fused`] on rows padded to `W` values, which the compiler unrolls.
fn fused_fixed<const W: usize>(
    block: &[f64],
    [t_r, c_r]: [&[f64]; 2],
    [t_c, c_c]: [&[f64]; 2],
) -> [f64; 3] {
    let mut y = [[0.0; W]; 2];
    for (y, weights) in y.iter_mut().zip([t_r, c_r]) {
        for (row, &w) in block.chunks_exact(W).zip(weights) {
            let row: &[f64; W] = row.try_into().expect("rows of W values");
            // Indexed over the constant `W`: unrolled whatever the caller.
            for k in 0..W {
                y[k] += w * row[k];
            }
        }
    }
    let nc = t_c.len();
    let [y1, y2] = [&y[0][..nc], &y[1][..nc]];
    [dot(y1, t_c), dot(y1, c_c), dot(y2, t_c)]
}

/// The row width of a block whose columns have `terms` terms: padded to 8,
/// 12, 14 or 16 (nearly every piece; most have 13 or 11 terms, and a
/// narrower row is less of the block store to bring in from memory), else
/// `terms`.
fn block_width(terms: usize) -> usize {
    match terms {
        0..=8 => 8,
        9..=12 => 12,
        13..=14 => 14,
        15..=16 => 16,
        _ => terms,
    }
}

/// Appends `G_qp = C_q T_p[cols_q]`, `terms_q x terms_p` row-major, its
/// rows padded to [`block_width`]; `gathered` is scratch for `T_p[cols_q]`.
fn pair_block(
    q: &Piece,
    p: &Piece,
    budget: f64,
    gathered: &mut Vec<f64>,
    out: &mut Vec<f64>,
) -> (usize, usize) {
    let (nq, np) = (q.degree() + 1, p.degree() + 1);
    let (start, width) = (out.len(), block_width(np));
    q.times_rows(&p.residual, np, width, gathered, out);
    let (rows, columns) = trimmed(&out[start..], nq, np, budget);
    let kept = block_width(columns);
    if (rows, kept) != (nq, width) {
        for k in 0..rows {
            out.copy_within(
                start + k * width..start + k * width + columns,
                start + k * kept,
            );
            out[start + k * kept + columns..start + (k + 1) * kept].fill(0.0);
        }
        out.truncate(start + rows * kept);
    }
    (rows, columns)
}

/// The terms of `G_qp` (`nq x np`, padded rows as [`pair_block`] lays
/// them out) worth keeping: its last rows, then its last columns, go while
/// the sum of the magnitudes dropped stays within half of `budget` each.
/// Chebyshev values are at most 1, so a pair's value moves by at most
/// `budget`, and its convective terms by at most that times the largest
/// curvature weight: the rule [`Fitted::chop`] cuts a piece's terms by.
fn trimmed(block: &[f64], nq: usize, np: usize, budget: f64) -> (usize, usize) {
    let width = block_width(np);
    let g = |k: usize, l: usize| block[k * width + l].abs();
    let (rows, _) = kept_terms(nq, 0.0, 0.5 * budget, |k| (0..np).map(|l| g(k, l)).sum());
    let (columns, _) = kept_terms(np, 0.0, 0.5 * budget, |l| (0..rows).map(|k| g(k, l)).sum());
    (rows, columns)
}

/// The largest `|N R N^T|` at the midpoints of the pieces of `rows`.
fn midpoint_scale(rows: &RailRows) -> f64 {
    let (mut t, mut row, mut residual) = (Vec::new(), Vec::new(), Vec::new());
    let mut scale = 0.0f64;
    for line in &rows.lines {
        for piece in 0..line.pieces.len() {
            let at = Located { piece, s: 0.0 };
            line.basis(at, &mut t);
            line.row(at, &t, &mut row);
            if line.residual(at, &t, &row, &mut residual) {
                let value: f64 = row.iter().zip(&residual).map(|(&(_, v), r)| v * r).sum();
                scale = scale.max(value.abs());
            }
        }
    }
    scale
}

/// Where a block starts in [`ResidualPairs::blocks`] and the terms of the
/// row and column pieces it keeps.
#[derive(Debug, Clone, Copy)]
struct Block {
    offset: usize,
    rows: usize,
    columns: usize,
}

impl Block {
    const NONE: Self = Self {
        offset: 0,
        rows: 0,
        columns: 0,
    };

    /// A row point's weights, cut to the terms kept.
    fn rows<'a>(&self, [t, c]: [&'a [f64]; 2]) -> [&'a [f64]; 2] {
        [&t[..self.rows], &c[..self.rows.min(c.len())]]
    }

    /// A column point's weights, cut to the terms kept.
    fn columns<'a>(&self, [t, c]: [&'a [f64]; 2]) -> [&'a [f64]; 2] {
        [&t[..self.columns], &c[..self.columns.min(c.len())]]
    }
}

/// The deflection rows along both rail lines of a deck.
#[derive(Debug, Clone)]
pub struct RailRows {
    lines: Vec<RailLine>,
}

impl RailRows {
    /// [`RailLine::new`] of each rail line, side by side on their own
    /// threads (a line of the paper's plate takes ~50 ms).
    pub fn new(
        span: &dyn SpanModel,
        rail_y: [f64; 2],
        band: &Band,
        phi_band: &[f64],
        modes: usize,
        residual: Option<&[f64]>,
    ) -> Result<Self, SolveError> {
        let mut ys: Vec<f64> = Vec::new();
        for y in rail_y {
            if !ys.contains(&y) {
                ys.push(y);
            }
        }
        let lines = parallel::map(&ys, |&y| {
            RailLine::new(span, y, band, phi_band, modes, residual)
        })
        .into_iter()
        .collect::<Result<Vec<RailLine>, SolveError>>()?;
        Ok(Self { lines })
    }

    /// The index of the line at exactly `y`.
    pub fn index(&self, y: f64) -> Option<usize> {
        self.lines.iter().position(|l| l.y == y)
    }

    pub fn line(&self, index: usize) -> &RailLine {
        &self.lines[index]
    }

    /// The lines, in the order of [`Self::index`].
    pub fn lines(&self) -> &[RailLine] {
        &self.lines
    }

    pub fn bytes(&self) -> usize {
        self.lines.iter().map(RailLine::bytes).sum()
    }

    /// The most values a [`ResidualPairs`] on these tables holds: a block
    /// for every pair of pieces, up to its bound.
    pub fn most_pair_values(&self) -> usize {
        // `G_hi,lo` for `hi >= lo` holds `terms_hi x block_width(terms_lo)`.
        let (mut after, mut all) = (0, 0);
        for p in self.lines.iter().flat_map(|line| &line.pieces).rev() {
            after += p.degree() + 1;
            all += block_width(p.degree() + 1) * after;
        }
        all.min(MAX_BLOCK_VALUES)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::beam::{BeamParameters, BeamSpan};
    use crate::model::plate::{PlateParameters, PlateSpan};

    /// Tabulated rows, `N Φ`, `R N^T` and products with fixed vectors
    /// against `deflection_row` at 3,000 points
    /// spread over the span (not the fit's own points): the same columns,
    /// and values within 10 TOLERANCE of the largest entry (the check at
    /// build time bounds the error at the extrema of the next Chebyshev
    /// polynomial; between them it is of the same order).
    fn rows_match(span: &dyn SpanModel, y: f64) -> usize {
        let band = Band::new(span, [y, y]);
        let modes = 3;
        let phi_band: Vec<f64> = (0..band.len() * modes)
            .map(|k| (0.37 * k as f64).sin())
            .collect();
        let nb = band.len();
        let r = stand_in_residual(nb);
        let line = RailLine::new(span, y, &band, &phi_band, modes, Some(&r)).unwrap();
        // Two band vectors against the rows, tabulated.
        let g: [Vec<f64>; 2] = [0.71, 1.3].map(|w| (0..nb).map(|k| (w * k as f64).cos()).collect());
        let products = line.products(&[&g[0], &g[1]]);
        let mut z: Vec<f64> = Vec::new();
        let length = span.length();
        let (mut exact, mut mapped, mut t, mut row, mut phi) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut worst: f64 = 0.0;
        let mut scale: f64 = 0.0;
        for k in 0..=3000 {
            // Irrational steps, both ends included.
            let x = if k == 3000 {
                length
            } else {
                length * (k as f64 * 0.618_033_988_749_895).fract()
            };
            span.deflection_row(x, y, &mut exact).unwrap();
            band.map_row(&exact, &mut mapped).unwrap();
            let at = line
                .locate(x)
                .expect("every point off the boundaries is tabulated");
            line.basis(at, &mut t);
            line.row(at, &t, &mut row);
            line.phi(at, &t, &mut phi);
            assert_eq!(row.len(), mapped.len(), "x = {x}");
            for (r, e) in row.iter().zip(&mapped) {
                assert_eq!(r.0, e.0, "x = {x}");
                worst = worst.max((r.1 - e.1).abs());
                scale = scale.max(e.1.abs());
            }
            for (i, p) in phi.iter().enumerate() {
                let e: f64 = mapped
                    .iter()
                    .map(|&(c, v)| v * phi_band[c * modes + i])
                    .sum();
                assert!(
                    (p - e).abs() <= 1e-8 * scale.max(1.0),
                    "x = {x}: {p} vs {e}"
                );
            }
            let mut got = [0.0; 2];
            products.add(at, &t, 2.0, &mut got);
            // |g| <= 1: within twice the row's error summed over its entries.
            let bound = 2.0 * mapped.len() as f64 * 10.0 * TOLERANCE * scale.max(1.0);
            for (got, g) in got.iter().zip(&g) {
                let e: f64 = mapped.iter().map(|&(c, v)| 2.0 * g[c] * v).sum();
                assert!((got - e).abs() <= bound, "x = {x}: {got} vs {e}");
            }
            // R N^T on the row's own columns.
            assert!(line.residual(at, &t, &mapped, &mut z));
            for (&(c, _), zc) in mapped.iter().zip(&z) {
                let e: f64 = mapped.iter().map(|&(a, v)| r[c * nb + a] * v).sum();
                assert!(
                    (zc - e).abs() <= 1e-8 * scale.max(1.0),
                    "x = {x}: {zc} vs {e}"
                );
            }
        }
        assert!(worst <= 10.0 * TOLERANCE * scale, "{worst} of {scale}");
        line.pieces.len()
    }

    /// A 17 x 8 node RPIM plate of the paper's deck (2 m node spacing along it).
    fn coarse_plate() -> PlateSpan {
        PlateSpan::new(PlateParameters {
            nodes_x: 17,
            nodes_y: 8,
            ..PlateParameters::paper()
        })
        .unwrap()
    }

    /// A symmetric stand-in for `R` on `nb` band columns.
    fn stand_in_residual(nb: usize) -> Vec<f64> {
        (0..nb * nb)
            .map(|k| {
                let (i, j) = (k / nb, k % nb);
                1.0 / (1.0 + (i as f64 - j as f64).abs())
            })
            .collect()
    }

    /// A rail point for [`ResidualPairs`] and, from exact rows, its row and
    /// curvature row in band columns (columns may repeat).
    struct TestPoint {
        line: usize,
        at: Located,
        t: Vec<f64>,
        curvature_t: Vec<f64>,
        points: Vec<(Located, f64)>,
        row: Vec<(usize, f64)>,
        curvature: Vec<(usize, f64)>,
    }

    impl TestPoint {
        fn rail_point(&self) -> RailPoint<'_> {
            RailPoint {
                line: self.line,
                at: self.at,
                t: &self.t,
                curvature: Curvature::of(&self.curvature_t, &self.points),
            }
        }
    }

    /// `ResidualPairs::pair` against sums over exact rows with a stand-in
    /// `R`, on a coarse plate: points on both rails, in both orders, with a
    /// curvature on the point's own piece, over points on other pieces, or
    /// none; each pair met twice on one slot (the second time without the
    /// look-up), slots shared between pairs on other pieces, and blocks
    /// dropped when they pass their bound.
    #[test]
    fn residual_pairs_match_sums_over_exact_rows() {
        let plate = coarse_plate();
        let ys = [13.0 / 7.0 * 2.0, 5.3];
        let band = Band::new(&plate, ys);
        let nb = band.len();
        let r = stand_in_residual(nb);
        let rows = RailRows::new(&plate, ys, &band, &vec![0.0; nb], 1, Some(&r)).unwrap();
        let exact = |x: f64, y: f64| {
            let (mut row, mut mapped) = (InterpolationRow::new(), Vec::new());
            plate.deflection_row(x, y, &mut row).unwrap();
            band.map_row(&row, &mut mapped).unwrap();
            mapped
        };
        let weights = [0.7, -1.4, 0.7];
        let points: Vec<TestPoint> = (0..24)
            .map(|k| {
                let (line, y) = (k % 2, ys[k % 2]);
                let x = 32.0 * (0.05 + 0.9 * (k as f64 * 0.618_033_988_749_895).fract());
                let table = rows.line(line);
                let at = table.locate(x).expect("off the boundaries");
                let mut t = Vec::new();
                table.basis(at, &mut t);
                let (mut curvature_t, mut stencil) = (Vec::new(), Vec::new());
                let mut curvature = Vec::new();
                let offsets: &[f64] = match k % 3 {
                    0 => &[],
                    // Within the piece: pieces are wider than 1 mm.
                    1 => &[-1e-4, 0.0, 1e-4],
                    _ => &[-1.3, 0.0, 0.9],
                };
                let mut tk = Vec::new();
                for (&dx, &w) in offsets.iter().zip(&weights) {
                    let xk = x + dx;
                    let pk = table.locate(xk).expect("off the boundaries");
                    curvature.extend(exact(xk, y).into_iter().map(|(c, v)| (c, w * v)));
                    if k % 3 == 1 {
                        assert!(table.same_piece(pk, at));
                        table.basis(pk, &mut tk);
                        curvature_t.resize(t.len(), 0.0);
                        for (o, v) in curvature_t.iter_mut().zip(&tk) {
                            *o += w * v;
                        }
                    } else {
                        stencil.push((pk, w));
                    }
                }
                TestPoint {
                    line,
                    at,
                    t,
                    curvature_t,
                    points: stencil,
                    row: exact(x, y),
                    curvature,
                }
            })
            .collect();
        let bilinear = |a: &[(usize, f64)], b: &[(usize, f64)]| -> f64 {
            a.iter()
                .map(|&(i, u)| b.iter().map(|&(j, v)| u * r[i * nb + j] * v).sum::<f64>())
                .sum()
        };
        // The second holds at most one block: it starts again on every new one.
        let mut pairs = ResidualPairs::new(&rows).unwrap();
        let mut small = ResidualPairs::new(&rows).unwrap();
        small.max_values = 16 * 16;
        let (mut worst, mut scale) = ([0.0f64; 3], [0.0f64; 3]);
        let mut widths = Vec::new();
        for (k, a) in points.iter().enumerate() {
            for b in &points[k..] {
                let want = [
                    bilinear(&a.row, &b.row),
                    bilinear(&a.row, &b.curvature),
                    bilinear(&b.row, &a.curvature),
                ];
                let [v, ab, ba] = pairs.pair(&rows, 0, b.rail_point(), a.rail_point());
                let swapped = [v, ba, ab];
                // Slot 0 meets the pair again after slot 1 has met another.
                small.pair(&rows, 0, a.rail_point(), b.rail_point());
                small.pair(&rows, 1, points[0].rail_point(), points[1].rail_point());
                for got in [
                    pairs.pair(&rows, k % 4, a.rail_point(), b.rail_point()),
                    pairs.pair(&rows, k % 4, a.rail_point(), b.rail_point()),
                    swapped,
                    small.pair(&rows, 0, a.rail_point(), b.rail_point()),
                ] {
                    for q in 0..3 {
                        worst[q] = worst[q].max((got[q] - want[q]).abs());
                        scale[q] = scale[q].max(want[q].abs());
                    }
                }
            }
            widths.push(block_width(a.t.len()));
        }
        for q in 0..3 {
            assert!(
                scale[q] > 0.0 && worst[q] <= 1e-8 * scale[q],
                "{q}: {} of {}",
                worst[q],
                scale[q]
            );
        }
        assert!(widths.contains(&8) && widths.contains(&16), "{widths:?}");
    }

    /// On the coarse plate's own residual (8 modes kept), the blocks drop
    /// terms, and a pair's value moves by at most the budget: points on
    /// both rails in every pair, against blocks that keep every term.
    #[test]
    fn trimmed_blocks_move_a_pair_by_at_most_their_budget() {
        use crate::solver::modal::{ModalBasis, ModeSelection};
        let plate = coarse_plate();
        let basis = ModalBasis::new(&plate, [2.5, 4.0], ModeSelection::Count(8), true).unwrap();
        let rows = basis.rails.as_ref().unwrap();
        let mut trimmed = ResidualPairs::new(rows).unwrap();
        let mut full = ResidualPairs::new(rows).unwrap();
        full.budget = 0.0;
        assert!(trimmed.budget > 0.0);
        let points: Vec<(usize, Located, Vec<f64>)> = (0..40)
            .map(|k| {
                let x = 32.0 * (0.02 + 0.96 * (k as f64 * 0.618_033_988_749_895).fract());
                let table = rows.line(k % 2);
                let at = table.locate(x).expect("off the boundaries");
                let mut t = Vec::new();
                table.basis(at, &mut t);
                (k % 2, at, t)
            })
            .collect();
        fn point((line, at, t): &(usize, Located, Vec<f64>)) -> RailPoint<'_> {
            RailPoint {
                line: *line,
                at: *at,
                t,
                curvature: Curvature::None,
            }
        }
        let (mut worst, mut largest) = (0.0f64, 0.0f64);
        for (k, a) in points.iter().enumerate() {
            for b in &points[k..] {
                let want = full.pair(rows, 0, point(a), point(b))[0];
                let got = trimmed.pair(rows, 0, point(a), point(b))[0];
                worst = worst.max((got - want).abs());
                largest = largest.max(want.abs());
            }
        }
        assert!(worst <= trimmed.budget, "{worst} > {}", trimmed.budget);
        assert!(worst > 0.0 && largest > 1e6 * trimmed.budget);
        assert!(
            (trimmed.values() as f64) < 0.9 * full.values() as f64,
            "{} of {} values kept",
            trimmed.values(),
            full.values()
        );
    }

    /// `fused` against the sums it stands for, on rows padded with NaN (a
    /// padded column must not reach a result), for blocks of every width.
    #[test]
    fn a_fused_block_product_is_three_bilinear_forms() {
        let values =
            |n: usize, w: f64| -> Vec<f64> { (0..n).map(|k| (w * (k + 1) as f64).sin()).collect() };
        for (nr, nc) in [
            (3, 5),
            (8, 8),
            (13, 11),
            (9, 13),
            (11, 14),
            (5, 15),
            (16, 16),
            (20, 9),
            (7, 20),
        ] {
            let width = block_width(nc);
            let g = |l: usize, k: usize| ((l * 31 + k * 17) as f64 * 0.1).cos();
            let block: Vec<f64> = (0..nr * width)
                .map(|e| {
                    let (l, k) = (e / width, e % width);
                    if k < nc { g(l, k) } else { f64::NAN }
                })
                .collect();
            let (t_r, c_r, t_c, c_c) = (
                values(nr, 0.3),
                values(nr, 1.1),
                values(nc, 0.7),
                values(nc, 2.3),
            );
            let form = |u: &[f64], v: &[f64]| -> f64 {
                (0..nr)
                    .map(|l| (0..nc).map(|k| u[l] * g(l, k) * v[k]).sum::<f64>())
                    .sum()
            };
            let mut y = Default::default();
            for (c_r, c_c) in [(&c_r[..], &c_c[..]), (&[][..], &[][..])] {
                let got = fused(&block, [&t_r, c_r], [&t_c, c_c], &mut y);
                let want = [
                    form(&t_r, &t_c),
                    if c_c.is_empty() { 0.0 } else { form(&t_r, c_c) },
                    if c_r.is_empty() { 0.0 } else { form(c_r, &t_c) },
                ];
                for (got, want) in got.iter().zip(want) {
                    assert!(
                        (got - want).abs() <= 1e-13 * nr as f64 * nc as f64,
                        "{nr} x {nc}: {got} vs {want}"
                    );
                }
            }
        }
    }

    /// Where the RPIM node set changes but the DOF list does not (a
    /// supported edge's column leaves the window: x = 2.4 dx = 4.8 m and
    /// 27.2 m on this plate), the row jumps; the table splits there, so
    /// points on the jump and on the grid a wheel travels are tabulated,
    /// each on the side its exact row is on.
    #[test]
    fn rows_are_tabulated_across_a_jump_that_keeps_the_dofs() {
        let plate = coarse_plate();
        let y = 13.0 / 7.0 * 2.0;
        let band = Band::new(&plate, [y, y]);
        let line = RailLine::new(&plate, y, &band, &vec![0.0; band.len()], 1, None).unwrap();
        let (mut exact, mut mapped, mut t, mut row) =
            (InterpolationRow::new(), Vec::new(), Vec::new(), Vec::new());
        let mut xs: Vec<f64> = (0..=640).map(|k| k as f64 * 0.05).collect();
        // Sweeps across both jumps (the support windows' tolerance puts them
        // a few 1e-10 m off 4.8 and 27.2).
        for jump in [4.8f64, 27.2] {
            xs.extend([jump.next_down(), jump, jump.next_up()]);
            xs.extend((-40..=40).map(|k| jump + k as f64 * 1e-10));
        }
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        for x in xs {
            plate.deflection_row(x, y, &mut exact).unwrap();
            band.map_row(&exact, &mut mapped).unwrap();
            let at = line
                .locate(x)
                .unwrap_or_else(|| panic!("x = {x} is not tabulated"));
            line.basis(at, &mut t);
            line.row(at, &t, &mut row);
            for (r, e) in row.iter().zip(&mapped) {
                assert_eq!(r.0, e.0, "x = {x}");
                worst = worst.max((r.1 - e.1).abs());
                scale = scale.max(e.1.abs());
            }
        }
        assert!(worst <= 10.0 * TOLERANCE * scale, "{worst} of {scale}");
        // The jump is real: the rows either side differ by far more.
        let mut side = |x: f64| {
            plate.deflection_row(x, y, &mut exact).unwrap();
            exact.clone()
        };
        let (below, above) = (side(27.2 - 1e-6), side(27.2 + 1e-6));
        let jump = below
            .iter()
            .zip(&above)
            .fold(0.0f64, |m, (p, q)| m.max((p.1 - q.1).abs()));
        assert!(jump > 1e-3 * scale, "{jump} of {scale}");
    }

    #[test]
    fn rail_rows_match_the_exact_rows() {
        // A beam: cubic Hermite rows, a piece per element (and single
        // floats where a node is assigned to either side).
        let beam = BeamSpan::new(BeamParameters::rectangular(
            32.0, 13.0, 2.6, 3.451e10, 2650.0, 16,
        ));
        assert!(rows_match(&beam, 6.5) >= 16);
        // A coarse RPIM plate, on a node line and between two: pieces where
        // the support window changes (more than one per node spacing).
        let plate = coarse_plate();
        for y in [13.0 / 7.0 * 2.0, 5.3] {
            assert!(rows_match(&plate, y) > 16);
        }
    }

    /// `locate_near` finds what `locate` finds, near its hint or far from
    /// it, at piece ends (both sides of a jump), off the span, and with a
    /// hint from another line.
    #[test]
    fn locate_near_is_locate() {
        let plate = coarse_plate();
        let ys = [13.0 / 7.0 * 2.0, 5.3];
        let band = Band::new(&plate, ys);
        let rows = RailRows::new(&plate, ys, &band, &vec![0.0; band.len()], 1, None).unwrap();
        let (line, other) = (rows.line(0), rows.line(1));
        let mut xs: Vec<f64> = (0..=400).map(|k| 32.0 * k as f64 / 400.0).collect();
        for p in &line.pieces {
            xs.extend([p.a, p.b, p.a.next_down(), p.b.next_up()]);
        }
        xs.extend([-0.1, 32.1]);
        let mut checked = 0;
        for &x in &xs {
            for near in [x, x + 0.003, x - 0.003, x + 5.0, 1.0] {
                let hints = [line.locate(near), other.locate(near)];
                for hint in hints.into_iter().flatten() {
                    assert_eq!(line.locate_near(hint, x), line.locate(x), "{x} near {near}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 5 * 400);
    }
}
