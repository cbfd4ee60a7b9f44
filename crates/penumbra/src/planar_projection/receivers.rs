//! Planar receivers: the flat surfaces of a scene, each a group of coplanar triangles of one
//! mesh, found by a flood fill over shared edges.
//!
//! Edges are shared by vertex *position* (exact bits), not by index, so meshes whose triangles
//! do not share vertices (flat-shaded OBJ or glTF) group as well as indexed ones. A triangle
//! joins a group when its normal is within the angle tolerance of the group's first (largest)
//! triangle and its corners lie within [`PLANE_DISTANCE_TOLERANCE`] of that triangle's plane;
//! checking against the seed rather than the neighbour keeps a gently curved surface from
//! chaining into one "plane". Coplanar pieces that share no edge are separate receivers.
//! Cost: O(triangles) per mesh with hash maps.

use glam::{Vec3, Vec4};
use penumbra_scene::{Coverage, Mesh, Scene};
use std::collections::{HashMap, VecDeque};

/// Corners may lie this far off a group's plane, as a fraction of the mesh's bounding-box
/// diagonal (0.15 mm on a 1.5 m object).
pub const PLANE_DISTANCE_TOLERANCE: f32 = 1e-4;

/// How receivers are found.
#[derive(Clone, Debug, PartialEq)]
pub struct ReceiverSettings {
    /// Largest angle between a triangle's normal and its group's, in radians.
    pub angle_tolerance: f32,
    /// Smallest group kept, as a fraction of its mesh's surface area: drops the flat facets of
    /// tessellated curved surfaces (a 48 × 24 sphere's largest facet is 0.14 % of it).
    pub min_fraction: f32,
}

/// Which meshes receive: `auto` (every mesh) or a comma list of mesh names.
#[derive(Clone, Debug, PartialEq)]
pub enum Selection {
    Auto,
    Meshes(Vec<String>),
}

impl Selection {
    pub fn parse(text: &str) -> Selection {
        if text.trim() == "auto" {
            return Selection::Auto;
        }
        Selection::Meshes(text.split(',').map(|name| name.trim().to_string()).filter(|name| !name.is_empty()).collect())
    }
}

/// One flat surface of one mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Receiver {
    pub mesh: usize,
    /// The mesh's name, with `#k` when the mesh has several receivers (k = 0 is the largest).
    pub name: String,
    /// n·x + d = 0, n the unit area-weighted normal of the triangles' front faces.
    pub ws_plane: Vec4,
    /// Indices into the mesh's `triangles`.
    pub triangles: Vec<u32>,
    pub area: f32,
    /// The largest distance of the group's corners from `ws_plane`.
    pub flatness: f32,
}

/// Every receiver of the selected meshes (in scene order, or in the order named) that some
/// G-buffer shows (all but invisible ones). A named mesh that does not exist, is invisible or
/// has no planar surface is an error (the last naming the meshes that have one).
pub fn find_receivers(scene: &Scene, selection: &Selection, settings: &ReceiverSettings) -> Result<Vec<Receiver>, String> {
    let named: Vec<usize> = match selection {
        Selection::Auto => (0..scene.meshes.len()).collect(),
        Selection::Meshes(names) if names.is_empty() => return Err("receivers: no mesh named".to_string()),
        Selection::Meshes(names) => names
            .iter()
            .map(|name| {
                scene.meshes.iter().position(|m| &m.name == name).ok_or_else(|| {
                    let known: Vec<&str> = scene.meshes.iter().map(|m| m.name.as_str()).collect();
                    format!("receivers: the scene has no mesh '{name}'; its meshes: {}", known.join(", "))
                })
            })
            .collect::<Result<_, _>>()?,
    };
    // A mesh named twice receives once.
    let mut meshes = Vec::new();
    for m in named {
        if !meshes.contains(&m) {
            meshes.push(m);
        }
    }
    let mut receivers = Vec::new();
    for mesh in meshes {
        // An invisible mesh is no pixel's surface, in the frame or its translucent layers: it
        // receives nothing.
        let material = scene.materials.get(scene.meshes[mesh].material);
        if material.is_some_and(|m| m.coverage(&scene.images) == Coverage::Invisible) {
            if *selection != Selection::Auto {
                return Err(format!("receivers: mesh '{}' is invisible (its material lets all light through), so no pixel shows it", scene.meshes[mesh].name));
            }
            continue;
        }
        let found = planar_groups(&scene.meshes[mesh], mesh, settings);
        if found.is_empty() && *selection != Selection::Auto {
            let planar: Vec<&str> = (0..scene.meshes.len())
                .filter(|&m| !planar_groups(&scene.meshes[m], m, settings).is_empty())
                .map(|m| scene.meshes[m].name.as_str())
                .collect();
            return Err(format!(
                "receivers: mesh '{}' has no planar surface of at least {} of its area; meshes that do: {}",
                scene.meshes[mesh].name,
                settings.min_fraction,
                planar.join(", ")
            ));
        }
        receivers.extend(found);
    }
    Ok(receivers)
}

