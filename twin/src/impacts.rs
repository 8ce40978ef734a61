//! Impacts and engagements priced one by one: the energy each backlash impact and each
//! clutch engagement of the multibody mechanism dissipates in the couplings' damping.
//!
//! A mechanism's couplings fall into branches: the up-stroke rack mesh, sprag and gear
//! mesh; the down-stroke ones; the HFW branch's rack and gear meshes. An *event* is a
//! mesh closing after its teeth had separated across the backlash (an impact) or a sprag
//! starting to carry torque (an engagement). Every joule the damping of a branch's
//! couplings takes (the ledger's coupling line: the implicit impulses' work that the
//! springs do not store) goes to that branch's latest event, until its next one: the
//! rattle and ring-down an impact starts, the shock of an engagement through the sprag
//! and the gear mesh behind it. What a branch dissipates before its first event (its teeth
//! always in contact, e.g. without backlash) is a [`EventKind::Continuous`] entry. So the
//! events of a window sum to the window's coupling loss, each priced from the mechanism's
//! own state (the deflections and rates of its couplings), and the price of one isolated
//! impact is the closed form of the Kelvin–Voigt contact, ½·m·v²·(1 − e²).

use serde::Serialize;

/// What began an episode of coupling losses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// A mesh closed after its teeth had separated across the backlash.
    Impact,
    /// A one-way clutch started to carry torque.
    Engagement,
    /// A branch's losses before its first event (teeth that never part).
    Continuous,
}

impl EventKind {
    /// Every kind, in the order reports list them.
    pub const ALL: [EventKind; 3] = [
        EventKind::Impact,
        EventKind::Engagement,
        EventKind::Continuous,
    ];

    /// The kind's name as the reports write it.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Impact => "impact",
            EventKind::Engagement => "engagement",
            EventKind::Continuous => "continuous",
        }
    }
}

/// One event and the energy its episode dissipated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PricedEvent {
    /// When it began (the end of the step it began in), s.
    pub time_s: f64,
    /// What it is.
    pub kind: EventKind,
    /// The mesh or clutch (or, for a continuous entry, the branch).
    pub element: &'static str,
    /// Energy its branch's coupling damping took from its start to the branch's next
    /// event, J (of a continued event, the part since the last reading).
    pub energy_j: f64,
    /// Whether it began before the part reported (its energy is then the rest of it).
    pub continued: bool,
}

/// The events of a window by kind: energies and counts (events that began in it).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct EventTotals {
    /// Energy of the impacts, J.
    pub impact_j: f64,
    /// Energy of the engagements, J.
    pub engagement_j: f64,
    /// Losses of branches before their first event, J.
    pub continuous_j: f64,
    /// Impacts that began in the window.
    pub impacts: u64,
    /// Engagements that began in the window.
    pub engagements: u64,
}

impl EventTotals {
    /// The totals of `events`.
    pub fn of(events: &[PricedEvent]) -> Self {
        let mut t = Self::default();
        for e in events {
            match e.kind {
                EventKind::Impact => {
                    t.impact_j += e.energy_j;
                    t.impacts += u64::from(!e.continued);
                }
                EventKind::Engagement => {
                    t.engagement_j += e.energy_j;
                    t.engagements += u64::from(!e.continued);
                }
                EventKind::Continuous => t.continuous_j += e.energy_j,
            }
        }
        t
    }

    /// Their sum: the coupling loss they divide.
    pub fn total_j(&self) -> f64 {
        self.impact_j + self.engagement_j + self.continuous_j
    }
}

/// The events of one wave period of a window.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PeriodCosts {
    /// Start of the period, s.
    pub start_s: f64,
    /// Its totals (an event that began before the window counts in the first period).
    #[serde(flatten)]
    pub totals: EventTotals,
}

/// The events of a window `[start_s, end_s)` summed per period of `period_s` (the last
/// period may be shorter; a non-positive or non-finite period gives one bin).
pub fn per_period(
    events: &[PricedEvent],
    start_s: f64,
    end_s: f64,
    period_s: f64,
) -> Vec<PeriodCosts> {
    let span = (end_s - start_s).max(0.0);
    let period = if period_s.is_finite() && period_s > 0.0 {
        period_s
    } else {
        span.max(f64::MIN_POSITIVE)
    };
    // A window cut to whole periods (to the step) is not given a sliver of a period.
    let x = span / period;
    let n = if (x - x.round()).abs() < 1e-3 {
        x.round()
    } else {
        x.ceil()
    }
    .max(1.0) as usize;
    let mut bins: Vec<Vec<PricedEvent>> = vec![Vec::new(); n];
    for e in events {
        let k = (((e.time_s - start_s) / period).floor().max(0.0) as usize).min(n - 1);
        bins[k].push(*e);
    }
    bins.iter()
        .enumerate()
        .map(|(k, b)| PeriodCosts {
            start_s: start_s + k as f64 * period,
            totals: EventTotals::of(b),
        })
        .collect()
}

/// The largest energy of the events of `kind` that began in the window, J (0: none).
pub fn largest_j(events: &[PricedEvent], kind: EventKind) -> f64 {
    events
        .iter()
        .filter(|e| e.kind == kind && !e.continued)
        .map(|e| e.energy_j)
        .fold(0.0, f64::max)
}

