//! The statistics the paper reports and the ones it could not: the sample standard deviation
//! across sources (Fig. 11, n − 1 in the denominator), and errors against truth.

use serde::Serialize;

/// Sample standard deviation (n − 1); None for fewer than two values.
pub fn sample_std_dev(values: &[f64]) -> Option<f64> {
    if values.len() < 2 {
        return None;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    Some((values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
}

/// Errors of measured values against truth, degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorStats {
    pub n: usize,
    pub rms: f64,
    /// Mean signed error (measured − truth): the bias.
    pub mean: f64,
    /// Largest absolute error.
    pub max_abs: f64,
}

impl ErrorStats {
    /// Over the pairs (measured, truth) present; None if there are none.
    pub fn of(pairs: impl IntoIterator<Item = (f64, f64)>) -> Option<ErrorStats> {
        let errors: Vec<f64> = pairs.into_iter().map(|(m, t)| m - t).collect();
        if errors.is_empty() {
            return None;
        }
        let n = errors.len() as f64;
        Some(ErrorStats {
            n: errors.len(),
            rms: (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
            mean: errors.iter().sum::<f64>() / n,
            max_abs: errors.iter().map(|e| e.abs()).fold(0.0, f64::max),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_deviation_uses_n_minus_one() {
        assert_eq!(sample_std_dev(&[1.0]), None);
        // Values 2, 4, 4, 4, 5, 5, 7, 9: Σ(x − 5)² = 32, /7.
        let s = sample_std_dev(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap();
        assert!((s - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn error_statistics() {
        let e = ErrorStats::of([(1.0, 0.0), (-1.0, 0.0), (3.0, 1.0)]).unwrap();
        assert_eq!(e.n, 3);
        // Errors 1, −1, 2: RMS √(6/3).
        assert!((e.rms - 2.0f64.sqrt()).abs() < 1e-12);
        assert!((e.mean - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(e.max_abs, 2.0);
        assert_eq!(ErrorStats::of([]), None);
    }
}
