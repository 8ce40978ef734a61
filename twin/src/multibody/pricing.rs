//! The multibody model's events priced one by one ([`crate::impacts`]): each step's
//! coupling damping goes to its branch's latest impact or engagement.

use super::coupling::{Coupling, COUPLINGS, END_STOP, HFW_GEAR, HFW_RACK, MESHES};
use super::NQ;
use crate::impacts::{EventKind, PricedEvent};

/// The branches: up-stroke, down-stroke, HFW.
const BRANCHES: usize = 3;
const BRANCH_NAMES: [&str; BRANCHES] = ["up-stroke branch", "down-stroke branch", "HFW branch"];
/// The sprags' names, by coupling 2 and 3.
const CLUTCHES: [&str; 2] = ["up-stroke clutch", "down-stroke clutch"];

/// The branch of coupling `i` (`None`: the end-stops, booked on their own line).
fn branch(i: usize) -> Option<usize> {
    match i {
        0 | 2 | 4 => Some(0),
        1 | 3 | 5 => Some(1),
        HFW_RACK | HFW_GEAR => Some(2),
        _ => None,
    }
}

/// What coupling `c`'s impulses did over a step ([`step_losses`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct StepLosses {
    /// The damping: its impulse's work on the deflection's mean rate, minus what its
    /// spring stored, J.
    pub(super) damping_j: f64,
    /// The tooth friction of a mesh whose receiving member got η × the impulse, J.
    pub(super) tooth_j: f64,
    /// Σ b_k·ū_k: the mean rate its impulses were applied with (a clutch's drag impulse
    /// times it is the drag's work).
    pub(super) applied_rate: f64,
}

/// The losses of coupling `c` over a step with impulse `lambda`. The rates are the
/// members' before (`u0`, with the explicit forces) and after (`u1`) the step, the
/// coordinates `q` and `q1`.
pub(super) fn step_losses(
    c: &Coupling,
    lambda: f64,
    q: &[f64; NQ],
    u0: &[f64; NQ],
    q1: &[f64; NQ],
    u1: &[f64; NQ],
) -> StepLosses {
    let mean = |k: usize| 0.5 * (u0[c.terms[k].0] + u1[c.terms[k].0]);
    let ju: f64 = (0..2).map(|k| c.terms[k].1 * mean(k)).sum();
    let bu: f64 = (0..2).map(|k| c.applied[k] * mean(k)).sum();
    let stored = c.spring_energy_j(q1) - c.spring_energy_j(q);
    StepLosses {
        damping_j: -lambda * ju - stored,
        tooth_j: lambda * (ju - bu),
        applied_rate: bu,
    }
}

/// Whether mesh `c` (of dead zone `c.half_gap`) closed in the step that ended at `q1`
/// with impulse `lambda`, after its teeth had separated by at least a tenth of the
/// backlash (`open`, updated). Without backlash there are none: the teeth never part.
pub(super) fn impact(c: &Coupling, lambda: f64, q1: &[f64; NQ], open: &mut bool) -> bool {
    if c.half_gap <= 0.0 {
        return false;
    }
    let closed = lambda != 0.0;
    if closed && *open {
        *open = false;
        return true;
    }
    if !closed && c.deflection(q1).abs() < 0.9 * c.half_gap {
        *open = true;
    }
    false
}

