//! Offscreen rendering of the mechanism with wgpu and no window (issue 6).
//!
//! The scene: the run's wave field as an animated, translucent water surface (the same
//! `twin::waves::WaveField` the physics used, long-crested along x, so the surface is a
//! ruled strip; the sky shows through it, no tank floor: one full-screen layer less for a
//! CPU rasteriser), and every visual of `urdf/wec.urdf` posed by the sample's joint
//! values through the mechanism's forward kinematics. The buoy's hull is painted dark
//! below its rest waterline with a white band at it, so the instantaneous waterline
//! (where the water cuts the hull) reads against the rest one; the drive gears turn gold
//! while their one-way clutch is engaged; one flywheel spoke is magenta. Lit by a
//! directional light and ambient, depth-tested, anti-aliased by an FXAA pass on the frame
//! read back (`fxaa.rs`; 4× MSAA on the GPU instead with `Antialias::Msaa`). An optional HUD prints
//! time, wave elevation, buoy position, generated power and the clutch states in Noto Sans
//! (`text.rs`); the overlays of `overlay.rs` (force arrows, event flashes, a strip chart)
//! are switched on with [`Renderer::set_overlays`].
//!
//! Visual-only phase offsets make the teeth mesh: the pinions are turned half a pitch,
//! the rack is shifted along its axis by less than one pitch to suit the scenario's rest
//! height, and the drive and driven gears are phased to their contacts. They are constant
//! for a run and do not change any kinematics.

pub mod fxaa;
pub mod gpu;
#[cfg(test)]
mod layout_tests;
pub mod overlay;
pub mod text;
pub mod video;

use std::collections::HashMap;
use std::f64::consts::PI;

use nalgebra::{Isometry3, Matrix4, Point3, Translation3, UnitQuaternion, Vector3};
use twin::mechanism::{Mechanism, VisualShape};
use twin::run::Sample;
use twin::waves::WaveField;

use crate::meshes::{self, Tint};
use gpu::{Draw, Globals, MeshRange, Vertex, ViewDraws};

/// Background colour (linear).
pub const SKY: wgpu::Color = wgpu::Color {
    r: 0.60,
    g: 0.70,
    b: 0.80,
    a: 1.0,
};

/// Colour of a drive gear whose clutch is engaged (linear RGBA).
pub const ENGAGED_RGBA: [f32; 4] = [1.0, 0.62, 0.05, 1.0];
/// Colour of the flywheel's marker spoke (linear RGB): a hue found nowhere else in the
/// scene, so the spoke can be located in a frame.
pub const FLYWHEEL_MARKER_RGBA: [f32; 4] = [0.85, 0.05, 0.75, 1.0];
/// Colour of the water (linear RGBA; alpha is its opacity).
pub const WATER_RGBA: [f32; 4] = [0.02, 0.16, 0.36, 0.60];

/// Why rendering failed.
#[derive(Debug, Clone, PartialEq)]
pub enum RenderError {
    /// The user's input (a size, a backend choice, a file): exit code 2.
    BadInput(String),
    /// Anything else: exit code 1.
    Failed(String),
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderError::BadInput(m) | RenderError::Failed(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for RenderError {}

impl From<RenderError> for crate::error::CliError {
    fn from(e: RenderError) -> Self {
        match e {
            RenderError::BadInput(m) => crate::error::CliError::BadInput(m),
            RenderError::Failed(m) => crate::error::CliError::Failed(m),
        }
    }
}

/// Anti-aliasing of the frames.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Antialias {
    /// FXAA on the frame read back (`fxaa.rs`): a few ms a frame on any adapter.
    #[default]
    Fxaa,
    /// 4× MSAA on the GPU (where the adapter has it; costly on a CPU rasteriser).
    Msaa,
    /// None: the raw rasterised edges.
    None,
}

/// What is drawn on a frame after it is read back, on the CPU: the FXAA pass and the
/// HUD, per view. It owns its inputs, so `wec render` can finish frames on its encoder
/// thread while the next one renders.
#[derive(Debug, Clone)]
pub struct Finish {
    width: usize,
    height: usize,
    fxaa: bool,
    views: Vec<FinishView>,
}

#[derive(Debug, Clone)]
struct FinishView {
    rect: [usize; 4],
    hud: Option<(Sample, Option<String>, ControlVisuals)>,
    items: Option<overlay::FrameItems>,
}

impl Finish {
    /// Applies the FXAA pass (with `scratch`'s buffers) and draws the HUDs onto `rgba`.
    pub fn apply(&self, rgba: &mut [u8], scratch: &mut fxaa::Fxaa) {
        for v in &self.views {
            if self.fxaa {
                scratch.apply(rgba, self.width, v.rect);
            }
            if let Some(items) = &v.items {
                overlay::draw(rgba, self.width, self.height, v.rect, items);
            }
            if let Some((sample, label, controls)) = &v.hud {
                draw_hud(
                    rgba,
                    self.width,
                    self.height,
                    v.rect[0],
                    sample,
                    label.as_deref(),
                    *controls,
                );
            }
        }
    }
}

/// Camera presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CameraPreset {
    /// The whole device, the water and the frame, from the front quarter.
    Overview,
    /// Close-up of rack, pinions, drive gears (clutches) and driven gear; follows the tilt.
    Pto,
    /// From the side, normal to the waves: heave, surge and tilt in profile.
    Side,
    /// Along the output shaft from the brake's side: flywheel spokes and brake rotor.
    Flywheel,
}

