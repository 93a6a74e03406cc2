//! The quasi-static oracle: the friction-free equilibrium of the finger found by minimising its
//! potential energy inside the joint limits (a projected Newton method with an active set).
//! It shares the force law with the rapier model ([`Mechanism`]) and nothing else: no rapier,
//! no time stepping, no friction.
//!
//! With friction the quasi-static equilibria at one shaft angle are a set, not a point (a dead
//! band): [`dead_band_excess`] says by how much a pose misses it, ranging over every tension
//! the rubbing tendons' wraps allow and every place of the pulley in its backlash, with the
//! stick–slip history left out (the rapier model's return mapping is not used here).

use super::error::PhysicsError;
use super::mechanism::Mechanism;
use super::sweep::STOP_BAND;
use super::tendon::{self, Tendon};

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

/// The least torque, N·m per joint, by which pose `q` at servo angle `motor` (rad) misses being a
/// quasi-static equilibrium of the finger with its friction: the excess of each joint's net
/// torque over its pin's friction (for a joint on a stop, only a torque that would lift it off
/// counts), at the tension distribution, among all the rubbing tendons' wraps allow (each ratio
/// within e^(±μβ)), and the pulley place, within the backlash, that make it least (the sum of
/// squares, by compass search from the middle and from both extremes). Zero on every joint: `q`
/// lies inside the dead band. The pins' friction is evaluated at the tensions tried.
pub fn dead_band_excess(m: &Mechanism, motor: f64, q: &[f64; 3]) -> [f64; 3] {
    let rubbing = Rubbing::of(m);
    let half = 0.5 * m.friction.backlash;
    let excess = |x: &[f64; 7]| -> [f64; 3] {
        let fractions = [x[0], x[1], x[2], x[3], x[4], x[5]];
        let (torque, friction) = torques_at(m, &rubbing, q, motor + x[6] * half, &fractions);
        std::array::from_fn(|j| {
            let tau = torque[j];
            let joint = &m.joints[j];
            if q[j] <= joint.lower + STOP_BAND {
                (tau - friction[j]).max(0.0)
            } else if q[j] >= joint.upper - STOP_BAND {
                (-tau - friction[j]).max(0.0)
            } else {
                (tau.abs() - friction[j]).max(0.0)
            }
        })
    };
    let cost = |x: &[f64; 7]| excess(x).iter().map(|e| e * e).sum::<f64>();
    // Only the dimensions that exist: a tendon without rubbing, a pulley without backlash.
    let free: Vec<usize> = (0..7)
        .filter(|&i| match i {
            0..=2 => rubbing.actuator.is_some(),
            3..=5 => rubbing.antagonist.is_some(),
            _ => half > 0.0,
        })
        .collect();
    let mut best = [0.0; 7];
    let mut best_cost = cost(&best);
    for start in [0.0, -1.0, 1.0] {
        let mut x = [0.0; 7];
        for &i in &free {
            x[i] = start;
        }
        let mut c = cost(&x);
        let mut step = 0.5;
        while c > 0.0 && step > 1e-9 {
            let mut improved = false;
            for &i in &free {
                for dir in [-1.0, 1.0] {
                    let mut y = x;
                    y[i] = (y[i] + dir * step).clamp(-1.0, 1.0);
                    let cy = cost(&y);
                    if cy < c {
                        x = y;
                        c = cy;
                        improved = true;
                    }
                }
            }
            if !improved {
                step *= 0.5;
            }
        }
        if c < best_cost {
            best = x;
            best_cost = c;
        }
        if best_cost == 0.0 {
            break;
        }
    }
    excess(&best)
}

/// Largest shaft step of [`closing_sweep`] between two solves, rad (one degree, the grid of
/// calibration's targets: each solve starts next to its answer).
const CLOSING_STEP: f64 = std::f64::consts::PI / 180.0;

