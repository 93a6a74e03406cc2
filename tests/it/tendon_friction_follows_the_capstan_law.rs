//! A tendon that rubs (issue 21): the rapier finger with channel friction settles where the
//! capstan law puts it, reduces to today's finger without it, opens a hysteresis loop that
//! widens with the friction, and never settles outside the oracle's dead band.

use crate::common;

use digitus::Phalanx;
use digitus::instrument::inclinometer_run;
use digitus::physics::{
    Mechanism, RunConditions, TruthSweep, closing_sweep, dead_band_excess, simulate_sweep,
};
use digitus::scenario::{Scenario, Variation};

fn sweep(s: &Scenario) -> TruthSweep {
    let run = RunConditions::nominal(s.sweep.motor_angles_deg().len());
    simulate_sweep(s, &run).unwrap()
}

/// The ideal finger closing and reopening, without run-to-run variation.
fn loop_finger() -> Scenario {
    let mut s = common::ideal();
    s.variation = Variation::none();
    s.sweep.reopen = true;
    s
}

/// Only the distal joint is driven: the proximal and medial joints have no tendon arm and are
/// held on their lower stops by preloaded springs, so the tendon's tension is the same from the
/// pulley to the distal joint's wrap (no wrap elsewhere), and only that wrap rubs. No gravity,
/// no antagonist, no pin friction: the distal joint's equilibrium is one equation.
fn one_rubbing_joint(mu: f64) -> Scenario {
    let mut s = loop_finger();
    s.name = "one rubbing joint".into();
    s.physics.gravity_mm_per_s2 = [0.0; 3];
    s.antagonist.preload_n = 0.0;
    for p in Phalanx::ALL {
        let j = s.joints.get_mut(p);
        j.friction_nmm = 0.0;
        j.antagonist_moment_arm_mm = 0.0;
        if p != Phalanx::Distal {
            j.moment_arm_mm = 0.0;
            j.moment_arm_slope_mm_per_deg = 0.0;
            j.moment_arm_curvature_mm_per_deg2 = 0.0;
            j.spring_rest_deg = j.lower_limit_deg - 30.0;
        }
    }
    s.joints.distal.tendon_wrap_deg = 10.0;
    s.actuator.channel_friction = mu;
    s.actuator.tendon_stiffness_n_per_mm = 15.0;
    // Quasi-static: the law is for a tendon that slides one way into its pose. At the default
    // 180 °/s the numerical inertia makes the joint overshoot and swing back, and the wrap
    // sticks on the way back somewhere inside its band (the dead-band test covers that): 0.55°
    // from the law at 36°; the gap shrinks in proportion to the ramp (0.02° at 5 °/s).
    s.physics.ramp_deg_per_s = RAMP_DEG_PER_S;
    s.sweep.step_deg = 9.0;
    // Short of 126°, where the distal joint snaps onto its upper stop (its moment arm shrinks
    // with flexion); released from the stop it would spring off it (see below).
    s.sweep.stop_deg = 117.0;
    s
}

/// The shaft's ramp in the capstan test, °/s.
const RAMP_DEG_PER_S: f64 = 0.75;

/// The distal joint's net torque (N·mm, positive flexes) at angle `q_deg` and shaft angle
/// `motor_deg`, derived here: the tendon is four springs in series, segment k of compliance
/// ℓ_k/(k·ℓ) (ℓ_k: routing, then each phalanx), the first three at one tension T and the last
/// at ρ·T; their stretches add up to the tendon's, p + r_p·θ − x(q) with x(q) = ∫ r dq of the
/// distal arm r = a₀ + a₁u + a₂u², u = q − lower. The net torque is r(q)·ρ·T − k_s·(q − rest).
/// `sign` −1 for a tendon sliding towards the pulley (closing: ρ = e^(−μβ)), +1 away from it
/// (reopening), 0 for ρ = 1.
fn distal_torque_nmm(s: &Scenario, motor_deg: f64, sign: f64, q_deg: f64) -> f64 {
    let j = &s.joints.distal;
    let a = &s.actuator;
    let lengths = [
        a.routing_length_mm,
        s.phalanges.proximal.length_mm,
        s.phalanges.medial.length_mm,
        s.phalanges.distal.length_mm,
    ];
    let whole: f64 = lengths.iter().sum();
    let compliance = |k: usize| lengths[k] / (a.tendon_stiffness_n_per_mm * whole); // mm/N
    let u = q_deg - j.lower_limit_deg;
    let arm = j.moment_arm_mm
        + j.moment_arm_slope_mm_per_deg * u
        + j.moment_arm_curvature_mm_per_deg2 * u * u;
    let taken = (j.moment_arm_mm * u
        + j.moment_arm_slope_mm_per_deg * u * u / 2.0
        + j.moment_arm_curvature_mm_per_deg2 * u * u * u / 3.0)
        .to_radians();
    let stretch = a.pretension_mm + a.pulley_radius_mm * motor_deg.to_radians() - taken;
    let wrap = (j.tendon_wrap_deg + u).to_radians();
    let rho = (sign * a.channel_friction * wrap).exp();
    let t =
        (stretch / (compliance(0) + compliance(1) + compliance(2) + rho * compliance(3))).max(0.0);
    arm * rho * t - j.spring_stiffness_nmm_per_deg * (q_deg - j.spring_rest_deg)
}

