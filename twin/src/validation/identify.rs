//! Identifiability of the calibration: how much each χ² term moves with each fitted
//! parameter, and what the terms together can tell apart, at the values in use (the fit
//! after `--calibrate`, else the scenario files' values).
//!
//! - **Sensitivities.** S_ij = ∂(twin_i)/∂p_j by central differences with the step
//!   h_j = 2 % of parameter j's bound range, (twin(p + h) − twin(p − h))/(2h); when p_j
//!   lies within h_j of a bound the difference is one-sided inward, (twin(p + h) −
//!   twin(p))/h at the lower bound and (twin(p) − twin(p − h))/h at the upper, so no run
//!   leaves the admissible range. Normalised, J_ij = S_ij·range_j/tolerance_i: the
//!   change of term i, in tolerances, when p_j crosses its whole range (linearly).
//! - **Fisher matrix** F = JᵀJ, in parameter units scaled by the ranges (x_j = p_j /
//!   range_j), with the terms' tolerances as their standard uncertainties. Its
//!   eigenvalues (nalgebra's `SymmetricEigen`, listed from the largest) and eigenvectors
//!   are the directions of parameter space the terms see, and how well; the condition
//!   number is λ_max/λ_min (`None`, infinite, when λ_min ≤ 0).
//! - **Singular F.** Eigenvalues below 1e-12 × λ_max are unidentified directions:
//!   reported with their eigenvectors (no combination along them changes any term) and
//!   left out of the pseudo-inverse F⁺ = Σ_{λ_k kept} v_k v_kᵀ / λ_k. The covariance of
//!   the scaled parameters is F⁺; the correlation matrix is F⁺_jk / √(F⁺_jj F⁺_kk) (of
//!   the identified part of each parameter; `None` where F⁺_jj = 0).
//! - **Verdicts.** σ_j = range_j·√(F⁺_jj) is the parameter's 1σ half-width. A parameter
//!   with a component of 0.01 or more in an unidentified direction (unit eigenvector) is
//!   **not identified** (its σ is unbounded); otherwise, with the 1σ interval p_j ± σ_j of
//!   width 2σ_j against the bound range: **identified** when 2σ_j ≤ 20 % of the range,
//!   **weakly identified** when 2σ_j ≤ the range, **not identified** beyond.

use nalgebra::{DMatrix, SymmetricEigen};
use serde::Serialize;

use super::fit::ChiSquareTerm;
use super::protocol::ParameterSpec;
use super::{Result, ValidationError};

/// The finite-difference step, as a fraction of a parameter's bound range.
pub const STEP_FRACTION: f64 = 0.02;
/// Eigenvalues below this fraction of the largest are unidentified directions.
pub const NULL_FRACTION: f64 = 1e-12;
/// A parameter with at least this component in an unidentified direction is not
/// identified.
pub const NULL_COMPONENT: f64 = 0.01;
/// 2σ_j at most this fraction of the range: identified.
pub const IDENTIFIED_WIDTH: f64 = 0.2;
/// 2σ_j at most this fraction of the range: weakly identified.
pub const WEAK_WIDTH: f64 = 1.0;

/// The verdict rule, as the report states it.
pub const VERDICT_RULE: &str = "σ_j = range_j·√(F⁺_jj) from the pseudo-inverse of the \
    Fisher matrix; not identified when the parameter has a component ≥ 0.01 in an \
    unidentified direction (eigenvalue < 1e-12 × the largest), else identified when the \
    1σ interval's width 2σ_j is ≤ 20 % of the bound range, weakly identified when it is \
    ≤ the range, not identified beyond";

/// A parameter's finite-difference step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterStep {
    /// The parameter.
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// The value in use.
    pub value: f64,
    /// Its admissible bounds.
    pub bounds: [f64; 2],
    /// hi − lo.
    pub range: f64,
    /// The step h = 2 % of the range.
    pub step: f64,
    /// `central`, `forward` (at the lower bound) or `backward` (at the upper).
    pub scheme: String,
}

/// One χ² term's sensitivities.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TermSensitivity {
    /// The observation.
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// Its tolerance (one standard uncertainty).
    pub tolerance: f64,
    /// The twin's value at the values in use.
    pub twin: f64,
    /// S_ij = ∂twin_i/∂p_j, per parameter (term unit per parameter unit).
    pub sensitivity: Vec<f64>,
    /// J_ij = S_ij·range_j/tolerance_i, per parameter.
    pub normalised: Vec<f64>,
}

