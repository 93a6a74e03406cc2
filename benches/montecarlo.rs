//! Monte-Carlo throughput on paper.toml: trials per minute on 1 and 2 threads (targets: ≥ 100
//! per minute on 2 cores for the as-built finger, issue 23; ≥ 1.8× from 1 to 2 threads, issue
//! 3). Criterion reports trials per second (elements/s); × 60 for per minute. Four trials an
//! iteration, so a core may idle while the longest ends (`digitus montecarlo` gives more trials
//! a minute beyond its fixed costs; docs/performance.md).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;

const TRIALS: u64 = 4;

fn bench(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml");
    let s = digitus::scenario::load_file(&path).unwrap();
    // As a study makes them: the nominal sweep and the links' hierarchies once for all trials.
    let nominal = digitus::run::nominal_truth(&s).unwrap();
    let templates = digitus::instrument::LinkTemplates::from_scenario(&s);
    let run = digitus::run::Run::new(&s)
        .nominal(&nominal)
        .links(&templates);
    let mut g = c.benchmark_group("montecarlo");
    g.sample_size(10);
    g.throughput(Throughput::Elements(TRIALS));
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(format!("paper_toml_{threads}_threads"), |b| {
            b.iter(|| {
                pool.install(|| {
                    (0..TRIALS)
                        .into_par_iter()
                        .map(|i| run.trial(i))
                        .collect::<Vec<_>>()
                })
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
