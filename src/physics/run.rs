//! Run-to-run variation: what makes two acquisition runs of the same finger differ.

use rand::Rng;
use rand_distr::{Distribution, Normal};

use crate::rng;
use crate::scenario::Scenario;

use super::mechanism::Mechanism;

/// The conditions of one physical sweep, drawn once per run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunConditions {
    /// Multiplier of each hinge's nominal friction (its constant part and its coefficient).
    pub friction_scale: [f64; 3],
    /// Multiplier of each tendon's capstan coefficient in its channels: `[actuator,
    /// antagonist]`.
    pub channel_friction_scale: [f64; 2],
    /// Tendon length offset (positive = slack), m.
    pub tendon_slack: f64,
    /// Shaft positioning error of each pose, rad (servo error plus encoder quantisation).
    pub motor_errors: Vec<f64>,
    /// Extra point mass on each phalanx (an inclinometer, say), kg, and its distance from the
    /// phalanx's proximal hinge along the axis, m.
    pub added_masses: [(f64, f64); 3],
    /// Extra torque on each phalanx from outside the finger (an instrument's cable), about
    /// the pin axis (positive flexes), N·m.
    pub added_torques: [f64; 3],
}

impl RunConditions {
    /// The nominal finger: no variation, no extra mass.
    pub fn nominal(n_poses: usize) -> Self {
        RunConditions {
            friction_scale: [1.0; 3],
            channel_friction_scale: [1.0; 2],
            tendon_slack: 0.0,
            motor_errors: vec![0.0; n_poses],
            added_masses: [(0.0, 0.0); 3],
            added_torques: [0.0; 3],
        }
    }

    /// Draws the conditions of the run named `run` (for example `laser`) from the scenario's
    /// variation, on the stream keyed by the seed and that name alone.
    pub fn draw(s: &Scenario, seed: u64, run: &str) -> Self {
        let v = &s.variation;
        let n = s.sweep.motor_angles_deg().len();
        let mut r = rng::stream(seed, &format!("physics/{run}"), 0);
        let friction_scale = std::array::from_fn(|_| log_normal(&mut r, v.friction_spread));
        let tendon_slack = if v.tendon_slack_mm > 0.0 {
            Normal::new(0.0, v.tendon_slack_mm * 1e-3)
                .unwrap()
                .sample(&mut r)
        } else {
            0.0
        };
        let res = if v.encoder_pulses_per_rev > 0 {
            std::f64::consts::TAU / v.encoder_pulses_per_rev as f64
        } else {
            0.0
        };
        let servo = Normal::new(0.0, v.servo_error_deg.to_radians()).unwrap();
        let motor_errors = (0..n)
            .map(|_| {
                let quant = if res > 0.0 {
                    r.random_range(-0.5..0.5) * res
                } else {
                    0.0
                };
                let e = if v.servo_error_deg > 0.0 {
                    servo.sample(&mut r)
                } else {
                    0.0
                };
                quant + e
            })
            .collect();
        // Drawn last, so that a scenario without this spread keeps every other draw.
        let channel_friction_scale =
            std::array::from_fn(|_| log_normal(&mut r, v.channel_friction_spread));
        RunConditions {
            friction_scale,
            channel_friction_scale,
            tendon_slack,
            motor_errors,
            added_masses: [(0.0, 0.0); 3],
            added_torques: [0.0; 3],
        }
    }

    /// The mechanism of this run.
    pub fn apply(&self, m: &Mechanism) -> Mechanism {
        let mut out = m.clone();
        for i in 0..3 {
            out.joints[i].friction *= self.friction_scale[i];
            out.friction.pin_mu[i] *= self.friction_scale[i];
            let (extra, at) = self.added_masses[i];
            if extra > 0.0 {
                let total = out.masses[i] + extra;
                out.com[i] = (out.masses[i] * out.com[i] + extra * at) / total;
                out.masses[i] = total;
            }
            out.external_torques[i] += self.added_torques[i];
        }
        out.friction.actuator_mu *= self.channel_friction_scale[0];
        out.friction.antagonist_mu *= self.channel_friction_scale[1];
        out.pretension -= self.tendon_slack;
        out
    }
}

/// A log-normal multiplier with unit median and relative spread `spread` (1 without a draw
/// when the spread is nil).
fn log_normal(r: &mut impl Rng, spread: f64) -> f64 {
    if spread > 0.0 {
        let z: f64 = Normal::new(0.0, spread.ln_1p()).unwrap().sample(r);
        z.exp()
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Scenario, Variation};

    fn finger(spread: f64) -> Scenario {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ideal.toml");
        let mut s = crate::scenario::load_file(&path).unwrap();
        s.variation = Variation {
            servo_error_deg: 1.0,
            friction_spread: 0.3,
            channel_friction_spread: spread,
            ..Variation::default()
        };
        s.actuator.channel_friction = 0.1;
        s.antagonist.channel_friction = 0.2;
        s
    }

    #[test]
    fn the_channel_spread_scales_each_tendon_and_leaves_every_other_draw_alone() {
        let off = RunConditions::draw(&finger(0.0), 7, "laser");
        assert_eq!(off.channel_friction_scale, [1.0; 2]);
        let on = RunConditions::draw(&finger(0.3), 7, "laser");
        assert_eq!(on.friction_scale, off.friction_scale);
        assert_eq!(on.motor_errors, off.motor_errors);
        let [a, n] = on.channel_friction_scale;
        assert!(a != 1.0 && n != 1.0 && a != n, "{a} {n}");
        let m = on.apply(&Mechanism::from_scenario(&finger(0.3)));
        assert!((m.friction.actuator_mu - 0.1 * a).abs() < 1e-15);
        assert!((m.friction.antagonist_mu - 0.2 * n).abs() < 1e-15);
        // Log-normal with unit median and relative spread 0.3: over many runs, the logarithm's
        // standard deviation is ln 1.3 (within 5 %), its mean near 0.
        let logs: Vec<f64> = (0..2000)
            .map(|k| RunConditions::draw(&finger(0.3), k, "laser").channel_friction_scale[0].ln())
            .collect();
        let mean = logs.iter().sum::<f64>() / logs.len() as f64;
        let sd =
            (logs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (logs.len() - 1) as f64).sqrt();
        assert!(mean.abs() < 0.03, "{mean}");
        assert!((sd / 1.3f64.ln() - 1.0).abs() < 0.05, "{sd}");
    }
}
