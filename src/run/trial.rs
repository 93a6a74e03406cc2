//! Studies through the run layer: a trial is a [`Run`] under the trial's own seed, and a study
//! is the library's study driver over such trials.

use super::nominal::nominal_truth;
use super::{Run, RunError};
use crate::study::{
    StudyOutcome, StudyPlan, StudySummary, TrialRecord, TrialSink, drive_study, summarize,
    trial_seed,
};

impl Run<'_> {
    /// Trial `index` of the study of this run's scenario: this run under the seed of the
    /// scenario's seed and `index` alone. A run that cannot be made is a failed trial.
    pub fn trial(&self, index: u64) -> TrialRecord {
        let seed = trial_seed(self.scenario.seed, index);
        match self.seed(seed).report() {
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
        let StudyOutcome { records, adaptive } = drive_study(plan, prior, sink, &|i| run.trial(i))?;
        let mut summary = summarize(self.scenario, &records);
        summary.adaptive = adaptive;
        Ok(summary)
    }
}
