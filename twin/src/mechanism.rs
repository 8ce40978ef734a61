//! The mechanism description: `urdf/wec.urdf` read with urdf-rs into checked links and
//! joints, with forward kinematics. Both models use it — the multibody model builds its
//! bodies from it, the lumped model derives link poses from its state through it.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

/// Links the twin expects in the URDF.
pub const LINKS: [&str; 10] = [
    "world",
    "tilt_frame",
    "buoy",
    "pinion_up",
    "pinion_down",
    "drive_gear_up",
    "drive_gear_down",
    "output_shaft",
    "flywheel",
    "brake_rotor",
];

/// Joints the twin expects, with their kind.
pub const JOINTS: [(&str, JointKind); 9] = [
    ("tilt", JointKind::Revolute),
    ("shaft", JointKind::Prismatic),
    ("pinion_up_joint", JointKind::Revolute),
    ("pinion_down_joint", JointKind::Revolute),
    ("drive_gear_up_joint", JointKind::Revolute),
    ("drive_gear_down_joint", JointKind::Revolute),
    ("output_joint", JointKind::Revolute),
    ("flywheel_joint", JointKind::Fixed),
    ("brake_joint", JointKind::Fixed),
];

/// Why a mechanism description cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum MechanismError {
    /// The file could not be read or parsed as URDF.
    #[error("{path}: not a readable URDF: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// An element is missing or wrong.
    #[error("{path}: {element}: {message}")]
    Element {
        /// The file.
        path: PathBuf,
        /// `link NAME` or `joint NAME`.
        element: String,
        /// What is wrong and what was expected.
        message: String,
    },
}

/// Result of this module.
pub type Result<T> = std::result::Result<T, MechanismError>;

/// Kind of a joint, as the twin uses it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rigid.
    Fixed,
    /// Rotation about the axis (URDF revolute or continuous).
    Revolute,
    /// Translation along the axis.
    Prismatic,
}

/// Shape of a visual.
#[derive(Debug, Clone, PartialEq)]
pub enum VisualShape {
    /// A mesh file (resolved path) with its scale.
    Mesh {
        /// Resolved path.
        path: PathBuf,
        /// Scale per axis.
        scale: [f64; 3],
    },
    /// A box of full extents.
    Box {
        /// Full size along x, y, z.
        size_m: [f64; 3],
    },
    /// A cylinder along the visual's z axis.
    Cylinder {
        /// Radius.
        radius_m: f64,
        /// Length.
        length_m: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius.
        radius_m: f64,
    },
}

/// One visual of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Visual {
    /// Pose of the visual in the link frame.
    pub link_from_visual: Isometry3<f64>,
    /// Shape.
    pub shape: VisualShape,
    /// Colour (linear RGBA in 0..1).
    pub rgba: [f64; 4],
}

/// One collision shape of a link. The twin reads the gears' pitch circles and the rack's
/// pitch lines from these (see [`PITCH_CIRCLE`], [`RACK_PITCH_LINES`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Collision {
    /// The element's `name` attribute (empty when it has none).
    pub name: String,
    /// Pose of the shape in the link frame.
    pub link_from_collision: Isometry3<f64>,
    /// Shape.
    pub shape: VisualShape,
}

/// Name of the collision cylinder whose radius is a gear's pitch radius (on the pinions,
/// the drive gears and the output shaft, whose gear is the driven gear).
pub const PITCH_CIRCLE: &str = "pitch_circle";

/// The HFW branch's links: its pinion (with its gear) on the rack, and the chamber.
pub const HFW_LINKS: [&str; 2] = ["hfw_pinion", "hfw_chamber"];
/// Their joints.
pub const HFW_JOINTS: [&str; 2] = ["hfw_pinion_joint", "hfw_chamber_joint"];
/// The collision cylinder of the HFW pinion's gear (the link's second gear).
pub const HFW_GEAR_PITCH_CIRCLE: &str = "gear_pitch_circle";
/// Name of the buoy's collision box whose x faces are the rack's pitch lines and whose z
/// extent is the rack's toothed span.
pub const RACK_PITCH_LINES: &str = "rack_pitch_lines";
/// Names of the tilt frame's collision boxes that are the shaft guide's two linear
/// bushings (lower, upper), centred on the shaft axis.
pub const GUIDE_BUSHINGS: [&str; 2] = ["guide_bushing_lower", "guide_bushing_upper"];

