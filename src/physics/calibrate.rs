//! Calibration: fit the tendon and spring parameters so that the friction-free equilibrium
//! curves match target curves (for `paper.toml`, the Table 1 logistic fits sampled every 1°).
//!
//! The fit is Levenberg–Marquardt (the `levenberg-marquardt` crate) over the oracle's curves,
//! with a forward-difference Jacobian, from the scenario's values and a few deterministic
//! restarts around them. Geometry, masses, limits, the motor pulley radius and the tendon
//! stiffness stay as the scenario gives them; the moment arms, hinge springs, pretension and
//! the antagonist's elastic element are fitted.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use rand::Rng;

use crate::rng;
use crate::scenario::Scenario;

use super::error::PhysicsError;
use super::mechanism::Mechanism;
use super::oracle::{closing_sweep, oracle_sweep, softest_stiffness};

/// Joint-angle curves against motor rotation, in degrees.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetCurves {
    pub motor_deg: Vec<f64>,
    pub joints_deg: Vec<[f64; 3]>,
}

impl TargetCurves {
    /// Reads `motor_deg,proximal_deg,medial_deg,distal_deg` (a header row, then numbers).
    pub fn from_csv(text: &str, file: &str) -> Result<TargetCurves, PhysicsError> {
        let err = |message: String| PhysicsError::Target {
            file: file.to_string(),
            message,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers = rdr.headers().map_err(|e| err(e.to_string()))?.clone();
        let expected = ["motor_deg", "proximal_deg", "medial_deg", "distal_deg"];
        let cols: Vec<usize> = expected
            .iter()
            .map(|name| {
                headers.iter().position(|h| h == *name).ok_or_else(|| {
                    err(format!(
                        "line 1: expected a column `{name}` (columns: {})",
                        expected.join(",")
                    ))
                })
            })
            .collect::<Result<_, _>>()?;
        let mut motor_deg = Vec::new();
        let mut joints_deg = Vec::new();
        let mut rec = csv::StringRecord::new();
        loop {
            // The line of the file, not the record's index: the reader skips blank lines.
            match rdr.read_record(&mut rec) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => {
                    let line = crate::csv_line::line(
                        text.as_bytes(),
                        e.position().unwrap_or(rdr.position()),
                    );
                    return Err(err(format!("line {line}: {e}")));
                }
            }
            let line =
                crate::csv_line::line(text.as_bytes(), rec.position().unwrap_or(rdr.position()));
            let mut v = [0.0; 4];
            for (k, &c) in cols.iter().enumerate() {
                let cell = rec.get(c).unwrap_or("");
                v[k] = cell
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        err(format!(
                            "line {line}, column `{}`: expected a number, found `{cell}`",
                            expected[k]
                        ))
                    })?;
            }
            if let Some(&last) = motor_deg.last()
                && v[0] <= last
            {
                return Err(err(format!(
                    "line {line}: motor_deg must increase, found {} after {last}",
                    v[0]
                )));
            }
            motor_deg.push(v[0]);
            joints_deg.push([v[1], v[2], v[3]]);
        }
        if motor_deg.len() < 4 {
            return Err(err(format!(
                "expected at least 4 rows, found {}",
                motor_deg.len()
            )));
        }
        Ok(TargetCurves {
            motor_deg,
            joints_deg,
        })
    }

    /// Samples a function of the motor angle every `step_deg` from `start` to `stop`.
    pub fn sample(
        start: f64,
        stop: f64,
        step_deg: f64,
        f: impl Fn(f64) -> [f64; 3],
    ) -> TargetCurves {
        let n = ((stop - start) / step_deg + 1e-9).floor() as usize;
        let motor_deg: Vec<f64> = (0..=n).map(|i| start + i as f64 * step_deg).collect();
        let joints_deg = motor_deg.iter().map(|&t| f(t)).collect();
        TargetCurves {
            motor_deg,
            joints_deg,
        }
    }
}

