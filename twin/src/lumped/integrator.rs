//! The fixed-step RK4 integrator of the lumped model, with events located inside a step
//! by Illinois regula falsi and the step resumed from each event in the new mode.

use super::events::Event;
use super::model::{idx, Clutch, Forces, LumpedEquations, Mode, Need, Result, State};
use crate::model::{Counters, ModelError, ENGAGEMENT_CHATTER_S};

const EVENT_TIME_TOL_S: f64 = 1e-12;
/// Output-shaft speed the input imposes below which a shaft whose flywheel has just
/// stopped is taken to rest with it (1e-6 rad/s ≈ 1e-8 m/s of the rack).
const REST_SPEED_RAD_S: f64 = 1e-6;

/// Scratch buffers of the integrator.
#[derive(Debug, Clone)]
pub struct Integrator {
    k: [Vec<f64>; 4],
    /// The forces of the RK4 stages (not read: their evaluations' scratch).
    stage_forces: Forces,
    tmp: Vec<f64>,
    y_try: Vec<f64>,
    y0: Vec<f64>,
    y1: Vec<f64>,
    scratch: Vec<f64>,
    ev0: Vec<(Event, f64)>,
    ev1: Vec<(Event, f64)>,
    /// What `ev1` holds the event functions of, when they are a sub-step end's: its
    /// time's bits, the mode, the sliding side's bits and the kept derivative's
    /// generation (the next sub-step's start, at the same state, has the same values).
    ev1_at: Option<(u64, Mode, u64, u64)>,
    /// Counters of the run.
    pub counters: Counters,
    /// What the last step covered: the lowest and highest shaft position within it and
    /// the time its clutch was engaged.
    pub last_step: StepCoverage,
    velocity_sign: f64,
    recent: [Option<(f64, Event)>; 6],
    /// When the clutch last released, s (an engagement within
    /// [`ENGAGEMENT_CHATTER_S`] of it is not a new episode).
    last_release_s: f64,
    /// The derivative at the end of the last sub-step, with its time, mode and state:
    /// the next sub-step's k1 and its engaged event function are that evaluation.
    memo: Memo,
    /// The last step's sub-steps, kept when output is wanted between steps.
    dense: Dense,
}

/// One sub-step of the last step, from `t0_s` over `h_s` in `mode`: its two ends and
/// their derivatives, the cubic Hermite interpolant's data (dense output).
#[derive(Debug, Clone, Default)]
struct Piece {
    t0_s: f64,
    h_s: f64,
    mode: Option<Mode>,
    y0: Vec<f64>,
    y1: Vec<f64>,
    dy0: Vec<f64>,
    dy1: Vec<f64>,
    /// Whether `dy1` is the derivative at the end (a sub-step cut at an event, or one
    /// held at rest, did not evaluate it: it is evaluated when a sample needs it).
    dy1_known: bool,
}

/// The sub-steps of the last step (buffers reused from step to step).
#[derive(Debug, Clone, Default)]
struct Dense {
    enabled: bool,
    pieces: Vec<Piece>,
    len: usize,
}

impl Dense {
    /// Keeps a sub-step (when enabled). Its start, end and derivative at the start are
    /// taken by exchanging buffers of the same length: the caller's hold the piece's old
    /// values afterwards (its scratch, overwritten before it is read again).
    #[allow(clippy::too_many_arguments)]
    fn keep(
        &mut self,
        t0_s: f64,
        h_s: f64,
        mode: Mode,
        y0: &mut Vec<f64>,
        y1: &mut Vec<f64>,
        dy0: &mut Vec<f64>,
        dy1: Option<&[f64]>,
    ) {
        if !self.enabled {
            return;
        }
        if self.len == self.pieces.len() {
            self.pieces.push(Piece {
                y0: vec![0.0; y0.len()],
                y1: vec![0.0; y0.len()],
                dy0: vec![0.0; y0.len()],
                dy1: vec![0.0; y0.len()],
                ..Piece::default()
            });
        }
        let p = &mut self.pieces[self.len];
        self.len += 1;
        p.t0_s = t0_s;
        p.h_s = h_s;
        p.mode = Some(mode);
        std::mem::swap(&mut p.y0, y0);
        std::mem::swap(&mut p.y1, y1);
        std::mem::swap(&mut p.dy0, dy0);
        p.dy1_known = dy1.is_some();
        if let Some(d) = dy1 {
            p.dy1.copy_from_slice(d);
        }
    }
}

