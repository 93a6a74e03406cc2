//! Studies through the run layer: a trial is a [`Run`] under the trial's own seed, and a study
//! is the library's study driver over such trials.

use super::nominal::nominal_truth;
use super::{Run, RunError};
use crate::instrument::LinkTemplates;
use crate::scenario::Scenario;
use crate::study::{
    StudyOutcome, StudyPlan, StudySummary, TrialRecord, TrialSink, drive_study, efficiency,
    summarize, trial_seed,
};

impl Run<'_> {
    /// Trial `index` of the study of this run's scenario: this run under the seed of the
    /// scenario's seed and `index` alone. A run that cannot be made is a failed trial.
    pub fn trial(&self, index: u64) -> TrialRecord {
        let seed = trial_seed(self.scenario.seed, index);
        match self.seed(seed).report_alone() {
            Ok(r) => TrialRecord::of(index, seed, &r),
            Err(e) => TrialRecord::failed(index, seed, e.to_string()),
        }
    }

    /// A study of such trials: the nominal sweep once (unless given), then the trials of
    /// `plan` not among `prior`, each handed to `sink` as it finishes; the summary of every
    /// record, in trial order.
    pub fn study(
        &self,
        plan: &StudyPlan,
        prior: Vec<TrialRecord>,
        sink: &dyn TrialSink,
    ) -> Result<StudySummary, RunError> {
        let simulated;
        let run = match self.nominal {
            Some(_) => *self,
            None => {
                simulated = nominal_truth(self.scenario)?;
                self.nominal(&simulated)
            }
        };
        // The links' hierarchies once for every trial (each trial refits them to its own
        // draw of the form error).
        let templates;
        let run = match run.links {
            Some(_) => run,
            None => {
                templates = LinkTemplates::from_scenario(self.scenario);
                run.links(&templates)
            }
        };
        let StudyOutcome { records, adaptive } = drive_study(plan, prior, sink, &|i| run.trial(i))?;
        let mut summary = summarize_study(self.scenario, &records);
        summary.adaptive = adaptive;
        Ok(summary)
    }
}

/// The summary of a study of `s` from its `records` (`study::summarize`), with the scanners'
/// efficiency against the Jacobian bound of trial 0's run (`scanner_bounds`; left out if that
/// run cannot be made). The same for any thread count, sharding or resumption.
pub fn summarize_study(s: &Scenario, records: &[TrialRecord]) -> StudySummary {
    let mut summary = summarize(s, records);
    if let Ok(bounds) = super::scanner_bounds(s) {
        summary.cramer_rao.jacobian = Some(efficiency(&summary.poses, &bounds));
    }
    summary
}
