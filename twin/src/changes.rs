//! Timed changes of a running scenario: hooks over the scenario's controllers that apply
//! its `[[changes]]` ([`crate::scenario::Change`]) and the changes asked for while it runs
//! ([`Requests`], the live server's), each at the first step that starts at or after its
//! time, through the model contract: the brake's load coefficient and the frame's tilt
//! servo through the actuators (their work is the ledger's), a controller's mode and
//! set-point through [`Hooks::retune`], the wave's height and period as a change of the
//! model itself ([`ModelChange::Wave`], through [`Hooks::take_model_changes`]).
//!
//! Every change applied is written in the [`Journal`] with the time of the step it acted
//! at, so the changes of a live session, written back as `[[changes]]`, replay it bit for
//! bit. A value is checked as `--set` checks it, on the scenario as the changes before it
//! left it; a refused value's message is `--set`'s.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use crate::model::{ActuatorSet, Actuators, Hooks, ModelChange};
use crate::scenario::{
    check_change, drop_replaced, is_loss_change_key, is_wave_change_key, Change, Scenario,
    ScenarioError, CHANGE_KEYS,
};
use crate::signals::Sample;
use crate::waves::{WaveChange, WaveHistory};

/// A change applies at a step that starts at most this much before its time, s (so a
/// time written with fewer digits than the step's grid still meets its step).
const AT_TOLERANCE_S: f64 = 1e-9;

/// Where a change came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// The scenario's `[[changes]]`.
    Scenario,
    /// Asked for while the run went (Foxglove's Parameters panel).
    Live,
}

impl Origin {
    /// `scenario` or `live`.
    pub fn name(self) -> &'static str {
        match self {
            Origin::Scenario => "scenario",
            Origin::Live => "live",
        }
    }
}

/// A change as it was applied.
#[derive(Debug, Clone, PartialEq)]
pub struct Applied {
    /// The change, its `at_s` the start of the step it acted at.
    pub change: Change,
    /// Where it came from.
    pub origin: Origin,
    /// The wave it made, for a change of the wave's keys (what the models were given:
    /// the new field with its phases continued, and its fade), so that whoever shows the
    /// wave (the recording's and the live water surface) follows it.
    pub wave: Option<WaveChange>,
}

/// The changes applied so far, shared with whoever reports them (the recording, the live
/// server, summary.json).
#[derive(Debug, Clone, Default)]
pub struct Journal(Arc<Mutex<Vec<Applied>>>);

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Journal {
    /// The changes from the `from`-th on.
    pub fn since(&self, from: usize) -> Vec<Applied> {
        lock(&self.0)
            .get(from..)
            .map(<[_]>::to_vec)
            .unwrap_or_default()
    }

    /// Every change applied.
    pub fn all(&self) -> Vec<Applied> {
        self.since(0)
    }

    /// Adds a change as applied (by the run's hooks; or a finished run's changes given
    /// again, in order, to a recording made from its samples after the run).
    pub fn push(&self, a: Applied) {
        lock(&self.0).push(a);
    }
}

/// The scenario as the changes so far have left it, and the changes asked for and not yet
/// applied.
#[derive(Debug)]
struct State {
    now: Scenario,
    /// What the scenario would be with the waiting requests too (what a new request is
    /// checked on).
    asked: Scenario,
    queue: Vec<Vec<(String, toml::Value)>>,
}

/// Changes asked for while the run goes (by another thread), taken at the next step.
#[derive(Debug, Clone)]
pub struct Requests {
    state: Arc<Mutex<State>>,
    waiting: Arc<AtomicBool>,
    declared: ActuatorSet,
    model: &'static str,
}

/// The scenario with `set` given as `--set` overrides (the message of a refused value is
/// `--set`'s).
///
/// A key that takes the place of another (`wave.period_s` of a regular wave given by its
/// `frequency_rad_s`) drops that one first ([`crate::scenario::drop_replaced`]).
pub fn with_set(scn: &Scenario, set: &[(String, toml::Value)]) -> Result<Scenario, ScenarioError> {
    let overrides: Vec<String> = set.iter().map(|(k, v)| format!("{k}={v}")).collect();
    let mut text = std::borrow::Cow::Borrowed(scn.text.as_str());
    if set.iter().any(|(k, _)| k == "wave.period_s") {
        if let Ok(mut table) = toml::from_str::<toml::Table>(&scn.text) {
            let before = table.clone();
            for (k, _) in set {
                drop_replaced(&mut table, k);
            }
            if table != before {
                if let Ok(t) = toml::to_string(&table) {
                    text = std::borrow::Cow::Owned(t);
                }
            }
        }
    }
    Scenario::from_str(&text, scn.source.as_deref(), &overrides)
}

