//! Reading outside input with a bound: every file digitus reads is a regular file no larger
//! than the limit of its kind, so a device, a FIFO, `/dev/zero` or a runaway file is an error
//! that names the file, never a hang or an unbounded allocation.
//!
//! The limits are generous (tens to hundreds of times what paper.toml's files need) and listed
//! in the README's "Limits" section.

use std::fmt;
use std::io::Read;
use std::path::Path;

/// A kind of input file and the most bytes digitus reads of it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limit {
    /// What the file is, for messages ("scenario", "PLY cloud", …).
    pub what: &'static str,
    pub bytes: u64,
}

const MIB: u64 = 1 << 20;

/// A scenario file or one of its `extends` layers (paper.toml is about 20 kB).
pub const SCENARIO: Limit = Limit {
    what: "scenario",
    bytes: 4 * MIB,
};
/// A PLY cloud: 1 GiB is 40 million binary points (x, y, z as doubles and a label); a
/// paper.toml pose is about 110 000.
pub const PLY: Limit = Limit {
    what: "PLY cloud",
    bytes: 1024 * MIB,
};
/// A link's mesh (STL, OBJ, PLY with faces): 512 MiB is 10 million binary STL triangles;
/// paper.toml's as-built links are about 80 000 each.
pub const MESH: Limit = Limit {
    what: "mesh",
    bytes: 512 * MIB,
};
/// A JSON document read back: an estimates file, a dataset's truth or manifest, a study
/// header (a paper.toml dataset's truth is about 30 kB).
pub const DOCUMENT: Limit = Limit {
    what: "JSON document",
    bytes: 256 * MIB,
};
/// A CSV table: inclinometer readings, calibration targets.
pub const TABLE: Limit = Limit {
    what: "CSV table",
    bytes: 64 * MIB,
};
/// One line of a study's `trials.jsonl` (a paper.toml record is about 4 kB).
pub const RECORD_LINE: Limit = Limit {
    what: "trial record",
    bytes: 16 * MIB,
};
/// What an external reconstructor prints on standard output for one pose (an estimate is
/// well under 1 kB); its standard error is kept up to [`REPORT_STDERR`].
pub const REPORT_STDOUT: Limit = Limit {
    what: "reconstructor's output",
    bytes: 16 * MIB,
};
/// The part of an external reconstructor's standard error kept for its failure message.
pub const REPORT_STDERR: Limit = Limit {
    what: "reconstructor's standard error",
    bytes: MIB,
};

impl fmt::Display for Limit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.bytes.is_multiple_of(MIB) {
            write!(f, "{} MiB", self.bytes / MIB)
        } else {
            write!(f, "{} bytes", self.bytes)
        }
    }
}

/// The contents of `path`, a regular file of at most `limit.bytes`. The error says what the
/// file is instead (a directory, a FIFO, a device, too large); the caller adds the path.
pub fn read(path: &Path, limit: Limit) -> std::io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    regular(&meta, limit)?;
    if meta.len() > limit.bytes {
        return Err(too_large(limit, &format!("{} bytes", meta.len())));
    }
    let f = std::fs::File::open(path)?;
    // The length can change between the look and the read (or be 0 for files like /proc's):
    // read one byte past the limit to tell.
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    f.take(limit.bytes + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit.bytes {
        return Err(too_large(limit, "more"));
    }
    Ok(bytes)
}

/// As [`read`], as UTF-8 text.
pub fn read_text(path: &Path, limit: Limit) -> std::io::Result<String> {
    String::from_utf8(read(path, limit)?).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("expected UTF-8 text ({e})"),
        )
    })
}

/// An open file of `path` if it is a regular file, for readers that stream it.
pub fn open_regular(path: &Path, limit: Limit) -> std::io::Result<std::fs::File> {
    let f = std::fs::File::open(path)?;
    regular(&f.metadata()?, limit)?;
    Ok(f)
}

/// Reads from `r` until its end, keeping at most `limit.bytes`; returns the bytes kept and
/// whether more were there (which are read and dropped, so a writer on a pipe never blocks).
pub fn read_capped(mut r: impl Read, limit: Limit) -> (Vec<u8>, bool) {
    let mut kept = Vec::new();
    let mut chunk = [0u8; 64 * 1024];
    let mut over = false;
    loop {
        match r.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => {
                let room = (limit.bytes as usize).saturating_sub(kept.len());
                if n > room {
                    over = true;
                }
                kept.extend_from_slice(&chunk[..n.min(room)]);
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(_) => break,
        }
    }
    (kept, over)
}

fn regular(meta: &std::fs::Metadata, limit: Limit) -> std::io::Result<()> {
    if meta.is_file() {
        return Ok(());
    }
    let kind = kind_of(meta);
    Err(std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        format!("expected a regular file (a {}), found {kind}", limit.what),
    ))
}

fn too_large(limit: Limit, found: &str) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!(
            "expected a {} of at most {limit}, found {found}",
            limit.what
        ),
    )
}

/// What a file that is not a regular file is, in words.
pub fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_symlink() {
        "a symbolic link"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_file() {
        "a regular file"
    } else {
        "a special file"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: Limit = Limit {
        what: "test file",
        bytes: 16,
    };

    #[test]
    fn a_file_within_its_limit_is_read_whole() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a");
        std::fs::write(&p, b"0123456789abcdef").unwrap();
        assert_eq!(read(&p, TINY).unwrap(), b"0123456789abcdef");
    }

    #[test]
    fn a_file_over_its_limit_is_refused_with_the_limit() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a");
        std::fs::write(&p, [b'x'; 17]).unwrap();
        let e = read(&p, TINY).unwrap_err().to_string();
        assert!(
            e.contains("at most 16 bytes") && e.contains("17 bytes"),
            "{e}"
        );
    }

    #[test]
    fn special_files_are_refused_without_reading() {
        // /dev/zero never ends: read it whole and this test never finishes.
        let e = read(Path::new("/dev/zero"), SCENARIO)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("character device") && e.contains("scenario"),
            "{e}"
        );
        let dir = tempfile::tempdir().unwrap();
        let e = read(dir.path(), PLY).unwrap_err().to_string();
        assert!(e.contains("a directory"), "{e}");
    }

    #[test]
    fn a_capped_reader_drains_everything_and_keeps_the_limit() {
        let data = vec![7u8; 1000];
        let (kept, over) = read_capped(&data[..], TINY);
        assert_eq!((kept.len(), over), (16, true));
        let (kept, over) = read_capped(&data[..10], TINY);
        assert_eq!((kept.len(), over), (10, false));
    }
}
