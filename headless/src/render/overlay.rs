//! What the renderer draws over the scene for an engineer's review, each part switchable
//! (`--overlay forces,events,chart`):
//!
//! - **forces**: arrows, scaled and labelled with value and unit, for the hydrodynamic
//!   force on the buoy (excitation + radiation + drag, along the shaft), the rack mesh
//!   force (the PTO force on the shaft, `pto_force_n`, at the rack between the pinions)
//!   and the torque through the engaged clutch (`clutch_torque_n_m`, along the drive
//!   gear's axis, right-hand rule). One scale per run for the forces (0.6 m for the
//!   1-2-5 ceiling of the largest of either over the run) and one for the torque
//!   (0.25 m), so an arrow's length is proportional to the value it labels.
//! - **events**: backlash impacts (a mesh of mechanism.csv closing after it was open:
//!   its force turning non-zero), end-stop contacts, and clutch engagements and releases
//!   (`clutch_direction` changing), flashed as a ring on the part for 0.25 s either side.
//! - **chart**: a strip chart of generated power and flywheel speed over the last 6 s.
//!
//! The signals are the models' (signal table, mechanism.csv); nothing is recomputed here.
//! Projection to pixels happens on the render thread ([`frame_items`]); drawing on the
//! CPU afterwards ([`draw`]), with the text of `text.rs`.

use nalgebra::{Matrix4, Point3, Vector3, Vector4};
use twin::run::Sample;
use twin::signals::MechanismState;

use super::text;

/// One switchable overlay.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Overlay {
    /// Force and torque arrows.
    Forces,
    /// Impacts and clutch engage/release flashed on the part.
    Events,
    /// Strip chart of power and flywheel speed.
    Chart,
}

/// The overlays that are on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Overlays {
    /// Force and torque arrows.
    pub forces: bool,
    /// Event flashes.
    pub events: bool,
    /// Strip chart.
    pub chart: bool,
}

impl Overlays {
    /// From a list of `--overlay` values.
    pub fn of(list: &[Overlay]) -> Self {
        Self {
            forces: list.contains(&Overlay::Forces),
            events: list.contains(&Overlay::Events),
            chart: list.contains(&Overlay::Chart),
        }
    }

    /// Whether any is on.
    pub fn any(&self) -> bool {
        self.forces || self.events || self.chart
    }
}

/// Kinds of events (also the values of `--around`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EventKind {
    /// A backlash impact of a mesh or an end-stop contact.
    Impact,
    /// A clutch engaging.
    Engage,
    /// A clutch releasing.
    Release,
}

/// An event of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// When (s): the first sample at which it shows.
    pub time_s: f64,
    /// What.
    pub kind: EventKind,
    /// The link it is flashed on.
    pub link: &'static str,
    /// Its label.
    pub label: &'static str,
}

/// Links of the four meshes of [`MechanismState::mesh_force_n`] and their labels.
const MESHES: [(&str, &str); 4] = [
    ("pinion_up", "impact: rack–pinion up"),
    ("pinion_down", "impact: rack–pinion down"),
    ("drive_gear_up", "impact: gear mesh up"),
    ("drive_gear_down", "impact: gear mesh down"),
];