/// A direction of the scaled parameter space the terms do not see.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Direction {
    /// Its eigenvalue of F.
    pub eigenvalue: f64,
    /// The unit eigenvector, in parameter units scaled by the ranges.
    pub eigenvector: Vec<f64>,
    /// The combination as text, e.g. "+0.707·(C_d/2.8) −0.707·(η/0.09)".
    pub combination: String,
}

/// One parameter's verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// The parameter.
    pub parameter: String,
    /// σ_j in the parameter's unit (`None`: unbounded, in an unidentified direction).
    pub standard_error: Option<f64>,
    /// 2σ_j / range (`None` when unbounded).
    pub interval_fraction: Option<f64>,
    /// `identified`, `weakly identified` or `not identified`.
    pub verdict: String,
}

/// The identifiability of the calibration at the values in use.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Identifiability {
    /// The parameters, their values and steps.
    pub parameters: Vec<ParameterStep>,
    /// Per χ² term, its sensitivities to each parameter.
    pub sensitivities: Vec<TermSensitivity>,
    /// F = JᵀJ (scaled parameter units).
    pub fisher: Vec<Vec<f64>>,
    /// Eigenvalues of F, largest first.
    pub eigenvalues: Vec<f64>,
    /// The unit eigenvectors, in the order of the eigenvalues (the first component of at
    /// least 1e-6 of the largest positive).
    pub eigenvectors: Vec<Vec<f64>>,
    /// λ_max / λ_min (`None`: infinite, λ_min ≤ 0).
    pub condition_number: Option<f64>,
    /// The eigenvalues of F at or above 1e-12 × λ_max.
    pub rank: usize,
    /// The eigen-directions below that.
    pub unidentified_directions: Vec<Direction>,
    /// Correlations from the pseudo-inverse of F (`None` where undefined).
    pub correlation: Vec<Vec<Option<f64>>>,
    /// Per parameter.
    pub verdicts: Vec<Verdict>,
    /// The rule of the verdicts.
    pub rule: String,
    /// Evaluations of the χ² terms (each a set of runs).
    pub evaluations: usize,
}

/// The finite-difference scheme and its two points for a value in `[lo, hi]`.
fn scheme(value: f64, [lo, hi]: [f64; 2], h: f64) -> (&'static str, f64, f64) {
    if value - h < lo {
        ("forward", value, value + h)
    } else if value + h > hi {
        ("backward", value - h, value)
    } else {
        ("central", value - h, value + h)
    }
}

fn bad(figure: String) -> ValidationError {
    ValidationError::MissingFigure {
        run: "identifiability".into(),
        figure,
    }
}

/// The identifiability at `values` (one per parameter of `params`), the χ² terms at a
/// point given by `terms_at` (any terms: the same names in every call).
pub fn identifiability<F>(
    params: &[ParameterSpec],
    values: &[f64],
    mut terms_at: F,
) -> Result<Identifiability>
where
    F: FnMut(&[f64]) -> Result<Vec<ChiSquareTerm>>,
{
    if values.len() != params.len() {
        return Err(bad(format!(
            "{} values for {} parameters",
            values.len(),
            params.len()
        )));
    }
    let base = terms_at(values)?;
    let mut evaluations = 1;
    let n = params.len();
    let mut steps = Vec::with_capacity(n);
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(n);
    for (j, p) in params.iter().enumerate() {
        let range = p.bounds[1] - p.bounds[0];
        if !(range.is_finite() && range > 0.0) {
            return Err(bad(format!("a bound range > 0 for {}", p.name)));
        }
        let h = STEP_FRACTION * range;
        let (name, a, b) = scheme(values[j], p.bounds, h);
        let mut at = |v: f64, evaluations: &mut usize| -> Result<Vec<f64>> {
            let twin = if v == values[j] {
                base.iter().map(|t| t.twin).collect()
            } else {
                let mut x = values.to_vec();
                x[j] = v;
                *evaluations += 1;
                let terms = terms_at(&x)?;
                if terms.len() != base.len()
                    || terms.iter().zip(&base).any(|(t, u)| t.name != u.name)
                {
                    return Err(bad(format!("the same χ² terms with {} = {v}", p.name)));
                }
                terms.iter().map(|t| t.twin).collect()
            };
            Ok(twin)
        };
        let lo = at(a, &mut evaluations)?;
        let hi = at(b, &mut evaluations)?;
        columns.push(lo.iter().zip(&hi).map(|(l, u)| (u - l) / (b - a)).collect());
        steps.push(ParameterStep {
            name: p.name.clone(),
            unit: p.unit.clone(),
            value: values[j],
            bounds: p.bounds,
            range,
            step: h,
            scheme: name.into(),
        });
    }
    let sensitivities: Vec<TermSensitivity> = base
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let s: Vec<f64> = columns.iter().map(|c| c[i]).collect();
            TermSensitivity {
                name: t.name.clone(),
                unit: t.unit.clone(),
                tolerance: t.tolerance,
                twin: t.twin,
                normalised: s
                    .iter()
                    .zip(&steps)
                    .map(|(s, p)| s * p.range / t.tolerance)
                    .collect(),
                sensitivity: s,
            }
        })
        .collect();
    let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
    let mut out = analyse(&sensitivities, &names);
    out.parameters = steps;
    out.evaluations = evaluations;
    Ok(out)
}

