//! The mechanism's visual meshes (`assets/meshes/*.obj`, referenced by `urdf/wec.urdf`):
//! generated here from the geometry of MODEL.md §1 and the URDF (pitch radii, rack pitch
//! lines, joint origins: [`Geometry`]), written as Wavefront OBJ, and read back by the
//! renderer. The committed files are built into the binary ([`EMBEDDED`]): the built-in
//! URDF names them `builtin:meshes/NAME.obj`.
//!
//! Every mesh is in its link's frame (metres). Gears turn about +y: a gear's profile lies
//! in the x–z plane, teeth of module 5 mm with a straight-flank profile (addendum m,
//! dedendum 1.25 m), the first tooth centred on +x. Faces are grouped by material
//! (`usemtl`): `base` takes the link's colour, `marker` a light tint of it or a colour
//! of the renderer's (one flywheel spoke, the brake's ribs, the drive gears' holes: what
//! makes rotation readable), `dark` a dark tint.
//!
//! Regenerate the committed files with `wec meshes --out assets/meshes` (a hidden
//! command); a test checks the committed files equal what this module makes.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use twin::mechanism::{Mechanism, MechanismError};

/// Gear module (m): the teeth count of a gear is its pitch diameter over the module.
pub const MODULE_M: f64 = 0.005;
/// Hemisphere radius (m).
pub const BUOY_RADIUS_M: f64 = 0.6;
/// Number of spokes of the flywheel (one carries the `marker` material).
pub const FLYWHEEL_SPOKES: usize = 6;
/// Outer radius of the flywheel rim (m).
pub const FLYWHEEL_RADIUS_M: f64 = 0.15;

/// The numbers the meshes take from the mechanism description (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Pinion pitch radius (20 teeth in the URDF).
    pub pinion_radius_m: f64,
    /// Drive gear pitch radius (32 teeth).
    pub drive_gear_radius_m: f64,
    /// Driven gear pitch radius (8 teeth).
    pub driven_gear_radius_m: f64,
    /// Distance of the rack's pitch lines from the shaft axis.
    pub rack_pitch_line_m: f64,
    /// Rack teeth span in the buoy frame (lower, upper z).
    pub rack_span_m: (f64, f64),
    /// Height of the tilt pivot above the still water (the buoy's sphere centre at rest
    /// for the URDF's 78 kg buoy): the frame is laid out in heights above the water at
    /// that rest and shifted down by this into the frame's own coordinates.
    pub pivot_z_m: f64,
    /// |x| of the pinions' axes in the tilt frame.
    pub pinion_x_m: f64,
    /// Height of the pinions' axes above the pivot.
    pub pinion_z_m: f64,
    /// y of the up-stroke drive gear along its input shaft (from the pinions).
    pub drive_gear_y_m: f64,
    /// y of the down-stroke drive gear (in its own plane, so the two pass each other).
    pub drive_gear_down_y_m: f64,
    /// Faces (y from, to in the link frame) of the pinions, the drive gears and the
    /// driven gear: their `pitch_circle` collision cylinders' extents along the axis.
    pub pinion_face_m: (f64, f64),
    /// Face of the drive gears.
    pub drive_gear_face_m: (f64, f64),
    /// Face of the driven gear (output shaft).
    pub driven_gear_face_m: (f64, f64),
    /// Height of the output shaft's axis above the pivot.
    pub output_z_m: f64,
}

impl Geometry {
    /// The geometry of a mechanism (from its accessors: pitch radii, rack, joint origins).
    pub fn of(m: &Mechanism) -> Result<Self, MechanismError> {
        let [pinion, _] = m.pinion_offsets_m()?;
        Ok(Self {
            pinion_radius_m: m.pinion_radius_m()?,
            drive_gear_radius_m: m.drive_gear_radius_m()?,
            driven_gear_radius_m: m.driven_gear_radius_m()?,
            rack_pitch_line_m: m.rack_pitch_line_m()?,
            rack_span_m: m.rack_span_m()?,
            pivot_z_m: m.pivot_height_m()?,
            pinion_x_m: pinion.x.abs(),
            pinion_z_m: pinion.z,
            drive_gear_y_m: m.joint_origin_m("drive_gear_up_joint")?.y,
            drive_gear_down_y_m: m.joint_origin_m("drive_gear_down_joint")?.y,
            pinion_face_m: face_m(m, "pinion_up")?,
            drive_gear_face_m: face_m(m, "drive_gear_up")?,
            driven_gear_face_m: face_m(m, "output_shaft")?,
            output_z_m: m.joint_origin_m("output_joint")?.z,
        })
    }

    /// The geometry of the built-in mechanism (`builtin:urdf/wec.urdf`).
    pub fn builtin() -> Result<Self, MechanismError> {
        Self::of(&Mechanism::load(&twin::mechanism::default_urdf())?)
    }
}

