//! The serde model of a scenario file. Field names carry their units; defaults are documented
//! beside each field, with their source or the assumption behind them.

use super::systematics::{
    Accelerometer, InclinometerAcceptance, LaserSystematics, ScannerAcceptance,
    WhiteLightSystematics,
};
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
    /// How the link was really made, where it is not the nominal cylinder: what the scanners
    /// see. The reconstruction is never told. Absent: the nominal cylinder.
    #[serde(default, skip_serializing_if = "AsBuilt::is_nominal")]
    pub as_built: AsBuilt,
    /// A user's mesh of the link (STL binary or ASCII, OBJ, PLY with faces; mm), path relative
    /// to the scenario file that names it, in the link frame: origin on the proximal pin axis,
    /// x towards the next pin (the fingertip for the distal phalanx), z along the pin axis with
    /// positive flexion turning x towards y, so y points to the palm. Replaces `as_built`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<LinkMesh>,
    /// How the link sits on its pins, where not exactly on its axis without play: what the
    /// scanners see (the truth's joint angles stay rotations about the pins). Absent: nominal.
    #[serde(default, skip_serializing_if = "PinFit::is_nominal")]
    pub pin: PinFit,
}

/// How a link sits on its pins (`[phalanges.<name>.pin]`). Both defaults are the nominal hinge
/// (zero); paper.toml's figures are assumptions.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PinFit {
    /// Where the link's pin holes sit relative to its body's nominal axis, in the link frame
    /// (x along the link, y to the palm): both holes drilled off by the same amount, so the
    /// pin-to-pin line stays parallel to the body's axis and the kinematics keep their
    /// nominal length, and the body sits at −offset from its pins.
    #[serde(deserialize_with = "super::exact::array")]
    pub offset_mm: [f64; 2],
    /// Radial clearance of the proximal pin in its hole (hole radius minus pin radius): the
    /// link, and everything distal of it, sits displaced by this much in the direction of the
    /// load the pin carries (see `physics::Mechanism::seated_links`).
    pub clearance_mm: f64,
    /// Radius of the proximal pin, for its load-dependent friction μ·r·|reaction| (issue 21).
    /// Default 0: no load-dependent friction.
    pub radius_mm: f64,
    /// Coulomb coefficient of the proximal pin in its hole (steel in a printed hole: an
    /// assumption, see paper.toml). Default 0.
    pub friction_coefficient: f64,
}

impl PinFit {
    /// Whether the link sits on its pins exactly: on its axis, without play.
    pub fn is_nominal(&self) -> bool {
        self == &PinFit::default()
    }
}

/// A link's mesh file as the scenario names it, and its triangles once loaded.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(from = "std::path::PathBuf", into = "std::path::PathBuf")]
pub struct LinkMesh {
    /// As written in the scenario until loaded, then resolved against the file that names it.
    pub path: std::path::PathBuf,
    /// The triangles: read and checked by the loader (`scenario::load_file`).
    pub triangles: Option<std::sync::Arc<crate::exchange::TriangleMesh>>,
}

impl From<std::path::PathBuf> for LinkMesh {
    fn from(path: std::path::PathBuf) -> Self {
        LinkMesh {
            path,
            triangles: None,
        }
    }
}

impl From<LinkMesh> for std::path::PathBuf {
    fn from(m: LinkMesh) -> Self {
        m.path
    }
}

/// The direction printed layers stack along, in the link frame (see [`AsBuilt`]).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LinkAxis {
    /// Along the link (layers are rings around it).
    X,
    /// Palmar–dorsal.
    Y,
    /// Along the pin axis: a link printed lying on its side, the usual way for a finger.
    #[default]
    Z,
}

/// A flat cut into the link: a plane at `depth_mm` inside the nominal surface, facing
/// `azimuth_deg`, over `from_mm`–`to_mm` along x (beyond 0 or the length: the knuckles).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Flat {
    /// Direction the flat faces, about x from +y (palmar) towards +z.
    pub azimuth_deg: f64,
    pub depth_mm: f64,
    pub from_mm: f64,
    pub to_mm: f64,
}

