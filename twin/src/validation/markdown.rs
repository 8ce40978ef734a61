//! `validation.md`: the models side by side, the parameters, the calibration, the
//! disagreements, the tilt trend, the loss breakdown, the runs and the tolerances.

use super::fit::Calibration;
use super::identify::Identifiability;
use super::report::{cell, difference_text, pct_text, tolerance_text, value_text};
use super::{ModelReport, Observation, Report};

/// A number with `digits` decimals and its unit.
fn with_unit(x: f64, digits: usize, unit: &str) -> String {
    if unit.is_empty() {
        format!("{x:.digits$}")
    } else {
        format!("{x:.digits$} {unit}")
    }
}

/// Decimals to show for a parameter of bound width `w`.
fn digits(w: f64) -> usize {
    if w >= 1.0 {
        3
    } else {
        4
    }
}

impl Report {
    /// `validation.md`. `overrides` are the `--set` arguments of the command, shown in it.
    pub fn to_markdown(&self, overrides: &[String]) -> String {
        let mut m = String::new();
        self.write_header(&mut m, overrides);
        self.write_observations(&mut m);
        self.write_parameters(&mut m);
        write_calibration(&mut m, &self.calibration, self);
        write_identifiability(&mut m, &self.identifiability);
        for r in &self.models {
            write_disagreements(&mut m, r);
        }
        self.write_tilt(&mut m);
        self.write_losses(&mut m);
        for r in &self.models {
            write_sensitivity(&mut m, r);
        }
        self.write_mass_test(&mut m);
        for r in &self.models {
            write_runs(&mut m, r);
        }
        write_tolerances_and_plots(&mut m, self);
        m
    }

    fn write_header(&self, m: &mut String, overrides: &[String]) {
        let mut command = String::from("wec validate");
        if self.calibration.fitted {
            command.push_str(" --calibrate");
        }
        for s in overrides {
            command.push_str(&format!(" --set {s}"));
        }
        let models: Vec<String> = self
            .models
            .iter()
            .map(|r| {
                format!(
                    "**{}** {} of {} observations agree",
                    r.model,
                    r.passed(),
                    r.observations.len()
                )
            })
            .collect();
        m.push_str("# Validation against the tank tests (MODEL.md §5)\n\n");
        m.push_str(&format!(
            "Command: `{command}`. Drag coefficient C_d = **{:.4}** ({}). {}.\n\n",
            self.drag_coefficient,
            if self.calibration.fitted {
                "calibrated here with the mechanism's losses, see Calibration"
            } else {
                "the scenario files' value, not fitted"
            },
            models.join("; ")
        ));
    }

    fn write_observations(&self, m: &mut String) {
        m.push_str("## Observations\n\n| # | observation | measured | tolerance |");
        for r in &self.models {
            m.push_str(&format!(" {} | pass |", r.model));
        }
        m.push_str("\n|---|---|---|---|");
        for _ in &self.models {
            m.push_str("---|---|");
        }
        m.push('\n');
        let Some(first) = self.first() else {
            return;
        };
        for (i, o) in first.observations.iter().enumerate() {
            m.push_str(&format!(
                "| {} | {} | {} | {} |",
                i + 1,
                cell(&o.name),
                cell(&value_text(&o.measured, &o.unit)),
                cell(&tolerance_text(o))
            ));
            for r in &self.models {
                match r.observations.get(i) {
                    Some(x) => m.push_str(&format!(
                        " {} ({}) | {} |",
                        cell(&value_text(&x.twin, &x.unit)),
                        difference_text(x),
                        if x.pass { "yes" } else { "**no**" }
                    )),
                    None => m.push_str(" — | — |"),
                }
            }
            m.push('\n');
        }
        m.push_str(
            "\nConvention: numbers are compared as |twin − measured| ≤ tolerance (ratios and \
             efficiencies in %, pp = percentage points; the difference twin − measured in \
             brackets); qualitative observations pass when the twin's statement is the \
             study's. The pass flags follow from these tables. Energies are those of a 10 s \
             record (mean generated power over the steady-state window × 10 s).\n\n",
        );
        m.push_str(&format!("Details ({}):\n\n", first.model));
        for (i, o) in first.observations.iter().enumerate() {
            if !o.note.is_empty() {
                m.push_str(&format!("{}. {} — {}\n", i + 1, o.name, o.note));
            }
        }
    }

