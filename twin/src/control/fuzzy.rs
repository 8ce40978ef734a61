//! The fuzzy-tuned PID of MODEL.md §6: u = K_P e + K_I ∫e dt + K_D ė, each gain
//! K_n = K_n,min + ΔK_n · U_n with U_n ∈ [0, 1] from a fuzzy tuner whose inputs are |e|
//! and |ė| scaled to [0, 1].
//!
//! The tuner, step by step:
//! 1. **Fuzzification.** Five triangular sets SS, MS, MM, BM, BB on [0, 1], peaks at
//!    0, 0.25, 0.5, 0.75 and 1, each falling to 0 at ±0.25 from its peak; SS and BB are
//!    shoulders (1 below 0 and above 1 respectively, though inputs are clamped to
//!    [0, 1]). Inside [0, 1] at most two neighbouring sets are non-zero and their
//!    memberships sum to 1.
//! 2. **Inference (max–min).** Rule (i, j) of [`RULES`] (row i = the set of |e|, column
//!    j = the set of |ė|) fires at w = min(μ_i(|e|), μ_j(|ė|)); for each of U_P, U_I, U_D
//!    it clips its consequent set at w; the aggregate output is the max of the clipped
//!    sets (so each output set is clipped at the largest strength of the rules that name
//!    it).
//! 3. **Defuzzification.** The centroid ∫ y f(y) dy / ∫ f(y) dy of the aggregate over
//!    [0, 1], computed exactly: f is piecewise linear with its kinks at the sets'
//!    breakpoints, where a set meets its clip level, and where two clipped sets cross;
//!    between kinks ∫ f is the trapezoid rule and ∫ y f Simpson's rule, both exact there.
//!    The centroid lies in [1/12, 11/12] (the full SS triangle and the full BB triangle).
//! 4. **Sigmoid.** U = (σ(a(x − ½)) − σ(−a/2)) / (σ(a/2) − σ(−a/2)),
//!    σ(z) = 1/(1 + e^(−z)): a logistic curve through (½, ½) normalised so that 0 → 0 and
//!    1 → 1, odd about ½, steepness a ([`DEFAULT_SIGMOID_STEEPNESS`] = 10 maps the
//!    centroid's range [1/12, 11/12] onto [0.0087, 0.9913]); a = 0 is the identity.
//!
//! The PID ([`FuzzyPid`]) is written for its use in MODEL.md §6: the error is the mass
//! error of the supplementary inertia (kg), the output the pump motor's speed (rad/s).
//! Everything is fixed-size: no allocation per step, and the same inputs give the same
//! outputs bit for bit.

/// A linguistic set of the tuner: Small-Small … Big-Big.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FuzzySet {
    /// Small-small: peak at 0 (a shoulder).
    SS,
    /// Medium-small: peak at 0.25.
    MS,
    /// Medium-medium: peak at 0.5.
    MM,
    /// Big-medium: peak at 0.75.
    BM,
    /// Big-big: peak at 1 (a shoulder).
    BB,
}

use FuzzySet::{BB, BM, MM, MS, SS};

/// The five sets in order of their peaks.
pub const SETS: [FuzzySet; 5] = [SS, MS, MM, BM, BB];

/// Half-width of every triangular set: a set falls from 1 at its peak to 0 at ±0.25.
pub const SET_HALF_WIDTH: f64 = 0.25;

/// Default steepness a of the output sigmoid (see the module doc).
pub const DEFAULT_SIGMOID_STEEPNESS: f64 = 10.0;

/// The rule table of MODEL.md §6, as data: `RULES[i][j] = [U_P, U_I, U_D]` for |e| in
/// set `SETS[i]` (rows) and |ė| in set `SETS[j]` (columns).
pub const RULES: [[[FuzzySet; 3]; 5]; 5] = [
    // |e| = SS; |ė| = SS, MS, MM, BM, BB
    [
        [MS, BB, BM],
        [MS, BB, BM],
        [SS, BB, BM],
        [SS, BB, BB],
        [SS, BB, BB],
    ],
    // |e| = MS
    [
        [MS, BB, MM],
        [MS, BB, BM],
        [MS, BB, BM],
        [SS, BM, BM],
        [SS, BM, BB],
    ],
    // |e| = MM
    [
        [MM, BM, MS],
        [MM, BM, MS],
        [MM, BM, MS],
        [MS, MM, MM],
        [SS, BM, BB],
    ],
    // |e| = BM
    [
        [BM, SS, SS],
        [BM, SS, SS],
        [BM, MS, MS],
        [MM, MS, MM],
        [MM, MS, MM],
    ],
    // |e| = BB
    [
        [BB, SS, SS],
        [BB, SS, SS],
        [BB, SS, SS],
        [BM, SS, SS],
        [BM, SS, SS],
    ],
];

