//! `digitus budget`: the arms share their random numbers, so a term that cannot touch a source
//! leaves that source's errors bit for bit as they are without it, and terms independent by
//! construction add up exactly; the budget does not depend on the thread count; an unknown
//! term is bad input.

use digitus::Source;
use digitus::run::{Influence, Run};

use crate::common::{digitus, root, succeeds};

#[test]
fn terms_that_cannot_touch_a_source_leave_it_bit_for_bit_and_the_others_add_up() {
    let mut s = digitus::scenario::load_file(&root().join("scenarios/ci/ideal.toml")).unwrap();
    // A white-light noise that stands clear of the floor of its pixel grid and colour split
    // (at paper.toml's 0.015 mm the proximal's noise term is within that floor's trial-to-trial
    // wobble over 4 trials, and its share undefined).
    s.instruments.white_light.range_noise_mm = 0.03;
    s.instruments.white_light.incidence_noise_gain = 1.0;
    let terms = [Influence::LaserNoise, Influence::WhiteLightNoise];
    let b = Run::new(&s).budget(&terms, 4).unwrap();
    assert_eq!(b.terms, ["laser_noise", "white_light_noise"]);
    assert!(b.not_modelled.iter().any(|d| d.factor == "tendon creep"));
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
    assert_eq!(b.poses.len(), 6, "quick.toml's six poses");
    // A stacked-bar figure per source, its legend naming every term, and the recording.
    for source in ["laser", "white_light", "inclinometer"] {
        let svg = std::fs::read_to_string(tmp.path().join(format!("t1/plots/budget_{source}.svg")))
            .unwrap_or_else(|e| panic!("budget_{source}.svg: {e}"));
        for label in ["floor (all off)", "as_built", "laser_noise", "interaction"] {
            assert!(svg.contains(label), "budget_{source}.svg lacks {label}");
        }
    }
    let rrd = std::fs::metadata(tmp.path().join("t1/recording.rrd")).unwrap();
    assert!(rrd.len() > 1000, "recording.rrd has {} bytes", rrd.len());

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

#[test]
fn an_inclinometer_offset_and_its_loading_each_appear_in_their_own_term_pose_by_pose() {
    use digitus::physics::{RunConditions, simulate_sweep};
    use digitus::{PerPhalanx, Phalanx};
    let mut s = digitus::scenario::load_file(&root().join("scenarios/ci/ideal.toml")).unwrap();
    // A sensor whose only error is a fixed 0.5° offset of its distal mounting, heavy enough
    // for its loading to show.
    let c = &mut s.instruments.inclinometer;
    (
        c.noise_deg,
        c.bias_deg,
        c.misalignment_deg,
        c.resolution_deg,
    ) = (0.0, 0.0, 0.0, 0.0);
    c.mounting_offset_deg = PerPhalanx::from_array([0.0, 0.0, 0.5]);
    c.mass_g = 30.0;
    let terms = [
        Influence::Repeatability,
        Influence::InclinometerSensor,
        Influence::InclinometerLoading,
    ];
    let b = Run::new(&s).budget(&terms, 2).unwrap();
    // The terms' places in the budget (the registry's order).
    let (sensor, loading) = (1, 2);

    // What the loading does, derived here from the physics alone: each mounting's sweep with
    // and without the sensor's mass (no run-to-run variation: the loading arm has none), read
    // as a perfect sensor would (proximal since the first pose, the others as differences of
    // the neighbours' inclinations) against the unloaded finger's joints.
    let n = s.sweep.motor_angles_deg().len();
    let unloaded = simulate_sweep(&s, &RunConditions::nominal(n)).unwrap();
    let c = &s.instruments.inclinometer;
    let loaded = Phalanx::ALL.map(|p| {
        let mut run = RunConditions::nominal(n);
        run.added_masses[p.index()] = (
            c.mass_g * 1e-3,
            c.position * s.phalanges.get(p).length_mm * 1e-3,
        );
        simulate_sweep(&s, &run).unwrap()
    });
    let read = |p: Phalanx, k: usize| loaded[p.index()].poses[k].inclinations.unwrap()[p.index()];
    let joint = |k: usize, j: usize| unloaded.poses[k].joints[j];
    let mut largest = 0.0f64;
    assert_eq!(b.poses.len(), n);
    for (k, pose) in b.poses.iter().enumerate() {
        let measured = [
            read(Phalanx::Proximal, k) - read(Phalanx::Proximal, 0),
            read(Phalanx::Medial, k) - read(Phalanx::Proximal, k),
            read(Phalanx::Distal, k) - read(Phalanx::Medial, k),
        ];
        let truth = [joint(k, 0) - joint(0, 0), joint(k, 1), joint(k, 2)];
        for p in Phalanx::ALL {
            let j = p.index();
            let expected = (measured[j] - truth[j]).to_degrees();
            largest = largest.max(expected.abs());
            let pb = pose.error_deg[Source::Inclinometer][p]
                .as_ref()
                .unwrap_or_else(|| panic!("pose {k} {p}"));
            // A perfect, weightless sensor on a perfect finger reads its joints exactly.
            assert!(pb.all_off.bias_deg.abs() < 1e-9, "pose {k} {p}: {pb:?}");
            // The loading alone: loaded minus unloaded, the same in every trial.
            let l = &pb.terms[loading].alone;
            assert!(
                (l.bias_deg - expected).abs() < 1e-9 && l.std_dev_deg < 1e-9,
                "pose {k} {p}: loading {} expected {expected}",
                l.bias_deg
            );
            // The offset: 0.5° on the distal joint in the sensor's term and in every arm it
            // is on, nowhere without it.
            let offset = if p == Phalanx::Distal { 0.5 } else { 0.0 };
            let o = pb.terms[sensor].alone.bias_deg - pb.all_off.bias_deg;
            assert!((o - offset).abs() < 1e-9, "pose {k} {p}: sensor term {o}");
            let o = pb.all_on.bias_deg - pb.terms[sensor].without.bias_deg;
            assert!((o - offset).abs() < 1e-9, "pose {k} {p}: all on {o}");
            let o = pb.terms[loading].alone.bias_deg - pb.terms[sensor].alone.bias_deg;
            assert!(
                (o - (expected - offset)).abs() < 1e-9,
                "pose {k} {p}: the loading arm holds {o} of the offset"
            );
        }
        // Neither inclinometer term touches a scanner.
        for src in [Source::Laser, Source::WhiteLight] {
            for (p, pb) in pose.error_deg[src].iter() {
                let pb = pb.as_ref().unwrap_or_else(|| panic!("pose {k} {src} {p}"));
                assert_eq!(pb.terms[sensor].alone, pb.all_off, "pose {k} {src} {p}");
                assert_eq!(pb.terms[loading].alone, pb.all_off, "pose {k} {src} {p}");
            }
        }
    }
    // The loading must be visible for the test to mean anything.
    assert!(largest > 0.02, "the 30 g sensor moves no joint: {largest}°");
}

#[test]
fn on_white_noise_alone_each_scanner_spreads_as_its_jacobian_bound_says() {
    use digitus::study::{MemorySink, StudyMode, StudyPlan};
    use digitus::{PerPhalanx, Phalanx};
    // The ideal finger seen with white range noise and nothing else: every other term off,
    // no outliers, no placement jitter, no neighbours' strips in the laser's clouds, no
    // mixed-colour pixels in the white light's (both put points of one body in another's fit),
    // and no quantisation: rounding to a grid is not white noise (a point's in-plane rounding is
    // the same in every trial, a bias the spread does not see, so the bound, which counts it as
    // noise, would sit above what the trials spread).
    let mut s = digitus::scenario::load_file(&root().join("scenarios/ci/ideal.toml")).unwrap();
    for t in Influence::ALL {
        if !matches!(t, Influence::LaserNoise | Influence::WhiteLightNoise) {
            t.switch_off(&mut s);
        }
    }
    let (l, w) = (&mut s.instruments.laser, &mut s.instruments.white_light);
    (
        l.outlier_fraction,
        l.frame_jitter_deg,
        l.frame_jitter_mm,
        l.hinge_band_mm,
        l.resolution_mm,
    ) = (0.0, 0.0, 0.0, 0.0, 0.0);
    (
        w.outlier_fraction,
        w.frame_jitter_deg,
        w.frame_jitter_mm,
        w.edge_band_px,
        w.resolution_mm,
    ) = (0.0, 0.0, 0.0, 0.0, 0.0);
    // The noise the efficiency was established at (σ 0.01 mm and 0.03 mm, incidence gains 1).
    // At paper.toml's noise since the acceptance tests (laser 0.005 mm, gain 0.3) the laser's
    // medial efficiency reads 0.82 ± 0.03: below 1, so the bound is pessimistic there by
    // about a fifth — an open doubt about the bound, not a loss of the fit's.
    (l.range_noise_mm, l.incidence_noise_gain) = (0.01, 1.0);
    (w.range_noise_mm, w.incidence_noise_gain) = (0.03, 1.0);
    let plan = StudyPlan {
        mode: StudyMode::Fixed { trials: 48 },
        shard: None,
    };
    let summary = Run::new(&s)
        .study(&plan, Vec::new(), &MemorySink::new())
        .unwrap();
    let cr = &summary.cramer_rao;
    let jac = cr.jacobian.as_ref().expect("a Jacobian bound");
    // Each pose's spread over 48 trials is uncertain by about 1/√(2·47) ≈ 10 %, six poses
    // pooled by about 4 %: an efficient fit lies within 1.0–1.3 up to three of those.
    let within = |src: Source| {
        for p in Phalanx::ALL {
            let e = jac[src][p].unwrap_or_else(|| panic!("{src} {p}: no efficiency"));
            let se = e.efficiency / (2.0 * 47.0 * e.poses as f64).sqrt();
            let (lo, hi) = (1.0 - 3.0 * se, 1.3 + 3.0 * se);
            assert!(
                (lo..=hi).contains(&e.efficiency),
                "{src} {p}: spread {:.5}° over the bound {:.5}° is {:.3}, expected 1.0–1.3 ± 3 × {se:.3}",
                e.measured_std_dev_deg,
                e.bound_deg,
                e.efficiency
            );
            // Every point the instrument returned carries at least the information of those
            // the fit was given.
            let cloud = e.cloud_bound_deg.expect("the bound of every point");
            assert!(
                cloud <= e.bound_deg * (1.0 + 1e-9),
                "{src} {p}: every point's bound {cloud} above the fit's points' {}",
                e.bound_deg
            );
        }
    };
    // The laser sees each phalanx all round, the white light one side of it; both fits use
    // their points as well as the bound says points can be used.
    within(Source::Laser);
    within(Source::WhiteLight);
    // What the white light's purge costs: its isolated points are mostly those near the
    // silhouettes (neighbouring pixels land far apart in depth where the surface turns away),
    // the ones that carry the most information across the view. Measured: a quarter of the
    // precision every point would allow.
    for p in Phalanx::ALL {
        let e = jac[Source::WhiteLight][p].unwrap();
        let lost = e.bound_deg / e.cloud_bound_deg.unwrap();
        assert!(
            lost > 1.1,
            "white light {p}: the purge costs only {lost:.3}"
        );
    }
    // The closed form for points all round a cylinder, with the range noise at normal
    // incidence (every point's noise off the surface is at least that), is below the laser's
    // Jacobian bound.
    let closed: PerPhalanx<f64> = cr.laser.map(|c| c.expect("a closed-form bound").bound_deg);
    for p in Phalanx::ALL {
        let j = jac[Source::Laser][p].unwrap().bound_deg;
        assert!(
            j >= closed[p],
            "laser {p}: Jacobian bound {j} below the closed form {}",
            closed[p]
        );
    }
}