/// What a step covered, from its sub-steps between events.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepCoverage {
    /// Lowest shaft position in the step.
    pub low_m: f64,
    /// Highest shaft position in the step.
    pub high_m: f64,
    /// Time a clutch was engaged in the step.
    pub engaged_s: f64,
}

impl StepCoverage {
    fn start(position_m: f64) -> Self {
        Self {
            low_m: position_m,
            high_m: position_m,
            engaged_s: 0.0,
        }
    }

    /// Takes in a sub-step of `h` in `mode` from `y0` to `y1`. A turning point inside it
    /// (the velocity changing sign without an event, as without a clutch) is the extremum
    /// of the cubic Hermite interpolant of its two ends, fourth-order accurate as RK4.
    fn sub_step(&mut self, y0: &[f64], y1: &[f64], h: f64, mode: Mode) {
        let (x0, v0) = (y0[idx::POSITION], y0[idx::VELOCITY]);
        let (x1, v1) = (y1[idx::POSITION], y1[idx::VELOCITY]);
        self.low_m = self.low_m.min(x1);
        self.high_m = self.high_m.max(x1);
        if v0 * v1 < 0.0 && h > 0.0 {
            if let Some(x) = hermite_turning_point_m(x0, v0, x1, v1, h) {
                self.low_m = self.low_m.min(x);
                self.high_m = self.high_m.max(x);
            }
        }
        if matches!(mode.clutch, Clutch::Engaged(_)) && !mode.stuck {
            self.engaged_s += h;
        }
    }
}

/// The position where the cubic Hermite interpolant of (x0, v0) and (x1, v1) over `h`
/// has zero velocity, for end velocities of opposite signs (one root in the step).
pub(crate) fn hermite_turning_point_m(x0: f64, v0: f64, x1: f64, v1: f64, h: f64) -> Option<f64> {
    // x(s) = h00 x0 + h10 h v0 + h01 x1 + h11 h v1, s ∈ [0, 1]; x'(s)/h is the quadratic
    // a s² + b s + c with these coefficients.
    let d = (x1 - x0) / h;
    let a = 3.0 * (v0 + v1) - 6.0 * d;
    let b = 6.0 * d - 4.0 * v0 - 2.0 * v1;
    let c = v0;
    let s = if a.abs() < 1e-14 * (b.abs() + c.abs()) {
        -c / b
    } else {
        let disc = (b * b - 4.0 * a * c).max(0.0).sqrt();
        // The root in [0, 1] (the velocity changes sign once): the stable forms.
        let q = -0.5 * (b + b.signum() * disc);
        let r1 = q / a;
        let r2 = if q != 0.0 { c / q } else { r1 };
        if (0.0..=1.0).contains(&r1) {
            r1
        } else {
            r2
        }
    };
    if !(0.0..=1.0).contains(&s) {
        return None;
    }
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    Some(h00 * x0 + h10 * h * v0 + h01 * x1 + h11 * h * v1)
}

/// The interior maximum (s ∈ (0, 1), value) of the cubic Hermite through (0, g0) and
/// (1, g1) with slopes m0 and m1 (per unit s), when it has one.
fn hermite_peak(g0: f64, m0: f64, g1: f64, m1: f64) -> Option<(f64, f64)> {
    // p'(s) = a s² + b s + c.
    let a = 6.0 * g0 + 3.0 * m0 - 6.0 * g1 + 3.0 * m1;
    let b = -6.0 * g0 - 4.0 * m0 + 6.0 * g1 - 2.0 * m1;
    let c = m0;
    let p = |s: f64| {
        let (s2, s3) = (s * s, s * s * s);
        (2.0 * s3 - 3.0 * s2 + 1.0) * g0
            + (s3 - 2.0 * s2 + s) * m0
            + (-2.0 * s3 + 3.0 * s2) * g1
            + (s3 - s2) * m1
    };
    let roots: [Option<f64>; 2] = if a.abs() < 1e-300 {
        [(b != 0.0).then(|| -c / b), None]
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            return None;
        }
        let q = -0.5 * (b + b.signum() * disc.sqrt());
        [Some(q / a), (q != 0.0).then(|| c / q)]
    };
    roots
        .into_iter()
        .flatten()
        .filter(|s| *s > 0.0 && *s < 1.0)
        .map(|s| (s, p(s)))
        .max_by(|x, y| x.1.total_cmp(&y.1))
}

/// One derivative evaluation kept for reuse (see [`Integrator::invalidate`]).
#[derive(Debug, Clone, Default)]
struct Memo {
    valid: bool,
    /// Counts the evaluations kept.
    generation: u64,
    t_bits: u64,
    mode: Option<Mode>,
    y: Vec<f64>,
    dy: Vec<f64>,
    forces: Forces,
}

