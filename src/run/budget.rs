//! The influence factors of the error budget, one registry: each a named term, what it
//! perturbs, and how it is switched off in a scenario; the factors digitus does not model,
//! declared with why. A term added later (instrument systematics, tendon friction) is a name in
//! [`Influence`] (the vocabulary, so that scenarios can gate it) and its switch here, nowhere
//! else. [`Run::budget`] runs the budget's arms (all on, all off, each
//! alone, each left out: 2T + 2 studies for T terms) with common random numbers.

use super::{Run, RunError};
use crate::scenario::{AsBuilt, PinFit, Scenario, Variation};
use crate::study::{
    Budget, BudgetArms, Declared, MemorySink, StudyMode, StudyPlan, StudySummary, budget,
};
use crate::{Influence, Phalanx};

impl Influence {
    /// The scenario keys the term perturbs, as `budget` prints them.
    pub fn perturbs(self) -> &'static str {
        match self {
            Influence::Repeatability => {
                "[variation] servo_error_deg, friction_spread, channel_friction_spread, tendon_slack_mm, encoder_pulses_per_rev"
            }
            Influence::AsBuilt => "[phalanges.*] as_built, mesh, pin",
            Influence::LaserNoise => {
                "[instruments.laser] range_noise_mm, outlier_fraction, frame_jitter_*"
            }
            Influence::WhiteLightNoise => {
                "[instruments.white_light] range_noise_mm, outlier_fraction, frame_jitter_*"
            }
            Influence::Segmentation => {
                "[instruments.white_light] colour_noise, background_fraction"
            }
            Influence::InclinometerSensor => {
                "[instruments.inclinometer] noise_deg, bias_deg, misalignment_deg, mounting_offset_deg, resolution_deg"
            }
            Influence::InclinometerLoading => "[instruments.inclinometer] mass_g, cable_torque_nmm",
            Influence::LaserSystematics => "[instruments.laser.systematics] every term",
            Influence::WhiteLightSystematics => "[instruments.white_light.systematics] every term",
            Influence::InclinometerSystematics => {
                "[instruments.inclinometer.accelerometer] bias_mg, scale_ppm, cross_axis_percent, drift_mg_per_k"
            }
        }
    }

    /// Switches the term off in `s`: every key it perturbs at its nominal value.
    pub fn switch_off(self, s: &mut Scenario) {
        match self {
            // The encoder's quantisation too: where in a count the shaft stops is drawn per
            // pose and run.
            Influence::Repeatability => s.variation = Variation::none(),
            Influence::AsBuilt => {
                for p in Phalanx::ALL {
                    let g = &mut s.phalanges[p];
                    g.as_built = AsBuilt::default();
                    g.mesh = None;
                    g.pin = PinFit::default();
                }
            }
            Influence::LaserNoise => {
                let l = &mut s.instruments.laser;
                l.range_noise_mm = 0.0;
                l.outlier_fraction = 0.0;
                l.frame_jitter_deg = 0.0;
                l.frame_jitter_mm = 0.0;
            }
            Influence::WhiteLightNoise => {
                let w = &mut s.instruments.white_light;
                w.range_noise_mm = 0.0;
                w.outlier_fraction = 0.0;
                w.frame_jitter_deg = 0.0;
                w.frame_jitter_mm = 0.0;
            }
            Influence::Segmentation => {
                let w = &mut s.instruments.white_light;
                w.colour_noise = 0.0;
                w.background_fraction = 0.0;
            }
            Influence::InclinometerSensor => {
                let c = &mut s.instruments.inclinometer;
                c.noise_deg = 0.0;
                c.bias_deg = 0.0;
                c.misalignment_deg = 0.0;
                c.mounting_offset_deg = crate::PerPhalanx::default();
                c.resolution_deg = 0.0;
            }
            Influence::InclinometerLoading => {
                let c = &mut s.instruments.inclinometer;
                c.mass_g = 0.0;
                c.cable_torque_nmm = 0.0;
            }
            Influence::LaserSystematics => {
                s.instruments.laser.systematics = Default::default();
            }
            Influence::WhiteLightSystematics => {
                s.instruments.white_light.systematics = Default::default();
            }
            // The accelerometer's noise is white, not systematic: it stays.
            Influence::InclinometerSystematics => {
                let a = &mut s.instruments.inclinometer.accelerometer;
                a.bias_mg = 0.0;
                a.scale_ppm = 0.0;
                a.cross_axis_percent = 0.0;
                a.drift_mg_per_k = 0.0;
            }
        }
    }
}