/// The planar groups of one mesh that pass `settings.min_fraction`, largest first.
pub fn planar_groups(mesh: &Mesh, mesh_index: usize, settings: &ReceiverSettings) -> Vec<Receiver> {
    let corners = |t: usize| mesh.triangles[t].map(|i| mesh.ws_positions[i as usize]);
    let faces: Vec<(Vec3, f32)> = (0..mesh.triangles.len())
        .map(|t| {
            let [a, b, c] = corners(t);
            let cross = (b - a).cross(c - a);
            (cross.normalize_or_zero(), 0.5 * cross.length())
        })
        .collect();
    let total_area: f32 = faces.iter().map(|f| f.1).sum();
    if total_area <= 0.0 {
        return Vec::new();
    }
    let neighbours = edge_neighbours(mesh);
    let mut bounds = penumbra_scene::Bounds::EMPTY;
    mesh.ws_positions.iter().for_each(|&p| bounds.grow(p));
    let distance_tolerance = PLANE_DISTANCE_TOLERANCE * bounds.extent().length();
    // sin θ from the cross product: cos θ cannot resolve small angles in f32.
    let sin_tolerance = settings.angle_tolerance.min(std::f32::consts::FRAC_PI_2).sin();

    let mut seeds: Vec<usize> = (0..faces.len()).filter(|&t| faces[t].1 > 0.0).collect();
    seeds.sort_by(|&a, &b| faces[b].1.total_cmp(&faces[a].1));
    let mut grouped = vec![false; faces.len()];
    let mut groups = Vec::new();
    for seed in seeds {
        if grouped[seed] {
            continue;
        }
        let (seed_normal, _) = faces[seed];
        let seed_offset = -seed_normal.dot(corners(seed)[0]);
        let joins = |t: usize| {
            faces[t].1 > 0.0
                && faces[t].0.dot(seed_normal) > 0.0
                && faces[t].0.cross(seed_normal).length() <= sin_tolerance
                && corners(t).iter().all(|p| (seed_normal.dot(*p) + seed_offset).abs() <= distance_tolerance)
        };
        let mut members = vec![seed];
        grouped[seed] = true;
        let mut queue = VecDeque::from([seed]);
        while let Some(t) = queue.pop_front() {
            for &n in &neighbours[t] {
                if !grouped[n] && joins(n) {
                    grouped[n] = true;
                    members.push(n);
                    queue.push_back(n);
                }
            }
        }
        let area: f32 = members.iter().map(|&t| faces[t].1).sum();
        if area >= settings.min_fraction * total_area {
            groups.push(fit_plane(mesh_index, &members, &faces, &corners));
        }
    }
    groups.sort_by(|a, b| b.area.total_cmp(&a.area));
    let several = groups.len() > 1;
    for (k, group) in groups.iter_mut().enumerate() {
        group.name = if several { format!("{}#{k}", mesh.name) } else { mesh.name.clone() };
    }
    groups
}

/// The area-weighted plane of a group of triangles.
fn fit_plane(mesh: usize, members: &[usize], faces: &[(Vec3, f32)], corners: &impl Fn(usize) -> [Vec3; 3]) -> Receiver {
    let area: f32 = members.iter().map(|&t| faces[t].1).sum();
    let normal = members.iter().map(|&t| faces[t].0 * faces[t].1).sum::<Vec3>().normalize();
    let centroid = members.iter().map(|&t| corners(t).iter().sum::<Vec3>() / 3.0 * faces[t].1).sum::<Vec3>() / area;
    let ws_plane = normal.extend(-normal.dot(centroid));
    let flatness = members.iter().flat_map(|&t| corners(t)).map(|p| ws_plane.dot(p.extend(1.0)).abs()).fold(0.0, f32::max);
    let mut triangles: Vec<u32> = members.iter().map(|&t| t as u32).collect();
    triangles.sort_unstable();
    Receiver { mesh, name: String::new(), ws_plane, triangles, area, flatness }
}

