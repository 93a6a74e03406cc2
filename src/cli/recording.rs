//! The rerun recording of a command: its sinks (DIR/recording.rrd unless `--no-rrd`, a viewer
//! started with `--spawn`, one reached with `--connect`), written atomically, and finished —
//! footer included — also on Ctrl-C.
//!
//! The file is written as `.recording.rrd.partial` beside its final name and renamed once the
//! stream is finished, so `recording.rrd` is always a complete recording.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, Once};
use std::time::Duration;

use anyhow::{Context, anyhow};
use rr::RecordingStream;

use super::Failure;
use digitus::report::rr;

#[derive(clap::Args, Clone, Debug, Default)]
pub(crate) struct RecordingArgs {
    /// Also stream to a rerun viewer started from PATH (`pip install rerun-sdk==0.36.3`).
    #[arg(long)]
    pub spawn: bool,
    /// Also stream to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy.
    #[arg(long, value_name = "URL")]
    pub connect: Option<String>,
    /// Do not write DIR/recording.rrd.
    #[arg(long)]
    pub no_rrd: bool,
}

/// How long a finish waits for a viewer to take what is still queued.
const VIEWER_TIMEOUT: Duration = Duration::from_secs(10);
/// How long it waits for the file (local disk: only a failing disk comes near it).
const FILE_TIMEOUT: Duration = Duration::from_secs(120);

type FileHandle = digitus::report::RrdWriterHandle<std::io::BufWriter<std::fs::File>>;

/// The file and the viewers are two streams of one recording (the same recording id): a
/// viewer that stops taking data applies backpressure to its stream only, so it can never
/// stall or cost the file.
struct Active {
    /// The file's stream, its writer, and its partial and final paths.
    file: Option<(RecordingStream, FileHandle, PathBuf, PathBuf)>,
    viewers: Option<RecordingStream>,
}

/// What finishing gave: the file written, and a warning about the viewers, if any.
struct Finished {
    file: Option<PathBuf>,
    warning: Option<String>,
}

impl Active {
    fn streams(&self) -> Vec<RecordingStream> {
        self.file
            .iter()
            .map(|f| f.0.clone())
            .chain(self.viewers.clone())
            .collect()
    }

    fn finish(self) -> anyhow::Result<Finished> {
        let mut warning = None;
        if let Some(rec) = self.viewers {
            match rec.flush_with_timeout(VIEWER_TIMEOUT) {
                Ok(()) => rec.disconnect(),
                Err(e) => {
                    warning = Some(format!(
                        "the viewer did not take the whole recording within {} s ({e}); the \
                         file has it all",
                        VIEWER_TIMEOUT.as_secs()
                    ));
                    // Its sink is blocked on the viewer: dropping it could wait for ever.
                    std::mem::forget(rec);
                }
            }
        }
        let file = match self.file {
            None => None,
            Some((rec, handle, partial, path)) => {
                // Flushing drains the batcher into the writer; then the footer, the rename.
                rec.flush_with_timeout(FILE_TIMEOUT)
                    .map_err(|e| anyhow!("writing {}: {e}", partial.display()))?;
                let f = handle
                    .finish()
                    .with_context(|| format!("writing {}", partial.display()))?;
                f.into_inner()
                    .map_err(|e| anyhow!("writing {}: {}", partial.display(), e.error()))?;
                std::fs::rename(&partial, &path).with_context(|| {
                    format!("renaming {} to {}", partial.display(), path.display())
                })?;
                rec.disconnect();
                Some(path)
            }
        };
        Ok(Finished { file, warning })
    }
}

/// The recording being written, for the Ctrl-C handler.
static ACTIVE: Mutex<Option<Active>> = Mutex::new(None);
static HANDLER: Once = Once::new();
/// Held while a recording is being finished, by the command or by the Ctrl-C handler: an
/// interrupt during the command's own final flush waits for it to end (footer and rename)
/// instead of exiting half-way.
static FINISHING: Mutex<()> = Mutex::new(());
/// A partial file created before its recording became the active one: removed if the command
/// ends (interrupted or failed) in between, so nothing half-written is left.
static PENDING: Mutex<Option<PathBuf>> = Mutex::new(None);

/// Removes the pending partial file, if there is one.
fn drop_pending() {
    if let Some(p) = PENDING.lock().ok().and_then(|mut p| p.take()) {
        let _ = std::fs::remove_file(p);
    }
}

fn install_handler() {
    HANDLER.call_once(|| {
        // Without a handler the default action of SIGINT still ends the process; a failure to
        // install one only costs the footer of an interrupted recording.
        let _ = ctrlc::set_handler(|| {
            if !finish_active("interrupted") {
                drop_pending();
                eprintln!("interrupted");
            }
            std::process::exit(130);
        });
    });
}

/// Finishes the active recording, if there is one, saying so on stderr after `why`; whether
/// there was one.
fn finish_active(why: &str) -> bool {
    let _finishing = FINISHING.lock();
    let Some(a) = ACTIVE.lock().ok().and_then(|mut a| a.take()) else {
        return false;
    };
    match a.finish() {
        Ok(f) => {
            if let Some(w) = f.warning {
                eprintln!("warning: {w}");
            }
            match f.file {
                Some(p) => eprintln!("{why}: finished {}", p.display()),
                None => eprintln!("{why}: recording finished"),
            }
        }
        Err(e) => eprintln!("{why}: {e:#}"),
    }
    true
}