/// Where the loads across the shaft act, along the shaft axis (the tilt frame's z) from
/// the buoy's sphere centre at rest (the shaft joint's origin), m: what the guide's two
/// bushing reactions follow from ([`crate::pto::Guide`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuideGeometry {
    /// The two bushings (lower, upper), fixed on the frame.
    pub bushings_m: [f64; 2],
    /// The moving link's centre of mass from the sphere centre (the buoy link's
    /// inertial origin z; it moves with the shaft).
    pub centre_of_mass_m: f64,
    /// The pinions' contact with the rack (the pinion joints' z), fixed on the frame:
    /// where the separating forces act.
    pub pinion_contact_m: f64,
}

/// A rigid link.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Name.
    pub name: String,
    /// Mass.
    pub mass_kg: f64,
    /// Centre of mass in the link frame.
    pub com_m: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in link axes.
    pub inertia_kg_m2: Matrix3<f64>,
    /// Visuals.
    pub visuals: Vec<Visual>,
    /// Collision shapes.
    pub collisions: Vec<Collision>,
}

/// A joint between two links.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: JointKind,
    /// Parent link.
    pub parent: String,
    /// Child link.
    pub child: String,
    /// Pose of the joint frame (= the child frame at joint value 0) in the parent frame.
    pub parent_from_joint: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Position limits, when the URDF gives them (revolute, prismatic).
    pub limits: Option<(f64, f64)>,
}

impl Joint {
    /// Pose of the child link in the parent link at joint value `q` (rad or m).
    pub fn parent_from_child(&self, q: f64) -> Isometry3<f64> {
        let motion = match self.kind {
            JointKind::Fixed => Isometry3::identity(),
            JointKind::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
        };
        self.parent_from_joint * motion
    }
}