impl Memo {
    /// Whether the kept evaluation is the derivative at (t, y, mode): the same time and
    /// mode and the same states the derivative reads (it reads neither the energy
    /// integrals nor the flywheel angle).
    fn holds(&self, t: f64, y: &[f64], mode: Mode) -> bool {
        self.valid
            && self.t_bits == t.to_bits()
            && self.mode == Some(mode)
            && self.y.len() == y.len()
            && equal(&self.y[..idx::FLYWHEEL_ANGLE], &y[..idx::FLYWHEEL_ANGLE])
            && equal(&self.y[idx::RADIATION..], &y[idx::RADIATION..])
    }
}

/// Whether two slices of the same length are equal element by element (as `==`), every
/// pair compared (no early exit, so the compiler vectorises it).
fn equal(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).fold(true, |all, (x, y)| all & (x == y))
}

impl Integrator {
    /// Buffers for a model.
    pub fn new(model: &LumpedEquations) -> Self {
        let n = model.state_len();
        Self {
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            stage_forces: Forces::default(),
            tmp: vec![0.0; n],
            y_try: vec![0.0; n],
            y0: vec![0.0; n],
            y1: vec![0.0; n],
            scratch: vec![0.0; n],
            ev0: Vec::new(),
            ev1: Vec::new(),
            ev1_at: None,
            counters: Counters::default(),
            last_step: StepCoverage::default(),
            velocity_sign: 0.0,
            recent: [None; 6],
            last_release_s: f64::NEG_INFINITY,
            memo: Memo {
                y: vec![0.0; n],
                dy: vec![0.0; n],
                ..Memo::default()
            },
            dense: Dense::default(),
        }
    }

    /// Keeps every sub-step of each step from now on, for [`Integrator::state_at`].
    pub fn keep_dense_output(&mut self) {
        self.dense.enabled = true;
    }

    /// The state at `t_s` inside the last step, into `y`, with the mode of the sub-step
    /// it falls in (an instant at an event belongs to the sub-step that ends there): the
    /// cubic Hermite interpolant of the sub-step's ends and derivatives, fourth-order
    /// accurate as RK4's own step, with the mode's constraints. Of the energy integrals
    /// only the generated energy is interpolated (a sample reads no other; the rest of
    /// `y` there is left as it is). `None` when dense output is off or `t_s` is outside
    /// the last step.
    pub fn state_at(&mut self, m: &LumpedEquations, t_s: f64, y: &mut [f64]) -> Option<Mode> {
        let d = &mut self.dense;
        let tol = EVENT_TIME_TOL_S;
        let p = d.pieces[..d.len]
            .iter_mut()
            .find(|p| t_s <= p.t0_s + p.h_s + tol && t_s >= p.t0_s - tol)?;
        let mode = p.mode?;
        if !p.dy1_known {
            m.rates(p.t0_s + p.h_s, &p.y1, mode, &mut p.dy1);
            p.dy1_known = true;
        }
        let h = p.h_s;
        let s = if h > 0.0 {
            ((t_s - p.t0_s) / h).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = (s3 - 2.0 * s2 + s) * h;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = (s3 - s2) * h;
        // The states the derivative and a sample read: the motion, the flywheel's angle,
        // the generated energy and the radiation memory (the other energy integrals are
        // left as they are in `y`).
        for part in [0..idx::E_BRAKE + 1, idx::RADIATION..y.len()] {
            let (out, a, b) = (
                &mut y[part.clone()],
                &p.y0[part.clone()],
                &p.y1[part.clone()],
            );
            let (da, db) = (&p.dy0[part.clone()], &p.dy1[part]);
            for ((((out, a), b), da), db) in out.iter_mut().zip(a).zip(b).zip(da).zip(db) {
                *out = h00 * a + h10 * da + h01 * b + h11 * db;
            }
        }
        Self::mode_constraints(m, mode, &p.y0, y);
        Some(mode)
    }

    /// The last events applied, oldest first, with their times.
    #[cfg(test)]
    pub(crate) fn recent_events(&self) -> impl Iterator<Item = (f64, Event)> + '_ {
        self.recent.iter().flatten().copied()
    }

    /// Forgets the kept derivative: the equations changed (an actuator, a force clock).
    pub fn invalidate(&mut self) {
        self.memo.valid = false;
    }