/// The events of a run, in time order: from its samples (clutch changes, end-stop
/// contacts) and its mechanism states (mesh impacts; one per sample, as the models write
/// them, or none).
pub fn events(samples: &[Sample], mechanism: &[MechanismState]) -> Vec<Event> {
    let mut out = Vec::new();
    for k in 1..samples.len() {
        let (a, b) = (&samples[k - 1], &samples[k]);
        let t = b.time_s;
        if a.clutch_direction != b.clutch_direction {
            if a.clutch_direction != 0 {
                let up = a.clutch_direction > 0;
                out.push(Event {
                    time_s: t,
                    kind: EventKind::Release,
                    link: if up {
                        "drive_gear_up"
                    } else {
                        "drive_gear_down"
                    },
                    label: if up {
                        "release: clutch up"
                    } else {
                        "release: clutch down"
                    },
                });
            }
            if b.clutch_direction != 0 {
                let up = b.clutch_direction > 0;
                out.push(Event {
                    time_s: t,
                    kind: EventKind::Engage,
                    link: if up {
                        "drive_gear_up"
                    } else {
                        "drive_gear_down"
                    },
                    label: if up {
                        "engage: clutch up"
                    } else {
                        "engage: clutch down"
                    },
                });
            }
        }
        if a.end_stop_force_n == 0.0 && b.end_stop_force_n != 0.0 {
            out.push(Event {
                time_s: t,
                kind: EventKind::Impact,
                link: "buoy",
                label: "impact: end-stop",
            });
        }
        if let (Some(ma), Some(mb)) = (mechanism.get(k - 1), mechanism.get(k)) {
            for (m, (link, label)) in MESHES.iter().enumerate() {
                if ma.mesh_force_n[m] == 0.0 && mb.mesh_force_n[m] != 0.0 {
                    out.push(Event {
                        time_s: t,
                        kind: EventKind::Impact,
                        link,
                        label,
                    });
                }
            }
        }
    }
    out
}

/// The 1-2-5 ceiling of `x` (> 0), e.g. 730 → 1000, 0.3 → 0.5.
pub fn nice_ceiling(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let e = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * e)
        .find(|v| *v >= x * (1.0 - 1e-12))
        .unwrap_or(10.0 * e)
}

/// The hydrodynamic force on the buoy along the shaft (N): excitation + radiation +
/// drag, as the model reported them.
pub fn hydrodynamic_force_n(s: &Sample) -> f64 {
    s.excitation_force_n + s.radiation_force_n + s.drag_force_n
}

/// Arrow lengths: metres of arrow per newton and per newton-metre.
const FORCE_ARROW_M: f64 = 0.6;
const TORQUE_ARROW_M: f64 = 0.25;
/// How long an event is flashed either side of it (s).
pub const FLASH_S: f64 = 0.25;
/// Span of the strip chart (s).
const CHART_S: f64 = 6.0;

/// What a run's overlays need beyond the sample: the events, the arrows' scales and the
/// strip chart's history.
#[derive(Debug, Clone, Default)]
pub struct RunOverlay {
    /// The run's events in time order.
    pub events: Vec<Event>,
    /// The force that draws [`FORCE_ARROW_M`] of arrow (N).
    pub force_ref_n: f64,
    /// The torque that draws [`TORQUE_ARROW_M`] of arrow (N·m).
    pub torque_ref_n_m: f64,
    /// (time, generated power, flywheel speed) of every sample.
    history: Vec<[f64; 3]>,
    power_ref_w: f64,
    speed_ref_rad_s: f64,
}

impl RunOverlay {
    /// From a run's samples and mechanism states.
    pub fn new(samples: &[Sample], mechanism: &[MechanismState]) -> Self {
        let max = |f: &dyn Fn(&Sample) -> f64| {
            samples
                .iter()
                .map(|s| f(s).abs())
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max)
        };
        let force = max(&hydrodynamic_force_n).max(max(&|s| s.pto_force_n));
        Self {
            events: events(samples, mechanism),
            force_ref_n: nice_ceiling(force),
            torque_ref_n_m: nice_ceiling(max(&|s| s.clutch_torque_n_m)),
            history: samples
                .iter()
                .map(|s| [s.time_s, s.generated_power_w, s.flywheel_speed_rad_s])
                .collect(),
            power_ref_w: nice_ceiling(max(&|s| s.generated_power_w)),
            speed_ref_rad_s: nice_ceiling(max(&|s| s.flywheel_speed_rad_s)),
        }
    }

    /// Arrow length for a force (m).
    pub fn force_arrow_m(&self, force_n: f64) -> f64 {
        FORCE_ARROW_M * force_n / self.force_ref_n
    }

    /// Arrow length for a torque (m).
    pub fn torque_arrow_m(&self, torque_n_m: f64) -> f64 {
        TORQUE_ARROW_M * torque_n_m / self.torque_ref_n_m
    }
}