/// The checked mechanism.
#[derive(Debug, Clone, PartialEq)]
pub struct Mechanism {
    /// The file it was read from (a `builtin:` name for the built-in one).
    pub source: PathBuf,
    /// Links, in file order.
    pub links: Vec<Link>,
    /// Joints in tree order (every parent before its children).
    pub joints: Vec<Joint>,
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

/// The mechanism file built into the library, `builtin:urdf/wec.urdf` (the repository's
/// `urdf/wec.urdf`; see [`crate::builtin`]).
pub fn default_urdf() -> PathBuf {
    PathBuf::from(crate::builtin::URDF)
}

/// Builds the error of an element of the file at `path`.
fn element_error(path: &Path, element: String, message: String) -> MechanismError {
    MechanismError::Element {
        path: path.to_path_buf(),
        element,
        message,
    }
}

/// The inertia tensor of a link in link axes; checks mass and inertia (not for `world`).
fn inertia_of(l: &urdf_rs::Link, path: &Path) -> Result<(Isometry3<f64>, Matrix3<f64>)> {
    let i = &l.inertial.inertia;
    let local = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let frame = pose(&l.inertial.origin);
    let rot = frame.rotation.to_rotation_matrix();
    let inertia = rot.matrix() * local * rot.matrix().transpose();
    let mass = l.inertial.mass.value;
    if l.name == "world" {
        return Ok((frame, inertia));
    }
    let err = |message: String| element_error(path, format!("link {}", l.name), message);
    if !(mass > 0.0 && mass.is_finite()) {
        return Err(err(format!("mass must be positive, found {mass} kg")));
    }
    let eig = inertia.symmetric_eigenvalues();
    let (e0, e1, e2) = (eig[0], eig[1], eig[2]);
    let triangle = e0 + e1 >= e2 * (1.0 - 1e-9)
        && e1 + e2 >= e0 * (1.0 - 1e-9)
        && e0 + e2 >= e1 * (1.0 - 1e-9);
    let positive = e0 > 0.0 && e1 > 0.0 && e2 > 0.0;
    if !(positive && triangle) {
        return Err(err(format!(
            "inertia must be positive definite (and satisfy the triangle \
             inequality), principal moments {e0:e}, {e1:e}, {e2:e} kg·m²"
        )));
    }
    Ok((frame, inertia))
}

/// A URDF geometry as a shape; mesh file names are resolved against `base` (and a
/// `builtin:` result normalised, see [`crate::builtin::normalise`]).
fn shape_of(g: &urdf_rs::Geometry, base: &Path) -> VisualShape {
    match g {
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let joined = base.join(filename.trim_start_matches("file://"));
            VisualShape::Mesh {
                path: if crate::builtin::is_builtin(&joined) {
                    crate::builtin::normalise(&joined)
                } else {
                    joined
                },
                scale: scale.as_ref().map(|s| s.0).unwrap_or([1.0; 3]),
            }
        }
        urdf_rs::Geometry::Box { size } => VisualShape::Box { size_m: size.0 },
        urdf_rs::Geometry::Cylinder { radius, length }
        | urdf_rs::Geometry::Capsule { radius, length } => VisualShape::Cylinder {
            radius_m: *radius,
            length_m: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => VisualShape::Sphere { radius_m: *radius },
    }
}

/// The colour of a visual: its own material's, else the named material's of the robot,
/// else grey.
fn rgba_of(v: &urdf_rs::Visual, robot: &urdf_rs::Robot) -> [f64; 4] {
    v.material
        .as_ref()
        .and_then(|m| m.color.as_ref())
        .map(|c| c.rgba.0)
        .or_else(|| {
            let name = v.material.as_ref().map(|m| m.name.clone())?;
            robot
                .materials
                .iter()
                .find(|m| m.name == name)
                .and_then(|m| m.color.as_ref())
                .map(|c| c.rgba.0)
        })
        .unwrap_or([0.7, 0.7, 0.7, 1.0])
}

/// The checked links of a robot, in file order; every link of [`LINKS`] present.
fn links_of(robot: &urdf_rs::Robot, path: &Path) -> Result<Vec<Link>> {
    let base = path.parent().unwrap_or(Path::new("."));
    let mut links = Vec::new();
    for l in &robot.links {
        let (frame, inertia) = inertia_of(l, path)?;
        let visuals = l
            .visual
            .iter()
            .map(|v| Visual {
                link_from_visual: pose(&v.origin),
                shape: shape_of(&v.geometry, base),
                rgba: rgba_of(v, robot),
            })
            .collect();
        let collisions = l
            .collision
            .iter()
            .map(|c| Collision {
                name: c.name.clone().unwrap_or_default(),
                link_from_collision: pose(&c.origin),
                shape: shape_of(&c.geometry, base),
            })
            .collect();
        links.push(Link {
            name: l.name.clone(),
            mass_kg: l.inertial.mass.value,
            com_m: frame.translation.vector,
            inertia_kg_m2: inertia,
            visuals,
            collisions,
        });
    }
    for name in LINKS {
        if !links.iter().any(|l| l.name == name) {
            return Err(element_error(
                path,
                format!("link {name}"),
                format!(
                    "missing; the mechanism needs the links {}",
                    LINKS.join(", ")
                ),
            ));
        }
    }
    Ok(links)
}

/// One checked joint (its links must be among `links`).
fn joint_of(j: &urdf_rs::Joint, links: &[Link], path: &Path) -> Result<Joint> {
    let err = |message: String| element_error(path, format!("joint {}", j.name), message);
    let kind = match j.joint_type {
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        ref other => {
            return Err(err(format!(
                "type {other:?} is not supported (fixed, revolute, continuous, prismatic)"
            )))
        }
    };
    let a = Vector3::from(j.axis.xyz.0);
    if kind != JointKind::Fixed && !a.iter().all(|x| x.is_finite()) {
        return Err(err(format!(
            "axis is not finite ({} {} {}); expected a direction such as 0 1 0",
            a[0], a[1], a[2]
        )));
    }
    if kind != JointKind::Fixed && !(a.norm() > 1e-9 && a.norm().is_finite()) {
        return Err(err(
            "axis has zero length; expected a direction such as 0 1 0".into(),
        ));
    }
    let axis = Unit::new_normalize(if a.norm() > 1e-9 { a } else { Vector3::z() });
    let limits = match j.joint_type {
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic => {
            Some((j.limit.lower, j.limit.upper))
        }
        _ => None,
    };
    for l in [&j.parent.link, &j.child.link] {
        if !links.iter().any(|k| &k.name == l) {
            return Err(err(format!(
                "names link {l}, which the file does not define"
            )));
        }
    }
    Ok(Joint {
        name: j.name.clone(),
        kind,
        parent: j.parent.link.clone(),
        child: j.child.link.clone(),
        parent_from_joint: pose(&j.origin),
        axis,
        limits,
    })
}

/// Checks that every joint of [`JOINTS`] is there with its kind.
fn check_joints(joints: &[Joint], path: &Path) -> Result<()> {
    for (name, kind) in JOINTS {
        match joints.iter().find(|j| j.name == name) {
            None => {
                return Err(element_error(
                    path,
                    format!("joint {name}"),
                    format!(
                        "missing; the mechanism needs the joints {}",
                        JOINTS.map(|j| j.0).join(", ")
                    ),
                ))
            }
            Some(j) if j.kind != kind => {
                return Err(element_error(
                    path,
                    format!("joint {name}"),
                    format!("is {:?}, expected {kind:?}", j.kind),
                ))
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// The joints in tree order from the root `world`; an error for joints not connected to
/// it.
fn tree_order(joints: &[Joint], path: &Path) -> Result<Vec<Joint>> {
    let mut ordered: Vec<Joint> = Vec::with_capacity(joints.len());
    let mut known = vec!["world".to_string()];
    while ordered.len() < joints.len() {
        let before = ordered.len();
        for j in joints {
            if !ordered.iter().any(|o| o.name == j.name) && known.contains(&j.parent) {
                known.push(j.child.clone());
                ordered.push(j.clone());
            }
        }
        if ordered.len() == before {
            let stray: Vec<&str> = joints
                .iter()
                .filter(|j| !ordered.iter().any(|o| o.name == j.name))
                .map(|j| j.name.as_str())
                .collect();
            return Err(element_error(
                path,
                format!("joint {}", stray.join(", ")),
                "not connected to the root link world (or part of a loop)".into(),
            ));
        }
    }
    Ok(ordered)
}

impl Mechanism {
    /// Reads and checks a URDF file (a file, or a `builtin:` name such as
    /// [`default_urdf`]).
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::builtin::read_to_string(path).map_err(|e| MechanismError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_str(&text, path)
    }

    /// Parses and checks URDF text; `path` names it in messages and resolves meshes.
    pub fn from_str(text: &str, path: &Path) -> Result<Self> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| MechanismError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let links = links_of(&robot, path)?;
        let joints = robot
            .joints
            .iter()
            .map(|j| joint_of(j, &links, path))
            .collect::<Result<Vec<_>>>()?;
        check_joints(&joints, path)?;
        let joints = tree_order(&joints, path)?;
        Ok(Self {
            source: path.to_path_buf(),
            links,
            joints,
        })
    }

    /// A link by name.
    pub fn link(&self, name: &str) -> Option<&Link> {
        self.links.iter().find(|l| l.name == name)
    }

    /// A mutable link by name.
    pub fn link_mut(&mut self, name: &str) -> Option<&mut Link> {
        self.links.iter_mut().find(|l| l.name == name)
    }

    /// A joint by name.
    pub fn joint(&self, name: &str) -> Option<&Joint> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// A mutable joint by name.
    pub fn joint_mut(&mut self, name: &str) -> Option<&mut Joint> {
        self.joints.iter_mut().find(|j| j.name == name)
    }

    /// The pitch radius of the gear on `link`: the radius of its collision cylinder named
    /// [`PITCH_CIRCLE`].
    pub fn pitch_radius_m(&self, link: &str) -> Result<f64> {
        self.named_pitch_radius_m(link, PITCH_CIRCLE)
    }

    /// The pitch radius of a gear on `link` given by its collision cylinder `name` (a
    /// link with two gears names the second one otherwise).
    fn named_pitch_radius_m(&self, link: &str, name: &str) -> Result<f64> {
        let err = |message: String| element_error(&self.source, format!("link {link}"), message);
        let l = self
            .link(link)
            .ok_or_else(|| err("missing; the mechanism needs it for its gear".into()))?;
        let c = l.collisions.iter().find(|c| c.name == name);
        match c.map(|c| &c.shape) {
            Some(VisualShape::Cylinder { radius_m, .. })
                if *radius_m > 0.0 && radius_m.is_finite() =>
            {
                Ok(*radius_m)
            }
            Some(other) => Err(err(format!(
                "collision {name} must be a cylinder of positive radius (the gear's \
                 pitch circle), found {other:?}"
            ))),
            None => Err(err(format!(
                "no collision named {name}; the gear's pitch radius is given as \
                 <collision name=\"{name}\"><geometry><cylinder radius=\"…\" \
                 length=\"…\"/></geometry></collision>"
            ))),
        }
    }

    /// The common pitch radius of two gears that must be equal (`a`, `b`).
    fn pair_radius_m(&self, a: &str, b: &str) -> Result<f64> {
        let (ra, rb) = (self.pitch_radius_m(a)?, self.pitch_radius_m(b)?);
        if (ra - rb).abs() > 1e-9 * ra.max(rb) {
            return Err(element_error(
                &self.source,
                format!("links {a}, {b}"),
                format!("pitch radii {ra} m and {rb} m differ; the two must be equal"),
            ));
        }
        Ok(ra)
    }

    /// The pinions' pitch radius (`pinion_up`, `pinion_down`; they must be equal).
    pub fn pinion_radius_m(&self) -> Result<f64> {
        self.pair_radius_m("pinion_up", "pinion_down")
    }

    /// The drive gears' pitch radius (`drive_gear_up`, `drive_gear_down`; equal).
    pub fn drive_gear_radius_m(&self) -> Result<f64> {
        self.pair_radius_m("drive_gear_up", "drive_gear_down")
    }

    /// The driven gear's pitch radius (on `output_shaft`).
    pub fn driven_gear_radius_m(&self) -> Result<f64> {
        self.pitch_radius_m("output_shaft")
    }

    /// The gear ratio k_g: drive gear over driven gear pitch radius.
    pub fn gear_ratio(&self) -> Result<f64> {
        Ok(self.drive_gear_radius_m()? / self.driven_gear_radius_m()?)
    }

    /// The buoy's collision box [`RACK_PITCH_LINES`]: its centre and half extents.
    fn rack_box(&self) -> Result<(Vector3<f64>, Vector3<f64>)> {
        let err = |message: String| element_error(&self.source, "link buoy".into(), message);
        let l = self
            .link("buoy")
            .ok_or_else(|| err("missing; the mechanism needs it for the rack".into()))?;
        let c = l
            .collisions
            .iter()
            .find(|c| c.name == RACK_PITCH_LINES)
            .ok_or_else(|| {
                err(format!(
                    "no collision named {RACK_PITCH_LINES}; the rack's pitch lines are given as \
                     <collision name=\"{RACK_PITCH_LINES}\"><geometry><box size=\"2×OFFSET WIDTH \
                     SPAN\"/></geometry></collision>, centred on the shaft axis"
                ))
            })?;
        match c.shape {
            VisualShape::Box { size_m }
                if size_m.iter().all(|s| *s > 0.0 && s.is_finite())
                    && c.link_from_collision.rotation.angle() == 0.0 =>
            {
                Ok((
                    c.link_from_collision.translation.vector,
                    Vector3::from(size_m) * 0.5,
                ))
            }
            ref other => Err(err(format!(
                "collision {RACK_PITCH_LINES} must be an unrotated box of positive size, found \
                 {other:?}"
            ))),
        }
    }

    /// Distance of the rack's pitch lines from the shaft axis (half the x size of the
    /// buoy's collision box [`RACK_PITCH_LINES`]).
    pub fn rack_pitch_line_m(&self) -> Result<f64> {
        Ok(self.rack_box()?.1.x)
    }

    /// The rack's toothed span along the shaft, (lower, upper) z in the buoy frame (the z
    /// extent of the collision box [`RACK_PITCH_LINES`]).
    pub fn rack_span_m(&self) -> Result<(f64, f64)> {
        let (c, h) = self.rack_box()?;
        Ok((c.z - h.z, c.z + h.z))
    }

    /// The shaft guide's geometry: the bushings from the tilt frame's collision boxes
    /// [`GUIDE_BUSHINGS`] (unrotated, centred on the shaft axis, the lower one below
    /// the upper), the buoy link's centre of mass, the pinions' height.
    pub fn guide_geometry(&self) -> Result<GuideGeometry> {
        let err = |message: String| element_error(&self.source, "link tilt_frame".into(), message);
        let frame = self
            .link("tilt_frame")
            .ok_or_else(|| err("missing; the shaft's guide is on it".into()))?;
        let mut bushings_m = [0.0; 2];
        for (k, name) in GUIDE_BUSHINGS.iter().enumerate() {
            let c = frame
                .collisions
                .iter()
                .find(|c| c.name == *name)
                .ok_or_else(|| {
                    err(format!(
                        "no collision named {name}; the shaft guide's bushings are given as \
                         <collision name=\"{name}\"><origin xyz=\"0 0 Z\"/><geometry><box \
                         size=\"…\"/></geometry></collision>, Z their position along the shaft \
                         (needed by pto.losses.guide_friction_coefficient > 0)"
                    ))
                })?;
            let t = c.link_from_collision.translation.vector;
            let on_axis = t.x.abs() < 1e-9 && t.y.abs() < 1e-9;
            if !(matches!(c.shape, VisualShape::Box { .. })
                && on_axis
                && t.z.is_finite()
                && c.link_from_collision.rotation.angle() == 0.0)
            {
                return Err(err(format!(
                    "collision {name} must be an unrotated box centred on the shaft axis \
                     (origin x = y = 0), found {:?} at {:?}",
                    c.shape,
                    [t.x, t.y, t.z]
                )));
            }
            bushings_m[k] = t.z;
        }
        if bushings_m[1] <= bushings_m[0] {
            return Err(err(format!(
                "collision {} (z = {} m) must be below {} (z = {} m): the bushings carry the \
                 shaft at two distinct points",
                GUIDE_BUSHINGS[0], bushings_m[0], GUIDE_BUSHINGS[1], bushings_m[1]
            )));
        }
        let buoy = self
            .link("buoy")
            .ok_or_else(|| element_error(&self.source, "link buoy".into(), "missing".into()))?;
        let [up, down] = self.pinion_offsets_m()?;
        // Along the shaft from the sphere centre at rest (the shaft joint's origin).
        let rest = self.joint_origin_m("shaft")?.z;
        Ok(GuideGeometry {
            bushings_m: bushings_m.map(|u| u - rest),
            centre_of_mass_m: buoy.com_m.z,
            pinion_contact_m: 0.5 * (up.z + down.z) - rest,
        })
    }

    /// The origin of a joint in its parent's frame.
    pub fn joint_origin_m(&self, joint: &str) -> Result<Vector3<f64>> {
        self.joint(joint)
            .map(|j| j.parent_from_joint.translation.vector)
            .ok_or_else(|| element_error(&self.source, format!("joint {joint}"), "missing".into()))
    }

    /// Height of the tilt pivot above the still water (the `tilt` joint's origin; the
    /// buoy's sphere centre at rest once [`Mechanism::adapt`]ed).
    pub fn pivot_height_m(&self) -> Result<f64> {
        Ok(self.joint_origin_m("tilt")?.z)
    }

    /// The pinions' axes in the tilt frame: `pinion_up_joint`'s and `pinion_down_joint`'s
    /// origins (x = ± (rack pitch line + pinion radius), z the height of the mesh above
    /// the pivot).
    pub fn pinion_offsets_m(&self) -> Result<[Vector3<f64>; 2]> {
        Ok([
            self.joint_origin_m("pinion_up_joint")?,
            self.joint_origin_m("pinion_down_joint")?,
        ])
    }

    /// Checks a scenario's transmission (`pto.pinion_radius_m`, `pto.gear_ratio`) against
    /// the URDF's pitch radii: they must agree within 1e-6 relative. The error names the
    /// URDF file, the links and the scenario key.
    pub fn check_transmission(&self, pinion_radius_m: f64, gear_ratio: f64) -> Result<()> {
        const REL: f64 = 1e-6;
        let agree = |a: f64, b: f64| (a - b).abs() <= REL * a.abs().max(b.abs());
        let r_p = self.pinion_radius_m()?;
        if !agree(r_p, pinion_radius_m) {
            return Err(element_error(
                &self.source,
                "links pinion_up, pinion_down".into(),
                format!(
                    "pitch radius {r_p} m (collision {PITCH_CIRCLE}), but the scenario's \
                     pto.pinion_radius_m is {pinion_radius_m} m; they must agree within \
                     {REL:e} relative"
                ),
            ));
        }
        let (r_d, r_o) = (self.drive_gear_radius_m()?, self.driven_gear_radius_m()?);
        let k_g = r_d / r_o;
        if !agree(k_g, gear_ratio) {
            return Err(element_error(
                &self.source,
                "links drive_gear_up, drive_gear_down, output_shaft".into(),
                format!(
                    "pitch radii {r_d} m and {r_o} m give a gear ratio of {k_g}, but the \
                     scenario's pto.gear_ratio is {gear_ratio}; they must agree within \
                     {REL:e} relative"
                ),
            ));
        }
        Ok(())
    }

    /// The HFW branch's pitch radii: its pinion's on the rack (r_h), its gear's, and the
    /// chamber's driven gear's (k_h = gear / driven).
    pub fn hfw_radii_m(&self) -> Result<(f64, f64, f64)> {
        Ok((
            self.pitch_radius_m(HFW_LINKS[0])?,
            self.named_pitch_radius_m(HFW_LINKS[0], HFW_GEAR_PITCH_CIRCLE)?,
            self.pitch_radius_m(HFW_LINKS[1])?,
        ))
    }

    /// Checks the scenario's HFW branch (`control.inertia.pinion_radius_m`,
    /// `control.inertia.gear_ratio`) against the URDF's pitch radii, as
    /// [`Self::check_transmission`] does the PTO's.
    pub fn check_hfw(&self, pinion_radius_m: f64, gear_ratio: f64) -> Result<()> {
        const REL: f64 = 1e-6;
        let agree = |a: f64, b: f64| (a - b).abs() <= REL * a.abs().max(b.abs());
        let (r_h, r_g, r_c) = self.hfw_radii_m()?;
        if !agree(r_h, pinion_radius_m) {
            return Err(element_error(
                &self.source,
                format!("link {}", HFW_LINKS[0]),
                format!(
                    "pitch radius {r_h} m (collision {PITCH_CIRCLE}), but the scenario's \
                     control.inertia.pinion_radius_m is {pinion_radius_m} m; they must agree \
                     within {REL:e} relative"
                ),
            ));
        }
        if !agree(r_g / r_c, gear_ratio) {
            return Err(element_error(
                &self.source,
                format!("links {}, {}", HFW_LINKS[0], HFW_LINKS[1]),
                format!(
                    "pitch radii {r_g} m ({HFW_GEAR_PITCH_CIRCLE}) and {r_c} m give a gear \
                     ratio of {}, but the scenario's control.inertia.gear_ratio is \
                     {gear_ratio}; they must agree within {REL:e} relative",
                    r_g / r_c
                ),
            ));
        }
        Ok(())
    }

    /// Pose of every link in the world for the given joint values (missing joints at 0),
    /// as (link, parent link, parent_from_link, world_from_link), in tree order from the
    /// root.
    pub fn forward_kinematics(
        &self,
        value_of: impl Fn(&str) -> f64,
    ) -> Vec<(String, String, Isometry3<f64>, Isometry3<f64>)> {
        let mut out: Vec<(String, String, Isometry3<f64>, Isometry3<f64>)> = Vec::new();
        for j in &self.joints {
            let parent_world = out
                .iter()
                .find(|(n, ..)| *n == j.parent)
                .map(|(.., w)| *w)
                .unwrap_or_else(Isometry3::identity);
            let local = j.parent_from_child(value_of(&j.name));
            out.push((
                j.child.clone(),
                j.parent.clone(),
                local,
                parent_world * local,
            ));
        }
        out
    }

    /// Adapts the description to a scenario: the buoy's mass (its inertia scaled with
    /// it), the flywheel's inertia about its axis, and the tilt pivot's height (the
    /// buoy's sphere centre at rest, a − d above the water).
    ///
    /// Without `hfw_branch` (a scenario with no HFW on the rack) the branch's links and
    /// joints ([`HFW_LINKS`], [`HFW_JOINTS`]) are removed, so nothing draws or simulates a
    /// part the rig does not have.
    pub fn adapt(
        &mut self,
        buoy_mass_kg: f64,
        flywheel_inertia_kg_m2: f64,
        radius_m: f64,
        draft_m: f64,
        hfw_branch: bool,
    ) {
        if !hfw_branch {
            self.links.retain(|l| !HFW_LINKS.contains(&l.name.as_str()));
            self.joints
                .retain(|j| !HFW_JOINTS.contains(&j.name.as_str()));
        }
        if let Some(b) = self.link_mut("buoy") {
            let s = buoy_mass_kg / b.mass_kg;
            b.mass_kg = buoy_mass_kg;
            b.inertia_kg_m2 *= s;
        }
        if let Some(f) = self.link_mut("flywheel") {
            // Axis y in the URDF: set iyy, keep the disk's proportions for ixx, izz.
            let s = flywheel_inertia_kg_m2 / f.inertia_kg_m2[(1, 1)];
            f.inertia_kg_m2 *= s;
            f.mass_kg *= s;
        }
        if let Some(j) = self.joint_mut("tilt") {
            j.parent_from_joint.translation.vector.z = radius_m - draft_m;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repository_urdf_loads_and_orders_its_tree() {
        let m = Mechanism::load(&default_urdf()).unwrap();
        assert_eq!(m.joints[0].name, "tilt");
        let fk = m.forward_kinematics(|_| 0.0);
        assert_eq!(fk.len(), 11);
        // A rig without the HFW's rack branch has none of its links.
        let mut without = m.clone();
        without.adapt(78.0, 0.0175, 0.6, 0.2169, false);
        assert_eq!(without.forward_kinematics(|_| 0.0).len(), 9);
        assert!(HFW_LINKS.iter().all(|l| without.link(l).is_none()));
        let mut with = m.clone();
        with.adapt(78.0, 0.0175, 0.6, 0.2169, true);
        with.check_hfw(0.05, 4.0).unwrap();
        assert!(with.check_hfw(0.05, 3.0).is_err());
        let pinion = fk.iter().find(|(n, ..)| n == "pinion_up").unwrap();
        assert!((pinion.3.translation.vector - Vector3::new(0.058, 0.0, 1.25)).norm() < 1e-12);
        // The buoy's sphere centre rests a − d = 0.3831 m above the water (78 kg).
        let buoy = fk.iter().find(|(n, ..)| n == "buoy").unwrap();
        assert!((buoy.3.translation.vector.z - 0.3831).abs() < 1e-12);
    }

    #[test]
    fn tilt_rotates_the_shaft_about_y() {
        let m = Mechanism::load(&default_urdf()).unwrap();
        let beta = 0.2;
        let fk = m.forward_kinematics(|n| match n {
            "tilt" => beta,
            "shaft" => 0.1,
            _ => 0.0,
        });
        let buoy = fk.iter().find(|(n, ..)| n == "buoy").unwrap().3;
        // The buoy moves along the tilted frame axis from its rest point (the pivot).
        let z0 = m
            .joint("tilt")
            .unwrap()
            .parent_from_joint
            .translation
            .vector
            .z;
        let expect = Vector3::new(0.0, 0.0, z0) + Vector3::new(beta.sin(), 0.0, beta.cos()) * 0.1;
        assert!((buoy.translation.vector - expect).norm() < 1e-12);
    }

    #[test]
    fn geometry_comes_from_the_urdf() {
        let m = Mechanism::load(&default_urdf()).unwrap();
        assert_eq!(m.source, Path::new("builtin:urdf/wec.urdf"));
        assert_eq!(m.pinion_radius_m().unwrap(), 0.05);
        assert_eq!(m.drive_gear_radius_m().unwrap(), 0.08);
        assert_eq!(m.driven_gear_radius_m().unwrap(), 0.02);
        assert_eq!(m.gear_ratio().unwrap(), 4.0);
        assert_eq!(m.rack_pitch_line_m().unwrap(), 0.008);
        let (z0, z1) = m.rack_span_m().unwrap();
        assert!((z0 - 0.4).abs() < 1e-12 && (z1 - 1.3).abs() < 1e-12);
        assert_eq!(m.pivot_height_m().unwrap(), 0.3831);
        let [up, down] = m.pinion_offsets_m().unwrap();
        assert_eq!((up.x, up.z, down.x), (0.058, 0.8669, -0.058));
        // The pinion rolls on the rack's pitch line.
        let rolls = m.rack_pitch_line_m().unwrap() + m.pinion_radius_m().unwrap();
        assert!((rolls - up.x).abs() < 1e-12);
        // Mesh files resolve to the command line's built-in meshes.
        let buoy = m.link("buoy").unwrap();
        assert_eq!(
            buoy.visuals[0].shape,
            VisualShape::Mesh {
                path: PathBuf::from("builtin:meshes/buoy.obj"),
                scale: [1.0; 3]
            }
        );
    }

    #[test]
    fn transmission_check_names_file_links_and_key() {
        let m = Mechanism::load(&default_urdf()).unwrap();
        m.check_transmission(0.05, 4.0).unwrap();
        m.check_transmission(0.05 * (1.0 + 5e-7), 4.0).unwrap();
        let e = m.check_transmission(0.06, 4.0).unwrap_err().to_string();
        assert!(
            e.contains("builtin:urdf/wec.urdf")
                && e.contains("pinion_up")
                && e.contains("pto.pinion_radius_m"),
            "{e}"
        );
        let e = m.check_transmission(0.05, 5.0).unwrap_err().to_string();
        assert!(
            e.contains("drive_gear_up")
                && e.contains("output_shaft")
                && e.contains("pto.gear_ratio"),
            "{e}"
        );
        let text = crate::builtin::read_to_string(&default_urdf()).unwrap();
        let bad = Mechanism::from_str(
            &text.replacen("<cylinder radius=\"0.05\"", "<cylinder radius=\"0.051\"", 1),
            Path::new("x.urdf"),
        )
        .unwrap();
        let e = bad.pinion_radius_m().unwrap_err().to_string();
        assert!(e.contains("x.urdf") && e.contains("differ"), "{e}");
        let none = Mechanism::from_str(
            &text.replace("name=\"pitch_circle\"", "name=\"other\""),
            Path::new("x.urdf"),
        )
        .unwrap();
        let e = none.driven_gear_radius_m().unwrap_err().to_string();
        assert!(
            e.contains("link output_shaft") && e.contains("pitch_circle"),
            "{e}"
        );
    }
}