    /// The derivative at (t, y, mode) into `k[0]`, from the kept evaluation when it is
    /// the same; returns its forces and whether it was the kept one.
    fn first_stage(
        &mut self,
        m: &LumpedEquations,
        t: f64,
        y: &[f64],
        mode: Mode,
    ) -> (Forces, bool) {
        let memo = &mut self.memo;
        if memo.holds(t, y, mode) {
            // The kept rates become k1 by exchange; the memo, without them, is spent
            // (the sub-step's end keeps the next one).
            std::mem::swap(&mut self.k[0], &mut memo.dy);
            memo.valid = false;
            return (memo.forces, true);
        }
        (m.derivative(t, y, mode, &mut self.k[0]), false)
    }

    /// The derivative at (t, y, mode), from the kept evaluation when it is the same, else
    /// evaluated and kept (an output sample at a step's end is the next step's k1).
    pub fn derivative_kept(
        &mut self,
        m: &LumpedEquations,
        t: f64,
        y: &[f64],
        mode: Mode,
    ) -> (Forces, &[f64]) {
        let memo = &self.memo;
        if !memo.holds(t, y, mode) {
            self.keep(m, t, y, mode);
        }
        (self.memo.forces, &self.memo.dy)
    }

    /// Evaluates and keeps the derivative at (t, y, mode).
    fn keep(&mut self, m: &LumpedEquations, t: f64, y: &[f64], mode: Mode) {
        let memo = &mut self.memo;
        m.evaluate_into(Need::All, t, y, mode, &mut memo.dy, &mut memo.forces);
        memo.y.copy_from_slice(y);
        memo.t_bits = t.to_bits();
        memo.mode = Some(mode);
        memo.valid = true;
        memo.generation = memo.generation.wrapping_add(1);
    }

    /// RK4 with k1 (the derivative at (t, y)) already in `k[0]`.
    fn rk4_from_k1(&mut self, m: &LumpedEquations, t: f64, y: &[f64], mode: Mode, h: f64) {
        let [k1, k2, k3, k4] = &mut self.k;
        let f = &mut self.stage_forces;
        // The stage sums as zips without indices: no bounds checks, so the compiler
        // vectorises them (each element's operations unchanged, so the same bits). The
        // stages need only the states the derivative reads: the energy integrals and the
        // flywheel angle are summed once, at the end.
        let stage = |tmp: &mut [f64], k: &[f64], c: f64| {
            for part in [0..idx::FLYWHEEL_ANGLE, idx::RADIATION..tmp.len()] {
                let (tmp, y, k) = (&mut tmp[part.clone()], &y[part.clone()], &k[part]);
                for ((t, yi), ki) in tmp.iter_mut().zip(y).zip(k) {
                    *t = yi + c * ki;
                }
            }
        };
        stage(&mut self.tmp, k1, 0.5 * h);
        m.evaluate_into(Need::Rates, t + 0.5 * h, &self.tmp, mode, k2, f);
        stage(&mut self.tmp, k2, 0.5 * h);
        m.evaluate_into(Need::Rates, t + 0.5 * h, &self.tmp, mode, k3, f);
        stage(&mut self.tmp, k3, h);
        m.evaluate_into(Need::Rates, t + h, &self.tmp, mode, k4, f);
        let sixth = h / 6.0;
        for ((((out, yi), a), (b, c)), d) in self
            .y_try
            .iter_mut()
            .zip(y)
            .zip(k1.iter())
            .zip(k2.iter().zip(k3.iter()))
            .zip(k4.iter())
        {
            *out = yi + sixth * (a + 2.0 * b + 2.0 * c + d);
        }
        Self::mode_constraints(m, mode, y, &mut self.y_try);
    }

    /// What the mode holds exactly whatever the integration's rounding: a stuck shaft at
    /// rest, an engaged flywheel at the input's speed, a free one that stopped at zero.
    fn mode_constraints(m: &LumpedEquations, mode: Mode, y0: &[f64], y: &mut [f64]) {
        if mode.stuck {
            y[idx::VELOCITY] = 0.0;
        }
        if let (Clutch::Engaged(d), Some(b)) = (mode.clutch, m.brmc()) {
            // Engaged, the flywheel speed is the input's: keep them equal to the last bit.
            y[idx::FLYWHEEL_SPEED] =
                (b.ratio_rad_per_m() * f64::from(d) * y[idx::VELOCITY]).max(0.0);
        }
        if let Clutch::Free = mode.clutch {
            if y[idx::FLYWHEEL_SPEED] < 0.0 && y0[idx::FLYWHEEL_SPEED] <= 0.0 {
                y[idx::FLYWHEEL_SPEED] = 0.0;
            }
        }
    }

