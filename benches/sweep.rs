//! One 11-pose quasi-static sweep in rapier of paper.toml (its tendons rub: issue 21's target,
//! ≤ 200 ms) and of the friction-free ideal.toml, the oracle's sweeps of both for comparison
//! (the closing branch with friction, the friction-free equilibria), and the dead-band check of
//! paper.toml's every pose.

use criterion::{Criterion, criterion_group, criterion_main};
use digitus::physics::{
    Mechanism, RunConditions, closing_sweep, dead_band_excess, oracle_sweep, simulate_sweep,
};

fn load(name: &str) -> digitus::scenario::Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name);
    digitus::scenario::load_file(&path).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("sweep");
    g.sample_size(20);
    for (name, file) in [("paper", "paper.toml"), ("ideal", "ideal.toml")] {
        let s = load(file);
        let run = RunConditions::draw(&s, s.seed, "bench");
        g.bench_function(format!("rapier_11_poses_{name}"), |b| {
            b.iter(|| simulate_sweep(&s, &run).unwrap())
        });
        let m = Mechanism::from_scenario(&s);
        let motors: Vec<f64> = s
            .sweep
            .motor_angles_deg()
            .iter()
            .map(|d| d.to_radians())
            .collect();
        if m.friction.is_on() {
            g.bench_function(format!("oracle_closing_11_poses_{name}"), |b| {
                b.iter(|| closing_sweep(&m, &motors).unwrap())
            });
            let truth = simulate_sweep(&s, &run).unwrap();
            let m = run.apply(&m);
            g.bench_function(format!("dead_band_11_poses_{name}"), |b| {
                b.iter(|| {
                    truth
                        .poses
                        .iter()
                        .map(|p| dead_band_excess(&m, p.motor_actual, &p.joints))
                        .collect::<Vec<_>>()
                })
            });
        } else {
            g.bench_function(format!("oracle_11_poses_{name}"), |b| {
                b.iter(|| oracle_sweep(&m, &motors).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