/// A camera: eye, target and up in the world, vertical field of view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position (m, world).
    pub eye_m: Point3<f64>,
    /// Point looked at (m, world).
    pub target_m: Point3<f64>,
    /// Up direction (world).
    pub up: Vector3<f64>,
    /// Vertical field of view.
    pub fov_y_rad: f64,
}

impl CameraPreset {
    /// The preset's camera for a pose of the mechanism: the overview and side views are
    /// fixed in the world; the close-ups follow the tilt frame and are placed from the
    /// pinions' and the flywheel's poses.
    pub fn camera(self, pose: &twin::pose::PoseFrame) -> Camera {
        let at = |name: &str| {
            pose.link(name)
                .map(|l| l.world_from_link)
                .unwrap_or_else(Isometry3::identity)
        };
        let frame = at("tilt_frame");
        let world = |e: [f64; 3], t: [f64; 3], fov_deg: f64| Camera {
            eye_m: Point3::from(e),
            target_m: Point3::from(t),
            up: Vector3::z(),
            fov_y_rad: fov_deg.to_radians(),
        };
        let from = |centre: Vector3<f64>, eye: [f64; 3], target: [f64; 3], fov_deg: f64| Camera {
            eye_m: Point3::from(centre + frame.rotation * Vector3::from(eye)),
            target_m: Point3::from(centre + frame.rotation * Vector3::from(target)),
            up: frame.rotation * Vector3::z(),
            fov_y_rad: fov_deg.to_radians(),
        };
        match self {
            CameraPreset::Overview => world([2.0, -2.7, 1.75], [0.0, 0.12, 0.78], 40.0),
            CameraPreset::Pto => {
                let p = 0.5
                    * (at("pinion_up").translation.vector + at("pinion_down").translation.vector);
                from(p, [0.34, -0.64, 0.25], [0.0, 0.10, 0.01], 36.0)
            }
            CameraPreset::Side => world([0.0, -5.2, 0.8], [0.0, 0.0, 0.72], 36.0),
            CameraPreset::Flywheel => {
                let f = at("flywheel").translation.vector;
                from(f, [0.0, 0.93, 0.0], [0.0, 0.0, 0.0], 24.0)
            }
        }
    }
}

impl Camera {
    /// Clip from world for an aspect ratio (wgpu clip space: depth 0..1).
    pub fn view_proj(&self, aspect: f64) -> Matrix4<f64> {
        let view = Isometry3::look_at_rh(&self.eye_m, &self.target_m, &self.up).to_homogeneous();
        let (near, far) = (0.05, 60.0);
        let f = 1.0 / (0.5 * self.fov_y_rad).tan();
        #[rustfmt::skip]
        let proj = Matrix4::new(
            f / aspect, 0.0, 0.0, 0.0,
            0.0, f, 0.0, 0.0,
            0.0, 0.0, far / (near - far), near * far / (near - far),
            0.0, 0.0, -1.0, 0.0,
        );
        proj * view
    }
}

fn mat4(m: &Matrix4<f64>) -> [[f32; 4]; 4] {
    let mut out = [[0f32; 4]; 4];
    for (c, col) in out.iter_mut().enumerate() {
        for (r, v) in col.iter_mut().enumerate() {
            *v = m[(r, c)] as f32;
        }
    }
    out
}

/// One run as the renderer needs it: its mechanism (adapted to the scenario), its wave,
/// the rest waterline and a label.
#[derive(Debug, Clone)]
pub struct RunScene {
    /// The mechanism, adapted to the scenario (`Mechanism::adapt`).
    pub mechanism: Mechanism,
    /// The run's wave field.
    pub wave: WaveField,
    /// Rest waterline in the buoy frame (m): draft − radius.
    pub waterline_z_link_m: f64,
    /// Shown in the HUD (side-by-side).
    pub label: String,
    /// The resonance controllers the run has, drawn when present.
    pub controls: ControlVisuals,
    /// The run's events, arrow scales and chart history, for the overlays.
    pub overlay: overlay::RunOverlay,
    offsets: HashMap<String, Isometry3<f64>>,
}

/// What the renderer shows of the resonance controllers (MODEL.md §6–§7).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ControlVisuals {
    /// The variable-inertia flywheel: its rim channel's oil drawn from the sample's
    /// `hfw_fill_fraction`.
    pub hfw: bool,
    /// The control stiffness mechanism: its four cylinders drawn inside a translucent
    /// hull, coloured by `csm_cylinder_force_n` over this force (N, the set-point bound).
    pub csm_force_max_n: Option<f64>,
}

fn wrap(x: f64, period: f64) -> f64 {
    x - period * (x / period).round()
}

