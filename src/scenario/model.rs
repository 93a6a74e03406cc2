//! The serde model of a scenario file. Field names carry their units; defaults are documented
//! beside each field, with their source or the assumption behind them.

use serde::{Deserialize, Serialize};

/// The motor sweep: shaft rotations at which the finger is held and measured.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// First motor shaft rotation. Paper §3.1: 0°.
    #[serde(default = "Sweep::default_start")]
    pub start_deg: f64,
    /// Last motor shaft rotation (included). Paper §3.1: 180°.
    #[serde(default = "Sweep::default_stop")]
    pub stop_deg: f64,
    /// Step between poses. Paper §3.1: 18°, giving 11 poses.
    #[serde(default = "Sweep::default_step")]
    pub step_deg: f64,
    /// Also sweep back open after closing, recording the same angles in reverse.
    #[serde(default)]
    pub reopen: bool,
}

impl Sweep {
    fn default_start() -> f64 {
        0.0
    }
    fn default_stop() -> f64 {
        180.0
    }
    fn default_step() -> f64 {
        18.0
    }

    /// The commanded motor angles, in sweep order (closing, then reopening if asked).
    pub fn motor_angles_deg(&self) -> Vec<f64> {
        let n = ((self.stop_deg - self.start_deg) / self.step_deg + 1e-9).floor() as usize;
        let mut closing: Vec<f64> = (0..=n)
            .map(|i| self.start_deg + i as f64 * self.step_deg)
            .collect();
        if self.reopen {
            let back: Vec<f64> = closing.iter().rev().skip(1).copied().collect();
            closing.extend(back);
        }
        closing
    }
}

impl Default for Sweep {
    fn default() -> Self {
        Sweep {
            start_deg: Self::default_start(),
            stop_deg: Self::default_stop(),
            step_deg: Self::default_step(),
            reopen: false,
        }
    }
}

/// One phalanx as a cylinder: its nominal geometry is all the reconstruction may know.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PhalanxGeometry {
    /// Hinge-to-hinge distance (for the distal phalanx: hinge to fingertip), paper §6 eq. 11.
    pub length_mm: f64,
    /// Cylinder radius.
    pub radius_mm: f64,
    /// Mass. Paper §1: each phalanx weighs 5–10 g.
    pub mass_g: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Phalanges {
    pub proximal: PhalanxGeometry,
    pub medial: PhalanxGeometry,
    pub distal: PhalanxGeometry,
}

impl Phalanges {
    pub fn get(&self, p: super::Phalanx) -> &PhalanxGeometry {
        match p {
            super::Phalanx::Proximal => &self.proximal,
            super::Phalanx::Medial => &self.medial,
            super::Phalanx::Distal => &self.distal,
        }
    }
}

/// The fixed base (the palm side of the proximal hinge): a cylinder along −x from the hinge.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Base {
    pub length_mm: f64,
    pub radius_mm: f64,
}

/// One hinge pin: limits, its compliance (a torsion spring), Coulomb friction, and the moment
/// arms of the two tendons that cross it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Joint {
    /// Hard stop on extension. Paper Table 1: the medial and distal joints rest near 14°.
    pub lower_limit_deg: f64,
    /// Hard stop on flexion.
    pub upper_limit_deg: f64,
    /// Torsional stiffness of the hinge (its compliance and return spring).
    pub spring_stiffness_nmm_per_deg: f64,
    /// Angle at which the hinge spring is relaxed; below the lower limit it preloads the joint
    /// against its stop, which is what makes the joints close in sequence.
    pub spring_rest_deg: f64,
    /// Coulomb (dry) friction torque of the pin.
    #[serde(default)]
    pub friction_nmm: f64,
    /// Actuator-tendon moment arm at the lower limit.
    pub moment_arm_mm: f64,
    /// Change of the actuator moment arm per degree of flexion (tendon guides and pulleys make
    /// the arm vary with the joint angle).
    #[serde(default)]
    pub moment_arm_slope_mm_per_deg: f64,
    /// Second-order term of the moment arm, per degree squared.
    #[serde(default)]
    pub moment_arm_curvature_mm_per_deg2: f64,
    /// Antagonist-tendon moment arm (constant), on the extensor side.
    pub antagonist_moment_arm_mm: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Joints {
    pub proximal: Joint,
    pub medial: Joint,
    pub distal: Joint,
}

impl Joints {
    pub fn get(&self, p: super::Phalanx) -> &Joint {
        match p {
            super::Phalanx::Proximal => &self.proximal,
            super::Phalanx::Medial => &self.medial,
            super::Phalanx::Distal => &self.distal,
        }
    }
    pub fn get_mut(&mut self, p: super::Phalanx) -> &mut Joint {
        match p {
            super::Phalanx::Proximal => &mut self.proximal,
            super::Phalanx::Medial => &mut self.medial,
            super::Phalanx::Distal => &mut self.distal,
        }
    }
}