    fn write_parameters(&self, m: &mut String) {
        m.push_str("\n## Parameters\n\n");
        m.push_str(if self.calibration.fitted {
            "The values every chapter-3 run of this report used (fitted by `--calibrate`, or \
             held fixed), their admissible bounds and, for the fitted ones, the interval \
             where the profile χ² ≤ χ²_min + 1.\n\n"
        } else {
            "The values every run of this report used: the scenario files' (with any \
             `--set`), not fitted. The bounds are what `--calibrate` admits.\n\n"
        });
        m.push_str("| parameter | keys | value | bounds | interval | why the bounds |\n");
        m.push_str("|---|---|---|---|---|---|\n");
        for p in &self.parameters {
            let d = digits(p.bounds[1] - p.bounds[0]);
            let interval = p
                .interval
                .map_or("—".to_string(), |[a, b]| format!("[{a:.d$}, {b:.d$}]"));
            m.push_str(&format!(
                "| {} | `{}` | {}{} | [{}, {}] | {} | {} |\n",
                p.name,
                p.keys.join("`, `"),
                with_unit(p.value, d, &p.unit),
                if p.within_bounds() {
                    String::new()
                } else {
                    " **outside the bounds**".into()
                },
                p.bounds[0],
                p.bounds[1],
                interval,
                cell(&format!("{} ({})", p.reason, p.status))
            ));
        }
    }

    fn write_tilt(&self, m: &mut String) {
        m.push_str("\n## Tilt trend\n\n");
        m.push_str(
            "Mean generated power over the steady-state window with the frame tilted \
             (`frame.tilt_deg`), M1 at the amplitude load, per model (plot: `tilt.svg`).\n\n",
        );
        m.push_str("| case | tilt (°) |");
        for r in &self.models {
            m.push_str(&format!(
                " {} P_g (W) | {} energy / 10 s (J) |",
                r.model, r.model
            ));
        }
        m.push_str("\n|---|---|");
        for _ in &self.models {
            m.push_str("---|---|");
        }
        m.push('\n');
        let Some(first) = self.first() else {
            return;
        };
        for (i, p) in first.tilt_trend.iter().enumerate() {
            m.push_str(&format!("| {} | {} |", p.case, p.tilt_deg));
            for r in &self.models {
                match r.tilt_trend.get(i) {
                    Some(q) => m.push_str(&format!(
                        " {:.2} | {:.1} |",
                        q.mean_generated_power_w, q.record_energy_j
                    )),
                    None => m.push_str(" — | — |"),
                }
            }
            m.push('\n');
        }
    }

    fn write_losses(&self, m: &mut String) {
        m.push_str("\n## Loss breakdown of the mass test's heaviest buoy\n\n");
        m.push_str(
            "Where the excitation work of the steady-state window goes (`window_energy` of \
             the run's summary; the brake's Coulomb part is the brake's energy minus the \
             controlled load R_u·θ̇²; the residual is the window's audit residual; plot: \
             `loss_breakdown.svg`).\n\n",
        );
        m.push_str("| sink |");
        for r in &self.models {
            m.push_str(&format!(" {} (J) | % |", r.model));
        }
        m.push_str("\n|---|");
        for _ in &self.models {
            m.push_str("---|---|");
        }
        m.push('\n');
        let Some(Some(first)) = self.first().map(|r| r.loss_breakdown.as_ref()) else {
            return;
        };
        m.push_str("| excitation work (in) |");
        for r in &self.models {
            match &r.loss_breakdown {
                Some(b) => m.push_str(&format!(" {:.1} | 100 |", b.excitation_j)),
                None => m.push_str(" — | — |"),
            }
        }
        m.push('\n');
        for (i, item) in first.items.iter().enumerate() {
            m.push_str(&format!("| {} |", item.name));
            for r in &self.models {
                match r.loss_breakdown.as_ref().and_then(|b| b.items.get(i)) {
                    Some(x) => m.push_str(&format!(" {:.2} | {:.1} |", x.energy_j, x.share_pct)),
                    None => m.push_str(" — | — |"),
                }
            }
            m.push('\n');
        }
        m.push_str("| whole run's audit residual |");
        for r in &self.models {
            match &r.loss_breakdown {
                Some(b) => m.push_str(&format!(
                    " {:.2e} of its scale | |",
                    b.run_audit_residual_fraction
                )),
                None => m.push_str(" — | — |"),
            }
        }
        m.push('\n');
    }