/// Colours of the arrows (sRGB): hues the scene does not use, so they can be found in a
/// frame.
pub const HYDRO_RGB: [u8; 3] = [0, 230, 255];
/// Rack mesh force.
pub const RACK_RGB: [u8; 3] = [255, 0, 200];
/// Clutch torque.
pub const TORQUE_RGB: [u8; 3] = [120, 255, 0];
const IMPACT_RGB: [u8; 3] = [255, 40, 20];
const ENGAGE_RGB: [u8; 3] = [255, 210, 0];
const RELEASE_RGB: [u8; 3] = [140, 200, 255];

/// An arrow in pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Arrow {
    /// Tail and tip (px).
    pub from: [f64; 2],
    /// Tip.
    pub to: [f64; 2],
    /// Colour.
    pub rgb: [u8; 3],
    /// Label at the tip.
    pub label: String,
}

/// A flashed ring in pixels.
#[derive(Debug, Clone, PartialEq)]
struct Flash {
    centre: [f64; 2],
    radius: f64,
    strength: f64,
    rgb: [u8; 3],
    label: &'static str,
}

/// The strip chart's window: (time, power, speed) normalised to 0..1.
#[derive(Debug, Clone, PartialEq)]
struct Chart {
    now_s: f64,
    points: Vec<[f64; 3]>,
    power_ref_w: f64,
    speed_ref_rad_s: f64,
    power_w: f64,
    speed_rad_s: f64,
}

/// The overlays of one view of one frame, in pixels.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameItems {
    /// Arrows.
    pub arrows: Vec<Arrow>,
    flashes: Vec<Flash>,
    chart: Option<Chart>,
}

/// Projects a world point to the pixels of a viewport; `None` behind the camera.
fn project(view_proj: &Matrix4<f64>, viewport: [u32; 4], p: Point3<f64>) -> Option<[f64; 2]> {
    let c = view_proj * Vector4::new(p.x, p.y, p.z, 1.0);
    if c.w <= 1e-6 {
        return None;
    }
    let (x, y) = (c.x / c.w, c.y / c.w);
    Some([
        f64::from(viewport[0]) + 0.5 * (x + 1.0) * f64::from(viewport[2]),
        f64::from(viewport[1]) + 0.5 * (1.0 - y) * f64::from(viewport[3]),
    ])
}