/// The face of the gear on `link` (y from, to in the link frame): its `pitch_circle`
/// collision cylinder, turned onto the y axis, over its length.
fn face_m(m: &Mechanism, link: &str) -> Result<(f64, f64), MechanismError> {
    // The radius's checks name what is missing or wrong.
    m.pitch_radius_m(link)?;
    let c = m.link(link).and_then(|l| {
        l.collisions
            .iter()
            .find(|c| c.name == twin::mechanism::PITCH_CIRCLE)
    });
    match c.map(|c| (c, &c.shape)) {
        Some((c, twin::mechanism::VisualShape::Cylinder { length_m, .. }))
            if *length_m > 0.0 && length_m.is_finite() =>
        {
            let centre = c.link_from_collision.translation.vector.y;
            Ok((centre - 0.5 * length_m, centre + 0.5 * length_m))
        }
        _ => Err(MechanismError::Element {
            path: m.source.clone(),
            element: format!("link {link}"),
            message: format!(
                "collision {} must be a cylinder of positive length (the gear's face \
                 width)",
                twin::mechanism::PITCH_CIRCLE
            ),
        }),
    }
}

/// Material group of a face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tint {
    /// The link's colour.
    Base,
    /// A light tint of it.
    Marker,
    /// A dark tint of it.
    Dark,
}

impl Tint {
    /// The OBJ material name.
    pub fn name(self) -> &'static str {
        match self {
            Tint::Base => "base",
            Tint::Marker => "marker",
            Tint::Dark => "dark",
        }
    }

    fn from_name(s: &str) -> Tint {
        match s {
            "marker" => Tint::Marker,
            "dark" => Tint::Dark,
            _ => Tint::Base,
        }
    }
}

/// A triangle mesh with per-vertex normals and a material per triangle.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions (m, link frame).
    pub positions: Vec<[f32; 3]>,
    /// Unit normals, one per vertex.
    pub normals: Vec<[f32; 3]>,
    /// Triangles (counter-clockwise seen from outside) with their material.
    pub triangles: Vec<([u32; 3], Tint)>,
}

type V3 = [f64; 3];

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn mul(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: V3) -> V3 {
    let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    if l > 0.0 {
        mul(a, 1.0 / l)
    } else {
        [0.0, 0.0, 1.0]
    }
}
fn f32v(a: V3) -> [f32; 3] {
    [a[0] as f32, a[1] as f32, a[2] as f32]
}

/// Builds meshes from primitives.
#[derive(Debug, Clone)]
struct Builder {
    mesh: Mesh,
    tint: Tint,
}

impl Builder {
    fn new() -> Self {
        Self {
            mesh: Mesh::default(),
            tint: Tint::Base,
        }
    }

    fn vertex(&mut self, p: V3, n: V3) -> u32 {
        self.mesh.positions.push(f32v(p));
        self.mesh.normals.push(f32v(norm(n)));
        (self.mesh.positions.len() - 1) as u32
    }

    fn tri(&mut self, a: u32, b: u32, c: u32) {
        self.mesh.triangles.push(([a, b, c], self.tint));
    }

    /// A flat quad a-b-c-d (counter-clockwise seen from outside).
    fn quad(&mut self, a: V3, b: V3, c: V3, d: V3) {
        let n = cross(sub(b, a), sub(c, a));
        let i = [
            self.vertex(a, n),
            self.vertex(b, n),
            self.vertex(c, n),
            self.vertex(d, n),
        ];
        self.tri(i[0], i[1], i[2]);
        self.tri(i[0], i[2], i[3]);
    }

    /// A box with its centre, three orthogonal unit axes and half extents along them.
    fn oriented_box(&mut self, c: V3, axes: [V3; 3], half: V3) {
        let [u, v, w] = [
            mul(axes[0], half[0]),
            mul(axes[1], half[1]),
            mul(axes[2], half[2]),
        ];
        let p = |su: f64, sv: f64, sw: f64| add(add(add(c, mul(u, su)), mul(v, sv)), mul(w, sw));
        // +u, -u, +v, -v, +w, -w faces; right-handed axes give outward windings.
        self.quad(
            p(1., -1., -1.),
            p(1., 1., -1.),
            p(1., 1., 1.),
            p(1., -1., 1.),
        );
        self.quad(
            p(-1., -1., -1.),
            p(-1., -1., 1.),
            p(-1., 1., 1.),
            p(-1., 1., -1.),
        );
        self.quad(
            p(-1., 1., -1.),
            p(-1., 1., 1.),
            p(1., 1., 1.),
            p(1., 1., -1.),
        );
        self.quad(
            p(-1., -1., -1.),
            p(1., -1., -1.),
            p(1., -1., 1.),
            p(-1., -1., 1.),
        );
        self.quad(
            p(-1., -1., 1.),
            p(1., -1., 1.),
            p(1., 1., 1.),
            p(-1., 1., 1.),
        );
        self.quad(
            p(-1., -1., -1.),
            p(-1., 1., -1.),
            p(1., 1., -1.),
            p(1., -1., -1.),
        );
    }

    /// An axis-aligned box from its corners.
    fn aabb(&mut self, min: V3, max: V3) {
        let c = mul(add(min, max), 0.5);
        let h = mul(sub(max, min), 0.5);
        self.oriented_box(c, [[1., 0., 0.], [0., 1., 0.], [0., 0., 1.]], h);
    }