/// The quasi-static closing branch of a finger with friction: the shaft turned up through
/// `motors` (rad, ascending) in steps of at most a degree, the finger following as a
/// massless one would. At each step every joint whose net torque exceeds its pin's friction
/// moves the way the excess turns it until the two balance (or it meets a stop); the others
/// stay where they were. Every rubbing wrap slides the way closing draws its tendon (the
/// actuator towards the pulley, the antagonist towards the tip): an assumption of this branch,
/// right while the joints flex, and the pulley lags the servo by half the backlash (the
/// actuator's pull wins). The joints start
/// on their lower stops. Without any of issue 21's friction this is not the friction-free
/// [`oracle_sweep`]: the pins' constant friction still holds.
pub fn closing_sweep(m: &Mechanism, motors: &[f64]) -> Result<Vec<[f64; 3]>, PhysicsError> {
    let rubbing = Rubbing::of(m);
    let mut q: [f64; 3] = std::array::from_fn(|i| m.joints[i].lower);
    let mut out = Vec::with_capacity(motors.len());
    let mut shaft = motors.first().copied().unwrap_or(0.0);
    q = friction_step(m, &rubbing, shaft, q)?;
    for &motor in motors {
        let steps = ((motor - shaft).abs() / CLOSING_STEP).ceil().max(1.0) as usize;
        let from = shaft;
        for k in 1..=steps {
            shaft = from + (motor - from) * k as f64 / steps as f64;
            q = friction_step(m, &rubbing, shaft, q)?;
        }
        out.push(q);
    }
    Ok(out)
}

/// The tendons of a finger that rub, built once for the many evaluations at one shaft angle.
struct Rubbing {
    actuator: Option<Tendon>,
    antagonist: Option<Tendon>,
}

impl Rubbing {
    fn of(m: &Mechanism) -> Rubbing {
        Rubbing {
            actuator: Tendon::actuator(m),
            antagonist: Tendon::antagonist(m),
        }
    }
}

/// The net torque on each joint (N·m, friction left out) and each pin's friction at those
/// tensions, with the pulley at `pulley` and each rubbing wrap at the ratio e^(f·μβ), f from
/// `fractions` (the actuator's three wraps, then the antagonist's).
fn torques_at(
    m: &Mechanism,
    rubbing: &Rubbing,
    q: &[f64; 3],
    pulley: f64,
    fractions: &[f64; 6],
) -> ([f64; 3], [f64; 3]) {
    let crossing = |t: &Option<Tendon>, drive: f64, take_up: [f64; 3], f: [f64; 3], single| match t
    {
        Some(t) => {
            let s = t.tensions_at_ratios(drive, &take_up, q, &f);
            [s[1], s[2], s[3]]
        }
        None => [single; 3],
    };
    let act = crossing(
        &rubbing.actuator,
        tendon::actuator_drive(m, pulley),
        tendon::actuator_take_up(m, q),
        [fractions[0], fractions[1], fractions[2]],
        m.actuator_tension(pulley, q),
    );
    let ant = crossing(
        &rubbing.antagonist,
        tendon::antagonist_drive(m, pulley),
        tendon::antagonist_take_up(m, q),
        [fractions[3], fractions[4], fractions[5]],
        m.antagonist_tension(pulley, q),
    );
    let tendons = tendon::joint_torques(m, q, &act, &ant);
    let springs = m.spring_torques(q);
    let gravity = m.gravity_torques(q);
    let external = m.external_joint_torques();
    let tau = std::array::from_fn(|j| tendons[j] + springs[j] + gravity[j] + external[j]);
    (
        tau,
        m.pin_friction(q, std::array::from_fn(|j| act[j] + ant[j])),
    )
}

/// The net torque on each joint with every rubbing wrap at its closing ratio and the pulley
/// half a backlash behind the servo, and each pin's friction, N·m. Closing, the actuator slides
/// towards the pulley (its tension falls towards the tip, e^(−μβ)) and the antagonist, drawn by
/// the flexing joints, towards the tip (its tension rises there, e^(+μβ)).
fn closing_torques(
    m: &Mechanism,
    rubbing: &Rubbing,
    motor: f64,
    q: &[f64; 3],
) -> ([f64; 3], [f64; 3]) {
    let pulley = motor - 0.5 * m.friction.backlash;
    torques_at(m, rubbing, q, pulley, &[-1.0, -1.0, -1.0, 1.0, 1.0, 1.0])
}

