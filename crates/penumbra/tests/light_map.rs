//! `light_map` against the reference (issue 15): S_l RMSE and misclassified pixels per scene
//! under stated bounds, and the error falling as the texel density doubles.

mod common;

use common::{Frame, foreground, misclassified, render_on, renderer, rmse};
use penumbra_gpu::GpuContext;

/// Per scene at 128², seed 3, the defaults but the density: S_l RMSE bounds at 8, 16 and 32
/// texels per metre, about 1.25 × what lavapipe measures. The error must fall with each
/// doubling.
const CONVERGENCE: &[(&str, [f64; 3])] = &[
    ("plane-sphere", [0.0680, 0.0361, 0.0272]), // lavapipe 0.0544, 0.0288, 0.0218
    ("area-light", [0.0697, 0.0336, 0.0234]),   // lavapipe 0.0558, 0.0269, 0.0187
];

#[test]
fn the_error_falls_as_the_texel_density_doubles() {
    let gpu = GpuContext::new().unwrap();
    for &(name, bounds) in CONVERGENCE {
        let scene = common::scenes::by_name(name).unwrap();
        let r = renderer(&gpu, &scene, Frame::square(128, 3));
        let reference = render_on(&r, "reference", &[]);
        let mask = foreground(&reference);
        let errors: Vec<f64> = ["8", "16", "32"]
            .iter()
            .map(|d| rmse(&render_on(&r, "light_map", &[("texels_per_metre", d)]).visibility[0], &reference.visibility[0], &mask))
            .collect();
        eprintln!("{name}: S_l RMSE at 8, 16, 32 texels/m: {errors:.5?}");
        for (i, (&e, &bound)) in errors.iter().zip(&bounds).enumerate() {
            assert!(e <= bound, "{name}: RMSE {e:.5} at {} texels/m over {bound}", 8 << i);
        }
        assert!(errors.windows(2).all(|w| w[1] < w[0]), "{name}: the error does not fall with the density: {errors:?}");
    }
}

/// Per scene at 256², seed 3, the defaults: S_l RMSE and misclassified bounds, about 1.25 × what
/// lavapipe measures (misclassified at least 3 pixels more).
const DEFAULTS: &[(&str, f64, f64)] = &[
    // scene, RMSE, misclassified
    ("plane-sphere", 0.0236, 0.00029), // lavapipe 0.01884, 0.0177 %
    // The 200 m ground caps the atlas at max_size = 4096: 13.3 texels/m, the thin distant
    // shadows a texel or two wide.
    ("columns", 0.0533, 0.00157), // lavapipe 0.04263, 0.1193 %
    ("cornell", 0.0307, 0.00026), // lavapipe 0.02459, 0.0163 %
    ("area-light", 0.0267, 0.00082), // lavapipe 0.02136, 0.0598 %
];

#[test]
fn at_the_defaults_each_scene_is_within_its_bounds() {
    let gpu = GpuContext::new().unwrap();
    for &(name, rmse_bound, misclassified_bound) in DEFAULTS {
        let scene = common::scenes::by_name(name).unwrap();
        let r = renderer(&gpu, &scene, Frame::square(256, 3));
        let reference = render_on(&r, "reference", &[]);
        let mask = foreground(&reference);
        let images = render_on(&r, "light_map", &[]);
        let (e, m) = (rmse(&images.visibility[0], &reference.visibility[0], &mask), misclassified(&images.visibility[0], &reference.visibility[0], &mask));
        eprintln!("{name}: S_l RMSE {e:.5}, misclassified {:.4} %", 100.0 * m);
        assert!(e <= rmse_bound, "{name}: RMSE {e:.5} over {rmse_bound}");
        assert!(m <= misclassified_bound, "{name}: misclassified {:.4} % over {:.4} %", 100.0 * m, 100.0 * misclassified_bound);
    }
}
