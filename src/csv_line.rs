//! The line of the file a CSV record starts on, for messages. The `csv` crate's
//! `Position::line` is off after blank lines (it skips them, but the first record after one
//! reports the blank's line: BurntSushi/rust-csv#208); the byte offset is used instead.

/// The line (from 1) of the record at `position` in `bytes`: the first line at or after its
/// byte offset that is not blank.
pub(crate) fn line(bytes: &[u8], position: &csv::Position) -> u64 {
    let mut at = (position.byte() as usize).min(bytes.len());
    while at < bytes.len() && matches!(bytes[at], b'\n' | b'\r') {
        at += 1;
    }
    1 + bytes[..at].iter().filter(|&&b| b == b'\n').count() as u64
}

#[cfg(test)]
mod tests {
    #[test]
    fn blank_lines_count() {
        let text = b"a,b\n1,2\n\n\r\n3,4\n5,6\n";
        let mut r = csv::Reader::from_reader(&text[..]);
        let lines: Vec<u64> = r
            .records()
            .map(|rec| super::line(text, rec.unwrap().position().unwrap()))
            .collect();
        assert_eq!(lines, [2, 5, 6]);
    }
}
