//! What each caster face draws: the scene's triangles in clusters of consecutive triangles,
//! each with its box, its mesh's surface (opaque, cut-out, translucent: `depth_pass::Surface`)
//! and whether only its light-facing side need be drawn; a face draws the clusters its frustum
//! can see.

use super::light_space::LightProjection;
use crate::depth_pass::{self, Draw, Surface};
use crate::gpu_scene::MeshDraw;
use glam::Vec3;
use penumbra_gpu::wgpu;
use penumbra_scene::{Coverage, Scene};
use std::ops::Range;

/// Triangles per cluster: few enough that a face skips most of what it cannot see, enough that
/// a million-triangle mesh is a few hundred draws.
const CLUSTER_TRIANGLES: usize = 4096;

/// A run of consecutive triangles of a caster index buffer and the box around them. A face
/// draws only the clusters not wholly outside one of its four side planes: the rasterizer would
/// clip those triangles away anyway, so the map is the same, but llvmpipe shades every vertex of
/// every face first (sphere-box-point-1m's cube at 1080p: casters 245 → 185 ms, the sphere
/// drawn into one face instead of six).
#[derive(Clone, Debug, PartialEq)]
pub struct Cluster {
    pub indices: Range<u32>,
    ws_min: Vec3,
    ws_max: Vec3,
    /// What its mesh is to the pass: all of a cluster's triangles are one mesh's.
    pub surface: Surface,
    /// Only its triangles that face the light need be drawn (`light_facing_meshes`; opaque
    /// meshes only).
    light_facing: bool,
}

impl Cluster {
    /// The clusters of `triangles` (vertices of `ws_positions`) of one mesh, whose indices
    /// start at `first_index` in their index buffer.
    pub fn split(ws_positions: &[Vec3], triangles: &[[u32; 3]], first_index: u32, surface: Surface, light_facing: bool) -> Vec<Cluster> {
        let mut start = first_index;
        triangles
            .chunks(CLUSTER_TRIANGLES)
            .map(|chunk| {
                let points = chunk.iter().flatten().map(|&v| ws_positions[v as usize]);
                let (ws_min, ws_max) = points.fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| (lo.min(p), hi.max(p)));
                let end = start + 3 * chunk.len() as u32;
                let cluster = Cluster { indices: start..end, ws_min, ws_max, surface, light_facing };
                start = end;
                cluster
            })
            .collect()
    }

    /// Whether the box lies wholly outside one of the side planes of the face's clip space,
    /// −w ≤ x ≤ w and −w ≤ y ≤ w: each is a half-space of world space (a row of
    /// `clip_from_world` plus or minus the w row), so the box is outside it when its corner
    /// farthest along the plane's normal is. Near and far are not tested: pancaking clamps
    /// what lies before the near plane instead of clipping it.
    fn outside(&self, clip_from_world: &glam::Mat4) -> bool {
        let (x, y, w) = (clip_from_world.row(0), clip_from_world.row(1), clip_from_world.row(3));
        [w + x, w - x, w + y, w - y].iter().any(|plane| {
            let farthest = Vec3::select(plane.truncate().cmpge(Vec3::ZERO), self.ws_max, self.ws_min);
            plane.dot(farthest.extend(1.0)) < 0.0
        })
    }
}

/// What one face draws: opaque and cut-out triangles with both sides, closed meshes'
/// triangles of which only those facing the light are drawn, and translucent triangles (for
/// the transmittance map, both sides: a ray through a closed one crosses it twice).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Draws {
    pub both_sides: Vec<Draw>,
    pub light_facing: Vec<Range<u32>>,
    pub translucent: Vec<Draw>,
}

impl Draws {
    /// Appends `draw` to its list, merged with the last one it continues: translucent draws
    /// apart, opaque ones of closed meshes lit from outside (`light_facing`) apart from the rest.
    pub fn push(&mut self, draw: Draw, light_facing: bool) {
        match draw.surface {
            Surface::Translucent { .. } => depth_pass::push(&mut self.translucent, draw),
            Surface::Opaque if light_facing => match self.light_facing.last_mut() {
                Some(last) if last.end == draw.indices.start => last.end = draw.indices.end,
                _ => self.light_facing.push(draw.indices),
            },
            _ => depth_pass::push(&mut self.both_sides, draw),
        }
    }
}