    /// A closed cylinder from `a` to `b`.
    fn cylinder(&mut self, a: V3, b: V3, radius: f64, segments: usize) {
        let axis = norm(sub(b, a));
        let helper = if axis[0].abs() < 0.9 {
            [1., 0., 0.]
        } else {
            [0., 1., 0.]
        };
        let e1 = norm(cross(axis, helper));
        let e2 = cross(axis, e1);
        let ring = |k: usize| {
            let t = 2.0 * PI * k as f64 / segments as f64;
            add(mul(e1, t.cos()), mul(e2, t.sin()))
        };
        for k in 0..segments {
            let (r0, r1) = (ring(k), ring(k + 1));
            let i = [
                self.vertex(add(a, mul(r0, radius)), r0),
                self.vertex(add(a, mul(r1, radius)), r1),
                self.vertex(add(b, mul(r1, radius)), r1),
                self.vertex(add(b, mul(r0, radius)), r0),
            ];
            self.tri(i[0], i[1], i[2]);
            self.tri(i[0], i[2], i[3]);
        }
        for (centre, n, flip) in [(a, mul(axis, -1.0), true), (b, axis, false)] {
            let c = self.vertex(centre, n);
            let first = self.mesh.positions.len() as u32;
            for k in 0..segments {
                self.vertex(add(centre, mul(ring(k), radius)), n);
            }
            for k in 0..segments as u32 {
                let (i, j) = (first + k, first + (k + 1) % segments as u32);
                if flip {
                    self.tri(c, j, i);
                } else {
                    self.tri(c, i, j);
                }
            }
        }
    }

    /// A closed star-shaped profile in the x–z plane (points as (radius, angle) around
    /// `centre`, angle increasing), extruded along y from `y0` to `y1`.
    fn extrude_y(&mut self, centre: V3, profile: &[(f64, f64)], y0: f64, y1: f64) {
        let pt = |(r, a): (f64, f64), y: f64| [centre[0] + r * a.cos(), y, centre[2] + r * a.sin()];
        let n = profile.len();
        for k in 0..n {
            let (p, q) = (profile[k], profile[(k + 1) % n]);
            // Outward for a counter-clockwise profile in (x, z) seen from −y.
            self.quad(pt(p, y0), pt(q, y0), pt(q, y1), pt(p, y1));
        }
        for (y, ny) in [(y0, -1.0), (y1, 1.0)] {
            let nrm = [0.0, ny, 0.0];
            let c = self.vertex([centre[0], y, centre[2]], nrm);
            let first = self.mesh.positions.len() as u32;
            for &p in profile {
                self.vertex(pt(p, y), nrm);
            }
            for k in 0..n as u32 {
                let (i, j) = (first + k, first + (k + 1) % n as u32);
                if ny < 0.0 {
                    self.tri(c, i, j);
                } else {
                    self.tri(c, j, i);
                }
            }
        }
    }

    /// A spur gear about +y: pitch radius, module, face from `y0` to `y1`, teeth centred
    /// at angles k·2π/N from +x (angle measured from +x towards +z).
    fn gear(&mut self, centre: V3, pitch_radius: f64, y0: f64, y1: f64) {
        let teeth = (2.0 * pitch_radius / MODULE_M).round() as usize;
        let ra = pitch_radius + MODULE_M;
        let rf = pitch_radius - 1.25 * MODULE_M;
        let pitch = 2.0 * PI / teeth as f64;
        let mut profile = Vec::with_capacity(teeth * 6);
        for k in 0..teeth {
            let c = k as f64 * pitch;
            // Half-angles of the tooth at the root, the pitch circle and the tip.
            let (h_root, h_tip) = (0.30 * pitch, 0.14 * pitch);
            let h_mid = 0.25 * pitch;
            profile.push((rf, c - 0.5 * pitch));
            profile.push((rf, c - h_root));
            profile.push((pitch_radius, c - h_mid));
            profile.push((ra, c - h_tip));
            profile.push((ra, c + h_tip));
            profile.push((pitch_radius, c + h_mid));
            profile.push((rf, c + h_root));
        }
        self.extrude_y(centre, &profile, y0, y1);
    }

    fn finish(self) -> Mesh {
        self.mesh
    }
}

