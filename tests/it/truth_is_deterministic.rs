//! The same scenario and seed give bit-identical truth; another seed gives another run.

use crate::common;

use digitus::physics::{RunConditions, simulate_sweep};

fn varied() -> digitus::scenario::Scenario {
    let mut s = common::paper();
    s.variation.friction_spread = 0.3;
    s.variation.servo_error_deg = 0.2;
    s.variation.tendon_slack_mm = 0.05;
    for p in digitus::Phalanx::ALL {
        s.joints.get_mut(p).friction_nmm = 0.5;
    }
    s
}

fn bits(s: &digitus::scenario::Scenario, seed: u64, run: &str) -> Vec<u64> {
    let sweep = simulate_sweep(s, &RunConditions::draw(s, seed, run)).unwrap();
    sweep
        .poses
        .iter()
        .flat_map(|p| {
            let mut v: Vec<u64> = p.joints.iter().map(|x| x.to_bits()).collect();
            v.extend(p.links.iter().flat_map(|l| {
                l.hinge
                    .to_array()
                    .into_iter()
                    .chain(l.axis.to_array())
                    .map(|x| x.to_bits())
            }));
            v.push(p.tension.to_bits());
            v.push(p.motor_actual.to_bits());
            v
        })
        .collect()
}

#[test]
fn same_seed_same_bits() {
    let s = varied();
    assert_eq!(bits(&s, 7, "laser"), bits(&s, 7, "laser"));
}

#[test]
fn runs_differ_by_seed_and_by_name() {
    let s = varied();
    let a = bits(&s, 7, "laser");
    assert_ne!(a, bits(&s, 8, "laser"));
    assert_ne!(a, bits(&s, 7, "white_light"));
}

#[test]
fn truth_json_from_the_command_is_reproducible() {
    let path = common::root().join("scenarios/paper.toml");
    let run = || {
        let out = std::process::Command::new(common::bin())
            .args(["truth", path.to_str().unwrap(), "--seed", "3", "--json"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
    };
    let a = run();
    assert_eq!(a, run());
    let doc: serde_json::Value = serde_json::from_slice(&a).unwrap();
    let poses = doc["poses"].as_array().unwrap();
    assert_eq!(poses.len(), 11);
    for key in ["proximal", "medial", "distal"] {
        assert!(poses[5]["joint_deg"][key].is_f64());
        assert!(poses[5]["inclination_deg"][key].is_f64());
    }
    assert_eq!(poses[10]["motor_deg"].as_f64(), Some(180.0));
}