impl FuzzySet {
    /// Position of the set in [`SETS`] (0 for SS … 4 for BB).
    pub fn index(self) -> usize {
        match self {
            SS => 0,
            MS => 1,
            MM => 2,
            BM => 3,
            BB => 4,
        }
    }

    /// Peak of the set: 0, 0.25, 0.5, 0.75 or 1.
    pub fn peak(self) -> f64 {
        self.index() as f64 * SET_HALF_WIDTH
    }

    /// Name as in MODEL.md §6 ("SS" … "BB").
    pub fn name(self) -> &'static str {
        match self {
            SS => "SS",
            MS => "MS",
            MM => "MM",
            BM => "BM",
            BB => "BB",
        }
    }

    /// Membership μ(x) ∈ [0, 1]: max(0, 1 − |x − peak| / 0.25), with SS equal to 1 for
    /// x ≤ 0 and BB equal to 1 for x ≥ 1 (shoulders). NaN gives 0.
    pub fn membership(self, x: f64) -> f64 {
        if x.is_nan() {
            return 0.0;
        }
        match self {
            SS if x <= 0.0 => 1.0,
            BB if x >= 1.0 => 1.0,
            _ => (1.0 - (x - self.peak()).abs() / SET_HALF_WIDTH).max(0.0),
        }
    }
}

/// Memberships of `x` in the five sets, in the order of [`SETS`].
pub fn memberships(x: f64) -> [f64; 5] {
    SETS.map(|s| s.membership(x))
}

/// Clamps a scaled input to [0, 1]; NaN becomes 0.
fn clamp_unit(x: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(0.0, 1.0)
    }
}

/// Max–min inference: the clip level of each output set for U_P, U_I and U_D
/// (`levels[gain][set index]`), each the largest strength min(μ_i(|e|), μ_j(|ė|)) of the
/// rules whose consequent for that gain is that set. Inputs are clamped to [0, 1].
pub fn clip_levels(error_scaled: f64, error_rate_scaled: f64) -> [[f64; 5]; 3] {
    let mu_e = memberships(clamp_unit(error_scaled));
    let mu_de = memberships(clamp_unit(error_rate_scaled));
    let mut levels = [[0.0; 5]; 3];
    for (row, &me) in RULES.iter().zip(&mu_e) {
        for (rule, &md) in row.iter().zip(&mu_de) {
            let strength = me.min(md);
            if strength <= 0.0 {
                continue;
            }
            for (gain, set) in rule.iter().enumerate() {
                let level: &mut f64 = &mut levels[gain][set.index()];
                *level = level.max(strength);
            }
        }
    }
    levels
}

/// Aggregate output `max_k min(levels[k], μ_k(y))` at y ∈ [0, 1].
pub fn aggregate(levels: &[f64; 5], y: f64) -> f64 {
    SETS.iter()
        .zip(levels)
        .map(|(s, &c)| c.min(s.membership(y)))
        .fold(0.0, f64::max)
}