/// The Fisher matrix, its eigen-decomposition, correlations and verdicts of normalised
/// sensitivities (the parameters and evaluations left empty).
fn analyse(sensitivities: &[TermSensitivity], names: &[String]) -> Identifiability {
    let n = names.len();
    let m = sensitivities.len();
    let j = DMatrix::from_fn(m, n, |i, k| sensitivities[i].normalised[k]);
    let f = j.transpose() * &j;
    let eig = SymmetricEigen::new(f.clone());
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let eigenvalues: Vec<f64> = order.iter().map(|&k| eig.eigenvalues[k]).collect();
    let eigenvectors: Vec<Vec<f64>> = order
        .iter()
        .map(|&k| {
            let v: Vec<f64> = eig.eigenvectors.column(k).iter().copied().collect();
            // The sign: the first component of at least 1e-6 of the largest positive.
            let big = v.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
            let first = v.iter().copied().find(|x| x.abs() >= 1e-6 * big);
            let sign = if first.is_some_and(|x| x < 0.0) {
                -1.0
            } else {
                1.0
            };
            v.iter().map(|x| sign * x).collect()
        })
        .collect();
    let largest = eigenvalues.first().copied().unwrap_or(0.0);
    let smallest = eigenvalues.last().copied().unwrap_or(0.0);
    let condition_number = (smallest > 0.0).then(|| largest / smallest);
    let threshold = NULL_FRACTION * largest.max(0.0);
    let kept = |l: f64| largest > 0.0 && l >= threshold;
    let rank = eigenvalues.iter().filter(|&&l| kept(l)).count();
    let mut unidentified = Vec::new();
    let mut pinv = DMatrix::<f64>::zeros(n, n);
    for (l, v) in eigenvalues.iter().zip(&eigenvectors) {
        let col = nalgebra::DVector::from_column_slice(v);
        if kept(*l) {
            pinv += &col * col.transpose() / *l;
        } else {
            unidentified.push(Direction {
                eigenvalue: *l,
                eigenvector: v.clone(),
                combination: combination(v, names),
            });
        }
    }
    let correlation = (0..n)
        .map(|a| {
            (0..n)
                .map(|b| {
                    let d = pinv[(a, a)] * pinv[(b, b)];
                    (d > 0.0).then(|| pinv[(a, b)] / d.sqrt())
                })
                .collect()
        })
        .collect();
    let verdicts = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let unbounded = unidentified
                .iter()
                .any(|d| d.eigenvector[k].abs() >= NULL_COMPONENT)
                || pinv[(k, k)] <= 0.0;
            let fraction = (!unbounded).then(|| 2.0 * pinv[(k, k)].sqrt());
            let verdict = match fraction {
                Some(w) if w <= IDENTIFIED_WIDTH => "identified",
                Some(w) if w <= WEAK_WIDTH => "weakly identified",
                _ => "not identified",
            };
            Verdict {
                parameter: name.clone(),
                standard_error: None,
                interval_fraction: fraction,
                verdict: verdict.into(),
            }
        })
        .collect();
    Identifiability {
        parameters: Vec::new(),
        sensitivities: sensitivities.to_vec(),
        fisher: (0..n)
            .map(|a| (0..n).map(|b| f[(a, b)]).collect())
            .collect(),
        eigenvalues,
        eigenvectors,
        condition_number,
        rank,
        unidentified_directions: unidentified,
        correlation,
        verdicts,
        rule: VERDICT_RULE.into(),
        evaluations: 0,
    }
}

