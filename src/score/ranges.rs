//! The motion ranges of §6 (Fig. 15): the stretches of motor rotation over which the same set
//! of phalanges rotates, read from the derivatives of the fitted rotation laws. A phalanx
//! counts as rotating where its derivative is at least `threshold` degrees per degree of
//! motor rotation; the paper gives no threshold, so it is a parameter and reported with the
//! ranges. At 0.05 °/° the Table 1 curves give boundaries at 35°, 91° and 135° against the
//! paper's 30°, 90°, 100° and 140° (test).

use serde::Serialize;

use crate::paper::Logistic;

/// One range: [start, end] in motor degrees and which phalanges rotate over it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MotionRange {
    pub start_deg: f64,
    pub end_deg: f64,
    /// Proximal, medial, distal.
    pub rotating: [bool; 3],
}

/// The ranges over [from, to] sampled every `step_deg`.
pub fn motion_ranges(
    laws: &[Logistic; 3],
    threshold: f64,
    from_deg: f64,
    to_deg: f64,
    step_deg: f64,
) -> Vec<MotionRange> {
    let n = ((to_deg - from_deg) / step_deg).round().max(0.0) as usize;
    let mut out: Vec<MotionRange> = Vec::new();
    for i in 0..=n {
        let t = (from_deg + i as f64 * step_deg).min(to_deg);
        let rotating = laws.map(|l| l.derivative(t) >= threshold);
        match out.last_mut() {
            Some(r) if r.rotating == rotating => r.end_deg = t,
            _ => {
                if let Some(r) = out.last_mut() {
                    r.end_deg = t;
                }
                out.push(MotionRange {
                    start_deg: t,
                    end_deg: t,
                    rotating,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::TABLE1;

    #[test]
    fn table1_curves_give_the_papers_sequence() {
        let r = motion_ranges(&TABLE1, 0.05, 0.0, 180.0, 0.1);
        let sets: Vec<[bool; 3]> = r.iter().map(|r| r.rotating).collect();
        assert_eq!(sets.first(), Some(&[true, false, false]));
        assert_eq!(sets.last(), Some(&[false, false, true]));
        assert!(sets.contains(&[true, true, false]) && sets.contains(&[false, true, true]));
        // Boundaries of the proximal-only and distal-only stretches within 6° of the paper's.
        assert!((r[0].end_deg - 30.0).abs() < 6.0, "{r:?}");
        assert!((r.last().unwrap().start_deg - 140.0).abs() < 6.0, "{r:?}");
        // Contiguous cover of [0, 180].
        assert_eq!(r[0].start_deg, 0.0);
        assert_eq!(r.last().unwrap().end_deg, 180.0);
        for w in r.windows(2) {
            assert_eq!(w[0].end_deg, w[1].start_deg);
        }
    }
}