/// The as-built link, feature by feature, in the link frame (see [`PhalanxGeometry::mesh`]);
/// azimuths are about x from +y (palmar) towards +z. Every default is the nominal cylinder
/// (zero); the figures of a printed finger are in `scenarios/paper.toml`, each an assumption.
/// The surface is r(x, azimuth) about a centre line, tessellated every `tessellation_mm`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct AsBuilt {
    /// Radius minus the nominal radius, all along.
    pub radius_error_mm: f64,
    /// Radius at the distal end minus radius at the proximal pin.
    pub taper_mm: f64,
    /// Largest minus smallest radius of the cross-section (an elliptic section).
    pub ovality_mm: f64,
    /// Azimuth of the largest radius.
    pub ovality_azimuth_deg: f64,
    /// Sagitta of a bowed centre line at mid-length (a parabola through both ends).
    pub bow_mm: f64,
    /// Direction the centre line bows towards.
    pub bow_azimuth_deg: f64,
    /// Flat faces: cheeks of a clevis, a seat for the inclinometer, a cut print bed side.
    pub flats: Vec<Flat>,
    /// Width of the open palmar channel the actuator tendon runs in (0: none); at azimuth 0.
    pub groove_width_mm: f64,
    /// Depth of that channel (a round-bottomed profile, deepest at its centre line).
    pub groove_depth_mm: f64,
    /// How far the channel stops short of each end: where the tendon enters and exits the
    /// link's bore.
    pub groove_inset_mm: f64,
    /// Radius of the knuckles: each end rounded about its pin axis (z), the link reaching
    /// that far past its pin (0: square ends at the pins, the nominal cylinder's).
    pub knuckle_radius_mm: f64,
    /// Width (along the pin, z) of a tongue at the proximal end: the link narrowed to this,
    /// centred, from its knuckle to `tongue_length_mm` past its pin, to sit in the fork of the
    /// link before it (0: no tongue).
    #[serde(skip_serializing_if = "is_zero")]
    pub tongue_width_mm: f64,
    /// How far past the proximal pin the tongue runs before the link's full section.
    #[serde(skip_serializing_if = "is_zero")]
    pub tongue_length_mm: f64,
    /// Width (along the pin, z) of the slot that makes the far end a fork: the link is cut
    /// away, centred, from `fork_slot_depth_mm` before its far pin to its end, leaving two
    /// prongs round the next link's tongue (0: no fork; never at the fingertip).
    #[serde(skip_serializing_if = "is_zero")]
    pub fork_slot_width_mm: f64,
    /// How far before the far pin the slot's bottom lies.
    #[serde(skip_serializing_if = "is_zero")]
    pub fork_slot_depth_mm: f64,
    /// Radius of a boss round each pin hole: a short cylinder about the pin standing out from
    /// the link's outer face on both sides, at every pin where the link is not a tongue
    /// (0: none).
    #[serde(skip_serializing_if = "is_zero")]
    pub pin_boss_radius_mm: f64,
    /// How far each boss stands out from the face.
    #[serde(skip_serializing_if = "is_zero")]
    pub pin_boss_height_mm: f64,
    /// Radius of the fillets in the inside corners: where a flat or the tongue meets its
    /// shoulder, and at the corners of the fork's slot bottom (0: sharp).
    #[serde(skip_serializing_if = "is_zero")]
    pub fillet_radius_mm: f64,
    /// Amplitude of the periodic layer waviness (half the peak-to-valley).
    pub waviness_mm: f64,
    /// Layer pitch.
    pub waviness_pitch_mm: f64,
    /// Direction the layers stack along.
    pub waviness_axis: LinkAxis,
    /// RMS of a smooth random form error (Gaussian-correlated), drawn per seed.
    pub form_error_rms_mm: f64,
    /// Correlation length of the form error along the surface.
    pub form_error_correlation_mm: f64,
    /// Largest edge of the tessellation. 0: 0.25 mm (about 250 000 triangles for
    /// paper.toml's three phalanges; the chord error of a 8 mm radius is under 1 µm).
    pub tessellation_mm: f64,
}

impl AsBuilt {
    /// Whether every feature is off: the nominal cylinder, cast in closed form.
    pub fn is_nominal(&self) -> bool {
        self == &AsBuilt::default()
    }

    /// The tessellation edge, mm.
    pub fn edge_mm(&self) -> f64 {
        if self.tessellation_mm > 0.0 {
            self.tessellation_mm
        } else {
            0.25
        }
    }
}

