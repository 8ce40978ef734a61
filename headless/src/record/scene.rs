//! Foxglove message bodies: transforms, and the scene entities of the mechanism (each
//! frame-locked to its URDF link, so `/tf` moves it) and of the water surface.
//!
//! The mechanism is drawn with the meshes the video draws: every mesh visual of the
//! URDF as a `foxglove.TriangleListPrimitive` on its link, placed by its visual origin and
//! the renderer's constant phase offsets (`render::mesh_phases`), coloured by its
//! material, with the world-fixed stand and tank floor. A description whose visuals are
//! not meshes is drawn with primitives sized from the scenario and the adapted URDF:
//! the buoy a hemisphere of the buoy's radius (flat face up), the rack and thrust shaft,
//! pinions, drive and driven gears of the URDF's pitch radii (`Mechanism`'s accessors),
//! the flywheel of the radius its inertia and mass give, the brake rotor, and the frame. Every turning part carries a pale spoke from
//! its axis to its rim so that its rotation reads.

use nalgebra::{Isometry3, Vector3};
use serde::Serialize;
use twin::mechanism::Mechanism;
use twin::scenario::Scenario;
use twin::waves::WaveField;

/// `time` / `duration` of Foxglove's JSON schemas.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Stamp {
    /// Whole seconds.
    pub sec: u64,
    /// Nanoseconds (0..1e9).
    pub nsec: u32,
}

impl Stamp {
    /// From MCAP nanoseconds.
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Zero (for lifetimes: forever).
    pub const ZERO: Stamp = Stamp { sec: 0, nsec: 0 };
}

/// A vector or point.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct V3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// A quaternion.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Quat {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

/// A pose.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Pose {
    /// Position.
    pub position: V3,
    /// Orientation.
    pub orientation: Quat,
}

/// An RGBA colour.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Alpha.
    pub a: f64,
}

const IDENTITY: Quat = Quat {
    x: 0.0,
    y: 0.0,
    z: 0.0,
    w: 1.0,
};
/// Turns a primitive's z axis onto +y (a quarter turn about x).
const Z_TO_Y: Quat = Quat {
    x: -std::f64::consts::FRAC_1_SQRT_2,
    y: 0.0,
    z: 0.0,
    w: std::f64::consts::FRAC_1_SQRT_2,
};
const SPOKE: Color = Color {
    r: 0.96,
    g: 0.96,
    b: 0.92,
    a: 1.0,
};

fn v3(x: f64, y: f64, z: f64) -> V3 {
    V3 { x, y, z }
}

fn at(x: f64, y: f64, z: f64, orientation: Quat) -> Pose {
    Pose {
        position: v3(x, y, z),
        orientation,
    }
}

impl Pose {
    /// The pose of a link transform, rounded for the view: positions to 0.1 µm,
    /// quaternion components to 1e-10 (short JSON; the signals keep the exact values).
    pub fn of_transform(iso: &Isometry3<f64>) -> Self {
        let t = iso.translation.vector;
        let q = iso.rotation;
        let p = |x: f64| (x * 1e7).round() / 1e7;
        let r = |x: f64| (x * 1e10).round() / 1e10;
        Pose {
            position: v3(p(t.x), p(t.y), p(t.z)),
            orientation: Quat {
                x: r(q.i),
                y: r(q.j),
                z: r(q.k),
                w: r(q.w),
            },
        }
    }
}

/// `foxglove.FrameTransform`.
#[derive(Debug, Clone, Serialize)]
pub struct FrameTransform<'a> {
    /// Time of the transform.
    pub timestamp: Stamp,
    /// Parent frame (link).
    pub parent_frame_id: &'a str,
    /// Child frame (link).
    pub child_frame_id: &'a str,
    /// Child origin in the parent.
    pub translation: V3,
    /// Child orientation in the parent.
    pub rotation: Quat,
}

/// `foxglove.FrameTransforms`.
#[derive(Debug, Clone, Serialize)]
pub struct FrameTransforms<'a> {
    /// The transforms.
    pub transforms: Vec<FrameTransform<'a>>,
}

/// `foxglove.CubePrimitive` / `foxglove.SpherePrimitive`.
#[derive(Debug, Clone, Serialize)]
pub struct Cube {
    pose: Pose,
    size: V3,
    color: Color,
}

/// `foxglove.CylinderPrimitive`.
#[derive(Debug, Clone, Serialize)]
pub struct Cylinder {
    pose: Pose,
    size: V3,
    bottom_scale: f64,
    top_scale: f64,
    color: Color,
}

/// `foxglove.LinePrimitive`.
#[derive(Debug, Clone, Serialize)]
pub struct Line {
    #[serde(rename = "type")]
    kind: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<V3>,
    color: Color,
    colors: Vec<Color>,
    indices: Vec<u32>,
}

/// `foxglove.TriangleListPrimitive`.
#[derive(Debug, Clone, Serialize)]
pub struct Triangles {
    pose: Pose,
    points: Vec<V3>,
    color: Color,
    colors: Vec<Color>,
    indices: Vec<u32>,
}

