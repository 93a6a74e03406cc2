//! What `digitus reconstruct --json` prints, what an external reconstructor is given
//! (`GEOMETRY.json`), and what it prints back.
//!
//! The reconstructor protocol: digitus runs `CMD ARGS… CLOUD.ply GEOMETRY.json` once per pose;
//! CLOUD.ply is the pose's cloud ([`super::PlyCloud::of_pose`]) and GEOMETRY.json a
//! [`Geometry`]. The program prints either `{"joint_deg":{"proximal":…,"medial":…,
//! "distal":…}, "axes":[[x,y,z],[…],[…]]}` (`axes` optional: each phalanx's axis direction,
//! base to tip, in the cloud's frame) or a [`ReconstructDocument`] of that one file.

use serde::Serialize;
use serde_json::Value;

use crate::reconstruct::{FitDiagnostics, PoseEstimate, SplitSummary};
use crate::scenario::FitMethod;
use crate::{PerPhalanx, Phalanx};

/// `digitus reconstruct --json`: every pose of the files given, in order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReconstructDocument {
    /// The scenario file that gave the nominal finger.
    pub finger: String,
    pub instrument: &'static str,
    pub method: FitMethod,
    /// The finger plane's unit normal (instrument frame); None if no pose reconstructed.
    pub plane_normal: Option<[f64; 3]>,
    /// The pose whose proximal axis is the proximal reference.
    pub reference_pose: Option<usize>,
    pub poses: Vec<PoseDocument>,
}

/// One pose of a [`ReconstructDocument`].
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum PoseDocument {
    Ok {
        /// The file (or `+`-joined per-phalanx files) the pose came from.
        file: String,
        /// None where the sweep gave the pose no angles.
        joint_deg: Option<PerPhalanx<f64>>,
        axes: Vec<AxisDocument>,
        diagnostics: Box<FitDiagnostics>,
        split: Option<SplitSummary>,
    },
    Failed {
        file: String,
        error: String,
    },
}

/// One fitted cylinder, mm, instrument frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisDocument {
    pub phalanx: Phalanx,
    pub start_mm: [f64; 3],
    pub end_mm: [f64; 3],
    pub direction: [f64; 3],
    pub radius_mm: f64,
}

/// `GEOMETRY.json`: what an external reconstructor is told of the finger (what the built-in
/// pipeline is told: the nominal radii and lengths, and the paints).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Geometry {
    pub instrument: &'static str,
    pub radius_mm: [f64; 3],
    pub length_mm: [f64; 3],
    /// The white-light paints: proximal, medial, distal, base, table.
    pub paints: Vec<[u8; 3]>,
}

fn number(v: &Value, what: &str) -> Result<f64, String> {
    v.as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("{what}: expected a finite number, found {v}"))
}

