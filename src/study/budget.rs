//! The error budget's arithmetic (JCGM 100 §8's form, by simulation as ISO/TS 15530-4 asks):
//! from the Monte-Carlo studies of its arms — every influence factor on, every one off, each
//! alone, each left out — with common random numbers (trial i of every arm is seeded from the
//! scenario's seed and i alone), per source and phalanx: each arm's bias, standard deviation
//! and RMS with its 95 % interval, each term's share of the mean square, and what the terms
//! alone do not add up to (their interaction). Which terms exist, and how each is switched off,
//! is the run layer's (`run::Influence`); this module sees names and summaries only.

use serde::{Deserialize, Serialize};

use super::distribution::Distribution;
use super::driver::Shard;
use super::summary::StudySummary;
use crate::{PerPhalanx, PerSource};

/// One arm's error, pooled over its trials and poses, degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmError {
    /// Mean error.
    pub bias_deg: f64,
    pub std_dev_deg: f64,
    pub rms_deg: f64,
    /// 95 % interval of the RMS.
    pub rms_ci95_deg: [f64; 2],
    /// Errors pooled (poses × trials that reconstructed).
    pub n: usize,
}

impl ArmError {
    fn of(d: &Distribution) -> ArmError {
        ArmError {
            bias_deg: d.mean,
            std_dev_deg: d.std_dev,
            rms_deg: d.rms,
            rms_ci95_deg: d.rms_ci95,
            n: d.n,
        }
    }

    fn mean_square(&self) -> f64 {
        self.rms_deg * self.rms_deg
    }
}

/// One term of a source and phalanx's budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TermBudget {
    pub term: String,
    /// The term alone (every other one off).
    pub alone: ArmError,
    /// Every term but this one.
    pub without: ArmError,
    /// The term alone's mean square above the all-off floor, as a share of the all-on mean
    /// square above it.
    pub share: f64,
}

/// A source and phalanx's budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhalanxBudget {
    pub all_on: ArmError,
    /// Every term off: what the method makes of a perfect finger seen perfectly.
    pub all_off: ArmError,
    pub terms: Vec<TermBudget>,
    /// The all-on mean square above the floor minus the terms' alone: their interaction (zero
    /// for terms whose errors are independent and add), deg².
    pub interaction_deg2: f64,
}

/// One influence factor the budget does not model, declared with why (ISO/TS 15530-4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Declared {
    pub factor: String,
    pub why: String,
}

/// `budget.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    pub scenario: String,
    pub seed: u64,
    pub trials_per_arm: usize,
    /// The terms budgeted, in the registry's order.
    pub terms: Vec<String>,
    /// Pooled over every pose and trial.
    pub error_deg: PerSource<PerPhalanx<Option<PhalanxBudget>>>,
    /// Pose by pose: the errors change along the sweep.
    pub poses: Vec<PoseBudget>,
    /// Every influence factor the registry declares and does not model.
    pub not_modelled: Vec<Declared>,
}

/// `budget-study.json`: a budget's folder (whole, or one shard of it), its arms' studies in
/// `arms/<arm>/`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BudgetStudy {
    pub terms: Vec<String>,
    pub trials_per_arm: usize,
    pub shard: Option<Shard>,
    /// The arms, in the order the budget reads them.
    pub arms: Vec<String>,
}

/// The studies of one budget's arms.
pub struct BudgetArms<'a> {
    pub all_on: &'a StudySummary,
    pub all_off: &'a StudySummary,
    /// Per term, in order: its name, the study of it alone, the study without it.
    pub terms: Vec<(String, &'a StudySummary, &'a StudySummary)>,
}

/// One pose's budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseBudget {
    pub motor_deg: f64,
    pub error_deg: PerSource<PerPhalanx<Option<PhalanxBudget>>>,
}

/// The budget of one source and phalanx from each arm's distribution (`pick`), None where an
/// arm has none.
fn phalanx_budget(
    arms: &BudgetArms,
    pick: impl Fn(&StudySummary) -> Option<ArmError>,
) -> Option<PhalanxBudget> {
    let all_on = pick(arms.all_on)?;
    let all_off = pick(arms.all_off)?;
    let floor = all_off.mean_square();
    let above = all_on.mean_square() - floor;
    let mut terms = Vec::with_capacity(arms.terms.len());
    let mut sum = 0.0;
    for (name, alone, without) in &arms.terms {
        let (alone, without) = (pick(alone)?, pick(without)?);
        let own = alone.mean_square() - floor;
        sum += own;
        terms.push(TermBudget {
            term: name.clone(),
            share: if above > 0.0 { own / above } else { 0.0 },
            alone,
            without,
        });
    }
    Some(PhalanxBudget {
        interaction_deg2: above - sum,
        all_on,
        all_off,
        terms,
    })
}

/// The budget of `arms`: pooled over the sweep, and pose by pose.
pub fn budget(arms: &BudgetArms, trials_per_arm: usize, not_modelled: Vec<Declared>) -> Budget {
    let error_deg = PerSource::from_fn(|src| {
        PerPhalanx::from_fn(|p| {
            phalanx_budget(arms, |s| s.error_deg[src][p].as_ref().map(ArmError::of))
        })
    });
    let poses = arms
        .all_on
        .poses
        .iter()
        .enumerate()
        .map(|(k, pose)| PoseBudget {
            motor_deg: pose.motor_deg,
            error_deg: PerSource::from_fn(|src| {
                PerPhalanx::from_fn(|p| {
                    phalanx_budget(arms, |s| {
                        s.poses.get(k)?.error_deg[src][p].as_ref().map(ArmError::of)
                    })
                })
            }),
        })
        .collect();
    Budget {
        scenario: arms.all_on.scenario.clone(),
        seed: arms.all_on.seed,
        trials_per_arm,
        terms: arms.terms.iter().map(|(n, _, _)| n.clone()).collect(),
        error_deg,
        poses,
        not_modelled,
    }
}