/// Exact centroid of the aggregate of the output sets clipped at `levels` (in the order
/// of [`SETS`], each in [0, 1]) over [0, 1]; ½ when nothing fires.
///
/// On each quarter [j/4, (j+1)/4] only sets j (falling, 1 − s) and j + 1 (rising, s)
/// are non-zero, s the position in the quarter; the aggregate max(min(c_j, 1 − s),
/// min(c_{j+1}, s)) is linear between the points s ∈ {0, 1, ½, c_j, 1 − c_j, c_{j+1},
/// 1 − c_{j+1}}, where its pieces cross.
pub fn centroid(levels: &[f64; 5]) -> f64 {
    let c = levels.map(clamp_unit);
    let mut area = 0.0;
    let mut moment = 0.0;
    for j in 0..4 {
        let y0 = j as f64 * SET_HALF_WIDTH;
        // The knots in order: each pair c, 1 − c straddles ½, so ordering each pair and
        // then the two lower ends and the two upper ends sorts them.
        let ordered = |a: f64, b: f64| if a <= b { (a, b) } else { (b, a) };
        let ((lo_a, hi_a), (lo_b, hi_b)) =
            (ordered(c[j], 1.0 - c[j]), ordered(c[j + 1], 1.0 - c[j + 1]));
        let ((lo_0, lo_1), (hi_0, hi_1)) = (ordered(lo_a, lo_b), ordered(hi_a, hi_b));
        let knots = [0.0, lo_0, lo_1, 0.5, hi_0, hi_1, 1.0];
        let f = |s: f64| c[j].min(1.0 - s).max(c[j + 1].min(s));
        for pair in knots.windows(2) {
            let (s0, s1) = (pair[0], pair[1]);
            if s1 <= s0 {
                continue;
            }
            let (a, b) = (y0 + s0 * SET_HALF_WIDTH, y0 + s1 * SET_HALF_WIDTH);
            let (fa, fb) = (f(s0), f(s1));
            let fm = 0.5 * (fa + fb);
            let m = 0.5 * (a + b);
            area += 0.5 * (b - a) * (fa + fb);
            moment += (b - a) / 6.0 * (a * fa + 4.0 * m * fm + b * fb);
        }
    }
    if area > 0.0 {
        moment / area
    } else {
        0.5
    }
}

/// The normalised logistic sigmoid of the module doc: 0 → 0, ½ → ½, 1 → 1, odd about ½;
/// `steepness` a ≤ 0 (or not finite) gives the identity. `x` is clamped to [0, 1].
pub fn sigmoid(x: f64, steepness: f64) -> f64 {
    Sigmoid::new(steepness).at(x)
}

/// The sigmoid of one steepness, its ends' logistic values made once.
#[derive(Debug, Clone, Copy)]
struct Sigmoid {
    steepness: f64,
    /// The logistic at x = 0 and x = 1; `None` for the identity.
    ends: Option<(f64, f64)>,
}

fn logistic(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

impl Sigmoid {
    fn new(steepness: f64) -> Self {
        let ends = (steepness.is_finite() && steepness > 0.0)
            .then(|| (logistic(-0.5 * steepness), logistic(0.5 * steepness)));
        Self { steepness, ends }
    }

    fn at(&self, x: f64) -> f64 {
        let x = clamp_unit(x);
        match self.ends {
            None => x,
            Some((lo, hi)) => {
                ((logistic(self.steepness * (x - 0.5)) - lo) / (hi - lo)).clamp(0.0, 1.0)
            }
        }
    }
}

/// The fuzzy tuner: scaled |e| and |ė| in, [U_P, U_I, U_D] ∈ [0, 1]³ out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyTuner {
    /// Steepness a of the output sigmoid; 0 for none (the centroid itself).
    pub sigmoid_steepness: f64,
}

impl Default for FuzzyTuner {
    fn default() -> Self {
        Self {
            sigmoid_steepness: DEFAULT_SIGMOID_STEEPNESS,
        }
    }
}

impl FuzzyTuner {
    /// The centroids of U_P, U_I, U_D before the sigmoid.
    pub fn centroids(&self, error_scaled: f64, error_rate_scaled: f64) -> [f64; 3] {
        clip_levels(error_scaled, error_rate_scaled).map(|levels| centroid(&levels))
    }

    /// [U_P, U_I, U_D] for |e| and |ė| scaled to [0, 1] (clamped there; NaN taken as 0):
    /// inference, centroid, sigmoid.
    pub fn gains(&self, error_scaled: f64, error_rate_scaled: f64) -> [f64; 3] {
        let sigmoid = Sigmoid::new(self.sigmoid_steepness);
        self.centroids(error_scaled, error_rate_scaled)
            .map(|x| sigmoid.at(x))
    }
}

