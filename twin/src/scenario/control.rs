//! Resonance control (`[control]`, `[control.inertia]`): which controllers run.

use serde::{Deserialize, Serialize};

use super::ctx::{non_negative, positive, Ctx};
use super::hydraulic_params::{CsmParams, EhaParams, HfwChamberParams};
use super::raw::RawControl;
use super::Result;

/// The controllers of a run (`[control]`); none by default (the passive rig).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Control {
    /// The supplementary-inertia controller, HFW-EHA (`[control.inertia]`).
    pub inertia: InertiaControl,
    /// The control stiffness mechanism, CSM (`[control.stiffness]`).
    pub stiffness: StiffnessControl,
}

/// How the CSM's cylinder force is chosen (`control.stiffness.mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StiffnessMode {
    /// No CSM (`"off"`, the default).
    #[default]
    Off,
    /// The cylinder force `control.stiffness.cylinder_force_n`, held (`"fixed"`).
    Fixed,
    /// The force that brings the natural frequency to the identified wave's (`"auto"`).
    Auto,
    /// The force that the measured result says is best (`"seek"`): perturb-and-observe
    /// on the mean generated power net of the pump work over whole identified wave
    /// periods, from `cylinder_force_n`, within the unit's force range.
    Seek,
}

/// The control stiffness mechanism (`[control.stiffness]`, MODEL.md §7).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StiffnessControl {
    /// `off`, `fixed`, `auto` or `seek`.
    pub mode: StiffnessMode,
    /// The force along each cylinder that `fixed` holds and `seek` starts from, N (≥ 0,
    /// default 0; the study's cases 0 / 500 / 1000 N).
    pub cylinder_force_n: f64,
    /// The cylinders and their pressure unit (`[control.stiffness.unit]`).
    pub unit: CsmParams,
}

/// How the supplementary-inertia controller chooses its mass (`control.inertia.mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InertiaMode {
    /// MODEL.md §6's rule, m_s = S/ω² − (M + A) at the identified frequency, within the
    /// chamber's reach and the stroke margin (`"rule"`, the default).
    #[default]
    Rule,
    /// The mass that the measured result says is best (`"seek"`): perturb-and-observe on
    /// the mean generated power net of the pump work over whole identified wave periods,
    /// within the chamber's reach and the stroke margin.
    Seek,
    /// The chamber held at its empty inertia (`control.inertia.chamber.inertia_empty_kg_m2`)
    /// with the EHA off and no pump work (`"locked"`): the uncontrolled rig with its HFW,
    /// and a fixed inertia to search over with `wec optimize`.
    Locked,
}

/// Where the HFW sits in the mechanism (`control.inertia.branch`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HfwBranchPlace {
    /// On its own pinion, always meshed with the rack, before the rectifier (`"rack"`,
    /// the default; the study's layout, MODEL.md §6): it turns both ways with the buoy
    /// and is mass m_s = I·(k_h/r_h)² in every phase of the motion.
    #[default]
    Rack,
    /// In place of the conventional flywheel, on the output shaft behind the one-way
    /// clutches (`"output"`): the layout of the twin's earlier releases, kept to compare
    /// with; its inertia counts only while a clutch is engaged.
    Output,
}