/// The equilibrium the distal joint reaches from its last pose `from_deg` with its wrap sliding
/// (see [`distal_torque_nmm`] for the arguments); None if the wrap cannot be sliding there.
fn capstan_equilibrium_deg(s: &Scenario, motor_deg: f64, sign: f64, from_deg: f64) -> Option<f64> {
    let j = &s.joints.distal;
    let residual = |q_deg: f64| distal_torque_nmm(s, motor_deg, sign, q_deg);
    // The joint moves from `from_deg` the way its net torque turns it, to the first angle
    // where that torque vanishes (a moment arm that shrinks with flexion can give several).
    let (lower, upper) = (j.lower_limit_deg, j.upper_limit_deg);
    let up = residual(from_deg) > 0.0;
    if (sign < 0.0 && !up) || (sign > 0.0 && up) {
        // The law would turn the joint against the tendon's travel: the wrap is not sliding
        // yet, it sticks while its ratio crosses the band (just after a turn).
        return None;
    }
    let step = if up { 0.05 } else { -0.05 };
    let mut a = from_deg;
    loop {
        let b = (a + step).clamp(lower, upper);
        if b == a {
            return Some(a);
        }
        if (residual(b) > 0.0) != up {
            let (mut lo, mut hi) = if up { (a, b) } else { (b, a) };
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if residual(mid) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some(0.5 * (lo + hi));
        }
        a = b;
    }
}

#[test]
fn one_rubbing_joint_settles_where_the_capstan_ratio_puts_it() {
    let s = one_rubbing_joint(0.3);
    let truth = sweep(&s);
    let mut compared = 0;
    let mut released = 0;
    let mut turning = 0;
    let mut largest_effect: f64 = 0.0;
    let mut worst_angle: f64 = 0.0;
    for (k, pose) in truth.poses.iter().enumerate() {
        assert!(pose.settled, "pose {k} did not settle");
        let motor = pose.motor_commanded.to_degrees();
        let q = pose.joints[2].to_degrees();
        let j = &s.joints.distal;
        // Within a tenth of a degree: rapier's limit holds a joint a few hundredths inside.
        let on_stop = |q: f64| q < j.lower_limit_deg + 0.1 || q > j.upper_limit_deg - 0.1;
        if on_stop(q) || motor == 0.0 {
            continue;
        }
        // A joint released from a stop springs off it: the numerical inertia carries it past
        // its pose and the wrap sticks on the way back, inside its band (the dead-band test
        // covers that pose). The law holds where the joint slid into its pose from the last.
        if on_stop(truth.poses[k - 1].joints[2].to_degrees()) {
            released += 1;
            continue;
        }
        // The first pose of each direction after a turn is where the wrap has slid all the way.
        let sign = if truth.closing[k] { -1.0 } else { 1.0 };
        let from = truth.poses[k - 1].joints[2].to_degrees();
        let Some(predicted) = capstan_equilibrium_deg(&s, motor, sign, from) else {
            turning += 1;
            continue;
        };
        let frictionless = capstan_equilibrium_deg(&s, motor, 0.0, from).unwrap();
        assert!(
            (q - predicted).abs() < 0.01,
            "pose {k} (motor {motor}°, {}): settled {q:.4}°, capstan law {predicted:.4}° (ρ = 1: {frictionless:.4}°)",
            if truth.closing[k] {
                "closing"
            } else {
                "reopening"
            }
        );
        worst_angle = worst_angle.max((q - predicted).abs());
        largest_effect = largest_effect.max((predicted - frictionless).abs());
        compared += 1;
    }
    eprintln!(
        "capstan law: {compared} poses, largest angle difference {worst_angle:.4}°, friction's effect up to {largest_effect:.2}°"
    );
    assert!(compared >= 12, "only {compared} poses slid into place");
    assert!(released <= 2, "{released} poses released from a stop");
    // After the turn the wrap sticks until its ratio has crossed the band e^(±μβ): three 9° steps.
    assert!(turning <= 4, "{turning} poses with the wrap sticking");
    // The friction is visible: far more than the tolerance.
    assert!(largest_effect > 1.0, "capstan effect {largest_effect:.3}°");
}

