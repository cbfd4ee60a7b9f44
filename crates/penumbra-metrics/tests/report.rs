//! report.json's keys (a contract) and report.html's escaping and self-containment.

mod common;

use penumbra_metrics::{Param, SCHEMA, report_html, report_json, write_report};
use serde_json::Value;

fn keys(v: &Value) -> Vec<&str> {
    let mut k: Vec<&str> = v.as_object().expect("an object").keys().map(String::as_str).collect();
    k.sort_unstable();
    k
}

fn sorted(mut k: Vec<&str>) -> Vec<&str> {
    k.sort_unstable();
    k
}

#[test]
fn json_has_the_documented_keys() {
    let dir = tempfile::tempdir().unwrap();
    let comparison = common::write_fake_comparison(dir.path());
    let files = write_report(dir.path(), &comparison).unwrap();
    let json: Value = serde_json::from_str(&std::fs::read_to_string(&files.json).unwrap()).unwrap();

    assert_eq!(json["schema"], SCHEMA);
    assert_eq!(
        keys(&json),
        sorted(vec![
            "schema",
            "scene",
            "width",
            "height",
            "device",
            "options",
            "reference",
            "techniques",
            "nothing_to_measure",
            "error_vs_time",
            "ambient_occlusion",
            "ao_error_vs_time"
        ])
    );
    // Without `compare --ao` the ambient-occlusion keys are there, and null.
    assert!(json["ambient_occlusion"].is_null() && json["ao_error_vs_time"].is_null());
    assert_eq!(keys(&json["options"]), sorted(vec!["exposure", "boundary_radius", "pixels_per_degree"]));
    assert_eq!(keys(&json["reference"]), sorted(vec!["name", "params", "materials", "images", "timings"]));
    assert_eq!(keys(&json["reference"]["images"]), sorted(vec!["image", "visibility"]));
    assert_eq!(keys(&json["reference"]["params"][0]), sorted(vec!["key", "value", "set"]));

    let t = &json["techniques"][0];
    assert_eq!(keys(t), sorted(vec!["name", "label", "params", "materials", "images", "metrics", "timings", "baseline"]));
    assert_eq!(keys(&t["images"]), sorted(vec!["image", "visibility", "difference", "flip"]));
    assert_eq!(keys(&t["metrics"]), sorted(vec!["visibility", "image"]));
    assert_eq!(keys(&t["metrics"]["visibility"]), sorted(vec!["per_light", "all_lights"]));
    let visibility_keys = sorted(vec![
        "pixels",
        "mae",
        "rmse",
        "misclassified",
        "misclassified_fraction",
        "boundary_pixels",
        "boundary_misclassified",
        "boundary_misclassified_fraction",
        "false_lit",
        "false_shadowed",
    ]);
    assert_eq!(keys(&t["metrics"]["visibility"]["all_lights"]), visibility_keys);
    assert_eq!(keys(&t["metrics"]["visibility"]["per_light"][1]), visibility_keys);
    assert_eq!(
        keys(&t["metrics"]["image"]),
        sorted(vec!["pixels", "flip_mean", "psnr_srgb8_db", "psnr_linear_db", "psnr_linear_peak"])
    );
    assert_eq!(keys(&t["timings"]), sorted(vec!["passes", "total_ms"]));
    assert_eq!(keys(&t["timings"]["passes"][0]), sorted(vec!["label", "milliseconds", "source"]));
    assert_eq!(t["materials"], common::SHADOW_MAP_MATERIALS);
    assert!(json["reference"]["materials"].is_null());
    assert_eq!(t["timings"]["passes"][0]["source"], "gpu-timestamps");
    assert_eq!(json["reference"]["timings"]["passes"][0]["source"], "wall-clock");
    let total = t["timings"]["total_ms"].as_f64().unwrap();
    assert!((total - (0.42 + 1.9 + 0.95 + 0.31)).abs() < 1e-12, "{total}");
}

