//! A cut-out's solid region on its texel grid, in texel space (x = u · width, y = v · height,
//! texel (i, j) the square [i, i + 1] × [j, j + 1]; uv after the texture transform), read by
//! the rule of the CPU lookup every shadow ray follows (`penumbra_scene::texture`): level 0,
//! the sampler's magnification filter, its wrap modes, solid where factor · alpha ≥ cutoff.
//!
//! - Nearest: the solid region is a union of texel squares, exactly; each row's runs of solid
//!   texels are one rectangle.
//! - Linear: alpha is the bilinear interpolation of the texels around each point, so within a
//!   *cell* (the square between four texel centres) it is a + b·s + c·t + d·s·t and the
//!   cutoff's contour is a hyperbola arc (a line where d = 0). Marching squares finds where the
//!   contour crosses the cell's edges, the asymptotic decider (the value at the saddle point)
//!   which crossings the arcs join in a saddle cell, and each arc is followed between its
//!   crossings by chords, halved until the arc's midpoint lies within [`ARC_TOLERANCE`] of
//!   its chord. A crossing on an edge is interpolated from the edge's lower-numbered texel, so
//!   the two cells beside an edge meet at the very same point.
//!
//! Cells are visited only where they overlap the triangle's footprint, row by row.

use glam::DVec2;
use penumbra_scene::texture::wrap_index;
use penumbra_scene::{Filter, Image, Material, Sampler};

/// How far (in texels) a linear cut-out's polygon may stray from the bilinear contour, checked
/// at each chord's midpoint: the arc has no inflection, so this bounds the whole chord to
/// within a few times it.
pub const ARC_TOLERANCE: f64 = 1.0 / 64.0;

/// Chords per arc at most (2⁶): the tolerance's bound on halving.
const ARC_DEPTH: u32 = 6;

/// The alpha a cut-out's lookup sees, texel by texel.
pub struct AlphaGrid<'a> {
    image: &'a Image,
    sampler: Sampler,
    /// baseColorFactor's alpha, which multiplies the texture's.
    factor: f32,
    cutoff: f32,
}

/// A polygon in texel space, counter-clockwise (x right, y down as the image's rows go).
pub type Contour = Vec<[f64; 2]>;

/// What the grid holds under a footprint: which texels or cells are solid.
#[derive(Debug, Default)]
pub struct Footprint {
    /// Solid pieces: runs of solid texels (nearest) or full cells, and the solid parts of the
    /// cells the contour crosses (linear).
    pub pieces: Vec<Contour>,
    pub any_solid: bool,
    pub any_empty: bool,
}

impl<'a> AlphaGrid<'a> {
    /// The grid of a cut-out material with a texture; `None` without one.
    pub fn new(material: &Material, images: &'a [Image]) -> Option<AlphaGrid<'a>> {
        let texture = material.base_color_texture.as_ref()?;
        Some(AlphaGrid { image: &images[texture.image], sampler: texture.sampler, factor: material.alpha, cutoff: material.alpha_cutoff })
    }

    pub fn size(&self) -> DVec2 {
        DVec2::new(self.image.width as f64, self.image.height as f64)
    }

    fn alpha(&self, i: i64, j: i64) -> f32 {
        let (w, h) = (self.image.width, self.image.height);
        self.image.texel_alpha(wrap_index(i, w, self.sampler.wrap_s), wrap_index(j, h, self.sampler.wrap_t))
    }

    /// Nearest: texel (i, j) is solid by the lookup's own f32 test.
    fn solid_texel(&self, i: i64, j: i64) -> bool {
        self.factor * self.alpha(i, j) >= self.cutoff
    }

    /// The solid texels or cells under the triangle `tri` (texel space).
    pub fn footprint(&self, tri: &[DVec2; 3]) -> Footprint {
        match self.sampler.mag_filter {
            Filter::Nearest => self.nearest(tri),
            Filter::Linear => self.linear(tri),
        }
    }

    /// Runs of solid texels in each row of texels the triangle reaches.
    fn nearest(&self, tri: &[DVec2; 3]) -> Footprint {
        let mut out = Footprint::default();
        for_each_cell_row(tri, 0.0, |j, i0, i1| {
            let mut start = None;
            for i in i0..=i1 + 1 {
                let solid = i <= i1 && self.solid_texel(i, j);
                out.any_solid |= solid;
                out.any_empty |= i <= i1 && !solid;
                match (solid, start) {
                    (true, None) => start = Some(i),
                    (false, Some(s)) => {
                        out.pieces.push(rectangle(s as f64, i as f64, j as f64, j as f64 + 1.0));
                        start = None;
                    }
                    _ => {}
                }
            }
        });
        out
    }

    /// Marching squares over the cells between texel centres that the triangle reaches.
    fn linear(&self, tri: &[DVec2; 3]) -> Footprint {
        let mut out = Footprint::default();
        // Where the factor is 0 nothing is solid; the lookup's product, as a threshold on
        // the interpolated texture alpha.
        let threshold = if self.factor > 0.0 { self.cutoff as f64 / self.factor as f64 } else { f64::INFINITY };
        for_each_cell_row(tri, 0.5, |j, i0, i1| {
            let mut run: Option<i64> = None;
            for i in i0..=i1 + 1 {
                let corners = (i <= i1).then(|| [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)].map(|(x, y)| self.alpha(x, y) as f64));
                let solid = corners.map(|c| c.map(|v| v >= threshold));
                let full = solid.is_some_and(|s| s.iter().all(|&b| b));
                out.any_solid |= solid.is_some_and(|s| s.iter().any(|&b| b));
                out.any_empty |= solid.is_some_and(|s| s.iter().any(|&b| !b));
                match (full, run) {
                    (true, None) => run = Some(i),
                    (false, Some(s)) => {
                        out.pieces.push(rectangle(s as f64 + 0.5, i as f64 + 0.5, j as f64 + 0.5, j as f64 + 1.5));
                        run = None;
                    }
                    _ => {}
                }
                if let (false, Some(values)) = (full, corners) {
                    out.pieces.extend(Cell { i, j, values, threshold }.solid_parts());
                }
            }
        });
        out
    }
}

