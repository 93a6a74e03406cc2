//! An external reconstructor in place of the built-in pipeline: any program that reads one
//! pose's cloud and the finger's nominal geometry and prints the joint angles.
//!
//! Protocol. digitus runs `CMD ARGS… CLOUD.ply GEOMETRY.json` once per pose, where CLOUD.ply
//! is the pose's cloud in the formats of `digitus scan` (laser: `x y z label`, white light:
//! `x y z red green blue`, mm, instrument frame) and GEOMETRY.json is
//! `{"instrument":…, "radius_mm":[p,m,d], "length_mm":[p,m,d], "paints":[[r,g,b],…]}`.
//! The program prints on standard output either
//! `{"joint_deg":{"proximal":…,"medial":…,"distal":…}, "axes":[[x,y,z],[…],[…]]}` (`axes`
//! optional: the three axis directions, base to tip, instrument frame), or the output of
//! `digitus reconstruct --json` for that one file. The proximal angle needs the sweep's
//! reference pose, which one call cannot see. When every pose gives `axes`, all three angles
//! are read from them exactly as from the built-in pipeline's axes (about the finger plane of
//! the whole sweep, the proximal one from the reference pose's proximal axis); otherwise they
//! are `joint_deg`, its proximal angle (against any fixed reference the program likes) less
//! the reference pose's value. A program
//! that exits non-zero, outlasts the timeout or prints anything else fails that pose, with its
//! standard error quoted; the other poses go on.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use serde_json::Value;
use wait_timeout::ChildExt;

use super::pose_cloud::PoseCloud;
use crate::instrument::{PlyCloud, write_ply};

/// The command and its limits.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalReconstructor {
    /// The program and its arguments (the command line split as a POSIX shell would).
    pub argv: Vec<String>,
    pub timeout: Duration,
}

/// What the program said of one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExternalPose {
    pub joint_deg: [f64; 3],
    pub axes: Option<[[f64; 3]; 3]>,
}

impl ExternalReconstructor {
    /// From a command line such as `python3 my_fit.py --fast`.
    pub fn parse(command: &str, timeout: Duration) -> Result<ExternalReconstructor, String> {
        let argv = shlex::split(command)
            .filter(|a| !a.is_empty())
            .ok_or_else(|| format!("`{command}`: expected a command line (unbalanced quotes?)"))?;
        Ok(ExternalReconstructor { argv, timeout })
    }

    /// Runs the program on one pose: `cloud` is written to `dir/pose_KK.ply`.
    pub fn pose(
        &self,
        cloud: &PoseCloud,
        pose: usize,
        geometry: &Path,
        dir: &Path,
    ) -> Result<ExternalPose, String> {
        let ply = dir.join(format!("pose_{pose:02}.ply"));
        let bytes = write_ply(&ply_of(cloud), false).map_err(|e| e.to_string())?;
        std::fs::write(&ply, bytes).map_err(|e| format!("{}: {e}", ply.display()))?;
        let mut child = Command::new(&self.argv[0])
            .args(&self.argv[1..])
            .arg(&ply)
            .arg(geometry)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("`{}`: cannot start: {e}", self.argv[0]))?;
        // Drain both pipes while waiting, so a talkative program cannot block on a full pipe.
        let mut out_pipe = child.stdout.take().expect("piped");
        let mut err_pipe = child.stderr.take().expect("piped");
        let out_reader = std::thread::spawn(move || {
            let mut s = Vec::new();
            let _ = out_pipe.read_to_end(&mut s);
            s
        });
        let err_reader = std::thread::spawn(move || {
            let mut s = Vec::new();
            let _ = err_pipe.read_to_end(&mut s);
            s
        });
        let status = match child
            .wait_timeout(self.timeout)
            .map_err(|e| e.to_string())?
        {
            Some(status) => status,
            None => {
                let _ = child.kill();
                let _ = child.wait();
                // The readers are left to finish on their own: a grandchild the program
                // started may hold its pipes open for longer.
                return Err(format!(
                    "`{}` did not finish within {} s and was stopped",
                    self.argv[0],
                    self.timeout.as_secs_f64()
                ));
            }
        };
        let stdout = out_reader.join().unwrap_or_default();
        let stderr = err_reader.join().unwrap_or_default();
        if !status.success() {
            return Err(format!(
                "`{}` failed ({status}){}",
                self.argv[0],
                quote(&stderr)
            ));
        }
        parse_output(&stdout).map_err(|why| {
            format!(
                "`{}` printed no usable angles: {why}{}",
                self.argv[0],
                quote(&stderr)
            )
        })
    }
}

