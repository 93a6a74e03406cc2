//! The rerun SDK as digitus logs with it, under one name: `re_sdk` (recording streams, sinks,
//! blueprints, spawning a viewer) and `re_sdk_types` (archetypes at the root, `components`,
//! `datatypes`), as the `rerun` crate's `sdk` feature presents them.

pub use re_sdk::*;
pub use re_sdk_types::archetypes::*;
pub use re_sdk_types::components::TextLogLevel;
pub use re_sdk_types::datatypes::Quaternion;
pub use re_sdk_types::{components, datatypes};
