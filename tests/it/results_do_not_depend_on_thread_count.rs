//! Every parallel part of digitus (calibration starts, instrument poses, reconstructed poses)
//! gives bit-identical results on one thread and on several.

use crate::common;

use digitus::instrument::{acquire_laser, acquire_white_light};
use digitus::physics::{TargetCurves, calibrate};

fn on_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn instrument_scans_are_identical_on_one_and_two_threads() {
    let s = common::paper();
    let poses = [0, 5, 10];
    let bits = |n: usize| {
        on_threads(n, || {
            let l = acquire_laser(&s, 3, Some(&poses)).unwrap();
            let w = acquire_white_light(&s, 3, Some(&poses)).unwrap();
            let mut v: Vec<u64> = l
                .scans
                .iter()
                .flat_map(|sc| {
                    sc.clouds
                        .iter()
                        .flatten()
                        .flat_map(|p| p.to_array().map(f64::to_bits))
                })
                .collect();
            v.extend(w.scans.iter().flat_map(|sc| {
                sc.points
                    .iter()
                    .flat_map(|p| p.to_array().map(f64::to_bits))
            }));
            v.extend(w.scans.iter().flat_map(|sc| {
                sc.colours
                    .iter()
                    .map(|c| u64::from_le_bytes([c[0], c[1], c[2], 0, 0, 0, 0, 0]))
            }));
            v
        })
    };
    assert_eq!(bits(1), bits(2));
}

#[test]
fn calibration_is_identical_on_one_and_two_threads() {
    let s = common::paper();
    let target = TargetCurves::sample(0.0, 180.0, 6.0, digitus::paper::table1_deg);
    let run = |n: usize| on_threads(n, || calibrate(&s, &target, 3, 1).unwrap());
    let (a, b) = (run(1), run(2));
    assert_eq!(
        a.attempt_costs
            .iter()
            .map(|c| c.to_bits())
            .collect::<Vec<_>>(),
        b.attempt_costs
            .iter()
            .map(|c| c.to_bits())
            .collect::<Vec<_>>()
    );
    assert_eq!(a.scenario, b.scenario);
}

#[test]
fn reconstruction_is_identical_on_one_and_two_threads() {
    use digitus::reconstruct::{NominalFinger, Pipeline, PoseCloud, View};
    let s = common::paper();
    let run = acquire_laser(&s, 3, Some(&[0, 4, 8, 10])).unwrap();
    let clouds: Vec<PoseCloud> = run
        .scans
        .iter()
        .map(|sc| PoseCloud::Labelled(sc.clouds_mm()))
        .collect();
    let pipeline = Pipeline {
        finger: NominalFinger::from_scenario(&s),
        settings: (&s.reconstruct).into(),
        view: View::Complete,
        paints: &[],
        weighting: digitus::reconstruct::Weighting::Equal,
    };
    let bits = |n: usize| {
        on_threads(n, || {
            let sweep = pipeline.sweep(&clouds);
            sweep
                .angles
                .unwrap()
                .joint_deg
                .iter()
                .flat_map(|a| a.unwrap().map(f64::to_bits))
                .collect::<Vec<u64>>()
        })
    };
    assert_eq!(bits(1), bits(2));
}