/// `foxglove.KeyValuePair`.
#[derive(Debug, Clone, Serialize)]
pub struct KeyValue {
    key: String,
    value: String,
}

/// A primitive kind the twin does not use (always an empty list).
#[derive(Debug, Clone, Serialize)]
pub enum Unused {}

/// `foxglove.SceneEntity`.
#[derive(Debug, Clone, Serialize)]
pub struct Entity {
    timestamp: Stamp,
    frame_id: String,
    id: String,
    lifetime: Stamp,
    frame_locked: bool,
    metadata: Vec<KeyValue>,
    arrows: Vec<Unused>,
    cubes: Vec<Cube>,
    spheres: Vec<Cube>,
    cylinders: Vec<Cylinder>,
    lines: Vec<Line>,
    triangles: Vec<Triangles>,
    texts: Vec<Unused>,
    models: Vec<Unused>,
}

impl Entity {
    fn new(id: &str, frame: &str, timestamp: Stamp) -> Self {
        Self {
            timestamp,
            frame_id: frame.into(),
            id: id.into(),
            lifetime: Stamp::ZERO,
            frame_locked: true,
            metadata: vec![KeyValue {
                key: "link".into(),
                value: frame.into(),
            }],
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }

    fn cube(&mut self, pose: Pose, size: V3, color: Color) {
        self.cubes.push(Cube { pose, size, color });
    }

    /// A cylinder of `radius` and `length` along the pose's z axis.
    fn cylinder(&mut self, pose: Pose, radius: f64, length: f64, color: Color) {
        self.cylinders.push(Cylinder {
            pose,
            size: v3(2.0 * radius, 2.0 * radius, length),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color,
        });
    }

    /// A disk turning about the link's y axis, centred at y = `y`, with a spoke.
    fn wheel(&mut self, y: f64, radius: f64, thickness: f64, color: Color) {
        self.cylinder(at(0.0, y, 0.0, Z_TO_Y), radius, thickness, color);
        let w = (0.15 * radius).clamp(0.004, 0.02);
        self.cube(
            at(0.45 * radius, y, 0.0, IDENTITY),
            v3(0.9 * radius, thickness * 1.15, w),
            SPOKE,
        );
    }
}

/// `foxglove.SceneUpdate`.
#[derive(Debug, Clone, Serialize)]
pub struct SceneUpdate {
    deletions: Vec<Unused>,
    entities: Vec<Entity>,
}

impl SceneUpdate {
    /// The same entities under `prefix/` (their ids and frames; the world-fixed ones in
    /// `prefix/world`), for two runs in one recording.
    pub fn prefixed(mut self, prefix: &str) -> Self {
        for e in &mut self.entities {
            e.id = format!("{prefix}/{}", e.id);
            e.frame_id = format!("{prefix}/{}", e.frame_id);
            for m in &mut e.metadata {
                m.value = format!("{prefix}/{}", m.value);
            }
        }
        self
    }
}

fn color_of(mech: &Mechanism, link: &str, fallback: [f64; 4]) -> Color {
    let c = mech
        .link(link)
        .and_then(|l| l.visuals.first())
        .map(|v| v.rgba)
        .unwrap_or(fallback);
    Color {
        r: c[0],
        g: c[1],
        b: c[2],
        a: c[3],
    }
}

fn joint_origin(mech: &Mechanism, joint: &str) -> Vector3<f64> {
    mech.joint(joint)
        .map(|j| j.parent_from_joint.translation.vector)
        .unwrap_or_else(Vector3::zeros)
}

/// A hemisphere of radius `r` below z = 0 with its flat face up (closed by a disk).
fn hemisphere(r: f64, color: Color) -> Triangles {
    const RINGS: usize = 10;
    const SEGMENTS: usize = 36;
    let mut points = Vec::with_capacity(RINGS * SEGMENTS + 2);
    // Rings from the equator (z = 0) down; the pole last.
    for i in 0..RINGS {
        let polar = std::f64::consts::FRAC_PI_2 * i as f64 / RINGS as f64;
        let (z, rho) = (-r * polar.sin(), r * polar.cos());
        for j in 0..SEGMENTS {
            let phi = std::f64::consts::TAU * j as f64 / SEGMENTS as f64;
            points.push(v3(round(rho * phi.cos()), round(rho * phi.sin()), round(z)));
        }
    }
    let pole = points.len() as u32;
    points.push(v3(0.0, 0.0, -r));
    let centre = points.len() as u32;
    points.push(v3(0.0, 0.0, 0.0));
    let idx = |i: usize, j: usize| (i * SEGMENTS + j % SEGMENTS) as u32;
    let mut indices = Vec::new();
    for i in 0..RINGS - 1 {
        for j in 0..SEGMENTS {
            // Counter-clockwise seen from outside (below).
            let (a, b, c, d) = (idx(i, j), idx(i, j + 1), idx(i + 1, j + 1), idx(i + 1, j));
            indices.extend_from_slice(&[a, c, b, a, d, c]);
        }
    }
    for j in 0..SEGMENTS {
        indices.extend_from_slice(&[idx(RINGS - 1, j), pole, idx(RINGS - 1, j + 1)]);
        // The flat face, seen from above.
        indices.extend_from_slice(&[centre, idx(0, j), idx(0, j + 1)]);
    }
    Triangles {
        pose: at(0.0, 0.0, 0.0, IDENTITY),
        points,
        color,
        colors: Vec::new(),
        indices,
    }
}

/// Rounds a coordinate to 0.01 mm (keeps the JSON short; far below what a view shows).
fn round(x: f64) -> f64 {
    (x * 1e5).round() / 1e5
}

/// The sizes the mechanism's entities are drawn with (metres).
#[derive(Debug, Clone, Copy)]
struct Dims {
    /// Buoy radius.
    a: f64,
    /// Water depth (3 m drawn for deep water).
    depth: f64,
    /// Pitch radii of the pinions, the drive gears, the driven gear.
    r_p: f64,
    r_drive: f64,
    r_driven: f64,
    /// Distance of the rack's pitch lines from the shaft axis.
    pitch_x: f64,
    /// Flywheel radius (from its inertia and mass).
    r_flywheel: f64,
    /// Joint origins: the shaft's height, the up pinion's and drive gear's axes, the brake
    /// rotor along the output shaft, the tilt pivot's height.
    h0: f64,
    pinion: Vector3<f64>,
    drive: Vector3<f64>,
    brake_y: f64,
    pivot_z: f64,
}

impl Dims {
    /// The pitch radii and the rack's pitch lines are the URDF's ([`Mechanism`]'s
    /// accessors); a description without them falls back on the scenario's pinion radius
    /// and on the gear ratio splitting the URDF's centre distance.
    fn of(mech: &Mechanism, scn: &Scenario) -> Self {
        let k_g = scn.pto.gear_ratio.max(1e-6);
        let depth = scn.water.depth_m.metres();
        let pinion = joint_origin(mech, "pinion_up_joint");
        let drive = joint_origin(mech, "drive_gear_up_joint");
        let output = joint_origin(mech, "output_joint");
        let centre_distance = ((output.x - drive.x).powi(2) + (output.z - drive.z).powi(2)).sqrt();
        let split = |share: f64, fallback: f64| {
            if centre_distance > 0.0 {
                centre_distance * share
            } else {
                fallback
            }
        };
        let r_p = mech.pinion_radius_m().unwrap_or(scn.pto.pinion_radius_m);
        let pitch_x = mech
            .rack_pitch_line_m()
            .unwrap_or_else(|_| (pinion.x.abs() - r_p).max(0.004));
        Self {
            a: scn.buoy.radius_m,
            depth: if depth.is_finite() { depth } else { 3.0 },
            r_p,
            r_drive: mech
                .drive_gear_radius_m()
                .unwrap_or_else(|_| split(k_g / (1.0 + k_g), 0.08)),
            r_driven: mech
                .driven_gear_radius_m()
                .unwrap_or_else(|_| split(1.0 / (1.0 + k_g), 0.02)),
            pitch_x,
            r_flywheel: mech
                .link("flywheel")
                .map(|l| (2.0 * l.inertia_kg_m2[(1, 1)] / l.mass_kg).sqrt())
                .filter(|r| r.is_finite() && *r > 0.0)
                .unwrap_or(0.13),
            h0: joint_origin(mech, "shaft").z,
            pinion,
            drive,
            brake_y: joint_origin(mech, "brake_joint").y,
            pivot_z: mech.pivot_height_m().unwrap_or(0.0),
        }
    }
}

/// The stand (in the world: legs from the tank floor to the deck at rest) and the
/// tilting frame (a deck, the shaft guide, gearbox plates).
fn frame_entities(mech: &Mechanism, d: &Dims, t: Stamp) -> [Entity; 2] {
    let mut frame = Entity::new("frame", "tilt_frame", t);
    let frame_colour = color_of(mech, "tilt_frame", [0.45, 0.47, 0.50, 1.0]);
    let deck_z = d.pinion.z - 0.2;
    let span = (d.a + 0.35).max(0.9);
    // The stand does not tilt: the frame's origin is the tilt pivot, this high above the
    // water.
    let mut stand = Entity::new("stand", "world", t);
    stand.frame_locked = false;
    let deck_world_z = d.pivot_z + deck_z - 0.03;
    for (x, y) in [(-span, -0.25), (-span, 0.25), (span, -0.25), (span, 0.25)] {
        stand.cube(
            at(x, y, 0.5 * (deck_world_z - d.depth), IDENTITY),
            v3(0.06, 0.06, deck_world_z + d.depth),
            frame_colour,
        );
    }
    frame.cube(
        at(0.0, 0.0, deck_z, IDENTITY),
        v3(2.0 * span + 0.06, 0.56, 0.03),
        frame_colour,
    );
    frame.cylinder(
        at(0.0, 0.0, deck_z + 0.1, IDENTITY),
        0.03,
        0.2,
        Color {
            a: 0.5,
            ..frame_colour
        },
    );
    for y in [-0.04, d.drive.y + 0.04] {
        frame.cube(
            at(0.0, y, d.pinion.z + 0.05, IDENTITY),
            v3(2.0 * d.pinion.x.abs() + 0.25, 0.015, 0.3),
            Color {
                a: 0.6,
                ..frame_colour
            },
        );
    }
    [stand, frame]
}

/// Buoy, thrust shaft and rack (one link; origin at the sphere centre).
fn buoy_entity(mech: &Mechanism, d: &Dims, t: Stamp) -> Entity {
    let steel = color_of(mech, "output_shaft", [0.70, 0.72, 0.75, 1.0]);
    let mut buoy = Entity::new("buoy", "buoy", t);
    buoy.triangles.push(hemisphere(
        d.a,
        color_of(mech, "buoy", [0.95, 0.55, 0.10, 1.0]),
    ));
    let rack_mid = d.pinion.z - d.h0;
    let shaft_top = rack_mid + 0.6;
    buoy.cylinder(
        at(0.0, 0.0, 0.5 * shaft_top, IDENTITY),
        0.012,
        shaft_top,
        steel,
    );
    let rack_len = 1.0;
    buoy.cube(
        at(0.0, 0.0, rack_mid, IDENTITY),
        v3(2.0 * d.pitch_x, 0.03, rack_len),
        steel,
    );
    // Teeth marks every 2 cm on both faces, so the rack's travel reads.
    let mut ticks = Vec::new();
    let n = (rack_len / 0.02).round() as i32;
    for i in 0..=n {
        let z = round(rack_mid - 0.5 * rack_len + f64::from(i) * 0.02);
        for s in [-1.0, 1.0] {
            ticks.push(v3(s * d.pitch_x, -0.016, z));
            ticks.push(v3(s * (d.pitch_x + 0.004), -0.016, z));
        }
    }
    buoy.lines.push(Line {
        kind: 2,
        pose: at(0.0, 0.0, 0.0, IDENTITY),
        thickness: 0.002,
        scale_invariant: false,
        points: ticks,
        color: Color {
            r: 0.2,
            g: 0.2,
            b: 0.22,
            a: 1.0,
        },
        colors: Vec::new(),
        indices: Vec::new(),
    });
    buoy
}

/// Pinions with their input shafts, drive gears, the output shaft with the driven gear,
/// the flywheel and the brake rotor.
fn gear_entities(mech: &Mechanism, d: &Dims, t: Stamp) -> Vec<Entity> {
    let steel = color_of(mech, "output_shaft", [0.70, 0.72, 0.75, 1.0]);
    let mut entities = Vec::new();
    for side in ["up", "down"] {
        let link = format!("pinion_{side}");
        let mut e = Entity::new(&link, &link, t);
        e.wheel(
            0.0,
            d.r_p,
            0.03,
            color_of(mech, &link, [0.25, 0.45, 0.85, 1.0]),
        );
        e.cylinder(
            at(0.0, 0.5 * d.drive.y, 0.0, Z_TO_Y),
            0.01,
            d.drive.y,
            steel,
        );
        entities.push(e);
        let link = format!("drive_gear_{side}");
        let mut e = Entity::new(&link, &link, t);
        e.wheel(
            0.0,
            d.r_drive,
            0.02,
            color_of(mech, &link, [0.55, 0.55, 0.60, 1.0]),
        );
        entities.push(e);
    }
    let mut e = Entity::new("output_shaft", "output_shaft", t);
    let shaft_end = d.brake_y + 0.04;
    e.cylinder(
        at(0.0, 0.5 * (shaft_end - 0.02), 0.0, Z_TO_Y),
        0.012,
        shaft_end + 0.02,
        steel,
    );
    e.wheel(
        0.0,
        d.r_driven,
        0.02,
        color_of(mech, "drive_gear_up", [0.55, 0.55, 0.60, 1.0]),
    );
    entities.push(e);
    let mut e = Entity::new("flywheel", "flywheel", t);
    e.wheel(
        0.0,
        d.r_flywheel,
        0.03,
        color_of(mech, "flywheel", [0.20, 0.65, 0.35, 1.0]),
    );
    e.spheres.push(Cube {
        pose: at(0.85 * d.r_flywheel, -0.02, 0.0, IDENTITY),
        size: v3(0.02, 0.02, 0.02),
        color: Color {
            r: 0.9,
            g: 0.1,
            b: 0.1,
            a: 1.0,
        },
    });
    entities.push(e);
    let mut e = Entity::new("brake_rotor", "brake_rotor", t);
    e.wheel(
        0.0,
        0.06,
        0.04,
        color_of(mech, "brake_rotor", [0.60, 0.15, 0.15, 1.0]),
    );
    entities.push(e);
    entities
}

/// The entity id of a link's meshes (the frame's keeps the primitives' name).
fn entity_id(link: &str) -> &str {
    if link == "tilt_frame" {
        "frame"
    } else {
        link
    }
}

/// The links' mesh visuals as triangle lists, one entity per link frame-locked to it;
/// `None` when a link's mesh cannot be read or the description has no meshes.
fn mesh_entities(mech: &Mechanism, t: Stamp) -> Option<Vec<Entity>> {
    use crate::meshes;
    use twin::mechanism::VisualShape;
    let phases = crate::render::mesh_phases(mech);
    let mut out = Vec::new();
    for link in &mech.links {
        let mut e = Entity::new(entity_id(&link.name), &link.name, t);
        for (k, vis) in link.visuals.iter().enumerate() {
            let VisualShape::Mesh { path, scale } = &vis.shape else {
                continue;
            };
            let mesh = meshes::parse_obj(&meshes::read_text(path).ok()?).ok()?;
            let file = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let offset = phases
                .get(&crate::render::offset_key(&link.name, &file, k))
                .copied()
                .unwrap_or_else(Isometry3::identity);
            let [r, g, b, a] = vis.rgba;
            e.triangles.push(Triangles {
                pose: Pose::of_transform(&(offset * vis.link_from_visual)),
                points: mesh
                    .positions
                    .iter()
                    .map(|p| {
                        v3(
                            round(f64::from(p[0]) * scale[0]),
                            round(f64::from(p[1]) * scale[1]),
                            round(f64::from(p[2]) * scale[2]),
                        )
                    })
                    .collect(),
                color: Color { r, g, b, a },
                colors: Vec::new(),
                indices: mesh.triangles.iter().flat_map(|(t, _)| *t).collect(),
            });
        }
        if !e.triangles.is_empty() {
            out.push(e);
        }
    }
    (!out.is_empty()).then_some(out)
}

/// The mechanism's entities, each frame-locked to its link (its meshes, or primitives
/// for a description without meshes), the stand and the tank floor.
pub fn mechanism(mech: &Mechanism, scn: &Scenario, t: Stamp) -> SceneUpdate {
    let d = Dims::of(mech, scn);
    let mut entities = Vec::new();
    let [stand, frame] = frame_entities(mech, &d, t);
    entities.push(stand);
    match mesh_entities(mech, t) {
        Some(meshes) => entities.extend(meshes),
        None => {
            entities.push(frame);
            entities.push(buoy_entity(mech, &d, t));
            entities.extend(gear_entities(mech, &d, t));
        }
    }
    // The tank floor, in the world.
    let mut floor = Entity::new("tank_floor", "world", t);
    floor.frame_locked = false;
    let half = water_half_length_m(d.a);
    floor.cube(
        at(0.0, 0.0, -d.depth - 0.01, IDENTITY),
        v3(2.0 * half, 2.0 * WATER_HALF_WIDTH_M, 0.02),
        Color {
            r: 0.76,
            g: 0.70,
            b: 0.55,
            a: 1.0,
        },
    );
    entities.push(floor);
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// Half-width (along y) of the water patch drawn.
pub const WATER_HALF_WIDTH_M: f64 = 1.5;

/// Half-length (along x, the wave direction) of the water patch drawn around the buoy.
pub fn water_half_length_m(radius_m: f64) -> f64 {
    (5.0 * radius_m).max(3.0)
}

/// The water surface: a strip of triangles along x (the waves are long-crested, so the
/// elevation does not change along y), following the wave field.
///
/// The points and the components drawn are fixed, so the elevation at the points is a
/// table product: η(x_j, t) = ramp(t)·Σ_c a_c cos(ω_c t + φ_c − k_c x_j)
/// = ramp(t)·Σ_c [a_c cos(ω_c t + φ_c)·cos k_c x_j + a_c sin(ω_c t + φ_c)·sin k_c x_j],
/// the spatial phasors (cos k_c x_j, sin k_c x_j) tabulated once: a message costs one
/// `sin_cos` per component and two multiply-adds per component and point.
#[derive(Debug, Clone)]
pub struct Water {
    wave: WaveField,
    /// The surface fading out over a change of the wave (`None`: no change fading).
    fading: Option<Box<FadingSurface>>,
    x_m: Vec<f64>,
    indices: Vec<u32>,
    /// cos k_c x_j, one row of the points per component (component-major).
    cos_kx: Vec<f64>,
    /// sin k_c x_j, laid out as `cos_kx`.
    sin_kx: Vec<f64>,
    /// The message's constant bytes (`None`: serialised whole, never expected).
    json: Option<WaterJson>,
    /// The elevations of the last message (scratch).
    z_m: Vec<f64>,
}

/// The drawn components of the wave a change replaced, with their phasors at the
/// surface's points, and the change (its fade's weights).
#[derive(Debug, Clone)]
struct FadingSurface {
    wave: WaveField,
    cos_kx: Vec<f64>,
    sin_kx: Vec<f64>,
    change: twin::waves::WaveChange,
}

/// The components of `wave` that are drawn: all of a regular wave's, the strongest of a
/// sea's (at most [`WATER_MAX_COMPONENTS`], holding 99.9 % of its variance).
fn drawn(wave: &WaveField) -> WaveField {
    let mut wave = wave.clone();
    if wave.components.len() > 1 {
        wave.components
            .sort_by(|a, b| b.amplitude_m.abs().total_cmp(&a.amplitude_m.abs()));
        let total: f64 = wave.components.iter().map(|c| c.amplitude_m.powi(2)).sum();
        let mut acc = 0.0;
        let mut keep = 0;
        for c in &wave.components {
            if keep >= WATER_MAX_COMPONENTS || (total > 0.0 && acc >= 0.999 * total) {
                break;
            }
            acc += c.amplitude_m.powi(2);
            keep += 1;
        }
        wave.components.truncate(keep.max(1));
    }
    wave
}

/// (cos k_c x_j, sin k_c x_j), one row of the points per component of `wave`.
fn phasors(wave: &WaveField, x_m: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let cells = wave.components.len() * x_m.len();
    let mut cos_kx = Vec::with_capacity(cells);
    let mut sin_kx = Vec::with_capacity(cells);
    for c in &wave.components {
        for &x in x_m {
            let (s, co) = (c.wave_number_rad_m * x).sin_cos();
            cos_kx.push(co);
            sin_kx.push(s);
        }
    }
    (cos_kx, sin_kx)
}

/// Adds `weight` × the elevation of `wave`'s components (phasors `cos_kx`, `sin_kx` at
/// `n` points) at `t_s`, ramp excluded, to `out`.
fn add_components(
    wave: &WaveField,
    cos_kx: &[f64],
    sin_kx: &[f64],
    t_s: f64,
    weight: f64,
    out: &mut [f64],
) {
    let n = out.len();
    let rows = cos_kx.chunks_exact(n).zip(sin_kx.chunks_exact(n));
    for (c, (cos_kx, sin_kx)) in wave.components.iter().zip(rows) {
        let (sin_wt, cos_wt) = (c.omega_rad_s * t_s + c.phase_rad).sin_cos();
        let (re, im) = (
            weight * c.amplitude_m * cos_wt,
            weight * c.amplitude_m * sin_wt,
        );
        for ((z, &ck), &sk) in out.iter_mut().zip(cos_kx).zip(sin_kx) {
            *z += re * ck + im * sk;
        }
    }
}

/// The `/scene/water` message's bytes that do not change, around its time stamp and its
/// points' z: what serde_json writes for [`Water::update`], cut at those places.
#[derive(Debug, Clone)]
struct WaterJson {
    /// Up to the entity's time stamp.
    head: Vec<u8>,
    /// From after the time stamp to the first point.
    middle: Vec<u8>,
    /// Every point's bytes up to its z value (`{"x":…,"y":…,"z":`), one after another;
    /// point i's end at `point_ends[i]`.
    points: Vec<u8>,
    point_ends: Vec<usize>,
    /// After the last point's z (its `}`, the colour, the indices …).
    tail: Vec<u8>,
}

impl WaterJson {
    /// Cuts the message of no points at time 0 (serialised by serde_json) at the stamp
    /// and the points; `None` if the layout is not the expected one.
    fn new(empty: &[u8], x_m: &[f64]) -> Option<Self> {
        let find = |hay: &[u8], needle: &[u8]| hay.windows(needle.len()).position(|w| w == needle);
        let stamp: &[u8] = br#"{"sec":0,"nsec":0}"#;
        let at = find(empty, stamp)?;
        let rest = &empty[at + stamp.len()..];
        let points: &[u8] = br#""points":["#;
        let p = find(rest, points)? + points.len();
        if rest.get(p) != Some(&b']') {
            return None;
        }
        let mut bytes = Vec::new();
        let mut point_ends = Vec::with_capacity(2 * x_m.len());
        for (i, &x) in x_m.iter().enumerate() {
            for y in [-WATER_HALF_WIDTH_M, WATER_HALF_WIDTH_M] {
                if i > 0 || y > 0.0 {
                    bytes.extend_from_slice(b"},");
                }
                bytes.extend_from_slice(b"{\"x\":");
                super::json::f64(&mut bytes, x);
                bytes.extend_from_slice(b",\"y\":");
                super::json::f64(&mut bytes, y);
                bytes.extend_from_slice(b",\"z\":");
                point_ends.push(bytes.len());
            }
        }
        let mut tail = Vec::new();
        if !x_m.is_empty() {
            tail.push(b'}');
        }
        tail.extend_from_slice(&rest[p..]);
        Some(Self {
            head: empty[..at].to_vec(),
            middle: rest[..p].to_vec(),
            points: bytes,
            point_ends,
            tail,
        })
    }
}

/// Components of a sea state drawn at most (the strongest, holding ≥ 99.9 % of its
/// variance); the signals carry the exact elevation.
pub const WATER_MAX_COMPONENTS: usize = 256;

impl Water {
    /// The surface of `wave` around a buoy of radius `radius_m`.
    pub fn new(wave: &WaveField, radius_m: f64) -> Self {
        let wave = drawn(wave);
        let k_max = wave
            .components
            .iter()
            .map(|c| c.wave_number_rad_m)
            .filter(|k| k.is_finite() && *k > 0.0)
            .fold(0.0, f64::max);
        let half = water_half_length_m(radius_m);
        let dx_from_waves = if k_max > 0.0 {
            std::f64::consts::TAU / k_max / 24.0
        } else {
            f64::INFINITY
        };
        let dx = dx_from_waves.min(0.1).max(2.0 * half / 400.0);
        let n = (2.0 * half / dx).ceil() as usize;
        let x_m: Vec<f64> = (0..=n)
            .map(|i| round(-half + 2.0 * half * i as f64 / n as f64))
            .collect();
        let mut indices = Vec::with_capacity(6 * n);
        for i in 0..n as u32 {
            // Points 2i (y < 0) and 2i + 1 (y > 0); counter-clockwise seen from above.
            let (a, b, c, d) = (2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1);
            indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
        let (cos_kx, sin_kx) = phasors(&wave, &x_m);
        let mut water = Self {
            wave,
            fading: None,
            x_m,
            indices,
            cos_kx,
            sin_kx,
            json: None,
            z_m: Vec::new(),
        };
        let empty = serde_json::to_vec(&water.message(Vec::new(), Stamp::ZERO));
        water.json = empty
            .ok()
            .and_then(|bytes| WaterJson::new(&bytes, &water.x_m));
        water
    }

    /// The x of the surface's points (m), from −half-length to +half-length.
    #[cfg(test)]
    pub fn x_m(&self) -> &[f64] {
        &self.x_m
    }

    /// The elevation (m, ramp included, not rounded) at every point of [`Water::x_m`] at
    /// time `t_s`, into `out` (resized to the points).
    pub fn elevations_m(&self, t_s: f64, out: &mut Vec<f64>) {
        let n = self.x_m.len();
        out.clear();
        out.resize(n, 0.0);
        if n == 0 {
            return;
        }
        let rows = self.cos_kx.chunks_exact(n).zip(self.sin_kx.chunks_exact(n));
        for (c, (cos_kx, sin_kx)) in self.wave.components.iter().zip(rows) {
            let (sin_wt, cos_wt) = (c.omega_rad_s * t_s + c.phase_rad).sin_cos();
            let (re, im) = (c.amplitude_m * cos_wt, c.amplitude_m * sin_wt);
            for ((z, &ck), &sk) in out.iter_mut().zip(cos_kx).zip(sin_kx) {
                *z += re * ck + im * sk;
            }
        }
        if let Some(f) = self.fading.as_deref().filter(|f| t_s < f.change.end_s()) {
            // Over a change's fade: w × the new wave + (1 − w) × the old one.
            let w = f.change.weight(t_s);
            for z in out.iter_mut() {
                *z *= w;
            }
            add_components(&f.wave, &f.cos_kx, &f.sin_kx, t_s, 1.0 - w, out);
        }
        let ramp = self.wave.ramp(t_s);
        for z in out.iter_mut() {
            *z *= ramp;
        }
    }

    /// Follows a change of the wave during the run (the models' [`twin::waves::WaveChange`]):
    /// the new field's components drawn at the same points, the old one's fading out.
    pub fn change(&mut self, change: &twin::waves::WaveChange) {
        let wave = drawn(&change.field);
        let (cos_kx, sin_kx) = phasors(&wave, &self.x_m);
        let old_wave = std::mem::replace(&mut self.wave, wave);
        let old_cos = std::mem::replace(&mut self.cos_kx, cos_kx);
        let old_sin = std::mem::replace(&mut self.sin_kx, sin_kx);
        self.fading = Some(Box::new(FadingSurface {
            wave: old_wave,
            cos_kx: old_cos,
            sin_kx: old_sin,
            change: change.clone(),
        }));
    }

    /// The water entity at time `t_s`.
    pub fn update(&self, t_s: f64, stamp: Stamp) -> SceneUpdate {
        let mut z_m = Vec::new();
        self.elevations_m(t_s, &mut z_m);
        let mut points = Vec::with_capacity(2 * self.x_m.len());
        for (&x, &z) in self.x_m.iter().zip(&z_m) {
            let z = round(z);
            points.push(v3(x, -WATER_HALF_WIDTH_M, z));
            points.push(v3(x, WATER_HALF_WIDTH_M, z));
        }
        self.message(points, stamp)
    }

    /// The water entity with `points`.
    fn message(&self, points: Vec<V3>, stamp: Stamp) -> SceneUpdate {
        let mut e = Entity::new("water", "world", stamp);
        e.frame_locked = false;
        e.metadata.clear();
        e.triangles.push(Triangles {
            pose: at(0.0, 0.0, 0.0, IDENTITY),
            points,
            color: WATER_COLOUR,
            colors: Vec::new(),
            indices: self.indices.clone(),
        });
        SceneUpdate {
            deletions: Vec::new(),
            entities: vec![e],
        }
    }

    /// Appends the JSON of [`Water::update`] at `t_s` to `out` (the same bytes): the
    /// message's constant parts copied, each distinct z formatted once.
    pub fn write_update(&mut self, out: &mut Vec<u8>, t_s: f64, stamp: Stamp) {
        let Some(json) = &self.json else {
            // Not expected (the layout is serde_json's); the same bytes the slow way.
            let _ = serde_json::to_writer(&mut *out, &self.update(t_s, stamp));
            return;
        };
        let mut z_m = std::mem::take(&mut self.z_m);
        self.elevations_m(t_s, &mut z_m);
        out.reserve(json.head.len() + json.points.len() + json.tail.len() + 24 * z_m.len() + 64);
        out.extend_from_slice(&json.head);
        super::json::stamp(out, stamp);
        out.extend_from_slice(&json.middle);
        let mut start = 0;
        for (&z, ends) in z_m.iter().zip(json.point_ends.chunks_exact(2)) {
            out.extend_from_slice(&json.points[start..ends[0]]);
            let digits = out.len();
            super::json::f64(out, round(z));
            let digits = digits..out.len();
            out.extend_from_slice(&json.points[ends[0]..ends[1]]);
            out.extend_from_within(digits);
            start = ends[1];
        }
        out.extend_from_slice(&json.tail);
        self.z_m = z_m;
    }
}

/// The water's colour.
const WATER_COLOUR: Color = Color {
    r: 0.15,
    g: 0.45,
    b: 0.75,
    a: 0.55,
};

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use twin::waves::{Band, Spectrum};

    /// The table's elevations are the wave field's, point by point, within
    /// 1e-12·Σ|a_c| (the two round the phase differently), ramp included.
    fn check_table(wave: &WaveField) {
        let water = Water::new(wave, 0.6);
        let scale: f64 = water
            .wave
            .components
            .iter()
            .map(|c| c.amplitude_m.abs())
            .sum();
        assert!(scale > 0.0);
        let mut z = Vec::new();
        for t in [0.0, 0.37, 4.2, 9.99, 61.3, 123.456, 299.99] {
            water.elevations_m(t, &mut z);
            assert_eq!(z.len(), water.x_m().len());
            for (&x, &zj) in water.x_m().iter().zip(&z) {
                let exact = water.wave.elevation_m(x, t);
                assert!(
                    (zj - exact).abs() <= 1e-12 * scale,
                    "t = {t}, x = {x}: {zj} vs {exact}"
                );
            }
        }
    }

    /// ch4-irregular-pm's sea: Pierson–Moskowitz at 3 m/s, 200 components in 1.5–4 rad/s.
    fn pm_sea() -> WaveField {
        let band = Band {
            omega_min_rad_s: 1.5,
            omega_max_rad_s: 4.0,
            components: 200,
        };
        let spectrum = Spectrum::PiersonMoskowitzWind {
            wind_speed_m_s: 3.0,
        };
        WaveField::from_spectrum(&spectrum, band, 1.2, 9.81, 10.0, 1).unwrap()
    }

    #[test]
    fn the_phasor_table_gives_the_wave_fields_elevation() {
        let regular = WaveField::regular(0.1, 2.5, 1.2, 9.81, 10.0).unwrap();
        check_table(&regular);
        let irregular = pm_sea();
        let drawn = Water::new(&irregular, 0.6);
        assert!(
            drawn.wave.components.len() > 100,
            "{}",
            drawn.wave.components.len()
        );
        assert!(drawn.x_m().len() > 50, "{}", drawn.x_m().len());
        check_table(&irregular);
        // Still water: no component, a flat surface.
        let still = Water::new(&WaveField::still(1.2, 9.81), 0.6);
        let mut z = vec![1.0];
        still.elevations_m(3.0, &mut z);
        assert!(z.len() == still.x_m().len() && z.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn the_water_message_is_serde_jsons_bytes() {
        let regular = WaveField::regular(0.1, 2.5, 1.2, 9.81, 10.0).unwrap();
        let irregular = pm_sea();
        for wave in [regular, irregular, WaveField::still(1.2, 9.81)] {
            let mut water = Water::new(&wave, 0.6);
            assert!(water.json.is_some());
            for t in [0.0, 0.04, 3.0, 9.99, 12.34, 299.96] {
                let stamp = Stamp::from_ns(crate::record::time_ns(t));
                let mut ours = Vec::new();
                water.write_update(&mut ours, t, stamp);
                let reference = serde_json::to_string(&water.update(t, stamp)).unwrap();
                assert_eq!(String::from_utf8(ours).unwrap(), reference, "t = {t}");
            }
        }
    }
}