/// The three phalanges' nominal geometry (`[phalanges.proximal]` …).
pub type Phalanges = crate::PerPhalanx<PhalanxGeometry>;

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
    /// How far the actuator tendon bends where it crosses this joint, with the joint on its
    /// lower limit: its wrap over the channel's exit, on which it rubs (capstan law, with
    /// `actuator.channel_friction`). The bend grows one for one with the flexion, since the
    /// two links' channels turn with them. Default 0: straight at the lower limit.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub tendon_wrap_deg: f64,
    /// The same for the antagonist tendon (with `antagonist.channel_friction`).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub antagonist_wrap_deg: f64,
}

/// The three hinge pins (`[joints.proximal]` …), each between a phalanx and the body before it.
pub type Joints = crate::PerPhalanx<Joint>;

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
    /// Capstan coefficient μ of the tendon in its channels: across each joint's wrap β the
    /// tension falls by e^(−μβ) in the direction the tendon slides, and the wrap sticks while
    /// the ratio stays inside e^(±μβ) (issue 21). Default 0: one tension along the tendon.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub channel_friction: f64,
    /// Free length of the tendon from the pulley to the proximal joint's wrap; with the
    /// phalanges' lengths it shares the tendon's compliance out between the segments the wraps
    /// separate. Matters only with channel friction. Default 100 mm (an assumption: a motor in
    /// the palm).
    #[serde(
        default = "Actuator::default_routing",
        skip_serializing_if = "Actuator::is_default_routing"
    )]
    pub routing_length_mm: f64,
    /// Lost motion between the servo's shaft and the pulley (gear backlash), as shaft
    /// rotation: the pulley lags by half of it on the side the tendons' load pulls it to.
    /// Default 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub backlash_deg: f64,
}

impl Actuator {
    fn default_routing() -> f64 {
        100.0
    }
    fn is_default_routing(v: &f64) -> bool {
        *v == Self::default_routing()
    }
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
    /// Capstan coefficient of the antagonist line in its channels (see
    /// `actuator.channel_friction`). Default 0. Needs `line_stiffness_n_per_mm`.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub channel_friction: f64,
    /// Axial stiffness of the antagonist line itself, over its whole free length, in series
    /// with the elastic element; it shares the compliance out between the segments the wraps
    /// separate. Used only with channel friction (without, the line counts as inextensible
    /// beside the elastic element). Default 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub line_stiffness_n_per_mm: f64,
    /// Free length of the line from the pulley to the proximal joint's wrap, the elastic
    /// element included. Default 100 mm (an assumption).
    #[serde(
        default = "Actuator::default_routing",
        skip_serializing_if = "Actuator::is_default_routing"
    )]
    pub routing_length_mm: f64,
}

/// Numerical settings of the rapier sweep. They change how fast the finger settles, not where.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSettings {
    /// Gravity in the base frame (x along the open finger, flexion in the xy-plane about +z).
    /// Default: in the flexion plane, opposing flexion, as on a rig posed level for the
    /// inclinometer (paper §5). The paper does not say which way the rig faced: an assumption.
    #[serde(
        default = "PhysicsSettings::default_gravity",
        deserialize_with = "super::exact::array"
    )]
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
    /// Relative standard deviation of each tendon's capstan coefficient in its channels, per
    /// run (log-normal): a line's lubrication and wear, and how it lies in its channel.
    #[serde(default)]
    pub channel_friction_spread: f64,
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
            channel_friction_spread: 0.0,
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
    #[serde(default)]
    pub instruments: Instruments,
    #[serde(default)]
    pub reconstruct: Reconstruction,
    /// Left out of a written scenario while it has its defaults (calibration rewrites files).
    #[serde(default, skip_serializing_if = "super::study::MonteCarlo::is_default")]
    pub montecarlo: super::study::MonteCarlo,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gates: Option<super::study::Gates>,
}

/// The synthetic instruments. Every default is an assumption unless a source is given.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Instruments {
    #[serde(default)]
    pub laser: LaserArm,
    #[serde(default)]
    pub white_light: WhiteLight,
    #[serde(default)]
    pub inclinometer: Inclinometer,
    #[serde(default)]
    pub table: Table,
}