    /// Advances the state by one fixed step `h`, locating and handling every event in it.
    pub fn step(&mut self, m: &LumpedEquations, s: &mut State, h: f64) -> Result<()> {
        self.step_to(m, s, s.t_s + h)
    }

    /// Advances the state to `t_end` (one fixed step ending exactly there), locating
    /// and handling every event on the way.
    pub fn step_to(&mut self, m: &LumpedEquations, s: &mut State, t_end: f64) -> Result<()> {
        let h = t_end - s.t_s;
        self.last_step = StepCoverage::start(s.position_m());
        self.dense.len = 0;
        let mut guard = 0;
        loop {
            let remaining = t_end - s.t_s;
            if remaining <= EVENT_TIME_TOL_S {
                s.t_s = t_end;
                break;
            }
            guard += 1;
            if guard > 64 {
                return Err(ModelError::unstable(
                    s.t_s,
                    format!(
                        "more than 64 mode switches in one step (chattering; last events {:?}, mode {:?})",
                        self.recent.iter().flatten().collect::<Vec<_>>(),
                        s.mode
                    ),
                    h,
                    f64::INFINITY,
                ));
            }
            let mut y0 = std::mem::take(&mut self.y0);
            y0.copy_from_slice(&s.y);
            // The sub-step slides the way its start's velocity says (at rest, the way
            // the net force says: the derivative's own choice at slide 0).
            let v0 = y0[idx::VELOCITY];
            s.mode.slide = if v0 > 0.0 {
                1
            } else if v0 < 0.0 {
                -1
            } else {
                0
            };
            let (f0, mut kept) = self.first_stage(m, s.t_s, &y0, s.mode);
            // The side the shaft moves to: at rest (v = 0, which `signum` would call +1)
            // the side it accelerates to.
            self.velocity_sign = if v0 != 0.0 {
                v0.signum()
            } else if f0.acceleration_m_s2 != 0.0 {
                f0.acceleration_m_s2.signum()
            } else {
                0.0
            };
            if s.mode.slide == 0 && !s.mode.stuck {
                s.mode.slide = self.velocity_sign as i8;
            }
            // The HFW branch's power sign, held over the sub-step from its start (kept
            // across sub-steps; an event that changes the motion lets it be taken anew):
            // the acceleration's sign times the side the shaft moves to, so a shaft
            // leaving rest (v = 0, as a located reversal leaves it) takes power, m_s/η_h,
            // from the start. The first stage was evaluated without a held sign, which at
            // rest is the branch's other mass: evaluated again in the held mode.
            let mut f0 = f0;
            if s.mode.hfw_power == 0 && m.hfw.is_some() && !s.mode.stuck {
                let p = f0.acceleration_m_s2 * self.velocity_sign;
                s.mode.hfw_power = if p > 0.0 {
                    1
                } else if p < 0.0 {
                    -1
                } else {
                    0
                };
                if v0 == 0.0 && s.mode.hfw_power != 0 {
                    (f0, kept) = self.first_stage(m, s.t_s, &y0, s.mode);
                }
            }
            let mode = s.mode;
            // At the last sub-step's end, in its mode, from its kept derivative: the
            // event functions it ended with.
            let at = (
                s.t_s.to_bits(),
                mode,
                self.velocity_sign.to_bits(),
                self.memo.generation,
            );
            if kept && self.ev1_at == Some(at) {
                self.ev0.clone_from(&self.ev1);
            } else {
                m.event_values(
                    s.t_s,
                    &y0,
                    mode,
                    self.velocity_sign,
                    Some(&f0),
                    &mut self.scratch,
                    &mut self.ev0,
                );
            }
            // A mode already violated at the start of the sub-step (a tie resolved the
            // wrong way by rounding at the previous event) switches at once.
            // An end-stop beyond which the buoy already is (a bumper that let go) is met
            // only by crossing back, so its contact is not a violation.
            if let Some(&(ev, _)) = self
                .ev0
                .iter()
                .find(|(e, v)| *v > 0.0 && !matches!(e, Event::EndStopContact(_)))
            {
                // A free shaft at its turning point, its speed within rounding of zero
                // (an event located there leaves |v| ~ 1e-22 m/s of either sign): its
                // sign would engage the clutch on a stopped flywheel, turn the sliding
                // friction and the HFW's power sign at every sub-step of no length. It
                // rests instead, held if the static balance says so, and leaves the way
                // the net force says.
                let n = m
                    .brmc()
                    .map_or(f64::INFINITY, |b| b.imposed_speed_rad_s(v0));
                if s.mode.clutch == Clutch::Free
                    && !s.mode.stuck
                    && v0 != 0.0
                    && n < REST_SPEED_RAD_S
                {
                    self.come_to_rest(m, s);
                    s.mode.hfw_power = 0;
                } else {
                    self.apply(m, s, ev);
                }
                self.counters.events += 1;
                self.y0 = y0;
                continue;
            }
            // In an end-stop's contact the sub-steps resolve the bumper's ringing (ω·h ≤ ¼,
            // `LumpedEquations::max_end_stop_dt_s`); elsewhere one sub-step runs to the
            // step's end.
            let limit = m.max_end_stop_dt_s();
            let (h_sub, sub_end) = if mode.end_stop != 0 && remaining > limit {
                let h_sub = remaining / (remaining / limit).ceil();
                (h_sub, s.t_s + h_sub)
            } else {
                (remaining, t_end)
            };
            self.rk4_from_k1(m, s.t_s, &y0, mode, h_sub);
            // The sub-step's end: `y_try` takes the other buffer (every RK4 sub-step
            // writes all of it).
            let mut y1 = std::mem::take(&mut self.y1);
            std::mem::swap(&mut y1, &mut self.y_try);
            // The derivative at the end is the next sub-step's first stage: evaluated
            // once and kept. Engaged, the event function needs its forces; free, the
            // rates of the event functions at both ends show a crossing and its return
            // inside the sub-step (below).
            let kept_end = !mode.stuck;
            if kept_end {
                self.keep(m, sub_end, &y1, mode);
            }
            m.event_values(
                sub_end,
                &y1,
                mode,
                self.velocity_sign,
                kept_end.then_some(&self.memo.forces),
                &mut self.scratch,
                &mut self.ev1,
            );
            self.ev1_at = kept_end.then_some((
                sub_end.to_bits(),
                mode,
                self.velocity_sign.to_bits(),
                self.memo.generation,
            ));
            // Each event that fired, with the right end of its bracket and its value
            // there: a sign change over the sub-step, or a crossing and return inside it
            // (both ends negative, the function's cubic through the ends' values and
            // rates positive in between, and an RK4 sub-step to that point confirming).
            let mut fired: [Option<(Event, f64, f64)>; 6] = [None; 6];
            let mut n_fired = 0;
            for &(e, g0) in &self.ev0 {
                if g0 >= 0.0 || n_fired == fired.len() {
                    continue;
                }
                if let Some(&(_, g1)) = self.ev1.iter().find(|(e1, _)| *e1 == e) {
                    if g1 >= 0.0 {
                        fired[n_fired] = Some((e, h_sub, g1));
                        n_fired += 1;
                    }
                }
            }
            if n_fired == 0 && kept_end {
                let graze = self.grazing(m, mode, h_sub);
                if let Some((e, s_max)) = graze {
                    let tau = s_max * h_sub;
                    let g = self.event_value(m, s.t_s, &y0, mode, tau, e);
                    if g >= 0.0 {
                        fired[0] = Some((e, tau, g));
                        n_fired = 1;
                    }
                }
            }
            if n_fired == 0 {
                self.last_step.sub_step(&y0, &y1, h_sub, mode);
                s.y.copy_from_slice(&y1);
                // k1 is taken afresh at the next sub-step's start.
                let dy1 = kept_end.then_some(&self.memo.dy[..]);
                self.dense
                    .keep(s.t_s, h_sub, mode, &mut y0, &mut y1, &mut self.k[0], dy1);
                s.t_s = sub_end;
                self.y0 = y0;
                self.y1 = y1;
                if sub_end == t_end {
                    break;
                }
                // A contact's sub-step is not a mode switch.
                guard -= 1;
                continue;
            }
            // Locate the earliest event.
            let mut best: Option<(f64, Event)> = None;
            // Whether `y_try` holds the sub-step to the best τ (the last one located).
            let mut held = false;
            for (ev, right, g_right) in fired.into_iter().flatten() {
                let fa = self
                    .ev0
                    .iter()
                    .find(|(e, _)| *e == ev)
                    .map_or(-1.0, |(_, v)| *v);
                let (tau, at_tau) = self.illinois((0.0, fa), (right, g_right), |me, c| {
                    me.event_value(m, s.t_s, &y0, mode, c, ev)
                });
                if best.is_none_or(|(bt, _)| tau < bt) {
                    best = Some((tau, ev));
                    held = at_tau;
                } else {
                    held = false;
                }
            }
            let Some((tau, ev)) = best else {
                self.y0 = y0;
                self.y1 = y1;
                break;
            };
            if !held {
                // k1 at (t, y0) is still in `k[0]`: the stages never write it.
                self.rk4_from_k1(m, s.t_s, &y0, mode, tau);
            }
            self.last_step.sub_step(&y0, &self.y_try, tau, mode);
            s.y.copy_from_slice(&self.y_try);
            self.dense.keep(
                s.t_s,
                tau,
                mode,
                &mut y0,
                &mut self.y_try,
                &mut self.k[0],
                None,
            );
            s.t_s += tau;
            self.y0 = y0;
            self.y1 = y1;
            self.apply(m, s, ev);
            self.counters.events += 1;
        }
        self.counters.steps += 1;
        let bad = s.y.iter().position(|v| !v.is_finite());
        if let Some(i) = bad {
            return Err(ModelError::unstable(
                s.t_s,
                format!("state {i} is not finite (NaN or infinite)"),
                h,
                f64::INFINITY,
            ));
        }
        let limit = 50.0 * m.hydro.config().radius_m.max(1.0);
        if s.position_m().abs() > limit {
            return Err(ModelError::unstable(
                s.t_s,
                format!(
                    "the buoy left the shaft's range: l = {:.3} m",
                    s.position_m()
                ),
                h,
                f64::INFINITY,
            ));
        }
        Ok(())
    }

