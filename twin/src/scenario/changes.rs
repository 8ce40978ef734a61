//! Timed changes (`[[changes]]`): from the first step at or after `at_s`, the keys of
//! `set` take their values, as `--set` would have given them from the start.
//!
//! ```toml
//! [[changes]]
//! at_s = 30.0
//! set = { "pto.load_coefficient" = 0.3 }
//! ```
//!
//! Only the keys of [`CHANGE_KEYS`] may change during a run (what a model or a controller
//! can take between two steps: an actuator's set-point, a controller's mode). Each value is
//! checked as `--set` checks it, on the scenario as the changes before it left it; an
//! error names the file, the line of the key in the `[[changes]]` table and what was
//! expected. The changes are applied by `twin::changes` (hooks over the scenario's
//! controllers); a live session from Foxglove writes its changes in this form, so a
//! scenario with them replays it.

use std::path::Path;

use serde::Serialize;

use super::ctx::Ctx;
use super::error::ScenarioError;
use super::keys::line_of_offset;
use super::overrides::{apply_override, Override};
use super::{build, Result, Scenario, StiffnessMode};

/// The keys a timed change (and a live parameter) may set, with what they act on.
pub const CHANGE_KEYS: &[(&str, &str)] = &[
    (
        "pto.load_coefficient",
        "the brake's load coefficient R_u, N·m·s/rad (its actuator)",
    ),
    (
        "frame.tilt_deg",
        "the frame's tilt, degrees: the target of the tilt servo (frame.tilt_servo = true; the frame follows at 1°/s)",
    ),
    (
        "control.stiffness.mode",
        "how the CSM's force is chosen: fixed, auto or seek (not off: the CSM is there from the start or not at all)",
    ),
    (
        "control.stiffness.cylinder_force_n",
        "the cylinder force that fixed holds, N",
    ),
    (
        "control.inertia.mode",
        "how the inertia controller chooses its mass: rule or seek (not locked)",
    ),
    (
        "wave.height_m",
        "a regular wave's height, m (the new wave fades in over one of its periods)",
    ),
    (
        "wave.period_s",
        "a regular wave's period, s (its phase continued at the buoy; needs hydro.radiation = \"memory\")",
    ),
    (
        "wave.significant_height_m",
        "an irregular sea's significant height, m (the components' amplitudes scaled)",
    ),
    (
        "wave.peak_period_s",
        "an irregular sea's peak period, s (the components made anew with the same seed; needs hydro.radiation = \"memory\")",
    ),
    (
        "pto.losses.clutch_drag_torque_n_m",
        "the over-running clutches' drag torque T_sd, N·m (a fault: a clutch that drags)",
    ),
    (
        "pto.losses.bearing_drag_torque_n_m",
        "the output shaft bearings' drag torque T_b0, N·m",
    ),
    (
        "pto.losses.rack_mesh_efficiency",
        "the rack–pinion meshes' efficiency η_r (a worn mesh)",
    ),
    (
        "pto.losses.gear_mesh_efficiency",
        "the gear meshes' efficiency η_g",
    ),
];

/// Whether `key` is a key of the mechanism's losses a running scenario may change.
pub fn is_loss_change_key(key: &str) -> bool {
    matches!(
        key,
        "pto.losses.clutch_drag_torque_n_m"
            | "pto.losses.bearing_drag_torque_n_m"
            | "pto.losses.rack_mesh_efficiency"
            | "pto.losses.gear_mesh_efficiency"
    )
}

/// Whether `key` is a key of the wave a running scenario may change.
pub fn is_wave_change_key(key: &str) -> bool {
    matches!(
        key,
        "wave.height_m" | "wave.period_s" | "wave.significant_height_m" | "wave.peak_period_s"
    )
}

/// Drops from a scenario's table the key that `key` replaces (a regular wave's period
/// given as `frequency_rad_s`, which `wave.period_s` takes the place of), so that a
/// change names the period whichever way the scenario gave it.
pub fn drop_replaced(table: &mut toml::Table, key: &str) {
    if key == "wave.period_s" {
        if let Some(toml::Value::Table(wave)) = table.get_mut("wave") {
            wave.remove("frequency_rad_s");
        }
    }
}

/// The rate the tilt servo moves its target at after a change of `frame.tilt_deg`, rad/s
/// (1°/s: the rig's tilt actuator is a slow screw jack; a step of the target would be a
/// blow on the frame).
pub const TILT_CHANGE_RATE_RAD_S: f64 = 0.017_453_292_519_943_295;

/// One timed change (a `[[changes]]` table).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    /// When it applies: at the first step that starts at or after it, s.
    pub at_s: f64,
    /// The keys and their values, as `--set` takes them.
    pub set: Vec<(String, toml::Value)>,
}

impl Change {
    /// The change as `--set` overrides (`key=value`).
    pub fn overrides(&self) -> Vec<String> {
        self.set.iter().map(|(k, v)| format!("{k}={v}")).collect()
    }

