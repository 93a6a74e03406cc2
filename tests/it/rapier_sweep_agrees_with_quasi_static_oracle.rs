//! With friction and run-to-run variation off, the rapier sweep must settle where the
//! independent quasi-static oracle puts the finger: within 0.1° at every pose.

use crate::common;

use digitus::Phalanx;
use digitus::physics::{Mechanism, RunConditions, oracle_sweep, simulate_sweep};
use digitus::scenario::{Scenario, Variation};

fn friction_free(mut s: Scenario) -> Scenario {
    for p in Phalanx::ALL {
        s.joints.get_mut(p).friction_nmm = 0.0;
    }
    s.variation = Variation::none();
    s
}

fn check(s: &Scenario) -> f64 {
    let angles = s.sweep.motor_angles_deg();
    let run = RunConditions::nominal(angles.len());
    let sweep = simulate_sweep(s, &run).unwrap();
    let motors: Vec<f64> = angles.iter().map(|d| d.to_radians()).collect();
    let oracle = oracle_sweep(&Mechanism::from_scenario(s), &motors).unwrap();
    let mut worst: f64 = 0.0;
    for (k, (pose, q)) in sweep.poses.iter().zip(&oracle).enumerate() {
        assert!(pose.settled, "{}: pose {k} did not settle", s.name);
        for i in 0..3 {
            let d = (pose.joints[i] - q[i]).to_degrees().abs();
            assert!(
                d < 0.1,
                "{}: pose {k} (motor {:.0}°), joint {i}: rapier {:.4}°, oracle {:.4}°",
                s.name,
                angles[k],
                pose.joints[i].to_degrees(),
                q[i].to_degrees()
            );
            worst = worst.max(d);
        }
    }
    worst
}

#[test]
fn friction_free_finger() {
    let worst = check(&friction_free(common::ideal()));
    eprintln!("ideal: largest rapier–oracle difference {worst:.2e}°");
}

#[test]
fn heavy_finger_with_gravity_along_the_finger_and_a_reopening_sweep() {
    let mut s = friction_free(common::ideal());
    s.name = "heavy".into();
    s.physics.gravity_mm_per_s2 = [-6000.0, -7000.0, 2000.0];
    s.phalanges.proximal.mass_g = 10.0;
    s.phalanges.medial.mass_g = 10.0;
    s.phalanges.distal.mass_g = 10.0;
    s.sweep.step_deg = 15.0;
    s.sweep.reopen = true;
    check(&s);
}

#[test]
fn stiff_springs_constant_arms_no_gravity_hitting_upper_limits() {
    let mut s = friction_free(common::ideal());
    s.name = "stiff".into();
    s.physics.gravity_mm_per_s2 = [0.0, 0.0, 0.0];
    for (p, (k, arm)) in Phalanx::ALL
        .into_iter()
        .zip([(0.6, 6.0), (0.9, 4.5), (1.2, 3.5)])
    {
        let j = s.joints.get_mut(p);
        j.spring_stiffness_nmm_per_deg = k;
        j.spring_rest_deg = j.lower_limit_deg - 20.0;
        j.moment_arm_mm = arm;
        j.moment_arm_slope_mm_per_deg = 0.0;
        j.moment_arm_curvature_mm_per_deg2 = 0.0;
        j.upper_limit_deg = j.lower_limit_deg + 50.0;
    }
    s.actuator.pretension_mm = 0.0;
    s.sweep.stop_deg = 240.0;
    check(&s);
}