/// Instrument 1: a laser line scanner on a measuring arm (ROMER Absolute Arm, §3.1).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct LaserArm {
    /// Distance from the scanner to the phalanx axis. §3.1: "a few centimetres".
    pub standoff_mm: f64,
    /// Passes from evenly spaced directions around each phalanx.
    pub passes: u32,
    /// Spacing of the scan lines along the phalanx axis.
    pub line_pitch_mm: f64,
    /// Spacing of the points along one laser line.
    pub point_pitch_mm: f64,
    /// Half-length of the laser line (the stripe is wider than the phalanx).
    pub line_half_length_mm: f64,
    /// Range noise along the ray at normal incidence, 1σ. Portable-arm scanners are quoted at
    /// tens of µm (2σ); 0.01 mm is an assumption (field notes: the paper's 0.001 mm is a
    /// resolution, not an accuracy).
    pub range_noise_mm: f64,
    /// Growth of the range noise with incidence θ: σ(θ) = σ₀·(1 + gain·tan²θ) (after the
    /// θ²-type terms of structured-light models, Nguyen et al. 2012).
    pub incidence_noise_gain: f64,
    /// Incidence beyond which returns start to drop out; all are lost at 90°.
    pub grazing_dropout_deg: f64,
    /// Share of returns replaced by outliers, and how far along the ray they scatter.
    pub outlier_fraction: f64,
    pub outlier_range_mm: f64,
    /// Quantisation of the coordinates. §3.1: 0.001 mm.
    pub resolution_mm: f64,
    /// Width of the band of neighbouring-phalanx points each cloud keeps near a hinge
    /// (operators crop the clouds by hand).
    pub hinge_band_mm: f64,
    /// Placement of the arm's reference frame: random rotation (1σ, degrees) and offset
    /// (1σ, mm) about its nominal pose, drawn once per sweep.
    pub frame_jitter_deg: f64,
    pub frame_jitter_mm: f64,
    /// The arm's systematic errors (`[instruments.laser.systematics]`); off by default.
    #[serde(skip_serializing_if = "LaserSystematics::is_default")]
    pub systematics: LaserSystematics,
    /// Its acceptance test (`[instruments.laser.acceptance]`).
    #[serde(skip_serializing_if = "ScannerAcceptance::is_default")]
    pub acceptance: ScannerAcceptance,
}

impl Default for LaserArm {
    fn default() -> Self {
        LaserArm {
            standoff_mm: 40.0,
            passes: 6,
            line_pitch_mm: 0.5,
            point_pitch_mm: 0.2,
            line_half_length_mm: 10.0,
            range_noise_mm: 0.01,
            incidence_noise_gain: 1.0,
            grazing_dropout_deg: 75.0,
            outlier_fraction: 0.0005,
            outlier_range_mm: 1.0,
            resolution_mm: 0.001,
            hinge_band_mm: 1.5,
            frame_jitter_deg: 5.0,
            frame_jitter_mm: 20.0,
            systematics: LaserSystematics::default(),
            acceptance: ScannerAcceptance::default(),
        }
    }
}

/// Instrument 2: a white-light stereo system with two 8-megapixel cameras (AICON
/// MoveInspect XR8, §3.1), one viewpoint 30–40 cm away.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct WhiteLight {
    /// Distance from the camera pair's midpoint to the finger. §3.1: 30–40 cm.
    pub working_distance_mm: f64,
    /// Distance between the two cameras.
    pub baseline_mm: f64,
    /// Viewing direction: azimuth about the base z axis and elevation out of the flexion
    /// plane, of the direction from the finger to the cameras.
    pub azimuth_deg: f64,
    pub elevation_deg: f64,
    /// Sensor size in pixels: 8 MP.
    #[serde(deserialize_with = "super::exact::array")]
    pub pixels: [u32; 2],
    /// Width of the field of view at the working distance.
    pub field_of_view_mm: f64,
    /// Use every n-th pixel in each direction (the delivered cloud is thinned).
    pub pixel_step: u32,
    /// Range noise along the ray at the working distance (1σ); grows with the square of depth.
    pub range_noise_mm: f64,
    pub incidence_noise_gain: f64,
    pub grazing_dropout_deg: f64,
    pub outlier_fraction: f64,
    pub outlier_range_mm: f64,
    /// Share of background points scattered over the field of view (table texture, spray).
    pub background_fraction: f64,
    /// The background the delivered cloud keeps around the finger (phalanges and base), on the
    /// image plane at the working distance: the operator's crop of the scan. A pixel stays if
    /// a finger pixel lies within this distance along both image axes (a square structuring
    /// element); the scanned region is the finger's bounding box plus this margin.
    pub crop_margin_mm: f64,
    /// Quantisation of the coordinates. §3.1: 0.1 mm.
    pub resolution_mm: f64,
    /// Width of the mixed-colour band along every edge of the image, pixels.
    pub edge_band_px: f64,
    /// Colour noise, 1σ per channel (0–255).
    pub colour_noise: f64,
    /// Paint of the proximal, medial and distal phalanges, the base and the table.
    #[serde(deserialize_with = "super::exact::array")]
    pub colours: [[u8; 3]; 5],
    pub frame_jitter_deg: f64,
    pub frame_jitter_mm: f64,
    /// The system's systematic errors (`[instruments.white_light.systematics]`); off by
    /// default.
    #[serde(skip_serializing_if = "WhiteLightSystematics::is_default")]
    pub systematics: WhiteLightSystematics,
    /// Its acceptance test (`[instruments.white_light.acceptance]`).
    #[serde(skip_serializing_if = "ScannerAcceptance::is_default")]
    pub acceptance: ScannerAcceptance,
}