/// The outcome of a calibration.
#[derive(Clone, Debug)]
pub struct CalibrationReport {
    /// The input scenario with the fitted values written in.
    pub scenario: Scenario,
    /// RMS and largest difference between the fitted model's friction-free curves and the
    /// target, per phalanx, degrees.
    pub rms_deg: [f64; 3],
    pub max_deg: [f64; 3],
    /// Residual evaluations spent.
    pub evaluations: usize,
    /// Final cost (sum of squared residuals) of each start, round by round: in each round the
    /// best point so far first, then its perturbations.
    pub attempt_costs: Vec<f64>,
}

const N_PARAMS: usize = 22;
/// Smallest moment arm calibration may give a joint anywhere in its range, m.
const MIN_ARM: f64 = 0.5e-3;
/// Largest actuator tension the fit may need anywhere in the sweep, N: a finger tendon, not a
/// winch cable. Beyond it a penalty residual grows.
const MAX_TENSION: f64 = 80.0;
/// Least stiffness of the softest motion at every pose, N·m/rad (0.5 N·mm/deg): a calibrated
/// finger must not rest in nearly neutral poses, where the truth would hang on round-off.
const MIN_POSE_STIFFNESS: f64 = 0.5 * 1e-3 * 180.0 / std::f64::consts::PI;
/// Weight of the penalty on a joint turning back while the finger closes, per degree.
const REVERSAL_WEIGHT: f64 = 30.0;

/// How one fitted quantity maps from an unbounded parameter: `lo + (hi − lo)·σ(p)`, on a
/// logarithmic scale where the range spans decades. The boxes are the physically sensible
/// values for a finger of this size; LM never leaves them, and their gradients stay smooth.
#[derive(Clone, Copy)]
struct Bound {
    lo: f64,
    hi: f64,
    log: bool,
}

impl Bound {
    fn value(self, p: f64) -> f64 {
        let s = 1.0 / (1.0 + (-p).exp());
        if self.log {
            (self.lo.ln() + (self.hi.ln() - self.lo.ln()) * s).exp()
        } else {
            self.lo + (self.hi - self.lo) * s
        }
    }

    fn param(self, v: f64) -> f64 {
        let (a, b, x) = if self.log {
            (self.lo.ln(), self.hi.ln(), v.ln())
        } else {
            (self.lo, self.hi, v)
        };
        let s = ((x - a) / (b - a)).clamp(1e-6, 1.0 - 1e-6);
        (s / (1.0 - s)).ln()
    }
}

const DEG: f64 = std::f64::consts::PI / 180.0;
/// N·mm/deg to N·m/rad.
const NMM_PER_DEG: f64 = 1e-3 / DEG;

/// What the bounds depend on: each joint's lower stop (rad) and its least hinge stiffness
/// (N·m/rad).
struct Limits {
    lower: [f64; 3],
    min_stiffness: [f64; 3],
}

/// The bounds of parameter `k`.
fn bound(k: usize, limits: &Limits) -> Bound {
    let lower = &limits.lower;
    match k {
        // Actuator pretension: ±3 mm of tendon at zero shaft rotation.
        15 => Bound {
            lo: -3e-3,
            hi: 3e-3,
            log: false,
        },
        // Elastic element 0.01–5 N/mm, preload 0.01–20 N, antagonist pulley 0.1–8 mm.
        16 => Bound {
            lo: 10.0,
            hi: 5000.0,
            log: true,
        },
        17 => Bound {
            lo: 0.01,
            hi: 20.0,
            log: true,
        },
        18 => Bound {
            lo: 1e-4,
            hi: 8e-3,
            log: false,
        },
        // Antagonist moment arms 0.5–8 mm.
        19..=21 => Bound {
            lo: 0.5e-3,
            hi: 8e-3,
            log: false,
        },
        _ => {
            let joint = k / 5;
            match k % 5 {
                // Actuator moment arm at three points of the range: 1–10 mm (radius ≈ 8 mm).
                0..=2 => Bound {
                    lo: 1e-3,
                    hi: 10e-3,
                    log: false,
                },
                // Hinge stiffness: at least enough that gravity alone would not turn the joint
                // more than 10° (softer springs leave the tendon-constrained motion nearly
                // neutral under gravity), at most 10 N·mm/deg.
                3 => Bound {
                    lo: limits.min_stiffness[joint],
                    hi: 10.0 * NMM_PER_DEG,
                    log: true,
                },
                // Spring rest: up to 150° below the lower stop (a preload towards extension).
                _ => Bound {
                    lo: lower[joint] - 150.0 * DEG,
                    hi: lower[joint],
                    log: false,
                },
            }
        }
    }
}

