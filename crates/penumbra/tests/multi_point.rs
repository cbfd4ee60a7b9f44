//! `multi_point` against the reference (issue 12, part 2): with shadow volumes, exact per
//! point, it equals the reference traced to the same fixed points (`light_points=N`) pixel for
//! pixel; with shadow maps within a stated bound; and against the converged reference its
//! error falls as N grows.

mod common;

use common::{Frame, differing, foreground, render_on, renderer, rmse};
use penumbra_gpu::GpuContext;

/// base=shadow_map at `size=256` against the reference at the same 16 points: the pixels off by
/// more than 1/N (texel-sized edges of the points' hard shadows) and the S_l RMSE, about 1.3 ×
/// the worst lavapipe measures (0.56–1.03 %; 0.0093–0.0134, the sphere light the worst).
const SHADOW_MAP_OFF: f64 = 0.015;
const SHADOW_MAP_RMSE: f64 = 0.017;
/// base=shadow_volume: the bound, ≤ 0.05 % of pixels off by more than 1/N (lavapipe:
/// 0–0.026 % over rect, two-sided rect and sphere lights, a silhouette pixel here and there,
/// which also dominates the RMSE where it occurs).
const SHADOW_VOLUME_OFF: f64 = 0.0005;

#[test]
fn shadow_volumes_at_n_points_equal_the_reference_at_the_same_points() {
    let gpu = GpuContext::new().unwrap();
    for (scene_name, pattern) in [("area-light", "stratified"), ("cornell", "stratified"), ("area-light", "halton"), ("area-light-two-sided", "stratified"), ("plane-sphere-ball", "halton")] {
        let scene = common::scenes::by_name(scene_name).unwrap();
        let r = renderer(&gpu, &scene, Frame::square(128, 3));
        let n = "16";
        let reference = render_on(&r, "reference", &[("light_points", n), ("light_pattern", pattern)]);
        let mask = foreground(&reference);
        let soft = reference.visibility[0].iter().zip(&mask).filter(|&(&v, &m)| m && v > 0.05 && v < 0.95).count();
        assert!(soft > 500, "{scene_name}: only {soft} penumbra pixels: the comparison would prove little");
        for base in ["shadow_volume", "shadow_map"] {
            let images = render_on(&r, "multi_point", &[("samples", n), ("base", base), ("pattern", pattern)]);
            let off = differing(&images.visibility[0], &reference.visibility[0], &mask, 1.0 / 16.0);
            let e = rmse(&images.visibility[0], &reference.visibility[0], &mask);
            eprintln!("{scene_name} {pattern} {base}: {:.4} % of pixels off by more than 1/N, RMSE {e:.5}", 100.0 * off);
            let bound = if base == "shadow_volume" { SHADOW_VOLUME_OFF } else { SHADOW_MAP_OFF };
            assert!(off <= bound, "{scene_name} {pattern} {base}: {:.4} % of pixels off by more than 1/N (bound {:.3} %)", 100.0 * off, 100.0 * bound);
            if base == "shadow_map" {
                assert!(e <= SHADOW_MAP_RMSE, "{scene_name} {pattern} shadow_map: RMSE {e:.5} over {SHADOW_MAP_RMSE}");
            }
        }
    }
}

/// S_l RMSE against the 1 024-sample reference, per scene and N (`multi_point base=shadow_map`,
/// 128², seed 3): bounds about 1.25 × what lavapipe measures. The error must fall with N, and
/// stay under the bound at each N.
const CONVERGENCE: &[(&str, [f64; 4])] = &[
    // scene, RMSE bounds at N = 4, 16, 64, 256
    ("area-light", [0.1008, 0.0675, 0.0315, 0.0208]), // lavapipe 0.0806, 0.0540, 0.0252, 0.0167
    ("cornell", [0.0443, 0.0160, 0.0091, 0.0068]), // lavapipe 0.0354, 0.0128, 0.0073, 0.0054
    ("plane-sphere-disk", [0.0740, 0.0527, 0.0322, 0.0178]), // lavapipe 0.0592, 0.0422, 0.0257, 0.0143
];

#[test]
fn the_error_falls_as_the_points_grow() {
    let gpu = GpuContext::new().unwrap();
    for &(scene_name, bounds) in CONVERGENCE {
        let scene = common::scenes::by_name(scene_name).unwrap();
        let r = renderer(&gpu, &scene, Frame::square(128, 3));
        let reference = render_on(&r, "reference", &[("light_samples", "1024")]);
        let mask = foreground(&reference);
        let errors: Vec<f64> = ["4", "16", "64", "256"]
            .iter()
            .map(|n| rmse(&render_on(&r, "multi_point", &[("samples", n)]).visibility[0], &reference.visibility[0], &mask))
            .collect();
        eprintln!("{scene_name}: S_l RMSE at N = 4, 16, 64, 256: {errors:.5?}");
        for (i, (&e, &bound)) in errors.iter().zip(&bounds).enumerate() {
            assert!(e <= bound, "{scene_name}: RMSE {e:.5} at N = {} over {bound}", 4 << (2 * i));
        }
        assert!(errors.windows(2).all(|w| w[1] < w[0]), "{scene_name}: the error does not fall with N: {errors:?}");
    }
}
