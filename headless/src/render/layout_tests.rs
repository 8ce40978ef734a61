//! The URDF's layout as the renderer draws it: at the rest pose (every joint at zero, the
//! visual phase offsets applied), no two parts' meshes intersect, except the pairs that
//! touch by design (meshing teeth, shafts in their bearings and hubs). The meshes are
//! parry3d triangle meshes in world coordinates, tested triangle against triangle
//! through their bounding-volume hierarchies.

use std::collections::HashMap;

use nalgebra::{Isometry3, Point3};
use parry3d_f64::math::{Pose3, Vec3};
use parry3d_f64::query::intersection_test;
use parry3d_f64::shape::TriMesh;
use twin::mechanism::{default_urdf, Mechanism, VisualShape};
use twin::pose::JointValues;

use super::{mesh_phases, offset_key};
use crate::meshes;

/// Pairs of links whose parts touch by design, and why.
const TOUCHING: [(&str, &str, &str); 14] = [
    ("buoy", "pinion_up", "rack teeth mesh with the pinion"),
    (
        "buoy",
        "hfw_pinion",
        "rack teeth mesh with the HFW's pinion",
    ),
    (
        "hfw_pinion",
        "hfw_chamber",
        "the HFW's gear meshes with the chamber's driven gear",
    ),
    ("buoy", "pinion_down", "rack teeth mesh with the pinion"),
    (
        "drive_gear_up",
        "output_shaft",
        "drive gear meshes with the driven gear",
    ),
    (
        "drive_gear_down",
        "output_shaft",
        "drive gear meshes with the driven gear",
    ),
    (
        "pinion_up",
        "drive_gear_up",
        "input shaft through the clutch hub",
    ),
    (
        "pinion_down",
        "drive_gear_down",
        "input shaft through the clutch hub",
    ),
    (
        "tilt_frame",
        "pinion_up",
        "input shaft in its bearing pedestal",
    ),
    (
        "tilt_frame",
        "pinion_down",
        "input shaft in its bearing pedestal",
    ),
    (
        "tilt_frame",
        "output_shaft",
        "output shaft in its bearing pedestals",
    ),
    ("tilt_frame", "brake_rotor", "the caliper clasps the rotor"),
    ("output_shaft", "flywheel", "flywheel keyed on the shaft"),
    ("output_shaft", "brake_rotor", "rotor keyed on the shaft"),
];

fn touching(a: &str, b: &str) -> bool {
    TOUCHING
        .iter()
        .any(|(x, y, _)| (*x == a && *y == b) || (*x == b && *y == a))
}

/// Every link's visual meshes at the rest pose, in world coordinates, as one parry3d
/// triangle mesh per link.
fn rest_meshes(mech: &Mechanism) -> Vec<(String, TriMesh)> {
    let pose = JointValues::default().frame(mech, 0.0, 0);
    let phases = mesh_phases(mech);
    let mut out = Vec::new();
    for link in &mech.links {
        let Some(lp) = pose.link(&link.name) else {
            continue;
        };
        let mut vertices: Vec<Vec3> = Vec::new();
        let mut indices: Vec<[u32; 3]> = Vec::new();
        for (k, vis) in link.visuals.iter().enumerate() {
            let VisualShape::Mesh { path, scale } = &vis.shape else {
                continue;
            };
            let text = meshes::read_text(path).expect("mesh");
            let mesh = meshes::parse_obj(&text).expect("obj");
            let file = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let offset = phases
                .get(&offset_key(&link.name, &file, k))
                .copied()
                .unwrap_or_else(Isometry3::identity);
            let world = lp.world_from_link * offset * vis.link_from_visual;
            let base = vertices.len() as u32;
            for p in &mesh.positions {
                let local = Point3::new(
                    f64::from(p[0]) * scale[0],
                    f64::from(p[1]) * scale[1],
                    f64::from(p[2]) * scale[2],
                );
                let w = world * local;
                vertices.push(Vec3::new(w.x, w.y, w.z));
            }
            indices.extend(mesh.triangles.iter().map(|(t, _)| t.map(|i| i + base)));
        }
        if !indices.is_empty() {
            out.push((
                link.name.clone(),
                TriMesh::new(vertices, indices).expect("trimesh"),
            ));
        }
    }
    out
}

/// Pairs of links (not touching by design) whose meshes intersect.
fn overlaps(mech: &Mechanism) -> Vec<(String, String)> {
    let parts = rest_meshes(mech);
    let id = Pose3::IDENTITY;
    let mut out = Vec::new();
    for (i, (a, ma)) in parts.iter().enumerate() {
        for (b, mb) in &parts[i + 1..] {
            if touching(a, b) {
                continue;
            }
            let hit = intersection_test(&id, ma, &id, mb).expect("supported shapes");
            if hit.intersecting {
                let c = |m: &TriMesh, id: u32| {
                    let t = m.triangle(id);
                    (t.a + t.b + t.c) / 3.0
                };
                eprintln!(
                    "{a} near {:?} intersects {b} near {:?}",
                    c(ma, hit.subshape1),
                    c(mb, hit.subshape2)
                );
                out.push((a.clone(), b.clone()));
            }
        }
    }
    out
}

#[test]
fn no_two_parts_overlap_at_the_rest_pose() {
    let mech = Mechanism::load(&default_urdf()).expect("urdf");
    let found = overlaps(&mech);
    assert!(found.is_empty(), "parts overlap at rest: {found:?}");
    // Every link with a visual takes part.
    let names: HashMap<String, ()> = rest_meshes(&mech)
        .into_iter()
        .map(|(n, _)| (n, ()))
        .collect();
    for (a, b, _) in TOUCHING {
        assert!(names.contains_key(a) && names.contains_key(b), "{a}, {b}");
    }
}

/// The check finds an overlap: the down-stroke drive gear moved into the up-stroke
/// gear's plane (the layout before the gears were put in two planes) is caught.
#[test]
fn drive_gears_in_one_plane_are_caught() {
    let mut mech = Mechanism::load(&default_urdf()).expect("urdf");
    let y_up = mech
        .joint_origin_m("drive_gear_up_joint")
        .expect("drive_gear_up_joint")
        .y;
    let j = mech.joint_mut("drive_gear_down_joint").expect("joint");
    j.parent_from_joint.translation.vector.y = y_up;
    let found = overlaps(&mech);
    assert!(
        found.contains(&("drive_gear_up".to_string(), "drive_gear_down".to_string())),
        "{found:?}"
    );
}