    /// The change as a `[[changes]]` table of a scenario file (TOML text).
    pub fn to_toml(&self) -> String {
        let set: Vec<String> = self
            .set
            .iter()
            .map(|(k, v)| format!("{:?} = {v}", k))
            .collect();
        format!(
            "[[changes]]\nat_s = {}\nset = {{ {} }}\n",
            toml::Value::Float(self.at_s),
            set.join(", ")
        )
    }
}

/// Whether a change of `key` from `before` to `after` can be taken by a running scenario
/// (the controllers that exist stay; a tilt change needs the servo). The message says
/// what is expected.
pub fn check_change(
    before: &Scenario,
    after: &Scenario,
    key: &str,
) -> std::result::Result<(), String> {
    if !CHANGE_KEYS.iter().any(|(k, _)| *k == key) {
        let keys: Vec<&str> = CHANGE_KEYS.iter().map(|(k, _)| *k).collect();
        return Err(format!(
            "cannot change during a run; expected one of {}",
            keys.join(", ")
        ));
    }
    match key {
        k if is_loss_change_key(k)
            && (!after.pto.enabled || after.pto.linear_damping_n_s_m.is_some()) =>
        {
            Err("this scenario has no mechanism (pto.enabled = false or a linear damper): there are no mechanism losses to change".into())
        }
        "pto.load_coefficient" if !after.pto.enabled || after.pto.linear_damping_n_s_m.is_some() => {
            Err("this scenario has no brake (pto.enabled = false or a linear damper): there is no load coefficient to change".into())
        }
        "frame.tilt_deg" if !after.frame.tilt_servo => Err(
            "a change of the tilt needs the frame on its servo: set frame.tilt_servo = true \
             (the tilt actuator)"
                .into(),
        ),
        "control.stiffness.mode" | "control.stiffness.cylinder_force_n"
            if before.control.stiffness.mode == StiffnessMode::Off =>
        {
            Err("the CSM is not in this run (control.stiffness.mode = \"off\" from the start)".into())
        }
        "control.stiffness.mode" if after.control.stiffness.mode == StiffnessMode::Off => Err(
            "expected fixed, auto or seek: the CSM stays in the run once it is there".into(),
        ),
        "control.inertia.mode"
            if !before.control.inertia.enabled
                || before.control.inertia.mode == super::InertiaMode::Locked =>
        {
            Err("the inertia controller is not in this run (control.inertia disabled or locked from the start)".into())
        }
        "control.inertia.mode" if after.control.inertia.mode == super::InertiaMode::Locked => {
            Err("expected rule or seek: the controller stays in the run once it is there".into())
        }
        k if is_wave_change_key(k) => check_wave_change(after, k),
        _ => Ok(()),
    }
}

/// Whether the running scenario `after` can take a change of the wave's `key`: the
/// models' wave tables are made anew for it, which the mesh's Froude–Krylov force (its
/// own wave, integrated under the surface) and constant radiation coefficients (taken at
/// the first wave's frequency) cannot follow for a new period.
fn check_wave_change(after: &Scenario, key: &str) -> std::result::Result<(), String> {
    if after.hydro.froude_krylov == super::FroudeKrylov::Mesh {
        return Err(
            "the mesh Froude–Krylov force cannot follow a change of the wave (it is \
             integrated under the wave the run started with): expected \
             hydro.froude_krylov = \"linear\""
                .into(),
        );
    }
    let period = matches!(key, "wave.period_s" | "wave.peak_period_s");
    if period && after.hydro.radiation == super::Radiation::Constant {
        return Err(
            "the constant radiation coefficients are taken at the wave's frequency when the \
             run starts: a change of the period needs hydro.radiation = \"memory\""
                .into(),
        );
    }
    Ok(())
}

/// Where a `[[changes]]` table is written: its header's line, and the line of each key
/// (`at_s`, and each key of `set` by its dotted name).
type TableLines = (Option<usize>, Vec<(String, usize)>);

/// The lines of the `[[changes]]` tables in the text.
fn lines_of(text: &str) -> Vec<TableLines> {
    let mut out = Vec::new();
    let Ok(doc) = toml_edit::ImDocument::parse(text) else {
        return out;
    };
    let Some(arr) = doc.get("changes").and_then(|i| i.as_array_of_tables()) else {
        return out;
    };
    fn walk(
        text: &str,
        t: &dyn toml_edit::TableLike,
        prefix: &str,
        out: &mut Vec<(String, usize)>,
    ) {
        for (k, item) in t.iter() {
            let dotted = if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            };
            if let Some(span) = t.get_key_value(k).and_then(|(key, _)| key.span()) {
                out.push((dotted.clone(), line_of_offset(text, span.start)));
            }
            if let Some(sub) = item.as_table_like() {
                walk(text, sub, &dotted, out);
            }
        }
    }
    for t in arr.iter() {
        let header = t.span().map(|s| line_of_offset(text, s.start));
        let mut keys = Vec::new();
        walk(text, t, "", &mut keys);
        out.push((header, keys));
    }
    out
}