fn quote(stderr: &[u8]) -> String {
    let s = String::from_utf8_lossy(stderr);
    let s = s.trim();
    if s.is_empty() {
        return String::new();
    }
    let tail: String = s
        .chars()
        .rev()
        .take(600)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    format!("; its stderr: {tail}")
}

fn ply_of(cloud: &PoseCloud) -> PlyCloud {
    match cloud {
        PoseCloud::Labelled(c) => PlyCloud {
            points: c.iter().flatten().copied().collect(),
            labels: Some(
                c.iter()
                    .enumerate()
                    .flat_map(|(j, v)| std::iter::repeat_n(j as i32, v.len()))
                    .collect(),
            ),
            colours: None,
            comments: Vec::new(),
        },
        PoseCloud::Coloured { points, colours } => PlyCloud {
            points: points.clone(),
            labels: None,
            colours: Some(colours.clone()),
            comments: Vec::new(),
        },
    }
}

fn number(v: &Value, what: &str) -> Result<f64, String> {
    v.as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("{what}: expected a finite number, found {v}"))
}

fn vector(v: &Value, what: &str) -> Result<[f64; 3], String> {
    let v = v.get("direction").unwrap_or(v);
    let a = v
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| format!("{what}: expected [x, y, z], found {v}"))?;
    Ok([
        number(&a[0], what)?,
        number(&a[1], what)?,
        number(&a[2], what)?,
    ])
}

/// `{"proximal":…,"medial":…,"distal":…}`, degrees.
pub fn joint_deg_of(v: &Value, what: &str) -> Result<[f64; 3], String> {
    if !v.is_object() {
        return Err(format!(
            "{what}: expected {{\"proximal\":…, \"medial\":…, \"distal\":…}}, found {v}"
        ));
    }
    let get = |k: &str| {
        v.get(k)
            .ok_or_else(|| format!("{what}.{k}: missing"))
            .and_then(|x| number(x, &format!("{what}.{k}")))
    };
    Ok([get("proximal")?, get("medial")?, get("distal")?])
}

/// The program's standard output: one pose's angles, in either accepted shape.
fn parse_output(stdout: &[u8]) -> Result<ExternalPose, String> {
    let text = String::from_utf8_lossy(stdout);
    let v: Value = serde_json::from_str(text.trim()).map_err(|e| {
        format!(
            "expected JSON ({e}); it printed `{}`",
            text.trim().chars().take(200).collect::<String>()
        )
    })?;
    // `digitus reconstruct --json` of one file.
    let pose = match v.get("poses") {
        Some(p) => {
            let p = p
                .as_array()
                .filter(|a| a.len() == 1)
                .ok_or("poses: expected exactly one pose")?;
            let p = &p[0];
            if let Some(status) = p.get("status").and_then(Value::as_str)
                && status != "ok"
            {
                let why = p.get("error").map(|e| e.to_string()).unwrap_or_default();
                return Err(format!("the pose did not reconstruct: {status} {why}"));
            }
            p.clone()
        }
        None => v,
    };
    let joint_deg = joint_deg_of(
        pose.get("joint_deg").ok_or("joint_deg: missing")?,
        "joint_deg",
    )?;
    let axes = match pose.get("axes") {
        None | Some(Value::Null) => None,
        Some(a) => {
            let a = a
                .as_array()
                .filter(|a| a.len() == 3)
                .ok_or("axes: expected three axes (proximal, medial, distal)")?;
            Some([
                vector(&a[0], "axes[0]")?,
                vector(&a[1], "axes[1]")?,
                vector(&a[2], "axes[2]")?,
            ])
        }
    };
    Ok(ExternalPose { joint_deg, axes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_output_shapes_are_read_and_nonsense_is_named() {
        let p = parse_output(br#"{"joint_deg":{"proximal":1,"medial":2.5,"distal":-3}}"#).unwrap();
        assert_eq!(p.joint_deg, [1.0, 2.5, -3.0]);
        assert_eq!(p.axes, None);
        let p = parse_output(
            br#"{"poses":[{"status":"ok","joint_deg":{"proximal":0,"medial":1,"distal":2},
                 "axes":[{"direction":[1,0,0]},{"direction":[0,1,0]},{"direction":[0,0,1]}]}]}"#,
        )
        .unwrap();
        assert_eq!(
            p.axes,
            Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
        );
        let e = parse_output(b"hello").unwrap_err();
        assert!(e.contains("expected JSON"), "{e}");
        let e =
            parse_output(br#"{"joint_deg":{"proximal":"x","medial":1,"distal":2}}"#).unwrap_err();
        assert!(e.contains("joint_deg.proximal"), "{e}");
        let e = parse_output(br#"{"joint_deg":{"proximal":1,"medial":2}}"#).unwrap_err();
        assert!(e.contains("joint_deg.distal: missing"), "{e}");
    }
}
