//! How the JSON documents are written.

use serde::Serialize;

/// `value` as indented JSON with the keys of every object in alphabetical order, at every
/// level (through `serde_json::Value`, whose maps are sorted). The documents written this way
/// (`reconstruct --json`, the dataset manifest, `truth --json`, the scan sidecar, the
/// reconstructor's geometry, `sensitivity.json`) have always listed their keys so; readers
/// may rely on it.
pub fn to_sorted_json_pretty<T: Serialize>(value: &T) -> String {
    let v = serde_json::to_value(value).expect("documents of plain values serialise");
    serde_json::to_string_pretty(&v).expect("a JSON value serialises")
}

/// [`to_sorted_json_pretty`] on one line.
pub fn to_sorted_json<T: Serialize>(value: &T) -> String {
    serde_json::to_value(value)
        .expect("documents of plain values serialise")
        .to_string()
}
