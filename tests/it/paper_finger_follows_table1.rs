//! The calibrated fingers follow the Table 1 logistic curves within 1.5° RMS per phalanx and
//! close in the sequence of the paper's §6: paper.toml with its tendons rubbing (calibrated on
//! the oracle's closing branch with friction) and the friction-free ideal.toml (calibrated on
//! the friction-free oracle).

use crate::common;

use digitus::Phalanx;
use digitus::paper;
use digitus::physics::{RunConditions, TargetCurves, compare_to_target, simulate_sweep};
use digitus::scenario::Variation;

fn table1_target() -> TargetCurves {
    let text =
        std::fs::read_to_string(common::root().join("scenarios/targets/table1.csv")).unwrap();
    TargetCurves::from_csv(&text, "table1.csv").unwrap()
}

/// paper.toml's finger as calibrated: every friction of issue 21 on, no run-to-run variation.
fn paper_finger() -> digitus::scenario::Scenario {
    let mut s = common::paper();
    s.variation = Variation::none();
    s
}

/// ideal.toml's friction-free finger as calibrated: the friction-free oracle has no pin
/// friction either.
fn friction_free_finger() -> digitus::scenario::Scenario {
    let mut s = common::ideal();
    for p in Phalanx::ALL {
        s.joints.get_mut(p).friction_nmm = 0.0;
    }
    s.variation = Variation::none();
    s
}

/// The rapier truth of `s` every 1° from 0 to 180°, degrees.
fn rapier_curve(s: &digitus::scenario::Scenario) -> Vec<[f64; 3]> {
    let mut s = s.clone();
    s.sweep.step_deg = 1.0;
    let sweep = simulate_sweep(&s, &RunConditions::nominal(181)).unwrap();
    assert!(sweep.poses.iter().all(|p| p.settled));
    sweep
        .poses
        .iter()
        .map(|p| p.joints.map(f64::to_degrees))
        .collect()
}

#[test]
fn table1_csv_samples_the_papers_logistics_every_degree() {
    let t = table1_target();
    assert_eq!(t.motor_deg.len(), 181);
    for (m, q) in t.motor_deg.iter().zip(&t.joints_deg) {
        let want = paper::table1_deg(*m);
        for i in 0..3 {
            assert!(
                (q[i] - want[i]).abs() < 1e-5,
                "θ={m}: {} vs {}",
                q[i],
                want[i]
            );
        }
    }
}

/// Asserts that `s`'s rapier truth lies within 1.5° RMS of Table 1 per phalanx.
fn assert_within_1_5_deg_rms_of_table1(name: &str, s: &digitus::scenario::Scenario) {
    let target = table1_target();
    let curve = rapier_curve(s);
    assert_eq!(curve.len(), target.joints_deg.len());
    let mut rms = [0.0; 3];
    for (q, t) in curve.iter().zip(&target.joints_deg) {
        for i in 0..3 {
            rms[i] += (q[i] - t[i]).powi(2) / curve.len() as f64;
        }
    }
    let rms = rms.map(f64::sqrt);
    let (oracle_rms, _) = compare_to_target(s, &target).unwrap();
    eprintln!(
        "{name}: rapier truth, RMS from Table 1: proximal {:.3}°, medial {:.3}°, distal {:.3}° (oracle {oracle_rms:.3?})",
        rms[0], rms[1], rms[2]
    );
    for (p, r) in Phalanx::ALL.iter().zip(rms) {
        assert!(r <= 1.5, "{name}, {p}: {r:.3}° RMS from Table 1");
    }
}

#[test]
fn paper_truth_with_its_rubbing_tendons_is_within_1_5_deg_rms_of_table1() {
    assert_within_1_5_deg_rms_of_table1("paper.toml", &paper_finger());
}

#[test]
fn friction_free_truth_is_within_1_5_deg_rms_of_table1() {
    assert_within_1_5_deg_rms_of_table1("ideal.toml", &friction_free_finger());
}

/// How far each joint turns (degrees) between two motor angles of a 1°-sampled curve.
fn travel(curve: &[[f64; 3]], a: usize, b: usize) -> [f64; 3] {
    std::array::from_fn(|i| (curve[b][i] - curve[a][i]).abs())
}

/// §6: 0–30° proximal; 30–90° proximal and medial; 90–100° the medial at its fastest;
/// 100–140° medial and distal; 140–180° distal. "Moves" is ≥ 5°, "still" < 2°.
fn assert_sequence(name: &str, curve: &[[f64; 3]]) {
    let checks: [(usize, usize, [Option<bool>; 3]); 5] = [
        (0, 30, [Some(true), Some(false), Some(false)]),
        (30, 90, [Some(true), Some(true), Some(false)]),
        (90, 100, [None, Some(true), None]),
        (100, 140, [Some(false), Some(true), Some(true)]),
        (140, 180, [Some(false), Some(false), Some(true)]),
    ];
    for (a, b, expect) in checks {
        let t = travel(curve, a, b);
        for i in 0..3 {
            match expect[i] {
                Some(true) => assert!(
                    t[i] >= 5.0,
                    "{name}: joint {i} turns only {:.2}° in {a}–{b}°",
                    t[i]
                ),
                Some(false) => assert!(
                    t[i] < 2.0,
                    "{name}: joint {i} turns {:.2}° in {a}–{b}°",
                    t[i]
                ),
                None => {}
            }
        }
    }
}

#[test]
fn closing_sequence_matches_section_6() {
    let table: Vec<[f64; 3]> = (0..=180).map(|t| paper::table1_deg(t as f64)).collect();
    assert_sequence("Table 1", &table);
    assert_sequence("paper.toml", &rapier_curve(&paper_finger()));
    assert_sequence("ideal.toml", &rapier_curve(&friction_free_finger()));
}
