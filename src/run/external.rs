//! An external reconstructor in place of the built-in pipeline: any program that reads one
//! pose's cloud and the finger's nominal geometry and prints the joint angles (the protocol and
//! its documents: [`crate::exchange`]'s `reconstruct` formats).
//!
//! digitus runs `CMD ARGS… CLOUD.ply GEOMETRY.json` once per pose. A program that exits
//! non-zero, outlasts the timeout or prints anything but one pose's estimate fails that pose,
//! with its standard error quoted; the other poses go on. How the poses' estimates become
//! angles: [`crate::reconstruct::estimate_angles`].

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use wait_timeout::ChildExt;

use crate::exchange::{PlyCloud, PlyEncoding, parse_reconstructor_output, write_ply};
use crate::reconstruct::{PoseCloud, PoseEstimate};

/// The command and its limits.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalReconstructor {
    /// The program and its arguments (the command line split as a POSIX shell would).
    pub argv: Vec<String>,
    pub timeout: Duration,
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
    ) -> Result<PoseEstimate, String> {
        let ply = dir.join(format!("pose_{pose:02}.ply"));
        let bytes = write_ply(
            &PlyCloud::of_pose(cloud, Vec::new()),
            PlyEncoding::BinaryLittleEndian,
        )
        .map_err(|e| e.to_string())?;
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
        parse_reconstructor_output(&stdout).map_err(|why| {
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
