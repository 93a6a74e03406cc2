//! The instruments' systematic errors and acceptance tests (`[instruments.<name>.systematics]`,
//! `[instruments.inclinometer.accelerometer]`, `[instruments.<name>.acceptance]`). Every term
//! is off by default, so that a scenario without these tables scans exactly as before; a
//! table left at its defaults is not written back.
//!
//! A *fixed* term (a scale error) is the instrument's own value, the same in every run; a
//! *drawn* term (1σ) is drawn once per sweep, or per pass or mounting as its key says, from the
//! run's stream keyed by what it is for, so that a Monte-Carlo study samples instruments of the
//! class rather than one unit.

use serde::{Deserialize, Serialize};

fn is_default<T: Default + PartialEq>(t: &T) -> bool {
    *t == T::default()
}

// A key at its default is not written back (`scenario::rewrite`), so that a scenario that sets
// part of a table rewrites to itself.
fn zero(v: &f64) -> bool {
    *v == 0.0
}

fn zeros(v: &[f64; 5]) -> bool {
    v.iter().all(|x| *x == 0.0)
}

fn two_g(v: &f64) -> bool {
    *v == 2.0
}

fn minus_80(v: &f64) -> bool {
    *v == -80.0
}

fn plus_80(v: &f64) -> bool {
    *v == 80.0
}

fn five(v: &f64) -> bool {
    *v == 5.0
}

fn three(v: &u32) -> bool {
    *v == 3
}

/// The laser arm's systematic errors. Off (zero) by default.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct LaserSystematics {
    /// Scale error of the arm's coordinates about its frame origin, fixed, ppm (a length
    /// error of the arm's encoders and link lengths).
    #[serde(skip_serializing_if = "zero")]
    pub scale_error_ppm: f64,
    /// The arm's volumetric error: a smooth random displacement field over its working volume,
    /// 1σ per coordinate, mm, drawn per sweep (portable arms are specified at about
    /// 0.03–0.13 mm, field notes), and its correlation length, mm.
    #[serde(skip_serializing_if = "zero")]
    pub volumetric_error_mm: f64,
    #[serde(skip_serializing_if = "zero")]
    pub volumetric_correlation_mm: f64,
    /// Registration of each pass: a rigid motion of the pass's points about the pass's centre,
    /// 1σ per axis (mm) and about a random axis (degrees), drawn per pose and pass (the arm's
    /// pose error while it sweeps one direction).
    #[serde(skip_serializing_if = "zero")]
    pub registration_mm: f64,
    #[serde(skip_serializing_if = "zero")]
    pub registration_deg: f64,
    /// The scanner's hand-eye calibration residual: a rigid motion in the scanner head's
    /// frame, 1σ per axis (mm) and about a random axis (degrees), drawn per sweep; it moves
    /// each pass differently because the head turns between passes.
    #[serde(skip_serializing_if = "zero")]
    pub hand_eye_mm: f64,
    #[serde(skip_serializing_if = "zero")]
    pub hand_eye_deg: f64,
    /// Range bias along the ray, fixed, mm: a constant, one per paint (proximal, medial,
    /// distal, base, table), and one growing with incidence θ as tan²θ.
    #[serde(skip_serializing_if = "zero")]
    pub range_bias_mm: f64,
    #[serde(
        deserialize_with = "super::exact::array",
        skip_serializing_if = "zeros"
    )]
    pub paint_range_bias_mm: [f64; 5],
    #[serde(skip_serializing_if = "zero")]
    pub incidence_range_bias_mm: f64,
    /// Speckle: noise along the ray correlated along the laser line, 1σ (mm) and correlation
    /// length (mm), an AR(1) process over the line's points, added to the white range noise.
    #[serde(skip_serializing_if = "zero")]
    pub speckle_noise_mm: f64,
    #[serde(skip_serializing_if = "zero")]
    pub speckle_correlation_mm: f64,
    /// Edge artefacts: the laser stripe's width across the line on the surface (a box profile,
    /// mm; 0: none). Where the stripe straddles an edge between two bodies (a colour edge, and
    /// a depth edge where their surfaces lie at different ranges) or runs off a surface, the
    /// camera sees the centroid of the parts on each side, weighted by their width and
    /// reflectance: the return moves along the ray by that centroid's offset across the
    /// stripe over tan(triangulation angle), and towards the other side's range by its share.
    #[serde(skip_serializing_if = "zero")]
    pub stripe_width_mm: f64,
    /// The angle between the laser plane and the camera's view in the head, degrees (> 0 when
    /// the stripe has a width).
    #[serde(skip_serializing_if = "zero")]
    pub triangulation_angle_deg: f64,
    /// Reflectance of each paint at the laser's wavelength, relative (proximal, medial,
    /// distal, base, table; each > 0 when the stripe has a width).
    #[serde(
        deserialize_with = "super::exact::array",
        skip_serializing_if = "zeros"
    )]
    pub paint_reflectance: [f64; 5],
}

