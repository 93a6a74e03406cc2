//! The inclinometer (§5): moved from phalanx to phalanx, one physical sweep per mounting, its
//! own mass loading the phalanx it is on. Each mounting's run is also simulated without the
//! sensor's mass (the same run conditions): the finger the paper wanted to measure, which the
//! readings are scored against, so that the loading is an error of the inclinometer.

use rand_distr::{Distribution, Normal};

use crate::Phalanx;
use crate::physics::{RunConditions, TruthSweep, simulate_sweep};
use crate::rng;
use crate::scenario::Scenario;

use super::error::InstrumentError;

/// One mounting's sweep and readings.
#[derive(Clone, Debug, PartialEq)]
pub struct InclinometerRun {
    pub mounting: Phalanx,
    /// The physical sweep with the sensor on the phalanx: what it read.
    pub sweep: TruthSweep,
    /// The same run without the sensor's mass (truth, for scoring); the sweep itself when the
    /// sensor weighs nothing.
    pub unloaded: TruthSweep,
    /// The inclination read at each pose, degrees; None where gravity has no component in the
    /// flexion plane.
    pub readings_deg: Vec<Option<f64>>,
    /// This mounting's bias and misalignment, degrees (truth).
    pub bias_deg: f64,
    pub misalignment_deg: f64,
}

/// One mounting of the sensor: its zero bias and its misalignment on the phalanx, degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InclinometerSensor {
    pub bias_deg: f64,
    pub misalignment_deg: f64,
    /// The mounting's fixed offset (`mounting_offset_deg`), degrees.
    pub offset_deg: f64,
    noise_deg: f64,
    resolution_deg: f64,
}

fn normal(sd: f64, r: &mut impl rand::Rng) -> f64 {
    if sd > 0.0 {
        Normal::new(0.0, sd).unwrap().sample(r)
    } else {
        0.0
    }
}

impl InclinometerSensor {
    /// Mounts the sensor on `mounting`: draws this mounting's bias and misalignment.
    pub fn mount(
        cfg: &crate::scenario::Inclinometer,
        mounting: Phalanx,
        r: &mut impl rand::Rng,
    ) -> Self {
        let bias_deg = normal(cfg.bias_deg, r);
        let misalignment_deg = normal(cfg.misalignment_deg, r);
        InclinometerSensor {
            bias_deg,
            misalignment_deg,
            offset_deg: cfg.mounting_offset_deg[mounting],
            noise_deg: cfg.noise_deg,
            resolution_deg: cfg.resolution_deg,
        }
    }

    /// One reading of a true inclination (degrees): misalignment (an in-plane rotation of the
    /// sensor on the phalanx), bias, the mounting's offset and noise, rounded to the
    /// resolution.
    pub fn read(&self, true_deg: f64, r: &mut impl rand::Rng) -> f64 {
        let noise = normal(self.noise_deg, r);
        self.reading(true_deg, noise)
    }

    fn reading(&self, true_deg: f64, noise_deg: f64) -> f64 {
        let v = true_deg + self.misalignment_deg + self.bias_deg + self.offset_deg + noise_deg;
        if self.resolution_deg > 0.0 {
            (v / self.resolution_deg).round() * self.resolution_deg
        } else {
            v
        }
    }
}

/// Runs the sweep with the inclinometer on `mounting` and reads it at every pose.
pub fn read_inclinometer(
    s: &Scenario,
    seed: u64,
    mounting: Phalanx,
) -> Result<InclinometerRun, InstrumentError> {
    let cfg = &s.instruments.inclinometer;
    let name = format!("inclinometer/{}", mounting.name());
    let mut run = RunConditions::draw(s, seed, &name);
    let j = mounting.index();
    run.added_masses[j] = (
        cfg.mass_g * 1e-3,
        cfg.position * s.phalanges.get(mounting).length_mm * 1e-3,
    );
    let sweep = simulate_sweep(s, &run)?;
    let unloaded = if cfg.mass_g > 0.0 {
        run.added_masses[j] = (0.0, 0.0);
        simulate_sweep(s, &run)?
    } else {
        sweep.clone()
    };
    let mut r = rng::stream(seed, &format!("instrument/{name}"), 0);
    let sensor = InclinometerSensor::mount(cfg, mounting, &mut r);
    let readings_deg = sweep
        .poses
        .iter()
        .map(|p| {
            // Draw every pose's noise, so the stream does not depend on gravity's direction.
            let noise = normal(sensor.noise_deg, &mut r);
            p.inclinations
                .map(|inc| sensor.reading(inc[j].to_degrees(), noise))
        })
        .collect();
    let (bias_deg, misalignment_deg) = (sensor.bias_deg, sensor.misalignment_deg);
    Ok(InclinometerRun {
        mounting,
        sweep,
        unloaded,
        readings_deg,
        bias_deg,
        misalignment_deg,
    })
}