/// What a face with `clip_from_world` draws of `clusters`: those not wholly outside it.
pub fn face_draws(clusters: &[Cluster], clip_from_world: &glam::Mat4) -> Draws {
    let mut draws = Draws::default();
    for cluster in clusters.iter().filter(|c| !c.outside(clip_from_world)) {
        draws.push(Draw { indices: cluster.indices.clone(), surface: cluster.surface }, cluster.light_facing);
    }
    draws
}

/// Per mesh of `scene`, the box of an opaque watertight mesh wound counter-clockwise from
/// outside (`watertight_winding` 1), whose caster passes may draw only the triangles facing a
/// light outside that box ([`light_facing_meshes`]); None for every other mesh. A cut-out is
/// never closed (light enters through its holes and meets its far side), nor is a translucent
/// mesh (its far side's transmittance counts too).
pub fn closed_mesh_boxes(scene: &Scene) -> Vec<Option<(Vec3, Vec3)>> {
    use rayon::prelude::*;
    scene
        .meshes
        .par_iter()
        .map(|mesh| {
            let opaque = scene.materials[mesh.material].coverage(&scene.images) == Coverage::Opaque;
            let closed = opaque && watertight_winding(&mesh.ws_positions, &mesh.triangles) == 1;
            closed.then(|| mesh.ws_positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p))))
        })
        .collect()
}

/// The winding of a watertight mesh: 1 when its triangles wind counter-clockwise seen from
/// outside (a positive volume), −1 when clockwise, 0 when it is not watertight: every edge,
/// between vertices at bit-identical positions, walked exactly once each way. Exact positions
/// rather than shadow_volume's welding tolerance: a crack lets light through in the reference
/// too. One sort of the edges, not an adjacency map: 0.1 s rather than 4 s at a million
/// triangles.
fn watertight_winding(ws_positions: &[Vec3], triangles: &[[u32; 3]]) -> i8 {
    let mut first = std::collections::HashMap::with_capacity(ws_positions.len());
    let welded: Vec<u32> = ws_positions.iter().enumerate().map(|(i, p)| *first.entry(p.to_array().map(f32::to_bits)).or_insert(i as u32)).collect();
    if welded.len() >= 1 << 31 {
        return 0;
    }
    // Each directed edge a → b as (min, max, whether a < b), so that an edge's two walks sort
    // next to each other, the backward one first.
    let mut edges = Vec::with_capacity(3 * triangles.len());
    for t in triangles {
        let v = t.map(|i| welded[i as usize]);
        for (a, b) in [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])] {
            if a == b {
                return 0;
            }
            edges.push(((a.min(b) as u64) << 33) | ((a.max(b) as u64) << 1) | (a < b) as u64);
        }
    }
    edges.sort_unstable();
    let paired = edges.len() % 2 == 0
        && edges.chunks_exact(2).enumerate().all(|(i, pair)| {
            let next = edges.get(2 * i + 2).map(|e| e >> 1);
            pair[0] >> 1 == pair[1] >> 1 && pair[0] & 1 == 0 && pair[1] & 1 == 1 && next != Some(pair[0] >> 1)
        });
    if !paired {
        return 0;
    }
    let volume: f64 = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| ws_positions[i as usize].as_dvec3());
            a.dot(b.cross(c))
        })
        .sum();
    if volume > 0.0 { 1 } else if volume < 0.0 { -1 } else { 0 }
}

/// Per mesh, whether a caster pass may draw only its triangles that face the light at
/// `ws_light` (None: a directional light, which lies outside everything): a closed mesh
/// ([`closed_mesh_boxes`]) with the light outside its box. A ray from the light meets such a
/// mesh first where it enters it, through a triangle facing the light, so the map is the same
/// without the other half, which the rasterizer no longer has to fill (sphere-box-1m's sun at
/// 1080p: casters 160 → 85 ms).
pub fn light_facing_meshes(closed_boxes: &[Option<(Vec3, Vec3)>], ws_light: Option<Vec3>) -> Vec<bool> {
    let outside = |(lo, hi): (Vec3, Vec3)| ws_light.is_none_or(|l| l.cmplt(lo).any() || l.cmpgt(hi).any());
    closed_boxes.iter().map(|b| b.is_some_and(outside)).collect()
}

