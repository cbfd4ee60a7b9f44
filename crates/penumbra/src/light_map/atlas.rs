//! Light-map UVs: a chart atlas over every triangle of the scene at `texels_per_metre`, with
//! `PADDING` texels around every chart, its side capped at `max_size` (the density is lowered
//! until it fits).
//!
//! A chart packer of our own: the one Rust binding of xatlas (`xatlas-rs` 0.1.3) ships
//! bindings generated for MSVC's name mangling and does not link on Linux. Each triangle is
//! its own chart, laid flat in its plane at the true scale with its longest edge along u, and
//! the charts' bounding rectangles are shelf-packed tallest first (rows of the atlas's width,
//! chosen for a square atlas). One chart per triangle never distorts and never overlaps; its
//! cost is seams at every edge, which the padding's dilation and per-texel baking keep from
//! showing (the seam test bounds the step across them).

use glam::{DVec2, Vec2};
use penumbra_scene::Scene;

/// Texels of padding around every chart, filled by dilation so bilinear lookups at a chart's
/// edge never read an empty texel.
pub const PADDING: u32 = 2;

/// The atlas: its size in texels and, per mesh and triangle, its corners' light-map
/// coordinates in texels (texel centres at i + 0.5).
pub struct Atlas {
    pub width: u32,
    pub height: u32,
    pub texels_per_metre: f32,
    /// `uvs[mesh][triangle]`.
    pub uvs: Vec<Vec<[Vec2; 3]>>,
    /// Per mesh: left unbaked (its own light-map coordinates have no area), drawn lit.
    pub unbaked: Vec<bool>,
}

/// One triangle flattened in its plane (metres), its longest edge along +u from the origin.
fn flatten(v: [glam::DVec3; 3]) -> [DVec2; 3] {
    let edges = [(0, 1), (1, 2), (2, 0)];
    let (a, b) = edges.into_iter().max_by(|x, y| (v[x.1] - v[x.0]).length().total_cmp(&(v[y.1] - v[y.0]).length())).expect("three edges");
    let c = 3 - a - b;
    let e1 = (v[b] - v[a]).normalize_or_zero();
    let normal = (v[b] - v[a]).cross(v[c] - v[a]);
    let e2 = normal.cross(e1).normalize_or_zero();
    let mut out = [DVec2::ZERO; 3];
    for k in 0..3 {
        let d = v[k] - v[a];
        out[k] = DVec2::new(d.dot(e1), d.dot(e2));
    }
    // The third corner above the edge (u along a→b, v ≥ 0 with the normal's orientation).
    if out[c].y < 0.0 {
        out.iter_mut().for_each(|p| p.y = -p.y);
    }
    out
}

fn pack(scene: &Scene, texels_per_metre: f32) -> Atlas {
    let scale = texels_per_metre as f64;
    let pad = PADDING as f64;
    // Every chart: its corners in texels from its own corner, and its rectangle's size.
    let mut charts: Vec<(usize, usize, [DVec2; 3], DVec2)> = Vec::new();
    for (m, mesh) in scene.meshes.iter().enumerate() {
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let flat = flatten(tri.map(|i| mesh.ws_positions[i as usize].as_dvec3())).map(|p| p * scale);
            let lo = flat[0].min(flat[1]).min(flat[2]);
            let corners = flat.map(|p| p - lo + DVec2::splat(pad));
            let size = (corners[0].max(corners[1]).max(corners[2]) + DVec2::splat(pad)).ceil().max(DVec2::splat(2.0 * pad + 1.0));
            charts.push((m, t, corners, size));
        }
    }
    let area: f64 = charts.iter().map(|c| c.3.x * c.3.y).sum();
    let widest = charts.iter().map(|c| c.3.x).fold(1.0, f64::max);
    let width = (area.sqrt() * 1.05).ceil().max(widest);
    let mut order: Vec<usize> = (0..charts.len()).collect();
    order.sort_by(|&a, &b| charts[b].3.y.total_cmp(&charts[a].3.y));
    let mut uvs: Vec<Vec<[Vec2; 3]>> = scene.meshes.iter().map(|m| vec![[Vec2::ZERO; 3]; m.triangles.len()]).collect();
    let (mut x, mut y, mut row) = (0.0f64, 0.0f64, 0.0f64);
    for i in order {
        let (m, t, corners, size) = charts[i];
        if x + size.x > width {
            x = 0.0;
            y += row;
            row = 0.0;
        }
        let origin = DVec2::new(x, y);
        uvs[m][t] = corners.map(|c| (c + origin).as_vec2());
        x += size.x;
        row = row.max(size.y);
    }
    let unbaked = vec![false; scene.meshes.len()];
    Atlas { width: width as u32, height: (y + row).ceil().max(1.0) as u32, texels_per_metre, uvs, unbaked }
}