    /// The value of event `ev`'s function at `y` (time t).
    fn event_at(&mut self, m: &LumpedEquations, t: f64, y: &[f64], mode: Mode, ev: Event) -> f64 {
        m.event_value(t, y, mode, self.velocity_sign, ev, &mut self.scratch)
    }

    /// The value of event `ev`'s function after a full RK4 sub-step of τ from (t, y0),
    /// its state left in `y_try` (k1 at (t, y0) is still in `k[0]`).
    fn event_value(
        &mut self,
        m: &LumpedEquations,
        t: f64,
        y0: &[f64],
        mode: Mode,
        tau: f64,
        ev: Event,
    ) -> f64 {
        self.rk4_from_k1(m, t, y0, mode, tau);
        let y = std::mem::take(&mut self.y_try);
        let v = self.event_at(m, t + tau, &y, mode, ev);
        self.y_try = y;
        v
    }

    /// Illinois regula falsi for the root of `f` on [a, b] (f(a) < 0 ≤ f(b)) to
    /// [`EVENT_TIME_TOL_S`]; returns the right end, where the event has fired.
    fn illinois(
        &mut self,
        (mut a, mut fa): (f64, f64),
        (mut b, mut fb): (f64, f64),
        mut f: impl FnMut(&mut Self, f64) -> f64,
    ) -> (f64, bool) {
        let mut side = 0;
        // Whether the last evaluation was at the right end.
        let mut at_b = false;
        for _ in 0..100 {
            if b - a <= EVENT_TIME_TOL_S {
                break;
            }
            let mut c = if fb != fa {
                b - fb * (b - a) / (fb - fa)
            } else {
                0.5 * (a + b)
            };
            if !(c > a && c < b) {
                c = 0.5 * (a + b);
            }
            let fc = f(self, c);
            at_b = fc >= 0.0;
            if fc >= 0.0 {
                b = c;
                fb = fc;
                if side == 1 {
                    fa *= 0.5;
                }
                side = 1;
            } else {
                a = c;
                fa = fc;
                if side == -1 {
                    fb *= 0.5;
                }
                side = -1;
            }
        }
        (b, at_b)
    }

