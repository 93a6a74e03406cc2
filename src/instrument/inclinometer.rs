//! The inclinometer (§5): moved from phalanx to phalanx, one physical sweep per mounting, its
//! own mass and its cable's torque loading the phalanx it is on. Each mounting's run is also
//! simulated without them (the same run conditions): the finger the paper wanted to measure,
//! which the readings are scored against, so that the loading is an error of the inclinometer.

use rand_distr::{Distribution, Normal};

use crate::Phalanx;
use crate::physics::{RunConditions, TruthSweep, simulate_sweep};
use crate::rng;
use crate::scenario::{Accelerometer, Scenario, SensingAxes};

use super::error::InstrumentError;

/// One mounting's sweep and readings.
#[derive(Clone, Debug, PartialEq)]
pub struct InclinometerRun {
    pub mounting: Phalanx,
    /// The physical sweep with the sensor on the phalanx: what it read.
    pub sweep: TruthSweep,
    /// The same run without the sensor's mass and cable (truth, for scoring); the sweep itself
    /// when the sensor loads nothing.
    pub unloaded: TruthSweep,
    /// The cable's torque on the phalanx in this mounting, as drawn, N·mm (truth).
    pub cable_torque_nmm: f64,
    /// The inclination read at each pose, degrees; None where gravity has no component in the
    /// flexion plane.
    pub readings_deg: Vec<Option<f64>>,
    /// This mounting's bias and misalignment, degrees (truth).
    pub bias_deg: f64,
    pub misalignment_deg: f64,
    /// This mounting's accelerometer as drawn (truth); None without the accelerometer model.
    pub accelerometer: Option<AccelerometerUnit>,
}

/// One mounting's MEMS accelerometer: each axis's errors as drawn, in g. Axis x lies along
/// the phalanx, y at +90° from it in the flexion plane (towards "up" when the phalanx is
/// level), z along the pin axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelerometerUnit {
    pub axes: SensingAxes,
    /// Zero-g bias of x and y, plus the temperature drift at this mounting, g.
    pub bias_g: [f64; 2],
    /// Scale-factor error of x and y (a fraction: 1e-6 per ppm).
    pub scale: [f64; 2],
    /// Sensitivity of x to y and z, and of y to x and z (fractions).
    pub cross: [[f64; 2]; 2],
    /// 1σ noise of one reading of an axis, g.
    pub noise_g: f64,
    pub range_g: f64,
}

impl AccelerometerUnit {
    /// Draws one mounting's errors.
    pub fn mount(cfg: &Accelerometer, r: &mut impl rand::Rng) -> Self {
        let pair = |sd: f64, r: &mut dyn rand::RngCore| [normal(sd, r), normal(sd, r)];
        let bias = pair(cfg.bias_mg * 1e-3, r);
        let scale = pair(cfg.scale_ppm * 1e-6, r);
        let cx = pair(cfg.cross_axis_percent * 1e-2, r);
        let cy = pair(cfg.cross_axis_percent * 1e-2, r);
        let temperature = normal(cfg.temperature_spread_k, r);
        let drift = pair(cfg.drift_mg_per_k * 1e-3, r);
        AccelerometerUnit {
            axes: cfg.axes,
            bias_g: [
                bias[0] + drift[0] * temperature,
                bias[1] + drift[1] * temperature,
            ],
            scale,
            cross: [cx, cy],
            noise_g: cfg.noise_ug_per_sqrt_hz
                * 1e-6
                * (std::f64::consts::FRAC_PI_2 * cfg.bandwidth_hz).sqrt(),
            range_g: cfg.range_g,
        }
    }

