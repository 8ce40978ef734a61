//! Mode switching of the lumped model: the events of each mode, the consistent mode
//! after an event (settling), and the static balance that decides stiction.

use super::model::{idx, Clutch, Forces, LumpedEquations, Mode, State};

/// Event kinds, located within a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Event {
    Engage,
    Release,
    FlywheelStops,
    VelocityZero,
    BreakAway,
    /// The buoy reaches the end-stop of side ±1.
    EndStopContact(i8),
    /// The end-stop in contact stops pushing.
    EndStopRelease,
    /// The HFW branch's power l̈·l̇ changes sign (its mass law changes branch).
    HfwPowerReverses,
}

impl LumpedEquations {
    /// The net force on a resting shaft and the force it must exceed to move: the
    /// holding force of the friction law and the brake, plus the linear bearings'
    /// friction on the side load.
    pub(crate) fn static_balance(&self, t_s: f64, y: &[f64]) -> (f64, f64) {
        let mut f = Forces::default();
        let mut yy = y.to_vec();
        yy[idx::VELOCITY] = 0.0;
        let side = self
            .end_stops
            .map_or(0, |e| e.penetration_m(y[idx::POSITION]).0);
        self.external(t_s, &yy, side, &mut f);
        let net = Self::external_sum(&f);
        let threshold = match self.brmc() {
            Some(b) => {
                let hold = b.holding_force_n(y[idx::FLYWHEEL_SPEED] <= 0.0);
                let mu = b.losses.guide_friction_coefficient;
                if mu > 0.0 {
                    hold + self.guide_friction_n(mu, &f)
                } else {
                    hold
                }
            }
            None => 0.0,
        };
        (net, threshold)
    }

    /// Makes the discrete mode consistent with the continuous state (after an event, at
    /// the start): engages a clutch whose input has caught up, frees one that would pull.
    pub(crate) fn settle(&self, s: &mut State) {
        self.settle_end_stop(s);
        let Some(b) = self.brmc().copied() else {
            s.mode = Mode {
                clutch: Clutch::Free,
                stuck: false,
                end_stop: s.mode.end_stop,
                slide: 0,
                hfw_power: 0,
            };
            return;
        };
        let r = b.ratio_rad_per_m();
        if s.y[idx::FLYWHEEL_SPEED] < 0.0 {
            s.y[idx::FLYWHEEL_SPEED] = 0.0;
        }
        let v = s.y[idx::VELOCITY];
        if s.mode.stuck {
            s.mode.clutch = Clutch::Free;
            return;
        }
        if v == 0.0 {
            // At rest: stick unless the load beats break-away.
            let (net, threshold) = self.static_balance(s.t_s, &s.y);
            if net.abs() <= threshold {
                s.mode = Mode {
                    clutch: Clutch::Free,
                    stuck: true,
                    end_stop: s.mode.end_stop,
                    slide: 0,
                    hfw_power: 0,
                };
                return;
            }
            // Leaves rest in the direction of the net force.
            let dir: i8 = if net > 0.0 { 1 } else { -1 };
            s.mode.clutch = if s.y[idx::FLYWHEEL_SPEED] <= 0.0 {
                Clutch::Engaged(dir)
            } else {
                Clutch::Free
            };
            return;
        }
        let n = r * v.abs();
        let w = s.y[idx::FLYWHEEL_SPEED];
        let dir: i8 = if v > 0.0 { 1 } else { -1 };
        match s.mode.clutch {
            Clutch::Free => {
                if n >= w - 1e-12 * (1.0 + w) {
                    // Speeds equal (or the input ahead): engage if the input would
                    // accelerate faster than the free flywheel.
                    let mut dy = vec![0.0; s.y.len()];
                    let free = self.derivative(s.t_s, &s.y, s.mode, &mut dy);
                    let input_accel = r * f64::from(dir) * free.acceleration_m_s2;
                    let fly_accel = dy[idx::FLYWHEEL_SPEED];
                    // At a tie (as right after a release, where the two accelerations are
                    // equal up to rounding) the clutch stays free.
                    let margin = 1e-9 * (1.0 + fly_accel.abs());
                    if n > w + 1e-9 * (1.0 + w) || input_accel > fly_accel + margin {
                        s.mode.clutch = Clutch::Engaged(dir);
                        s.y[idx::FLYWHEEL_SPEED] = n;
                    }
                }
            }
            Clutch::Engaged(d) => {
                if d != dir {
                    s.mode.clutch = Clutch::Free;
                } else {
                    s.y[idx::FLYWHEEL_SPEED] = n;
                    let mut dy = vec![0.0; s.y.len()];
                    let f = self.derivative(s.t_s, &s.y, s.mode, &mut dy);
                    if f.clutch_torque_n_m < -b.clutch_hold_torque_n_m() {
                        s.mode.clutch = Clutch::Free;
                    }
                }
            }
        }
    }

    /// The end-stop contact consistent with the state: a bumper reached (δ ≥ 0) and
    /// pushing comes into contact; one in contact that no longer pushes lets go, its
    /// remaining spring energy booked as lost (it relaxes on its own). A bumper that let
    /// go is met again only when the buoy comes back to it across the end of the stroke
    /// (the contact event), not while it is still beyond it.
    pub(crate) fn settle_end_stop(&self, s: &mut State) {
        let Some(e) = self.end_stops else {
            s.mode.end_stop = 0;
            return;
        };
        let (l, v) = (s.y[idx::POSITION], s.y[idx::VELOCITY]);
        match s.mode.end_stop {
            0 => {
                for side in [1i8, -1] {
                    let delta = f64::from(side) * l - e.stroke_m;
                    if delta >= 0.0 && e.push_n(side, l, v) > 0.0 {
                        s.mode.end_stop = side;
                    }
                }
            }
            side => {
                if e.push_n(side, l, v) <= 0.0 {
                    let delta = (f64::from(side) * l - e.stroke_m).max(0.0);
                    s.y[idx::E_END_STOP] += e.spring_energy_j(delta);
                    s.mode.end_stop = 0;
                }
            }
        }
    }