/// The three PID gains, for a mass error (kg) driving a motor speed (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PidGains {
    /// K_P: motor speed per kilogram of error (rad/s per kg).
    pub proportional_rad_s_per_kg: f64,
    /// K_I: motor speed per kilogram-second of integrated error (rad/s per kg·s).
    pub integral_rad_s_per_kg_s: f64,
    /// K_D: motor speed per kilogram-per-second of error rate (rad/s per kg/s, = rad/kg).
    pub derivative_rad_per_kg: f64,
}

impl PidGains {
    /// The gains as [K_P, K_I, K_D].
    pub fn to_array(self) -> [f64; 3] {
        [
            self.proportional_rad_s_per_kg,
            self.integral_rad_s_per_kg_s,
            self.derivative_rad_per_kg,
        ]
    }

    /// Gains from [K_P, K_I, K_D].
    pub fn from_array(k: [f64; 3]) -> Self {
        Self {
            proportional_rad_s_per_kg: k[0],
            integral_rad_s_per_kg_s: k[1],
            derivative_rad_per_kg: k[2],
        }
    }
}

/// What can be wrong with a [`FuzzyPidConfig`]: the field, its value and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FuzzyError {
    /// A parameter out of its range.
    #[error("fuzzy PID: {name} = {value}: expected {expected}")]
    Parameter {
        /// The field of [`FuzzyPidConfig`].
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
}

/// Parameters of a [`FuzzyPid`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyPidConfig {
    /// K_n,min, each ≥ 0.
    pub gains_min: PidGains,
    /// ΔK_n, each ≥ 0: K_n = K_n,min + ΔK_n · U_n.
    pub gains_span: PidGains,
    /// |e| that maps to 1 at the tuner's input (kg), > 0; larger errors saturate.
    pub error_scale_kg: f64,
    /// |ė| that maps to 1 at the tuner's input (kg/s), > 0.
    pub error_rate_scale_kg_s: f64,
    /// Lowest motor speed (rad/s), finite.
    pub speed_min_rad_s: f64,
    /// Highest motor speed (rad/s), finite and > `speed_min_rad_s`.
    pub speed_max_rad_s: f64,
    /// Time constant of the first-order filter on the error rate ė (s), ≥ 0; 0 for the
    /// plain backward difference.
    pub derivative_filter_s: f64,
    /// The tuner.
    pub tuner: FuzzyTuner,
}

/// One step's working of a [`FuzzyPid`], for inspection and recording.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PidStep {
    /// Error e (kg).
    pub error_kg: f64,
    /// Error rate ė used (kg/s).
    pub error_rate_kg_s: f64,
    /// Integral ∫e dt (kg·s) after the step.
    pub integral_kg_s: f64,
    /// [U_P, U_I, U_D] from the tuner.
    pub tuning: [f64; 3],
    /// The gains K_n used.
    pub gains: PidGains,
    /// Output before the limits (rad/s).
    pub unlimited_rad_s: f64,
    /// Output after the limits (rad/s).
    pub speed_rad_s: f64,
    /// True when the output was limited.
    pub saturated: bool,
}

/// The fuzzy-tuned PID: u = K_P e + K_I ∫e dt + K_D ė, limited to
/// [`speed_min_rad_s`, `speed_max_rad_s`].
///
/// - ė is the backward difference (e_k − e_{k−1})/dt, 0 on the first step, optionally
///   through a first-order filter of time constant τ: ė_f += (ė − ė_f)·dt/(τ + dt).
/// - The integral is the rectangle rule ∫e += e·dt.
/// - Anti-windup by conditional integration: when the output with the new integral is
///   beyond a limit and the error drives it further beyond (e·K_I of the same sign as the
///   excess), the integral keeps its previous value and the output is recomputed with it.
/// - The gains are evaluated each step from |e|/`error_scale_kg` and
///   |ė|/`error_rate_scale_kg_s`, then u uses the integral with the current K_I (the form
///   of MODEL.md §6).
///
/// [`speed_min_rad_s`]: FuzzyPidConfig::speed_min_rad_s
/// [`speed_max_rad_s`]: FuzzyPidConfig::speed_max_rad_s
#[derive(Debug, Clone)]
pub struct FuzzyPid {
    config: FuzzyPidConfig,
    integral_kg_s: f64,
    previous_error_kg: Option<f64>,
    error_rate_kg_s: f64,
    last: PidStep,
}

fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), FuzzyError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(FuzzyError::Parameter {
            name,
            value,
            expected,
        })
    }
}

impl FuzzyPidConfig {
    /// Checks every field.
    ///
    /// # Errors
    /// [`FuzzyError::Parameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), FuzzyError> {
        let names_min = [
            "gains_min.proportional_rad_s_per_kg",
            "gains_min.integral_rad_s_per_kg_s",
            "gains_min.derivative_rad_per_kg",
        ];
        let names_span = [
            "gains_span.proportional_rad_s_per_kg",
            "gains_span.integral_rad_s_per_kg_s",
            "gains_span.derivative_rad_per_kg",
        ];
        for (name, k) in names_min.iter().zip(self.gains_min.to_array()) {
            check(name, k, k >= 0.0, "a finite gain >= 0")?;
        }
        for (name, k) in names_span.iter().zip(self.gains_span.to_array()) {
            check(name, k, k >= 0.0, "a finite gain span >= 0")?;
        }
        let (e, de) = (self.error_scale_kg, self.error_rate_scale_kg_s);
        check("error_scale_kg", e, e > 0.0, "a finite scale > 0")?;
        check("error_rate_scale_kg_s", de, de > 0.0, "a finite scale > 0")?;
        let (lo, hi) = (self.speed_min_rad_s, self.speed_max_rad_s);
        check("speed_min_rad_s", lo, true, "a finite speed")?;
        check(
            "speed_max_rad_s",
            hi,
            hi > lo,
            "a finite speed > speed_min_rad_s",
        )?;
        let tau = self.derivative_filter_s;
        check("derivative_filter_s", tau, tau >= 0.0, "a finite time >= 0")?;
        let a = self.tuner.sigmoid_steepness;
        check(
            "tuner.sigmoid_steepness",
            a,
            a >= 0.0,
            "a finite steepness >= 0",
        )
    }
}

impl FuzzyPid {
    /// A controller at rest (zero integral, no previous error).
    ///
    /// # Errors
    /// Those of [`FuzzyPidConfig::validate`].
    pub fn new(config: FuzzyPidConfig) -> Result<Self, FuzzyError> {
        config.validate()?;
        Ok(Self {
            config,
            integral_kg_s: 0.0,
            previous_error_kg: None,
            error_rate_kg_s: 0.0,
            last: PidStep::default(),
        })
    }

    /// The parameters.
    pub fn config(&self) -> &FuzzyPidConfig {
        &self.config
    }

    /// Back to rest: zero integral, no previous error.
    pub fn reset(&mut self) {
        self.integral_kg_s = 0.0;
        self.previous_error_kg = None;
        self.error_rate_kg_s = 0.0;
        self.last = PidStep::default();
    }

    /// The working of the latest step.
    pub fn last_step(&self) -> &PidStep {
        &self.last
    }

    /// The gains K_n = K_n,min + ΔK_n · U_n for scaled-input tuning `u` = [U_P, U_I, U_D].
    pub fn gains_for(&self, tuning: [f64; 3]) -> PidGains {
        let min = self.config.gains_min.to_array();
        let span = self.config.gains_span.to_array();
        PidGains::from_array([0, 1, 2].map(|n| min[n] + span[n] * tuning[n]))
    }

