//! The baker: S_l and the shadowed irradiance per light at every texel of the atlas, by the
//! reference's own estimator (penumbra-trace) at `supersample` points per texel, then dilated
//! into the padding.
//!
//! A texel's points are the centres of a √K × √K grid over it; each point is on at most one
//! triangle, found by rasterising the triangles' light-map coordinates at that grid (last
//! triangle wins on shared edges, where both give the same surface point). The texel's value is
//! the mean over its covered points; texels no point covers are filled from their covered
//! neighbours, ring by ring, so a bilinear lookup at a chart's edge blends only baked values.

use super::atlas::Atlas;
use crate::{Error, cancel};
use glam::{Vec2, Vec3};
use penumbra_scene::Scene;
use penumbra_scene::terminator::{Terminator, shadow_point};
use penumbra_trace::{Progress, ReferenceScene, ReferenceSettings, ShadingPoint};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What one texel of one light holds.
pub struct Baked {
    pub width: u32,
    pub height: u32,
    /// `visibility[light][texel]`: S_l.
    pub visibility: Vec<Vec<f32>>,
    /// `irradiance[light][texel]`: shadowed irradiance [W/m²].
    pub irradiance: Vec<Vec<Vec3>>,
    /// Texels some point covers (before dilation).
    pub covered: usize,
    /// Shadow rays traced (an upper bound: one per point and punctual light, `light_samples`
    /// per point and area light).
    pub rays: u64,
}

const NO_TRIANGLE: u32 = u32::MAX;