#[test]
fn a_tendon_without_rubbing_is_todays_single_tension() {
    // μ = 0 with wraps given is today's tendon, bit for bit (one tension, no segments).
    let mut plain = loop_finger();
    plain.actuator.tendon_stiffness_n_per_mm = 15.0;
    let mut wrapped = plain.clone();
    for p in Phalanx::ALL {
        wrapped.joints.get_mut(p).tendon_wrap_deg = 20.0;
        wrapped.joints.get_mut(p).antagonist_wrap_deg = 20.0;
    }
    assert_eq!(sweep(&plain), sweep(&wrapped));
    // A vanishing coefficient on the actuator (its segments and their return mapping) settles
    // where the single tension does. Without pin friction: with it, the equilibria form a
    // band, and two runs of different numerics (the segments' stiffer numerical armature) may
    // stop at different places in it. The antagonist is left single: its segments need an
    // extensible line, which changes its stiffness.
    for p in Phalanx::ALL {
        plain.joints.get_mut(p).friction_nmm = 0.0;
        wrapped.joints.get_mut(p).friction_nmm = 0.0;
    }
    wrapped.actuator.channel_friction = 1e-9;
    let (a, b) = (sweep(&plain), sweep(&wrapped));
    let mut worst: f64 = 0.0;
    for (k, (x, y)) in a.poses.iter().zip(&b.poses).enumerate() {
        assert!(x.settled && y.settled, "pose {k} did not settle");
        for i in 0..3 {
            let d = (x.joints[i] - y.joints[i]).to_degrees().abs();
            worst = worst.max(d);
        }
    }
    eprintln!("μ = 1e-9 against μ = 0: largest difference {worst:.2e}°");
    assert!(worst < 0.01, "largest difference {worst:.4}°");
}

/// Sum over joints and interior shaft angles of |closing − reopening|, degrees.
fn loop_width_deg(t: &TruthSweep) -> f64 {
    let n = t.poses.len();
    let turn = t.closing.iter().rposition(|c| *c).unwrap();
    let mut width = 0.0;
    for k in 1..turn {
        let back = n - 1 - k;
        let (c, r) = (&t.poses[k], &t.poses[back]);
        assert!(
            (c.motor_commanded - r.motor_commanded).abs() < 1e-12,
            "pose {k} pairs with {back}"
        );
        for i in 0..3 {
            width += (c.joints[i] - r.joints[i]).to_degrees().abs();
        }
    }
    width
}

#[test]
fn the_hysteresis_loop_widens_monotonically_with_channel_friction() {
    let mut widths = Vec::new();
    for mu in [0.0, 0.05, 0.1, 0.2] {
        let mut s = loop_finger();
        s.actuator.tendon_stiffness_n_per_mm = 15.0;
        s.actuator.channel_friction = mu;
        for p in Phalanx::ALL {
            s.joints.get_mut(p).tendon_wrap_deg = 15.0;
        }
        widths.push((mu, loop_width_deg(&sweep(&s))));
    }
    eprintln!("loop widths (μ, Σ|closing − reopening|°): {widths:?}");
    for w in widths.windows(2) {
        assert!(
            w[1].1 > w[0].1 + 0.1,
            "the loop did not widen from μ = {} to {}: {widths:?}",
            w[0].0,
            w[1].0
        );
    }
}

/// A finger with every kind of friction on: both tendons rubbing, load-dependent pins, a
/// servo with backlash, an elastic tendon.
fn rubbing_finger() -> Scenario {
    let mut s = loop_finger();
    s.name = "rubbing".into();
    s.actuator.tendon_stiffness_n_per_mm = 15.0;
    s.actuator.channel_friction = 0.15;
    s.actuator.backlash_deg = 1.0;
    s.antagonist.channel_friction = 0.15;
    s.antagonist.line_stiffness_n_per_mm = 15.0;
    for p in Phalanx::ALL {
        let j = s.joints.get_mut(p);
        j.tendon_wrap_deg = 15.0;
        j.antagonist_wrap_deg = 10.0;
        let pin = &mut s.phalanges.get_mut(p).pin;
        pin.radius_mm = 1.5;
        pin.friction_coefficient = 0.2;
    }
    s
}

/// A joint's stiffness against its tendon and spring, N·m/rad: turns a torque excess into an
/// angle.
fn joint_stiffness(m: &Mechanism, j: usize, q: f64) -> f64 {
    m.tendon_stiffness * m.joints[j].moment_arm(q).powi(2) + m.joints[j].stiffness
}

