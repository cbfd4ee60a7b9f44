//! Error against frame time, the trade-off a user picks a technique by: one point per ranked
//! entry and its Pareto front, for `report.json`'s `error_vs_time` and the page's chart.

use super::TechniqueEntry;
use serde::Serialize;

/// `error_vs_time` in `report.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ErrorVsTime {
    /// One per ranked (non-baseline) technique entry, in the order of `techniques`.
    pub points: Vec<ErrorTimePoint>,
    /// The baselines' frames (`none`: no shadows), the time a technique adds to.
    pub baselines: Vec<BaselineFrame>,
}

/// One entry's frame time and errors, and whether it is on either Pareto front.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ErrorTimePoint {
    /// The entry's position in `techniques` (its colour in the report).
    pub entry: usize,
    pub label: String,
    /// The technique's name in the technique table.
    pub technique: String,
    /// The total frame time, `timings.total_ms`.
    pub frame_ms: f64,
    /// `metrics.visibility.all_lights.rmse`.
    pub visibility_rmse: f64,
    /// `metrics.image.flip_mean`.
    pub flip_mean: f64,
    /// No other point is at most as slow and at most as far off in S_l RMSE, and better in one.
    pub pareto_rmse: bool,
    /// The same in mean FLIP.
    pub pareto_flip: bool,
}

/// A baseline's frame time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BaselineFrame {
    pub entry: usize,
    pub label: String,
    pub technique: String,
    pub frame_ms: f64,
}

impl ErrorVsTime {
    /// The points of `techniques` (the reference is not among them; baselines are listed apart).
    pub fn new(techniques: &[TechniqueEntry]) -> ErrorVsTime {
        let ranked: Vec<(usize, &TechniqueEntry)> = techniques.iter().enumerate().filter(|(_, t)| !t.baseline).collect();
        let front = |error: fn(&TechniqueEntry) -> f64| {
            let points: Vec<(f64, f64)> = ranked.iter().map(|(_, t)| (t.timings.total_ms(), error(t))).collect();
            pareto_front(&points)
        };
        let (rmse_front, flip_front) = (front(|t| t.metrics.visibility.all_lights.rmse), front(|t| t.metrics.image.flip_mean));
        let points = ranked
            .iter()
            .enumerate()
            .map(|(k, &(entry, t))| ErrorTimePoint {
                entry,
                label: t.label.clone(),
                technique: t.name.clone(),
                frame_ms: t.timings.total_ms(),
                visibility_rmse: t.metrics.visibility.all_lights.rmse,
                flip_mean: t.metrics.image.flip_mean,
                pareto_rmse: rmse_front[k],
                pareto_flip: flip_front[k],
            })
            .collect();
        let baselines = techniques
            .iter()
            .enumerate()
            .filter(|(_, t)| t.baseline)
            .map(|(entry, t)| BaselineFrame { entry, label: t.label.clone(), technique: t.name.clone(), frame_ms: t.timings.total_ms() })
            .collect();
        ErrorVsTime { points, baselines }
    }
}

impl ErrorVsTime {
    /// The ambient-occlusion methods' chart data: one point per method at (frame time, AO
    /// RMSE) in `visibility_rmse` and (frame time, AO MAE) in `flip_mean`, the frame without
    /// ambient occlusion as the baseline.
    pub fn for_ambient_occlusion(ao: &crate::AoComparison) -> ErrorVsTime {
        let front = |error: fn(&crate::AoEntry) -> f64| pareto_front(&ao.methods.iter().map(|m| (m.timings.total_ms(), error(m))).collect::<Vec<_>>());
        let (rmse_front, mae_front) = (front(|m| m.metrics.rmse), front(|m| m.metrics.mae));
        let points = ao
            .methods
            .iter()
            .enumerate()
            .map(|(entry, m)| ErrorTimePoint {
                entry,
                label: m.label.clone(),
                technique: m.name.clone(),
                frame_ms: m.timings.total_ms(),
                visibility_rmse: m.metrics.rmse,
                flip_mean: m.metrics.mae,
                pareto_rmse: rmse_front[entry],
                pareto_flip: mae_front[entry],
            })
            .collect();
        let baselines = vec![BaselineFrame { entry: ao.methods.len(), label: "no AO".into(), technique: "none".into(), frame_ms: ao.baseline_frame_ms }];
        ErrorVsTime { points, baselines }
    }
}

/// For each (time, error) point, whether no other point dominates it: is at most as slow and at
/// most as far off, and strictly better in one of the two. Equal points do not dominate each
/// other, so both stay on the front; a point with a non-finite value is never on it.
/// O(n²), for the handful of entries a report holds.
pub(super) fn pareto_front(points: &[(f64, f64)]) -> Vec<bool> {
    let finite = |&(t, e): &(f64, f64)| t.is_finite() && e.is_finite();
    let dominates = |a: &(f64, f64), b: &(f64, f64)| a.0 <= b.0 && a.1 <= b.1 && (a.0 < b.0 || a.1 < b.1);
    points.iter().map(|p| finite(p) && !points.iter().filter(|q| finite(q)).any(|q| dominates(q, p))).collect()
}

#[cfg(test)]
mod tests {
    use super::pareto_front;

    #[test]
    fn one_point_is_its_own_front() {
        assert_eq!(pareto_front(&[(3.0, 0.2)]), [true]);
        assert_eq!(pareto_front(&[]), Vec::<bool>::new());
    }

    #[test]
    fn dominated_points_are_off_the_front() {
        // (2, 0.5) is slower and worse than (1, 0.4); (4, 0.1) and (1, 0.4) trade time for error.
        let points = [(1.0, 0.4), (2.0, 0.5), (4.0, 0.1), (5.0, 0.1), (4.0, 0.3)];
        assert_eq!(pareto_front(&points), [true, false, true, false, false]);
    }

    #[test]
    fn ties_keep_every_tied_point() {
        // Equal points neither dominate each other; equal time with less error does.
        assert_eq!(pareto_front(&[(1.0, 0.2), (1.0, 0.2)]), [true, true]);
        assert_eq!(pareto_front(&[(1.0, 0.2), (1.0, 0.1)]), [false, true]);
        assert_eq!(pareto_front(&[(2.0, 0.0), (1.0, 0.0), (1.0, 0.0)]), [false, true, true]);
    }

    #[test]
    fn non_finite_points_neither_join_nor_shape_the_front() {
        // Unfiltered, the faster (0.5, ∞) would join the front and (0.1, −∞) would push (1, 0.5) off it.
        let points = [(f64::NAN, 0.0), (1.0, 0.5), (0.5, f64::INFINITY), (0.1, f64::NEG_INFINITY)];
        assert_eq!(pareto_front(&points), [false, true, false, false]);
    }
}