/// Calls `inside(x, y)` for the grid cells of a `w` × `h` grid whose centres lie in triangle
/// `p` (grid units): on its edges too when `edges`, strictly inside otherwise.
fn rasterise(p: [Vec2; 3], w: u32, h: u32, edges: bool, mut inside: impl FnMut(u32, u32)) {
    let area = (p[1] - p[0]).perp_dot(p[2] - p[0]);
    if area.abs() <= 0.0 {
        return;
    }
    let (lo, hi) = (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
    for y in (lo.y.floor().max(0.0) as u32)..(hi.y.ceil() as u32).min(h) {
        for x in (lo.x.floor().max(0.0) as u32)..(hi.x.ceil() as u32).min(w) {
            let b = barycentrics(p, Vec2::new(x as f32 + 0.5, y as f32 + 0.5), area);
            if b.iter().all(|&v| if edges { v >= 0.0 } else { v > 0.0 }) {
                inside(x, y);
            }
        }
    }
}

/// Rasterises every triangle's light-map coordinates at `n` × `n` points per texel: the
/// (mesh, triangle) index covering each point, or NO_TRIANGLE.
fn point_owners(atlas: &Atlas, n: u32) -> (Vec<u32>, Vec<(u32, u32)>) {
    let (w, h) = (atlas.width * n, atlas.height * n);
    let mut owners = vec![NO_TRIANGLE; (w * h) as usize];
    let mut triangles = Vec::new();
    for (m, mesh) in atlas.uvs.iter().enumerate() {
        for (t, uv) in mesh.iter().enumerate() {
            let id = triangles.len() as u32;
            triangles.push((m as u32, t as u32));
            rasterise(uv.map(|c| c * n as f32), w, h, true, |x, y| owners[(y * w + x) as usize] = id);
        }
    }
    (owners, triangles)
}

/// Barycentrics of `q` in triangle `p` (signed, so all ≥ 0 inside); `area` its doubled signed area.
fn barycentrics(p: [Vec2; 3], q: Vec2, area: f32) -> [f32; 3] {
    let b1 = (q - p[0]).perp_dot(p[2] - p[0]) / area;
    let b2 = (p[1] - p[0]).perp_dot(q - p[0]) / area;
    [1.0 - b1 - b2, b1, b2]
}

/// Texels whose centre lies in some chart, and of those how many lie in two or more (strictly
/// inside: a texel centre on an edge two triangles share is no overlap).
pub fn overlaps(atlas: &Atlas) -> (usize, usize) {
    let (w, h) = (atlas.width, atlas.height);
    let mut count = vec![0u8; (w * h) as usize];
    for p in atlas.uvs.iter().flatten() {
        rasterise(*p, w, h, false, |x, y| {
            let c = &mut count[(y * w + x) as usize];
            *c = c.saturating_add(1);
        });
    }
    (count.iter().filter(|&&c| c > 0).count(), count.iter().filter(|&&c| c > 1).count())
}

/// Texels whose centre lies in some chart (the texels a bake covers at one point per texel).
pub fn coverage(atlas: &Atlas) -> Vec<bool> {
    point_owners(atlas, 1).0.into_iter().map(|o| o != NO_TRIANGLE).collect()
}

/// Bakes every light. `supersample`: points per texel (rounded down to a square); `dilate`:
/// fill the padding (off only to show what it is for, in a test).
pub fn bake(reference: &ReferenceScene<'_>, atlas: &Atlas, supersample: u32, settings: &ReferenceSettings, terminator: Terminator, dilate: bool) -> Result<Baked, Error> {
    let scene: &Scene = reference.scene;
    let n = supersample.isqrt().max(1);
    let (owners, triangles) = point_owners(atlas, n);
    let (w, h) = (atlas.width, atlas.height);
    let lights = reference.light_count();
    let texels = (w * h) as usize;
    let (bar, progress) = crate::reference::progress_bar(texels, "light_map bake");
    let done = AtomicUsize::new(0);
    let rays = AtomicUsize::new(0);
    let per_ray = scene.lights.iter().map(|l| if l.is_punctual() { 1 } else { settings.light_samples as usize }).sum::<usize>();
    // One flat buffer, texel-major (S_l and irradiance of every light at a texel together, so
    // each texel is one chunk a thread fills): 16 bytes per texel and light, NaN where no point
    // covers the texel. A Vec per texel would cost three times that at a large atlas.
    let mut flat = vec![[f32::NAN; 4]; texels * lights];
    let covered = AtomicUsize::new(0);
    if lights > 0 {
        flat.par_chunks_mut(lights).with_min_len(64).enumerate().for_each(|(texel, out)| {
            if cancel::flag().load(Ordering::Relaxed) {
                return;
            }
            let (tx, ty) = ((texel as u32) % w, (texel as u32) / w);
            let mut sums = vec![(0.0f32, Vec3::ZERO); lights];
            let mut count = 0u32;
            for sy in 0..n {
                for sx in 0..n {
                    let (px, py) = (tx * n + sx, ty * n + sy);
                    let owner = owners[(py * w * n + px) as usize];
                    if owner == NO_TRIANGLE {
                        continue;
                    }
                    let (m, t) = triangles[owner as usize];
                    let mesh = &scene.meshes[m as usize];
                    let corners = mesh.triangles[t as usize];
                    let vertices = corners.map(|i| mesh.ws_positions[i as usize]);
                    let normals = corners.map(|i| mesh.ws_normals[i as usize]);
                    let uv = atlas.uvs[m as usize][t as usize].map(|c| c * n as f32);
                    let area = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
                    let b = barycentrics(uv, Vec2::new(px as f32 + 0.5, py as f32 + 0.5), area);
                    let p = b[0] * vertices[0] + b[1] * vertices[1] + b[2] * vertices[2];
                    let normal = (b[0] * normals[0] + b[1] * normals[1] + b[2] * normals[2]).normalize_or_zero();
                    let shadow = match terminator {
                        Terminator::Offset => shadow_point(vertices, normals, b),
                        Terminator::Raw => p,
                    };
                    let point = ShadingPoint { ws_position: p, ws_normal: normal, ws_shadow_point: shadow };
                    let sample = (sy * n + sx) as u64;
                    for (l, sum) in sums.iter_mut().enumerate() {
                        let e = reference.estimate_light(l, &point, texel as u64, sample, settings);
                        sum.0 += e.visibility;
                        sum.1 += e.irradiance;
                    }
                    count += 1;
                }
            }
            if count > 0 {
                covered.fetch_add(1, Ordering::Relaxed);
                for (o, (s, e)) in out.iter_mut().zip(sums) {
                    let (s, e) = (s / count as f32, e / count as f32);
                    *o = [s, e.x, e.y, e.z];
                }
            }
            rays.fetch_add(count as usize * per_ray, Ordering::Relaxed);
            let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
            if finished % 4096 == 0 {
                progress(Progress { done: finished, total: texels });
            }
        });
    }
    bar.finish_and_clear();
    drop(owners);
    if cancel::flag().load(Ordering::Relaxed) {
        return Err(penumbra_trace::TraceError::Cancelled.into());
    }
    let mut baked = Baked {
        width: w,
        height: h,
        visibility: (0..lights).map(|l| (0..texels).map(|t| flat[t * lights + l][0]).collect()).collect(),
        irradiance: (0..lights).map(|l| (0..texels).map(|t| Vec3::from_slice(&flat[t * lights + l][1..])).collect()).collect(),
        covered: covered.into_inner(),
        rays: rays.load(Ordering::Relaxed) as u64,
    };
    drop(flat);
    for l in 0..lights {
        if dilate {
            dilate_into_padding(&mut baked.visibility[l], &mut baked.irradiance[l], w, h, 2 * super::atlas::PADDING + 1);
        }
        // Texels no chart reaches stay lit (never read by a lookup inside a chart).
        for (s, e) in baked.visibility[l].iter_mut().zip(baked.irradiance[l].iter_mut()) {
            if s.is_nan() {
                *s = 1.0;
                *e = Vec3::ZERO;
            }
        }
    }
    Ok(baked)
}

/// Fills empty (NaN) texels with the mean of their filled 8-neighbours, `rings` times.
fn dilate_into_padding(s: &mut [f32], e: &mut [Vec3], w: u32, h: u32, rings: u32) {
    for _ in 0..rings {
        let (s0, e0) = (s.to_vec(), e.to_vec());
        for y in 0..h as i64 {
            for x in 0..w as i64 {
                let i = (y * w as i64 + x) as usize;
                if !s0[i].is_nan() {
                    continue;
                }
                let (mut sum, mut sum_e, mut count) = (0.0, Vec3::ZERO, 0);
                for dy in -1..=1i64 {
                    for dx in -1..=1i64 {
                        let (u, v) = (x + dx, y + dy);
                        if (0..w as i64).contains(&u) && (0..h as i64).contains(&v) {
                            let j = (v * w as i64 + u) as usize;
                            if !s0[j].is_nan() {
                                sum += s0[j];
                                sum_e += e0[j];
                                count += 1;
                            }
                        }
                    }
                }
                if count > 0 {
                    s[i] = sum / count as f32;
                    e[i] = sum_e / count as f32;
                }
            }
        }
    }
}

impl Baked {
    /// S_l of light `light` at light-map coordinates `uv` (texels), bilinear with clamped
    /// reads: lookup.wgsl's `bilinear` on the CPU.
    pub fn lookup(&self, light: usize, uv: Vec2) -> f32 {
        let (w, h) = (self.width as i64, self.height as i64);
        let at = |x: i64, y: i64| self.visibility[light][(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
        let st = uv - Vec2::splat(0.5);
        let (x, y) = (st.x.floor() as i64, st.y.floor() as i64);
        let f = st - st.floor();
        let bottom = at(x, y) * (1.0 - f.x) + at(x + 1, y) * f.x;
        let top = at(x, y + 1) * (1.0 - f.x) + at(x + 1, y + 1) * f.x;
        bottom * (1.0 - f.y) + top * f.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The S_l step at the seam of plane-sphere's ground (its two triangles' shared diagonal,
    /// one chart each): the lookups a quarter texel either side of it against each other and
    /// against the same chart three texels in, along the seam.
    fn seam_steps(dilate: bool) -> (f32, usize) {
        let scene = penumbra_scene::builtin::by_name("plane-sphere").unwrap();
        let reference = ReferenceScene::new(&scene).unwrap();
        let atlas = super::super::atlas(&scene, 16.0, 4096).unwrap();
        let settings = ReferenceSettings { light_samples: 1, seed: 0 };
        let baked = bake(&reference, &atlas, 1, &settings, Terminator::Raw, dilate).unwrap();
        let m = scene.meshes.iter().position(|m| m.name == "ground").unwrap();
        let (ground, uvs) = (&scene.meshes[m], &atlas.uvs[m]);
        assert_eq!(ground.triangles.len(), 2);
        let [t0, t1] = [ground.triangles[0], ground.triangles[1]];
        let shared: Vec<u32> = t0.iter().copied().filter(|v| t1.contains(v)).collect();
        assert_eq!(shared.len(), 2, "the ground's triangles share an edge");
        let corner_uv = |t: usize, vertex: u32| uvs[t][ground.triangles[t].iter().position(|&v| v == vertex).unwrap()];
        let third = |t: usize| uvs[t][ground.triangles[t].iter().position(|v| !shared.contains(v)).unwrap()];
        let (mut worst, mut shadowed) = (0.0f32, 0);
        for k in 1..400 {
            let s = k as f32 / 400.0;
            // The same world point of the seam in both charts, moved a quarter texel inward.
            let side = |t: usize, inward: f32| {
                let on_edge = corner_uv(t, shared[0]).lerp(corner_uv(t, shared[1]), s);
                on_edge + (third(t) - on_edge).normalize() * inward
            };
            let side = |t: usize| side(t, 0.25);
            let inside = |t: usize| {
                let on_edge = corner_uv(t, shared[0]).lerp(corner_uv(t, shared[1]), s);
                baked.lookup(0, on_edge + (third(t) - on_edge).normalize() * 3.0)
            };
            let (a, b) = (baked.lookup(0, side(0)), baked.lookup(0, side(1)));
            // Where the seam crosses a shadow edge the two sides differ for real: skip those.
            let edge_nearby = (baked.lookup(0, side(0) + Vec2::X * 3.0) - baked.lookup(0, side(0) - Vec2::X * 3.0)).abs() > 0.01;
            if !edge_nearby {
                worst = worst.max((a - b).abs()).max((a - inside(0)).abs()).max((b - inside(1)).abs());
                shadowed += (a < 0.5) as usize;
            }
        }
        (worst, shadowed)
    }

    #[test]
    fn no_step_across_a_chart_seam_and_none_without_dilation_is_false() {
        let (with, shadowed) = seam_steps(true);
        let (without, _) = seam_steps(false);
        eprintln!("S_l step across the ground's seam: {with:.4} dilated, {without:.4} without ({shadowed} points in shadow)");
        assert!(shadowed > 20, "the seam crosses too little shadow to test: {shadowed}");
        assert!(with <= 0.02, "a step of {with} across the seam");
        assert!(without > 0.1, "without dilation the seam should show ({without}): the test could not fail");
    }
}