/// An inclinometer's cable: a torque τ on the medial phalanx alone. The settled finger moves
/// by what the linearised statics predict, derived here: δq = H⁻¹·(τ on every joint proximal
/// of the medial phalanx), H the finger's joint-space stiffness by central differences of its
/// net torques at the unloaded equilibrium, over the joints that are off their stops; and it
/// settles where the oracle, given the same torque, puts it.
#[test]
fn a_cable_torque_on_one_phalanx_moves_the_finger_as_its_stiffness_predicts() {
    let s = friction_free(common::ideal());
    let angles = s.sweep.motor_angles_deg();
    let n = angles.len();
    let tau = 0.5e-3; // N·m: 0.5 N·mm
    let free_run = RunConditions::nominal(n);
    let mut loaded_run = RunConditions::nominal(n);
    loaded_run.added_torques[Phalanx::Medial.index()] = tau;
    let free = simulate_sweep(&s, &free_run).unwrap();
    let loaded = simulate_sweep(&s, &loaded_run).unwrap();
    let m = Mechanism::from_scenario(&s);
    let mut m_loaded = m.clone();
    m_loaded.external_torques[Phalanx::Medial.index()] = tau;
    let motors: Vec<f64> = angles.iter().map(|d| d.to_radians()).collect();
    let oracle = oracle_sweep(&m_loaded, &motors).unwrap();
    // The generalized torque of a torque on the medial phalanx: it turns joints 0 and 1.
    let load = [tau, tau, 0.0];
    let mut checked = 0;
    let mut largest_shift = 0.0f64;
    for k in 0..n {
        let (q0, q1) = (free.poses[k].joints, loaded.poses[k].joints);
        for i in 0..3 {
            let d = (q1[i] - oracle[k][i]).to_degrees().abs();
            assert!(
                d < 0.1,
                "pose {k}, joint {i}: rapier {q1:?} against oracle {:?}",
                oracle[k]
            );
        }
        let on_stop = |q: &[f64; 3], i: usize| {
            let j = &m.joints[i];
            (q[i] - j.lower).abs() < 1e-4 || (q[i] - j.upper).abs() < 1e-4
        };
        let idx: Vec<usize> = (0..3)
            .filter(|&i| !on_stop(&q0, i) && !on_stop(&q1, i))
            .collect();
        // A joint that left or reached a stop is not the linear regime; nor is a pose that
        // rests on its stops alone.
        if (0..3).any(|i| on_stop(&q0, i) != on_stop(&q1, i)) || idx.is_empty() {
            continue;
        }
        // H = −∂τ/∂q over the free joints, by central differences.
        let h = 1e-6;
        let mut stiff = [[0.0; 3]; 3];
        for (b, &jb) in idx.iter().enumerate() {
            let (mut qp, mut qm) = (q0, q0);
            qp[jb] += h;
            qm[jb] -= h;
            let (tp, tm) = (m.net_torques(motors[k], &qp), m.net_torques(motors[k], &qm));
            for (a, &ja) in idx.iter().enumerate() {
                stiff[a][b] = -(tp[ja] - tm[ja]) / (2.0 * h);
            }
        }
        // Solve stiff · δ = load over the free joints (Gaussian elimination, at most 3 × 3).
        let r = idx.len();
        let mut a: Vec<Vec<f64>> = (0..r)
            .map(|i| {
                let mut row = stiff[i][..r].to_vec();
                row.push(load[idx[i]]);
                row
            })
            .collect();
        for c in 0..r {
            let p = (c..r)
                .max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))
                .unwrap();
            a.swap(c, p);
            for rr in 0..r {
                if rr != c {
                    let f = a[rr][c] / a[c][c];
                    for cc in c..=r {
                        a[rr][cc] -= f * a[c][cc];
                    }
                }
            }
        }
        for (i, &j) in idx.iter().enumerate() {
            let predicted = (a[i][r] / a[i][i]).to_degrees();
            let measured = (q1[j] - q0[j]).to_degrees();
            assert!(
                (measured - predicted).abs() < 0.01 + 0.05 * predicted.abs(),
                "pose {k} (motor {:.0}°), joint {j}: moved {measured:.4}°, the stiffness predicts {predicted:.4}°",
                angles[k]
            );
            largest_shift = largest_shift.max(measured.abs());
        }
        checked += 1;
    }
    eprintln!("cable torque: {checked} poses checked, largest shift {largest_shift:.3}°");
    assert!(checked >= 5, "only {checked} poses in the linear regime");
    assert!(
        largest_shift > 0.1,
        "the torque moved no joint by more than {largest_shift}°"
    );
}