/// The atlas from the scene's own light-map coordinates (glTF `TEXCOORD_1`, in [0, 1]) when
/// every mesh has them: a square of the side that gives `texels_per_metre` over the scene's
/// area, at most `max_size`. `None` when some mesh has none, or when the file's charts overlap
/// (more than 1 % of their texels claimed twice: a warning with the fraction): then the
/// generated atlas is used. A mesh whose coordinates have no area is left unbaked and drawn
/// lit (a warning by name).
pub fn from_file(scene: &Scene, texels_per_metre: f32, max_size: u32) -> Option<Atlas> {
    if scene.meshes.is_empty() || scene.meshes.iter().any(|m| m.lightmap_uvs.is_none()) {
        if scene.meshes.iter().any(|m| m.lightmap_uvs.is_some()) {
            log::warn!("light_map: only some meshes bring light-map coordinates (TEXCOORD_1); generating charts for all");
        }
        return None;
    }
    let area: f64 = scene.meshes.iter().map(|m| penumbra_scene::shapes::surface_area(&m.ws_positions, &m.triangles) as f64).sum();
    let side = ((area.sqrt() * texels_per_metre as f64).ceil() as u32).clamp(16, max_size);
    let uvs: Vec<Vec<[Vec2; 3]>> = (scene.meshes.iter())
        .map(|m| {
            let file = m.lightmap_uvs.as_ref().expect("checked above");
            m.triangles.iter().map(|t| t.map(|i| file[i as usize] * side as f32)).collect()
        })
        .collect();
    let unbaked: Vec<bool> = (uvs.iter().enumerate())
        .map(|(m, mesh_uvs)| {
            let flat = mesh_uvs.iter().all(|uv| (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]).abs() < 1e-6);
            if flat {
                log::warn!("light_map: mesh '{}' has degenerate light-map coordinates (no area in TEXCOORD_1): left unbaked, lit", scene.meshes[m].name);
            }
            flat
        })
        .collect();
    let atlas = Atlas { width: side, height: side, texels_per_metre: side as f32 / area.sqrt().max(1e-9) as f32, uvs, unbaked };
    let (covered, twice) = super::bake::overlaps(&atlas);
    let fraction = twice as f64 / covered.max(1) as f64;
    if fraction > 0.01 {
        log::warn!("light_map: the file's light-map charts overlap on {:.1} % of their texels; generating charts instead", 100.0 * fraction);
        return None;
    }
    Some(atlas)
}

/// The smallest chart's side: one texel and its padding on either side.
const MIN_CHART: u32 = 2 * PADDING + 1;

/// Generated charts for `triangles` triangles fit `max_size`, or why not: however low the
/// density, each triangle's chart covers at least MIN_CHART² texels, so the atlas's side is at
/// least √(triangles · MIN_CHART²). `max_size` is also the bake's memory budget (its buffers
/// grow with the atlas's texels), so this refuses before anything is allocated.
pub fn check_fits(triangles: usize, max_size: u32) -> Result<(), String> {
    let least = ((triangles as f64).sqrt() * MIN_CHART as f64).ceil();
    if least <= max_size as f64 {
        return Ok(());
    }
    Err(format!(
        "the scene's {triangles} triangles, one generated chart each of at least {MIN_CHART} × {MIN_CHART} texels (its padding included), need an atlas at least {least} texels on a side, more than max_size={max_size} (the budget of the bake's memory, about 40 bytes per texel and light); raise max_size (at most {}, where {} triangles fit) or give the meshes light-map coordinates (TEXCOORD_1) whose charts span many triangles",
        crate::technique::MAX_TEXTURE_TEXELS,
        (crate::technique::MAX_TEXTURE_TEXELS as u64 / MIN_CHART as u64).pow(2),
    ))
}