/// The overlays of a view: `pose` of the sample, the camera's `view_proj`.
pub fn frame_items(
    on: Overlays,
    run: &RunOverlay,
    s: &Sample,
    pose: &twin::pose::PoseFrame,
    view_proj: &Matrix4<f64>,
    viewport: [u32; 4],
) -> FrameItems {
    let mut out = FrameItems::default();
    let at = |link: &str, local: Vector3<f64>| {
        pose.link(link)
            .map(|l| l.world_from_link * Point3::from(local))
    };
    let frame_rot = pose
        .link("tilt_frame")
        .map(|l| l.world_from_link.rotation)
        .unwrap_or_default();
    let shaft = frame_rot * Vector3::z();
    let px = |p: Point3<f64>| project(view_proj, viewport, p);
    let mut arrow = |base: Option<Point3<f64>>, dir: Vector3<f64>, rgb, label: String| {
        if let Some(b) = base {
            if let (Some(from), Some(to)) = (px(b), px(b + dir)) {
                out.arrows.push(Arrow {
                    from,
                    to,
                    rgb,
                    label,
                });
            }
        }
    };
    if on.forces {
        let f_h = hydrodynamic_force_n(s);
        arrow(
            at("buoy", Vector3::new(-0.35, 0.0, 0.0)),
            shaft * run.force_arrow_m(f_h),
            HYDRO_RGB,
            format!("hydrodynamic {f_h:.0} N"),
        );
        let pinion_z = pose
            .link("pinion_up")
            .zip(pose.link("buoy"))
            .map(|(p, b)| {
                (b.world_from_link.inverse() * p.world_from_link)
                    .translation
                    .z
            })
            .unwrap_or(0.8);
        arrow(
            at("buoy", Vector3::new(0.0, -0.03, pinion_z)),
            shaft * run.force_arrow_m(s.pto_force_n),
            RACK_RGB,
            format!("rack mesh {:.0} N", s.pto_force_n),
        );
        if s.clutch_direction != 0 {
            let (link, name) = if s.clutch_direction > 0 {
                ("drive_gear_up", "up")
            } else {
                ("drive_gear_down", "down")
            };
            arrow(
                at(link, Vector3::zeros()),
                frame_rot * Vector3::y() * run.torque_arrow_m(s.clutch_torque_n_m),
                TORQUE_RGB,
                format!("clutch {name} {:.2} N·m", s.clutch_torque_n_m),
            );
        }
    }
    if on.events {
        let lo = run
            .events
            .partition_point(|e| e.time_s < s.time_s - FLASH_S);
        for e in run.events[lo..]
            .iter()
            .take_while(|e| e.time_s <= s.time_s + FLASH_S)
        {
            let Some(centre) = at(e.link, Vector3::zeros()).and_then(px) else {
                continue;
            };
            let radius = f64::from(viewport[3]) * if e.link == "buoy" { 0.12 } else { 0.05 };
            out.flashes.push(Flash {
                centre,
                radius,
                strength: 1.0 - (e.time_s - s.time_s).abs() / FLASH_S,
                rgb: match e.kind {
                    EventKind::Impact => IMPACT_RGB,
                    EventKind::Engage => ENGAGE_RGB,
                    EventKind::Release => RELEASE_RGB,
                },
                label: e.label,
            });
        }
    }
    if on.chart && !run.history.is_empty() {
        let lo = run.history.partition_point(|h| h[0] < s.time_s - CHART_S);
        let hi = run.history.partition_point(|h| h[0] <= s.time_s);
        out.chart = Some(Chart {
            now_s: s.time_s,
            points: run.history[lo..hi].to_vec(),
            power_ref_w: run.power_ref_w,
            speed_ref_rad_s: run.speed_ref_rad_s,
            power_w: s.generated_power_w,
            speed_rad_s: s.flywheel_speed_rad_s,
        });
    }
    out
}

/// An RGBA canvas.
struct Canvas<'a> {
    rgba: &'a mut [u8],
    width: usize,
    height: usize,
    clip: [usize; 4],
}