/// Refuses a key of the object `v` that is not one of `known`: a misspelt key is not silently
/// ignored. `what` names the place in messages (empty: the top of the document).
pub(super) fn known_keys(v: &Value, known: &[&str], what: &str) -> Result<(), String> {
    let Some(unknown) = v
        .as_object()
        .and_then(|o| o.keys().find(|k| !known.contains(&k.as_str())))
    else {
        return Ok(());
    };
    let place = match what {
        "" => format!("unknown key `{unknown}` at the top"),
        w => format!("{w}: unknown key `{unknown}`"),
    };
    Err(format!(
        "{place}: expected only {}",
        known
            .iter()
            .map(|k| format!("\"{k}\""))
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

/// The keys of an [`AxisDocument`].
const AXIS_KEYS: [&str; 5] = ["phalanx", "start_mm", "end_mm", "direction", "radius_mm"];

/// `[x, y, z]` (or `{"direction": [x, y, z], …}`, an axis of a [`ReconstructDocument`]).
pub(super) fn vector(v: &Value, what: &str) -> Result<[f64; 3], String> {
    known_keys(v, &AXIS_KEYS, what)?;
    let v = v.get("direction").unwrap_or(v);
    let a = v
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| format!("{what}: expected [x, y, z], found {v}"))?;
    let d = [
        number(&a[0], what)?,
        number(&a[1], what)?,
        number(&a[2], what)?,
    ];
    // Any length will do for a direction, within reason: a zero one has no direction, and
    // one whose squared length overflows turns every angle taken from it into NaN.
    let length = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !AXIS_LENGTH.contains(&length) {
        return Err(format!(
            "{what}: expected a direction of length between {:e} and {:e}, found {v} (length {length:e})",
            AXIS_LENGTH.start(),
            AXIS_LENGTH.end()
        ));
    }
    Ok(d)
}

/// The lengths a direction read from a file may have.
const AXIS_LENGTH: std::ops::RangeInclusive<f64> = 1e-9..=1e9;

/// The joint angles a file may give, degrees: a relative rotation about a pin.
const JOINT_DEG: std::ops::RangeInclusive<f64> = -360.0..=360.0;

/// `{"proximal":…,"medial":…,"distal":…}`, degrees; `what` names the place in messages.
pub fn joint_deg_of(v: &Value, what: &str) -> Result<[f64; 3], String> {
    if !v.is_object() {
        return Err(format!(
            "{what}: expected {{\"proximal\":…, \"medial\":…, \"distal\":…}}, found {v}"
        ));
    }
    known_keys(v, &Phalanx::ALL.map(Phalanx::name), what)?;
    let get = |p: Phalanx| {
        let k = p.name();
        let at = format!("{what}.{k}");
        let x = v
            .get(k)
            .ok_or_else(|| format!("{at}: missing"))
            .and_then(|x| number(x, &at))?;
        if !JOINT_DEG.contains(&x) {
            return Err(format!(
                "{at}: expected a joint angle within ±{}°, found {x}",
                JOINT_DEG.end()
            ));
        }
        Ok(x)
    };
    Ok([
        get(Phalanx::Proximal)?,
        get(Phalanx::Medial)?,
        get(Phalanx::Distal)?,
    ])
}

/// Three axis directions (proximal, medial, distal).
pub(super) fn axes_of(a: &Value, what: &str) -> Result<[[f64; 3]; 3], String> {
    let a = a
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| format!("{what}: expected three axes (proximal, medial, distal)"))?;
    Ok([
        vector(&a[0], &format!("{what}[0]"))?,
        vector(&a[1], &format!("{what}[1]"))?,
        vector(&a[2], &format!("{what}[2]"))?,
    ])
}

/// The keys of a [`ReconstructDocument`], and of its poses (either status).
const DOCUMENT_KEYS: [&str; 6] = [
    "finger",
    "instrument",
    "method",
    "plane_normal",
    "reference_pose",
    "poses",
];
const POSE_KEYS: [&str; 7] = [
    "status",
    "file",
    "joint_deg",
    "axes",
    "diagnostics",
    "split",
    "error",
];

/// A reconstructor's standard output: one pose's estimate, in either accepted shape. A key
/// neither shape has is refused.
pub fn parse_reconstructor_output(stdout: &[u8]) -> Result<PoseEstimate, String> {
    let text = String::from_utf8_lossy(stdout);
    let v: Value = serde_json::from_str(text.trim()).map_err(|e| {
        format!(
            "expected JSON ({e}); it printed `{}`",
            text.trim().chars().take(200).collect::<String>()
        )
    })?;
    // A `digitus reconstruct --json` document of one file.
    let pose = match v.get("poses") {
        Some(p) => {
            known_keys(&v, &DOCUMENT_KEYS, "")?;
            let p = p
                .as_array()
                .filter(|a| a.len() == 1)
                .ok_or("poses: expected exactly one pose")?;
            let p = &p[0];
            known_keys(p, &POSE_KEYS, "poses[0]")?;
            if let Some(status) = p.get("status").and_then(Value::as_str)
                && status != "ok"
            {
                let why = p.get("error").map(|e| e.to_string()).unwrap_or_default();
                return Err(format!("the pose did not reconstruct: {status} {why}"));
            }
            p.clone()
        }
        None => {
            known_keys(&v, &["joint_deg", "axes"], "")?;
            v
        }
    };
    let joint_deg = joint_deg_of(
        pose.get("joint_deg").ok_or("joint_deg: missing")?,
        "joint_deg",
    )?;
    let axes = match pose.get("axes") {
        None | Some(Value::Null) => None,
        Some(a) => Some(axes_of(a, "axes")?),
    };
    Ok(PoseEstimate { joint_deg, axes })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::strategy::Strategy as _;

    proptest::proptest! {
        /// Whatever a reconstructor prints: an error or an estimate with finite angles within
        /// ±360° and axes of sane length, never a panic.
        #[test]
        fn any_output_is_an_error_or_a_sane_estimate(
            bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..200),
            numbers in proptest::collection::vec(
                proptest::prop_oneof![
                    proptest::num::f64::ANY.prop_map(|x| format!("{x:e}")),
                    proptest::strategy::Just("1e308".to_string()),
                    proptest::strategy::Just("0".to_string()),
                    proptest::strategy::Just("-0.5".to_string()),
                    proptest::strategy::Just("\"x\"".to_string()),
                    proptest::strategy::Just("null".to_string()),
                ],
                12,
            ),
            wrapped in proptest::bool::ANY,
        ) {
            let _ = parse_reconstructor_output(&bytes);
            let n = &numbers;
            let pose = format!(
                r#"{{"joint_deg":{{"proximal":{},"medial":{},"distal":{}}},"axes":[[{},{},{}],[{},{},{}],{{"direction":[{},{},{}]}}]}}"#,
                n[0], n[1], n[2], n[3], n[4], n[5], n[6], n[7], n[8], n[9], n[10], n[11]
            );
            let text = if wrapped { format!(r#"{{"poses":[{pose}]}}"#) } else { pose };
            if let Ok(p) = parse_reconstructor_output(text.as_bytes()) {
                proptest::prop_assert!(p.joint_deg.iter().all(|x| x.is_finite() && x.abs() <= 360.0));
                for a in p.axes.iter().flatten() {
                    let len = a.iter().map(|x| x * x).sum::<f64>().sqrt();
                    proptest::prop_assert!(AXIS_LENGTH.contains(&len));
                }
            }
        }
    }

    #[test]
    fn both_output_shapes_are_read_and_nonsense_is_named() {
        let p =
            parse_reconstructor_output(br#"{"joint_deg":{"proximal":1,"medial":2.5,"distal":-3}}"#)
                .unwrap();
        assert_eq!(p.joint_deg, [1.0, 2.5, -3.0]);
        assert_eq!(p.axes, None);
        let p = parse_reconstructor_output(
            br#"{"poses":[{"status":"ok","joint_deg":{"proximal":0,"medial":1,"distal":2},
                 "axes":[{"direction":[1,0,0]},{"direction":[0,1,0]},{"direction":[0,0,1]}]}]}"#,
        )
        .unwrap();
        assert_eq!(
            p.axes,
            Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
        );
        let e = parse_reconstructor_output(b"hello").unwrap_err();
        assert!(e.contains("expected JSON"), "{e}");
        let e =
            parse_reconstructor_output(br#"{"joint_deg":{"proximal":"x","medial":1,"distal":2}}"#)
                .unwrap_err();
        assert!(e.contains("joint_deg.proximal"), "{e}");
        let e =
            parse_reconstructor_output(br#"{"joint_deg":{"proximal":1,"medial":2}}"#).unwrap_err();
        assert!(e.contains("joint_deg.distal: missing"), "{e}");
        let e =
            parse_reconstructor_output(br#"{"poses":[{"status":"failed","error":"few points"}]}"#)
                .unwrap_err();
        assert!(
            e.contains("did not reconstruct") && e.contains("few points"),
            "{e}"
        );
    }

    #[test]
    fn unknown_keys_are_named_in_either_shape() {
        let joints = r#"{"proximal":1,"medial":2,"distal":3}"#;
        for (text, key) in [
            (
                format!(r#"{{"joint_deg":{joints},"bogus":1}}"#),
                "unknown key `bogus` at the top",
            ),
            (
                format!(r#"{{"jointdeg":{joints}}}"#),
                "unknown key `jointdeg` at the top",
            ),
            (
                r#"{"joint_deg":{"proximal":1,"medial":2,"distal":3,"thumb":5}}"#.to_string(),
                "joint_deg: unknown key `thumb`",
            ),
            (
                format!(
                    r#"{{"joint_deg":{joints},"axes":[[1,0,0],[0,1,0],{{"direction":[0,0,1],"x":0}}]}}"#
                ),
                "axes[2]: unknown key `x`",
            ),
            (
                format!(r#"{{"poses":[{{"status":"ok","joint_deg":{joints}}}],"extra":0}}"#),
                "unknown key `extra` at the top",
            ),
            (
                format!(r#"{{"poses":[{{"status":"ok","joint_deg":{joints},"note":""}}]}}"#),
                "poses[0]: unknown key `note`",
            ),
        ] {
            let e = parse_reconstructor_output(text.as_bytes()).unwrap_err();
            assert!(e.contains(key), "{text}: {e}");
        }
        // Every key of a `digitus reconstruct --json` document is known.
        let doc = ReconstructDocument {
            finger: "f.toml".into(),
            instrument: "laser",
            method: FitMethod::default(),
            plane_normal: Some([0.0, 0.0, 1.0]),
            reference_pose: Some(0),
            poses: vec![PoseDocument::Ok {
                file: "p.ply".into(),
                joint_deg: Some(PerPhalanx::from_array([1.0, 2.0, 3.0])),
                axes: Phalanx::ALL
                    .iter()
                    .map(|&phalanx| AxisDocument {
                        phalanx,
                        start_mm: [0.0; 3],
                        end_mm: [1.0, 0.0, 0.0],
                        direction: [1.0, 0.0, 0.0],
                        radius_mm: 8.0,
                    })
                    .collect(),
                diagnostics: Box::new(FitDiagnostics {
                    method: FitMethod::default(),
                    points: [10; 3],
                    residual_rms_mm: [0.1; 3],
                    robust_sigma_mm: [0.1; 3],
                    off_surface_fraction: [0.0; 3],
                    coplanarity_mm: 0.0,
                    hinge_gap_mm: [0.0; 2],
                    band_points_removed: 0,
                    evaluations: 1,
                    converged: true,
                    termination: "converged".into(),
                    condition_number: 1.0,
                }),
                split: None,
            }],
        };
        let p =
            parse_reconstructor_output(serde_json::to_string(&doc).unwrap().as_bytes()).unwrap();
        assert_eq!(p.joint_deg, [1.0, 2.0, 3.0]);
    }
}