fn lowers(m: &Mechanism) -> Limits {
    // The largest gravity torque about hinge i: every mass beyond it at full lever arm.
    let g = m.gravity.iter().map(|a| a * a).sum::<f64>().sqrt();
    let min_stiffness = std::array::from_fn(|i| {
        let torque: f64 = (i..3)
            .map(|j| m.masses[j] * g * (m.lengths[i..j].iter().sum::<f64>() + m.com[j]))
            .sum();
        (torque / (10.0 * DEG)).max(0.01 * NMM_PER_DEG)
    });
    Limits {
        lower: std::array::from_fn(|i| m.joints[i].lower),
        min_stiffness,
    }
}

/// Maps a mechanism to the unbounded parameter vector.
fn to_params(m: &Mechanism) -> [f64; N_PARAMS] {
    let lo = lowers(m);
    let mut v = [0.0; N_PARAMS];
    for i in 0..3 {
        let j = &m.joints[i];
        // The moment arm is represented by its values at the lower limit, mid-range and the
        // upper limit (the quadratic through them).
        let mid = 0.5 * (j.lower + j.upper);
        v[5 * i] = j.moment_arm(j.lower);
        v[5 * i + 1] = j.moment_arm(mid);
        v[5 * i + 2] = j.moment_arm(j.upper);
        v[5 * i + 3] = j.stiffness;
        v[5 * i + 4] = j.rest;
        v[19 + i] = j.antagonist_arm;
    }
    v[15] = m.pretension;
    v[16] = m.antagonist_stiffness;
    v[17] = m.antagonist_preload;
    v[18] = m.antagonist_pulley_radius;
    std::array::from_fn(|k| bound(k, &lo).param(v[k]))
}

fn from_params(base: &Mechanism, p: &[f64]) -> Mechanism {
    let lo = lowers(base);
    let v: Vec<f64> = (0..N_PARAMS).map(|k| bound(k, &lo).value(p[k])).collect();
    let mut m = base.clone();
    for i in 0..3 {
        let j = &mut m.joints[i];
        let (a, b, c) = (v[5 * i], v[5 * i + 1], v[5 * i + 2]);
        let span = j.upper - j.lower;
        j.arm = [
            a,
            (4.0 * b - 3.0 * a - c) / span,
            2.0 * (a - 2.0 * b + c) / (span * span),
        ];
        j.stiffness = v[5 * i + 3];
        j.rest = v[5 * i + 4];
        j.antagonist_arm = v[19 + i];
    }
    m.pretension = v[15];
    m.antagonist_stiffness = v[16];
    m.antagonist_preload = v[17];
    m.antagonist_pulley_radius = v[18];
    m
}

/// Curve residuals (model − target, degrees) followed by moment-arm positivity penalties.
/// The curves calibration fits: the friction-free equilibria of the oracle, or, for a finger
/// with a tendon that rubs, load-dependent pin friction or backlash (issue 21), the oracle's
/// quasi-static closing branch (the pins' constant friction included), since Table 1 is a
/// closing sweep.
fn curves(m: &Mechanism, motors: &[f64]) -> Result<Vec<[f64; 3]>, PhysicsError> {
    if !m.friction.is_on() {
        oracle_sweep(m, motors)
    } else {
        closing_sweep(m, motors)
    }
}