    /// One step: the motor speed (rad/s) for mass error `error_kg` (set-point − measured)
    /// after `dt_s` seconds. A non-finite error or a `dt_s` not finite and > 0 changes
    /// nothing and returns the previous output.
    pub fn update(&mut self, error_kg: f64, dt_s: f64) -> f64 {
        if !(error_kg.is_finite() && dt_s.is_finite() && dt_s > 0.0) {
            return self.last.speed_rad_s;
        }
        let cfg = &self.config;
        let raw_rate = match self.previous_error_kg {
            Some(previous) => (error_kg - previous) / dt_s,
            None => 0.0,
        };
        self.error_rate_kg_s = if cfg.derivative_filter_s > 0.0 && self.previous_error_kg.is_some()
        {
            self.error_rate_kg_s
                + (raw_rate - self.error_rate_kg_s) * dt_s / (cfg.derivative_filter_s + dt_s)
        } else {
            raw_rate
        };
        self.previous_error_kg = Some(error_kg);
        let rate = self.error_rate_kg_s;
        let tuning = cfg.tuner.gains(
            error_kg.abs() / cfg.error_scale_kg,
            rate.abs() / cfg.error_rate_scale_kg_s,
        );
        let k = self.gains_for(tuning);
        let (lo, hi) = (cfg.speed_min_rad_s, cfg.speed_max_rad_s);
        let output = |integral: f64| {
            k.proportional_rad_s_per_kg * error_kg
                + k.integral_rad_s_per_kg_s * integral
                + k.derivative_rad_per_kg * rate
        };
        let candidate = self.integral_kg_s + error_kg * dt_s;
        let mut unlimited = output(candidate);
        let drive = error_kg * k.integral_rad_s_per_kg_s;
        if (unlimited > hi && drive > 0.0) || (unlimited < lo && drive < 0.0) {
            unlimited = output(self.integral_kg_s);
        } else {
            self.integral_kg_s = candidate;
        }
        let speed = unlimited.clamp(lo, hi);
        self.last = PidStep {
            error_kg,
            error_rate_kg_s: rate,
            integral_kg_s: self.integral_kg_s,
            tuning,
            gains: k,
            unlimited_rad_s: unlimited,
            speed_rad_s: speed,
            saturated: speed != unlimited,
        };
        speed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memberships_of_every_point_sum_to_one() {
        for i in 0..=400 {
            let x = i as f64 / 400.0;
            let mu = memberships(x);
            let sum: f64 = mu.iter().sum();
            assert!((sum - 1.0).abs() < 1e-12, "x = {x}: {mu:?}");
            assert!(
                mu.iter().filter(|&&m| m > 0.0).count() <= 2,
                "x = {x}: {mu:?}"
            );
        }
    }

    #[test]
    fn rule_table_reads_as_model_md() {
        // Corners and one inner entry of MODEL.md §6's table.
        assert_eq!(RULES[0][0], [MS, BB, BM]);
        assert_eq!(RULES[0][4], [SS, BB, BB]);
        assert_eq!(RULES[4][0], [BB, SS, SS]);
        assert_eq!(RULES[4][4], [BM, SS, SS]);
        assert_eq!(RULES[2][3], [MS, MM, MM]);
        assert_eq!(RULES[3][2], [BM, MS, MS]);
        assert_eq!(RULES[1][4], [SS, BM, BB]);
    }

    #[test]
    fn exact_centroid_matches_fine_quadrature() {
        let cases = [
            [0.6, 0.0, 0.2, 0.0, 0.0],
            [0.0, 0.3, 0.7, 0.1, 0.0],
            [1.0, 1.0, 1.0, 1.0, 1.0],
            [0.2, 0.0, 0.0, 0.0, 0.9],
            [0.0, 0.0, 0.0, 0.45, 0.45],
        ];
        for levels in cases {
            let n = 200_000;
            let (mut a, mut m) = (0.0, 0.0);
            for i in 0..n {
                let y = (i as f64 + 0.5) / n as f64;
                let f = aggregate(&levels, y);
                a += f;
                m += y * f;
            }
            let want = m / a;
            let got = centroid(&levels);
            assert!((got - want).abs() < 1e-8, "{levels:?}: {got} vs {want}");
        }
    }

    #[test]
    fn sigmoid_is_normalised_and_odd() {
        for a in [0.0, 1.0, 10.0, 40.0] {
            assert_eq!(sigmoid(0.0, a), 0.0);
            assert!((sigmoid(1.0, a) - 1.0).abs() < 1e-15);
            assert!((sigmoid(0.5, a) - 0.5).abs() < 1e-15);
            for x in [0.1, 0.3, 0.45] {
                assert!((sigmoid(x, a) + sigmoid(1.0 - x, a) - 1.0).abs() < 1e-14);
            }
        }
    }
}
