//! The one driver: a model, a prepared scenario, hooks and an observer in; samples and
//! the summary out. The driver owns the loop — it steps the model, calls the hooks
//! between steps, hands every output sample to the observer, takes the model's energy
//! ledger at the start and end of the steady-state window, and closes the energy audit
//! over the whole run.

use std::time::Instant;

use crate::energy::{self, Ledger, Summary, WindowStats};
use crate::model::{Counters, Hooks, Model, ModelChange, ModelError, ModelKind};
use crate::multibody::{self, CouplingParams};
use crate::scenario::{Scenario, ScenarioError};
use crate::setup::SetupError;
use crate::signals::MechanismState;

pub use crate::setup::{
    default_database, pto_model, wave_field, window_length_s, Preparation, PreparationKey,
    Preparations, RadiationInfo, Setup,
};
pub use crate::signals::{Sample, SAMPLE_COLUMNS};

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario, its database or its wave is wrong.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// The model could not be built or could not go on.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The energy audit does not close: the integration went wrong.
    #[error(
        "the energy audit does not close: residual {residual_j:.4} J is {:.2} % of the energy put in \
         (limit {:.0} %); the integration went wrong — reduce simulation.dt_s",
        fraction * 100.0, energy::AUDIT_FAIL_FRACTION * 100.0
    )]
    Audit {
        /// Residual.
        residual_j: f64,
        /// Its fraction.
        fraction: f64,
    },
    /// The run blew up part-way ([`ModelError::Unstable`]); what it produced until then
    /// (`complete` false).
    #[error("{error}")]
    Diverged {
        /// Why.
        error: ModelError,
        /// The samples so far and the figures of the window so far.
        output: Box<RunOutput>,
    },
    /// The run was stopped by its observer; what it produced so far.
    #[error("interrupted at t = {time_s:.3} s")]
    Interrupted {
        /// When.
        time_s: f64,
        /// The samples so far and the figures of the window so far (`complete` false).
        output: Box<RunOutput>,
    },
}

impl From<ScenarioError> for RunError {
    fn from(e: ScenarioError) -> Self {
        RunError::Setup(SetupError::Scenario(e))
    }
}

impl RunError {
    /// Whether the error is the user's input (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        match self {
            RunError::Setup(_) => true,
            RunError::Model(e) => e.is_bad_input(),
            RunError::Audit { .. } | RunError::Interrupted { .. } | RunError::Diverged { .. } => {
                false
            }
        }
    }
}

/// Result of a run.
pub type Result<T> = std::result::Result<T, RunError>;

/// Receives samples while a run goes on. Returning `false` stops the run.
pub trait Observer {
    /// A new sample.
    fn sample(&mut self, _sample: &Sample) -> bool {
        true
    }

    /// A new sample with the mechanism's state at that instant (a model with a
    /// mechanism): what the driver calls. By default [`Observer::sample`].
    fn sample_with_mechanism(
        &mut self,
        sample: &Sample,
        _mechanism: Option<&MechanismState>,
    ) -> bool {
        self.sample(sample)
    }

    /// Whether the driver keeps every sample and mechanism state in the [`RunOutput`]
    /// (by default it does). An observer that writes them away as they come (`wec run`
    /// streams its CSVs) says no, and a long run's memory stays flat.
    fn keeps_samples(&self) -> bool {
        true
    }

    /// Whether the observer reads the samples (by default it does). One that reads
    /// none and keeps none (a sweep's runs, which need only the summary's figures) is
    /// asked [`Observer::go_on`] at each output instant instead; with hooks that read
    /// none either ([`crate::model::Hooks::reads_samples`]) the driver then computes no
    /// sample.
    fn reads_samples(&self) -> bool {
        true
    }

    /// Whether the run goes on, asked at each output instant of an observer that
    /// reads no samples.
    fn go_on(&mut self) -> bool {
        true
    }
}

/// An observer that looks at nothing itself (the run's output keeps every sample).
pub struct NoObserver;
impl Observer for NoObserver {}

/// An observer for the summary's figures alone: it reads no sample and the run's output
/// keeps none.
pub struct FiguresOnly;
impl Observer for FiguresOnly {
    fn keeps_samples(&self) -> bool {
        false
    }
    fn reads_samples(&self) -> bool {
        false
    }
}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// Figures.
    pub summary: Summary,
    /// Timeseries at the output interval.
    pub samples: Vec<Sample>,
    /// Description of the hydrodynamic database used.
    pub hydro_source: String,
    /// Radiation model description (orders, fit errors).
    pub radiation: RadiationInfo,
    /// Mesh forces, clutch torques, backlash gaps and actuator effort at each sample
    /// (models with a mechanism; empty for the lumped model).
    pub mechanism: Vec<MechanismState>,
    /// The window's impacts and engagements priced one by one (models with a
    /// mechanism; an event that began before the window with the part inside it).
    pub priced_events: Vec<crate::impacts::PricedEvent>,
}

