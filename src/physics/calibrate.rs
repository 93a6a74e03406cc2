//! Calibration: fit the tendon and spring parameters so that the friction-free equilibrium
//! curves match target curves (for `paper.toml`, the Table 1 logistic fits sampled every 1°).
//!
//! The fit is Levenberg–Marquardt (the `levenberg-marquardt` crate) over the oracle's curves,
//! with a forward-difference Jacobian, from the scenario's values and a few deterministic
//! restarts around them. Geometry, masses, limits, pulley radius, tendon stiffness and the
//! antagonist moment arms stay as the scenario gives them.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use rand::Rng;

use crate::rng;
use crate::scenario::Scenario;

use super::error::PhysicsError;
use super::mechanism::Mechanism;
use super::oracle::oracle_sweep;

/// Joint-angle curves against motor rotation, in degrees.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetCurves {
    pub motor_deg: Vec<f64>,
    pub joints_deg: Vec<[f64; 3]>,
}

impl TargetCurves {
    /// Reads `motor_deg,proximal_deg,medial_deg,distal_deg` (a header row, then numbers).
    pub fn from_csv(text: &str, file: &str) -> Result<TargetCurves, PhysicsError> {
        let err = |message: String| PhysicsError::Target { file: file.to_string(), message };
        let mut rdr = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(text.as_bytes());
        let headers = rdr.headers().map_err(|e| err(e.to_string()))?.clone();
        let expected = ["motor_deg", "proximal_deg", "medial_deg", "distal_deg"];
        let cols: Vec<usize> = expected
            .iter()
            .map(|name| {
                headers
                    .iter()
                    .position(|h| h == *name)
                    .ok_or_else(|| err(format!("line 1: expected a column `{name}` (columns: {})", expected.join(","))))
            })
            .collect::<Result<_, _>>()?;
        let mut motor_deg = Vec::new();
        let mut joints_deg = Vec::new();
        for (row, rec) in rdr.records().enumerate() {
            let line = row + 2;
            let rec = rec.map_err(|e| err(format!("line {line}: {e}")))?;
            let mut v = [0.0; 4];
            for (k, &c) in cols.iter().enumerate() {
                let cell = rec.get(c).unwrap_or("");
                v[k] = cell
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| err(format!("line {line}, column `{}`: expected a number, found `{cell}`", expected[k])))?;
            }
            if let Some(&last) = motor_deg.last()
                && v[0] <= last
            {
                return Err(err(format!("line {line}: motor_deg must increase, found {} after {last}", v[0])));
            }
            motor_deg.push(v[0]);
            joints_deg.push([v[1], v[2], v[3]]);
        }
        if motor_deg.len() < 4 {
            return Err(err(format!("expected at least 4 rows, found {}", motor_deg.len())));
        }
        Ok(TargetCurves { motor_deg, joints_deg })
    }

    /// Samples a function of the motor angle every `step_deg` from `start` to `stop`.
    pub fn sample(start: f64, stop: f64, step_deg: f64, f: impl Fn(f64) -> [f64; 3]) -> TargetCurves {
        let n = ((stop - start) / step_deg + 1e-9).floor() as usize;
        let motor_deg: Vec<f64> = (0..=n).map(|i| start + i as f64 * step_deg).collect();
        let joints_deg = motor_deg.iter().map(|&t| f(t)).collect();
        TargetCurves { motor_deg, joints_deg }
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
}

const N_PARAMS: usize = 19;
/// Smallest moment arm calibration may give a joint anywhere in its range, m.
const MIN_ARM: f64 = 0.5e-3;

/// Maps the unconstrained parameter vector to a mechanism and back. Logarithms keep arms,
/// stiffnesses and the antagonist's values positive; the scales make the parameters of
/// similar size for the Jacobian.
fn to_params(m: &Mechanism) -> [f64; N_PARAMS] {
    let mut p = [0.0; N_PARAMS];
    for i in 0..3 {
        let j = &m.joints[i];
        p[5 * i] = j.arm[0].ln();
        p[5 * i + 1] = j.arm[1] * 1e2;
        p[5 * i + 2] = j.arm[2] * 1e2;
        p[5 * i + 3] = j.stiffness.ln();
        p[5 * i + 4] = j.rest;
    }
    p[15] = m.pretension * 1e3;
    p[16] = m.antagonist_stiffness.ln();
    p[17] = (m.antagonist_preload + 1e-6).ln();
    p[18] = (m.antagonist_pulley_radius + 1e-6).ln();
    p
}