    fn write_mass_test(&self, m: &mut String) {
        let mt = &self.mass_test;
        m.push_str("\n## The mass test's wave height\n\n");
        m.push_str(&format!("{}.\n\n", mt.reason));
        m.push_str("| H (m) | ½·P_c (W) |\n|---|---|\n");
        for h in &mt.height_check {
            m.push_str(&format!(
                "| {:.4} | {:.2} |\n",
                h.height_m, h.half_available_power_w
            ));
        }
    }
}

/// The calibration: the fit per hypothesis, the profiles, the intervals and what no
/// admissible point reaches; without `--calibrate`, χ² at the values used.
fn write_calibration(m: &mut String, c: &Calibration, report: &Report) {
    m.push_str("\n## Calibration\n\n");
    m.push_str(&format!(
        "χ² = Σ ((twin − measured)/tolerance)² over every quantitative observation of \
         MODEL.md §5 whose value depends on the parameters (the three M1 amplitude ratios; \
         generated and absorbed power, PTO efficiency and capture width ratio of M3; the \
         relative change of energy from the first to the last tilt in the two tilt cases, \
         one-sided: zero on the tank's side of 0, (change)/tolerance on the other), each \
         tolerance taken as one standard uncertainty; computed with the {} model. \
         ½·P_c depends on the wave only and is left out.\n\n",
        c.model
    ));
    if !c.fitted {
        m.push_str(&format!(
            "Not calibrated (run with `--calibrate` to fit the parameters within their \
             bounds): χ² = **{:.2}** at the values used.\n\n",
            c.chi_square
        ));
        write_terms(m, c);
        return;
    }
    let names: Vec<&str> = report.parameters.iter().map(|p| p.name.as_str()).collect();
    m.push_str(&format!(
        "Bounded minimisation over the {} fitted parameters (a 3-point start grid per free \
         parameter, then a projected compass search), once per flywheel hypothesis of the \
         chapter-3 tests; {} evaluations of χ² (four runs each) in {:.1} s.\n\n",
        report
            .parameters
            .iter()
            .filter(|p| p.status == "fitted")
            .count(),
        c.evaluations,
        c.run_time_s
    ));
    if c.failed_evaluations > 0 {
        m.push_str(&format!(
            "**{} evaluations failed** (a run went unstable; counted as χ² = ∞, so the \
             search avoided those points). The first: {}\n\n",
            c.failed_evaluations,
            cell(c.first_failure.as_deref().unwrap_or(""))
        ));
    }
    m.push_str("| hypothesis | I_fl (kg·m²) |");
    for n in names
        .iter()
        .take(c.hypotheses.first().map_or(0, |h| h.values.len()))
    {
        m.push_str(&format!(" {n} |"));
    }
    m.push_str(" χ² |\n|---|---|");
    for _ in c.hypotheses.first().map_or(&[][..], |h| &h.values[..]) {
        m.push_str("---|");
    }
    m.push_str("---|\n");
    for h in &c.hypotheses {
        m.push_str(&format!("| {} | {} |", h.name, h.flywheel_inertia_kg_m2));
        for (v, b) in h.values.iter().zip(&h.at_bound) {
            m.push_str(&format!(" {v:.4}{} |", if *b { " (bound)" } else { "" }));
        }
        m.push_str(&format!(" {:.3} |\n", h.chi_square));
    }
    if let (Some(f), Some(d), Some(lr)) = (&c.favoured, c.delta_chi_square, c.likelihood_ratio) {
        m.push_str(&format!(
            "\nThe data favour **{f}**: the other hypothesis's best χ² is higher by Δχ² = \
             {d:.3}, a likelihood ratio exp(−Δχ²/2) = {lr:.3} against it ({}).\n",
            if lr < 0.05 {
                "strong evidence for the favoured flywheel"
            } else if lr < 0.3 {
                "moderate evidence"
            } else {
                "the observations hardly tell the two flywheels apart"
            }
        ));
    }
    m.push_str(&format!(
        "\nAt the best fit χ² = **{:.3}** ({} terms):\n\n",
        c.chi_square,
        c.terms.len()
    ));
    write_terms(m, c);
    write_profiles(m, c);
    write_reach(m, c);
}