/// Hemisphere (curved side down, flat deck at z = 0) and thrust shaft, around the
/// sphere centre; the rack's span has no round shaft (the rack is the shaft there).
pub fn buoy(g: &Geometry) -> Mesh {
    let mut b = Builder::new();
    let a = BUOY_RADIUS_M;
    let (rings, segs) = (16usize, 48usize);
    // Latitude from the deck edge (0) to the bottom pole (π/2).
    let point = |i: usize, k: usize| {
        let lat = 0.5 * PI * i as f64 / rings as f64;
        let lon = 2.0 * PI * k as f64 / segs as f64;
        let n = [lat.cos() * lon.cos(), lat.cos() * lon.sin(), -lat.sin()];
        (mul(n, a), n)
    };
    let mut idx = vec![vec![0u32; segs + 1]; rings + 1];
    for (i, row) in idx.iter_mut().enumerate() {
        for (k, slot) in row.iter_mut().enumerate() {
            let (p, n) = point(i, k);
            *slot = b.vertex(p, n);
        }
    }
    for i in 0..rings {
        for k in 0..segs {
            let (p00, p01) = (idx[i][k], idx[i][k + 1]);
            let (p10, p11) = (idx[i + 1][k], idx[i + 1][k + 1]);
            b.tri(p00, p10, p11);
            b.tri(p00, p11, p01);
        }
    }
    // Deck.
    let c = b.vertex([0., 0., 0.], [0., 0., 1.]);
    let first = b.mesh.positions.len() as u32;
    for k in 0..segs {
        let lon = 2.0 * PI * k as f64 / segs as f64;
        b.vertex([a * lon.cos(), a * lon.sin(), 0.0], [0., 0., 1.]);
    }
    for k in 0..segs as u32 {
        b.tri(c, first + k, first + (k + 1) % segs as u32);
    }
    // Deck fittings: a flange at the shaft foot, the thrust shaft below and above the
    // rack, a stop collar at its top.
    b.tint = Tint::Dark;
    b.cylinder([0., 0., -0.01], [0., 0., 0.04], 0.07, 24);
    b.tint = Tint::Base;
    b.cylinder([0., 0., 0.04], [0., 0., g.rack_span_m.0], 0.02, 16);
    // The collar clears the frame's upper guide (up to 1.92 m above the water, the
    // sphere centre 0.383 m above it) at rest.
    b.cylinder([0., 0., g.rack_span_m.1], [0., 0., 1.56], 0.02, 16);
    b.tint = Tint::Dark;
    b.cylinder([0., 0., 1.56], [0., 0., 1.59], 0.035, 16);
    b.finish()
}

/// The double-sided rack on the shaft: a thin core with teeth towards ±x, pitch lines
/// ±8 mm off the axis, tooth centres at z = 0.4 + (k + ½)·π·m.
pub fn rack(g: &Geometry) -> Mesh {
    let mut b = Builder::new();
    let (z0, z1) = g.rack_span_m;
    let root = g.rack_pitch_line_m - 1.25 * MODULE_M;
    let tip = g.rack_pitch_line_m + MODULE_M;
    let half_y = 0.012;
    b.aabb([-root, -half_y, z0], [root, half_y, z1]);
    // Backing plates in y beside the teeth stiffen the thin core visually.
    b.tint = Tint::Dark;
    b.aabb([-root, -half_y - 0.004, z0], [root, -half_y, z1]);
    b.aabb([-root, half_y, z0], [root, half_y + 0.004, z1]);
    b.tint = Tint::Base;
    let p = PI * MODULE_M;
    let n = ((z1 - z0) / p).floor() as usize;
    for k in 0..n {
        let zc = z0 + (k as f64 + 0.5) * p;
        // Tooth half-widths at the root and the tip.
        let (hr, ht) = (0.30 * p, 0.14 * p);
        for s in [1.0, -1.0] {
            let (xr, xt) = (s * root, s * tip);
            // Trapezoidal prism: root edge on the core face, tip edge outward.
            let pts = [[xr, zc - hr], [xt, zc - ht], [xt, zc + ht], [xr, zc + hr]];
            let prof: Vec<V3> = pts.iter().map(|q| [q[0], 0.0, q[1]]).collect();
            let ordered: Vec<V3> = if s > 0.0 {
                prof
            } else {
                prof.into_iter().rev().collect()
            };
            // Side walls (outward for a counter-clockwise profile in (x, z)).
            for i in 0..4 {
                let (a, c) = (ordered[i], ordered[(i + 1) % 4]);
                b.quad(
                    [a[0], -half_y, a[2]],
                    [c[0], -half_y, c[2]],
                    [c[0], half_y, c[2]],
                    [a[0], half_y, a[2]],
                );
            }
            let at = |q: V3, y: f64| [q[0], y, q[2]];
            b.quad(
                at(ordered[0], -half_y),
                at(ordered[3], -half_y),
                at(ordered[2], -half_y),
                at(ordered[1], -half_y),
            );
            b.quad(
                at(ordered[0], half_y),
                at(ordered[1], half_y),
                at(ordered[2], half_y),
                at(ordered[3], half_y),
            );
        }
    }
    b.finish()
}

/// Pinion (20 teeth) with its input shaft along +y to past the drive gear.
pub fn pinion(g: &Geometry) -> Mesh {
    let mut b = Builder::new();
    b.gear(
        [0., 0., 0.],
        g.pinion_radius_m,
        g.pinion_face_m.0,
        g.pinion_face_m.1,
    );
    b.tint = Tint::Dark;
    // One mesh for both pinions: the shaft reaches past the farther drive gear.
    b.cylinder(
        [0., -0.03, 0.],
        [0., g.drive_gear_y_m.max(g.drive_gear_down_y_m) + 0.025, 0.],
        0.01,
        16,
    );
    b.finish()
}

