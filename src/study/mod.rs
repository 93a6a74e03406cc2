//! Monte-Carlo studies: independent trials of the whole run — new physical runs, new noise —
//! each seeded from the scenario seed and its index alone, summarised per source, phalanx and
//! pose, with JCGM 101 §7.9's adaptive stopping rule, shards, resumption and parameter sweeps.
//!
//! Input: trial records (made by the run layer, [`crate::run::Run::trial`]). Output: the
//! records in trial order, handed to a [`TrialSink`] as each finishes, and a [`StudySummary`]
//! of any set of records. The driver ([`drive_study`]) decides which trials run; a study folder
//! on disk is `folder.rs`'s. This stage never prints.

mod adaptive;
mod budget;
mod crlb;
mod distribution;
mod driver;
mod error;
mod folder;
mod gate;
mod grid;
mod plan;
mod shards;
mod summary;
mod trial;

pub use adaptive::{AdaptiveQuantity, AdaptiveReport, adaptive_check};
pub use budget::{
    ArmError, Budget, BudgetArms, BudgetStudy, Declared, PhalanxBudget, PoseBudget, TermBudget,
    budget,
};
pub use crlb::{
    CramerRao, CramerRaoPhalanx, Efficiency, PoseBounds, ScannerBounds, cramer_rao, efficiency,
};
pub use distribution::{Distribution, distribution, quantile};
pub use driver::{MemorySink, Shard, StudyMode, StudyOutcome, StudyPlan, TrialSink, drive_study};
pub use error::StudyError;
pub use folder::{
    DIGITUS_VERSION, JsonlSink, StudyHeader, header_path, merge_records, read_header, read_records,
    records_jsonl, trials_path,
};
pub use gate::{GateInputs, GateNeeds, GateResult, evaluate_gates, gates_need};
pub use grid::{GridPoint, grid_points};
pub use plan::{ClusterPlan, Waves, shell_quote};
pub use shards::{MergedStudy, ShardFolder, merge_shards};
pub use summary::{PoseStats, StudySummary, summarize};
pub use trial::{TrialRecord, trial_seed};