/// The motor and the actuator (flexor) tendon.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Actuator {
    /// Motor pulley radius: tendon displacement = radius × shaft rotation (paper §3.1).
    pub pulley_radius_mm: f64,
    /// Axial stiffness of the tendon; large, since the paper calls it inextensible.
    pub tendon_stiffness_n_per_mm: f64,
    /// Tendon stretch at zero shaft rotation with every joint on its lower stop (a pretension
    /// when positive, slack when negative).
    #[serde(default)]
    pub pretension_mm: f64,
}

/// The antagonist (extensor) tendon and the elastic element in series with it (paper §2).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Antagonist {
    /// Radius at which the motor pays the antagonist out as it winds the actuator in.
    pub pulley_radius_mm: f64,
    /// Stiffness of the elastic element.
    pub stiffness_n_per_mm: f64,
    /// Tension of the elastic element with the finger open at zero shaft rotation.
    pub preload_n: f64,
}

/// Numerical settings of the rapier sweep. They change how fast the finger settles, not where.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSettings {
    /// Gravity in the base frame (x along the open finger, flexion in the xy-plane about +z).
    /// Default: in the flexion plane, opposing flexion, as on a rig posed level for the
    /// inclinometer (paper §5). The paper does not say which way the rig faced: an assumption.
    #[serde(default = "PhysicsSettings::default_gravity")]
    pub gravity_mm_per_s2: [f64; 3],
    /// Integration step.
    #[serde(default = "PhysicsSettings::default_timestep")]
    pub timestep_ms: f64,
    /// Speed at which the motor shaft is ramped between poses.
    #[serde(default = "PhysicsSettings::default_ramp")]
    pub ramp_deg_per_s: f64,
    /// A pose has settled when every joint has turned slower than this, on average ...
    #[serde(default = "PhysicsSettings::default_settle_speed")]
    pub settle_speed_deg_per_s: f64,
    /// ... over this many consecutive steps.
    #[serde(default = "PhysicsSettings::default_settle_steps")]
    pub settle_steps: u32,
    /// Give up on a pose (reported as not settled) after this many steps.
    #[serde(default = "PhysicsSettings::default_max_steps")]
    pub max_settle_steps: u32,
}

impl PhysicsSettings {
    fn default_gravity() -> [f64; 3] {
        [0.0, -9810.0, 0.0]
    }
    fn default_timestep() -> f64 {
        2.0
    }
    fn default_ramp() -> f64 {
        180.0
    }
    fn default_settle_speed() -> f64 {
        0.02
    }
    fn default_settle_steps() -> u32 {
        100
    }
    fn default_max_steps() -> u32 {
        20_000
    }
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        PhysicsSettings {
            gravity_mm_per_s2: Self::default_gravity(),
            timestep_ms: Self::default_timestep(),
            ramp_deg_per_s: Self::default_ramp(),
            settle_speed_deg_per_s: Self::default_settle_speed(),
            settle_steps: Self::default_settle_steps(),
            max_settle_steps: Self::default_max_steps(),
        }
    }
}

/// Run-to-run variation: the real finger never returns to the same pose twice (paper §5, the
/// 5.5° medial peak of Fig. 11). Each acquisition run draws these afresh from its own stream.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Variation {
    /// Relative standard deviation of each hinge's friction torque, per run (log-normal).
    #[serde(default)]
    pub friction_spread: f64,
    /// Standard deviation of the servo's shaft positioning error, drawn per pose.
    #[serde(default)]
    pub servo_error_deg: f64,
    /// Encoder resolution that the servo loop closes on. Paper §3.1: 10 000 pulses per
    /// revolution. Zero disables quantisation.
    #[serde(default = "Variation::default_encoder")]
    pub encoder_pulses_per_rev: u32,
    /// Standard deviation of the tendon's length offset (slack) per run.
    #[serde(default)]
    pub tendon_slack_mm: f64,
}

impl Variation {
    fn default_encoder() -> u32 {
        10_000
    }

    /// No variation at all: every run is the nominal finger.
    pub fn none() -> Self {
        Variation {
            friction_spread: 0.0,
            servo_error_deg: 0.0,
            encoder_pulses_per_rev: 0,
            tendon_slack_mm: 0.0,
        }
    }
}

impl Default for Variation {
    fn default() -> Self {
        Variation {
            encoder_pulses_per_rev: Self::default_encoder(),
            ..Variation::none()
        }
    }
}

/// A whole scenario file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name; the default output folder is `out/<name>/`.
    pub name: String,
    /// Master seed: every random draw of every run derives from it and what the draw is for.
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub sweep: Sweep,
    pub base: Base,
    pub phalanges: Phalanges,
    pub joints: Joints,
    pub actuator: Actuator,
    pub antagonist: Antagonist,
    #[serde(default)]
    pub physics: PhysicsSettings,
    #[serde(default)]
    pub variation: Variation,
}