/// Drive gear (32 teeth) with the one-way clutch's housing as its hub.
pub fn drive_gear(g: &Geometry) -> Mesh {
    let mut b = Builder::new();
    let (y0, y1) = g.drive_gear_face_m;
    b.gear([0., 0., 0.], g.drive_gear_radius_m, y0, y1);
    b.tint = Tint::Dark;
    // The clutch housing, 3 mm proud of the gear's faces (not as far as the other gear's
    // plane).
    b.cylinder([0., y0 - 0.003, 0.], [0., y1 + 0.003, 0.], 0.03, 24);
    // Lightening holes show the gear's rotation.
    b.tint = Tint::Marker;
    for k in 0..4 {
        let a = PI * 0.5 * k as f64 + PI / 4.0;
        let c = [0.052 * a.cos(), 0.0, 0.052 * a.sin()];
        b.cylinder(
            add(c, [0., y0 - 0.0005, 0.]),
            add(c, [0., y1 + 0.0005, 0.]),
            0.011,
            12,
        );
    }
    b.finish()
}

/// Output shaft along y (from −0.03 to 0.44, past the brake) with the driven gear
/// (8 teeth) at y = 0.
pub fn output_shaft(g: &Geometry) -> Mesh {
    let mut b = Builder::new();
    b.gear(
        [0., 0., 0.],
        g.driven_gear_radius_m,
        g.driven_gear_face_m.0,
        g.driven_gear_face_m.1,
    );
    b.tint = Tint::Dark;
    b.cylinder([0., -0.03, 0.], [0., 0.44, 0.], 0.012, 16);
    b.finish()
}

/// Flywheel: rim, hub and spokes; one spoke is `marker` so its angle can be read.
pub fn flywheel() -> Mesh {
    let mut b = Builder::new();
    let (ro, ri) = (FLYWHEEL_RADIUS_M, 0.125);
    let half_y = 0.016;
    // Rim as an annulus: outer and inner walls, two faces.
    let segs = 64usize;
    let ring = |r: f64, k: usize, y: f64| {
        let a = 2.0 * PI * k as f64 / segs as f64;
        [r * a.cos(), y, r * a.sin()]
    };
    for k in 0..segs {
        let a0 = 2.0 * PI * k as f64 / segs as f64;
        let a1 = 2.0 * PI * (k + 1) as f64 / segs as f64;
        let (n0, n1) = ([a0.cos(), 0., a0.sin()], [a1.cos(), 0., a1.sin()]);
        let o = [
            b.vertex(ring(ro, k, -half_y), n0),
            b.vertex(ring(ro, k + 1, -half_y), n1),
            b.vertex(ring(ro, k + 1, half_y), n1),
            b.vertex(ring(ro, k, half_y), n0),
        ];
        // Outer wall faces outward: (x, z) counter-clockwise seen from −y.
        b.tri(o[0], o[2], o[1]);
        b.tri(o[0], o[3], o[2]);
        let i = [
            b.vertex(ring(ri, k, -half_y), mul(n0, -1.0)),
            b.vertex(ring(ri, k + 1, -half_y), mul(n1, -1.0)),
            b.vertex(ring(ri, k + 1, half_y), mul(n1, -1.0)),
            b.vertex(ring(ri, k, half_y), mul(n0, -1.0)),
        ];
        b.tri(i[0], i[1], i[2]);
        b.tri(i[0], i[2], i[3]);
        for (y, ny) in [(-half_y, -1.0), (half_y, 1.0)] {
            b.quad_oriented(
                [
                    ring(ri, k, y),
                    ring(ro, k, y),
                    ring(ro, k + 1, y),
                    ring(ri, k + 1, y),
                ],
                [0., ny, 0.],
            );
        }
    }
    b.cylinder([0., -0.022, 0.], [0., 0.022, 0.], 0.035, 24);
    for s in 0..FLYWHEEL_SPOKES {
        let a = 2.0 * PI * s as f64 / FLYWHEEL_SPOKES as f64;
        let u = [a.cos(), 0., a.sin()];
        let w = [-a.sin(), 0., a.cos()];
        let mid = 0.5 * (0.03 + ri + 0.005);
        let half_len = 0.5 * (ri + 0.005 - 0.03);
        b.tint = if s == 0 { Tint::Marker } else { Tint::Base };
        b.oriented_box(mul(u, mid), [u, [0., 1., 0.], w], [half_len, 0.009, 0.012]);
    }
    b.finish()
}

impl Builder {
    /// A flat quad whose winding is chosen to face `n`.
    fn quad_oriented(&mut self, q: [V3; 4], n: V3) {
        let f = cross(sub(q[1], q[0]), sub(q[2], q[0]));
        let d = f[0] * n[0] + f[1] * n[1] + f[2] * n[2];
        if d >= 0.0 {
            self.quad(q[0], q[1], q[2], q[3]);
        } else {
            self.quad(q[0], q[3], q[2], q[1]);
        }
    }
}