impl Default for WhiteLight {
    fn default() -> Self {
        WhiteLight {
            working_distance_mm: 350.0,
            baseline_mm: 200.0,
            azimuth_deg: 0.0,
            elevation_deg: 80.0,
            pixels: [3296, 2472],
            field_of_view_mm: 260.0,
            pixel_step: 3,
            range_noise_mm: 0.03,
            incidence_noise_gain: 1.0,
            grazing_dropout_deg: 70.0,
            outlier_fraction: 0.001,
            outlier_range_mm: 3.0,
            background_fraction: 0.0,
            crop_margin_mm: 5.0,
            resolution_mm: 0.1,
            edge_band_px: 1.5,
            colour_noise: 6.0,
            colours: [
                [220, 40, 40],
                [40, 180, 60],
                [40, 80, 220],
                [200, 200, 200],
                [30, 30, 30],
            ],
            frame_jitter_deg: 3.0,
            frame_jitter_mm: 10.0,
            systematics: WhiteLightSystematics::default(),
            acceptance: ScannerAcceptance::default(),
        }
    }
}

/// The inclinometer (Dytran 7546A1 MEMS, §5), moved from phalanx to phalanx.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Inclinometer {
    /// Mass of the sensor and its clamp, loading the phalanx it is on. Assumption.
    pub mass_g: f64,
    /// Where it sits along the phalanx, as a fraction of the hinge-to-hinge length.
    pub position: f64,
    /// The torque its cable puts on the phalanx it is on, about the pin axis, 1σ per mounting
    /// (drawn, either sign: how the cable hangs), N·mm. None by default (and then not written).
    #[serde(skip_serializing_if = "is_zero")]
    pub cable_torque_nmm: f64,
    /// Reading noise, 1σ.
    pub noise_deg: f64,
    /// Zero bias of one mounting, 1σ (1 mg ≈ 0.057° near level, field notes).
    pub bias_deg: f64,
    /// Misalignment of one mounting on the phalanx, 1σ.
    pub misalignment_deg: f64,
    /// A fixed offset of each mounting's reading (the seat of the sensor's base on that
    /// phalanx), added to every reading on it; none by default (and then not written, so
    /// that a scenario without the key rewrites to itself).
    #[serde(skip_serializing_if = "no_offsets")]
    pub mounting_offset_deg: crate::PerPhalanx<f64>,
    /// Resolution of the reading.
    pub resolution_deg: f64,
    /// The sensor as a MEMS accelerometer (`[instruments.inclinometer.accelerometer]`); off
    /// by default (the angle-domain model above alone).
    #[serde(skip_serializing_if = "Accelerometer::is_off")]
    pub accelerometer: Accelerometer,
    /// Its acceptance test (`[instruments.inclinometer.acceptance]`).
    #[serde(skip_serializing_if = "InclinometerAcceptance::is_default")]
    pub acceptance: InclinometerAcceptance,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn no_offsets(o: &crate::PerPhalanx<f64>) -> bool {
    o.iter().all(|(_, v)| *v == 0.0)
}