/// The events that began in a step: per coupling, its kind and element.
pub(super) type Starts = [Option<(EventKind, &'static str)>; COUPLINGS];

/// The events so far and the episode each branch is in.
#[derive(Debug, Clone, Default)]
pub(super) struct Pricer {
    /// The events not yet read, in the order they began.
    events: Vec<PricedEvent>,
    /// Per branch, the index of its current event in `events`.
    open: [Option<usize>; BRANCHES],
}

impl Pricer {
    /// The impacts among `MESHES` that closed in the step (`closed[m]` for mesh `m`) and
    /// the sprags that began to carry torque (`engaged[k]`), as the step's starts.
    pub(super) fn starts(closed: [bool; MESHES.len()], engaged: [bool; 2]) -> Starts {
        let mut s: Starts = [None; COUPLINGS];
        for (m, &(i, name)) in MESHES.iter().enumerate() {
            if closed[m] {
                s[i] = Some((EventKind::Impact, name));
            }
        }
        for (k, &e) in engaged.iter().enumerate() {
            if e {
                s[2 + k] = Some((EventKind::Engagement, CLUTCHES[k]));
            }
        }
        s
    }

    /// Books a step that ended at `time_s`: the events that began in it (a branch's
    /// later coupling wins when two begin in one step), then each coupling's damping
    /// `losses` (J) to its branch's current event.
    pub(super) fn step(&mut self, time_s: f64, starts: &Starts, losses: &[f64; COUPLINGS]) {
        for (i, s) in starts.iter().enumerate() {
            let (Some((kind, element)), Some(b)) = (s, branch(i)) else {
                continue;
            };
            self.open[b] = Some(self.events.len());
            self.events.push(PricedEvent {
                time_s,
                kind: *kind,
                element,
                energy_j: 0.0,
                continued: false,
            });
        }
        for (i, &loss) in losses.iter().enumerate() {
            if loss == 0.0 || i == END_STOP {
                continue;
            }
            let Some(b) = branch(i) else { continue };
            let k = match self.open[b] {
                Some(k) => k,
                None => {
                    self.open[b] = Some(self.events.len());
                    self.events.push(PricedEvent {
                        time_s,
                        kind: EventKind::Continuous,
                        element: BRANCH_NAMES[b],
                        energy_j: 0.0,
                        continued: false,
                    });
                    self.events.len() - 1
                }
            };
            self.events[k].energy_j += loss;
        }
    }

    /// The events since the last reading, with the energy each took since then; the
    /// branches' current events go on (continued) with none.
    pub(super) fn take(&mut self) -> Vec<PricedEvent> {
        let mut kept = Vec::with_capacity(BRANCHES);
        let mut open = [None; BRANCHES];
        for (b, slot) in self.open.iter().enumerate() {
            if let Some(k) = *slot {
                open[b] = Some(kept.len());
                kept.push(PricedEvent {
                    energy_j: 0.0,
                    continued: true,
                    ..self.events[k]
                });
            }
        }
        self.open = open;
        let mut out = std::mem::replace(&mut self.events, kept);
        // A continued event that took nothing since is no news.
        out.retain(|e| !(e.continued && e.energy_j == 0.0));
        out
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::super::coupling::{self, CoordinateFriction, Solution};
    use super::*;
    use crate::impacts::{restitution, EventTotals};

    /// The rate of coupling `c`'s deflection, J·u.
    fn deflection_rate(c: &Coupling, u: &[f64; NQ]) -> f64 {
        c.terms[0].1 * u[c.terms[0].0] + c.terms[1].1 * u[c.terms[1].0]
    }

    /// Two free members, the pinion (coordinate 1, inertia as a mass at the pitch
    /// radius) and the rack (0), close the backlash of the up-stroke mesh at `v`: the
    /// impact's price is the kinetic energy of the relative motion the Kelvin–Voigt
    /// contact does not return, ½·m·v²·(1 − e²), and every joule of the ledger's coupling
    /// damping is in it.
    #[test]
    fn an_isolated_impact_costs_what_the_contact_does_not_return() {
        let (k, m_rack, m_pinion, h) = (2e6_f64, 3.0_f64, 1.0_f64, 5e-7_f64);
        let m_eff = m_rack * m_pinion / (m_rack + m_pinion);
        let v = 0.4;
        for zeta in [0.05, 0.2, 0.5] {
            let c = zeta * 2.0 * (k * m_eff).sqrt();
            let mut couplings = [Coupling::inert(); COUPLINGS];
            // δ = l − r φ with r = 1: the pinion coordinate is its pitch-line travel.
            couplings[0] = Coupling::mesh([(0, 1.0), (1, -1.0)], k, c, 5e-4, 1.0);
            let mut inertia = [1.0; NQ];
            inertia[0] = m_rack;
            inertia[1] = m_pinion;
            let frictions = [CoordinateFriction::default(); 2];
            let mut q = [0.0; NQ];
            // The teeth 0.1 mm short of the far flank, closing.
            q[0] = 4e-4;
            let mut u = [0.0; NQ];
            u[0] = v * m_pinion / (m_rack + m_pinion);
            u[1] = -v * m_rack / (m_rack + m_pinion);
            let mut pricer = Pricer::default();
            let mut open = true;
            let mut ledger = 0.0;
            let mut last: Option<Solution> = None;
            let mut hit = false;
            for _ in 0..80_000 {
                let sol = coupling::solve(
                    &mut couplings,
                    &frictions,
                    &inertia,
                    &q,
                    &u,
                    h,
                    last.as_ref(),
                );
                let gen = coupling::generalized(&couplings, &frictions, &sol);
                let mut u1 = u;
                let mut q1 = q;
                for j in 0..NQ {
                    u1[j] += gen[j] / inertia[j];
                    q1[j] += h * u1[j];
                }
                let mut losses = [0.0; COUPLINGS];
                losses[0] = step_losses(&couplings[0], sol.lambda[0], &q, &u, &q1, &u1).damping_j;
                ledger += losses[0];
                let mut closed = [false; MESHES.len()];
                closed[0] = impact(&couplings[0], sol.lambda[0], &q1, &mut open);
                hit |= closed[0];
                pricer.step(0.0, &Pricer::starts(closed, [false; 2]), &losses);
                (q, u) = (q1, u1);
                // Apart again, the spring relaxed: before the teeth cross the backlash.
                if hit && sol.lambda[0] == 0.0 && couplings[0].spring_energy_j(&q) == 0.0 {
                    break;
                }
                last = Some(sol);
            }
            let events = pricer.take();
            let totals = EventTotals::of(&events);
            assert_eq!(totals.impacts, 1, "{events:?}");
            // All of it: the touch of the flanks a step before the impulse is a rounding.
            assert!(totals.continuous_j.abs() <= 1e-12 * ledger, "{events:?}");
            assert!((totals.total_j() - ledger).abs() <= 1e-12 * ledger);
            // Apart again, at the restitution's speed.
            let rate = deflection_rate(&couplings[0], &u);
            let e = restitution(k, c, m_eff).unwrap();
            assert!((rate / v + e).abs() < 5e-3, "ζ {zeta}: rate {rate}, e {e}");
            let expected = 0.5 * m_eff * v * v * (1.0 - e * e);
            assert!(
                (totals.impact_j - expected).abs() <= 0.01 * expected,
                "ζ {zeta}: {} J priced vs {expected} J",
                totals.impact_j
            );
        }
    }

    /// Reading splits an episode without losing or doubling a joule; a branch without
    /// events books a continuous entry.
    #[test]
    fn readings_split_episodes_exactly() {
        let mut p = Pricer::default();
        let mut losses = [0.0; COUPLINGS];
        losses[4] = 0.5;
        losses[HFW_RACK] = 0.25;
        p.step(1.0, &[None; COUPLINGS], &losses);
        p.step(
            2.0,
            &Pricer::starts([true, false, false, false, false, false], [false; 2]),
            &losses,
        );
        let first = p.take();
        assert_eq!(first.len(), 3);
        assert_eq!(first[0].kind, EventKind::Continuous);
        assert_eq!(first[0].energy_j, 0.5);
        assert_eq!(first[2].kind, EventKind::Impact);
        assert_eq!(first[2].energy_j, 0.5);
        p.step(3.0, &Pricer::starts([false; 6], [true, false]), &losses);
        let second = p.take();
        let t = EventTotals::of(&second);
        assert_eq!(t.total_j(), 0.75);
        assert_eq!(t.engagements, 1);
        assert_eq!(t.impacts, 0);
        // The HFW's continuous entry goes on; the up-stroke impact took nothing since.
        assert!(second
            .iter()
            .any(|e| e.continued && e.element == "HFW branch"));
        assert!(!second.iter().any(|e| e.kind == EventKind::Impact));
    }
}