impl RunScene {
    /// A scene for a mechanism adapted to a run, its wave and the buoy's rest draft.
    pub fn new(
        mechanism: Mechanism,
        wave: WaveField,
        draft_m: f64,
        radius_m: f64,
        label: &str,
    ) -> Self {
        let offsets = mesh_phases(&mechanism);
        Self {
            mechanism,
            wave,
            waterline_z_link_m: draft_m - radius_m,
            label: label.to_string(),
            controls: ControlVisuals::default(),
            overlay: overlay::RunOverlay::default(),
            offsets,
        }
    }

    /// The same scene with the overlays' data of a run (its samples and mechanism
    /// states).
    pub fn with_overlay(mut self, data: overlay::RunOverlay) -> Self {
        self.overlay = data;
        self
    }

    /// The same scene showing these controllers.
    pub fn with_controls(mut self, controls: ControlVisuals) -> Self {
        self.controls = controls;
        self
    }
}

/// Visual phase offsets that make the teeth of the meshes mesh at joint values zero (see
/// the module's doc). A gear mesh has a tooth centred on +x; turning a visual by α about
/// +y moves a feature at profile angle φ to φ − α. The pitch radii and the rack's span
/// are the URDF's ([`meshes::Geometry`]); a description without them gets no offsets
/// (the visuals are drawn as they are).
pub(crate) fn mesh_phases(m: &Mechanism) -> HashMap<String, Isometry3<f64>> {
    let mut out = HashMap::new();
    let Ok(g) = meshes::Geometry::of(m) else {
        return out;
    };
    let origin = |j: &str| {
        m.joint(j)
            .map(|j| j.parent_from_joint.translation.vector)
            .unwrap_or_else(Vector3::zeros)
    };
    let rot_y = |a: f64| {
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), a),
        )
    };
    let pitch = |r: f64| 2.0 * PI / (2.0 * r / meshes::MODULE_M).round();
    // Pinions: a gap (half a pitch off a tooth) towards the rack on both sides.
    let pp = pitch(g.pinion_radius_m);
    out.insert("pinion_up".to_string(), rot_y(0.5 * pp));
    out.insert("pinion_down".to_string(), rot_y(0.5 * pp));
    // The HFW pinion is a whole number of rack pitches from pinion_up: the same phase.
    out.insert("hfw_pinion".to_string(), rot_y(0.5 * pp));
    // Rack: a tooth at the pinions' height in the buoy frame.
    let p = PI * meshes::MODULE_M;
    let contact = origin("pinion_up_joint").z - origin("shaft").z;
    let first = g.rack_span_m.0 + 0.5 * p;
    let shift = wrap(contact - first, p);
    out.insert(
        "buoy#rack".to_string(),
        Isometry3::translation(0.0, 0.0, shift),
    );
    // Driven gear: a gap towards drive_gear_up; drive gears: teeth matching the gaps.
    let o = origin("output_joint");
    let angle = |from: Vector3<f64>, to: Vector3<f64>| (to.z - from.z).atan2(to.x - from.x);
    let (up, down) = (
        origin("drive_gear_up_joint"),
        origin("drive_gear_down_joint"),
    );
    let pd = pitch(g.driven_gear_radius_m);
    let pg = pitch(g.drive_gear_radius_m);
    // Gap of the driven gear at φ: (φ + α)/pd ≡ ½.
    let alpha_d = 0.5 * pd - angle(o, up);
    out.insert("output_shaft".to_string(), rot_y(alpha_d));
    for (name, centre) in [("drive_gear_up", up), ("drive_gear_down", down)] {
        let phi_c = angle(centre, o);
        let phi_b = angle(o, centre);
        // Offset of the driven gear's nearest gap from the contact (pitches).
        let e_b = wrap((phi_b + alpha_d) / pd - 0.5, 1.0);
        // A tooth of the drive gear at −e_b from the contact in its own direction.
        let alpha = -e_b * pg - phi_c;
        out.insert(name.to_string(), rot_y(alpha));
    }
    out
}

/// The key of [`mesh_phases`] for the `k`th visual (mesh file stem `file`) of a link.
pub(crate) fn offset_key(link: &str, file: &str, k: usize) -> String {
    if link == "buoy" && file == "rack" {
        "buoy#rack".to_string()
    } else if k == 0 || link != "buoy" {
        link.to_string()
    } else {
        format!("{link}#{k}")
    }
}

#[derive(Debug, Clone)]
enum ItemKind {
    Plain,
    Hull,
    DriveGear { up: bool },
}

#[derive(Debug, Clone)]
struct Item {
    link: String,
    offset_key: String,
    range: MeshRange,
    rgba: [f32; 4],
    link_from_visual: Isometry3<f64>,
    kind: ItemKind,
    specular: f32,
}