/// The model of a kind for a prepared scenario (the multibody model with its default
/// coupling parameters).
pub fn build(kind: ModelKind, setup: &Setup) -> Result<Box<dyn Model>> {
    Ok(match kind {
        ModelKind::Lumped => Box::new(crate::lumped::Lumped::new(setup)?),
        ModelKind::Multibody => Box::new(multibody::build(setup, CouplingParams::default())?),
    })
}

/// Resolves the database and builds the wave and the force element of a scenario
/// ([`crate::setup::setup`]).
pub fn setup(scn: &Scenario) -> Result<Setup> {
    Ok(crate::setup::setup(scn)?)
}

/// Runs a scenario through a model: setup, build, drive, with the controllers the
/// scenario enables (`[control]`; none: the passive rig).
pub fn run(kind: ModelKind, scn: &Scenario, observer: &mut dyn Observer) -> Result<RunOutput> {
    let setup = setup(scn)?;
    let mut hooks = scenario_hooks(&setup)?;
    run_setup(kind, &setup, hooks.as_mut(), observer)
}

/// Runs a scenario as [`run`] does, its database and radiation fit taken from (or made
/// once into) `preparations`, which runs of the same [`PreparationKey`] share. The
/// outputs are those of [`run`], bit for bit.
pub fn run_prepared(
    kind: ModelKind,
    scn: &Scenario,
    preparations: &Preparations,
    observer: &mut dyn Observer,
) -> Result<RunOutput> {
    let setup = preparations.setup(scn)?;
    let mut hooks = scenario_hooks(&setup)?;
    run_setup(kind, &setup, hooks.as_mut(), observer)
}

/// Runs a scenario as [`run_prepared`] does (the same outputs, bit for bit), and returns
/// the changes its `[[changes]]` made, as they acted ([`crate::changes::Applied`]: the
/// journal `wec run` writes into summary.json); none without `[[changes]]`.
pub fn run_prepared_journalled(
    kind: ModelKind,
    scn: &Scenario,
    preparations: &Preparations,
    observer: &mut dyn Observer,
) -> Result<(RunOutput, Vec<crate::changes::Applied>)> {
    if scn.changes.is_empty() {
        return Ok((run_prepared(kind, scn, preparations, observer)?, Vec::new()));
    }
    let setup = preparations.setup(scn)?;
    let controllers = crate::control::hooks_for(&setup)?;
    let mut hooks = crate::changes::Timed::new(&setup.scenario, controllers);
    let journal = hooks.journal();
    let out = run_setup(kind, &setup, &mut hooks, observer)?;
    Ok((out, journal.all()))
}

/// The controllers a scenario enables, as one set of hooks, with its timed changes
/// (`[[changes]]`, [`crate::changes`]).
pub fn scenario_hooks(setup: &Setup) -> Result<Box<dyn Hooks>> {
    let controllers = crate::control::hooks_for(setup)?;
    Ok(crate::changes::with_changes(&setup.scenario, controllers))
}

/// Runs a prepared scenario through a model with hooks.
pub fn run_setup(
    kind: ModelKind,
    setup: &Setup,
    hooks: &mut dyn Hooks,
    observer: &mut dyn Observer,
) -> Result<RunOutput> {
    let wall = Instant::now();
    let mut model = build(kind, setup)?;
    let mut out = drive(model.as_mut(), setup, hooks, observer)?;
    out.summary.wall_time_s = wall.elapsed().as_secs_f64();
    Ok(out)
}

/// The loop's bookkeeping: the ledgers at t = 0 and at the window's start, and what the
/// window has accumulated.
struct Books {
    initial: Ledger,
    window_start: Ledger,
    stats: WindowStats,
    /// The hooks' drawn energy at the window's start.
    drawn_start_j: f64,
    /// The wave, once it has changed during the run (`None` before: the setup's).
    wave: Option<IncidentWave>,
}

/// The incident wave of a run whose wave changed: its history, and the window's incident
/// energy flux integrated from the wave as it was at each step.
struct IncidentWave {
    history: crate::waves::WaveHistory,
    /// When each change began and its fade ended.
    changes_s: Vec<(f64, f64)>,
    /// ∫ P_w dt over the window so far (J/m) and the time it covers (s).
    flux_j_per_m: f64,
    covered_s: f64,
}