    /// An event whose function is negative at both ends of the sub-step of `h` (rates
    /// from `k[0]` and the kept derivative at the end) but whose cubic through
    /// the ends' values and rates rises above zero in between: a brief engagement, a
    /// velocity that touches zero and turns back, missed by the ends' signs alone. The
    /// event and the fraction of the sub-step where its cubic peaks.
    fn grazing(&self, m: &LumpedEquations, mode: Mode, h: f64) -> Option<(Event, f64)> {
        let (dy0, dy1) = (&self.k[0], &self.memo.dy);
        let r = m.brmc().map_or(0.0, |b| b.ratio_rad_per_m());
        let sign = self.velocity_sign;
        let rate = |e: Event, dy: &[f64]| -> Option<f64> {
            match e {
                Event::Engage => Some(r * sign * dy[idx::VELOCITY] - dy[idx::FLYWHEEL_SPEED]),
                Event::FlywheelStops => Some(-dy[idx::FLYWHEEL_SPEED]),
                Event::VelocityZero => Some(match mode.clutch {
                    Clutch::Engaged(d) => -f64::from(d) * dy[idx::VELOCITY],
                    Clutch::Free => -sign * dy[idx::VELOCITY],
                }),
                Event::EndStopContact(side) => Some(f64::from(side) * dy[idx::POSITION]),
                _ => None,
            }
        };
        let mut best: Option<(Event, f64, f64)> = None;
        for &(e, g0) in &self.ev0 {
            let Some(&(_, g1)) = self.ev1.iter().find(|(e1, _)| *e1 == e) else {
                continue;
            };
            if !(g0 < 0.0 && g1 < 0.0) {
                continue;
            }
            // A positive interior maximum needs the function rising at the start and
            // falling at the end.
            let Some(r0) = rate(e, dy0).filter(|r0| *r0 > 0.0) else {
                continue;
            };
            let Some(r1) = rate(e, dy1).filter(|r1| *r1 < 0.0) else {
                continue;
            };
            if let Some((s_peak, g_peak)) = hermite_peak(g0, h * r0, g1, h * r1) {
                if g_peak > 0.0 && best.is_none_or(|(_, bs, _)| s_peak < bs) {
                    best = Some((e, s_peak, g_peak));
                }
            }
        }
        best.map(|(e, s_peak, _)| (e, s_peak))
    }

