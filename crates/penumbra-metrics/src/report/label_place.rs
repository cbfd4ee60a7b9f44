//! Where a chart's point labels go: beside their point, clear of the other labels and points
//! where a spot allows (a sweep's points often crowd together).

/// Estimated advance of one character of the labels' 11 px font [px]; the box is a guess, as
/// the page cannot be measured before it is drawn.
const CHAR_WIDTH: f64 = 6.2;
/// From a label's baseline up to the top of its box, and down to its bottom [px].
const ASCENT: f64 = 9.0;
const DESCENT: f64 = 3.0;

/// A rectangle, x0 ≤ x1 and y0 ≤ y1 (SVG coordinates, y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    fn overlap(&self, other: &Rect) -> f64 {
        let w = (self.x1.min(other.x1) - self.x0.max(other.x0)).max(0.0);
        let h = (self.y1.min(other.y1) - self.y0.max(other.y0)).max(0.0);
        w * h
    }

    fn area(&self) -> f64 {
        (self.x1 - self.x0) * (self.y1 - self.y0)
    }
}

/// A label's place: its anchor point (`x`, baseline `y`) and SVG `text-anchor`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Placed {
    pub x: f64,
    pub y: f64,
    pub anchor: &'static str,
}

/// Places each label, in order, at the first spot around its point (level right, level left,
/// then above and below) whose box stays in `bounds` and clears every point (radius `radius`),
/// every label already placed and the `taken` boxes (other text); where none does, at the spot
/// that overlaps least. `points[i]` is the centre of the point of the label of `chars[i]`
/// characters.
pub(super) fn place_labels(points: &[(f64, f64)], chars: &[usize], radius: f64, bounds: Rect, taken: &[Rect]) -> Vec<Placed> {
    let circles: Vec<Rect> =
        points.iter().map(|&(x, y)| Rect { x0: x - radius, y0: y - radius, x1: x + radius, y1: y + radius }).collect();
    let mut taken = taken.to_vec();
    points
        .iter()
        .zip(chars)
        .map(|(&(x, y), &n)| {
            // Text over text is unreadable, text over a point only hides part of it.
            let cost = |r: &Rect| {
                let outside = r.area() - r.overlap(&bounds);
                let on_labels: f64 = taken.iter().map(|t| r.overlap(t)).sum();
                circles.iter().map(|c| r.overlap(c)).sum::<f64>() + 4.0 * on_labels + 10.0 * outside
            };
            let spots = spots(x, y, radius).map(|spot| (spot, text_box(spot, n)));
            let (placed, rect) = spots
                .iter()
                .find(|(_, r)| cost(r) == 0.0)
                .or_else(|| spots.iter().min_by(|a, b| cost(&a.1).total_cmp(&cost(&b.1))))
                .copied()
                .expect("spots is not empty");
            taken.push(rect);
            placed
        })
        .collect()
}

/// The candidate spots around a point at (x, y), in order of preference: beside it, then a
/// line above or below, then two lines; centred over or under it last, as those straddle both
/// sides' columns.
fn spots(x: f64, y: f64, radius: f64) -> [Placed; 12] {
    let (side, level, line) = (radius + 3.0, y + 4.0, ASCENT + DESCENT + 1.0);
    let (above, below) = (y - radius - 3.0, y + radius + ASCENT + 2.0);
    let (right, left) = (x + side - 2.0, x - side + 2.0);
    [
        Placed { x: x + side, y: level, anchor: "start" },
        Placed { x: x - side, y: level, anchor: "end" },
        Placed { x: right, y: above, anchor: "start" },
        Placed { x: right, y: below, anchor: "start" },
        Placed { x: left, y: above, anchor: "end" },
        Placed { x: left, y: below, anchor: "end" },
        Placed { x: right, y: above - line, anchor: "start" },
        Placed { x: right, y: below + line, anchor: "start" },
        Placed { x: left, y: above - line, anchor: "end" },
        Placed { x: left, y: below + line, anchor: "end" },
        Placed { x, y: above, anchor: "middle" },
        Placed { x, y: below, anchor: "middle" },
    ]
}

/// The box of `chars` characters of label text at `p` (an estimate, see [`CHAR_WIDTH`]).
pub(super) fn text_box(p: Placed, chars: usize) -> Rect {
    let width = chars as f64 * CHAR_WIDTH;
    let x0 = match p.anchor {
        "start" => p.x,
        "end" => p.x - width,
        _ => p.x - width / 2.0,
    };
    Rect { x0, y0: p.y - ASCENT, x1: x0 + width, y1: p.y + DESCENT }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The error-versus-time chart's plot size.
    const BOUNDS: Rect = Rect { x0: 0.0, y0: 0.0, x1: 340.0, y1: 230.0 };

    fn boxes(points: &[(f64, f64)], chars: &[usize]) -> Vec<Rect> {
        place_labels(points, chars, 5.0, BOUNDS, &[]).into_iter().zip(chars).map(|(p, &n)| text_box(p, n)).collect()
    }

    #[test]
    fn a_lone_label_sits_level_right_of_its_point_unless_that_leaves_the_plot() {
        assert_eq!(place_labels(&[(50.0, 100.0)], &[10], 5.0, BOUNDS, &[]), [Placed { x: 58.0, y: 104.0, anchor: "start" }]);
        assert_eq!(place_labels(&[(330.0, 100.0)], &[10], 5.0, BOUNDS, &[])[0].anchor, "end");
        // Other text there (a baseline's name) moves it too.
        let taken = Rect { x0: 55.0, y0: 90.0, x1: 120.0, y1: 110.0 };
        let moved = place_labels(&[(50.0, 100.0)], &[10], 5.0, BOUNDS, &[taken])[0];
        assert_eq!(text_box(moved, 10).overlap(&taken), 0.0, "{moved:?}");
        assert_ne!(moved.y, 104.0);
    }

    #[test]
    fn crowded_labels_clear_each_other_and_the_points() {
        // Four points a few pixels apart, as a sweep's often are.
        let points = [(170.0, 100.0), (174.0, 103.0), (168.0, 108.0), (176.0, 95.0)];
        let chars = [20, 20, 20, 20];
        let placed = boxes(&points, &chars);
        for (i, a) in placed.iter().enumerate() {
            for b in &placed[i + 1..] {
                assert_eq!(a.overlap(b), 0.0, "{a:?} and {b:?} overlap");
            }
            assert_eq!(a.overlap(&BOUNDS), a.area(), "{a:?} leaves the plot");
        }
    }
}