/// Flattens a `set` table into dotted keys (`{ "pto.load_coefficient" = 0.3 }` and
/// `{ pto = { load_coefficient = 0.3 } }` alike).
fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => flatten(&key, sub, out),
            v => out.push((key, v.clone())),
        }
    }
}

/// Reads and checks the `[[changes]]` item of a scenario whose other tables are `table`
/// (built as `base`).
pub(super) fn read(
    ctx: &Ctx,
    text: &str,
    table: &toml::Table,
    origin: Option<&Path>,
    base: &Scenario,
    item: &toml::Value,
) -> Result<Vec<Change>> {
    let lines = lines_of(text);
    let line_of = |i: usize, key: &str| -> Option<usize> {
        let (header, keys) = lines.get(i)?;
        let key = key.strip_prefix("changes.").unwrap_or(key);
        keys.iter()
            .find(|(k, _)| {
                k == key || k.ends_with(&format!(".{key}")) || k == &format!("set.{key}")
            })
            .map(|(_, l)| *l)
            .or(*header)
    };
    let err = |i: usize, key: &str, message: String| ScenarioError::Invalid {
        origin: ctx.origin.clone(),
        line: line_of(i, key),
        key: key.to_string(),
        set: None,
        message,
    };
    let Some(entries) = item.as_array() else {
        return Err(err(
            0,
            "changes",
            "expected [[changes]] tables, each with at_s = seconds and set = { \"key\" = value }"
                .into(),
        ));
    };
    let mut changes = Vec::with_capacity(entries.len());
    for (i, entry) in entries.iter().enumerate() {
        let Some(t) = entry.as_table() else {
            return Err(err(
                i,
                "changes",
                "expected a table with at_s = seconds and set = { \"key\" = value }".into(),
            ));
        };
        if let Some(k) = t.keys().find(|k| *k != "at_s" && *k != "set") {
            return Err(err(
                i,
                &format!("changes.{k}"),
                format!("unknown key {k:?} in [[changes]]; expected at_s and set"),
            ));
        }
        let at_s = match t.get("at_s") {
            Some(toml::Value::Float(x)) => *x,
            Some(toml::Value::Integer(n)) => *n as f64,
            Some(v) => {
                return Err(err(
                    i,
                    "changes.at_s",
                    format!("expected the time of the change in seconds, a number ≥ 0; got {v}"),
                ))
            }
            None => {
                return Err(err(
                    i,
                    "changes.at_s",
                    "missing: expected the time of the change in seconds, a number ≥ 0".into(),
                ))
            }
        };
        let duration = base.simulation.duration_s;
        if !(at_s.is_finite() && (0.0..=duration).contains(&at_s)) {
            return Err(err(
                i,
                "changes.at_s",
                format!(
                    "expected the time of the change in seconds, 0 ≤ at_s ≤ simulation.duration_s = {duration}; got {at_s}"
                ),
            ));
        }
        let set = match t.get("set") {
            Some(toml::Value::Table(s)) if !s.is_empty() => {
                let mut out = Vec::new();
                flatten("", s, &mut out);
                out
            }
            _ => {
                return Err(err(
                    i,
                    "changes.set",
                    "expected set = { \"key\" = value, … } with at least one key".into(),
                ))
            }
        };
        changes.push((i, Change { at_s, set }));
    }
    changes.sort_by(|a, b| a.1.at_s.total_cmp(&b.1.at_s));
    // Each change checked on the scenario the changes before it left.
    let mut now_table = table.clone();
    let mut now = base.clone();
    for (i, change) in &changes {
        for (key, value) in &change.set {
            let ov = Override {
                text: format!("{key}={value}"),
                key: key.clone(),
                path: key.split('.').map(str::to_string).collect(),
                value: value.clone(),
            };
            if !CHANGE_KEYS.iter().any(|(k, _)| k == key) {
                let keys: Vec<&str> = CHANGE_KEYS.iter().map(|(k, _)| *k).collect();
                return Err(err(
                    *i,
                    key,
                    format!(
                        "cannot change during a run; expected one of {}",
                        keys.join(", ")
                    ),
                ));
            }
            let check = Ctx {
                origin: ctx.origin.clone(),
                lines: ctx.lines.clone(),
                overrides: vec![ov.clone()],
            };
            drop_replaced(&mut now_table, key);
            apply_override(&check, &mut now_table, &ov)?;
            let after = build(&check, &now_table, origin).map_err(|e| match e {
                ScenarioError::Invalid {
                    key: k, message, ..
                } if k == *key => err(*i, key, message),
                ScenarioError::Invalid {
                    key: k, message, ..
                } => err(*i, key, format!("{k}: {message}")),
                other => other,
            })?;
            check_change(&now, &after, key).map_err(|m| err(*i, key, m))?;
            now = after;
        }
    }
    Ok(changes.into_iter().map(|(_, c)| c).collect())
}