/// The water strip: columns along x, rows along y. Long-crested waves need no rows for
/// the shape, but a CPU rasteriser pays per triangle and tile for long slivers (a strip
/// of two rows cost llvmpipe more than all the parts together at 1080p), so the grid's
/// cells are kept near 0.1 m × 1 m.
const WATER_HALF_X_M: f64 = 10.0;
const WATER_HALF_Y_M: f64 = 8.0;
const WATER_COLUMNS: usize = 201;
const WATER_ROWS: usize = 17;

/// What one view of a frame shows.
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    /// The run.
    pub scene: &'a RunScene,
    /// The instant (time, joints, clutch, signals for the HUD).
    pub sample: &'a Sample,
    /// The camera.
    pub camera: CameraPreset,
}

/// The renderer: a device, the mechanism's meshes, pipelines and targets, made once.
pub struct Renderer {
    gpu: gpu::Gpu,
    aa: Antialias,
    overlays: overlay::Overlays,
    fxaa: fxaa::Fxaa,
    items: Vec<Item>,
    controls: ControlMeshes,
    width: u32,
    height: u32,
    views: usize,
}

fn to_vertices(mesh: &meshes::Mesh) -> (Vec<Vertex>, Vec<u32>) {
    let vertices = mesh
        .positions
        .iter()
        .zip(&mesh.normals)
        .map(|(p, n)| Vertex {
            pos: *p,
            normal: *n,
            tint: 0.0,
        })
        .collect::<Vec<_>>();
    let mut vertices = vertices;
    let mut indices = Vec::with_capacity(mesh.triangles.len() * 3);
    for (t, tint) in &mesh.triangles {
        let v = match tint {
            Tint::Base => 0.0,
            Tint::Marker => 1.0,
            Tint::Dark => 2.0,
        };
        for &i in t {
            if let Some(vx) = vertices.get_mut(i as usize) {
                vx.tint = v;
            }
            indices.push(i);
        }
    }
    (vertices, indices)
}

impl Renderer {
    /// Loads the mechanism's meshes and creates the GPU resources for `views` views side
    /// by side in `width`×`height` frames, anti-aliased with FXAA.
    pub fn new(
        mechanism: &Mechanism,
        width: u32,
        height: u32,
        views: usize,
    ) -> Result<Self, RenderError> {
        Self::with_antialias(mechanism, width, height, views, Antialias::default())
    }

    /// As [`Renderer::new`], with the anti-aliasing `aa`.
    pub fn with_antialias(
        mechanism: &Mechanism,
        width: u32,
        height: u32,
        views: usize,
        aa: Antialias,
    ) -> Result<Self, RenderError> {
        if width == 0 || height == 0 {
            return Err(RenderError::BadInput(format!(
                "--width/--height {width}×{height}: the frame size must be at least 1×1 pixels"
            )));
        }
        let mut vertices: Vec<Vertex> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut ranges: HashMap<std::path::PathBuf, MeshRange> = HashMap::new();
        let push = |mesh: &meshes::Mesh, vertices: &mut Vec<Vertex>, indices: &mut Vec<u32>| {
            let (v, i) = to_vertices(mesh);
            let r = MeshRange {
                first_index: indices.len() as u32,
                index_count: i.len() as u32,
                base_vertex: vertices.len() as i32,
            };
            vertices.extend(v);
            indices.extend(i);
            r
        };
        let mut items = Vec::new();
        for link in &mechanism.links {
            for (k, vis) in link.visuals.iter().enumerate() {
                let VisualShape::Mesh { path, scale } = &vis.shape else {
                    continue;
                };
                let range = match ranges.get(path) {
                    Some(r) => *r,
                    None => {
                        let text = meshes::read_text(path).map_err(|e| {
                            RenderError::Failed(format!(
                                "{}: cannot read the mesh named by {} (link {}): {e}; \
                                 regenerate the meshes with `wec meshes --out assets/meshes`",
                                path.display(),
                                mechanism.source.display(),
                                link.name
                            ))
                        })?;
                        let mut mesh = meshes::parse_obj(&text)
                            .map_err(|e| RenderError::Failed(format!("{}: {e}", path.display())))?;
                        for p in &mut mesh.positions {
                            for a in 0..3 {
                                p[a] *= scale[a] as f32;
                            }
                        }
                        let r = push(&mesh, &mut vertices, &mut indices);
                        ranges.insert(path.clone(), r);
                        r
                    }
                };
                let file = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let kind = match (link.name.as_str(), file.as_str()) {
                    ("buoy", "buoy") => ItemKind::Hull,
                    ("drive_gear_up", _) => ItemKind::DriveGear { up: true },
                    ("drive_gear_down", _) => ItemKind::DriveGear { up: false },
                    _ => ItemKind::Plain,
                };
                let offset_key = offset_key(&link.name, &file, k);
                let metal = !matches!(kind, ItemKind::Hull);
                items.push(Item {
                    link: link.name.clone(),
                    offset_key,
                    range,
                    rgba: vis.rgba.map(|c| c as f32),
                    link_from_visual: vis.link_from_visual,
                    kind,
                    specular: if metal { 0.35 } else { 0.15 },
                });
            }
        }
        let controls = ControlMeshes {
            cylinder: push(&meshes::unit_cylinder(), &mut vertices, &mut indices),
            oil_bands: oil_band_radii()
                .map(|(r_in, r_out)| {
                    push(
                        &meshes::ring_band(r_in, r_out, OIL_HALF_Y_M),
                        &mut vertices,
                        &mut indices,
                    )
                })
                .to_vec(),
        };
        let mut water_idx = Vec::with_capacity((WATER_COLUMNS - 1) * (WATER_ROWS - 1) * 6);
        let rows = WATER_ROWS as u32;
        for c in 0..WATER_COLUMNS as u32 - 1 {
            for r in 0..rows - 1 {
                let (a, b) = (c * rows + r, (c + 1) * rows + r);
                water_idx.extend_from_slice(&[a, b, b + 1, a, b + 1, a + 1]);
            }
        }
        let gpu = gpu::Gpu::new(
            width,
            height,
            if aa == Antialias::Msaa { 4 } else { 1 },
            views.max(1),
            items.len() + CONTROL_DRAWS,
            &vertices,
            &indices,
            WATER_ROWS * WATER_COLUMNS,
            &water_idx,
        )?;
        Ok(Self {
            gpu,
            aa,
            overlays: overlay::Overlays::default(),
            fxaa: fxaa::Fxaa::default(),
            items,
            controls,
            width,
            height,
            views: views.max(1),
        })
    }