/// Torque tolerance of a closing-branch step, N·m (the friction's torques are of order 1e-3).
const FRICTION_TOL: f64 = 1e-10;

/// One quasi-static step from `from`: the joints whose torque exceeds their friction move until
/// it no longer does (Newton on those joints, the others held), never past a stop nor back past
/// `from` (a joint that would is held where it is, and the rest solved again).
fn friction_step(
    m: &Mechanism,
    rubbing: &Rubbing,
    motor: f64,
    from: [f64; 3],
) -> Result<[f64; 3], PhysicsError> {
    let lo: [f64; 3] = std::array::from_fn(|i| m.joints[i].lower);
    let hi: [f64; 3] = std::array::from_fn(|i| m.joints[i].upper);
    // The excess of each moving joint's torque over the friction opposing its way (+1 closes,
    // −1 opens, 0 held).
    let excess = |q: &[f64; 3], way: &[f64; 3]| -> [f64; 3] {
        let (tau, f) = closing_torques(m, rubbing, motor, q);
        std::array::from_fn(|j| {
            if way[j] == 0.0 {
                0.0
            } else {
                tau[j] - way[j] * f[j]
            }
        })
    };
    // A joint moves where its torque beats its friction and it is free to go that way.
    let starts = |q: &[f64; 3]| -> [f64; 3] {
        let (tau, f) = closing_torques(m, rubbing, motor, q);
        std::array::from_fn(|j| {
            if tau[j] > f[j] + FRICTION_TOL && q[j] < hi[j] {
                1.0
            } else if tau[j] < -f[j] - FRICTION_TOL && q[j] > lo[j] {
                -1.0
            } else {
                0.0
            }
        })
    };
    // Where a joint of way `w` may go: not past its stop, not back past where it started.
    let bound = |i: usize, w: f64, x: f64| {
        if w > 0.0 {
            x.clamp(from[i], hi[i])
        } else {
            x.clamp(lo[i], from[i])
        }
    };
    let mut q = from;
    let mut way = starts(&q);
    if way.iter().all(|w| *w == 0.0) {
        return Ok(q);
    }
    for _ in 0..8 {
        for _ in 0..MAX_ITER {
            let e = excess(&q, &way);
            let idx: Vec<usize> = (0..3).filter(|&j| way[j] != 0.0).collect();
            let norm = idx.iter().map(|&i| e[i].abs()).fold(0.0, f64::max);
            if norm < FRICTION_TOL {
                break;
            }
            let n = idx.len();
            let mut jac = nalgebra::DMatrix::<f64>::zeros(n, n);
            for (c, &j) in idx.iter().enumerate() {
                let h = 1e-7;
                let (mut a, mut b) = (q, q);
                a[j] += h;
                b[j] -= h;
                let (ea, eb) = (excess(&a, &way), excess(&b, &way));
                for (r, &i) in idx.iter().enumerate() {
                    jac[(r, c)] = (ea[i] - eb[i]) / (2.0 * h);
                }
            }
            let rhs = nalgebra::DVector::from_iterator(n, idx.iter().map(|&i| -e[i]));
            let Some(step) = jac.lu().solve(&rhs) else {
                break;
            };
            let mut alpha = 1.0;
            let mut moved = false;
            for _ in 0..40 {
                let mut trial = q;
                for (r, &i) in idx.iter().enumerate() {
                    trial[i] = bound(i, way[i], q[i] + alpha * step[r]);
                }
                let et = excess(&trial, &way);
                let nt = idx.iter().map(|&i| et[i].abs()).fold(0.0, f64::max);
                if nt < norm {
                    moved = trial != q;
                    q = trial;
                    break;
                }
                alpha *= 0.5;
            }
            if !moved {
                break;
            }
        }
        // Balanced, on a stop or held at `from`: the step is done once no joint's torque beats
        // its friction in a direction it is free to move.
        way = starts(&q);
        if way.iter().all(|w| *w == 0.0) {
            return Ok(q);
        }
    }
    Err(PhysicsError::OracleDiverged {
        motor_deg: motor.to_degrees(),
        reason: "the closing branch did not balance the joints' friction".into(),
    })
}
