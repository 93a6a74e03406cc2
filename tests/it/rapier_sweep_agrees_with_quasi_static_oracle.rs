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
fn paper_finger() {
    let worst = check(&friction_free(common::paper()));
    eprintln!("paper: largest rapier–oracle difference {worst:.2e}°");
}

#[test]
fn heavy_finger_with_gravity_along_the_finger_and_a_reopening_sweep() {
    let mut s = friction_free(common::paper());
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
    let mut s = friction_free(common::paper());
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
