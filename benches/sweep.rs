//! One 11-pose quasi-static sweep of paper.toml in rapier (target ≤ 200 ms), and the oracle's
//! friction-free sweep for comparison.

use criterion::{Criterion, criterion_group, criterion_main};
use digitus::physics::{Mechanism, RunConditions, oracle_sweep, simulate_sweep};

fn paper() -> digitus::scenario::Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml");
    digitus::scenario::load_file(&path).unwrap()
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
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