/// Checks a change of `set` on `now` for a model with the inputs `declared`: the new
/// scenario, or the message (`--set`'s, naming the key and what was expected).
fn check(
    now: &Scenario,
    set: &[(String, toml::Value)],
    declared: ActuatorSet,
    model: &str,
) -> Result<Scenario, String> {
    let origin = now
        .source
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| crate::scenario::NO_FILE.to_string());
    let refuse = |key: &str, value: &toml::Value, message: String| {
        ScenarioError::Invalid {
            origin: origin.clone(),
            line: None,
            key: key.to_string(),
            set: Some(format!("{key}={value}")),
            message,
        }
        .to_string()
    };
    for (key, value) in set {
        if !CHANGE_KEYS.iter().any(|(k, _)| k == key) {
            let keys: Vec<&str> = CHANGE_KEYS.iter().map(|(k, _)| *k).collect();
            return Err(refuse(
                key,
                value,
                format!(
                    "cannot change during a run; expected one of {}",
                    keys.join(", ")
                ),
            ));
        }
    }
    let after = with_set(now, set).map_err(|e| e.to_string())?;
    for (key, value) in set {
        check_change(now, &after, key).map_err(|m| refuse(key, value, m))?;
        let missing = match key.as_str() {
            "pto.load_coefficient" => !declared.load_coefficient,
            "frame.tilt_deg" => !declared.frame_tilt,
            _ => false,
        };
        if missing {
            return Err(refuse(
                key,
                value,
                format!("the {model} model of this run has no actuator for it (the tilt servo needs frame.tilt_servo = true)"),
            ));
        }
    }
    Ok(after)
}

impl Requests {
    /// Asks for a change: checked now on the scenario as the changes applied and asked
    /// for so far leave it; applied at the next step. The scenario it makes, or the
    /// message of the refusal.
    pub fn ask(&self, set: Vec<(String, toml::Value)>) -> Result<Scenario, String> {
        let mut st = lock(&self.state);
        let after = check(&st.asked, &set, self.declared, self.model)?;
        st.asked = after.clone();
        st.queue.push(set);
        self.waiting.store(true, Ordering::Release);
        Ok(after)
    }

    /// Checks a change as [`Requests::ask`] does, without asking for it.
    pub fn check(&self, set: Vec<(String, toml::Value)>) -> Result<Scenario, String> {
        let st = lock(&self.state);
        check(&st.asked, &set, self.declared, self.model)
    }

    /// The scenario as the changes applied and asked for leave it.
    pub fn scenario(&self) -> Scenario {
        lock(&self.state).asked.clone()
    }
}

/// The hooks of a run with timed changes: `inner` (the scenario's controllers) after the
/// changes due at each step.
pub struct Timed {
    inner: Box<dyn Hooks>,
    /// The scenario's changes, in order of time, and the next one.
    scheduled: Vec<Change>,
    next: usize,
    state: Arc<Mutex<State>>,
    waiting: Arc<AtomicBool>,
    journal: Journal,
    failure: Option<String>,
    /// The scenario the run started with (its wave is the models' first).
    start: Scenario,
    /// The wave as the changes so far have left it (made at the first change of it).
    wave: Option<WaveHistory>,
    /// The changes of the model the last step's changes made, for the driver.
    model_changes: Vec<ModelChange>,
}

impl std::fmt::Debug for Timed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Timed")
            .field("scheduled", &self.scheduled)
            .field("next", &self.next)
            .finish_non_exhaustive()
    }
}

impl Timed {
    /// The scenario's changes over its controllers `inner`.
    pub fn new(scn: &Scenario, inner: Box<dyn Hooks>) -> Self {
        let mut scheduled = scn.changes.clone();
        scheduled.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        Self {
            inner,
            scheduled,
            next: 0,
            state: Arc::new(Mutex::new(State {
                now: scn.clone(),
                asked: scn.clone(),
                queue: Vec::new(),
            })),
            waiting: Arc::new(AtomicBool::new(false)),
            journal: Journal::default(),
            failure: None,
            start: scn.clone(),
            wave: None,
            model_changes: Vec::new(),
        }
    }

    /// The journal of the changes applied.
    pub fn journal(&self) -> Journal {
        self.journal.clone()
    }

    /// A handle to ask for changes while the run goes, for a model with the inputs
    /// `declared` (`model` its name, for messages).
    pub fn requests(&self, declared: ActuatorSet, model: &'static str) -> Requests {
        Requests {
            state: Arc::clone(&self.state),
            waiting: Arc::clone(&self.waiting),
            declared,
            model,
        }
    }

