//! Determinism (issue 26): every technique of the registry, at its quick settings
//! (`TechniqueDesc::quick`: the same code at a fraction of the defaults' cost), on every built-in
//! scene renders the same bits twice in one process, and the same bits in two other processes
//! whose CPU stages (BVH builds, bakes, subdivision, radiosity, the reference) run on different
//! numbers of threads.
//!
//! The test runs this binary three more times as children on 1, 2 and 8 threads
//! (`RAYON_NUM_THREADS` sizes the thread pool every CPU stage runs on; `PENUMBRA_DETERMINISM_OUT`
//! names the file a child writes), each with a cache folder of its own so that light_map bakes
//! anew in each. Cell i of the scene × technique table is rendered by children i mod 3 and
//! i + 1 mod 3: every cell in two processes on two thread counts, every pair of the three
//! thread counts over each technique's scenes, at two thirds of the cost of every cell in all
//! three. A child renders each of its cells twice with one built technique, checks the two
//! frames alike, and writes a line per cell: a hash of the bits of S_l (every light) and of the
//! radiance, or the error the technique refused the scene with (the same words in both).

mod common;

use penumbra::{FrameSettings, REGISTRY, Renderer};
use penumbra_gpu::GpuContext;
use penumbra_scene::builtin::{NAMES, by_name};
use std::fmt::Write;
use std::hash::Hasher;

/// Small: the cost is the techniques' setup, which does not depend on the image.
const SIZE: u32 = 24;
const OUT: &str = "PENUMBRA_DETERMINISM_OUT";
const CHILD: &str = "PENUMBRA_DETERMINISM_CHILD";
const THREADS: [usize; 3] = [1, 2, 8];

/// Left out: area_subdivision builds `foliage` in about two minutes even in a release build
/// (exact shadow polygons of thousands of overlapping leaves per ground triangle; issue 32), too
/// long to run twice in the suite. Its determinism is covered on the other scenes, and its
/// cut-out casters by the setup fuzz target's runs and its own tests.
const LEFT_OUT: &[(&str, &str)] = &[("foliage", "area_subdivision")];

/// The children that render cell `i`.
fn children_of(i: usize) -> [usize; 2] {
    [i % 3, (i + 1) % 3]
}

/// A hash of the bits of every S_l value and radiance channel, in order (std's SipHash with
/// its fixed keys: the same in every process).
fn hash(images: &penumbra::FrameImages) -> u64 {
    let mut hasher = std::hash::DefaultHasher::new();
    for layer in &images.visibility {
        for s in layer {
            hasher.write_u32(s.to_bits());
        }
    }
    for l in &images.radiance {
        for c in l.to_array() {
            hasher.write_u32(c.to_bits());
        }
    }
    hasher.finish()
}

/// One line per cell of `child`'s (see [`children_of`]): its index, its hash or why it refused.
fn cells(child: usize) -> String {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let settings = FrameSettings { width: SIZE, height: SIZE, ..common::Frame::square(SIZE, 0).settings() };
    let mut lines = String::new();
    for (s, &name) in NAMES.iter().enumerate() {
        let scene = penumbra_scene::validate::validate(by_name(name).unwrap()).unwrap();
        let renderer = Renderer::new(&gpu, &scene, &settings).unwrap();
        for (t, desc) in REGISTRY.iter().enumerate() {
            let cell = s * REGISTRY.len() + t;
            if !children_of(cell).contains(&child) || LEFT_OUT.contains(&(name, desc.name)) {
                continue;
            }
            let params = desc.quick_params().unwrap();
            let outcome = desc.check(&params, &scene).and_then(|()| {
                let mut technique = desc.build(params, &renderer)?;
                let mut frames = Vec::new();
                for _ in 0..2 {
                    let frame = renderer.render(&mut technique)?;
                    frames.push(hash(&renderer.read_images(frame)?));
                }
                assert_eq!(frames[0], frames[1], "{} on {name}: two frames of one built technique differ", desc.name);
                Ok(frames[0])
            });
            match outcome {
                Ok(hash) => writeln!(lines, "{cell} {name} {}: {hash:016x}", desc.name),
                Err(e) => writeln!(lines, "{cell} {name} {}: refused: {e}", desc.name),
            }
            .unwrap();
        }
    }
    lines
}

/// A child's side: its cells, into the file the parent named (nothing when run as a test).
#[test]
fn child_renders_its_cells() {
    if let (Some(path), Ok(child)) = (std::env::var_os(OUT), std::env::var(CHILD)) {
        std::fs::write(path, cells(child.parse().unwrap())).unwrap();
    }
}

#[test]
fn every_technique_renders_the_same_bits_twice_in_other_processes_and_on_1_2_and_8_threads() {
    if std::env::var_os(OUT).is_some() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let children: Vec<std::collections::HashMap<usize, String>> = (THREADS.iter().enumerate())
        .map(|(child, threads)| {
            let (out, cache) = (dir.path().join(format!("cells{threads}.txt")), dir.path().join(format!("cache{threads}")));
            let status = std::process::Command::new(std::env::current_exe().unwrap())
                .args(["--exact", "child_renders_its_cells", "--test-threads", "1"])
                .env(OUT, &out)
                .env(CHILD, child.to_string())
                .env("RAYON_NUM_THREADS", threads.to_string())
                .env("XDG_CACHE_HOME", &cache)
                .status()
                .unwrap();
            assert!(status.success(), "the child on {threads} threads failed");
            let text = std::fs::read_to_string(out).unwrap();
            text.lines().map(|l| (l.split(' ').next().unwrap().parse().unwrap(), l.to_string())).collect()
        })
        .collect();
    let cells = NAMES.len() * REGISTRY.len();
    let (mut compared, mut rendered) = (0, 0);
    for cell in 0..cells {
        let [a, b] = children_of(cell);
        match (children[a].get(&cell), children[b].get(&cell)) {
            (Some(x), Some(y)) => {
                assert_eq!(x, y, "cell {cell} on {} and on {} threads (two processes)", THREADS[a], THREADS[b]);
                compared += 1;
                rendered += usize::from(!x.contains("refused"));
            }
            (None, None) => {}
            _ => panic!("cell {cell} was rendered by one of its two children only"),
        }
    }
    assert_eq!(compared, cells - LEFT_OUT.len(), "every cell but those left out is compared");
    assert!(rendered > cells / 2, "most cells render, not refuse");
}