/// For each triangle, the triangles sharing one of its edges (vertices matched by position).
fn edge_neighbours(mesh: &Mesh) -> Vec<Vec<usize>> {
    let mut welded: HashMap<[u32; 3], u32> = HashMap::new();
    let ids: Vec<u32> = mesh
        .ws_positions
        .iter()
        .map(|p| {
            let next = welded.len() as u32;
            *welded.entry(p.to_array().map(f32::to_bits)).or_insert(next)
        })
        .collect();
    let mut edges: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (t, triangle) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (ids[triangle[k] as usize], ids[triangle[(k + 1) % 3] as usize]);
            edges.entry((a.min(b), a.max(b))).or_default().push(t);
        }
    }
    let mut neighbours = vec![Vec::new(); mesh.triangles.len()];
    for sharing in edges.values() {
        for &t in sharing {
            neighbours[t].extend(sharing.iter().copied().filter(|&n| n != t));
        }
    }
    neighbours
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;
    use penumbra_scene::shapes::{self, Geometry};

    fn settings() -> ReceiverSettings {
        ReceiverSettings { angle_tolerance: 0.5f32.to_radians(), min_fraction: 0.05 }
    }

    fn mesh(geometry: Geometry) -> Mesh {
        geometry.into_mesh("m", 0)
    }

    #[test]
    fn a_box_has_six_receivers_with_outward_planes() {
        let m = mesh(shapes::cuboid(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.5, 1.0, 1.5), Quat::from_rotation_y(0.4)));
        let groups = planar_groups(&m, 0, &settings());
        assert_eq!(groups.len(), 6);
        let total: f32 = groups.iter().map(|g| g.area).sum();
        assert!((total - 2.0 * (1.0 * 2.0 + 1.0 * 3.0 + 2.0 * 3.0)).abs() < 1e-4);
        for g in &groups {
            assert_eq!(g.triangles.len(), 2);
            // The box centre is behind every outward face.
            assert!(g.ws_plane.dot(Vec4::new(1.0, 2.0, 3.0, 1.0)) < 0.0, "{}: plane {}", g.name, g.ws_plane);
            assert!(g.flatness < 1e-5);
        }
        assert_eq!(groups[0].name, "m#0");
    }

    #[test]
    fn a_sphere_has_no_receiver_but_a_plane_has_one() {
        assert!(planar_groups(&mesh(shapes::uv_sphere(Vec3::ZERO, 1.0, 48, 24)), 0, &settings()).is_empty());
        let plane = planar_groups(&mesh(shapes::plane(Vec3::new(0.0, 2.0, 0.0), Vec3::Y, 5.0)), 0, &settings());
        assert_eq!(plane.len(), 1);
        assert_eq!(plane[0].name, "m");
        assert!(plane[0].ws_plane.abs_diff_eq(Vec4::new(0.0, 1.0, 0.0, -2.0), 1e-6));
    }

    #[test]
    fn unshared_vertices_still_group_and_disjoint_pieces_stay_apart() {
        // A 4 × 4 grid of quads, every triangle with its own three vertices, and a second,
        // separate coplanar quad.
        let mut g = Geometry::default();
        let mut quad = |x: f32, z: f32| {
            let c = [Vec3::new(x, 0.0, z), Vec3::new(x, 0.0, z + 1.0), Vec3::new(x + 1.0, 0.0, z + 1.0), Vec3::new(x + 1.0, 0.0, z)];
            for t in [[0, 1, 2], [0, 2, 3]] {
                let base = g.ws_positions.len() as u32;
                g.ws_positions.extend(t.map(|i| c[i]));
                g.ws_normals.extend([Vec3::Y; 3]);
                g.triangles.push([base, base + 1, base + 2]);
            }
        };
        for i in 0..16 {
            quad((i % 4) as f32, (i / 4) as f32);
        }
        quad(10.0, 0.0);
        let groups = planar_groups(&mesh(g), 0, &ReceiverSettings { min_fraction: 0.0, ..settings() });
        assert_eq!(groups.iter().map(|g| g.triangles.len()).collect::<Vec<_>>(), [32, 2]);
        assert!((groups[0].area - 16.0).abs() < 1e-5);
    }

    #[test]
    fn the_angle_tolerance_decides_whether_a_fold_is_one_plane() {
        let fold = |degrees: f32| {
            let lift = degrees.to_radians().tan();
            let p = [
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(2.0, lift, 1.0),
                Vec3::new(2.0, lift, 0.0),
            ];
            let triangles = vec![[0, 1, 2], [0, 2, 3], [3, 2, 4], [3, 4, 5]];
            mesh(Geometry { ws_positions: p.to_vec(), ws_normals: vec![Vec3::Y; 6], triangles })
        };
        // A 1e-4 rad fold is within the distance tolerance too; a 2° fold is not.
        let loose = ReceiverSettings { angle_tolerance: 1f32.to_radians(), min_fraction: 0.0 };
        assert_eq!(planar_groups(&fold(0.005), 0, &loose).len(), 1);
        assert_eq!(planar_groups(&fold(2.0), 0, &loose).len(), 2);
        let strict = ReceiverSettings { angle_tolerance: 0.001f32.to_radians(), min_fraction: 0.0 };
        assert_eq!(planar_groups(&fold(0.005), 0, &strict).len(), 2);
    }

    #[test]
    fn named_selection_checks_the_names() {
        let mut scene = Scene::default();
        scene.meshes.push(shapes::plane(Vec3::ZERO, Vec3::Y, 1.0).into_mesh("ground", 0));
        scene.meshes.push(shapes::uv_sphere(Vec3::Y, 0.5, 16, 8).into_mesh("ball", 0));
        let found = find_receivers(&scene, &Selection::parse("ground, ground"), &settings()).unwrap();
        assert_eq!(found.len(), 1);
        let e = find_receivers(&scene, &Selection::parse("ground, wall"), &settings()).unwrap_err();
        assert!(e.contains("no mesh 'wall'") && e.contains("ground, ball"), "{e}");
        let e = find_receivers(&scene, &Selection::parse("ball"), &settings()).unwrap_err();
        assert!(e.contains("meshes that do: ground"), "{e}");
        assert_eq!(find_receivers(&scene, &Selection::Auto, &settings()).unwrap().len(), 1);
        assert_eq!(Selection::parse(" auto "), Selection::Auto);
    }
}