/// `compare --ao`'s section: its documented keys, an unbounded radius as null, the page's
/// section and second chart, and the checks on its images and references.
#[test]
fn the_ambient_occlusion_section_has_the_documented_keys() {
    use penumbra_metrics::{AoComparison, AoEntry, AoReference, ao_metrics, write_ao_images, write_ao_reference_image};
    let dir = tempfile::tempdir().unwrap();
    let mut comparison = common::write_fake_comparison(dir.path());
    let (w, h) = (common::W, common::H);
    let background = common::background();
    let truth: Vec<f32> = (0..w * h).map(|i| (i % w) as f32 / w as f32).collect();
    let method: Vec<f32> = truth.iter().map(|t| (t + 0.05).min(1.0)).collect();
    let timings = comparison.techniques[0].timings.clone();
    let references = vec![AoReference { params: vec![Param::new("samples", "16")], radius: None, image: write_ao_reference_image(dir.path(), 0, &truth, w, h).unwrap(), timings: timings.clone() }];
    let methods = vec![AoEntry {
        name: "gtao".into(),
        label: "gtao <b>".into(),
        params: vec![Param::default_value("radius", "1")],
        radius: None,
        reference: 0,
        images: write_ao_images(dir.path(), 0, "gtao", &truth, &method, &background, w, h).unwrap(),
        metrics: ao_metrics(&truth, &method, &background).unwrap(),
        timings,
        ao_ms: 0.5,
    }];
    comparison.ambient_occlusion = Some(AoComparison { references, methods, baseline_frame_ms: 1.0 });
    let files = write_report(dir.path(), &comparison).unwrap();
    let json: Value = serde_json::from_str(&std::fs::read_to_string(&files.json).unwrap()).unwrap();
    let ao = &json["ambient_occlusion"];
    assert_eq!(keys(ao), sorted(vec!["references", "methods", "baseline_frame_ms"]));
    assert_eq!(keys(&ao["references"][0]), sorted(vec!["params", "radius", "image", "timings"]));
    let m = &ao["methods"][0];
    assert_eq!(keys(m), sorted(vec!["name", "label", "params", "radius", "reference", "images", "metrics", "timings", "ao_ms"]));
    assert_eq!(keys(&m["images"]), sorted(vec!["ao", "difference"]));
    assert_eq!(keys(&m["metrics"]), sorted(vec!["pixels", "mae", "rmse", "bias"]));
    assert!(m["radius"].is_null() && ao["references"][0]["radius"].is_null(), "an unbounded radius is null");
    assert!((m["metrics"]["bias"].as_f64().unwrap() - 0.05).abs() < 0.01);
    assert_eq!(keys(&json["ao_error_vs_time"]), sorted(vec!["points", "baselines"]));
    let html = std::fs::read_to_string(&files.html).unwrap();
    assert!(html.contains("id=\"ao-error-vs-time\"") && html.contains("gtao &lt;b&gt;") && !html.contains("gtao <b>"));
    // A method naming a truth that is not there is refused.
    let mut broken = comparison.clone();
    broken.ambient_occlusion.as_mut().unwrap().methods[0].reference = 3;
    assert!(write_report(dir.path(), &broken).unwrap_err().to_string().contains("reference 3 of 1"));
}

#[test]
fn an_infinite_psnr_is_null_in_json() {
    let dir = tempfile::tempdir().unwrap();
    let mut comparison = common::write_fake_comparison(dir.path());
    comparison.techniques[0].metrics.image.psnr_srgb8_db = None;
    let text = report_json(&comparison).unwrap();
    let json: Value = serde_json::from_str(&text).unwrap();
    assert!(json["techniques"][0]["metrics"]["image"]["psnr_srgb8_db"].is_null());
    assert!(!text.contains("inf") && !text.contains("NaN"));
}