/// The influence factors digitus does not model (yet), with why: the budget's declaration.
pub fn not_modelled() -> Vec<Declared> {
    [
        (
            "folds within one body",
            "the laser stripe's error where it straddles a fold of one body's surface (a flat end meeting the cylinder): not modelled (its edges between bodies and off a surface are)",
        ),
        (
            "tendon creep",
            "the tendon's slow stretch under a held load: not modelled. Channel and load-dependent pin friction, the elastic tendon and the servo's backlash are in the truth where the scenario sets them (each source is scored against the finger as they left it), so they enter no term",
        ),
        (
            "temperature",
            "thermal expansion of the links and the scanners' drift: not modelled (the inclinometer's bias drift is, at a temperature per mounting)",
        ),
        (
            "the operator",
            "where the operator crops each laser cloud (a fixed band at each hinge) and places the instruments: fixed by the scenario",
        ),
    ]
    .into_iter()
    .map(|(f, w)| Declared {
        factor: f.into(),
        why: w.into(),
    })
    .collect()
}

/// `s` with every term of `off` switched off.
fn with_off(s: &Scenario, off: &[Influence]) -> Scenario {
    let mut s = s.clone();
    for t in off {
        t.switch_off(&mut s);
    }
    s
}

/// `terms` in the registry's order, each once.
pub fn budget_terms(terms: &[Influence]) -> Vec<Influence> {
    let mut terms = terms.to_vec();
    terms.sort();
    terms.dedup();
    terms
}

/// The budget's arms, each a name (its study folder's) and its scenario, in the order
/// [`budget_of`] reads their studies: `all_on`, `all_off`, then per term `<term>_alone` and
/// `<term>_without`. `terms` as [`budget_terms`] gives them.
pub fn budget_arms(s: &Scenario, terms: &[Influence]) -> Vec<(String, Scenario)> {
    let mut arms = vec![
        ("all_on".to_string(), s.clone()),
        ("all_off".to_string(), with_off(s, terms)),
    ];
    for t in terms {
        let others: Vec<Influence> = terms.iter().copied().filter(|u| u != t).collect();
        arms.push((format!("{}_alone", t.name()), with_off(s, &others)));
        arms.push((format!("{}_without", t.name()), with_off(s, &[*t])));
    }
    arms
}

/// The budget of `terms` from its arms' studies, in [`budget_arms`]'s order.
pub fn budget_of(terms: &[Influence], studies: &[StudySummary], trials: usize) -> Budget {
    let arms = BudgetArms {
        all_on: &studies[0],
        all_off: &studies[1],
        terms: terms
            .iter()
            .enumerate()
            .map(|(k, t)| {
                (
                    t.name().to_string(),
                    &studies[2 + 2 * k],
                    &studies[3 + 2 * k],
                )
            })
            .collect(),
    };
    budget(&arms, trials, not_modelled())
}

impl Run<'_> {
    /// The error budget of `terms` over `trials` trials an arm, on the current rayon pool:
    /// 2T + 2 studies, trial i of each seeded from this run's seed and i alone.
    pub fn budget(&self, terms: &[Influence], trials: usize) -> Result<Budget, RunError> {
        let terms = budget_terms(terms);
        let plan = StudyPlan {
            mode: StudyMode::Fixed { trials },
            shard: None,
        };
        let mut studies = Vec::new();
        for (_, arm) in budget_arms(self.scenario, &terms) {
            let mut run = Run::new(&arm).seed(self.seed);
            if let Some(r) = self.reconstructor {
                run = run.reconstructor(r);
            }
            studies.push(run.study(&plan, Vec::new(), &MemorySink::new())?);
        }
        Ok(budget_of(&terms, &studies, trials))
    }
}