    /// The adapter in use and the anti-aliasing, e.g. `llvmpipe (LLVM 15.0.6, 256 bits)
    /// (Gl, Cpu), FXAA`.
    pub fn adapter(&self) -> String {
        let i = &self.gpu.adapter_info;
        let aa = match (self.aa, self.gpu.samples) {
            (Antialias::Fxaa, _) => "FXAA".to_string(),
            (Antialias::Msaa, n) if n > 1 => format!("{n}× MSAA"),
            (Antialias::Msaa, _) => "no anti-aliasing (the adapter has no 4× MSAA)".to_string(),
            (Antialias::None, _) => "no anti-aliasing".to_string(),
        };
        format!("{} ({:?}, {:?}), {aa}", i.name, i.backend, i.device_type)
    }

    /// Switches the overlays (all off when made).
    pub fn set_overlays(&mut self, on: overlay::Overlays) {
        self.overlays = on;
    }

    /// Frame size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Renders one frame of `views` side by side (left to right) into `out` (RGBA, top
    /// row first), anti-aliased, with the HUD if asked.
    pub fn render(
        &mut self,
        views: &[View<'_>],
        hud: bool,
        out: &mut Vec<u8>,
    ) -> Result<(), RenderError> {
        let finish = self.render_scene(views, hud, out)?;
        finish.apply(out, &mut self.fxaa);
        Ok(())
    }

    /// Renders the scene of one frame into `out` and returns what remains to be drawn on
    /// it on the CPU ([`Finish::apply`]).
    pub fn render_scene(
        &mut self,
        views: &[View<'_>],
        hud: bool,
        out: &mut Vec<u8>,
    ) -> Result<Finish, RenderError> {
        if views.is_empty() || views.len() > self.views {
            return Err(RenderError::Failed(format!(
                "{} views for a renderer made for {}",
                views.len(),
                self.views
            )));
        }
        let n = views.len() as u32;
        let mut draws = Vec::with_capacity(views.len());
        let mut finish = Finish {
            width: self.width as usize,
            height: self.height as usize,
            fxaa: self.aa == Antialias::Fxaa,
            views: Vec::with_capacity(views.len()),
        };
        for (v, view) in views.iter().enumerate() {
            let x0 = self.width * v as u32 / n;
            let x1 = self.width * (v as u32 + 1) / n;
            let viewport = [x0, 0, x1 - x0, self.height];
            draws.push(self.view_draws(view, viewport));
            let label = (views.len() > 1).then(|| view.scene.label.clone());
            let items = self.overlays.any().then(|| {
                let s = view.sample;
                let pose = s
                    .joints()
                    .frame(&view.scene.mechanism, s.time_s, s.clutch_direction);
                let camera = view.camera.camera(&pose);
                let aspect = f64::from(viewport[2]) / f64::from(viewport[3].max(1));
                overlay::frame_items(
                    self.overlays,
                    &view.scene.overlay,
                    s,
                    &pose,
                    &camera.view_proj(aspect),
                    viewport,
                )
            });
            finish.views.push(FinishView {
                rect: viewport.map(|c| c as usize),
                hud: hud.then_some((*view.sample, label, view.scene.controls)),
                items,
            });
        }
        self.gpu.render(&draws, out)?;
        Ok(finish)
    }

    fn view_draws(&self, view: &View<'_>, viewport: [u32; 4]) -> ViewDraws {
        let scene = view.scene;
        let s = view.sample;
        let pose = s
            .joints()
            .frame(&scene.mechanism, s.time_s, s.clutch_direction);
        let camera = view.camera.camera(&pose);
        let aspect = f64::from(viewport[2]) / f64::from(viewport[3].max(1));
        let globals = Globals {
            view_proj: mat4(&camera.view_proj(aspect)),
            eye: [
                camera.eye_m.x as f32,
                camera.eye_m.y as f32,
                camera.eye_m.z as f32,
                1.0,
            ],
            light_dir: {
                let l = Vector3::new(-0.35, 0.55, -0.76).normalize();
                [l.x as f32, l.y as f32, l.z as f32, 0.0]
            },
            params: [0.38, 0.72, 0.0, 0.0],
        };
        let mut opaque = Vec::with_capacity(self.items.len() + CONTROL_DRAWS);
        let mut blended = Vec::new();
        let cutaway = scene.controls.csm_force_max_n.is_some();
        for item in &self.items {
            let Some(link) = pose.link(&item.link) else {
                continue;
            };
            let offset = scene
                .offsets
                .get(&item.offset_key)
                .copied()
                .unwrap_or_else(Isometry3::identity);
            let world = link.world_from_link * offset * item.link_from_visual;
            let mut rgba = item.rgba;
            let mut paint = [0.0, 0.0, 0.0, item.specular];
            match item.kind {
                ItemKind::Hull => {
                    paint[0] = 1.0;
                    paint[1] = scene.waterline_z_link_m as f32;
                    paint[2] = 0.008;
                }
                ItemKind::DriveGear { up } => {
                    let engaged = if up {
                        pose.clutch_up_engaged
                    } else {
                        pose.clutch_down_engaged
                    };
                    if engaged {
                        rgba = ENGAGED_RGBA;
                    }
                }
                ItemKind::Plain => {}
            }
            let marker = if item.link == "flywheel" {
                FLYWHEEL_MARKER_RGBA
            } else {
                [0.0; 4]
            };
            let draw = Draw {
                model: mat4(&world.to_homogeneous()),
                color: rgba,
                paint,
                marker,
            };
            if cutaway && matches!(item.kind, ItemKind::Hull) {
                blended.push((
                    item.range,
                    Draw {
                        color: [rgba[0], rgba[1], rgba[2], CUTAWAY_HULL_ALPHA],
                        ..draw
                    },
                ));
            } else {
                opaque.push((item.range, draw));
            }
        }
        self.control_draws(scene, s, &pose, &mut opaque);
        let water = water_vertices(&scene.wave, s.time_s);
        ViewDraws {
            viewport,
            globals,
            opaque,
            blended,
            water: Some((
                water,
                Draw {
                    model: mat4(&Matrix4::identity()),
                    color: WATER_RGBA,
                    paint: [0.0, 0.0, 0.0, 0.6],
                    marker: [0.0; 4],
                },
            )),
        }
    }
}

/// The renderer's own meshes for the controllers.
#[derive(Debug, Clone)]
struct ControlMeshes {
    /// [`meshes::unit_cylinder`].
    cylinder: MeshRange,
    /// The oil bands of the flywheel's rim channel, outermost first ([`oil_band_radii`]).
    oil_bands: Vec<MeshRange>,
}

/// Bands the rim channel's oil is drawn in: equal areas of the rim face, so the number of
/// bands shown is the fill fraction × their count.
const OIL_BANDS: usize = 24;
/// Draws the controllers may add to a view: the oil bands, two parts of four cylinders
/// and their anchor collar.
const CONTROL_DRAWS: usize = OIL_BANDS + 9;
/// The oil's faces, just outside the rim's faces (m).
const OIL_HALF_Y_M: f64 = 0.0165;
/// Inner radius of the visual rim (m), as `meshes::flywheel` draws it.
const RIM_INNER_RADIUS_M: f64 = 0.125;
/// Colour of the HFW's oil (linear RGBA).
pub const OIL_RGBA: [f32; 4] = [0.95, 0.45, 0.02, 1.0];
/// Opacity of the hull while the CSM's cylinders are shown inside it.
const CUTAWAY_HULL_ALPHA: f32 = 0.30;
/// The CSM's cylinders in the buoy frame: their height below the deck (m), the share of
/// the hull's radius at that height where they are pinned, barrel length and radii (m).
const CSM_PIN_Z_M: f64 = -0.22;
const CSM_PIN_SHARE: f64 = 0.9;
const CSM_BARREL_M: f64 = 0.26;
const CSM_BARREL_RADIUS_M: f64 = 0.032;
const CSM_ROD_RADIUS_M: f64 = 0.012;

/// The oil bands' (inner, outer) radii, outermost first: the oil fills the channel from
/// its outer wall inwards (the centrifugal field), so at fill f the free surface is at
/// r_f² = r_o² − f·(r_o² − r_i²) and the outermost round(f·N) equal-area bands are oil.
fn oil_band_radii() -> [(f64, f64); OIL_BANDS] {
    let (ro, ri) = (
        meshes::FLYWHEEL_RADIUS_M - 0.001,
        RIM_INNER_RADIUS_M + 0.001,
    );
    let r = |k: usize| (ro * ro - (k as f64 / OIL_BANDS as f64) * (ro * ro - ri * ri)).sqrt();
    std::array::from_fn(|k| (r(k + 1), r(k)))
}

/// How many oil bands a fill fraction shows.
fn oil_bands_shown(fill: f64) -> usize {
    if fill.is_finite() {
        (fill.clamp(0.0, 1.0) * OIL_BANDS as f64).round() as usize
    } else {
        0
    }
}

/// World from a unit cylinder stretched from `a` to `b` with radius `radius`.
fn cylinder_between(a: Point3<f64>, b: Point3<f64>, radius: f64) -> Matrix4<f64> {
    let d = b - a;
    let length = d.norm().max(1e-9);
    let rotation = UnitQuaternion::rotation_between(&Vector3::z(), &(d / length))
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI));
    Isometry3::from_parts(Translation3::from(a.coords), rotation).to_homogeneous()
        * Matrix4::new_nonuniform_scaling(&Vector3::new(radius, radius, length))
}