/// Brake rotor: a disk with a hub and four `marker` ribs. (The stationary caliper is on
/// the tilt frame, since the rotor link turns.)
pub fn brake() -> Mesh {
    let mut b = Builder::new();
    b.cylinder([0., -0.006, 0.], [0., 0.006, 0.], 0.09, 48);
    b.tint = Tint::Dark;
    b.cylinder([0., -0.02, 0.], [0., 0.02, 0.], 0.03, 24);
    b.tint = Tint::Marker;
    for k in 0..4 {
        let a = 0.5 * PI * k as f64;
        let u = [a.cos(), 0., a.sin()];
        let w = [-a.sin(), 0., a.cos()];
        b.oriented_box(mul(u, 0.06), [u, [0., 1., 0.], w], [0.025, 0.0085, 0.006]);
    }
    b.finish()
}

/// The tilting frame in its own frame (origin on the tilt axis at the buoy's sphere
/// centre at rest, the shaft axis along z): the gearbox plate with a hole for the rack,
/// four posts, top beams and the upper shaft guide, bearing pedestals of the input and
/// output shafts, and the brake's caliper. Laid out in heights above the water at the
/// URDF's rest ([`Geometry::pivot_z_m`]) and shifted down by the pivot's height.
pub fn tilt_frame(g: &Geometry) -> Mesh {
    let mut b = Builder::new();
    let (x0, x1, y0, y1) = (-0.26, 0.26, -0.12, 0.62);
    let (zp0, zp1) = (1.06, 1.08);
    // Plate around a 60 mm square hole for the rack.
    let h = 0.03;
    b.aabb([x0, y0, zp0], [x1, -h, zp1]);
    b.aabb([x0, h, zp0], [x1, y1, zp1]);
    b.aabb([x0, -h, zp0], [-h, h, zp1]);
    b.aabb([h, -h, zp0], [x1, h, zp1]);
    // Posts and top beams.
    let top = 1.92;
    for (x, y) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
        b.aabb([x - 0.015, y - 0.015, zp1], [x + 0.015, y + 0.015, top]);
    }
    for y in [y0, y1] {
        b.aabb([x0, y - 0.015, top - 0.03], [x1, y + 0.015, top]);
    }
    for x in [x0, x1] {
        b.aabb([x - 0.015, y0, top - 0.03], [x + 0.015, y1, top]);
    }
    // Upper guide: a cross beam and a square bushing around the shaft.
    b.aabb([x0, -0.02, top - 0.03], [-0.045, 0.02, top]);
    b.aabb([0.045, -0.02, top - 0.03], [x1, 0.02, top]);
    let (gz0, gz1) = (1.78, top);
    b.tint = Tint::Dark;
    b.aabb([-0.045, -0.045, gz0], [-0.025, 0.045, gz1]);
    b.aabb([0.025, -0.045, gz0], [0.045, 0.045, gz1]);
    b.aabb([-0.025, -0.045, gz0], [0.025, -0.025, gz1]);
    b.aabb([-0.025, 0.025, gz0], [0.025, 0.045, gz1]);
    // Lower guide rollers beside the rack at the plate.
    b.aabb([-0.045, -0.03, zp1], [-0.03, 0.03, zp1 + 0.05]);
    b.aabb([0.03, -0.03, zp1], [0.045, 0.03, zp1 + 0.05]);
    b.tint = Tint::Base;
    // Bearing pedestals of the input shafts halfway between pinion and drive gear.
    let zi = g.pinion_z_m + g.pivot_z_m;
    let yi = 0.5 * g.drive_gear_y_m.min(g.drive_gear_down_y_m);
    for x in [g.pinion_x_m, -g.pinion_x_m] {
        b.aabb([x - 0.018, yi - 0.01, zp1], [x + 0.018, yi + 0.01, zi]);
        b.tint = Tint::Dark;
        b.cylinder([x, yi - 0.012, zi], [x, yi + 0.012, zi], 0.02, 16);
        b.tint = Tint::Base;
    }
    // Output shaft pedestals (y = 0.22 and 0.56), at the shaft's height.
    let zo = g.output_z_m + g.pivot_z_m;
    for y in [0.22, 0.56] {
        b.aabb([-0.02, y - 0.012, zp1], [0.02, y + 0.012, zo]);
        b.tint = Tint::Dark;
        b.cylinder([0., y - 0.014, zo], [0., y + 0.014, zo], 0.022, 16);
        b.tint = Tint::Base;
    }
    // Brake caliper: a block over the rotor's rim at y = 0.50, on a pedestal.
    b.tint = Tint::Dark;
    b.aabb([-0.035, 0.485, zo + 0.06], [0.035, 0.515, zo + 0.11]);
    b.tint = Tint::Base;
    b.aabb([0.035, 0.48, zp1], [0.06, 0.52, zo + 0.11]);
    b.aabb([-0.035, 0.48, zo + 0.10], [0.035, 0.52, zo + 0.115]);
    let mut mesh = b.finish();
    for p in &mut mesh.positions {
        p[2] -= g.pivot_z_m as f32;
    }
    mesh
}

