//! Compares two folders of EXR images written by `scripts/sl_snapshot.sh`, file by file and
//! channel by channel: the largest absolute and relative difference and the number of values
//! that differ by more than a tolerance (default 1e-6). Where S_l differs, it also counts the
//! values that flip (|Δ| > 0.5) and the misclassified pixels against the scene's reference in
//! BEFORE, before and after. Exits 1 when any file is missing or differs.
//!
//!   cargo run --release -p penumbra --example sl_diff -- BEFORE AFTER [TOLERANCE]

use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(before), Some(after)) = (args.first(), args.get(1)) else {
        eprintln!("usage: sl_diff BEFORE_DIR AFTER_DIR [TOLERANCE]");
        return ExitCode::from(2);
    };
    let tolerance: f32 = args.get(2).map_or(1e-6, |t| t.parse().expect("a number"));
    let mut names: Vec<String> = std::fs::read_dir(before)
        .expect("BEFORE_DIR is a folder")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".exr"))
        .collect();
    names.sort();
    let (mut differing, mut compared) = (0, 0);
    for name in &names {
        let read = |dir: &str| penumbra::frame::images::read_exr(&Path::new(dir).join(name));
        let (a, b) = match (read(before), read(after)) {
            (Ok(a), Ok(b)) => (a, b),
            (_, Err(e)) | (Err(e), _) => {
                println!("{name}: {e}");
                differing += 1;
                continue;
            }
        };
        compared += 1;
        if (a.0, a.1) != (b.0, b.1) || a.2.len() != b.2.len() {
            println!("{name}: sizes or channels differ");
            differing += 1;
            continue;
        }
        // S_l against the scene's reference (`SCENE--reference.visibility.exr`).
        let reference = name.split_once("--").filter(|_| name.ends_with(".visibility.exr")).and_then(|(scene, _)| {
            penumbra::frame::images::read_exr(&Path::new(before).join(format!("{scene}--reference.visibility.exr"))).ok()
        });
        let mut report = Vec::new();
        for (c, ((channel, x), (_, y))) in a.2.iter().zip(&b.2).enumerate() {
            let (mut worst, mut relative, mut count, mut flips) = (0.0f32, 0.0f32, 0usize, 0usize);
            for (p, q) in x.iter().zip(y) {
                let d = if p == q || (p.is_nan() && q.is_nan()) { 0.0 } else { (p - q).abs() };
                if !(d <= tolerance) {
                    count += 1;
                }
                flips += (d > 0.5) as usize;
                worst = worst.max(if d.is_nan() { f32::INFINITY } else { d });
                relative = relative.max(if d == 0.0 { 0.0 } else { d / p.abs().max(q.abs()) });
            }
            if count > 0 {
                let mut line = format!("{channel}: {count} values differ, max |Δ| {worst:e} (relative {relative:e})");
                if let Some((_, _, r)) = &reference {
                    let truth = &r[c].1;
                    let wrong = |v: &[f32]| v.iter().zip(truth).filter(|(p, q)| (**p - **q).abs() > 0.5).count();
                    line += &format!(", {flips} flip; misclassified against the reference {} → {}", wrong(x), wrong(y));
                }
                report.push(line);
            }
        }
        if !report.is_empty() {
            println!("{name}: {}", report.join("; "));
            differing += 1;
        }
    }
    println!("{compared} files compared, {differing} differ (tolerance {tolerance:e})");
    if differing > 0 || compared == 0 { ExitCode::FAILURE } else { ExitCode::SUCCESS }
}