/// The χ² terms at the values used.
fn write_terms(m: &mut String, c: &Calibration) {
    m.push_str("| term | measured | tolerance | twin | (twin − measured)/tolerance | pass |\n");
    m.push_str("|---|---|---|---|---|---|\n");
    for t in &c.terms {
        m.push_str(&format!(
            "| {} | {} | ±{} | {} | {:+.2} | {} |\n",
            cell(&t.name),
            with_unit(t.measured, 2, &t.unit),
            with_unit(t.tolerance, 2, &t.unit),
            with_unit(t.twin, 2, &t.unit),
            t.deviation,
            if t.pass { "yes" } else { "**no**" }
        ));
    }
}

/// The profiles as one table per parameter, and the intervals.
fn write_profiles(m: &mut String, c: &Calibration) {
    m.push_str(
        "\n### Profiles\n\nEach parameter at values across its bounds, the others \
         re-optimised (a coarse inner search); the interval is where the profile χ² ≤ \
         χ²_min + 1, edges interpolated between profile points and clipped to the bounds. \
         Plots: `profile_*.svg`.\n\n",
    );
    for (i, p) in c.profiles.iter().enumerate() {
        let d = digits(p.bounds[1] - p.bounds[0]);
        let iv = match p.interval {
            Some([a, b]) => {
                let ends: Vec<&str> = [
                    ("lower", p.interval_at_bound[0]),
                    ("upper", p.interval_at_bound[1]),
                ]
                .iter()
                .filter(|(_, b)| *b)
                .map(|(n, _)| *n)
                .collect();
                format!(
                    "[{a:.d$}, {b:.d$}]{}",
                    if ends.is_empty() {
                        String::new()
                    } else {
                        format!(" (reaches the {} bound)", ends.join(" and the "))
                    }
                )
            }
            None => "— (held fixed by --set)".into(),
        };
        m.push_str(&format!(
            "- **{}** (`profile_{}.svg`): interval {iv}\n\n",
            p.parameter,
            i + 1
        ));
        if p.points.is_empty() {
            continue;
        }
        m.push_str("  | value | χ² |\n  |---|---|\n");
        for q in &p.points {
            m.push_str(&format!("  | {:.d$} | {:.3} |\n", q.value, q.chi_square));
        }
        m.push('\n');
    }
}

/// Per observation: pass at the fit and the best reachable deviation.
fn write_reach(m: &mut String, c: &Calibration) {
    m.push_str(
        "\n### What no admissible parameter set reaches\n\nPer observation of χ²: the twin \
         at the best fit, and the closest any admissible point the search evaluated came \
         (fits of both hypotheses and every profile point).\n\n",
    );
    m.push_str(
        "| observation | measured | at the fit | pass | closest | closest deviation (tolerances) | reachable |\n",
    );
    m.push_str("|---|---|---|---|---|---|---|\n");
    for r in &c.reach {
        m.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.2} | {} |\n",
            cell(&r.name),
            with_unit(r.measured, 2, &r.unit),
            with_unit(r.twin_at_fit, 2, &r.unit),
            if r.pass_at_fit { "yes" } else { "**no**" },
            with_unit(r.closest_twin, 2, &r.unit),
            r.closest_deviation,
            if r.reachable { "yes" } else { "**no**" }
        ));
    }
    let unreachable: Vec<&str> = c
        .reach
        .iter()
        .filter(|r| !r.reachable)
        .map(|r| r.name.as_str())
        .collect();
    m.push_str(&if unreachable.is_empty() {
        "\nEvery observation was reached by some admissible point (not necessarily the same \
         one).\n"
            .to_string()
    } else {
        format!(
            "\nNo admissible point of the search reached: {}.\n",
            unreachable.join("; ")
        )
    });
}

