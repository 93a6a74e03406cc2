//! How a run compares with the paper's published statistics: Fig. 11's standard-deviation
//! mean and peaks and Table 1's goodness of fit. The paper's figures live in `crate::paper`;
//! the tolerances are digitus's reading of "about" (issue 4: peaks within ±1.5°, R² ≥ 0.98).

use serde::Serialize;

use super::report::{LogisticReport, Summary};
use crate::Phalanx;
use crate::paper::{FIG11_STD_DEV_MEAN_BELOW_DEG, FIG11_STD_DEV_PEAK_DEG, TABLE1_R_SQUARED};

/// How far a Fig. 11 peak may sit from the paper's "about" figure, degrees.
pub const PEAK_TOLERANCE_DEG: f64 = 1.5;

/// The least logistic R² accepted for every source and phalanx (Table 1 gives 0.986–0.995).
pub const MIN_R_SQUARED: f64 = 0.98;

/// One published statistic beside the run's value.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReproductionCheck {
    /// What is compared, e.g. `std_dev_peak_deg.medial`.
    pub name: String,
    /// The run's value (None where it could not be computed: that check fails).
    pub value: Option<f64>,
    /// The accepted interval, inclusive.
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The paper's figure.
    pub paper: String,
    pub pass: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reproduction {
    pub checks: Vec<ReproductionCheck>,
    /// Every check passes.
    pub pass: bool,
}

fn check(
    name: String,
    value: Option<f64>,
    min: Option<f64>,
    max: Option<f64>,
    paper: String,
) -> ReproductionCheck {
    let pass = value
        .is_some_and(|v| v.is_finite() && min.is_none_or(|m| v >= m) && max.is_none_or(|m| v <= m));
    ReproductionCheck {
        name,
        value,
        min,
        max,
        paper,
        pass,
    }
}

/// Compares a run's summary and logistic laws with Fig. 11 and Table 1.
pub fn reproduction(summary: &Summary, logistic: &LogisticReport) -> Reproduction {
    let mut checks = Vec::new();
    for p in Phalanx::ALL {
        checks.push(check(
            format!("std_dev_mean_deg.{p}"),
            summary.std_dev_mean_deg[p],
            None,
            Some(FIG11_STD_DEV_MEAN_BELOW_DEG),
            format!("< {FIG11_STD_DEV_MEAN_BELOW_DEG}"),
        ));
    }
    for p in Phalanx::ALL {
        if let Some(peak) = FIG11_STD_DEV_PEAK_DEG[p.index()] {
            checks.push(check(
                format!("std_dev_peak_deg.{p}"),
                summary.std_dev_peak_deg[p],
                Some(peak - PEAK_TOLERANCE_DEG),
                Some(peak + PEAK_TOLERANCE_DEG),
                format!("about {peak}"),
            ));
        }
    }
    for (source, laws) in logistic.sources.iter() {
        for (p, fit) in laws.iter() {
            checks.push(check(
                format!("logistic.{source}.{p}.r_squared"),
                fit.map(|f| f.r_squared),
                Some(MIN_R_SQUARED),
                None,
                format!("{} (Table 1)", TABLE1_R_SQUARED[p.index()]),
            ));
        }
    }
    let pass = checks.iter().all(|c| c.pass);
    Reproduction { checks, pass }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_or_out_of_band_value_fails_its_check() {
        let c = check("x".into(), None, Some(0.0), Some(1.0), String::new());
        assert!(!c.pass);
        let c = check("x".into(), Some(f64::NAN), None, None, String::new());
        assert!(!c.pass);
        let c = check("x".into(), Some(1.0), Some(0.0), Some(1.0), String::new());
        assert!(c.pass, "bounds are inclusive");
        let c = check(
            "x".into(),
            Some(1.0 + 1e-12),
            Some(0.0),
            Some(1.0),
            String::new(),
        );
        assert!(!c.pass);
    }
}