impl LaserSystematics {
    /// Every term at zero (correlation lengths, the triangulation angle and the reflectances
    /// alone move nothing).
    pub fn is_off(&self) -> bool {
        LaserSystematics {
            volumetric_correlation_mm: 0.0,
            speckle_correlation_mm: 0.0,
            triangulation_angle_deg: 0.0,
            paint_reflectance: [0.0; 5],
            ..self.clone()
        } == LaserSystematics::default()
    }

    /// Left out of a written scenario.
    pub fn is_default(&self) -> bool {
        is_default(self)
    }
}

/// The white-light system's systematic errors. Off (zero) by default.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct WhiteLightSystematics {
    /// Isotropic scale error about the rig's origin (midway between the cameras), fixed, ppm.
    #[serde(skip_serializing_if = "zero")]
    pub scale_error_ppm: f64,
    /// Scale error of the depth coordinate only (along the rig's z), fixed, ppm: the
    /// anisotropy a stereo calibration leaves between depth and the image plane.
    #[serde(skip_serializing_if = "zero")]
    pub depth_scale_error_ppm: f64,
    /// Residual lens distortion of each camera after calibration, carried through the
    /// triangulation: radial and tangential terms, 1σ at the image corner (pixels), drawn per
    /// sweep and camera, and a smooth random field, 1σ per image axis (pixels) with its
    /// correlation length (pixels), drawn per sweep and camera.
    #[serde(skip_serializing_if = "zero")]
    pub radial_distortion_px: f64,
    #[serde(skip_serializing_if = "zero")]
    pub tangential_distortion_px: f64,
    #[serde(skip_serializing_if = "zero")]
    pub distortion_field_px: f64,
    #[serde(skip_serializing_if = "zero")]
    pub distortion_correlation_px: f64,
    /// Noise correlated over the stereo matching window: the range noise of every delivered
    /// point is the mean of the white noise over a window of this width (pixels of the sensor)
    /// centred on it, rescaled to the declared σ, so neighbouring points within one window
    /// share most of their error. 0: independent noise.
    #[serde(skip_serializing_if = "zero")]
    pub matching_window_px: f64,
    /// Range bias along camera 1's ray, fixed, mm: a constant and one per paint (proximal,
    /// medial, distal, base, table).
    #[serde(skip_serializing_if = "zero")]
    pub range_bias_mm: f64,
    #[serde(
        deserialize_with = "super::exact::array",
        skip_serializing_if = "zeros"
    )]
    pub paint_range_bias_mm: [f64; 5],
    /// Mixed depths: each point is delivered at the mean of the depths camera 1 sees over a
    /// window of this width (pixels of the sensor) about it, as a window-based matcher
    /// delivers it (0: its own depth). On a plane that is its own depth; on a curved surface
    /// it is biased by the curvature; where the window straddles a depth edge (a silhouette
    /// against the table, one phalanx in front of another) it is a flying point between the
    /// two surfaces.
    #[serde(skip_serializing_if = "zero")]
    pub mixed_depth_window_px: f64,
    /// A window in which two neighbouring delivered points differ in depth by more than this
    /// straddles a depth edge, mm (> 0 with a window; above the grid pitch times the slope
    /// of the steepest flank the system keeps, so that a continuous flank is no edge).
    #[serde(skip_serializing_if = "zero")]
    pub depth_edge_mm: f64,
    /// The share of the points at depth edges that the system's own discontinuity filter
    /// removes (each drawn per point and pose); the rest are delivered as flying points.
    #[serde(skip_serializing_if = "zero")]
    pub depth_edge_removed_fraction: f64,
}

impl WhiteLightSystematics {
    /// Every term at zero (a correlation length, the depth-edge threshold and the filter's
    /// share alone move nothing).
    pub fn is_off(&self) -> bool {
        WhiteLightSystematics {
            distortion_correlation_px: 0.0,
            depth_edge_mm: 0.0,
            depth_edge_removed_fraction: 0.0,
            ..self.clone()
        } == WhiteLightSystematics::default()
    }

    /// Left out of a written scenario.
    pub fn is_default(&self) -> bool {
        is_default(self)
    }
}

/// How an accelerometer-based inclinometer turns its axes into an angle.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SensingAxes {
    /// No accelerometer model: the reading is the inclination plus the angle-domain errors.
    #[default]
    None,
    /// One axis along the phalanx: θ = asin(a_x / g), which cannot tell θ from 180° − θ.
    One,
    /// Two axes in the flexion plane: θ = atan2(a_x, a_y), followed along the sweep.
    Two,
}

