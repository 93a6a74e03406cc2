//! `digitus budget`: the arms share their random numbers, so a term that cannot touch a source
//! leaves that source's errors bit for bit as they are without it, and terms independent by
//! construction add up exactly; the budget does not depend on the thread count; an unknown
//! term is bad input.

use digitus::Source;
use digitus::run::{Influence, Run};

use crate::common::{digitus, root, succeeds};

#[test]
fn terms_that_cannot_touch_a_source_leave_it_bit_for_bit_and_the_others_add_up() {
    let s = digitus::scenario::load_file(&root().join("scenarios/ci/ideal.toml")).unwrap();
    let terms = [Influence::LaserNoise, Influence::WhiteLightNoise];
    let b = Run::new(&s).budget(&terms, 4).unwrap();
    assert_eq!(b.terms, ["laser_noise", "white_light_noise"]);
    assert!(
        b.not_modelled
            .iter()
            .any(|d| d.factor == "instrument systematics")
    );
    for (src, own, other) in [(Source::Laser, 0, 1), (Source::WhiteLight, 1, 0)] {
        for (p, pb) in b.error_deg[src].iter() {
            let pb = pb.as_ref().unwrap_or_else(|| panic!("{src} {p}"));
            // The other scanner's noise alone is the all-off arm, bit for bit; its own noise
            // alone is the all-on arm: the whole of the error above the floor, no interaction.
            assert_eq!(pb.terms[other].alone, pb.all_off, "{src} {p}");
            assert_eq!(pb.terms[own].alone, pb.all_on, "{src} {p}");
            assert_eq!(pb.terms[own].without, pb.all_off, "{src} {p}");
            assert_eq!(pb.terms[own].share, 1.0, "{src} {p}");
            assert_eq!(pb.terms[other].share, 0.0, "{src} {p}");
            assert_eq!(pb.interaction_deg2, 0.0, "{src} {p}");
            // On the ideal finger the laser's error is its noise: far above the noiseless
            // floor. (The white light's is not: without its range noise it keeps 0.0085° of
            // its 0.0098° proximal RMS, the pixel grid's and the colour split's.)
            if src == Source::Laser {
                assert!(
                    pb.all_on.rms_deg > 10.0 * pb.all_off.rms_deg,
                    "{src} {p}: {pb:?}"
                );
            }
        }
    }
}

#[test]
fn a_budget_is_the_same_on_one_and_two_threads_and_refuses_an_unknown_term() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |threads: &str| {
        let out = tmp.path().join(format!("t{threads}"));
        succeeds(digitus([
            "budget".as_ref(),
            "scenarios/ci/quick.toml".as_ref(),
            "--trials".as_ref(),
            "2".as_ref(),
            "--terms".as_ref(),
            "as_built,laser_noise".as_ref(),
            "--threads".as_ref(),
            threads.as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ]));
        std::fs::read(out.join("budget.json")).unwrap()
    };
    let one = run("1");
    assert!(
        one == run("2"),
        "budget.json differs between one and two threads"
    );
    let b: digitus::study::Budget = serde_json::from_slice(&one).unwrap();
    assert_eq!((b.trials_per_arm, b.terms.len()), (2, 2));

    let o = digitus([
        "budget",
        "scenarios/ci/quick.toml",
        "--terms",
        "as_built,thumb",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("`thumb`") && e.contains("laser_noise"), "{e}");
}
