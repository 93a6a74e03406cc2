//! `digitus run` on paper.toml (target ≤ 2 s wall on 2 cores): every acquisition, the
//! reconstruction of all 22 scanner poses, the inclinometer's three sweeps and the scores.
//! Peak memory is measured outside criterion (`/usr/bin/time -v digitus run …`).

use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml");
    let s = digitus::scenario::load_file(&path).unwrap();
    let mut g = c.benchmark_group("run");
    g.sample_size(10);
    g.bench_function("paper_toml", |b| {
        b.iter(|| digitus::score::score_run(&s, s.seed).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