impl IncidentWave {
    /// Sets the figures that depend on the incident wave from the wave as it was: the
    /// window's mean energy flux (and the available power and the ratios on it), the
    /// amplitude of the wave in force at the window's end, whether a change acted inside
    /// the window.
    fn correct(&self, s: &mut Summary, setup: &Setup) {
        let rho = setup.scenario.water.density_kg_m3;
        let p_w = if self.covered_s > 0.0 {
            self.flux_j_per_m / self.covered_s
        } else {
            self.history.energy_flux_w_per_m(rho, s.window_end_s)
        };
        let p_c = p_w * 2.0 * setup.scenario.buoy.radius_m;
        let p_g = s.mean_generated_power_w;
        s.wave_power_w_per_m = p_w;
        s.available_power_w = p_c;
        s.capture_width_ratio = energy::ratio(s.mean_absorbed_power_w, p_c);
        s.overall_efficiency = energy::ratio(p_g, p_c);
        s.heave_efficiency = energy::ratio(p_g, 0.5 * p_c);
        let field = self.history.current();
        s.wave_amplitude_m = match field.components.as_slice() {
            [] => 0.0,
            [c] => c.amplitude_m,
            _ => field.significant_height_m() / 2.0,
        };
        s.amplitude_ratio = energy::ratio(s.buoy_amplitude_m, s.wave_amplitude_m);
        s.wave_changed_in_window = self
            .changes_s
            .iter()
            .any(|&(from, to)| to > s.window_start_s && from < s.window_end_s);
    }
}

impl Books {
    /// The figures from the window's start (or t = 0 before the window) to now.
    fn summary(
        &self,
        model: &mut dyn Model,
        hooks: &dyn Hooks,
        setup: &Setup,
        complete: bool,
    ) -> Summary {
        let end = model.ledger();
        let counters = model.counters();
        let mut s = Summary::from_window(&self.window_start, &end, &self.stats, setup);
        s.model = model.kind().name().into();
        s.steps = counters.steps;
        s.events = counters.events;
        s.energy_audit = end.audit(&self.initial);
        s.control_energy_j = hooks.energy_drawn_j() - self.drawn_start_j;
        s.net_generated_energy_j = s.generated_energy_j - s.control_energy_j;
        s.complete = complete;
        if let Some(w) = &self.wave {
            w.correct(&mut s, setup);
        }
        s
    }

    /// The run's output so far: the counts of the window, the summary, the samples.
    fn output(
        &mut self,
        model: &mut dyn Model,
        hooks: &dyn Hooks,
        setup: &Setup,
        counts0: Counters,
        out: Outlet,
        complete: bool,
    ) -> RunOutput {
        let Outlet {
            samples, mechanism, ..
        } = out;
        let counts = model.counters();
        self.stats.engagements = counts.engagements - counts0.engagements;
        self.stats.engagement_episodes = counts.engagement_episodes - counts0.engagement_episodes;
        self.stats.sticks = counts.sticks - counts0.sticks;
        self.stats.impacts = counts.impacts - counts0.impacts;
        self.stats.end_stop_hits = counts.end_stop_hits - counts0.end_stop_hits;
        let priced_events = model.take_priced_events();
        let mut summary = self.summary(model, hooks, setup, complete);
        if let Some(f) = &mut summary.multibody {
            let t = crate::impacts::EventTotals::of(&priced_events);
            f.impact_loss_j = t.impact_j;
            f.engagement_loss_j = t.engagement_j;
            f.continuous_coupling_loss_j = t.continuous_j;
        }
        RunOutput {
            summary,
            samples,
            hydro_source: setup.database.source.clone(),
            radiation: setup.radiation.clone(),
            mechanism,
            priced_events,
        }
    }
}

/// A model without dense output asked for samples between its steps.
fn no_dense_output(kind: ModelKind, dt_s: f64, output_s: f64) -> RunError {
    RunError::Model(ModelError::StepTooLarge(format!(
        "the {kind} model has no output inside its steps of {dt_s} s: expected \
         simulation.output_interval_s ≥ {dt_s} s (got {output_s} s)"
    )))
}

/// Where a run's output samples go: to the observer, and kept with the mechanism's
/// states unless the observer writes them away itself; the latest one for the hooks.
struct Outlet {
    /// Whether the run computes samples at all.
    sampling: bool,
    /// Whether the samples are kept for the output.
    keeping: bool,
    /// Whether the hooks read the latest sample.
    hooks_read: bool,
    latest: Sample,
    samples: Vec<Sample>,
    mechanism: Vec<MechanismState>,
}

