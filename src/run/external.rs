//! An external reconstructor in place of the built-in pipeline: any program that reads one
//! pose's cloud and the finger's nominal geometry and prints the joint angles (the protocol and
//! its documents: [`crate::exchange`]'s `reconstruct` formats).
//!
//! digitus runs `CMD ARGS… CLOUD.ply GEOMETRY.json` once per pose. A program that exits
//! non-zero, outlasts the timeout or prints anything but one pose's estimate fails that pose,
//! with its standard error quoted; the other poses go on. How the poses' estimates become
//! angles: [`crate::reconstruct::estimate_angles`].

use std::io::Read;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::Duration;

use wait_timeout::ChildExt;

use crate::exchange::{PlyCloud, PlyEncoding, parse_reconstructor_output, write_ply};
use crate::input;
use crate::reconstruct::{PoseCloud, PoseEstimate};

/// How long the pipes may stay open once the program's process group has ended.
const PIPE_GRACE: Duration = Duration::from_secs(2);

/// A thread reading `pipe` to its end, keeping at most `limit`; the receiver gets the bytes
/// kept and whether there were more.
fn drain(
    pipe: Option<impl Read + Send + 'static>,
    limit: input::Limit,
) -> Receiver<(Vec<u8>, bool)> {
    let (send, receive) = channel();
    std::thread::spawn(move || {
        let got = pipe.map_or((Vec::new(), false), |p| input::read_capped(p, limit));
        let _ = send.send(got);
    });
    receive
}

/// Ends the process group `pgid` (the program and whatever it started), if any of it is left.
fn end_group(pgid: u32) {
    let Ok(pgid) = libc::pid_t::try_from(pgid) else {
        return;
    };
    // SAFETY: kill(2) with a negative pid signals the group of that id; it touches no memory.
    // The group is the one `process_group(0)` made for the child, whose id it has.
    unsafe {
        libc::kill(-pgid, libc::SIGKILL);
    }
}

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
        // The program and everything it starts form one process group, ended as a whole once
        // the program has exited or run out of time: a child left behind holding the pipes
        // would otherwise keep the readers (and digitus) waiting.
        let mut child = Command::new(&self.argv[0])
            .args(&self.argv[1..])
            .arg(&ply)
            .arg(geometry)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0)
            .spawn()
            .map_err(|e| format!("`{}`: cannot start: {e}", self.argv[0]))?;
        // Drain both pipes while waiting, so a talkative program cannot block on a full pipe;
        // each keeps at most its limit.
        let out_reader = drain(child.stdout.take(), input::REPORT_STDOUT);
        let err_reader = drain(child.stderr.take(), input::REPORT_STDERR);
        let waited = child.wait_timeout(self.timeout);
        end_group(child.id());
        let status = match waited.map_err(|e| e.to_string())? {
            Some(status) => status,
            None => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!(
                    "`{}` did not finish within {} s and was stopped",
                    self.argv[0],
                    self.timeout.as_secs_f64()
                ));
            }
        };
        let _ = child.wait();
        // The group is gone, so the pipes close; a process that left the group (setsid) and
        // still holds them is not waited for.
        let (stdout, stdout_over) = out_reader
            .recv_timeout(PIPE_GRACE)
            .map_err(|_| format!("`{}` exited but its output stayed open", self.argv[0]))?;
        let (stderr, _) = err_reader.recv_timeout(PIPE_GRACE).unwrap_or_default();
        if stdout_over {
            return Err(format!(
                "`{}` printed more than {} on standard output; expected one pose's estimate",
                self.argv[0],
                input::REPORT_STDOUT
            ));
        }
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