/// Asserts that every pose of `truth`, settled on the mechanism `m`, lies inside the oracle's
/// dead band (within 0.01° of joint stiffness), and returns how many poses a 3° displacement of
/// every free joint takes outside it.
fn assert_inside_the_dead_band(m: &Mechanism, truth: &TruthSweep, what: &str) -> usize {
    let tolerance = 0.01f64.to_radians();
    let mut outside_when_moved = 0;
    for (k, pose) in truth.poses.iter().enumerate() {
        assert!(pose.settled, "{what}: pose {k} did not settle");
        let excess = dead_band_excess(m, pose.motor_actual, &pose.joints);
        for j in 0..3 {
            let angle = excess[j] / joint_stiffness(m, j, pose.joints[j]);
            assert!(
                angle < tolerance,
                "{what}: pose {k} (motor {:.0}°), joint {j}: {:.2e} N·m outside the dead band ({:.4}°)",
                pose.motor_commanded.to_degrees(),
                excess[j],
                angle.to_degrees()
            );
        }
        // The band is a band, not everything: the finger moved by 3° at every free joint
        // leaves it.
        let mut moved = pose.joints;
        for j in 0..3 {
            let joint = &m.joints[j];
            moved[j] = (moved[j] + 3f64.to_radians()).min(joint.upper);
        }
        let excess = dead_band_excess(m, pose.motor_actual, &moved);
        if (0..3).any(|j| excess[j] / joint_stiffness(m, j, moved[j]) > 10.0 * tolerance) {
            outside_when_moved += 1;
        }
    }
    outside_when_moved
}

#[test]
fn every_settled_pose_lies_inside_the_oracles_dead_band() {
    let s = rubbing_finger();
    let m = Mechanism::from_scenario(&s);
    let truth = sweep(&s);
    let outside_when_moved = assert_inside_the_dead_band(&m, &truth, "rubbing finger");
    assert!(
        outside_when_moved * 2 > truth.poses.len(),
        "a 3° displacement left only {outside_when_moved} of {} poses outside the band",
        truth.poses.len()
    );
}

#[test]
fn every_settled_pose_of_paper_toml_lies_inside_the_oracles_dead_band() {
    // paper.toml's own finger and its own runs, closing and reopening (paper_loop.toml), as
    // `run` draws them: each scanner's run with its pin and channel friction, pull-in errors and
    // encoder, and the inclinometer's runs with the sensor's mass and cable on its phalanx.
    let s = digitus::scenario::load_file(&common::root().join("scenarios/paper_loop.toml"))
        .expect("paper_loop.toml is valid");
    assert!(
        Mechanism::from_scenario(&s).friction.loads_pins(),
        "paper.toml is the rubbing finger"
    );
    let nominal = Mechanism::from_scenario(&s);
    let mut runs: Vec<(String, RunConditions)> = ["laser", "white_light"]
        .into_iter()
        .map(|name| (name.to_string(), RunConditions::draw(&s, s.seed, name)))
        .collect();
    runs.push((
        "nominal".into(),
        RunConditions::nominal(s.sweep.motor_angles_deg().len()),
    ));
    for p in Phalanx::ALL {
        let (run, _) = inclinometer_run(&s, s.seed, p);
        runs.push((format!("inclinometer/{}", p.name()), run));
    }
    let mut moved_out = 0;
    let mut poses = 0;
    for (name, run) in &runs {
        let truth = simulate_sweep(&s, run).unwrap();
        moved_out += assert_inside_the_dead_band(&run.apply(&nominal), &truth, name);
        poses += truth.poses.len();
    }
    assert!(
        moved_out * 2 > poses,
        "a 3° displacement left only {moved_out} of {poses} poses outside the band"
    );
}

#[test]
fn a_slowly_closing_finger_settles_on_the_oracles_closing_branch() {
    // Every kind of friction on, closing at a quasi-static ramp: rapier with its stick–slip
    // wraps against the oracle's branch with every wrap sliding the way closing draws its
    // tendon and every moving joint against its pin's friction (no time, no return mapping).
    let mut s = rubbing_finger();
    s.sweep.reopen = false;
    s.physics.ramp_deg_per_s = RAMP_DEG_PER_S;
    let truth = sweep(&s);
    let m = Mechanism::from_scenario(&s);
    let motors: Vec<f64> = truth.poses.iter().map(|p| p.motor_commanded).collect();
    let branch = closing_sweep(&m, &motors).unwrap();
    let mut worst: f64 = 0.0;
    for (k, (pose, q)) in truth.poses.iter().zip(&branch).enumerate() {
        assert!(pose.settled, "pose {k} did not settle");
        for j in 0..3 {
            let d = (pose.joints[j] - q[j]).to_degrees().abs();
            assert!(
                d < 0.05,
                "pose {k} (motor {:.0}°), joint {j}: rapier {:.4}°, closing branch {:.4}°",
                pose.motor_commanded.to_degrees(),
                pose.joints[j].to_degrees(),
                q[j].to_degrees()
            );
            worst = worst.max(d);
        }
    }
    eprintln!("closing branch against a slowly closing rapier finger: {worst:.4}°");
}
