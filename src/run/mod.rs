//! The run layer: the one place that drives the stages. A run acquires with every source (the
//! laser, the white light, the inclinometer's three mountings — each its own physical sweep),
//! reconstructs the scanners' poses with the built-in pipeline or an external program, and
//! hands the angles to scoring; a study ([`study`]) runs many such runs through the library's
//! study driver.
//!
//! Data flows one way: scenario → physics → instrument → reconstruct → score → study → report;
//! the stages never call each other's entry points, this layer does. Truth never reaches the
//! reconstruction: it is given the clouds (instrument frame) and the nominal finger only.
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let s = digitus::scenario::load_file(std::path::Path::new("scenarios/paper.toml"))?;
//! let report = digitus::run::Run::new(&s).seed(7).report()?;
//! println!("{:?}", report.summary.rms_error_deg.laser);
//! # Ok(())
//! # }
//! ```

mod acquire;
mod bound;
mod budget;
mod error;
mod external;
mod nominal;
mod trial;

pub use crate::Influence;
pub use acquire::{Acquisitions, LinkSource, ScannerRun, acquire, acquire_each};
pub use bound::scanner_bounds;
pub use budget::{budget_arms, budget_of, budget_terms, not_modelled};
pub use error::RunError;
pub use external::ExternalReconstructor;
pub use nominal::{NominalTruth, nominal_truth, truth_deg};
pub use trial::summarize_study;

use rayon::prelude::*;

use crate::exchange::{Geometry, to_sorted_json};
use crate::instrument::{LinkTemplates, Links};
use crate::reconstruct::{FittedAxis, NominalFinger, Pipeline, PoseCloud, estimate_angles};
use crate::report::{RunScene, ScannerScene};
use crate::scenario::Scenario;
use crate::score::{RunReport, SourceSweep, inclinometer_sweep, report_from};
use crate::{PerSource, Scanner};

/// One run of a scenario: what it is seeded with, and what it uses instead of the defaults. Build it with
/// [`Run::new`] and the setters, then ask for the [`report`](Run::report).
#[derive(Clone, Copy, Debug)]
pub struct Run<'a> {
    scenario: &'a Scenario,
    seed: u64,
    nominal: Option<&'a NominalTruth>,
    links: Option<&'a LinkTemplates>,
    reconstructor: Option<&'a ExternalReconstructor>,
}

/// A scanner's fitted axes per pose (None where the pose failed or has no axes), for the scene.
type Fits = Vec<Option<[FittedAxis; 3]>>;

impl<'a> Run<'a> {
    /// A run of `scenario` under its own seed, reconstructed by the built-in pipeline.
    pub fn new(scenario: &'a Scenario) -> Run<'a> {
        Run {
            scenario,
            seed: scenario.seed,
            nominal: None,
            links: None,
            reconstructor: None,
        }
    }

    /// Seeds the run's streams with `seed` instead of the scenario's.
    pub fn seed(mut self, seed: u64) -> Run<'a> {
        self.seed = seed;
        self
    }