#[test]
fn html_escapes_every_input_string() {
    let dir = tempfile::tempdir().unwrap();
    let mut comparison = common::write_fake_comparison(dir.path());
    comparison.device = "<img src=x onerror=alert(1)>".into();
    let html = report_html(&comparison);
    assert!(html.contains("fake &lt;scene&gt; &amp; co"));
    assert!(html.contains("pcf &lt;b&gt;bold&lt;/b&gt; &amp; &quot;quoted&quot;"));
    assert!(html.contains("&quot;&gt;&lt;script&gt;document.title=&#39;pwned&#39;&lt;/script&gt;"));
    assert!(html.contains("&lt;img src=x onerror=alert(1)&gt;"));
    let materials = "<span class=\"materials\">cut-outs: alpha-tested; translucent: &lt;i&gt;a map&lt;/i&gt;</span>";
    assert!(html.contains(materials), "the materials in the parameter column");
    for raw in [common::HOSTILE_NAME, common::HOSTILE_VALUE, "<scene>", "<img src=x", "<i>a map"] {
        assert!(!html.contains(raw), "unescaped {raw:?}");
    }
}

#[test]
fn html_is_self_contained() {
    let dir = tempfile::tempdir().unwrap();
    let comparison = common::write_fake_comparison(dir.path());
    let html = report_html(&comparison);
    for external in ["src=\"http", "href=\"http", "src=\"//", "<link", "@import", "url(", "@font-face"] {
        assert!(!html.contains(external), "external reference {external:?}");
    }
    assert!(html.contains("<style>") && html.contains("<svg"));
    assert_eq!(html.matches("class=\"summary-row\"").count(), 2);
    // Every image the comparison names is on the page by its relative file name.
    let t = &comparison.techniques[1];
    for file in t.images.visibility.iter().chain(&t.images.difference).chain([&t.images.image, &t.images.flip]) {
        assert!(html.contains(&format!("src=\"{file}\"")), "{file}");
    }
}

#[test]
fn write_report_rejects_missing_duplicate_and_outside_images() {
    let dir = tempfile::tempdir().unwrap();
    let comparison = common::write_fake_comparison(dir.path());

    let mut missing = comparison.clone();
    missing.techniques[0].images.flip = "nowhere.png".into();
    let err = write_report(dir.path(), &missing).unwrap_err().to_string();
    assert!(err.contains("nowhere.png"), "{err}");

    let mut duplicate = comparison.clone();
    duplicate.techniques[1].images = duplicate.techniques[0].images.clone();
    assert!(write_report(dir.path(), &duplicate).unwrap_err().to_string().contains("twice"));

    let mut outside = comparison.clone();
    outside.reference.images.image = "../reference-image.png".into();
    assert!(write_report(dir.path(), &outside).unwrap_err().to_string().contains("plain file name"));

    let mut lights = comparison;
    lights.techniques[0].images.difference.pop();
    assert!(write_report(dir.path(), &lights).unwrap_err().to_string().contains("difference maps"));
}

#[test]
fn ties_as_printed_name_every_tied_technique_and_baselines_are_never_best() {
    let dir = tempfile::tempdir().unwrap();
    let mut comparison = common::write_fake_comparison(dir.path());
    // 0.031101 and 0.031104 both print as 0.0311: a reader sees a tie, so does the verdict.
    comparison.techniques[0].metrics.image.flip_mean = 0.031101;
    comparison.techniques[1].metrics.image.flip_mean = 0.031104;
    let html = report_html(&comparison);
    let verdict = html.split("<p class=\"verdict\">").nth(1).unwrap().split("</p>").next().unwrap();
    let flip = verdict.split("lowest FLIP: ").nth(1).unwrap().split(" · ").next().unwrap();
    for t in &comparison.techniques {
        let label = t.label.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;").replace('\'', "&#39;");
        assert!(flip.contains(&format!("<b>{label}</b>")), "{flip}");
    }
    // A baseline with the best numbers is still not named.
    comparison.techniques[1].baseline = true;
    comparison.techniques[1].metrics.image.flip_mean = 0.0;
    let html = report_html(&comparison);
    let verdict = html.split("<p class=\"verdict\">").nth(1).unwrap().split("</p>").next().unwrap();
    assert!(verdict.contains("nothing to rank"), "one ranked technique left: {verdict}");
    // Nothing to measure: no winner at all.
    comparison.techniques[1].baseline = false;
    comparison.nothing_to_measure = Some("no light reaches a surface".into());
    let html = report_html(&comparison);
    assert!(html.contains("Nothing to measure: no light reaches a surface") && !html.contains("class=\"best\""));
}