/// The inclinometer as the MEMS accelerometer it is: errors in g, the angle computed from the
/// axes as the instrument's software does. `axes = "none"` (the default) keeps the
/// angle-domain model of `[instruments.inclinometer]` alone.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Accelerometer {
    #[serde(skip_serializing_if = "is_default")]
    pub axes: SensingAxes,
    /// Zero-g bias of each axis, 1σ per axis and mounting, mg.
    #[serde(skip_serializing_if = "zero")]
    pub bias_mg: f64,
    /// Scale-factor error of each axis, 1σ per axis and mounting, ppm.
    #[serde(skip_serializing_if = "zero")]
    pub scale_ppm: f64,
    /// Cross-axis sensitivity of each axis to each other axis, 1σ per pair and mounting, %.
    #[serde(skip_serializing_if = "zero")]
    pub cross_axis_percent: f64,
    /// Noise density (µg/√Hz) and the bandwidth it is read over (Hz): 1σ per reading
    /// density·√(π/2·bandwidth) (a single-pole filter's noise bandwidth).
    #[serde(skip_serializing_if = "zero")]
    pub noise_ug_per_sqrt_hz: f64,
    #[serde(skip_serializing_if = "zero")]
    pub bandwidth_hz: f64,
    /// Bias drift with temperature (mg/K) and the temperature of each mounting away from the
    /// calibration's, 1σ per mounting (K).
    #[serde(skip_serializing_if = "zero")]
    pub drift_mg_per_k: f64,
    #[serde(skip_serializing_if = "zero")]
    pub temperature_spread_k: f64,
    /// Measuring range, g: an axis saturates there.
    #[serde(skip_serializing_if = "two_g")]
    pub range_g: f64,
}

impl Default for Accelerometer {
    fn default() -> Self {
        Accelerometer {
            axes: SensingAxes::None,
            bias_mg: 0.0,
            scale_ppm: 0.0,
            cross_axis_percent: 0.0,
            noise_ug_per_sqrt_hz: 0.0,
            bandwidth_hz: 0.0,
            drift_mg_per_k: 0.0,
            temperature_spread_k: 0.0,
            range_g: 2.0,
        }
    }
}

impl Accelerometer {
    pub fn is_off(&self) -> bool {
        is_default(self)
    }
}

/// A scanner's acceptance test (VDI/VDE 2634 Part 2, ISO 10360-8): the artefacts and the
/// datasheet's targets. Sizes default from the measuring volume by the guideline's rules.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ScannerAcceptance {
    /// Edge of the cubic measuring volume the artefacts are placed in, centred on the
    /// instrument's aim point, mm. 0: the instrument's own (the white light's field of view;
    /// the laser's, 400 mm, an assumption).
    #[serde(skip_serializing_if = "zero")]
    pub volume_mm: f64,
    /// Calibrated sphere diameter, mm. 0: a seventh of the volume's diagonal (the guideline:
    /// a tenth to a fifth).
    #[serde(skip_serializing_if = "zero")]
    pub sphere_diameter_mm: f64,
    /// Calibrated ball-bar length between the sphere centres, mm. 0: 0.3 of the diagonal (the
    /// guideline's minimum) or more if the spheres would touch.
    #[serde(skip_serializing_if = "zero")]
    pub ball_bar_length_mm: f64,
    /// Side of the square flatness plane, mm. 0: half the diagonal.
    #[serde(skip_serializing_if = "zero")]
    pub plane_size_mm: f64,
    /// The datasheet's figures, mm; a figure without a target is reported without a verdict.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probing_error_form_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probing_error_size_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sphere_spacing_error_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flatness_error_mm: Option<f64>,
}

impl ScannerAcceptance {
    pub fn is_default(&self) -> bool {
        is_default(self)
    }
}

/// The inclinometer's acceptance test: a tilt-table sweep over its range.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct InclinometerAcceptance {
    /// The table's sweep: from, to and step, degrees of inclination.
    #[serde(skip_serializing_if = "minus_80")]
    pub from_deg: f64,
    #[serde(skip_serializing_if = "plus_80")]
    pub to_deg: f64,
    #[serde(skip_serializing_if = "five")]
    pub step_deg: f64,
    /// Mountings tested (each with its own draws of the sensor's errors).
    #[serde(skip_serializing_if = "three")]
    pub mountings: u32,
    /// The datasheet's largest deviation, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_deviation_deg: Option<f64>,
}

impl Default for InclinometerAcceptance {
    fn default() -> Self {
        InclinometerAcceptance {
            from_deg: -80.0,
            to_deg: 80.0,
            step_deg: 5.0,
            mountings: 3,
            max_deviation_deg: None,
        }
    }
}

impl InclinometerAcceptance {
    pub fn is_default(&self) -> bool {
        *self == InclinometerAcceptance::default()
    }
}