/// The supplementary-inertia controller (`[control.inertia]`, MODEL.md §6).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InertiaControl {
    /// Whether it runs (`control.inertia.enabled`, default false).
    pub enabled: bool,
    /// How it chooses the mass (`rule` or `seek`, default `rule`).
    pub mode: InertiaMode,
    /// How often the desired mass is re-chosen from the identified wave, s (> 0,
    /// default 2): the identifier's estimate moves slowly, and the mass loop between
    /// updates tracks a steady target.
    pub update_interval_s: f64,
    /// The controller's sample period, s (> 0, default 0.005: 200 Hz): the mass loop's
    /// PID and the EHA's model act once per period, whatever the integration step (the
    /// actuator holds between samples), so a run's answer converges with the step.
    pub sample_interval_s: f64,
    /// The buoy's largest displacement the controller allows as a share of
    /// `buoy.stroke_m` (in (0, 1], default 0.8): above it the desired mass is reduced.
    pub stroke_margin: f64,
    /// Where the HFW sits (`rack` or `output`, default `rack`).
    pub branch: HfwBranchPlace,
    /// r_h, the pitch radius of the HFW's pinion on the rack, m (> 0, default 0.05: the
    /// PTO's pinions, so the third pinion rides the same rack teeth).
    pub pinion_radius_m: f64,
    /// k_h, the HFW's gear stage (chamber speed = k_h × pinion speed; > 0, default 4:
    /// the BRMC's stage, which the chamber's reach in mass, 112 to 1,136 kg at the
    /// default chamber, was sized for: the study's tuned masses lie inside it).
    pub gear_ratio: f64,
    /// The variable-inertia flywheel's chamber (`[control.inertia.chamber]`).
    pub chamber: HfwChamberParams,
    /// Its electro-hydrostatic actuator (`[control.inertia.eha]`).
    pub eha: EhaParams,
}

impl Default for InertiaControl {
    fn default() -> Self {
        Self {
            enabled: false,
            mode: InertiaMode::Rule,
            update_interval_s: 2.0,
            sample_interval_s: 0.005,
            stroke_margin: 0.8,
            branch: HfwBranchPlace::Rack,
            pinion_radius_m: 0.05,
            gear_ratio: 4.0,
            chamber: HfwChamberParams::default(),
            eha: EhaParams::default(),
        }
    }
}

impl InertiaControl {
    /// The HFW branch on the rack, when the scenario has one: the controller is enabled
    /// with `branch = "rack"`.
    pub fn rack_branch(&self) -> Option<(f64, f64)> {
        (self.enabled && self.branch == HfwBranchPlace::Rack)
            .then_some((self.pinion_radius_m, self.gear_ratio))
    }
}

pub(super) fn build_control(ctx: &Ctx, raw: RawControl) -> Result<Control> {
    let d = InertiaControl::default();
    let st = raw.stiffness.unwrap_or_default();
    let stiffness = StiffnessControl {
        mode: st.mode.unwrap_or_default(),
        cylinder_force_n: non_negative(
            ctx,
            "control.stiffness.cylinder_force_n",
            st.cylinder_force_n.unwrap_or(0.0),
            "the force along each cylinder in N",
        )?,
        unit: st.unit.unwrap_or_default(),
    };
    let i = raw.inertia.unwrap_or_default();
    let margin = i.stroke_margin.unwrap_or(d.stroke_margin);
    if !(margin > 0.0 && margin <= 1.0) {
        return Err(ctx.err(
            "control.inertia.stroke_margin",
            format!("expected a share of the stroke in (0, 1]; got {margin}"),
        ));
    }
    Ok(Control {
        inertia: InertiaControl {
            enabled: i.enabled.unwrap_or(d.enabled),
            mode: i.mode.unwrap_or(d.mode),
            update_interval_s: positive(
                ctx,
                "control.inertia.update_interval_s",
                i.update_interval_s.unwrap_or(d.update_interval_s),
                "the interval between choices of the desired mass in s",
            )?,
            sample_interval_s: positive(
                ctx,
                "control.inertia.sample_interval_s",
                i.sample_interval_s.unwrap_or(d.sample_interval_s),
                "the controller's sample period in s",
            )?,
            stroke_margin: margin,
            branch: i.branch.unwrap_or(d.branch),
            pinion_radius_m: positive(
                ctx,
                "control.inertia.pinion_radius_m",
                i.pinion_radius_m.unwrap_or(d.pinion_radius_m),
                "the HFW pinion's pitch radius in m",
            )?,
            gear_ratio: positive(
                ctx,
                "control.inertia.gear_ratio",
                i.gear_ratio.unwrap_or(d.gear_ratio),
                "the HFW's gear ratio (chamber speed over pinion speed)",
            )?,
            chamber: i.chamber.unwrap_or_default(),
            eha: i.eha.unwrap_or_default(),
        },
        stiffness,
    })
}