fn residuals(m: &Mechanism, target: &TargetCurves) -> Vec<f64> {
    let motors: Vec<f64> = target.motor_deg.iter().map(|d| d.to_radians()).collect();
    let mut out = Vec::with_capacity(3 * motors.len() + 33);
    let mut peak_tension: f64 = 0.0;
    match curves(m, &motors) {
        Ok(q) => {
            for ((qk, tk), &motor) in q.iter().zip(&target.joints_deg).zip(&motors) {
                for i in 0..3 {
                    out.push(qk[i].to_degrees() - tk[i]);
                }
                peak_tension = peak_tension.max(m.actuator_tension(motor, qk));
                let k = softest_stiffness(m, motor, qk);
                out.push(10.0 * (1.0 - k / MIN_POSE_STIFFNESS).max(0.0));
            }
            // A closing finger does not open a joint on the way (the paper's curves are
            // monotone): penalise any joint turning back between consecutive target angles.
            for w in q.windows(2) {
                for i in 0..3 {
                    out.push(REVERSAL_WEIGHT * (w[0][i] - w[1][i]).to_degrees().max(0.0));
                }
            }
        }
        Err(_) => out.extend(std::iter::repeat_n(1e3, 7 * motors.len() - 3)),
    }
    out.push(10.0 * (peak_tension - MAX_TENSION).max(0.0));
    for j in &m.joints {
        for k in 0..=10 {
            let q = j.lower + (j.upper - j.lower) * k as f64 / 10.0;
            out.push(1e7 * (MIN_ARM - j.moment_arm(q)).max(0.0));
        }
    }
    out
}

/// Residual evaluations one start may spend before it stops (each costs one oracle sweep).
const EVALUATION_BUDGET: usize = 20000;

struct Problem<'a> {
    base: &'a Mechanism,
    target: &'a TargetCurves,
    p: DVector<f64>,
    evaluations: std::cell::Cell<usize>,
    /// The lowest-cost parameters seen, whatever state LM stops in.
    best: std::cell::RefCell<(f64, Vec<f64>)>,
}

impl Problem<'_> {
    fn new<'a>(base: &'a Mechanism, target: &'a TargetCurves, p0: &[f64]) -> Problem<'a> {
        Problem {
            base,
            target,
            p: DVector::from_row_slice(p0),
            evaluations: std::cell::Cell::new(0),
            best: std::cell::RefCell::new((f64::INFINITY, p0.to_vec())),
        }
    }

    fn evaluate(&self, p: &[f64]) -> Vec<f64> {
        self.evaluations.set(self.evaluations.get() + 1);
        let r = residuals(&from_params(self.base, p), self.target);
        let cost: f64 = r.iter().map(|x| x * x).sum();
        let mut best = self.best.borrow_mut();
        if cost < best.0 {
            *best = (cost, p.to_vec());
        }
        r
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.p.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.p.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let r = self.evaluate(self.p.as_slice());
        Some(DVector::from_iterator(
            r.len(),
            r.into_iter().map(|x| {
                if x.is_finite() {
                    x.clamp(-1e6, 1e6)
                } else {
                    1e6
                }
            }),
        ))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        if self.evaluations.get() > EVALUATION_BUDGET {
            return None;
        }
        let r0 = self.residuals()?;
        let mut jac = DMatrix::zeros(r0.len(), self.p.len());
        for k in 0..self.p.len() {
            let h = 1e-6 * self.p[k].abs().max(1.0);
            let mut p = self.p.clone();
            p[k] += h;
            let r = DVector::from_vec(self.evaluate(p.as_slice()));
            jac.set_column(k, &((r - &r0) / h));
        }
        Some(jac)
    }
}

fn curve_stats(m: &Mechanism, target: &TargetCurves) -> Result<([f64; 3], [f64; 3]), PhysicsError> {
    let motors: Vec<f64> = target.motor_deg.iter().map(|d| d.to_radians()).collect();
    let q = curves(m, &motors)?;
    let mut sq = [0.0; 3];
    let mut mx = [0.0f64; 3];
    for (qk, tk) in q.iter().zip(&target.joints_deg) {
        for i in 0..3 {
            let e = qk[i].to_degrees() - tk[i];
            sq[i] += e * e;
            mx[i] = mx[i].max(e.abs());
        }
    }
    let n = q.len() as f64;
    Ok((sq.map(|s| (s / n).sqrt()), mx))
}