/// Every mesh of a geometry, by its file name in `assets/meshes/`.
/// A closed cylinder of radius 1 from z = 0 to z = 1: the renderer scales and orients
/// it per frame (the control stiffness mechanism's barrels and rods).
pub fn unit_cylinder() -> Mesh {
    let mut b = Builder::new();
    b.cylinder([0., 0., 0.], [0., 0., 1.], 1.0, 20);
    b.finish()
}

/// A flat ring between radii `r_in` and `r_out` in the x–z plane on both faces
/// y = ±`half_y` (a band of oil seen through the flywheel's rim faces).
pub fn ring_band(r_in: f64, r_out: f64, half_y: f64) -> Mesh {
    let mut b = Builder::new();
    let segs = 64usize;
    let ring = |r: f64, k: usize, y: f64| {
        let a = 2.0 * PI * k as f64 / segs as f64;
        [r * a.cos(), y, r * a.sin()]
    };
    for k in 0..segs {
        for (y, ny) in [(-half_y, -1.0), (half_y, 1.0)] {
            b.quad_oriented(
                [
                    ring(r_in, k, y),
                    ring(r_out, k, y),
                    ring(r_out, k + 1, y),
                    ring(r_in, k + 1, y),
                ],
                [0., ny, 0.],
            );
        }
    }
    b.finish()
}

pub fn all(g: &Geometry) -> Vec<(&'static str, Mesh)> {
    vec![
        ("tilt_frame.obj", tilt_frame(g)),
        ("buoy.obj", buoy(g)),
        ("rack.obj", rack(g)),
        ("pinion.obj", pinion(g)),
        ("drive_gear.obj", drive_gear(g)),
        ("output_shaft.obj", output_shaft(g)),
        ("flywheel.obj", flywheel()),
        ("brake.obj", brake()),
    ]
}

/// The committed meshes (`assets/meshes/*.obj`), built into the binary: (file name, OBJ
/// text).
pub static EMBEDDED: [(&str, &str); 8] = [
    (
        "tilt_frame.obj",
        include_str!("../../assets/meshes/tilt_frame.obj"),
    ),
    ("buoy.obj", include_str!("../../assets/meshes/buoy.obj")),
    ("rack.obj", include_str!("../../assets/meshes/rack.obj")),
    ("pinion.obj", include_str!("../../assets/meshes/pinion.obj")),
    (
        "drive_gear.obj",
        include_str!("../../assets/meshes/drive_gear.obj"),
    ),
    (
        "output_shaft.obj",
        include_str!("../../assets/meshes/output_shaft.obj"),
    ),
    (
        "flywheel.obj",
        include_str!("../../assets/meshes/flywheel.obj"),
    ),
    ("brake.obj", include_str!("../../assets/meshes/brake.obj")),
];

/// The built-in mesh a path names (`builtin:meshes/NAME.obj`), if any.
pub fn embedded(path: &Path) -> Option<&'static str> {
    let name = twin::builtin::name_of(path)?;
    let file = name.strip_prefix("meshes/")?;
    EMBEDDED.iter().find(|(n, _)| *n == file).map(|(_, t)| *t)
}

