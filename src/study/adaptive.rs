//! JCGM 101 (GUM Supplement 1) §7.9: the adaptive Monte-Carlo procedure. Trials run in batches
//! of `batch`; after h ≥ 2 batches, for every output quantity, the batches' own means,
//! standard deviations and 95 % coverage-interval ends are averaged, and the standard
//! deviation of each average (s/√h) is compared with the numerical tolerance δ = ½·10^l,
//! where u(y) = c·10^l with c an `ndig`-digit integer (u from all trials so far). The study
//! is stable when twice every such standard deviation is at most δ. The output quantities are
//! each source's and phalanx's RMS error over one run's sweep.

use serde::{Deserialize, Serialize};

use super::distribution::{distribution, quantile};
use super::trial::TrialRecord;
use crate::{Phalanx, Source};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveQuantity {
    pub name: String,
    pub mean: f64,
    pub u: f64,
    pub low: f64,
    pub high: f64,
    /// δ = ½·10^l.
    pub tolerance: f64,
    /// Standard deviations of the batch averages of mean, u, low and high.
    pub s_mean: f64,
    pub s_u: f64,
    pub s_low: f64,
    pub s_high: f64,
    pub stable: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveReport {
    pub ndig: u32,
    pub batch: usize,
    pub batches: usize,
    pub stable: bool,
    /// True when the study stopped at `max_trials` before it was stable.
    pub stopped_at_limit: bool,
    pub quantities: Vec<AdaptiveQuantity>,
}

/// The numerical tolerance of JCGM 101 §7.9.2 for a standard uncertainty `u`.
pub fn tolerance(u: f64, ndig: u32) -> f64 {
    if !(u > 0.0) {
        return 0.0;
    }
    let l = u.log10().floor() as i32 - ndig as i32 + 1;
    0.5 * 10f64.powi(l)
}

fn mean_and_s(v: &[f64]) -> (f64, f64) {
    let h = v.len() as f64;
    let m = v.iter().sum::<f64>() / h;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (h - 1.0);
    (m, (var / h).sqrt())
}

/// The stability check over the complete batches of `records` (sorted by trial index).
pub fn adaptive_check(records: &[TrialRecord], batch: usize, ndig: u32) -> AdaptiveReport {
    let batches = records.len() / batch;
    let mut quantities = Vec::new();
    for source in Source::ALL {
        for phalanx in Phalanx::ALL {
            let all: Vec<f64> = records[..batches * batch]
                .iter()
                .filter_map(|r| r.sweep_rms_deg(source, phalanx))
                .collect();
            let Some(d) = distribution(&all) else {
                continue;
            };
            let mut stats = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
            for b in 0..batches {
                let v: Vec<f64> = records[b * batch..(b + 1) * batch]
                    .iter()
                    .filter_map(|r| r.sweep_rms_deg(source, phalanx))
                    .collect();
                let Some(bd) = distribution(&v) else { continue };
                let mut sorted = v.clone();
                sorted.sort_by(f64::total_cmp);
                stats[0].push(bd.mean);
                stats[1].push(bd.std_dev);
                stats[2].push(quantile(&sorted, 0.025));
                stats[3].push(quantile(&sorted, 0.975));
            }
            let delta = tolerance(d.std_dev, ndig);
            let s: Vec<f64> = stats
                .iter()
                .map(|v| {
                    if v.len() >= 2 {
                        mean_and_s(v).1
                    } else {
                        f64::INFINITY
                    }
                })
                .collect();
            let stable = s.iter().all(|s| 2.0 * s <= delta);
            quantities.push(AdaptiveQuantity {
                name: format!("sweep_rms_error_deg.{source}.{phalanx}"),
                mean: d.mean,
                u: d.std_dev,
                low: d.p2_5,
                high: d.p97_5,
                tolerance: delta,
                s_mean: s[0],
                s_u: s[1],
                s_low: s[2],
                s_high: s[3],
                stable,
            });
        }
    }
    AdaptiveReport {
        ndig,
        batch,
        batches,
        stable: batches >= 2 && quantities.iter().all(|q| q.stable),
        stopped_at_limit: false,
        quantities,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerance_follows_the_significant_digits() {
        // JCGM 101 §7.9.2 example: u = 0.028 with ndig = 2 → c = 28, l = −3, δ = 0.0005.
        assert!((tolerance(0.028, 2) - 0.0005).abs() < 1e-15);
        assert!((tolerance(0.028, 1) - 0.005).abs() < 1e-15);
        assert!((tolerance(3.2, 2) - 0.05).abs() < 1e-15);
        assert_eq!(tolerance(0.0, 2), 0.0);
    }
}