impl Renderer {
    /// The controllers' draws: the HFW's oil on its chamber (on the rack branch; on the
    /// flywheel where the chamber is the output shaft's flywheel), the CSM's cylinders from
    /// the hull (pinned on the buoy) to a collar on the frame's column at the rest
    /// height, so they are horizontal at rest and tilt as the buoy heaves.
    fn control_draws(
        &self,
        scene: &RunScene,
        s: &Sample,
        pose: &twin::pose::PoseFrame,
        opaque: &mut Vec<(MeshRange, Draw)>,
    ) {
        let plain = |model: Matrix4<f64>, color: [f32; 4], specular: f32| Draw {
            model: mat4(&model),
            color,
            paint: [0.0, 0.0, 0.0, specular],
            marker: [0.0; 4],
        };
        if scene.controls.hfw {
            // The rim the oil fills: the chamber's drum (its flywheel-shaped visual) on the
            // rack branch, else the flywheel.
            let rim = ["hfw_chamber", "flywheel"].iter().find_map(|name| {
                let at = pose.link(name)?;
                let drum = scene
                    .mechanism
                    .link(name)?
                    .visuals
                    .iter()
                    .find(|v| {
                        matches!(&v.shape, VisualShape::Mesh { path, .. }
                            if path.file_stem().is_some_and(|f| f == "flywheel"))
                    })
                    .map_or_else(Isometry3::identity, |v| v.link_from_visual);
                Some(at.world_from_link * drum)
            });
            if let Some(rim) = rim {
                let world = rim.to_homogeneous();
                for band in self
                    .controls
                    .oil_bands
                    .iter()
                    .take(oil_bands_shown(s.hfw_fill_fraction))
                {
                    opaque.push((*band, plain(world, OIL_RGBA, 0.5)));
                }
            }
        }
        if let (Some(force_max_n), Some(buoy)) = (scene.controls.csm_force_max_n, pose.link("buoy"))
        {
            let world = buoy.world_from_link;
            let hull_r = meshes::BUOY_RADIUS_M;
            let pin_r = CSM_PIN_SHARE * (hull_r * hull_r - CSM_PIN_Z_M * CSM_PIN_Z_M).sqrt();
            // The frame's collar, in the buoy frame: the buoy moved up the shaft by l.
            let anchor = Point3::new(0.0, 0.0, CSM_PIN_Z_M - s.buoy_position_m);
            let load = if force_max_n > 0.0 {
                (s.csm_cylinder_force_n / force_max_n).clamp(0.0, 1.0) as f32
            } else {
                0.0
            };
            // Grey at no force to red at the largest.
            let barrel_rgba = [
                0.45 + 0.5 * load,
                0.45 - 0.35 * load,
                0.45 - 0.35 * load,
                1.0,
            ];
            for k in 0..4 {
                let a = 0.5 * PI * k as f64;
                let pin = Point3::new(pin_r * a.cos(), pin_r * a.sin(), CSM_PIN_Z_M);
                let towards = (anchor - pin).normalize();
                let barrel_end = pin + towards * CSM_BARREL_M;
                let to_world = |p: Point3<f64>| world * p;
                opaque.push((
                    self.controls.cylinder,
                    plain(
                        cylinder_between(to_world(pin), to_world(barrel_end), CSM_BARREL_RADIUS_M),
                        barrel_rgba,
                        0.35,
                    ),
                ));
                opaque.push((
                    self.controls.cylinder,
                    plain(
                        cylinder_between(to_world(pin), to_world(anchor), CSM_ROD_RADIUS_M),
                        [0.85, 0.86, 0.88, 1.0],
                        0.6,
                    ),
                ));
            }
            let collar = world * anchor;
            opaque.push((
                self.controls.cylinder,
                plain(
                    cylinder_between(
                        collar - world * Vector3::z() * 0.03,
                        collar + world * Vector3::z() * 0.03,
                        0.045,
                    ),
                    [0.25, 0.25, 0.28, 1.0],
                    0.35,
                ),
            ));
        }
    }
}

