//! The quasi-static oracle: the friction-free equilibrium of the finger found by minimising its
//! potential energy inside the joint limits (a projected Newton method with an active set).
//! It shares the force law with the rapier model ([`Mechanism`]) and nothing else: no rapier,
//! no time stepping, no friction.

use super::error::PhysicsError;
use super::mechanism::Mechanism;

/// Torque tolerance of the equilibrium, N·m (the finger's torques are of order 1e-2 N·m).
const TORQUE_TOL: f64 = 1e-12;
const MAX_ITER: usize = 100;

/// The equilibrium joint angles (rad) at shaft rotation `motor` (rad), starting from `start`.
pub fn equilibrium(m: &Mechanism, motor: f64, start: [f64; 3]) -> Result<[f64; 3], PhysicsError> {
    let lo: [f64; 3] = std::array::from_fn(|i| m.joints[i].lower);
    let hi: [f64; 3] = std::array::from_fn(|i| m.joints[i].upper);
    let project = |q: [f64; 3]| -> [f64; 3] { std::array::from_fn(|i| q[i].clamp(lo[i], hi[i])) };
    let mut q = project(start);
    for _ in 0..MAX_ITER {
        // Gradient of the potential is minus the net torque.
        let tau = m.net_torques(motor, &q);
        let g: [f64; 3] = tau.map(|t| -t);
        let free: [bool; 3] = std::array::from_fn(|i| {
            let at_lo = q[i] <= lo[i] && g[i] > 0.0;
            let at_hi = q[i] >= hi[i] && g[i] < 0.0;
            !(at_lo || at_hi)
        });
        let gnorm = (0..3)
            .filter(|&i| free[i])
            .map(|i| g[i].abs())
            .fold(0.0, f64::max);
        if gnorm < TORQUE_TOL {
            return Ok(q);
        }
        let h = hessian(m, motor, &q);
        let idx: Vec<usize> = (0..3).filter(|&i| free[i]).collect();
        let mut d;
        let mut lambda = 0.0;
        let scale = idx.iter().map(|&i| h[i][i].abs()).fold(1e-12, f64::max);
        loop {
            if let Some(sol) = solve_sym(&h, &g, &idx, lambda) {
                d = sol;
                let descent: f64 = idx.iter().map(|&i| d[i] * g[i]).sum();
                if descent < 0.0 {
                    break;
                }
            }
            lambda = if lambda == 0.0 {
                1e-6 * scale
            } else {
                lambda * 10.0
            };
            if lambda > 1e12 * scale {
                return Err(PhysicsError::OracleDiverged {
                    motor_deg: motor.to_degrees(),
                    reason: "no descent direction".into(),
                });
            }
        }
        // Backtracking line search on the projected path.
        let v0 = m.potential(motor, &q);
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..60 {
            let trial = project(std::array::from_fn(|i| q[i] + alpha * d[i]));
            let decrease: f64 = (0..3).map(|i| g[i] * (trial[i] - q[i])).sum();
            let v = m.potential(motor, &trial);
            if v <= v0 + 1e-4 * decrease || (v - v0).abs() <= 1e-15 * v0.abs().max(1e-12) {
                accepted = trial != q || gnorm < 1e3 * TORQUE_TOL;
                q = trial;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            // The energy is flat to round-off here: accept if torques are tiny in relative terms.
            let tmax = tau.iter().map(|t| t.abs()).fold(0.0, f64::max);
            if gnorm <= 1e-9 * tmax.max(1e-3) {
                return Ok(q);
            }
            return Err(PhysicsError::OracleDiverged {
                motor_deg: motor.to_degrees(),
                reason: format!("line search stalled with residual torque {gnorm:.3e} N·m"),
            });
        }
    }
    Err(PhysicsError::OracleDiverged {
        motor_deg: motor.to_degrees(),
        reason: format!("no convergence in {MAX_ITER} iterations"),
    })
}

/// Hessian of the potential by central differences of the analytic torques, N·m/rad.
fn hessian(m: &Mechanism, motor: f64, q: &[f64; 3]) -> [[f64; 3]; 3] {
    let mut h = [[0.0; 3]; 3];
    for j in 0..3 {
        let step = 1e-7;
        let mut a = *q;
        let mut b = *q;
        a[j] += step;
        b[j] -= step;
        let ta = m.net_torques(motor, &a);
        let tb = m.net_torques(motor, &b);
        for i in 0..3 {
            h[i][j] = -(ta[i] - tb[i]) / (2.0 * step);
        }
    }
    h
}

/// The stiffness of the softest motion the finger can make at an equilibrium `q`: the least
/// eigenvalue of the potential's Hessian over the joints not resting on a stop, N·m/rad
/// (infinite when every joint is on a stop). Near zero, the pose is nearly neutral: the
/// smallest disturbance moves it far.
pub fn softest_stiffness(m: &Mechanism, motor: f64, q: &[f64; 3]) -> f64 {
    let free: Vec<usize> = (0..3)
        .filter(|&i| q[i] > m.joints[i].lower + 1e-9 && q[i] < m.joints[i].upper - 1e-9)
        .collect();
    if free.is_empty() {
        return f64::INFINITY;
    }
    let h = hessian(m, motor, q);
    let n = free.len();
    let block = nalgebra::DMatrix::from_fn(n, n, |r, c| {
        0.5 * (h[free[r]][free[c]] + h[free[c]][free[r]])
    });
    block.symmetric_eigenvalues().min()
}

/// Solves (H + λI) d = −g on the free indices; None if the system is not positive definite.
fn solve_sym(h: &[[f64; 3]; 3], g: &[f64; 3], idx: &[usize], lambda: f64) -> Option<[f64; 3]> {
    let n = idx.len();
    let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
    let mut b = nalgebra::DVector::<f64>::zeros(n);
    for (r, &i) in idx.iter().enumerate() {
        for (c, &j) in idx.iter().enumerate() {
            a[(r, c)] = 0.5 * (h[i][j] + h[j][i]);
        }
        a[(r, r)] += lambda;
        b[r] = -g[i];
    }
    let chol = a.cholesky()?;
    let x = chol.solve(&b);
    let mut d = [0.0; 3];
    for (r, &i) in idx.iter().enumerate() {
        d[i] = x[r];
    }
    Some(d)
}

/// Friction-free equilibria along a sweep of motor angles (rad), each solve warm-started from
/// the previous pose, the first from the joints' lower limits.
pub fn oracle_sweep(m: &Mechanism, motors: &[f64]) -> Result<Vec<[f64; 3]>, PhysicsError> {
    let mut q: [f64; 3] = std::array::from_fn(|i| m.joints[i].lower);
    let mut out = Vec::with_capacity(motors.len());
    for &motor in motors {
        q = equilibrium(m, motor, q)?;
        out.push(q);
    }
    Ok(out)
}
