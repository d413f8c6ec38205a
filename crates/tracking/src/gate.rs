//! Chi-square quantiles for the Mahalanobis gate.
//!
//! The squared Mahalanobis distance of a correct measurement's innovation is chi-square
//! distributed with as many degrees of freedom as the measurement has. The gate rejects a
//! measurement whose distance exceeds the quantile at `gate_probability`, so a fraction
//! `1 - gate_probability` of good measurements is lost in exchange for rejecting outliers.
//!
//! Quantiles are found once, at construction, by bisection on the closed-form CDF
//! (degrees of freedom 3 and 6 are all the trackers need).
use crate::error::TrackingError;
use lissom_math::Real;

/// `erf(z)` for `z >= 0` from the series `2/sqrt(pi) e^(-z^2) sum 2^n z^(2n+1) / (2n+1)!!`,
/// whose terms are all positive (no cancellation). Accurate to round-off for `z < 6`;
/// beyond it erf is 1 to double precision.
fn erf_non_negative(z: Real) -> Real {
    if z >= 6.0 {
        return 1.0;
    }
    let z2 = z * z;
    let mut term = z;
    let mut sum = z;
    let mut n = 0.0;
    while term > 1e-17 * sum {
        n += 1.0;
        term *= 2.0 * z2 / (2.0 * n + 1.0);
        sum += term;
        if n > 500.0 {
            break;
        }
    }
    2.0 / std::f64::consts::PI.sqrt() * (-z2).exp() * sum
}

/// The chi-square CDF at `x` for `dof` degrees of freedom (1 to 10).
pub fn chi_square_cdf(x: Real, dof: usize) -> Real {
    if x <= 0.0 {
        return 0.0;
    }
    let half = 0.5 * x;
    if dof.is_multiple_of(2) {
        // 1 - e^(-x/2) sum_{k < dof/2} (x/2)^k / k!
        let mut term = 1.0;
        let mut sum = 1.0;
        for k in 1..dof / 2 {
            term *= half / k as Real;
            sum += term;
        }
        1.0 - (-half).exp() * sum
    } else {
        // erf(sqrt(x/2)) - e^(-x/2) sum_{k=1}^{(dof-1)/2} (x/2)^(k-1/2) / Gamma(k+1/2)
        let mut term = (half / std::f64::consts::PI).sqrt() * 2.0; // (x/2)^(1/2) / Gamma(3/2)
        let mut sum = 0.0;
        for k in 1..=(dof - 1) / 2 {
            if k > 1 {
                term *= half / (k as Real - 0.5);
            }
            sum += term;
        }
        erf_non_negative(half.sqrt()) - (-half).exp() * sum
    }
}

/// The squared-distance threshold for a gate that keeps `probability` of good measurements
/// with `dof` degrees of freedom; infinite (no gate) when `probability` is 1.
pub fn chi_square_quantile(probability: Real, dof: usize) -> Result<Real, TrackingError> {
    if !(probability > 0.0 && probability <= 1.0) {
        return Err(TrackingError::OutOfRange {
            name: "gate_probability",
            value: probability,
            expected: "in (0, 1]",
        });
    }
    if probability == 1.0 {
        return Ok(Real::INFINITY);
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while chi_square_cdf(hi, dof) < probability && hi < 1e4 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi_square_cdf(mid, dof) < probability {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_quantiles() -> Result<(), TrackingError> {
        // Reference values from standard chi-square tables.
        let cases = [
            (0.95, 1, 3.841_459),
            (0.99, 2, 9.210_340),
            (0.95, 3, 7.814_728),
            (0.999, 3, 16.266_236),
            (0.9999, 3, 21.107_513),
            (0.95, 6, 12.591_587),
            (0.999, 6, 22.457_744),
            (0.5, 5, 4.351_460),
        ];
        for (p, dof, expected) in cases {
            let q = chi_square_quantile(p, dof)?;
            assert!((q - expected).abs() < 1e-5, "p {p} dof {dof}: {q} vs {expected}");
        }
        assert!(chi_square_quantile(1.0, 3)?.is_infinite());
        assert!(chi_square_quantile(0.0, 3).is_err());
        assert!(chi_square_quantile(Real::NAN, 3).is_err());
        Ok(())
    }
}
