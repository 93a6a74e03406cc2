//! The hysteresis loop of a sweep that closes and then reopens (`sweep.reopen = true`): each
//! joint's angle at the same shaft angle on the way in and on the way out. Friction in the
//! pins and the tendon's channels holds a reopening finger more closed than a closing one; the
//! loop's width is what a user of the finger sees of it.

use serde::Serialize;

use crate::{PerPhalanx, PerSource};

/// One joint's loop: its angle at each shaft angle both ways, degrees.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointLoop {
    pub closing_deg: Vec<Option<f64>>,
    pub reopening_deg: Vec<Option<f64>>,
    /// Largest and mean of |reopening − closing| over the shaft angles measured both ways.
    pub width_max_deg: Option<f64>,
    pub width_mean_deg: Option<f64>,
}

/// The loops of the nominal finger and of every source.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Hysteresis {
    /// The shaft angles the sweep passed both ways (the turning angle is passed once).
    pub motor_deg: Vec<f64>,
    /// The nominal finger's loop (no run-to-run variation).
    pub truth: PerPhalanx<JointLoop>,
    /// Each source's measured loop.
    pub sources: PerSource<PerPhalanx<JointLoop>>,
}

/// The pairs (closing index, reopening index) of a sweep's poses at one shaft angle: the sweep
/// rises to its largest angle and comes back down over the same angles. None for a sweep that
/// does not come back.
pub fn loop_pairs(motor_deg: &[f64]) -> Option<Vec<(usize, usize)>> {
    let turn = motor_deg
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))?
        .0;
    if turn + 1 >= motor_deg.len() {
        return None;
    }
    let pairs: Vec<(usize, usize)> = (0..turn)
        .filter_map(|k| {
            let back = 2 * turn - k;
            (back < motor_deg.len() && motor_deg[back] == motor_deg[k]).then_some((k, back))
        })
        .collect();
    (!pairs.is_empty()).then_some(pairs)
}

fn joint_loop(pairs: &[(usize, usize)], rows: &[Option<[f64; 3]>], joint: usize) -> JointLoop {
    let at = |k: usize| rows.get(k).copied().flatten().map(|a| a[joint]);
    let closing_deg: Vec<Option<f64>> = pairs.iter().map(|&(c, _)| at(c)).collect();
    let reopening_deg: Vec<Option<f64>> = pairs.iter().map(|&(_, r)| at(r)).collect();
    let widths: Vec<f64> = closing_deg
        .iter()
        .zip(&reopening_deg)
        .filter_map(|(c, r)| Some((r.as_ref()? - c.as_ref()?).abs()))
        .collect();
    let width_max_deg = widths.iter().copied().reduce(f64::max);
    let width_mean_deg =
        (!widths.is_empty()).then(|| widths.iter().sum::<f64>() / widths.len() as f64);
    JointLoop {
        closing_deg,
        reopening_deg,
        width_max_deg,
        width_mean_deg,
    }
}

/// The loops of a sweep at `motor_deg` (degrees per pose) from the nominal finger's angles and
/// each source's measured angles (None where a pose failed); None for a sweep that does not
/// come back.
pub fn hysteresis(
    motor_deg: &[f64],
    truth: &[Option<[f64; 3]>],
    sources: &PerSource<Vec<Option<[f64; 3]>>>,
) -> Option<Hysteresis> {
    let pairs = loop_pairs(motor_deg)?;
    let loops =
        |rows: &[Option<[f64; 3]>]| PerPhalanx::from_fn(|p| joint_loop(&pairs, rows, p.index()));
    Some(Hysteresis {
        motor_deg: pairs.iter().map(|&(c, _)| motor_deg[c]).collect(),
        truth: loops(truth),
        sources: sources.as_ref().map(|rows| loops(rows)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_closing_and_reopening_sweep_pairs_each_angle_with_its_return() {
        let motor = [0.0, 18.0, 36.0, 54.0, 36.0, 18.0, 0.0];
        assert_eq!(loop_pairs(&motor), Some(vec![(0, 6), (1, 5), (2, 4)]));
        assert_eq!(loop_pairs(&[0.0, 18.0, 36.0]), None);
        assert_eq!(loop_pairs(&[]), None);
    }

    #[test]
    fn the_width_is_the_gap_between_the_ways_where_both_were_measured() {
        let motor = [0.0, 10.0, 20.0, 10.0, 0.0];
        let rows = vec![
            Some([0.0, 1.0, 2.0]),
            Some([5.0, 6.0, 7.0]),
            Some([9.0, 9.0, 9.0]),
            None,
            Some([0.5, 1.0, 4.0]),
        ];
        let sources = PerSource::from_fn(|_| rows.clone());
        let h = hysteresis(&motor, &rows, &sources).unwrap();
        assert_eq!(h.motor_deg, vec![0.0, 10.0]);
        let distal = &h.truth.distal;
        assert_eq!(distal.closing_deg, vec![Some(2.0), Some(7.0)]);
        assert_eq!(distal.reopening_deg, vec![Some(4.0), None]);
        assert_eq!(distal.width_max_deg, Some(2.0));
        assert_eq!(distal.width_mean_deg, Some(2.0));
        assert_eq!(h.truth.medial.width_max_deg, Some(0.0));
        assert_eq!(h.sources.laser.proximal.width_mean_deg, Some(0.5));
    }
}