    /// The value of event `ev`'s function alone, as [`Self::event_values`] gives it (0
    /// for an event the mode does not have): the forces evaluated only for an event
    /// that reads them (the engaged clutch's release, the HFW branch's power, the break
    /// away of a stuck shaft).
    pub(crate) fn event_value(
        &self,
        t_s: f64,
        y: &[f64],
        mode: Mode,
        v_sign0: f64,
        ev: Event,
        scratch: &mut [f64],
    ) -> f64 {
        let (l, v) = (y[idx::POSITION], y[idx::VELOCITY]);
        if let Some(e) = self.end_stops {
            match (ev, mode.end_stop) {
                (Event::EndStopContact(1), 0) => return l - e.stroke_m,
                (Event::EndStopContact(-1), 0) => return -l - e.stroke_m,
                (Event::EndStopRelease, side) if side != 0 => return -e.push_n(side, l, v),
                _ => {}
            }
        }
        let Some(b) = self.brmc() else {
            return 0.0;
        };
        let w = y[idx::FLYWHEEL_SPEED];
        if mode.stuck {
            return match ev {
                Event::BreakAway => {
                    let (net, threshold) = self.static_balance(t_s, y);
                    net.abs() - threshold
                }
                Event::FlywheelStops => -w,
                _ => 0.0,
            };
        }
        match (ev, mode.clutch) {
            (Event::HfwPowerReverses, _)
                if self.hfw.is_some_and(|h| h.efficiency != 1.0) && mode.hfw_power != 0 =>
            {
                let f = self.rates(t_s, y, mode, scratch);
                -f64::from(mode.hfw_power) * f.acceleration_m_s2 * v
            }
            (Event::Release, Clutch::Engaged(_)) => {
                let f = self.rates(t_s, y, mode, scratch);
                -(f.clutch_torque_n_m + b.clutch_hold_torque_n_m())
            }
            (Event::VelocityZero, Clutch::Engaged(d)) => -f64::from(d) * v,
            (Event::Engage, Clutch::Free) => b.ratio_rad_per_m() * v.abs() - w,
            (Event::FlywheelStops, Clutch::Free) => -w,
            (Event::VelocityZero, Clutch::Free) if v_sign0 != 0.0 => -v_sign0 * v,
            _ => 0.0,
        }
    }

    /// Event functions of the current mode: (event, value). Each event fires when its
    /// value crosses zero from negative to non-negative (the integrator pairs the two
    /// ends of a step by kind).
    /// `forces` are the forces at (t, y, mode) when the caller has them (the engaged
    /// clutch's event needs its torque); else they are evaluated here.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn event_values(
        &self,
        t_s: f64,
        y: &[f64],
        mode: Mode,
        v_sign0: f64,
        forces: Option<&Forces>,
        scratch: &mut [f64],
        out: &mut Vec<(Event, f64)>,
    ) {
        out.clear();
        if let Some(e) = self.end_stops {
            let (l, v) = (y[idx::POSITION], y[idx::VELOCITY]);
            match mode.end_stop {
                0 => {
                    out.push((Event::EndStopContact(1), l - e.stroke_m));
                    out.push((Event::EndStopContact(-1), -l - e.stroke_m));
                }
                side => out.push((Event::EndStopRelease, -e.push_n(side, l, v))),
            }
        }
        let Some(b) = self.brmc() else {
            return;
        };
        let r = b.ratio_rad_per_m();
        let v = y[idx::VELOCITY];
        if mode.stuck {
            let (net, threshold) = self.static_balance(t_s, y);
            out.push((Event::BreakAway, net.abs() - threshold));
            // At both ends, as free: a flywheel that stops inside the sub-step is seen to.
            out.push((Event::FlywheelStops, -y[idx::FLYWHEEL_SPEED]));
            return;
        }
        if self.hfw.is_some_and(|h| h.efficiency != 1.0) && mode.hfw_power != 0 {
            let f = match forces {
                Some(f) => *f,
                None => self.rates(t_s, y, mode, scratch),
            };
            out.push((
                Event::HfwPowerReverses,
                -f64::from(mode.hfw_power) * f.acceleration_m_s2 * v,
            ));
        }
        match mode.clutch {
            Clutch::Engaged(d) => {
                let f = match forces {
                    Some(f) => *f,
                    None => self.rates(t_s, y, mode, scratch),
                };
                out.push((
                    Event::Release,
                    -(f.clutch_torque_n_m + b.clutch_hold_torque_n_m()),
                ));
                out.push((Event::VelocityZero, -f64::from(d) * v));
            }
            Clutch::Free => {
                // Both at both ends of every sub-step: a flywheel that stops inside one is
                // seen to (−w crosses zero), and an input that turns while the flywheel
                // rests engages at once (r|v| − 0 > 0 at the sub-step's start).
                let w = y[idx::FLYWHEEL_SPEED];
                out.push((Event::Engage, r * v.abs() - w));
                out.push((Event::FlywheelStops, -w));
                if v_sign0 != 0.0 {
                    out.push((Event::VelocityZero, -v_sign0 * v));
                }
            }
        }
    }
}