/// Fits the scenario's tendon and spring parameters to `target`. Run-to-run variation plays no
/// part; the fit is to the friction-free equilibrium, or with issue 21's friction to the
/// closing branch (see [`curves`]).
///
/// The cost surface is rough (joint stops put kinks in the curves), so the search is a basin
/// hop: each round runs LM from the best point so far and from `restarts` perturbations of it,
/// and the next round starts from the best of those; it ends after `rounds` rounds or when a
/// round no longer improves the cost by 0.1 %, or once the curves are within 0.01° RMS.
pub fn calibrate(
    s: &Scenario,
    target: &TargetCurves,
    restarts: usize,
    rounds: usize,
) -> Result<CalibrationReport, PhysicsError> {
    use rayon::prelude::*;
    let base = Mechanism::from_scenario(s);
    let mut best = to_params(&base).to_vec();
    let mut best_cost = f64::INFINITY;
    let mut evaluations = 0;
    let mut attempt_costs = Vec::new();
    for round in 0..rounds.max(1) {
        // Every start is drawn from its own stream, so the result does not depend on threads.
        let starts: Vec<Vec<f64>> = (0..=restarts)
            .map(|attempt| {
                let mut p0 = best.clone();
                if attempt > 0 {
                    let mut r = rng::stream(
                        s.seed,
                        "calibrate",
                        (round * (restarts + 1) + attempt) as u64,
                    );
                    // Wide perturbations first, narrower once a basin has been found.
                    let size = if round == 0 { 1.0 } else { 0.4 };
                    for v in p0.iter_mut() {
                        *v += size * r.random_range(-1.0..1.0);
                    }
                }
                p0
            })
            .collect();
        let results: Vec<(f64, Vec<f64>, usize)> = starts
            .par_iter()
            .map(|p0| {
                let problem = Problem::new(&base, target, p0);
                let (solved, _report) = LevenbergMarquardt::new()
                    .with_patience(200)
                    .with_stepbound(1.0)
                    .minimize(problem);
                let (cost, p) = solved.best.borrow().clone();
                (cost, p, solved.evaluations.get())
            })
            .collect();
        evaluations += results.iter().map(|r| r.2).sum::<usize>();
        attempt_costs.extend(results.iter().map(|r| r.0));
        // The lowest cost wins; ties go to the earliest start.
        let (cost, p) = results
            .into_iter()
            .enumerate()
            .min_by(|a, b| a.1.0.total_cmp(&b.1.0).then(a.0.cmp(&b.0)))
            .map(|(_, r)| (r.0, r.1))
            .ok_or_else(|| PhysicsError::Calibration("no attempt ran".into()))?;
        let improved = cost < best_cost * (1.0 - 1e-3);
        if cost < best_cost {
            best_cost = cost;
            best = p;
        }
        // Good enough: the curves are within 0.01° RMS of the target.
        let converged = best_cost <= 1e-4 * (3 * target.motor_deg.len()) as f64;
        if converged || (!improved && round > 0) {
            break;
        }
    }
    let fitted = from_params(&base, &best);
    let (rms_deg, max_deg) = curve_stats(&fitted, target)?;
    let mut scenario = s.clone();
    fitted.write_into(&mut scenario);
    Ok(CalibrationReport {
        scenario,
        rms_deg,
        max_deg,
        evaluations,
        attempt_costs,
    })
}

/// RMS and largest difference (degrees, per phalanx) between the curves calibration fits for a
/// scenario (see [`curves`]) and a target.
pub fn compare_to_target(
    s: &Scenario,
    target: &TargetCurves,
) -> Result<([f64; 3], [f64; 3]), PhysicsError> {
    curve_stats(&Mechanism::from_scenario(s), target)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_give_the_line_of_the_file_not_the_record() {
        let text = "motor_deg,proximal_deg,medial_deg,distal_deg\n0,1,2,3\n\n\n1,1,2,3\n2,1,x,3\n";
        let e = TargetCurves::from_csv(text, "t.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("t.csv") && e.contains("line 6, column `medial_deg`"),
            "{e}"
        );
        let text = "motor_deg,proximal_deg,medial_deg,distal_deg\n0,1,2,3\n\n1,1,2\n";
        let e = TargetCurves::from_csv(text, "t.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 4:"), "{e}");
        let text = "motor_deg,proximal_deg,medial_deg,distal_deg\n0,1,2,3\n\n0,1,2,3\n";
        let e = TargetCurves::from_csv(text, "t.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 4: motor_deg must increase"), "{e}");
    }
}