impl Outlet {
    /// One output instant: a fresh sample (`Some`: the hooks fill it, and it becomes the
    /// latest when they read samples) or, when the run computes none, the latest again.
    /// False when the observer stops the run.
    fn emit(
        &mut self,
        fresh: Option<Sample>,
        hooks: &mut dyn Hooks,
        model: &mut dyn Model,
        observer: &mut dyn Observer,
    ) -> bool {
        let s = match fresh {
            Some(mut s) => {
                hooks.fill_sample(&mut s);
                if self.hooks_read {
                    self.latest = s;
                }
                s
            }
            None => self.latest,
        };
        if !self.sampling {
            return observer.go_on();
        }
        let st = model.mechanism_state();
        let go_on = observer.sample_with_mechanism(&s, st.as_ref());
        if self.keeping {
            self.samples.push(s);
            self.mechanism.extend(st);
        }
        go_on
    }
}

/// Drives a model through the scenario's duration: `hooks` before every step, every
/// output sample to `observer`. The summary's figures are over the steady-state window
/// (the last `simulation.window_s`, whole wave periods for a regular wave); the energy
/// audit is over the whole run. An observer that stops the run gets
/// [`RunError::Interrupted`] with the samples so far and the figures of the window so far
/// (of the whole run when the window had not begun).
pub fn drive(
    model: &mut dyn Model,
    setup: &Setup,
    hooks: &mut dyn Hooks,
    observer: &mut dyn Observer,
) -> Result<RunOutput> {
    let scn = &setup.scenario;
    let dt = model.dt_s();
    let n_steps = (scn.simulation.duration_s / dt).round() as u64;
    let output_s = scn.simulation.output_interval_s;
    let stride = ((output_s / dt).round() as u64).max(1);
    // Output more often than the model steps: the samples inside each step come from
    // its dense output, at every multiple of the output interval.
    let dense = output_s < dt * (1.0 - 1e-9);
    let instant_tol_s = 1e-9 * output_s;
    let mut next_instant: u64 = 1;
    // The window starts at its exact time, inside the step `window_start_step` at the
    // fraction `window_start_frac` of it: the ledgers at that step's two ends are
    // interpolated there (linearly: the energies are integrals, smooth across a step, so
    // the error is h²/8 of the power's rate, ~1e-6 of a window's energy at 10 ms).
    let window_start_s = (n_steps as f64 * dt - window_length_s(scn)).max(0.0);
    let steps_before = window_start_s / dt;
    let mut window_start_step = (steps_before + 1e-9).floor() as u64;
    let mut window_start_frac = steps_before - window_start_step as f64;
    if window_start_frac < 1e-9 {
        window_start_frac = 0.0;
    }
    if window_start_step >= n_steps {
        window_start_step = n_steps.saturating_sub(1);
        window_start_frac = 0.0;
    }
    let mut window_before: Option<(Ledger, f64)> = None;
    let has_mechanism = model.mechanism_state().is_some();
    let watch = crate::divergence::Watch::new(setup, dt);
    let initial = model.ledger();
    let mut books = Books {
        initial,
        window_start: initial,
        stats: WindowStats::start(model.shaft_position_m(), dt, has_mechanism),
        drawn_start_j: hooks.energy_drawn_j(),
        wave: None,
    };
    let keeping = observer.keeps_samples();
    // Samples are computed when someone reads them: the observer, the output, or hooks
    // that read the latest one.
    let sampling = keeping || observer.reads_samples() || hooks.reads_samples();
    let mut latest = if sampling {
        model.sample()
    } else {
        Sample::default()
    };
    hooks.fill_sample(&mut latest);
    let mut out = Outlet {
        sampling,
        keeping,
        hooks_read: hooks.reads_samples(),
        latest,
        samples: Vec::with_capacity(if keeping {
            (n_steps / stride + 1) as usize
        } else {
            0
        }),
        mechanism: Vec::new(),
    };
    let mut counts0 = model.counters();
    let mut actuators = model.actuators();
    let declared = model.declared_actuators();
    if dense && sampling && !model.keep_dense_output() {
        return Err(no_dense_output(model.kind(), dt, output_s));
    }
    let mut stopped = !out.emit(None, hooks, model, observer);
    let mut stopped_at_s = model.time_s();
    for k in 0..n_steps {
        if stopped {
            break;
        }
        if k == window_start_step {
            books.window_start = model.ledger();
            if window_start_frac > 0.0 {
                window_before = Some((books.window_start, hooks.energy_drawn_j()));
            }
            // The window's events are those booked from here on.
            model.take_priced_events();
            books.drawn_start_j = hooks.energy_drawn_j();
            books.stats = WindowStats::start(model.shaft_position_m(), dt, has_mechanism);
            counts0 = model.counters();
        }
        let mut next = actuators;
        let now_s = model.time_s();
        if hooks.samples_every_step() {
            let fresh = model.sample();
            hooks.before_step(now_s, &fresh, &mut next);
        } else {
            hooks.before_step(now_s, &out.latest, &mut next);
        }
        if let Some(why) = hooks.failure() {
            return Err(RunError::Model(ModelError::Actuator(why)));
        }
        for change in hooks.take_model_changes() {
            model.apply_change(&change)?;
            match &change {
                ModelChange::Wave(w) => {
                    let rho = scn.water.density_kg_m3;
                    let incident = books.wave.get_or_insert_with(|| IncidentWave {
                        history: crate::waves::WaveHistory::new(setup.wave.clone()),
                        changes_s: Vec::new(),
                        // Until the first change the wave was the setup's.
                        flux_j_per_m: setup.wave.energy_flux_w_per_m(rho)
                            * (now_s - window_start_s).max(0.0),
                        covered_s: (now_s - window_start_s).max(0.0),
                    });
                    incident.history.push((**w).clone());
                    incident.changes_s.push((w.at_s, w.end_s()));
                }
                // Losses store nothing: the ledger books what they dissipate from now on.
                ModelChange::Losses(_) => {}
            }
        }
        if next != actuators {
            if let Some(name) = declared.undeclared_change(&actuators, &next) {
                return Err(RunError::Model(ModelError::Actuator(format!(
                    "the {} model has no actuator input {name}",
                    model.kind()
                ))));
            }
            model.set_actuators(&next)?;
            actuators = next;
        }
        let failure = match model.step() {
            Ok(_) => watch.after_step(k + 1, model, &books.initial).err(),
            Err(e @ ModelError::Unstable { .. }) => Some(e),
            Err(e) => return Err(e.into()),
        };
        if let Some(error) = failure {
            let output = books.output(model, hooks, setup, counts0, out, false);
            return Err(RunError::Diverged {
                error,
                output: Box::new(output),
            });
        }
        if let Some((before, drawn_before_j)) = window_before.take() {
            let after = model.ledger();
            books.window_start = before.lerp(&after, window_start_frac);
            books.drawn_start_j += (hooks.energy_drawn_j() - drawn_before_j) * window_start_frac;
        }
        let mech = model.mechanism_state();
        let in_window = if k == window_start_step {
            1.0 - window_start_frac
        } else {
            1.0
        };
        books.stats.after_step(
            model.step_position_range_m(),
            model.step_engaged_time_s() * in_window,
            mech.as_ref(),
        );
        if let Some(w) = books.wave.as_mut().filter(|_| k >= window_start_step) {
            // The flux at the middle of the step's part inside the window.
            let t_end_s = model.time_s();
            let part_s = dt * in_window;
            let flux = w
                .history
                .energy_flux_w_per_m(scn.water.density_kg_m3, t_end_s - 0.5 * part_s);
            w.flux_j_per_m += flux * part_s;
            w.covered_s += part_s;
        }
        if dense {
            let t_end_s = model.time_s();
            loop {
                let t_s = next_instant as f64 * output_s;
                if t_s > t_end_s + instant_tol_s || stopped {
                    break;
                }
                next_instant += 1;
                let fresh = if !sampling {
                    None
                } else if t_end_s - t_s <= instant_tol_s {
                    Some(model.sample())
                } else {
                    let Some(s) = model.sample_inside(t_s) else {
                        return Err(no_dense_output(model.kind(), dt, output_s));
                    };
                    Some(s)
                };
                stopped = !out.emit(fresh, hooks, model, observer);
                stopped_at_s = t_s.min(t_end_s);
            }
        } else if (k + 1) % stride == 0 {
            let fresh = sampling.then(|| model.sample());
            stopped = !out.emit(fresh, hooks, model, observer);
            stopped_at_s = model.time_s();
        }
    }
    let output = books.output(model, hooks, setup, counts0, out, !stopped);
    if stopped {
        // The instant of the last sample (inside the last step with dense output).
        return Err(RunError::Interrupted {
            time_s: stopped_at_s,
            output: Box::new(output),
        });
    }
    let audit = &output.summary.energy_audit;
    if audit.residual_fraction > energy::AUDIT_FAIL_FRACTION {
        return Err(RunError::Audit {
            residual_j: audit.residual_j,
            fraction: audit.residual_fraction,
        });
    }
    Ok(output)
}