/// For each row j of cells (cell (i, j) the square [i + offset, i + 1 + offset] × [j + offset,
/// j + 1 + offset]) that `tri` overlaps, `visit(j, i0, i1)` with the cells i0..=i1 the triangle
/// reaches in that row (its slice of the row clipped, so a thin diagonal triangle visits no
/// more than its width).
fn for_each_cell_row(tri: &[DVec2; 3], offset: f64, mut visit: impl FnMut(i64, i64, i64)) {
    let (lo, hi) = (tri[0].min(tri[1]).min(tri[2]) - offset, tri[0].max(tri[1]).max(tri[2]) - offset);
    let (j0, j1) = (lo.y.floor() as i64, (hi.y.ceil() as i64 - 1).max(lo.y.floor() as i64));
    for j in j0..=j1 {
        let Some((x0, x1)) = strip_x_range(tri, j as f64 + offset, j as f64 + 1.0 + offset) else { continue };
        let (i0, i1) = ((x0 - offset).floor() as i64, ((x1 - offset).ceil() as i64 - 1).max((x0 - offset).floor() as i64));
        visit(j, i0, i1);
    }
}

/// The x extent of the triangle between y0 and y1, `None` where it misses the strip: the
/// extremes of its corners inside the strip and of its edges' crossings of the strip's lines
/// (the corners of the convex piece of it the strip holds).
fn strip_x_range(tri: &[DVec2; 3], y0: f64, y1: f64) -> Option<(f64, f64)> {
    let mut xs: Vec<f64> = tri.iter().filter(|p| (y0..=y1).contains(&p.y)).map(|p| p.x).collect();
    for k in 0..3 {
        let (a, b) = (tri[k], tri[(k + 1) % 3]);
        xs.extend([y0, y1].into_iter().filter(|&y| (a.y - y) * (b.y - y) < 0.0).map(|y| a.x + (b.x - a.x) * ((y - a.y) / (b.y - a.y))));
    }
    let (lo, hi) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    (lo <= hi).then_some((lo, hi))
}

/// The axis-aligned rectangle [x0, x1] × [y0, y1], counter-clockwise.
fn rectangle(x0: f64, x1: f64, y0: f64, y1: f64) -> Contour {
    vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
}

/// One cell of the linear grid: between the centres of texels (i, j) and (i + 1, j + 1), its
/// corner values in the order (0, 0), (1, 0), (1, 1), (0, 1) of local coordinates (s, t).
struct Cell {
    i: i64,
    j: i64,
    values: [f64; 4],
    threshold: f64,
}

impl Cell {
    /// Local (s, t) to texel space.
    fn texel(&self, p: DVec2) -> [f64; 2] {
        [self.i as f64 + 0.5 + p.x, self.j as f64 + 0.5 + p.y]
    }

    /// Where the contour crosses the edge from corner `k` to corner `k + 1`, interpolated from
    /// the edge's lower-numbered texel (corner 0 for edges 0 and 3, 1 for edge 1, 3 for edge 2)
    /// so the neighbour across the edge computes the same point.
    fn crossing(&self, k: usize) -> DVec2 {
        let (a, b) = match k {
            0 => (0, 1),
            1 => (1, 2),
            2 => (3, 2),
            _ => (0, 3),
        };
        let (va, vb) = (self.values[a], self.values[b]);
        CORNERS[a] + (CORNERS[b] - CORNERS[a]) * ((self.threshold - va) / (vb - va))
    }