    /// The inclination (radians, in (−π, π]) the sensor's software computes when the sensor
    /// is inclined by `theta` (radians) in a flexion plane that holds the fraction `in_plane`
    /// of gravity, `out_of_plane` along the pin axis, with `noise` (two standard-normal
    /// variates, one per axis). None where the axes read no direction (both zero).
    pub fn angle(&self, theta: f64, in_plane: f64, out_of_plane: f64, noise: [f64; 2]) -> f64 {
        let a = [in_plane * theta.sin(), in_plane * theta.cos()];
        let read = |i: usize| {
            let other = a[1 - i];
            let v = (1.0 + self.scale[i]) * a[i]
                + self.cross[i][0] * other
                + self.cross[i][1] * out_of_plane
                + self.bias_g[i]
                + self.noise_g * noise[i];
            v.clamp(-self.range_g, self.range_g)
        };
        match self.axes {
            // The software assumes the axis sees all of 1 g.
            SensingAxes::One | SensingAxes::None => read(0).clamp(-1.0, 1.0).asin(),
            SensingAxes::Two => read(0).atan2(read(1)),
        }
    }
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

fn normal(sd: f64, r: &mut (impl rand::Rng + ?Sized)) -> f64 {
    if sd > 0.0 {
        Normal::new(0.0, sd).unwrap().sample(r)
    } else {
        0.0
    }
}

impl InclinometerSensor {
    /// Mounts the sensor with the fixed offset `offset_deg`: draws this mounting's bias and
    /// misalignment.
    pub fn mount(
        cfg: &crate::scenario::Inclinometer,
        offset_deg: f64,
        r: &mut impl rand::Rng,
    ) -> Self {
        let bias_deg = normal(cfg.bias_deg, r);
        let misalignment_deg = normal(cfg.misalignment_deg, r);
        InclinometerSensor {
            bias_deg,
            misalignment_deg,
            offset_deg,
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

/// The physical run of the sweep with the inclinometer on `mounting`: the run's variation, the
/// sensor's mass on that phalanx and its cable's torque, and that torque (N·mm) as drawn.
pub fn inclinometer_run(s: &Scenario, seed: u64, mounting: Phalanx) -> (RunConditions, f64) {
    let cfg = &s.instruments.inclinometer;
    let name = format!("inclinometer/{}", mounting.name());
    let mut run = RunConditions::draw(s, seed, &name);
    let j = mounting.index();
    run.added_masses[j] = (
        cfg.mass_g * 1e-3,
        cfg.position * s.phalanges.get(mounting).length_mm * 1e-3,
    );
    // The cable's torque from a stream of its own, so that the other draws of the run do not
    // depend on whether it is modelled.
    let cable_torque_nmm = normal(
        cfg.cable_torque_nmm,
        &mut rng::stream(seed, &format!("instrument/{name}/cable"), 0),
    );
    run.added_torques[j] = cable_torque_nmm * 1e-3;
    (run, cable_torque_nmm)
}

/// One mounting's physical sweeps: with the sensor's mass and cable on the phalanx, and
/// without them (the same run conditions), and the cable's torque as drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct MountingSweeps {
    pub mounting: Phalanx,
    pub sweep: TruthSweep,
    /// The sweep itself when the sensor loads nothing.
    pub unloaded: TruthSweep,
    /// N·mm.
    pub cable_torque_nmm: f64,
}

/// Runs the sweeps of the inclinometer on `mounting` (its physics alone: the readings are
/// [`read_mounting`]'s).
pub fn mounting_sweeps(
    s: &Scenario,
    seed: u64,
    mounting: Phalanx,
) -> Result<MountingSweeps, InstrumentError> {
    let cfg = &s.instruments.inclinometer;
    let (mut run, cable_torque_nmm) = inclinometer_run(s, seed, mounting);
    let j = mounting.index();
    let sweep = simulate_sweep(s, &run)?;
    let unloaded = if cfg.mass_g > 0.0 || cable_torque_nmm != 0.0 {
        run.added_masses[j] = (0.0, 0.0);
        run.added_torques[j] = 0.0;
        simulate_sweep(s, &run)?
    } else {
        sweep.clone()
    };
    Ok(MountingSweeps {
        mounting,
        sweep,
        unloaded,
        cable_torque_nmm,
    })
}

/// Runs the sweep with the inclinometer on `mounting` and reads it at every pose.
pub fn read_inclinometer(
    s: &Scenario,
    seed: u64,
    mounting: Phalanx,
) -> Result<InclinometerRun, InstrumentError> {
    Ok(read_mounting(s, seed, mounting_sweeps(s, seed, mounting)?))
}

/// The readings of the inclinometer of `s` at every pose of `sweeps`, the mounting's sweeps
/// under `seed` (of `s`, or of a scenario that differs from it in the sensor alone).
pub fn read_mounting(s: &Scenario, seed: u64, sweeps: MountingSweeps) -> InclinometerRun {
    let cfg = &s.instruments.inclinometer;
    let MountingSweeps {
        mounting,
        sweep,
        unloaded,
        cable_torque_nmm,
    } = sweeps;
    let name = format!("inclinometer/{}", mounting.name());
    let j = mounting.index();
    let g = s.physics.gravity_mm_per_s2;
    let norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    let gravity = if norm > 0.0 {
        ((g[0] * g[0] + g[1] * g[1]).sqrt() / norm, -g[2] / norm)
    } else {
        (0.0, 0.0)
    };
    let mut mounted = Mounted::new(
        cfg,
        cfg.mounting_offset_deg[mounting],
        gravity,
        rng::stream(seed, &format!("instrument/{name}"), 0),
        rng::stream(seed, &format!("instrument/{name}/accelerometer"), 0),
    );
    let readings_deg = sweep
        .poses
        .iter()
        .map(|p| mounted.read(p.inclinations.map(|i| i[j].to_degrees())))
        .collect();
    let sensor = mounted.sensor;
    let (bias_deg, misalignment_deg) = (sensor.bias_deg, sensor.misalignment_deg);
    InclinometerRun {
        mounting,
        sweep,
        unloaded,
        cable_torque_nmm,
        readings_deg,
        bias_deg,
        misalignment_deg,
        accelerometer: mounted.unit,
    }
}

/// One mounting of the sensor as it is read: the angle-domain sensor and, when modelled, its
/// accelerometer, each with the stream of its per-reading noise, and the last reading (two
/// axes are followed along a sweep).
pub(crate) struct Mounted {
    pub sensor: InclinometerSensor,
    pub unit: Option<AccelerometerUnit>,
    /// The in-plane and out-of-plane (along the pin axis) fractions of gravity.
    gravity: (f64, f64),
    angle_rng: rand_chacha::ChaCha12Rng,
    axis_rng: rand_chacha::ChaCha12Rng,
    previous: Option<f64>,
}

impl Mounted {
    /// Mounts the sensor of `cfg` with offset `offset_deg`: its bias and misalignment drawn
    /// from `angle_rng`, its accelerometer's errors (when modelled) from `axis_rng`, which
    /// then carry each reading's noise.
    pub fn new(
        cfg: &crate::scenario::Inclinometer,
        offset_deg: f64,
        gravity: (f64, f64),
        mut angle_rng: rand_chacha::ChaCha12Rng,
        mut axis_rng: rand_chacha::ChaCha12Rng,
    ) -> Mounted {
        let sensor = InclinometerSensor::mount(cfg, offset_deg, &mut angle_rng);
        let unit = (cfg.accelerometer.axes != SensingAxes::None)
            .then(|| AccelerometerUnit::mount(&cfg.accelerometer, &mut axis_rng));
        Mounted {
            sensor,
            unit,
            gravity,
            angle_rng,
            axis_rng,
            previous: None,
        }
    }

    /// The reading of a true inclination (degrees; None where gravity has no component in
    /// the flexion plane, which reads nothing). Every call draws its noise, so the streams do
    /// not depend on gravity's direction.
    pub fn read(&mut self, inclination_deg: Option<f64>) -> Option<f64> {
        let noise = normal(self.sensor.noise_deg, &mut self.angle_rng);
        let axis_noise = match self.unit {
            Some(_) => [
                normal(1.0, &mut self.axis_rng),
                normal(1.0, &mut self.axis_rng),
            ],
            None => [0.0; 2],
        };
        let inclination = inclination_deg?;
        let Some(unit) = &self.unit else {
            return Some(self.sensor.reading(inclination, noise));
        };
        let theta = (inclination + self.sensor.misalignment_deg).to_radians();
        let (in_plane, out_of_plane) = self.gravity;
        let mut read = unit
            .angle(theta, in_plane, out_of_plane, axis_noise)
            .to_degrees();
        // Two axes read the full circle; the software follows the sweep, so a reading is
        // taken within half a turn of the one before (the first as atan2 gives it). One axis
        // cannot be followed.
        if unit.axes == SensingAxes::Two {
            let near = self.previous.unwrap_or(read);
            read += 360.0 * ((near - read) / 360.0).round();
            self.previous = Some(read);
        }
        // The misalignment is in the axes' reading already; the angle-domain terms (the
        // mounting's offset and bias, noise, resolution) are added as without the model.
        Some(
            self.sensor
                .reading(read - self.sensor.misalignment_deg, noise),
        )
    }
}