    /// The shaft at rest: free clutch, held if the static balance says so.
    fn come_to_rest(&mut self, m: &LumpedEquations, s: &mut State) {
        s.y[idx::VELOCITY] = 0.0;
        s.mode.clutch = Clutch::Free;
        let (net, threshold) = m.static_balance(s.t_s, &s.y);
        if net.abs() <= threshold {
            s.mode.stuck = true;
            self.counters.sticks += 1;
        }
    }

    /// Switches the mode at an event.
    fn apply(&mut self, m: &LumpedEquations, s: &mut State, ev: Event) {
        let before = s.mode;
        // The HFW's power sign turns at its own event; any other event takes it anew at
        // the next sub-step's start.
        s.mode.hfw_power = if ev == Event::HfwPowerReverses {
            -s.mode.hfw_power
        } else {
            0
        };
        self.recent.rotate_left(1);
        self.recent[self.recent.len() - 1] = Some((s.t_s, ev));
        match ev {
            Event::Engage => {
                let v = s.velocity_m_s();
                let dir: i8 = if v > 0.0 { 1 } else { -1 };
                s.mode.clutch = Clutch::Engaged(dir);
                if let Some(b) = m.brmc() {
                    s.y[idx::FLYWHEEL_SPEED] = b.imposed_speed_rad_s(v);
                }
            }
            Event::Release => {
                s.mode.clutch = Clutch::Free;
            }
            Event::FlywheelStops => {
                s.y[idx::FLYWHEEL_SPEED] = 0.0;
                // Flywheel and shaft coming to rest together (the input's speed within
                // rounding of zero): the shaft rests too, else the clutch would engage
                // and release at every rounding of the tie.
                let n = m
                    .brmc()
                    .map_or(0.0, |b| b.imposed_speed_rad_s(s.velocity_m_s()));
                if n != 0.0 && n < REST_SPEED_RAD_S {
                    self.come_to_rest(m, s);
                }
            }
            Event::VelocityZero => {
                self.come_to_rest(m, s);
            }
            Event::BreakAway => {
                s.mode.stuck = false;
            }
            Event::EndStopContact(side) => {
                // Located where δ ≥ 0: in contact if it pushes (it does, moving in).
                let before_stop = s.mode.end_stop;
                m.settle_end_stop(s);
                if s.mode.end_stop == side && before_stop == 0 {
                    self.counters.end_stop_hits += 1;
                }
            }
            Event::EndStopRelease | Event::HfwPowerReverses => {}
        }
        m.settle(s);
        if ev == Event::Release {
            // At the release the two sides move alike; rounding must not engage the
            // clutch again at the same instant (the input overtaking the flywheel is
            // then caught at the next step's start).
            s.mode.clutch = Clutch::Free;
        }
        if before.clutch == Clutch::Free && matches!(s.mode.clutch, Clutch::Engaged(_)) {
            self.counters.engagements += 1;
            if s.t_s - self.last_release_s >= ENGAGEMENT_CHATTER_S {
                self.counters.engagement_episodes += 1;
            }
        }
        if matches!(before.clutch, Clutch::Engaged(_)) && s.mode.clutch == Clutch::Free {
            self.last_release_s = s.t_s;
        }
        if !before.stuck
            && s.mode.stuck
            && !matches!(ev, Event::VelocityZero | Event::FlywheelStops)
        {
            self.counters.sticks += 1;
        }
    }
}