fn from_params(base: &Mechanism, p: &[f64]) -> Mechanism {
    let mut m = base.clone();
    for i in 0..3 {
        let j = &mut m.joints[i];
        j.arm = [p[5 * i].exp(), p[5 * i + 1] * 1e-2, p[5 * i + 2] * 1e-2];
        j.stiffness = p[5 * i + 3].exp();
        j.rest = p[5 * i + 4];
    }
    m.pretension = p[15] * 1e-3;
    m.antagonist_stiffness = p[16].exp();
    m.antagonist_preload = (p[17].exp() - 1e-6).max(0.0);
    m.antagonist_pulley_radius = (p[18].exp() - 1e-6).max(0.0);
    m
}

/// Curve residuals (model − target, degrees) followed by moment-arm positivity penalties.
fn residuals(m: &Mechanism, target: &TargetCurves) -> Vec<f64> {
    let motors: Vec<f64> = target.motor_deg.iter().map(|d| d.to_radians()).collect();
    let mut out = Vec::with_capacity(3 * motors.len() + 33);
    match oracle_sweep(m, &motors) {
        Ok(q) => {
            for (qk, tk) in q.iter().zip(&target.joints_deg) {
                for i in 0..3 {
                    out.push(qk[i].to_degrees() - tk[i]);
                }
            }
        }
        Err(_) => out.extend(std::iter::repeat_n(1e3, 3 * motors.len())),
    }
    for j in &m.joints {
        for k in 0..=10 {
            let q = j.lower + (j.upper - j.lower) * k as f64 / 10.0;
            out.push(1e4 * (MIN_ARM - j.moment_arm(q)).max(0.0));
        }
    }
    out
}

struct Problem<'a> {
    base: &'a Mechanism,
    target: &'a TargetCurves,
    p: DVector<f64>,
    evaluations: std::cell::Cell<usize>,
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
        self.evaluations.set(self.evaluations.get() + 1);
        let m = from_params(self.base, self.p.as_slice());
        Some(DVector::from_vec(residuals(&m, self.target)))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let r0 = self.residuals()?;
        let mut jac = DMatrix::zeros(r0.len(), self.p.len());
        for k in 0..self.p.len() {
            let h = 1e-6 * self.p[k].abs().max(1.0);
            let mut p = self.p.clone();
            p[k] += h;
            let m = from_params(self.base, p.as_slice());
            self.evaluations.set(self.evaluations.get() + 1);
            let r = DVector::from_vec(residuals(&m, self.target));
            jac.set_column(k, &((r - &r0) / h));
        }
        Some(jac)
    }
}

fn curve_stats(m: &Mechanism, target: &TargetCurves) -> Result<([f64; 3], [f64; 3]), PhysicsError> {
    let motors: Vec<f64> = target.motor_deg.iter().map(|d| d.to_radians()).collect();
    let q = oracle_sweep(m, &motors)?;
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

/// Fits the scenario's tendon and spring parameters to `target`. Friction and run-to-run
/// variation play no part: the fit is to the friction-free equilibrium.
pub fn calibrate(s: &Scenario, target: &TargetCurves, restarts: usize) -> Result<CalibrationReport, PhysicsError> {
    let base = Mechanism::from_scenario(s);
    let start = to_params(&base);
    let mut best: Option<(f64, Vec<f64>)> = None;
    let mut evaluations = 0;
    let mut r = rng::stream(s.seed, "calibrate", 0);
    for attempt in 0..=restarts {
        let mut p0 = start;
        if attempt > 0 {
            for (k, v) in p0.iter_mut().enumerate() {
                // Perturb the scaled parameters by up to ±30 % of their typical size.
                let size = if k == 15 { 1.0 } else { 0.3 };
                *v += size * r.random_range(-1.0..1.0);
            }
        }
        let problem = Problem {
            base: &base,
            target,
            p: DVector::from_row_slice(&p0),
            evaluations: std::cell::Cell::new(0),
        };
        let (solved, _report) = LevenbergMarquardt::new().with_patience(200).minimize(problem);
        evaluations += solved.evaluations.get();
        let m = from_params(&base, solved.p.as_slice());
        let cost: f64 = residuals(&m, target).iter().map(|x| x * x).sum();
        if best.as_ref().is_none_or(|(c, _)| cost < *c) {
            best = Some((cost, solved.p.as_slice().to_vec()));
        }
    }
    let (_, p) = best.ok_or_else(|| PhysicsError::Calibration("no attempt ran".into()))?;
    let fitted = from_params(&base, &p);
    let (rms_deg, max_deg) = curve_stats(&fitted, target)?;
    let mut scenario = s.clone();
    fitted.write_into(&mut scenario);
    Ok(CalibrationReport { scenario, rms_deg, max_deg, evaluations })
}

/// RMS and largest difference (degrees, per phalanx) between a scenario's friction-free curves
/// and a target.
pub fn compare_to_target(s: &Scenario, target: &TargetCurves) -> Result<([f64; 3], [f64; 3]), PhysicsError> {
    curve_stats(&Mechanism::from_scenario(s), target)
}
