//! `extends = "base.toml"`: a scenario starts from another and overrides keys; faults are
//! reported in the file that sets the key; loops are refused. Parameter overrides (the
//! Monte-Carlo grid) change one number and are validated like a file.

use crate::common;

use digitus::scenario::{load_file, with_overrides};

#[test]
fn a_child_overrides_its_base_and_faults_name_the_right_file() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path().join("base.toml");
    std::fs::write(&base, common::paper_text()).unwrap();
    let child = tmp.path().join("child.toml");
    std::fs::write(
        &child,
        "extends = \"base.toml\"\nname = \"child\"\n\n[instruments.laser]\nrange_noise_mm = 0.02\n",
    )
    .unwrap();
    let paper = common::paper();
    let c = load_file(&child).unwrap();
    assert_eq!(c.name, "child");
    assert_eq!(c.instruments.laser.range_noise_mm, 0.02);
    // Everything else comes from the base, nested tables merged key by key.
    assert_eq!(c.instruments.laser.passes, paper.instruments.laser.passes);
    assert_eq!(c.joints, paper.joints);

    // A bad value in the child: the child's file and line.
    std::fs::write(
        &child,
        "extends = \"base.toml\"\n\n[instruments.laser]\nrange_noise_mm = -1.0\n",
    )
    .unwrap();
    let e = load_file(&child).unwrap_err().to_string();
    assert!(e.contains("child.toml:4:"), "{e}");
    assert!(e.contains("instruments.laser.range_noise_mm"), "{e}");

    // A bad value in the base that the child does not set: the base's file and line.
    let text = common::paper_text().replace("step_deg = 18.0", "step_deg = -18.0");
    std::fs::write(&base, &text).unwrap();
    std::fs::write(&child, "extends = \"base.toml\"\nname = \"child\"\n").unwrap();
    let e = load_file(&child).unwrap_err().to_string();
    let line = text
        .lines()
        .position(|l| l.starts_with("step_deg"))
        .unwrap()
        + 1;
    assert!(e.contains(&format!("base.toml:{line}:")), "{e}");

    // A loop.
    std::fs::write(&base, "extends = \"child.toml\"\n").unwrap();
    let e = load_file(&child).unwrap_err().to_string();
    assert!(e.contains("extends") && e.contains("loop"), "{e}");
}

#[test]
fn overrides_change_one_number_and_are_validated() {
    let paper = common::paper();
    let s = with_overrides(
        &paper,
        &[
            ("instruments.white_light.range_noise_mm".into(), 0.1),
            ("instruments.white_light.pixel_step".into(), 4.0),
        ],
    )
    .unwrap();
    assert_eq!(s.instruments.white_light.range_noise_mm, 0.1);
    assert_eq!(s.instruments.white_light.pixel_step, 4);
    assert_eq!(s.joints, paper.joints);
    let e = with_overrides(&paper, &[("instruments.laser.no_such_key".into(), 1.0)]).unwrap_err();
    assert!(e.contains("no such key"), "{e}");
    let e = with_overrides(
        &paper,
        &[("instruments.white_light.pixel_step".into(), 2.5)],
    )
    .unwrap_err();
    assert!(e.contains("whole number"), "{e}");
    let e =
        with_overrides(&paper, &[("instruments.laser.range_noise_mm".into(), -1.0)]).unwrap_err();
    assert!(e.contains("range_noise_mm"), "{e}");
}

/// ideal.toml extends paper.toml and switches every as-built feature and pin error off key by
/// key: a feature paper.toml gains must be switched off there too, or the ideal finger is no
/// longer the nominal one.
#[test]
fn the_ideal_finger_has_nominal_links_on_exact_pins() {
    for file in ["scenarios/ideal.toml", "scenarios/ci/ideal.toml"] {
        let s = digitus::scenario::load_file(&crate::common::root().join(file)).unwrap();
        for p in digitus::Phalanx::ALL {
            let g = &s.phalanges[p];
            assert!(g.as_built.is_nominal(), "{file}: {p} {:?}", g.as_built);
            assert!(g.mesh.is_none(), "{file}: {p}");
            assert_eq!(g.pin.offset_mm, [0.0; 2], "{file}: {p}");
            assert_eq!(g.pin.clearance_mm, 0.0, "{file}: {p}");
        }
    }
}
