//! The controlled and uncontrolled responses as the study shows them (MODEL.md §6–§7):
//! buoy displacement and generated energy of both runs (gross, and net of the control's
//! energy for a controlled run), the window's ledger of both as a waterfall, then each
//! controller's own trajectories — the HFW-EHA's
//! supplementary and desired mass, motor speed, chamber fill and pressures; the CSM's
//! cylinder force with its set-point, pressures and pump/valve command. `wec compare`
//! writes it as `control.{svg,png}`.

use twin::run::{RunOutput, Sample};
use twin::scenario::{Scenario, StiffnessMode};

use super::figure::{Content, Figure, Legend, Mark, Panel, Series, COLOURS, WAVE_GREY};

/// A run to plot: its label, its scenario, its output.
pub type LabelledRun<'a> = (&'a str, &'a Scenario, &'a RunOutput);

fn has_hfw(scn: &Scenario) -> bool {
    scn.control.inertia.enabled
}

fn has_csm(scn: &Scenario) -> bool {
    scn.control.stiffness.mode != StiffnessMode::Off
}

/// A signal of a run's samples as a series, scaled.
fn line(label: String, samples: &[Sample], scale: f64, value: fn(&Sample) -> f64) -> Series {
    Series {
        label,
        points: samples
            .iter()
            .map(|s| (s.time_s, scale * value(s)))
            .collect(),
        colour: COLOURS[0],
        mark: Mark::Line(2),
    }
}

/// A panel of series, coloured in order (dashed ones keep their mark).
fn panel(title: String, y_label: &str, mut series: Vec<Series>) -> Panel {
    for (i, s) in series.iter_mut().enumerate() {
        if s.colour != WAVE_GREY {
            s.colour = COLOURS[i % COLOURS.len()];
        }
    }
    Panel {
        title,
        x_label: "time (s)".into(),
        y_label: y_label.into(),
        x_range: None,
        x_markers: Vec::new(),
        content: Content::Lines(series),
        legend: Legend::UpperLeft,
    }
}

fn dashed(mut s: Series) -> Series {
    s.mark = Mark::Dashed;
    s
}

/// The figure of a comparison whose runs have controllers; `None` when neither has one.
pub fn control_figure(heading: &str, runs: &[LabelledRun<'_>]) -> Option<Figure> {
    if !runs.iter().any(|(_, scn, _)| has_hfw(scn) || has_csm(scn)) {
        return None;
    }
    let mut panels = Vec::new();
    let mut displacement = Vec::new();
    if let Some((_, _, first)) = runs.first() {
        let mut wave = line("wave elevation".into(), &first.samples, 1e3, |s| {
            s.wave_elevation_m
        });
        wave.colour = WAVE_GREY;
        wave.mark = Mark::Line(1);
        displacement.push(wave);
    }
    let mut energy = Vec::new();
    for (label, scn, out) in runs {
        displacement.push(line(label.to_string(), &out.samples, 1e3, |s| {
            s.buoy_position_m
        }));
        energy.push(line(format!("{label} generated"), &out.samples, 1.0, |s| {
            s.generated_energy_j
        }));
        if has_hfw(scn) || has_csm(scn) {
            energy.push(dashed(line(
                format!("{label} net of the control's energy"),
                &out.samples,
                1.0,
                |s| s.generated_energy_j - s.control_energy_j,
            )));
        }
    }
    panels.push(panel(
        "buoy displacement".into(),
        "displacement (mm)",
        displacement,
    ));
    panels.push(panel("generated energy".into(), "energy (J)", energy));
    // Where each run's excitation work goes, the control's work in as a negative sink.
    let labels: Vec<&str> = runs.iter().map(|(l, _, _)| *l).collect();
    let summaries: Vec<&twin::energy::Summary> = runs.iter().map(|(_, _, o)| &o.summary).collect();
    panels.push(super::breakdown::panel(
        "where the excitation work of the window goes, the controllers' work in (Δ: the second run's difference)",
        &labels,
        &summaries,
    ));
    for (label, _, out) in runs.iter().filter(|(_, scn, _)| has_hfw(scn)) {
        let s = &out.samples;
        panels.push(panel(
            format!("{label}: supplementary mass (HFW-EHA)"),
            "mass at the rack (kg)",
            vec![
                line("supplementary mass".into(), s, 1.0, |x| {
                    x.supplementary_mass_kg
                }),
                dashed(line("desired mass".into(), s, 1.0, |x| x.desired_mass_kg)),
            ],
        ));
        panels.push(panel(
            format!("{label}: EHA motor and chamber fill"),
            "motor speed (rad/s), fill (%)",
            vec![
                line("motor speed".into(), s, 1.0, |x| x.hfw_motor_speed_rad_s),
                line("chamber fill".into(), s, 100.0, |x| x.hfw_fill_fraction),
            ],
        ));
        panels.push(panel(
            format!("{label}: EHA chamber pressures"),
            "pressure (bar)",
            vec![
                line("chamber A".into(), s, 1e-5, |x| x.hfw_pressure_a_pa),
                line("chamber B".into(), s, 1e-5, |x| x.hfw_pressure_b_pa),
            ],
        ));
    }
    for (label, _, out) in runs.iter().filter(|(_, scn, _)| has_csm(scn)) {
        let s = &out.samples;
        panels.push(panel(
            format!("{label}: CSM cylinder force"),
            "force (N)",
            vec![
                line("cylinder force".into(), s, 1.0, |x| x.csm_cylinder_force_n),
                dashed(line("set-point".into(), s, 1.0, |x| x.csm_set_point_n)),
                line("net vertical force on the buoy".into(), s, 1.0, |x| {
                    x.csm_force_n
                }),
            ],
        ));
        panels.push(panel(
            format!("{label}: CSM pressures"),
            "pressure (bar)",
            vec![
                line("node (HP accumulator)".into(), s, 1e-5, |x| {
                    x.csm_node_pressure_pa
                }),
                line("LP line".into(), s, 1e-5, |x| x.csm_low_pressure_pa),
            ],
        ));
        panels.push(panel(
            format!("{label}: CSM pump and drain valve"),
            "command (+ pump, − valve)",
            vec![line("command".into(), s, 1.0, |x| x.csm_command_fraction)],
        ));
    }
    Some(Figure {
        title: heading.to_string(),
        columns: 1,
        panel_px: (960, 240),
        panels,
        colour_bar: None,
    })
}