/// The water strip's vertices at time `t_s`: elevation from the wave field, normals from
/// its slope.
fn water_vertices(wave: &WaveField, t_s: f64) -> Vec<Vertex> {
    let mut out = Vec::with_capacity(WATER_ROWS * WATER_COLUMNS);
    let dx = 2.0 * WATER_HALF_X_M / (WATER_COLUMNS - 1) as f64;
    let eta: Vec<f64> = (0..WATER_COLUMNS + 2)
        .map(|c| wave.elevation_m(-WATER_HALF_X_M + (c as f64 - 1.0) * dx, t_s))
        .collect();
    for c in 0..WATER_COLUMNS {
        let x = -WATER_HALF_X_M + c as f64 * dx;
        let slope = (eta[c + 2] - eta[c]) / (2.0 * dx);
        let n = Vector3::new(-slope, 0.0, 1.0).normalize();
        let normal = [n.x as f32, n.y as f32, n.z as f32];
        for r in 0..WATER_ROWS {
            let y = -WATER_HALF_Y_M + 2.0 * WATER_HALF_Y_M * r as f64 / (WATER_ROWS - 1) as f64;
            out.push(Vertex {
                pos: [x as f32, y as f32, eta[c + 1] as f32],
                normal,
                tint: 0.0,
            });
        }
    }
    out
}

