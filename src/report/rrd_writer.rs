//! An uncompressed .rrd writer, as a rerun log sink over any `Write`.
//!
//! Why not rerun's `FileSink`: it always compresses with LZ4 (lz4_flex in its safe mode). A
//! recording is nearly all the scanners' noisy f32 coordinates, which LZ4 hardly shrinks, and
//! compressing them is the largest single cost of writing it (docs/performance.md), for a file
//! a few percent smaller. The encoding is rerun's own (`re_log_encoding::Encoder`, footer
//! included); only the compression is off.
//!
//! The sink encodes on the thread that feeds it (rerun's batcher thread), so logging stays
//! asynchronous. The writer is shared with a [`RrdWriterHandle`], whose `finish` writes the
//! footer and hands back the writer, reporting any write error on the way.

use std::io::Write;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use re_log_encoding::{Encoder, EncodingOptions};

use super::error::ReportError;
use super::rr::log::LogMsg;
use super::rr::sink::{LogSink, SinkFlushError};

struct Shared<W: Write> {
    encoder: Option<Encoder<W>>,
    /// The first error met while encoding (later messages are dropped).
    error: Option<String>,
}

/// The sink: give it to the recording stream.
pub struct RrdWriter<W: Write + Send + 'static> {
    shared: Arc<Mutex<Shared<W>>>,
}

/// The other end: finishes the file.
pub struct RrdWriterHandle<W: Write + Send + 'static> {
    shared: Arc<Mutex<Shared<W>>>,
}

fn err(e: impl std::fmt::Display) -> ReportError {
    ReportError::Recording(e.to_string())
}

/// A writer sink over `w` and its handle; writes the stream header at once.
pub fn rrd_writer<W: Write + Send + 'static>(
    w: W,
) -> Result<(RrdWriter<W>, RrdWriterHandle<W>), ReportError> {
    let encoder = Encoder::new_eager(
        re_build_info::CrateVersion::LOCAL,
        EncodingOptions::PROTOBUF_UNCOMPRESSED,
        w,
    )
    .map_err(err)?;
    let shared = Arc::new(Mutex::new(Shared {
        encoder: Some(encoder),
        error: None,
    }));
    Ok((
        RrdWriter {
            shared: shared.clone(),
        },
        RrdWriterHandle { shared },
    ))
}

impl<W: Write + Send + 'static> LogSink for RrdWriter<W> {
    fn send(&self, msg: LogMsg) {
        let Ok(mut s) = self.shared.lock() else {
            return;
        };
        if s.error.is_some() {
            return;
        }
        let result = match s.encoder.as_mut() {
            Some(e) => e.append(&msg).map(|_| ()),
            // Finished: what comes after the footer is not part of the recording.
            None => Ok(()),
        };
        if let Err(e) = result {
            s.error = Some(e.to_string());
        }
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        let Ok(mut s) = self.shared.lock() else {
            return Err(SinkFlushError::failed("recording writer lock poisoned"));
        };
        if let Some(e) = &s.error {
            return Err(SinkFlushError::failed(e.clone()));
        }
        match s.encoder.as_mut() {
            Some(e) => e
                .flush_blocking()
                .map_err(|e| SinkFlushError::failed(e.to_string())),
            None => Ok(()),
        }
    }
}

impl<W: Write + Send + 'static> RrdWriterHandle<W> {
    /// Writes the footer and returns the writer. Call after the stream was flushed: messages
    /// sent later are dropped.
    pub fn finish(self) -> Result<W, ReportError> {
        let mut s = self
            .shared
            .lock()
            .map_err(|_| err("writer lock poisoned"))?;
        if let Some(e) = s.error.take() {
            return Err(err(e));
        }
        let mut encoder = s.encoder.take().ok_or_else(|| err("already finished"))?;
        encoder.finish().map_err(err)?;
        let mut w = encoder.into_inner().map_err(err)?;
        w.flush().map_err(err)?;
        Ok(w)
    }
}
