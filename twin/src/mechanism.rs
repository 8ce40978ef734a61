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
    /// The file it was read from.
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

/// The repository's mechanism file.
pub fn default_urdf() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../urdf/wec.urdf")
}

impl Mechanism {
    /// Reads and checks a URDF file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| MechanismError::Read {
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
        let base = path.parent().unwrap_or(Path::new("."));
        let err = |element: String, message: String| MechanismError::Element {
            path: path.to_path_buf(),
            element,
            message,
        };
        let mut links = Vec::new();
        for l in &robot.links {
            let i = &l.inertial.inertia;
            let local = Matrix3::new(
                i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
            );
            let frame = pose(&l.inertial.origin);
            let rot = frame.rotation.to_rotation_matrix();
            let inertia = rot.matrix() * local * rot.matrix().transpose();
            let mass = l.inertial.mass.value;
            if l.name != "world" {
                if !(mass > 0.0 && mass.is_finite()) {
                    return Err(err(
                        format!("link {}", l.name),
                        format!("mass must be positive, found {mass} kg"),
                    ));
                }
                let eig = inertia.symmetric_eigenvalues();
                let (e0, e1, e2) = (eig[0], eig[1], eig[2]);
                let triangle = e0 + e1 >= e2 * (1.0 - 1e-9)
                    && e1 + e2 >= e0 * (1.0 - 1e-9)
                    && e0 + e2 >= e1 * (1.0 - 1e-9);
                let positive = e0 > 0.0 && e1 > 0.0 && e2 > 0.0;
                if !(positive && triangle) {
                    return Err(err(
                        format!("link {}", l.name),
                        format!(
                            "inertia must be positive definite (and satisfy the triangle \
                             inequality), principal moments {e0:e}, {e1:e}, {e2:e} kg·m²"
                        ),
                    ));
                }
            }
            let mut visuals = Vec::new();
            for v in &l.visual {
                let shape = match &v.geometry {
                    urdf_rs::Geometry::Mesh { filename, scale } => VisualShape::Mesh {
                        path: base.join(filename.trim_start_matches("file://")),
                        scale: scale.as_ref().map(|s| s.0).unwrap_or([1.0; 3]),
                    },
                    urdf_rs::Geometry::Box { size } => VisualShape::Box { size_m: size.0 },
                    urdf_rs::Geometry::Cylinder { radius, length }
                    | urdf_rs::Geometry::Capsule { radius, length } => VisualShape::Cylinder {
                        radius_m: *radius,
                        length_m: *length,
                    },
                    urdf_rs::Geometry::Sphere { radius } => {
                        VisualShape::Sphere { radius_m: *radius }
                    }
                };
                let rgba = v
                    .material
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
                    .unwrap_or([0.7, 0.7, 0.7, 1.0]);
                visuals.push(Visual {
                    link_from_visual: pose(&v.origin),
                    shape,
                    rgba,
                });
            }
            links.push(Link {
                name: l.name.clone(),
                mass_kg: mass,
                com_m: frame.translation.vector,
                inertia_kg_m2: inertia,
                visuals,
            });
        }
        for name in LINKS {
            if !links.iter().any(|l| l.name == name) {
                return Err(err(
                    format!("link {name}"),
                    format!(
                        "missing; the mechanism needs the links {}",
                        LINKS.join(", ")
                    ),
                ));
            }
        }
        let mut joints = Vec::new();
        for j in &robot.joints {
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => JointKind::Fixed,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    JointKind::Revolute
                }
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                ref other => {
                    return Err(err(
                        format!("joint {}", j.name),
                        format!(
                        "type {other:?} is not supported (fixed, revolute, continuous, prismatic)"
                    ),
                    ))
                }
            };
            let a = Vector3::from(j.axis.xyz.0);
            if kind != JointKind::Fixed && !(a.norm() > 1e-9 && a.norm().is_finite()) {
                return Err(err(
                    format!("joint {}", j.name),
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
                    return Err(err(
                        format!("joint {}", j.name),
                        format!("names link {l}, which the file does not define"),
                    ));
                }
            }
            joints.push(Joint {
                name: j.name.clone(),
                kind,
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                parent_from_joint: pose(&j.origin),
                axis,
                limits,
            });
        }
        for (name, kind) in JOINTS {
            match joints.iter().find(|j| j.name == name) {
                None => {
                    return Err(err(
                        format!("joint {name}"),
                        format!(
                            "missing; the mechanism needs the joints {}",
                            JOINTS.map(|j| j.0).join(", ")
                        ),
                    ))
                }
                Some(j) if j.kind != kind => {
                    return Err(err(
                        format!("joint {name}"),
                        format!("is {:?}, expected {kind:?}", j.kind),
                    ))
                }
                Some(_) => {}
            }
        }
        // Tree order from the root "world".
        let mut ordered: Vec<Joint> = Vec::with_capacity(joints.len());
        let mut known = vec!["world".to_string()];
        while ordered.len() < joints.len() {
            let before = ordered.len();
            for j in &joints {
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
                return Err(err(
                    format!("joint {}", stray.join(", ")),
                    "not connected to the root link world (or part of a loop)".into(),
                ));
            }
        }
        Ok(Self {
            source: path.to_path_buf(),
            links,
            joints: ordered,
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
    pub fn adapt(
        &mut self,
        buoy_mass_kg: f64,
        flywheel_inertia_kg_m2: f64,
        radius_m: f64,
        draft_m: f64,
    ) {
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
        assert_eq!(fk.len(), 9);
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
}