/// The atlas at `texels_per_metre`, or at the highest density whose atlas side is at most
/// `max_size`; an error (see [`check_fits`]) when even the lowest density does not fit.
pub fn atlas(scene: &Scene, texels_per_metre: f32, max_size: u32) -> Result<Atlas, String> {
    check_fits(scene.triangle_count(), max_size)?;
    let mut density = texels_per_metre;
    loop {
        let atlas = pack(scene, density);
        let side = atlas.width.max(atlas.height);
        if side <= max_size {
            if density < texels_per_metre {
                log::warn!("light_map: {texels_per_metre} texels per metre needs an atlas over max_size = {max_size}; baking at {density:.2}");
            }
            return Ok(atlas);
        }
        if density < 1e-3 {
            // Shelf packing wastes a little: the least side was within max_size, this is not.
            return Err(format!("the generated charts pack into a {side}-texel atlas even at the lowest density, more than max_size={max_size}; raise max_size"));
        }
        density *= 0.97 * max_size as f32 / side as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_keep_the_true_scale_and_never_overlap() {
        let scene = penumbra_scene::builtin::by_name("plane-sphere").unwrap();
        let atlas = atlas(&scene, 8.0, 4096).unwrap();
        // Scale: each chart's edge lengths are the triangle's times the density.
        for (m, mesh) in scene.meshes.iter().enumerate() {
            for (t, tri) in mesh.triangles.iter().enumerate().take(50) {
                let v = tri.map(|i| mesh.ws_positions[i as usize]);
                let uv = atlas.uvs[m][t];
                for (a, b) in [(0, 1), (1, 2), (2, 0)] {
                    let (world, chart) = ((v[b] - v[a]).length() * 8.0, (uv[b] - uv[a]).length());
                    assert!((world - chart).abs() < 1e-3 * world.max(1.0), "mesh {m} triangle {t}: {world} against {chart}");
                }
            }
        }
        // No texel centre lies in two charts, and every chart is inside the atlas.
        let mut owner = vec![u32::MAX; (atlas.width * atlas.height) as usize];
        let mut id = 0;
        for mesh in &atlas.uvs {
            for uv in mesh {
                let (lo, hi) = (uv[0].min(uv[1]).min(uv[2]), uv[0].max(uv[1]).max(uv[2]));
                assert!(lo.min_element() >= 0.0 && hi.x <= atlas.width as f32 && hi.y <= atlas.height as f32);
                for y in lo.y.floor() as u32..hi.y.ceil() as u32 {
                    for x in lo.x.floor() as u32..hi.x.ceil() as u32 {
                        let q = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                        let inside = (0..3).all(|k| (uv[(k + 1) % 3] - uv[k]).perp_dot(q - uv[k]) * (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]) >= 0.0);
                        if inside {
                            let o = &mut owner[(y * atlas.width + x) as usize];
                            assert!(*o == u32::MAX, "texel ({x}, {y}) in two charts");
                            *o = id;
                        }
                    }
                }
                id += 1;
            }
        }
    }

    #[test]
    fn a_dense_atlas_is_capped_at_max_size() {
        let scene = penumbra_scene::builtin::by_name("plane-sphere").unwrap();
        let atlas = atlas(&scene, 1000.0, 512).unwrap();
        assert!(atlas.width.max(atlas.height) <= 512 && atlas.texels_per_metre < 1000.0);
    }

    #[test]
    fn more_triangles_than_max_size_holds_charts_for_are_refused_by_the_budget() {
        // 200 × 200 texels hold 40² charts of 5 × 5 texels at most: 1600 triangles.
        assert!(check_fits(1600, 200).is_ok());
        let refused = check_fits(1601, 200).unwrap_err();
        assert!(refused.contains("1601 triangles") && refused.contains("max_size=200") && refused.contains("raise max_size"), "{refused}");
        let scene = penumbra_scene::builtin::by_name("plane-sphere").unwrap();
        let Err(refused) = atlas(&scene, 8.0, 64) else { panic!("plane-sphere's charts fit 64²") };
        assert!(refused.contains("max_size=64"), "{refused}");
    }
}