    /// The solid parts of a cell the contour crosses, one polygon each (two in a saddle cell
    /// whose solid corners the contour keeps apart).
    fn solid_parts(&self) -> Vec<Contour> {
        let solid = self.values.map(|v| v >= self.threshold);
        // The boundary walked counter-clockwise: solid corners, and each edge's crossing as an
        // exit (solid → empty) or an entry.
        let mut walk: Vec<(DVec2, Step)> = Vec::new();
        for k in 0..4 {
            if solid[k] {
                walk.push((CORNERS[k], Step::Corner));
            }
            if solid[k] != solid[(k + 1) % 4] {
                walk.push((self.crossing(k), if solid[k] { Step::Exit } else { Step::Entry }));
            }
        }
        let bilinear = Bilinear::new(self.values, self.threshold);
        let saddle = solid[0] == solid[2] && solid[1] == solid[3] && solid[0] != solid[1];
        if saddle && !bilinear.saddle_connects() {
            // Each solid corner alone, cut off by its own arc: entry, corner, exit, and the arc
            // from the exit back to the entry.
            let n = walk.len();
            return (0..n)
                .filter(|&k| walk[k].1 == Step::Corner)
                .map(|k| {
                    let (entry, exit) = (walk[(k + n - 1) % n].0, walk[(k + 1) % n].0);
                    let mut polygon = vec![entry, walk[k].0, exit];
                    bilinear.arc(exit, entry, &mut polygon);
                    polygon.iter().map(|&p| self.texel(p)).collect()
                })
                .collect();
        }
        // One polygon: each exit follows its arc to the next entry.
        let mut polygon = Vec::with_capacity(walk.len() + 8);
        for k in 0..walk.len() {
            polygon.push(walk[k].0);
            if walk[k].1 == Step::Exit {
                let next = walk[(k + 1) % walk.len()].0;
                bilinear.arc(walk[k].0, next, &mut polygon);
            }
        }
        vec![polygon.iter().map(|&p| self.texel(p)).collect()]
    }
}

/// A cell's corners in local coordinates, counter-clockwise from (0, 0).
const CORNERS: [DVec2; 4] = [DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0), DVec2::new(0.0, 1.0)];

#[derive(Clone, Copy, PartialEq, Eq)]
enum Step {
    Corner,
    Exit,
    Entry,
}

/// f(s, t) − threshold = d (s − s0)(t − t0) + (f* − threshold) within a cell: f* the value at
/// the saddle point (s0, t0).
struct Bilinear {
    s0: f64,
    t0: f64,
    /// (threshold − f*) / d: the contour is (s − s0)(t − t0) = k.
    k: f64,
    /// |d| too small for a hyperbola: the contour is a line.
    straight: bool,
    /// The saddle's value, at least the threshold: a saddle cell's solid corners meet.
    saddle_solid: bool,
}

impl Bilinear {
    fn new([v00, v10, v11, v01]: [f64; 4], threshold: f64) -> Bilinear {
        let (b, c, d) = (v10 - v00, v01 - v00, v00 - v10 - v01 + v11);
        // f = v00 + b s + c t + d s t.
        let straight = d.abs() < 1e-12;
        let (s0, t0) = if straight { (0.0, 0.0) } else { (-c / d, -b / d) };
        let saddle = if straight { v00 } else { v00 - b * c / d };
        Bilinear { s0, t0, k: if straight { 0.0 } else { (threshold - saddle) / d }, straight, saddle_solid: saddle >= threshold }
    }

    fn saddle_connects(&self) -> bool {
        self.saddle_solid
    }

    /// Appends the points strictly between `from` and `to` (two crossings the contour joins)
    /// along the contour: none on a line, the saddle point where the contour is the two lines
    /// through it, else chords halved to within ARC_TOLERANCE.
    fn arc(&self, from: DVec2, to: DVec2, out: &mut Vec<DVec2>) {
        if self.straight {
            return;
        }
        if self.k.abs() < 1e-12 {
            out.push(DVec2::new(self.s0, self.t0));
            return;
        }
        // Parametrised along the axis it spans more of: the branch never meets its asymptote
        // between two of its points, so the other coordinate is finite all along.
        let along_s = (to.x - from.x).abs() >= (to.y - from.y).abs();
        let point = |u: f64| {
            if along_s { DVec2::new(u, self.t0 + self.k / (u - self.s0)) } else { DVec2::new(self.s0 + self.k / (u - self.t0), u) }
        };
        let param = |p: DVec2| if along_s { p.x } else { p.y };
        halve(param(from), from, param(to), to, &point, ARC_DEPTH, out);
    }

}

/// The contour's points strictly between a (at parameter ua) and b: the midpoint by parameter
/// where it lies farther than ARC_TOLERANCE from the chord, and so on in each half.
fn halve(ua: f64, a: DVec2, ub: f64, b: DVec2, point: &dyn Fn(f64) -> DVec2, depth: u32, out: &mut Vec<DVec2>) {
    let um = 0.5 * (ua + ub);
    let m = point(um);
    let chord = b - a;
    let off = if chord.length_squared() > 0.0 { (m - a).perp_dot(chord).abs() / chord.length() } else { 0.0 };
    if depth == 0 || off <= ARC_TOLERANCE || !m.is_finite() {
        return;
    }
    halve(ua, a, um, m, point, depth - 1, out);
    out.push(m);
    halve(um, m, ub, b, point, depth - 1, out);
}
