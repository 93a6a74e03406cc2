//! One 11-pose quasi-static sweep of paper.toml in rapier (target ≤ 200 ms), the same with a
//! tendon that rubs (scenarios/rubbing.toml closing only: issue 21's target, ≤ 200 ms), the
//! oracle's friction-free sweep for comparison, and its dead-band check of every pose.

use criterion::{Criterion, criterion_group, criterion_main};
use digitus::physics::{Mechanism, RunConditions, dead_band_excess, oracle_sweep, simulate_sweep};

fn load(name: &str) -> digitus::scenario::Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name);
    digitus::scenario::load_file(&path).unwrap()
}

fn paper() -> digitus::scenario::Scenario {
    load("paper.toml")
}

fn bench(c: &mut Criterion) {
    let s = paper();
    let run = RunConditions::draw(&s, s.seed, "bench");
    let mut g = c.benchmark_group("sweep");
    g.sample_size(20);
    g.bench_function("rapier_11_poses_paper", |b| {
        b.iter(|| simulate_sweep(&s, &run).unwrap())
    });
    let m = Mechanism::from_scenario(&s);
    let motors: Vec<f64> = s
        .sweep
        .motor_angles_deg()
        .iter()
        .map(|d| d.to_radians())
        .collect();
    g.bench_function("oracle_11_poses_paper", |b| {
        b.iter(|| oracle_sweep(&m, &motors).unwrap())
    });
    let mut rubbing = load("rubbing.toml");
    rubbing.sweep.reopen = false;
    let run = RunConditions::draw(&rubbing, rubbing.seed, "bench");
    g.bench_function("rapier_11_poses_rubbing", |b| {
        b.iter(|| simulate_sweep(&rubbing, &run).unwrap())
    });
    let truth = simulate_sweep(&rubbing, &run).unwrap();
    let m = run.apply(&Mechanism::from_scenario(&rubbing));
    g.bench_function("dead_band_11_poses_rubbing", |b| {
        b.iter(|| {
            truth
                .poses
                .iter()
                .map(|p| dead_band_excess(&m, p.motor_actual, &p.joints))
                .collect::<Vec<_>>()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