/// A histogram of the energies of the events of `kind` that began in the window: `bins`
/// equal bins from 0 to `top_j` (an energy at or above it counts in the last, a negative
/// one — a rounding of an event that took nothing — in the first), each (lower J, upper
/// J, count); empty without a positive top.
pub fn histogram(
    events: &[PricedEvent],
    kind: EventKind,
    top_j: f64,
    bins: usize,
) -> Vec<(f64, f64, u64)> {
    if bins == 0 || top_j.is_nan() || top_j <= 0.0 {
        return Vec::new();
    }
    let width = top_j / bins as f64;
    let mut counts = vec![0u64; bins];
    for e in events.iter().filter(|e| e.kind == kind && !e.continued) {
        let k = ((e.energy_j.max(0.0) / width).floor() as usize).min(bins - 1);
        counts[k] += 1;
    }
    counts
        .iter()
        .enumerate()
        .map(|(k, c)| (k as f64 * width, (k + 1) as f64 * width, *c))
        .collect()
}

/// The period events are summed over: a regular wave's, a sea's peak period; `None` in
/// still water or a measured record.
pub fn wave_period_s(scn: &crate::scenario::Scenario) -> Option<f64> {
    match &scn.wave {
        crate::scenario::Wave::Regular {
            frequency_rad_s, ..
        } => Some(2.0 * std::f64::consts::PI / frequency_rad_s),
        crate::scenario::Wave::Still => None,
        crate::scenario::Wave::Irregular { spectrum, .. } => {
            let w = spectrum.peak_omega_rad_s(scn.water.gravity_m_s2);
            (w > 0.0).then(|| 2.0 * std::f64::consts::PI / w)
        }
        _ => None,
    }
}

/// Kelvin–Voigt restitution: a contact k·x + c·ẋ between members of effective mass `m`
/// that lets go when its force reaches zero (Schwager & Pöschel, Granular Matter 9, 2007)
/// returns e = exp(−β·t_c) of the closing speed, β = c/2m, t_c the time the force takes
/// to return to zero; `None` when overdamped beyond an oscillation.
pub fn restitution(stiffness: f64, damping: f64, mass: f64) -> Option<f64> {
    let w0_sq = stiffness / mass;
    let beta = damping / (2.0 * mass);
    let w_sq = w0_sq - beta * beta;
    if w_sq <= 0.0 {
        return None;
    }
    let w = w_sq.sqrt();
    let t_c = if beta * beta < 0.5 * w0_sq {
        (std::f64::consts::PI - (2.0 * beta * w / (w_sq - beta * beta)).atan()) / w
    } else {
        (2.0 * beta * w / (beta * beta - w_sq)).atan() / w
    };
    Some((-beta * t_c).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(time_s: f64, kind: EventKind, energy_j: f64, continued: bool) -> PricedEvent {
        PricedEvent {
            time_s,
            kind,
            element: "x",
            energy_j,
            continued,
        }
    }

    #[test]
    fn periods_and_totals_keep_every_joule() {
        let events = [
            ev(9.5, EventKind::Impact, 0.5, true),
            ev(10.2, EventKind::Impact, 1.0, false),
            ev(11.9, EventKind::Engagement, 2.0, false),
            ev(12.1, EventKind::Impact, 0.25, false),
            ev(13.99, EventKind::Continuous, 0.125, true),
        ];
        let bins = per_period(&events, 10.0, 14.0, 2.0);
        assert_eq!(bins.len(), 2);
        assert_eq!(bins[0].totals.impact_j, 1.5);
        assert_eq!(bins[0].totals.impacts, 1);
        assert_eq!(bins[0].totals.engagement_j, 2.0);
        assert_eq!(bins[1].start_s, 12.0);
        assert_eq!(bins[1].totals.impacts, 1);
        let sum: f64 = bins.iter().map(|b| b.totals.total_j()).sum();
        assert_eq!(sum, EventTotals::of(&events).total_j());
        assert_eq!(EventTotals::of(&events).total_j(), 3.875);
        let top = largest_j(&events, EventKind::Impact);
        assert_eq!(top, 1.0);
        let h = histogram(&events, EventKind::Impact, top, 4);
        assert_eq!(h.len(), 4);
        // The continued impact is not one that began in the window.
        assert_eq!(h.iter().map(|b| b.2).sum::<u64>(), 2);
        // 1 J tops the scale; 0.25 J opens the second of four bins.
        assert_eq!(h[3].2, 1);
        assert_eq!(h[1].2, 1);
    }

    /// Undamped contacts return every joule; the closed form's two branches meet where
    /// β² = ω0²/2; light damping gives e ≈ exp(−ζπ).
    #[test]
    fn restitution_limits() {
        assert!((restitution(1e6, 0.0, 2.0).unwrap() - 1.0).abs() < 1e-15);
        let (k, m) = (1e6_f64, 2.0_f64);
        let c_mid = (2.0 * k * m).sqrt(); // β² = ω0²/2: the branch point
        let below = restitution(k, c_mid * (1.0 - 1e-9), m).unwrap();
        let above = restitution(k, c_mid * (1.0 + 1e-9), m).unwrap();
        assert!((below - above).abs() < 1e-6, "{below} vs {above}");
        // Lightly damped: e ≈ exp(−ζπ).
        let c = 0.02 * 2.0 * (k * m).sqrt();
        let e = restitution(k, c, m).unwrap();
        assert!(
            (e - (-0.02 * std::f64::consts::PI).exp()).abs() < 2e-3,
            "{e}"
        );
    }
}