    /// Uses the nominal finger's sweep already simulated (it depends on the scenario alone:
    /// a study simulates it once) instead of simulating it again.
    pub fn nominal(mut self, nominal: &'a NominalTruth) -> Run<'a> {
        self.nominal = Some(nominal);
        self
    }

    /// Makes the links from `templates`, made once for this run's scenario
    /// ([`LinkTemplates::from_scenario`]; a study makes them once for all trials), instead of
    /// building them: the same links.
    pub fn links(mut self, templates: &'a LinkTemplates) -> Run<'a> {
        self.links = Some(templates);
        self
    }

    /// Where this run's links come from.
    fn link_source(&self) -> LinkSource<'a> {
        match self.links {
            Some(t) => LinkSource::Templates(t),
            None => LinkSource::Scenario,
        }
    }

    /// Reconstructs the scanners' poses with an external program instead of the built-in
    /// pipeline.
    pub fn reconstructor(mut self, reconstructor: &'a ExternalReconstructor) -> Run<'a> {
        self.reconstructor = Some(reconstructor);
        self
    }

    /// Acquires, reconstructs and scores: the run, and when the scenario's instruments have
    /// systematic errors the same run without them, which prices them
    /// (`without_systematics_rms_error_deg`).
    pub fn report(&self) -> Result<RunReport, RunError> {
        self.execute_with_cost().map(|(report, _)| report)
    }

    /// The report of this run alone, without the run that prices its systematic errors: what
    /// a study's trial needs.
    pub(crate) fn report_alone(&self) -> Result<RunReport, RunError> {
        let s = self.scenario;
        let (acquired, nominal) = rayon::join(
            || acquire_each(s, &[s], self.seed, self.link_source()),
            || self.nominal_truth(),
        );
        let acquired = acquired.map(|mut each| each.swap_remove(0));
        self.execute(s, acquired?, &*nominal?)
            .map(|(report, _)| report)
    }

    /// The nominal finger's sweep: the one given, or simulated.
    fn nominal_truth(&self) -> Result<std::borrow::Cow<'a, NominalTruth>, RunError> {
        match self.nominal {
            Some(n) => Ok(std::borrow::Cow::Borrowed(n)),
            None => nominal_truth(self.scenario).map(std::borrow::Cow::Owned),
        }
    }

    /// The run and, when its scenario has systematic errors, the same run without them, its
    /// RMS errors into the report. The systematics draw on streams of their own, so the
    /// physics and the white noise are this run's (common random numbers): both are acquired
    /// together, from the same physical sweeps and the same rays ([`acquire_each`]).
    fn execute_with_cost(&self) -> Result<(RunReport, Scored), RunError> {
        let s = self.scenario;
        let off = acquire::without_systematics(s);
        let variants: &[&Scenario] = if has_systematics(s) { &[s, &off] } else { &[s] };
        // The acquisitions and the nominal sweep are independent: side by side.
        let (acquired, nominal) = rayon::join(
            || acquire_each(s, variants, self.seed, self.link_source()),
            || self.nominal_truth(),
        );
        let nominal = nominal?;
        let mut each = acquired?.into_iter();
        if variants.len() == 1 {
            let on = each
                .next()
                .unwrap_or_else(|| unreachable!("one acquisition"));
            return self.execute(s, on, &nominal);
        }
        let (on, without) = match (each.next(), each.next()) {
            (Some(on), Some(without)) => (on, without),
            _ => unreachable!("one acquisition a variant"),
        };
        let (on, without) = rayon::join(
            || self.execute(s, on, &nominal),
            || self.execute(&off, without, &nominal),
        );
        let ((mut report, scored), without) = (on?, without?.0);
        report.without_systematics_rms_error_deg = Some(without.summary.rms_error_deg);
        Ok((report, scored))
    }

    /// [`Run::report`], and what the run saw (clouds, fits, the true fingers) for the
    /// recording.
    pub fn report_and_scene(&self) -> Result<(RunReport, RunScene), RunError> {
        let (report, acquired) = self.execute_with_cost()?;
        let Scored { acquisitions, fits } = acquired;
        let Acquisitions {
            laser,
            white_light,
            inclinometer,
        } = acquisitions;
        let s = self.scenario;
        let scene = RunScene {
            laser: ScannerScene {
                frame: laser.frame,
                truth: laser.truth,
                clouds: laser.clouds,
                fits: fits.laser,
            },
            white_light: ScannerScene {
                frame: white_light.frame,
                truth: white_light.truth,
                clouds: white_light.clouds,
                fits: fits.white_light,
            },
            inclinometer: inclinometer.map(|r| r.sweep),
            finger: NominalFinger::from_scenario(s),
            paints: s.instruments.white_light.colours.to_vec(),
            links: Links::display_meshes(s, self.seed),
        };
        Ok((report, scene))
    }

    /// Reconstructs and scores `acquisitions`, made under this run's seed with the
    /// instruments of `s` (this run's scenario, or it without systematic errors).
    fn execute(
        &self,
        s: &Scenario,
        acquisitions: Acquisitions,
        nominal: &NominalTruth,
    ) -> Result<(RunReport, Scored), RunError> {
        let laser_pipeline = Pipeline::for_scanner(s, Scanner::Laser);
        let wl_pipeline = Pipeline::for_scanner(s, Scanner::WhiteLight);
        let a = &acquisitions;
        let (laser, white_light) = match self.reconstructor {
            None => (
                scanner(&a.laser, &laser_pipeline),
                scanner(&a.white_light, &wl_pipeline),
            ),
            Some(ext) => (
                external_scanner(s, &a.laser, Scanner::Laser, ext)?,
                external_scanner(s, &a.white_light, Scanner::WhiteLight, ext)?,
            ),
        };
        // Scored against the finger without the sensor's mass: its loading is its error.
        let mount_truth = a.inclinometer.as_ref().map(|r| truth_deg(&r.unloaded));
        let inclinometer = inclinometer_sweep(
            a.inclinometer.as_ref().map(|r| r.readings_deg.as_slice()),
            mount_truth.as_ref().map(Vec::as_slice),
        );
        let ((laser, laser_fits), (white_light, wl_fits)) = (laser, white_light);
        let mut report = report_from(
            s,
            self.seed,
            PerSource {
                laser,
                white_light,
                inclinometer,
            },
            &nominal.joint_deg(),
        );
        report.estimates = self
            .reconstructor
            .map(|e| format!("reconstructor: {}", e.argv.join(" ")));
        let fits = ScannerFits {
            laser: laser_fits,
            white_light: wl_fits,
        };
        Ok((report, Scored { acquisitions, fits }))
    }
}

/// Whether any instrument of `s` has a systematic error on.
fn has_systematics(s: &Scenario) -> bool {
    let i = &s.instruments;
    let a = &i.inclinometer.accelerometer;
    !i.laser.systematics.is_off()
        || !i.white_light.systematics.is_off()
        || (a.axes != crate::scenario::SensingAxes::None
            && (a.bias_mg != 0.0
                || a.scale_ppm != 0.0
                || a.cross_axis_percent != 0.0
                || a.drift_mg_per_k != 0.0))
}

/// What [`Run::execute`] keeps for the scene.
struct Scored {
    acquisitions: Acquisitions,
    fits: ScannerFits,
}

struct ScannerFits {
    laser: Fits,
    white_light: Fits,
}

/// One scanner's sweep through the built-in pipeline.
fn scanner(acquired: &ScannerRun, pipeline: &Pipeline<'_>) -> (SourceSweep, Fits) {
    let sweep = pipeline.sweep(&acquired.clouds);
    let fits = sweep
        .poses
        .iter()
        .map(|p| p.fit.as_ref().ok().map(|f| f.axes.clone()))
        .collect();
    let angles = sweep
        .poses
        .iter()
        .enumerate()
        .map(|(k, p)| match &p.fit {
            Err(e) => Err(e.to_string()),
            Ok(_) => sweep
                .angles
                .as_ref()
                .and_then(|a| a.joint_deg[k])
                .ok_or_else(|| "no angles".to_string()),
        })
        .collect();
    let points = sweep
        .poses
        .iter()
        .map(|p| p.split.map(|s| s.points))
        .collect();
    (
        SourceSweep {
            angles,
            truth_deg: truth_deg(&acquired.truth),
            points,
        },
        fits,
    )
}

/// The nominal geometry handed to an external reconstructor.
pub fn geometry(s: &Scenario, instrument: Scanner) -> Geometry {
    let f = NominalFinger::from_scenario(s);
    Geometry {
        instrument: instrument.name(),
        radius_mm: f.radius_mm,
        length_mm: f.length_mm,
        paints: s.instruments.white_light.colours.to_vec(),
    }
}

/// One scanner's sweep through an external program, pose by pose, in a temporary folder that
/// holds each pose's cloud and the geometry.
fn external_scanner(
    s: &Scenario,
    acquired: &ScannerRun,
    instrument: Scanner,
    ext: &ExternalReconstructor,
) -> Result<(SourceSweep, Fits), RunError> {
    let io = |e: std::io::Error| RunError::Reconstructor(e.to_string());
    let dir = tempfile::Builder::new()
        .prefix("digitus-reconstructor-")
        .tempdir()
        .map_err(io)?;
    let geometry_path = dir.path().join("geometry.json");
    std::fs::write(&geometry_path, to_sorted_json(&geometry(s, instrument))).map_err(io)?;
    let clouds: &[PoseCloud] = &acquired.clouds;
    let results: Vec<_> = clouds
        .par_iter()
        .with_max_len(1)
        .enumerate()
        .map(|(k, c)| ext.pose(c, k, &geometry_path, dir.path()))
        .collect();
    Ok((
        SourceSweep {
            angles: estimate_angles(&results),
            truth_deg: truth_deg(&acquired.truth),
            points: vec![None; clouds.len()],
        },
        vec![None; clouds.len()],
    ))
}
