//! The unscented transform's pieces (Julier & Uhlmann; the scaled form of Wan & van der
//! Merwe, here with α = 1, β = 0, κ = 0: 2n points at ±√n·σ along the covariance's
//! Cholesky columns with weights 1/(2n), the mean point unweighted, so every weight is
//! positive and the propagated covariance stays positive semi-definite), and the
//! chi-square quantile of the normalized-innovation test.

use nalgebra::{DMatrix, DVector};

/// The 2n sigma points of (mean, covariance), as columns: x ± √n·Lᵢ with L·Lᵀ = P.
/// A covariance that is not numerically positive definite is symmetrized and given a
/// growing diagonal jitter until it is (relative 1e-12, ×10 per try).
pub(crate) fn sigma_points(mean: &DVector<f64>, cov: &DMatrix<f64>) -> DMatrix<f64> {
    let n = mean.len();
    let sym = (cov + cov.transpose()) * 0.5;
    let scale = sym
        .diagonal()
        .iter()
        .fold(0.0f64, |a, &d| a.max(d.abs()))
        .max(1e-300);
    let mut jitter = 0.0;
    let l = loop {
        let mut m = sym.clone();
        for i in 0..n {
            m[(i, i)] += jitter;
        }
        if let Some(c) = m.cholesky() {
            break c.l();
        }
        jitter = if jitter == 0.0 {
            1e-12 * scale
        } else {
            jitter * 10.0
        };
        if jitter > scale {
            // Not positive definite at any reasonable jitter: the diagonal alone.
            break DMatrix::from_diagonal(&sym.diagonal().map(|d| d.max(0.0).sqrt()));
        }
    };
    let gamma = (n as f64).sqrt();
    let mut pts = DMatrix::zeros(n, 2 * n);
    for j in 0..n {
        let col = l.column(j) * gamma;
        pts.set_column(j, &(mean + &col));
        pts.set_column(n + j, &(mean - &col));
    }
    pts
}

/// Mean and covariance of the columns of `pts` (equal weights 1/(2n)).
pub(crate) fn moments(pts: &DMatrix<f64>) -> (DVector<f64>, DMatrix<f64>) {
    let m = pts.ncols() as f64;
    let mean = pts.column_mean();
    let mut cov = DMatrix::zeros(pts.nrows(), pts.nrows());
    for c in pts.column_iter() {
        let d = c - &mean;
        cov += &d * d.transpose();
    }
    (mean, cov / m)
}

/// Cross-covariance of the columns of `a` and `b` about their means `ma`, `mb`.
pub(crate) fn cross(
    a: &DMatrix<f64>,
    ma: &DVector<f64>,
    b: &DMatrix<f64>,
    mb: &DVector<f64>,
) -> DMatrix<f64> {
    let m = a.ncols() as f64;
    let mut c = DMatrix::zeros(a.nrows(), b.nrows());
    for (ca, cb) in a.column_iter().zip(b.column_iter()) {
        c += (ca - ma) * (cb - mb).transpose();
    }
    c / m
}

/// The standard normal quantile (Acklam's rational approximation, relative error below
/// 1.2e-9 over (0, 1)).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let p = p.clamp(1e-300, 1.0 - 1e-16);
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The upper `alpha` quantile of χ² with `dof` degrees of freedom (Wilson–Hilferty:
/// (χ²/k)^{1/3} is nearly normal with mean 1 − 2/(9k) and variance 2/(9k); within 1 %
/// for k ≥ 10 at α ≥ 1e-4).
pub fn chi_square_upper(dof: f64, alpha: f64) -> f64 {
    let z = normal_quantile(1.0 - alpha);
    let v = 2.0 / (9.0 * dof);
    dof * (1.0 - v + z * v.sqrt()).powi(3)
}

/// The upper `alpha` quantile of χ² with one degree of freedom, z²_{1−α/2}.
pub fn chi_square_one_upper(alpha: f64) -> f64 {
    normal_quantile(1.0 - 0.5 * alpha).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_tables() {
        assert!((normal_quantile(0.975) - 1.959_964).abs() < 1e-5);
        assert!((normal_quantile(0.001) + 3.090_232).abs() < 1e-5);
        // χ²₀.₉₉₉(100) = 149.449 (tables).
        assert!((chi_square_upper(100.0, 1e-3) - 149.449).abs() < 0.5);
        // χ²₀.₉₉(1) = 6.635.
        assert!((chi_square_one_upper(0.01) - 6.635).abs() < 1e-3);
    }

    #[test]
    fn sigma_points_reproduce_moments() {
        let mean = DVector::from_vec(vec![1.0, -2.0, 0.5]);
        let cov = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.0, 1.0, 2.0, 0.3, 0.0, 0.3, 1.0]);
        let pts = sigma_points(&mean, &cov);
        let (m, c) = moments(&pts);
        assert!((m - mean).norm() < 1e-12);
        assert!((c - cov).norm() < 1e-12);
    }
}
