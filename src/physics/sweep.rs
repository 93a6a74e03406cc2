//! The quasi-static sweep: ramp the motor shaft from pose to pose, then hold it until the
//! finger stops moving, and record the settled state.

use crate::scenario::Scenario;

use super::error::PhysicsError;
use super::mechanism::Mechanism;
use super::run::RunConditions;
use super::truth::{TruthPose, TruthSweep};
use super::world::FingerWorld;

/// A joint within this angle of a stop counts as resting on it (rad; 0.001°).
pub(crate) const STOP_BAND: f64 = 1e-3 * std::f64::consts::PI / 180.0;

/// Simulates one acquisition run of the scenario's sweep under `run`'s conditions.
pub fn simulate_sweep(s: &Scenario, run: &RunConditions) -> Result<TruthSweep, PhysicsError> {
    let nominal = Mechanism::from_scenario(s);
    let mech = run.apply(&nominal);
    let dt = s.physics.timestep_ms * 1e-3;
    let mut fw = FingerWorld::new(&mech, dt)?;
    let settings = &s.physics;
    let ramp_rate = settings.ramp_deg_per_s.to_radians();
    let tol = settings.settle_speed_deg_per_s.to_radians();

    let commanded: Vec<f64> = s
        .sweep
        .motor_angles_deg()
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let mut poses = Vec::with_capacity(commanded.len());
    let mut closing = Vec::with_capacity(commanded.len());
    let mut motor = commanded.first().copied().unwrap_or(0.0)
        + run.motor_errors.first().copied().unwrap_or(0.0);
    // Settle at the first pose without a ramp, from the open finger.
    let mut previous_target = motor;
    for (k, &target_nominal) in commanded.iter().enumerate() {
        let target = target_nominal + run.motor_errors.get(k).copied().unwrap_or(0.0);
        closing.push(k == 0 || target_nominal >= commanded[k - 1]);
        // Ramp at the configured rate.
        let distance = target - previous_target;
        let ramp_steps = (distance.abs() / (ramp_rate * dt)).ceil() as u32;
        for i in 1..=ramp_steps {
            motor = previous_target + distance * i as f64 / ramp_steps as f64;
            fw.step(motor);
        }
        motor = target;
        previous_target = target;
        // Hold until, over the last `settle_steps` steps, every joint has moved slower than the
        // tolerance on average and never faster than ten times it. The average is taken as
        // displacement over the window: a joint resting on its stop keeps dithering by ~1e-2 °/s
        // around a position fixed to 1e-6° (the limit constraint's solver cycle), which the
        // instantaneous speed alone would never let pass; the peak speed of the joints that are
        // off their stops keeps a slow oscillation that happens to return near its start from
        // passing.
        let window = settings.settle_steps as usize;
        let mut history: std::collections::VecDeque<([f64; 3], [f64; 3])> =
            std::collections::VecDeque::with_capacity(window + 1);
        let mut steps = 0u32;
        let mut settled = false;
        while steps < settings.max_settle_steps {
            fw.step(motor);
            steps += 1;
            history.push_back((fw.joint_angles(), fw.joint_speeds()));
            if history.len() > window {
                let (old, new) = (history[0].0, history[window].0);
                let span = window as f64 * dt;
                let slow = (0..3).all(|i| ((new[i] - old[i]) / span).abs() < tol);
                let on_stop: [bool; 3] = std::array::from_fn(|i| {
                    let j = &mech.joints[i];
                    (new[i] - j.lower).abs() < STOP_BAND || (new[i] - j.upper).abs() < STOP_BAND
                });
                let calm = history
                    .iter()
                    .all(|h| (0..3).all(|i| on_stop[i] || h.1[i].abs() < 10.0 * tol));
                if slow && calm {
                    settled = true;
                    break;
                }
                history.pop_front();
            }
        }
        let q = fw.joint_angles();
        // Validation keeps every parameter physical, but a combination of them can still make
        // the integration blow up: that is an error of the run, never a NaN truth.
        if q.iter().any(|x| !x.is_finite()) {
            return Err(PhysicsError::Diverged {
                motor_deg: target_nominal.to_degrees(),
            });
        }
        let [act, ant] = fw.tendons().crossing(&mech, &q);
        let [tension, antagonist_tension] = fw.tendons().at_pulley(&mech, &q);
        poses.push(TruthPose {
            motor_commanded: target_nominal,
            motor_actual: motor,
            joints: q,
            inclinations: inclinations(&mech.gravity, &q),
            links: mech.seated_links(fw.link_poses(), std::array::from_fn(|j| act[j] + ant[j])),
            tension,
            antagonist_tension,
            settle_steps: steps,
            settled,
        });
    }
    Ok(TruthSweep { poses, closing })
}

/// Absolute inclination of each phalanx above the horizontal, in the flexion plane: the angle
/// an inclinometer on the phalanx reads. None if gravity is perpendicular to the flexion plane.
pub(crate) fn inclinations(gravity: &[f64; 3], q: &[f64; 3]) -> Option<[f64; 3]> {
    let (gx, gy) = (gravity[0], gravity[1]);
    let g = (gx * gx + gy * gy).sqrt();
    if g == 0.0 || g < 1e-9 * gravity[2].abs() {
        return None;
    }
    // Horizontal direction h = ẑ × ĝ and up = −ĝ, both in the flexion plane.
    let (ux, uy) = (-gx / g, -gy / g);
    let (hx, hy) = (uy, -ux);
    // Measured from h, without wrapping: the distal phalanx passes the vertical as it closes.
    let h_angle = hy.atan2(hx);
    Some(Mechanism::absolute_angles(q).map(|a| a - h_angle))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inclination_of_an_open_finger_under_default_gravity_is_its_absolute_angle() {
        let q = [0.2, 0.3, 0.1];
        let inc = inclinations(&[0.0, -9.81, 0.0], &q).unwrap();
        for (a, b) in inc.iter().zip([0.2, 0.5, 0.6]) {
            assert!((a - b).abs() < 1e-12);
        }
        assert!(inclinations(&[0.0, 0.0, -9.81], &q).is_none());
    }
}