/// One model's failed observations, farthest first, each with its cause.
fn write_disagreements(m: &mut String, r: &ModelReport) {
    m.push_str(&format!("\n## Where the {} model disagrees\n\n", r.model));
    m.push_str(
        "Ordered by distance in tolerances (exact and qualitative criteria count as one), \
         each with the physical reason we believe.\n\n",
    );
    let mut off: Vec<&Observation> = r.observations.iter().filter(|o| !o.pass).collect();
    off.sort_by(|a, b| b.severity().total_cmp(&a.severity()));
    if off.is_empty() {
        m.push_str("Nowhere: every observation agrees within its tolerance.\n");
    }
    for o in off {
        let how_far = match o.tolerance.as_f64() {
            Some(t) if t > 0.0 => format!(" ({:.1}× the tolerance)", o.severity()),
            _ => String::new(),
        };
        m.push_str(&format!(
            "- **{}**: measured {}, twin {}{}. {}\n",
            o.name,
            value_text(&o.measured, &o.unit),
            value_text(&o.twin, &o.unit),
            how_far,
            o.cause
        ));
    }
}

/// One model's diagnostic runs.
fn write_sensitivity(m: &mut String, r: &ModelReport) {
    if r.sensitivity.is_empty() {
        return;
    }
    m.push_str(&format!(
        "\n## Sensitivity, {} model (diagnostic runs, not observations)\n\n",
        r.model
    ));
    m.push_str("| run | changed | P_g (W) | P_a (W) | η_pto | η_a | ratio |\n|---|---|---|---|---|---|---|\n");
    for s in &r.sensitivity {
        m.push_str(&format!(
            "| {} | {} | {:.2} | {:.2} | {} | {} | {:.1} % |\n",
            s.name,
            s.changed,
            s.run.mean_generated_power_w,
            s.run.mean_absorbed_power_w,
            pct_text(s.run.pto_efficiency_pct),
            pct_text(s.run.capture_width_ratio_pct),
            s.run.amplitude_ratio_pct
        ));
    }
}

/// One model's runs of the protocol.
fn write_runs(m: &mut String, r: &ModelReport) {
    m.push_str(&format!("\n## Runs, {} model\n\n", r.model));
    m.push_str(
        "| test | case | M (kg) | H (m) | ω (rad/s) | R_u (N·m·s/rad) | amplitude (mm) | ratio | energy / 10 s (J) | P_g (W) | P_a (W) | P_c (W) | η_pto | η_a |\n",
    );
    m.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for x in &r.runs {
        m.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {:.1} | {:.1} % | {:.1} | {:.2} | {:.2} | {:.2} | {} | {} |\n",
            x.test,
            x.case,
            x.mass_kg,
            x.height_m,
            x.frequency_rad_s,
            x.load_n_m_s_rad,
            x.buoy_amplitude_m * 1e3,
            x.amplitude_ratio_pct,
            x.record_energy_j,
            x.mean_generated_power_w,
            x.mean_absorbed_power_w,
            x.available_power_w,
            pct_text(x.pto_efficiency_pct),
            pct_text(x.capture_width_ratio_pct)
        ));
    }
}

/// The tolerances with their reasons, and what each plot shows.
fn write_tolerances_and_plots(m: &mut String, report: &Report) {
    m.push_str("\n## Tolerances\n\n");
    for [k, v] in &report.tolerance_basis {
        m.push_str(&format!("- {k}: {v}.\n"));
    }
    let first = report.first().map_or("", |r| r.model.as_str());
    m.push_str("\n## Plots\n\n");
    m.push_str(&format!(
        "- `displacement.svg`: buoy displacement along the shaft and wave elevation, the last \
         10 s of each run, one panel per wave case, one line per load tried (M1, {first} \
         model).\n\
         - `energy.svg`: generated energy from the start of that record, same layout.\n\
         - `mass.svg`: the mass test, displacement above and generated energy below.\n\
         - `tilt.svg`: the change of mean generated power from 0° with frame tilt, per case and model, against the tank's directions.\n\
         - `loss_breakdown.svg`: the loss breakdown above as a waterfall from the excitation work to the generated load, the models side by side.\n"
    ));
    if report.calibration.fitted {
        m.push_str("- `profile_1.svg` … : the profile χ² of each fitted parameter.\n");
    }
}