/// An eigenvector as a combination of the named (scaled) parameters, components below
/// 0.01 left out.
fn combination(v: &[f64], names: &[String]) -> String {
    let parts: Vec<String> = v
        .iter()
        .zip(names)
        .filter(|(x, _)| x.abs() >= NULL_COMPONENT)
        .map(|(x, n)| format!("{x:+.3}·[{n}]"))
        .collect();
    parts.join(" ")
}

impl Identifiability {
    /// Fills σ_j in parameter units from the verdicts' interval fractions.
    fn with_standard_errors(mut self) -> Self {
        for (v, p) in self.verdicts.iter_mut().zip(&self.parameters) {
            v.standard_error = v.interval_fraction.map(|w| 0.5 * w * p.range);
        }
        self
    }
}

/// [`identifiability`] with σ_j in parameter units (what the report carries).
pub(super) fn identify<F>(
    params: &[ParameterSpec],
    values: &[f64],
    terms_at: F,
) -> Result<Identifiability>
where
    F: FnMut(&[f64]) -> Result<Vec<ChiSquareTerm>>,
{
    Ok(identifiability(params, values, terms_at)?.with_standard_errors())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validation::ParameterKind;

    fn spec(name: &str, bounds: [f64; 2]) -> ParameterSpec {
        ParameterSpec {
            kind: ParameterKind::DragCoefficient,
            name: name.into(),
            unit: String::new(),
            bounds,
            reason: String::new(),
        }
    }

    fn term(name: &str, tolerance: f64, twin: f64) -> ChiSquareTerm {
        ChiSquareTerm {
            name: name.into(),
            unit: "%".into(),
            measured: 0.0,
            tolerance,
            twin,
            deviation: twin / tolerance,
            pass: twin.abs() <= tolerance,
        }
    }

    /// twin = A·p + c, three terms, two parameters.
    #[test]
    fn a_linear_model_gives_its_jacobian_condition_number_and_correlation() {
        let a = [[2.0, -1.0], [0.5, 3.0], [1.5, 1.0]];
        let c = [0.3, -0.2, 1.0];
        let tol = [0.5, 2.0, 0.25];
        // The second parameter at its upper bound: a one-sided difference.
        let params = [spec("p1", [0.0, 2.0]), spec("p2", [-1.0, 0.5])];
        let values = [0.7, 0.5];
        let ranges = [2.0, 1.5];
        let f = |p: &[f64]| -> Result<Vec<ChiSquareTerm>> {
            Ok((0..3)
                .map(|i| {
                    term(
                        &format!("t{i}"),
                        tol[i],
                        a[i][0] * p[0] + a[i][1] * p[1] + c[i],
                    )
                })
                .collect())
        };
        let id = identify(&params, &values, f).unwrap();
        assert_eq!(id.parameters[0].scheme, "central");
        assert_eq!(id.parameters[1].scheme, "backward");
        assert!((id.parameters[0].step - 0.04).abs() < 1e-15);
        let mut jm = [[0.0; 2]; 3];
        for i in 0..3 {
            for k in 0..2 {
                jm[i][k] = a[i][k] * ranges[k] / tol[i];
                let s = &id.sensitivities[i];
                assert!((s.sensitivity[k] - a[i][k]).abs() < 1e-9, "S {i}{k}");
                assert!((s.normalised[k] - jm[i][k]).abs() < 1e-9, "J {i}{k}");
            }
        }
        // F = JᵀJ and its closed-form eigenvalues.
        let f11: f64 = (0..3).map(|i| jm[i][0] * jm[i][0]).sum();
        let f22: f64 = (0..3).map(|i| jm[i][1] * jm[i][1]).sum();
        let f12: f64 = (0..3).map(|i| jm[i][0] * jm[i][1]).sum();
        assert!((id.fisher[0][0] - f11).abs() < 1e-9 * f11);
        assert!((id.fisher[0][1] - f12).abs() < 1e-9 * f11);
        assert!((id.fisher[1][1] - f22).abs() < 1e-9 * f22);
        let mean = 0.5 * (f11 + f22);
        let rad = (0.25 * (f11 - f22).powi(2) + f12 * f12).sqrt();
        let (l1, l2) = (mean + rad, mean - rad);
        assert!((id.eigenvalues[0] - l1).abs() < 1e-9 * l1);
        assert!((id.eigenvalues[1] - l2).abs() < 1e-9 * l1);
        let cond = id.condition_number.unwrap();
        assert!((cond - l1 / l2).abs() < 1e-9 * (l1 / l2), "{cond}");
        // The inverse of a 2×2: correlation −F12/√(F11·F22), σ_k = range_k·√(F⁻¹_kk).
        let rho = -f12 / (f11 * f22).sqrt();
        let corr = &id.correlation;
        assert!((corr[0][1].unwrap() - rho).abs() < 1e-9, "{corr:?}");
        assert!((corr[1][0].unwrap() - rho).abs() < 1e-9);
        assert!((corr[0][0].unwrap() - 1.0).abs() < 1e-12);
        let det = f11 * f22 - f12 * f12;
        let s1 = ranges[0] * (f22 / det).sqrt();
        let s2 = ranges[1] * (f11 / det).sqrt();
        assert!((id.verdicts[0].standard_error.unwrap() - s1).abs() < 1e-9 * s1);
        assert!((id.verdicts[1].standard_error.unwrap() - s2).abs() < 1e-9 * s2);
        assert_eq!(id.rank, 2);
        assert!(id.unidentified_directions.is_empty());
        // 2σ/range = 2√(F⁻¹_kk): 0.158 (≤ 0.2, identified) and 0.322 (weakly).
        let w1 = 2.0 * (f22 / det).sqrt();
        let w2 = 2.0 * (f11 / det).sqrt();
        assert!(w1 < IDENTIFIED_WIDTH && w2 > IDENTIFIED_WIDTH && w2 < WEAK_WIDTH);
        assert_eq!(id.verdicts[0].verdict, "identified");
        assert_eq!(id.verdicts[1].verdict, "weakly identified");
        // The base point and two runs per parameter, less the base point the one-sided
        // difference shares.
        assert_eq!(id.evaluations, 4);
    }

    /// p1 and p2 enter only as their sum: the direction (1, −1) is unseen.
    #[test]
    fn two_parameters_entering_as_their_sum_are_a_named_degenerate_direction() {
        let params = [
            spec("p1", [0.0, 1.0]),
            spec("p2", [0.0, 1.0]),
            spec("p3", [0.0, 1.0]),
        ];
        let values = [0.3, 0.6, 0.5];
        let f = |p: &[f64]| -> Result<Vec<ChiSquareTerm>> {
            let s = p[0] + p[1];
            Ok(vec![
                term("a", 0.01, 2.0 * s + p[2]),
                term("b", 0.01, -s + 3.0 * p[2]),
                term("c", 0.02, 0.5 * s),
            ])
        };
        let id = identify(&params, &values, f).unwrap();
        assert!(
            id.condition_number.is_none_or(|c| c > 1e12),
            "{:?}",
            id.condition_number
        );
        assert_eq!(id.rank, 2);
        assert_eq!(id.unidentified_directions.len(), 1);
        let d = &id.unidentified_directions[0];
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((d.eigenvector[0] - h).abs() < 1e-9, "{d:?}");
        assert!((d.eigenvector[1] + h).abs() < 1e-9, "{d:?}");
        assert!(d.eigenvector[2].abs() < 1e-9, "{d:?}");
        assert!(
            d.combination.contains("[p1]") && d.combination.contains("[p2]"),
            "{}",
            d.combination
        );
        assert!(!d.combination.contains("[p3]"), "{}", d.combination);
        let verdicts: Vec<&str> = id.verdicts.iter().map(|v| v.verdict.as_str()).collect();
        assert_eq!(
            verdicts,
            ["not identified", "not identified", "identified"],
            "{:?}",
            id.verdicts
        );
        assert!(id.verdicts[0].standard_error.is_none());
        // In the seen part, p1 and p2 move together.
        assert!((id.correlation[0][1].unwrap() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn changing_terms_are_refused() {
        let params = [spec("p1", [0.0, 1.0])];
        let mut calls = 0;
        let f = |p: &[f64]| -> Result<Vec<ChiSquareTerm>> {
            calls += 1;
            Ok(vec![term(if calls == 1 { "a" } else { "b" }, 1.0, p[0])])
        };
        assert!(identify(&params, &[0.5], f).is_err());
    }
}