    /// Applies one change at `time_s`.
    fn apply(
        &mut self,
        time_s: f64,
        set: Vec<(String, toml::Value)>,
        origin: Origin,
        actuators: &mut Actuators,
    ) {
        let mut st = lock(&self.state);
        let after = match with_set(&st.now, &set) {
            Ok(a) => a,
            Err(e) => {
                // Checked when it was read or asked for: only a change made meanwhile by
                // another can make it fail here.
                self.failure = Some(format!("a change at t = {time_s} s: {e}"));
                return;
            }
        };
        let mut control = false;
        let mut wave = false;
        let mut losses = false;
        for (key, _) in &set {
            match key.as_str() {
                "pto.load_coefficient" => {
                    actuators.load_coefficient_n_m_s_rad = after.pto.load_coefficient;
                }
                "frame.tilt_deg" => actuators.frame_tilt_rad = after.frame.tilt_deg.to_radians(),
                k if is_wave_change_key(k) => wave = true,
                k if is_loss_change_key(k) => losses = true,
                _ => control = true,
            }
        }
        let mut made = None;
        if wave {
            match wave_change(&mut self.wave, &self.start, &after, time_s) {
                Ok(c) => {
                    self.model_changes
                        .push(ModelChange::Wave(Box::new(c.clone())));
                    made = Some(c);
                }
                Err(e) => {
                    self.failure = Some(format!("a change at t = {time_s} s: {e}"));
                    return;
                }
            }
        }
        if losses {
            self.model_changes
                .push(ModelChange::Losses(crate::setup::mechanism_losses(
                    &after.pto.losses,
                )));
        }
        if control {
            if let Err(e) = self.inner.retune(&after.control) {
                self.failure = Some(format!("a change at t = {time_s} s: {e}"));
                return;
            }
        }
        st.now = after;
        if origin == Origin::Scenario {
            // The live requests waiting were checked on the scenario before this change.
            let waiting: Vec<(String, toml::Value)> = st.queue.iter().flatten().cloned().collect();
            st.asked = match with_set(&st.now, &waiting) {
                Ok(a) if !waiting.is_empty() => a,
                _ => st.now.clone(),
            };
        }
        drop(st);
        self.journal.push(Applied {
            change: Change { at_s: time_s, set },
            origin,
            wave: made,
        });
    }
}

impl Hooks for Timed {
    fn before_step(&mut self, time_s: f64, sample: &Sample, actuators: &mut Actuators) {
        while let Some(c) = self.scheduled.get(self.next) {
            if c.at_s > time_s + AT_TOLERANCE_S {
                break;
            }
            let set = c.set.clone();
            self.next += 1;
            self.apply(time_s, set, Origin::Scenario, actuators);
        }
        if self.waiting.swap(false, Ordering::Acquire) {
            let asked = std::mem::take(&mut lock(&self.state).queue);
            for set in asked {
                self.apply(time_s, set, Origin::Live, actuators);
            }
        }
        self.inner.before_step(time_s, sample, actuators);
    }

    fn samples_every_step(&self) -> bool {
        self.inner.samples_every_step()
    }

    /// The changes read the time alone: the sample is read if the controllers read it.
    fn reads_samples(&self) -> bool {
        self.inner.reads_samples()
    }

    fn energy_drawn_j(&self) -> f64 {
        self.inner.energy_drawn_j()
    }

    fn fill_sample(&self, sample: &mut Sample) {
        self.inner.fill_sample(sample);
    }

    fn failure(&self) -> Option<String> {
        self.failure.clone().or_else(|| self.inner.failure())
    }

    fn retune(&mut self, control: &crate::scenario::Control) -> Result<(), String> {
        self.inner.retune(control)
    }

    fn take_model_changes(&mut self) -> Vec<ModelChange> {
        let mut out = std::mem::take(&mut self.model_changes);
        out.extend(self.inner.take_model_changes());
        out
    }
}

/// The change of the wave that `after` (the scenario after a change of a wave key) makes
/// at `time_s`, from the wave in force (`history`, made from the scenario the run started
/// with, `start`, at the first change).
fn wave_change(
    history: &mut Option<WaveHistory>,
    start: &Scenario,
    after: &Scenario,
    time_s: f64,
) -> Result<WaveChange, String> {
    let next = crate::setup::wave_field(after).map_err(|e| e.to_string())?;
    let history = match history {
        Some(h) => h,
        None => {
            let first = crate::setup::wave_field(start).map_err(|e| e.to_string())?;
            history.insert(WaveHistory::new(first))
        }
    };
    history.change(next, time_s).map_err(|e| e.to_string())
}

/// The scenario's controllers with its timed changes (the controllers alone when it has
/// none).
pub fn with_changes(scn: &Scenario, inner: Box<dyn Hooks>) -> Box<dyn Hooks> {
    if scn.changes.is_empty() {
        inner
    } else {
        Box::new(Timed::new(scn, inner))
    }
}

/// Checks that a model with the inputs `declared` (`model` its name) can take the
/// scenario's `[[changes]]` (a tilt change needs the frame's tilt servo): the
/// error names the file, the key and the change's time.
pub fn check_declared(
    scn: &Scenario,
    declared: ActuatorSet,
    model: &str,
) -> Result<(), ScenarioError> {
    for c in &scn.changes {
        for (key, _) in &c.set {
            let missing = match key.as_str() {
                "pto.load_coefficient" => !declared.load_coefficient,
                "frame.tilt_deg" => !declared.frame_tilt,
                _ => false,
            };
            if missing {
                return Err(ScenarioError::Invalid {
                    origin: scn
                        .source
                        .as_ref()
                        .map(|p| p.display().to_string())
                        .unwrap_or_else(|| crate::scenario::NO_FILE.to_string()),
                    line: None,
                    key: key.clone(),
                    set: None,
                    message: format!(
                        "the [[changes]] at_s = {} cannot act: the {model} model of this run has \
                         no actuator for it (the tilt servo needs frame.tilt_servo = true)",
                        c.at_s
                    ),
                });
            }
        }
    }
    Ok(())
}