#[test]
fn json_has_one_error_vs_time_point_per_ranked_entry_and_its_pareto_fronts() {
    let dir = tempfile::tempdir().unwrap();
    let mut comparison = common::write_fake_comparison(dir.path());
    // A baseline (not a point, but its frame is listed) and a third entry that is slower than
    // entry 0 but closer in S_l RMSE, and farther off in FLIP than both.
    let mut none = comparison.techniques[0].clone();
    (none.name, none.label, none.baseline) = ("none".into(), "none".into(), true);
    let mut slow = comparison.techniques[0].clone();
    slow.label = "shadow-map size=4096".into();
    slow.timings = penumbra_metrics::Timings::new(vec![penumbra_metrics::PassTiming {
        label: "shadow-map/visibility/light0".into(),
        milliseconds: 40.0,
        source: penumbra_metrics::TimingSource::GpuTimestamps,
    }]);
    slow.metrics.visibility.all_lights.rmse = 0.0;
    slow.metrics.image.flip_mean = 0.9;
    comparison.techniques.insert(1, none);
    comparison.techniques.push(slow);
    let json: Value = serde_json::from_str(&report_json(&comparison).unwrap()).unwrap();

    let e = &json["error_vs_time"];
    assert_eq!(keys(e), sorted(vec!["points", "baselines"]));
    let points = e["points"].as_array().unwrap();
    assert_eq!(points.len(), 3, "every entry but the baseline: {points:?}");
    let point_keys =
        sorted(vec!["entry", "label", "technique", "frame_ms", "visibility_rmse", "flip_mean", "pareto_rmse", "pareto_flip"]);
    for (p, entry) in points.iter().zip([0, 2, 3]) {
        assert_eq!(keys(p), point_keys);
        let t = &json["techniques"][entry];
        assert_eq!(p["entry"], entry);
        assert_eq!((&p["label"], &p["technique"]), (&t["label"], &t["name"]));
        assert_eq!(p["frame_ms"], t["timings"]["total_ms"]);
        assert_eq!(p["visibility_rmse"], t["metrics"]["visibility"]["all_lights"]["rmse"]);
        assert_eq!(p["flip_mean"], t["metrics"]["image"]["flip_mean"]);
    }
    let flags = |key: &str| points.iter().map(|p| p[key].as_bool().unwrap()).collect::<Vec<_>>();
    // Entry 2 (the hostile one) is slower and worse than entry 0 in both; entry 3 is the
    // slowest but exact in S_l, and the worst in FLIP.
    assert_eq!(flags("pareto_rmse"), [true, false, true]);
    assert_eq!(flags("pareto_flip"), [true, false, false]);
    let baselines = e["baselines"].as_array().unwrap();
    assert_eq!(baselines.len(), 1);
    assert_eq!(keys(&baselines[0]), sorted(vec!["entry", "label", "technique", "frame_ms"]));
    assert_eq!((&baselines[0]["entry"], &baselines[0]["technique"]), (&Value::from(1), &Value::from("none")));
    assert_eq!(baselines[0]["frame_ms"], json["techniques"][1]["timings"]["total_ms"]);
}

#[test]
fn html_draws_the_error_vs_time_chart_unless_there_is_nothing_to_measure() {
    let dir = tempfile::tempdir().unwrap();
    let mut comparison = common::write_fake_comparison(dir.path());
    let html = report_html(&comparison);
    let chart = html.split("<svg id=\"error-vs-time\"").nth(1).expect("the chart").split("</svg>").next().unwrap();
    assert_eq!(chart.matches("<circle class=\"point").count(), 2 * comparison.techniques.len(), "one point per entry and panel");
    // The first entry is faster and closer than the second in both panels: one point fronts.
    assert_eq!(chart.matches("<circle class=\"point pareto\"").count(), 2);
    assert_eq!(chart.matches("<path class=\"pareto\"").count(), 2);
    assert!(chart.contains("frame time (ms)") && !chart.contains("NaN"));
    comparison.nothing_to_measure = Some("no light reaches a surface".into());
    assert!(!report_html(&comparison).contains("error-vs-time"));
}