impl Canvas<'_> {
    /// Blends `rgb` into pixel (x, y) by `a`.
    fn blend(&mut self, x: i64, y: i64, rgb: [u8; 3], a: f64) {
        let [cx, cy, cw, ch] = self.clip;
        if x < cx as i64 || y < cy as i64 || x >= (cx + cw) as i64 || y >= (cy + ch) as i64 {
            return;
        }
        if x as usize >= self.width || y as usize >= self.height || a <= 0.0 {
            return;
        }
        let o = (y as usize * self.width + x as usize) * 4;
        let a = a.min(1.0);
        for (k, c) in rgb.iter().enumerate() {
            let d = f64::from(self.rgba[o + k]);
            self.rgba[o + k] = (d + (f64::from(*c) - d) * a).round() as u8;
        }
    }

    /// A segment of width `w` px, anti-aliased by distance.
    fn line(&mut self, a: [f64; 2], b: [f64; 2], w: f64, rgb: [u8; 3], alpha: f64) {
        let h = 0.5 * w;
        let (x0, x1) = (a[0].min(b[0]) - h - 1.0, a[0].max(b[0]) + h + 1.0);
        let (y0, y1) = (a[1].min(b[1]) - h - 1.0, a[1].max(b[1]) + h + 1.0);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = (dx * dx + dy * dy).max(1e-12);
        for y in y0.floor() as i64..=y1.ceil() as i64 {
            for x in x0.floor() as i64..=x1.ceil() as i64 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let t = (((px - a[0]) * dx + (py - a[1]) * dy) / len2).clamp(0.0, 1.0);
                let (qx, qy) = (a[0] + t * dx - px, a[1] + t * dy - py);
                let d = (qx * qx + qy * qy).sqrt();
                self.blend(x, y, rgb, alpha * (h + 0.5 - d).clamp(0.0, 1.0));
            }
        }
    }

    /// A filled triangle (no anti-aliasing: its edges are short).
    fn triangle(&mut self, p: [[f64; 2]; 3], rgb: [u8; 3]) {
        let x0 = p.iter().map(|q| q[0]).fold(f64::MAX, f64::min).floor() as i64;
        let x1 = p.iter().map(|q| q[0]).fold(f64::MIN, f64::max).ceil() as i64;
        let y0 = p.iter().map(|q| q[1]).fold(f64::MAX, f64::min).floor() as i64;
        let y1 = p.iter().map(|q| q[1]).fold(f64::MIN, f64::max).ceil() as i64;
        let edge = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
            (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        };
        let area = edge(p[0], p[1], p[2]);
        if area.abs() < 1e-9 {
            return;
        }
        for y in y0..=y1 {
            for x in x0..=x1 {
                let q = [x as f64 + 0.5, y as f64 + 0.5];
                let (w0, w1, w2) = (
                    edge(p[1], p[2], q) / area,
                    edge(p[2], p[0], q) / area,
                    edge(p[0], p[1], q) / area,
                );
                if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                    self.blend(x, y, rgb, 1.0);
                }
            }
        }
    }

    fn label(&mut self, x: f64, y: f64, size: f32, rgb: [u8; 3], t: &str) {
        let (w, h) = (text::width(t, size), text::line_height(size));
        let (x, y) = (x.max(0.0) as usize, y.max(0.0) as usize);
        text::shade_rect(self.rgba, self.width, self.height, [x, y, w + 6, h + 2]);
        text::draw(
            self.rgba,
            self.width,
            self.height,
            x as f32 + 3.0,
            y as f32 + 1.0,
            size,
            rgb,
            t,
        );
    }
}

/// Draws a view's overlays onto the frame, inside the view's rectangle `clip`.
pub fn draw(rgba: &mut [u8], width: usize, height: usize, clip: [usize; 4], items: &FrameItems) {
    let scale = (clip[3] as f64 / 720.0).max(0.25);
    let size = (18.0 * scale).max(9.0) as f32;
    let mut c = Canvas {
        rgba,
        width,
        height,
        clip,
    };
    for f in &items.flashes {
        let n = 96;
        let ring = |k: usize| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            [
                f.centre[0] + f.radius * a.cos(),
                f.centre[1] + f.radius * a.sin(),
            ]
        };
        for k in 0..n {
            c.line(ring(k), ring(k + 1), 5.0 * scale, f.rgb, f.strength);
        }
        c.label(
            f.centre[0] + f.radius,
            f.centre[1] - f.radius,
            size,
            f.rgb,
            f.label,
        );
    }
    for a in &items.arrows {
        let (dx, dy) = (a.to[0] - a.from[0], a.to[1] - a.from[1]);
        let len = (dx * dx + dy * dy).sqrt();
        let w = 4.0 * scale;
        if len >= 1.0 {
            let (ux, uy) = (dx / len, dy / len);
            let head = (14.0 * scale).min(0.5 * len);
            let base = [a.to[0] - ux * head, a.to[1] - uy * head];
            c.line(a.from, base, w, a.rgb, 1.0);
            let (nx, ny) = (-uy * 0.45 * head, ux * 0.45 * head);
            c.triangle(
                [
                    a.to,
                    [base[0] + nx, base[1] + ny],
                    [base[0] - nx, base[1] - ny],
                ],
                a.rgb,
            );
        }
        c.label(
            a.to[0] + 6.0,
            a.to[1] - 0.5 * f64::from(size),
            size,
            [255, 255, 255],
            &a.label,
        );
    }
    if let Some(ch) = &items.chart {
        draw_chart(&mut c, clip, ch, scale, size);
    }
}