/// The OBJ text of a mesh a URDF names: a built-in mesh ([`embedded`]) or a file.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    if twin::builtin::is_builtin(path) {
        return embedded(path).map(str::to_string).ok_or_else(|| {
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!(
                    "not a built-in mesh (built in: {})",
                    EMBEDDED
                        .iter()
                        .map(|(n, _)| format!("builtin:meshes/{n}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        });
    }
    std::fs::read_to_string(path)
}

/// OBJ text of a mesh (positions to 10 µm, normals to 1e-4).
pub fn to_obj(name: &str, mesh: &Mesh) -> String {
    let mut s = String::with_capacity(mesh.positions.len() * 60);
    let _ = writeln!(
        s,
        "# {name}: generated by headless/src/meshes.rs (wec meshes --out assets/meshes); \
         metres, link frame"
    );
    let _ = writeln!(s, "o {}", name.trim_end_matches(".obj"));
    for p in &mesh.positions {
        let _ = writeln!(s, "v {:.5} {:.5} {:.5}", p[0], p[1], p[2]);
    }
    for n in &mesh.normals {
        let _ = writeln!(s, "vn {:.4} {:.4} {:.4}", n[0], n[1], n[2]);
    }
    let mut current: Option<Tint> = None;
    for (t, tint) in &mesh.triangles {
        if current != Some(*tint) {
            let _ = writeln!(s, "usemtl {}", tint.name());
            current = Some(*tint);
        }
        let [a, b, c] = [t[0] + 1, t[1] + 1, t[2] + 1];
        let _ = writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}");
    }
    s
}

/// Writes every mesh of the built-in mechanism's geometry into `dir`; returns the paths
/// written.
pub fn write_all(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let g = Geometry::builtin().map_err(std::io::Error::other)?;
    std::fs::create_dir_all(dir)?;
    let mut out = Vec::new();
    for (name, mesh) in all(&g) {
        let path = dir.join(name);
        crate::outputs::write_atomic(&path, to_obj(name, &mesh).as_bytes())
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        out.push(path);
    }
    Ok(out)
}

/// Reads OBJ text: `v`, `vn`, triangular or polygonal `f` (fanned), `usemtl`. Faces
/// without normals get their face normal.
pub fn parse_obj(text: &str) -> Result<Mesh, String> {
    let mut pos: Vec<[f32; 3]> = Vec::new();
    let mut nrm: Vec<[f32; 3]> = Vec::new();
    let mut mesh = Mesh::default();
    let mut tint = Tint::Base;
    let num = |s: Option<&str>, line: usize| -> Result<f32, String> {
        s.and_then(|x| x.parse::<f32>().ok())
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("line {line}: expected a number"))
    };
    for (ln, raw) in text.lines().enumerate() {
        let line = ln + 1;
        let mut it = raw.split_whitespace();
        match it.next() {
            Some("v") => pos.push([
                num(it.next(), line)?,
                num(it.next(), line)?,
                num(it.next(), line)?,
            ]),
            Some("vn") => nrm.push([
                num(it.next(), line)?,
                num(it.next(), line)?,
                num(it.next(), line)?,
            ]),
            Some("usemtl") => tint = Tint::from_name(it.next().unwrap_or("base")),
            Some("f") => {
                let mut corner = Vec::new();
                for c in it {
                    let mut parts = c.split('/');
                    let vi = parts
                        .next()
                        .and_then(|x| x.parse::<i64>().ok())
                        .ok_or_else(|| format!("line {line}: bad face corner {c:?}"))?;
                    let ni = parts.nth(1).and_then(|x| x.parse::<i64>().ok());
                    let resolve = |i: i64, len: usize| -> Result<usize, String> {
                        let k = if i < 0 { len as i64 + i } else { i - 1 };
                        if k < 0 || k as usize >= len {
                            Err(format!("line {line}: index {i} out of range"))
                        } else {
                            Ok(k as usize)
                        }
                    };
                    let v = resolve(vi, pos.len())?;
                    let n = match ni {
                        Some(n) => Some(resolve(n, nrm.len())?),
                        None => None,
                    };
                    corner.push((v, n));
                }
                if corner.len() < 3 {
                    return Err(format!("line {line}: a face needs three corners"));
                }
                let p = |i: usize| {
                    let q = pos[corner[i].0];
                    [f64::from(q[0]), f64::from(q[1]), f64::from(q[2])]
                };
                let face_n = f32v(norm(cross(sub(p(1), p(0)), sub(p(2), p(0)))));
                let base = mesh.positions.len() as u32;
                for &(v, n) in &corner {
                    mesh.positions.push(pos[v]);
                    mesh.normals.push(n.map(|n| nrm[n]).unwrap_or(face_n));
                }
                for k in 1..corner.len() as u32 - 1 {
                    mesh.triangles.push(([base, base + k, base + k + 1], tint));
                }
            }
            _ => {}
        }
    }
    if mesh.triangles.is_empty() {
        return Err("no faces".into());
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn tooth_counts_follow_the_module() {
        let g = Geometry::builtin().unwrap();
        for (r, n) in [
            (g.pinion_radius_m, 20),
            (g.drive_gear_radius_m, 32),
            (g.driven_gear_radius_m, 8),
        ] {
            assert_eq!((2.0 * r / MODULE_M).round() as usize, n);
        }
    }

    #[test]
    fn obj_round_trips() {
        let m = pinion(&Geometry::builtin().unwrap());
        let back = parse_obj(&to_obj("pinion.obj", &m)).unwrap();
        assert_eq!(back.triangles.len(), m.triangles.len());
        assert_eq!(
            back.triangles.iter().filter(|t| t.1 == Tint::Dark).count(),
            m.triangles.iter().filter(|t| t.1 == Tint::Dark).count()
        );
    }

    #[test]
    fn committed_meshes_equal_the_generator() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/meshes");
        let g = Geometry::builtin().unwrap();
        for (name, mesh) in all(&g) {
            let path = dir.join(name);
            let committed = std::fs::read_to_string(&path).unwrap_or_default();
            assert!(
                committed == to_obj(name, &mesh),
                "{} differs from the generator: run `cargo run -p wec -- meshes --out assets/meshes`",
                path.display()
            );
            // The built-in copy is the committed file.
            let builtin = PathBuf::from(format!("builtin:meshes/{name}"));
            assert!(read_text(&builtin).unwrap() == committed, "{name}");
        }
        assert_eq!(EMBEDDED.len(), all(&g).len());
        assert!(read_text(Path::new("builtin:meshes/none.obj")).is_err());
    }

    #[test]
    fn buoy_spans_the_hemisphere_and_shaft() {
        let m = buoy(&Geometry::builtin().unwrap());
        let zmin = m.positions.iter().map(|p| p[2]).fold(f32::MAX, f32::min);
        let zmax = m.positions.iter().map(|p| p[2]).fold(f32::MIN, f32::max);
        assert!((zmin + 0.6).abs() < 1e-4);
        assert!(zmax > 1.49);
    }
}