impl Default for Inclinometer {
    fn default() -> Self {
        Inclinometer {
            mass_g: 4.0,
            position: 0.5,
            cable_torque_nmm: 0.0,
            noise_deg: 0.05,
            bias_deg: 0.06,
            misalignment_deg: 0.3,
            mounting_offset_deg: crate::PerPhalanx::default(),
            resolution_deg: 0.01,
            accelerometer: Accelerometer::default(),
            acceptance: InclinometerAcceptance::default(),
        }
    }
}

/// The table the rig stands on: a plane behind the finger as the white-light cameras see it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Table {
    /// Distance of the table plane from the flexion plane, on the side away from the cameras.
    pub offset_mm: f64,
}

impl Default for Table {
    fn default() -> Self {
        Table { offset_mm: 40.0 }
    }
}

/// The two formulations of the finger fit (paper §3.3 and the kinematic-chain alternative).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FitMethod {
    /// Three cylinders, each free (a hinge point and a direction), with the known radii and
    /// hinge-to-hinge lengths; hinge continuity and the coplanarity of the axes are penalties,
    /// as the paper describes.
    #[default]
    Paper,
    /// The finger as a planar kinematic chain (base hinge point, plane normal, three in-plane
    /// angles): coplanarity and hinge continuity hold exactly.
    Chain,
}

/// The loss applied to each point's geometric residual.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LossKind {
    /// Plain least squares.
    Squared,
    /// Quadratic within the scale, linear beyond.
    Huber,
    /// Logarithmic beyond the scale: far outliers lose their pull almost entirely.
    #[default]
    Cauchy,
}

/// How the finger fit weighs its points.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PointWeights {
    /// Every point alike, as the paper fits.
    #[default]
    Equal,
    /// Each point by 1/σ² of the instrument's declared noise model at its depth and its
    /// incidence on a first, equal-weight fit, then fitted again. Needs the rays' origin in the
    /// cloud's frame: the white light's (its first camera); the laser arm's passes each have
    /// their own, which its clouds do not carry, so the laser stays equal.
    NoiseModel,
}

impl PointWeights {
    pub fn is_equal(&self) -> bool {
        *self == PointWeights::Equal
    }
}

/// The reconstruction (paper §3.2–3.3): what the pipeline does with the clouds. None of this
/// is truth; every default is a choice of this implementation (the paper publishes no
/// weights or thresholds) unless a source is given.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Reconstruction {
    /// `paper` (default) or `chain`.
    pub method: FitMethod,
    /// `squared`, `huber` or `cauchy` (default).
    pub loss: LossKind,
    /// The loss scale, in robust standard deviations (1.4826 × MAD) of each phalanx's
    /// residuals after the per-cylinder start.
    pub loss_scale_sigmas: f64,
    /// Weight of the hinge-continuity and coplanarity penalties of the `paper` method, relative
    /// to all of a pose's points seeing the same error (1 = a 0.01 mm hinge gap costs as much
    /// as 0.01 mm of misfit at every point).
    pub constraint_weight: f64,
    /// `equal` (default, the paper's) or `noise_model`.
    #[serde(skip_serializing_if = "PointWeights::is_equal")]
    pub point_weights: PointWeights,
    /// Radius-outlier purge: a point needs `purge_min_neighbours` others within this radius.
    pub purge_radius_mm: f64,
    pub purge_min_neighbours: usize,
    /// Colour clean-up (the role of the paper's morphology operations): each point takes the
    /// majority class of the points within this radius; 0 turns it off.
    pub vote_radius_mm: f64,
    /// Detached-cluster purge: points are grouped into clusters of touching grid cells this
    /// wide; clusters with fewer than `cluster_min_share` of the largest one's points are
    /// dropped. 0 turns it off.
    pub cluster_gap_mm: f64,
    pub cluster_min_share: f64,
    /// `--reconstructor`: how long one pose may take before it fails, seconds.
    pub external_timeout_s: f64,
}

impl Default for Reconstruction {
    fn default() -> Self {
        Reconstruction {
            method: FitMethod::Paper,
            loss: LossKind::Cauchy,
            loss_scale_sigmas: 3.0,
            constraint_weight: 1.0,
            point_weights: PointWeights::Equal,
            purge_radius_mm: 0.6,
            purge_min_neighbours: 3,
            vote_radius_mm: 0.8,
            cluster_gap_mm: 2.0,
            cluster_min_share: 0.1,
            external_timeout_s: 60.0,
        }
    }
}