/// A number in the identifiability tables: 3 significant figures, "—" when undefined.
fn sig(x: f64) -> String {
    if !x.is_finite() {
        "—".into()
    } else if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e4 || x.abs() < 1e-3 {
        format!("{x:.2e}")
    } else {
        format!("{x:.3}")
    }
}

fn write_identifiability(m: &mut String, id: &Identifiability) {
    m.push_str("\n## Identifiability of the calibration\n\n");
    m.push_str(
        "At the values in use, the change of each χ² term per parameter by finite \
         differences (step 2 % of the bound range, central, one-sided inward at a bound), \
         normalised: J = ∂twin/∂p · range / tolerance, the change in tolerances over the \
         whole range. F = JᵀJ is the Fisher matrix of the parameters scaled by their \
         ranges.\n\n| term | tolerance |",
    );
    for p in &id.parameters {
        m.push_str(&format!(" {} |", cell(&p.name)));
    }
    m.push_str("\n|---|---|");
    m.push_str(&"---|".repeat(id.parameters.len()));
    m.push('\n');
    for t in &id.sensitivities {
        m.push_str(&format!(
            "| {} | {} |",
            cell(&t.name),
            with_unit(t.tolerance, 2, &t.unit)
        ));
        for x in &t.normalised {
            m.push_str(&format!(" {} |", sig(*x)));
        }
        m.push('\n');
    }
    m.push_str("\n| parameter | value | step | difference |\n|---|---|---|---|\n");
    for p in &id.parameters {
        m.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            cell(&p.name),
            with_unit(p.value, digits(p.range), &p.unit),
            sig(p.step),
            p.scheme
        ));
    }
    let eig: Vec<String> = id.eigenvalues.iter().map(|l| sig(*l)).collect();
    m.push_str(&format!(
        "\nEigenvalues of F: {}. Condition number λ_max/λ_min = **{}**; rank {} of {}.\n",
        eig.join(", "),
        id.condition_number.map_or("∞".to_string(), sig),
        id.rank,
        id.parameters.len()
    ));
    if id.unidentified_directions.is_empty() {
        m.push_str("\nNo unidentified direction (every eigenvalue ≥ 1e-12 × the largest).\n");
    } else {
        m.push_str(
            "\nUnidentified directions (eigenvalue < 1e-12 × the largest; no term changes \
             along them, in parameters scaled by their ranges):\n\n",
        );
        for d in &id.unidentified_directions {
            m.push_str(&format!(
                "- {} (eigenvalue {})\n",
                d.combination,
                sig(d.eigenvalue)
            ));
        }
    }
    m.push_str("\nCorrelations (pseudo-inverse of F):\n\n| |");
    for p in &id.parameters {
        m.push_str(&format!(" {} |", cell(&p.name)));
    }
    m.push_str("\n|---|");
    m.push_str(&"---|".repeat(id.parameters.len()));
    m.push('\n');
    for (p, row) in id.parameters.iter().zip(&id.correlation) {
        m.push_str(&format!("| {} |", cell(&p.name)));
        for c in row {
            m.push_str(&format!(
                " {} |",
                c.map_or("—".to_string(), |x| format!("{x:+.3}"))
            ));
        }
        m.push('\n');
    }
    m.push_str("\n| parameter | σ (1σ half-width) | 2σ / range | verdict |\n|---|---|---|---|\n");
    for (v, p) in id.verdicts.iter().zip(&id.parameters) {
        m.push_str(&format!(
            "| {} | {} | {} | **{}** |\n",
            cell(&v.parameter),
            v.standard_error
                .map_or("unbounded".to_string(), |s| with_unit(
                    s,
                    digits(p.range),
                    &p.unit
                )),
            v.interval_fraction.map_or("—".to_string(), sig),
            v.verdict
        ));
    }
    m.push_str(&format!("\nRule: {}.\n", id.rule));
}