/// The winding of the triangles that face the light in a face's framebuffer: unproject a
/// triangle that winds counter-clockwise in normalized device coordinates and see which side of it looks at the
/// light (a mirrored warp flips it).
pub fn light_facing_winding(clip_from_world: &glam::Mat4, projection: &LightProjection, ws_direction: Vec3) -> wgpu::FrontFace {
    let world_from_clip = clip_from_world.inverse();
    let [a, b, c] = [glam::vec3(0.0, 0.0, 0.5), glam::vec3(0.25, 0.0, 0.5), glam::vec3(0.0, 0.25, 0.5)].map(|p| world_from_clip.project_point3(p));
    let normal = (b - a).cross(c - a);
    let to_light = if projection.perspective { projection.ws_position - a } else { -ws_direction };
    if normal.dot(to_light) > 0.0 { wgpu::FrontFace::Ccw } else { wgpu::FrontFace::Cw }
}

/// The clusters of the scene's index buffer (`mesh_indices`, GpuScene's) over every mesh but
/// `excluded` and the invisible ones; `light_facing` per mesh ([`light_facing_meshes`]).
pub fn scene_clusters(scene: &Scene, mesh_indices: &[MeshDraw], excluded: Option<usize>, light_facing: &[bool]) -> Vec<Cluster> {
    let mut clusters: Vec<Cluster> = Vec::new();
    for (i, mesh) in scene.meshes.iter().enumerate().filter(|(i, _)| Some(*i) != excluded) {
        let Some(surface) = Surface::of(&mesh_indices[i]) else { continue };
        clusters.extend(Cluster::split(&mesh.ws_positions, &mesh.triangles, mesh_indices[i].indices.start, surface, light_facing[i]));
    }
    clusters.sort_by_key(|c| c.indices.start);
    clusters
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shadow_map::light_space;
    use penumbra_scene::LightKind;
    use penumbra_scene::builtin;

    /// The scene's meshes one after the other in one index buffer, as GpuScene lays out
    /// single-sided meshes.
    fn mesh_indices(scene: &Scene) -> Vec<MeshDraw> {
        let mut start = 0;
        scene
            .meshes
            .iter()
            .map(|mesh| {
                let end = start + 3 * mesh.triangles.len() as u32;
                let draw = MeshDraw { indices: start..end, double_sided: false, flat: false, coverage: penumbra_scene::Coverage::Opaque, textured: false, material: 0 };
                start = end;
                draw
            })
            .collect()
    }

    #[test]
    fn clusters_cover_every_triangle_once_inside_their_boxes() {
        let scene = builtin::by_name("sphere-box-10k").unwrap();
        let draws = mesh_indices(&scene);
        let clusters = scene_clusters(&scene, &draws, None, &vec![false; scene.meshes.len()]);
        let total: u32 = scene.meshes.iter().map(|m| 3 * m.triangles.len() as u32).sum();
        assert_eq!(clusters.first().unwrap().indices.start, 0);
        assert_eq!(clusters.last().unwrap().indices.end, total);
        for pair in clusters.windows(2) {
            assert_eq!(pair[0].indices.end, pair[1].indices.start);
        }
        for (i, mesh) in scene.meshes.iter().enumerate() {
            for (t, triangle) in mesh.triangles.iter().enumerate() {
                let index = draws[i].indices.start + 3 * t as u32;
                let cluster = clusters.iter().find(|c| c.indices.contains(&index)).unwrap();
                for &v in triangle {
                    let p = mesh.ws_positions[v as usize];
                    assert!(p.cmpge(cluster.ws_min).all() && p.cmple(cluster.ws_max).all(), "{p} outside {cluster:?}");
                }
            }
        }
    }

    /// Every triangle with a vertex inside a cube face's frustum is drawn by that face, and a
    /// face that sees no part of the sphere draws none of it.
    #[test]
    fn each_cube_face_draws_what_it_sees_and_skips_the_rest() {
        let scene = builtin::by_name("sphere-box-point-100k").unwrap();
        let LightKind::Point { ws_position, .. } = scene.lights[0].kind else { panic!("a point light") };
        let projection = light_space::cube(ws_position, &scene.bounds(), 1024, 2.0);
        let draws = mesh_indices(&scene);
        let clusters = scene_clusters(&scene, &draws, None, &vec![false; scene.meshes.len()]);
        let sphere = scene.meshes.iter().position(|m| m.name == "sphere").unwrap();
        let mut skipped_sphere = 0;
        for face in &projection.faces {
            let ranges = face_draws(&clusters, &face.clip_from_world).both_sides;
            let drawn = |index: u32| ranges.iter().any(|r| r.indices.contains(&index));
            for (i, mesh) in scene.meshes.iter().enumerate() {
                for (t, triangle) in mesh.triangles.iter().enumerate() {
                    let seen = triangle.iter().any(|&v| {
                        let q = face.clip_from_world * mesh.ws_positions[v as usize].extend(1.0);
                        q.w > 0.0 && q.x.abs() < q.w && q.y.abs() < q.w
                    });
                    assert!(!seen || drawn(draws[i].indices.start + 3 * t as u32), "mesh {i} triangle {t} is seen but not drawn");
                }
            }
            if !drawn(draws[sphere].indices.start) && !drawn(draws[sphere].indices.end - 1) {
                skipped_sphere += 1;
            }
        }
        // The light hangs above the sphere: only the −Y face sees it.
        assert_eq!(skipped_sphere, 5);
    }

    /// The sphere is watertight and lit from outside; the ground is open, and the box's faces
    /// have their own vertices (flat normals) at the same positions, so it is watertight too.
    /// The light inside a closed mesh's box keeps its every triangle.
    #[test]
    fn closed_meshes_lit_from_outside_draw_only_their_lit_side() {
        let scene = builtin::by_name("sphere-box-point-10k").unwrap();
        let boxes = closed_mesh_boxes(&scene);
        let names: Vec<&str> = scene.meshes.iter().map(|m| m.name.as_str()).collect();
        let facing = |light| -> Vec<(&str, bool)> { names.iter().copied().zip(light_facing_meshes(&boxes, light)).collect() };
        assert_eq!(facing(None), [("ground", false), ("sphere", true), ("box", true)]);
        let LightKind::Point { ws_position, .. } = scene.lights[0].kind else { panic!("a point light") };
        assert_eq!(facing(Some(ws_position)), [("ground", false), ("sphere", true), ("box", true)]);
        assert_eq!(facing(Some(Vec3::new(0.0, 1.0, 0.0))), [("ground", false), ("sphere", false), ("box", true)], "the light at the sphere's centre");
    }

    /// A triangle that faces the light winds counter-clockwise in every face penumbra builds
    /// (right-handed views), and clockwise in a mirrored one.
    #[test]
    fn light_facing_triangles_wind_counter_clockwise_unless_the_face_mirrors() {
        let scene = builtin::by_name("sphere-box-point-10k").unwrap();
        let LightKind::Point { ws_position, .. } = scene.lights[0].kind else { panic!("a point light") };
        let cube = light_space::cube(ws_position, &scene.bounds(), 1024, 2.0);
        for face in &cube.faces {
            assert_eq!(light_facing_winding(&face.clip_from_world, &cube, Vec3::ZERO), wgpu::FrontFace::Ccw);
            let mirrored = glam::Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)) * face.clip_from_world;
            assert_eq!(light_facing_winding(&mirrored, &cube, Vec3::ZERO), wgpu::FrontFace::Cw);
        }
        // The winding agrees with the triangle's own normal: a triangle facing the light,
        // projected into the face that holds it, is counter-clockwise there.
        let sphere = &scene.meshes[1];
        for t in sphere.triangles.iter().step_by(97) {
            let [a, b, c] = t.map(|v| sphere.ws_positions[v as usize]);
            if (b - a).cross(c - a).dot(ws_position - a) <= 0.0 {
                continue;
            }
            let face = &cube.faces[3]; // −Y holds the sphere
            let [pa, pb, pc] = [a, b, c].map(|p| face.clip_from_world.project_point3(p).truncate());
            assert!((pb - pa).perp_dot(pc - pa) > 0.0, "a lit triangle winds clockwise in −Y");
        }
    }

    /// A cut-out or translucent sphere is never closed for culling (light enters its holes, a
    /// translucent far side counts), and a face draws each kind in its own list.
    #[test]
    fn only_opaque_meshes_are_closed_and_each_surface_is_drawn_by_its_kind() {
        let mut scene = builtin::by_name("sphere-box-point-10k").unwrap();
        let sphere = scene.meshes.iter().position(|m| m.name == "sphere").unwrap();
        let opaque = closed_mesh_boxes(&scene);
        assert!(opaque[sphere].is_some());
        // Holes where the texture's alpha is 0.
        scene.images.push(penumbra_scene::Image::new("holes", 2, 1, vec![255, 255, 255, 0, 255, 255, 255, 255]));
        let holes = Some(penumbra_scene::TextureRef::new(0, Default::default()));
        for (mode, alpha, texture) in [(penumbra_scene::AlphaMode::Blend, 0.7, None), (penumbra_scene::AlphaMode::Mask, 1.0, holes)] {
            let mut material = scene.materials[scene.meshes[sphere].material].clone();
            (material.alpha_mode, material.alpha, material.base_color_texture) = (mode, alpha, texture);
            scene.materials.push(material);
            scene.meshes[sphere].material = scene.materials.len() - 1;
            assert_ne!(scene.materials.last().unwrap().coverage(&scene.images), Coverage::Opaque);
            assert_eq!(closed_mesh_boxes(&scene)[sphere], None, "{mode:?}");
        }
        let mut draws = mesh_indices(&scene);
        draws[0].coverage = Coverage::Cutout;
        draws[sphere].coverage = Coverage::Translucent;
        draws[sphere].material = 7;
        let light_facing: Vec<bool> = (0..scene.meshes.len()).map(|i| i == 2).collect();
        let clusters = scene_clusters(&scene, &draws, None, &light_facing);
        // A face that sees the whole scene.
        let everything = glam::Mat4::from_scale(Vec3::splat(1e-3));
        let all = face_draws(&clusters, &everything);
        let whole = |i: usize| vec![draws[i].indices.clone()];
        assert_eq!(all.both_sides, [Draw { indices: draws[0].indices.clone(), surface: Surface::Cutout { material: 0 } }]);
        assert_eq!(all.translucent, [Draw { indices: draws[sphere].indices.clone(), surface: Surface::Translucent { material: 7 } }]);
        assert_eq!(all.light_facing, whole(2));
        draws[0].coverage = Coverage::Invisible;
        assert!(face_draws(&scene_clusters(&scene, &draws, None, &light_facing), &everything).both_sides.is_empty(), "an invisible mesh casts nothing");
    }

    #[test]
    fn watertight_means_every_edge_walked_once_each_way() {
        let quad = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
        assert_eq!(watertight_winding(&quad, &[[0, 1, 2], [0, 2, 3]]), 0, "an open quad");
        // A tetrahedron, counter-clockwise from outside, then inside out, then with a face
        // flipped (inconsistent) and with a face missing.
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let outward = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        assert_eq!(watertight_winding(&p, &outward), 1);
        assert_eq!(watertight_winding(&p, &outward.map(|[a, b, c]| [a, c, b])), -1);
        assert_eq!(watertight_winding(&p, &[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 3, 2]]), 0);
        assert_eq!(watertight_winding(&p, &outward[..3]), 0);
        // The same with a vertex repeated at the same position: welded, still watertight; a
        // hair apart: a crack.
        let split = [p[0], p[1], p[2], p[3], p[3]];
        assert_eq!(watertight_winding(&split, &[[0, 2, 1], [0, 1, 3], [0, 4, 2], [1, 2, 4]]), 1);
        let cracked = [p[0], p[1], p[2], p[3], p[3] + Vec3::splat(1e-6)];
        assert_eq!(watertight_winding(&cracked, &[[0, 2, 1], [0, 1, 3], [0, 4, 2], [1, 2, 4]]), 0);
        // A fin: three triangles on one edge.
        assert_eq!(watertight_winding(&[p[0], p[1], p[2], p[3], Vec3::NEG_Z], &[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3], [0, 1, 4]]), 0);
    }
}