/// The strip chart in the view's lower right corner.
fn draw_chart(c: &mut Canvas<'_>, clip: [usize; 4], ch: &Chart, scale: f64, size: f32) {
    let (w, h) = (0.34 * clip[2] as f64, 0.22 * clip[3] as f64);
    let pad = 10.0 * scale;
    let (x0, y0) = (
        (clip[0] + clip[2]) as f64 - w - pad,
        (clip[1] + clip[3]) as f64 - h - pad,
    );
    text::shade_rect(
        c.rgba,
        c.width,
        c.height,
        [x0 as usize, y0 as usize, w as usize, h as usize],
    );
    let lh = text::line_height(size) as f64;
    let (px0, px1) = (x0 + pad, x0 + w - pad);
    let (py0, py1) = (y0 + 2.0 * lh + pad, y0 + h - pad);
    let xy = |t: f64, v: f64| {
        [
            px0 + (px1 - px0) * (1.0 - (ch.now_s - t) / CHART_S),
            py1 - (py1 - py0) * v.clamp(0.0, 1.0),
        ]
    };
    let grey = [150, 150, 150];
    c.line([px0, py1], [px1, py1], 1.0, grey, 1.0);
    c.line([px1, py0], [px1, py1], 1.0, grey, 1.0);
    let power_rgb = [120, 255, 120];
    let speed_rgb = [255, 170, 60];
    for (k, rgb, r) in [
        (1, power_rgb, ch.power_ref_w),
        (2, speed_rgb, ch.speed_ref_rad_s),
    ] {
        for pair in ch.points.windows(2) {
            let a = xy(pair[0][0], pair[0][k] / r);
            let b = xy(pair[1][0], pair[1][k] / r);
            c.line(a, b, 2.0 * scale, rgb, 1.0);
        }
    }
    let mut put = |row: f64, rgb: [u8; 3], t: String| {
        text::draw(
            c.rgba,
            c.width,
            c.height,
            (x0 + pad) as f32,
            (y0 + pad * 0.5 + row * lh) as f32,
            size,
            rgb,
            &t,
        );
    };
    put(
        0.0,
        power_rgb,
        format!("power {:.1} W (0–{} W)", ch.power_w, ch.power_ref_w),
    );
    put(
        1.0,
        speed_rgb,
        format!(
            "flywheel {:.1} rad/s (0–{} rad/s), last {CHART_S:.0} s",
            ch.speed_rad_s, ch.speed_ref_rad_s
        ),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ceilings() {
        assert_eq!(nice_ceiling(730.0), 1000.0);
        assert_eq!(nice_ceiling(0.3), 0.5);
        assert_eq!(nice_ceiling(200.0), 200.0);
        assert_eq!(nice_ceiling(0.0), 1.0);
    }

    #[test]
    fn events_follow_the_clutch_and_the_meshes() {
        let mk = |t: f64, dir: i8| Sample {
            time_s: t,
            clutch_direction: dir,
            ..Sample::default()
        };
        let samples = [mk(0.0, 0), mk(0.1, 1), mk(0.2, 1), mk(0.3, -1), mk(0.4, 0)];
        let mut mech = vec![MechanismState::default(); 5];
        mech[1].mesh_force_n[0] = 10.0;
        mech[2].mesh_force_n[0] = 0.0;
        mech[3].mesh_force_n[0] = -5.0;
        let e = events(&samples, &mech);
        let of = |k: EventKind| {
            e.iter()
                .filter(|x| x.kind == k)
                .map(|x| x.time_s)
                .collect::<Vec<_>>()
        };
        assert_eq!(of(EventKind::Engage), vec![0.1, 0.3]);
        assert_eq!(of(EventKind::Release), vec![0.3, 0.4]);
        assert_eq!(of(EventKind::Impact), vec![0.1, 0.3]);
    }
}