/// How the HUD prints a number.
#[derive(Debug, Clone, Copy)]
enum HudNumber {
    /// Seven wide, two decimals (the clock).
    Clock,
    /// Signed, three decimals.
    Signed,
    /// Two decimals.
    Plain,
}

/// The HUD's numeric lines: label, signal (value and unit from the signal table), number
/// format, colour.
const HUD_SIGNALS: [(&str, &str, HudNumber, [u8; 3]); 4] = [
    ("t", "time_s", HudNumber::Clock, [255, 255, 255]),
    (
        "wave",
        "wave_elevation_m",
        HudNumber::Signed,
        [170, 210, 255],
    ),
    (
        "buoy",
        "buoy_position_m",
        HudNumber::Signed,
        [255, 200, 140],
    ),
    (
        "power",
        "generated_power_w",
        HudNumber::Plain,
        [200, 255, 200],
    ),
];

/// Draws the HUD of one view at its left edge `x0`.
fn draw_hud(
    rgba: &mut [u8],
    width: usize,
    height: usize,
    x0: usize,
    s: &Sample,
    label: Option<&str>,
    controls: ControlVisuals,
) {
    let size = (height as f32 / 720.0 * 20.0).max(9.0);
    let clutch = |engaged: bool| if engaged { "engaged" } else { "free" };
    let mut lines: Vec<(String, [u8; 3])> = Vec::new();
    if let Some(l) = label {
        lines.push((l.to_string(), [255, 255, 255]));
    }
    for (label, name, format, colour) in HUD_SIGNALS {
        let value = s.get(name).unwrap_or(f64::NAN);
        let unit = twin::signals::signal(name).map_or("", |g| g.unit);
        let number = match format {
            HudNumber::Clock => format!("{value:7.2}"),
            HudNumber::Signed => format!("{value:+.3}"),
            HudNumber::Plain => format!("{value:.2}"),
        };
        lines.push((format!("{label} {number} {unit}"), colour));
    }
    let gold = [255, 190, 40];
    let grey = [200, 200, 200];
    lines.push((
        format!("clutch up {}", clutch(s.clutch_direction > 0)),
        if s.clutch_direction > 0 { gold } else { grey },
    ));
    lines.push((
        format!("clutch down {}", clutch(s.clutch_direction < 0)),
        if s.clutch_direction < 0 { gold } else { grey },
    ));
    let oil = [250, 150, 40];
    if controls.hfw {
        lines.push((
            format!(
                "HFW mass {:.0} kg of {:.0} kg{}",
                s.supplementary_mass_kg,
                s.desired_mass_kg,
                if s.hfw_locked != 0 { ", locked" } else { "" }
            ),
            oil,
        ));
    }
    if controls.csm_force_max_n.is_some() {
        lines.push((
            format!(
                "CSM cylinder {:.0} N of {:.0} N",
                s.csm_cylinder_force_n, s.csm_set_point_n
            ),
            [240, 140, 140],
        ));
    }
    let line_h = text::line_height(size);
    let pad = (size * 0.3).ceil() as usize;
    let w = lines
        .iter()
        .map(|(t, _)| text::width(t, size))
        .max()
        .unwrap_or(0)
        + 2 * pad;
    let h = lines.len() * line_h + 2 * pad;
    let (bx, by) = (x0 + 2 * pad, 2 * pad);
    text::shade_rect(rgba, width, height, [bx, by, w, h]);
    for (i, (t, c)) in lines.iter().enumerate() {
        text::draw(
            rgba,
            width,
            height,
            (bx + pad) as f32,
            (by + pad + i * line_h) as f32,
            size,
            *c,
            t,
        );
    }
}

#[cfg(test)]
mod hud_tests {
    use super::HUD_SIGNALS;

    #[test]
    fn hud_signals_are_rows_of_the_signal_table() {
        for (_, name, _, _) in HUD_SIGNALS {
            assert!(twin::signals::signal(name).is_some(), "{name}");
        }
    }
}
