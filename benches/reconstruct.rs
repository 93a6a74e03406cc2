//! Reconstruction throughput (target ≥ 5 M points/s per core through the cylinder fit): a
//! 50 000-point laser phalanx cloud through the per-cylinder fit, 10 000 white-light points of
//! one phalanx through the per-cylinder fit, a white-light view of about 10 000 points (every
//! 6th pixel, cropped as the scenario crops) through the whole pose pipeline and through the
//! fits alone (start fits, hinge bands, three-cylinder fit, diagnostics) in both formulations,
//! and a whole laser pose (~110 000 points) the same two ways. One thread.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use digitus::instrument::{Scene, laser_frame, scan_laser, scan_white_light, white_light_rig};
use digitus::physics::{Mechanism, RunConditions, simulate_sweep};
use digitus::reconstruct::{
    NominalFinger, Pipeline, PoseCloud, ReconstructSettings, View, fit_finger, fit_phalanx,
};
use digitus::scenario::FitMethod;

fn bench(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml");
    let mut s = digitus::scenario::load_file(&path).unwrap();
    // Finer laser lines so one phalanx holds 50 000 points.
    s.instruments.laser.line_pitch_mm = 0.45;
    let m = Mechanism::from_scenario(&s);
    let sweep = simulate_sweep(&s, &RunConditions::nominal(11)).unwrap();
    let scene = Scene::new(&m, &sweep.poses[4], Some(s.instruments.table.offset_mm));
    let mut r = digitus::rng::stream(1, "bench", 0);
    let laser = scan_laser(&s.instruments.laser, &scene, &laser_frame(&s, 1), &mut r).unwrap();
    let proximal: Vec<[f64; 3]> = laser.clouds[0]
        .iter()
        .take(50_000)
        .map(|p| p.to_array())
        .collect();
    assert_eq!(proximal.len(), 50_000, "the laser phalanx cloud is short");
    // One phalanx of the full-resolution white-light view: 10 000 of its points, through the
    // per-cylinder fit (partial arc, start behind it).
    let full = scan_white_light(
        &s.instruments.white_light,
        &scene,
        &white_light_rig(&s, 1).unwrap(),
        &mut r,
    )
    .unwrap();
    let wl_phalanx: Vec<[f64; 3]> = full
        .points
        .iter()
        .zip(&full.truth)
        .filter(|(_, t)| t.body == digitus::instrument::Body::Proximal)
        .take(10_000)
        .map(|(p, _)| p.to_array())
        .collect();
    assert_eq!(
        wl_phalanx.len(),
        10_000,
        "the white-light phalanx cloud is short"
    );
    // Every 6th pixel instead of every 3rd: a whole white-light view of about 10 000 points.
    let mut coarse = s.instruments.white_light.clone();
    coarse.pixel_step = 6;
    let wl = scan_white_light(&coarse, &scene, &white_light_rig(&s, 1).unwrap(), &mut r).unwrap();
    let wl_points = wl.points.len() as u64;
    let wl_cloud = PoseCloud::Coloured {
        points: wl.points_mm(),
        colours: wl.colours.clone(),
    };
    let laser_cloud = PoseCloud::Labelled(laser.clouds_mm());
    let finger = NominalFinger::from_scenario(&s);
    let radius = finger.radius_mm[0];

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut g = c.benchmark_group("reconstruct");
    g.sample_size(10);
    g.throughput(Throughput::Elements(50_000));
    g.bench_function("laser_phalanx_50k_cylinder_fit", |b| {
        b.iter(|| fit_phalanx(&proximal, radius, 0.0).unwrap())
    });
    g.throughput(Throughput::Elements(10_000));
    g.bench_function("white_light_phalanx_10k_cylinder_fit", |b| {
        b.iter(|| fit_phalanx(&wl_phalanx, radius, 2.0 * radius / std::f64::consts::PI).unwrap())
    });
    for method in [FitMethod::Paper, FitMethod::Chain] {
        let mut settings = ReconstructSettings::from(&s.reconstruct);
        settings.fit.method = method;
        // The coarse view's points stand 0.47 mm apart: neighbourhoods to match.
        settings.split.purge_radius_mm = 1.5;
        settings.split.vote_radius_mm = 2.0;
        let pipeline = Pipeline {
            finger,
            settings,
            view: View::Partial,
            paints: &s.instruments.white_light.colours,
            weighting: digitus::reconstruct::Weighting::Equal,
        };
        g.throughput(Throughput::Elements(wl_points));
        g.bench_function(format!("white_light_{wl_points}_pose_{method:?}"), |b| {
            b.iter(|| pool.install(|| pipeline.pose(&wl_cloud).fit.unwrap()))
        });
        // The cylinder fits alone (start fits and three-cylinder fit), on the split cloud.
        let split = pipeline.split(&wl_cloud).unwrap();
        let n: usize = split.clouds.iter().map(Vec::len).sum();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(
            format!("white_light_{wl_points}_fit_only_{method:?}"),
            |b| {
                b.iter(|| {
                    fit_finger(
                        &split,
                        &finger,
                        &settings.fit,
                        View::Partial,
                        &digitus::reconstruct::Weighting::Equal,
                    )
                    .unwrap()
                })
            },
        );
        // The laser pose with the scenario's own purge settings.
        let mut laser_settings = ReconstructSettings::from(&s.reconstruct);
        laser_settings.fit.method = method;
        let pipeline = Pipeline {
            view: View::Complete,
            settings: laser_settings,
            ..pipeline
        };
        let n: usize = laser.clouds.iter().map(Vec::len).sum();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("laser_pose_{n}_{method:?}"), |b| {
            b.iter(|| pool.install(|| pipeline.pose(&laser_cloud).fit.unwrap()))
        });
        // Its cylinder fits alone (start fits and three-cylinder fit), on the split cloud.
        let split = pipeline.split(&laser_cloud).unwrap();
        let n: usize = split.clouds.iter().map(Vec::len).sum();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("laser_pose_{n}_fit_only_{method:?}"), |b| {
            b.iter(|| {
                fit_finger(
                    &split,
                    &finger,
                    &laser_settings.fit,
                    View::Complete,
                    &digitus::reconstruct::Weighting::Equal,
                )
                .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