/// Finishes a recording a command left unfinished (it failed on the way): what was logged is
/// kept, footer and all.
pub(crate) fn finish_abandoned() {
    finish_active("the command failed");
    drop_pending();
}

/// A recording in progress; [`Recording::finish`] ends it.
pub(crate) struct Recording {
    streams: Vec<RecordingStream>,
}

impl Recording {
    /// Logs through `f` into every stream (the file's, the viewers').
    pub(crate) fn each(
        &self,
        f: impl Fn(&RecordingStream) -> Result<(), digitus::report::ReportError>,
    ) -> Result<(), digitus::report::ReportError> {
        self.streams.iter().try_for_each(f)
    }

    /// Starts the recording `name` into `dir` and the viewers asked for, with `blueprint`;
    /// None when every sink is turned off.
    pub(crate) fn start(
        args: &RecordingArgs,
        dir: &Path,
        name: &str,
        blueprint: rr::blueprint::Blueprint,
    ) -> Result<Option<Recording>, Failure> {
        let input = |e: anyhow::Error| Failure::Input(e);
        let other = |e: anyhow::Error| Failure::Other(e);
        let mut viewer_sinks: Vec<Box<dyn rr::sink::LogSink>> = Vec::new();
        if let Some(url) = &args.connect {
            let uri: rr::external::re_uri::ProxyUri = url.parse().map_err(|e| {
                input(anyhow!(
                    "--connect {url}: expected a viewer's URL such as \
                     rerun+http://127.0.0.1:9876/proxy ({e})"
                ))
            })?;
            viewer_sinks.push(Box::new(rr::sink::GrpcSink::new(uri)));
        }
        if args.spawn {
            let opts = rr::SpawnOptions {
                // The viewer listens on every interface unless told otherwise.
                extra_args: vec!["--bind".into(), "127.0.0.1".into()],
                wait_for_bind: true,
                ..Default::default()
            };
            let info = rr::spawn(&opts).map_err(|e| {
                input(anyhow!(
                    "--spawn: could not start a rerun viewer from PATH ({e}); install one with \
                     `pip install rerun-sdk==0.36.3`"
                ))
            })?;
            let uri = format!("rerun+http://127.0.0.1:{}/proxy", info.port)
                .parse()
                .map_err(|e| other(anyhow!("viewer URL: {e}")))?;
            viewer_sinks.push(Box::new(rr::sink::GrpcSink::new(uri)));
        }
        let id = rr::external::re_log_types::RecordingId::random();
        let stream = |sinks: Vec<Box<dyn rr::sink::LogSink>>| -> Result<_, Failure> {
            let rec = rr::RecordingStreamBuilder::new(digitus::report::APPLICATION_ID)
                .recording_id(id.clone())
                .send_properties(true)
                .recording_name(name)
                .buffered()
                .context("starting the recording")
                .map_err(other)?;
            // The wall clock would be the only thing in the recording that differs between
            // two runs of one scenario and seed.
            rec.set_log_time_enabled(false);
            rec.set_sinks(sinks);
            blueprint
                .send(&rec, rr::blueprint::BlueprintActivation::default())
                .context("sending the blueprint")
                .map_err(other)?;
            Ok(rec)
        };
        let file = if args.no_rrd {
            None
        } else {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("creating {}", dir.display()))
                .map_err(other)?;
            let path = dir.join("recording.rrd");
            super::output::check_target(&path).map_err(other)?;
            // From here on an interrupt finishes the recording or removes its partial file.
            install_handler();
            // Created exclusively under a random name, kept (not removed on drop): it is
            // renamed to recording.rrd once its footer is written.
            let (f, partial) = super::output::temporary_beside(&path, ".partial")
                .map_err(other)?
                .into_parts();
            let partial = partial
                .keep()
                .with_context(|| format!("keeping {}", dir.display()))
                .map_err(other)?;
            if let Ok(mut p) = PENDING.lock() {
                *p = Some(partial.clone());
            }
            let (sink, handle) =
                digitus::report::rrd_writer(std::io::BufWriter::with_capacity(1 << 20, f))
                    .with_context(|| format!("writing {}", partial.display()))
                    .map_err(other)?;
            let rec = stream(vec![Box::new(sink)])?;
            Some((rec, handle, partial, dir.join("recording.rrd")))
        };
        let viewers = if viewer_sinks.is_empty() {
            None
        } else {
            Some(stream(viewer_sinks)?)
        };
        let active = Active { file, viewers };
        let streams = active.streams();
        if streams.is_empty() {
            return Ok(None);
        }
        install_handler();
        *ACTIVE
            .lock()
            .map_err(|_| other(anyhow!("recording lock")))? = Some(active);
        if let Ok(mut p) = PENDING.lock() {
            *p = None;
        }
        Ok(Some(Recording { streams }))
    }

    /// Ends the recording: the footer written, the file in place. Returns its path.
    pub(crate) fn finish(self) -> Result<Option<PathBuf>, Failure> {
        let _finishing = FINISHING.lock();
        drop(self.streams);
        let active = ACTIVE
            .lock()
            .map_err(|_| Failure::Other(anyhow!("recording lock")))?
            .take();
        match active {
            Some(a) => {
                let f = a.finish().map_err(Failure::Other)?;
                if let Some(w) = f.warning {
                    eprintln!("warning: {w}");
                }
                Ok(f.file)
            }
            None => Ok(None),
        }
    }
}
