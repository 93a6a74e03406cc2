//! `digitus run` on paper.toml (target ≤ 2 s wall on 2 cores): every acquisition, the
//! reconstruction of all 22 scanner poses, the inclinometer's three sweeps and the scores.
//! Peak memory is measured outside criterion (`/usr/bin/time -v digitus run …`).
//!
//! `paper_toml_recorded`: the same run keeping what it saw, logged into a recording written
//! to a file and finished (footer), as `digitus run` does by default: the recording's cost is
//! the difference (target ≤ 20 % of the run).

use criterion::{Criterion, criterion_group, criterion_main};
use digitus::report::rr;

fn bench(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml");
    let s = digitus::scenario::load_file(&path).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("run");
    g.sample_size(10);
    g.bench_function("paper_toml", |b| {
        b.iter(|| digitus::run::Run::new(&s).report().unwrap())
    });
    let record = |report: &digitus::score::RunReport, scene: &digitus::report::RunScene| {
        // As `digitus run` writes it (cli/recording.rs): the uncompressed writer into a file.
        let f = std::fs::File::create(tmp.path().join("recording.rrd")).unwrap();
        let (sink, handle) =
            digitus::report::rrd_writer(std::io::BufWriter::with_capacity(1 << 20, f)).unwrap();
        let rec = rr::RecordingStreamBuilder::new(digitus::report::APPLICATION_ID)
            .buffered()
            .unwrap();
        rec.set_log_time_enabled(false);
        rec.set_sinks(vec![Box::new(sink) as Box<dyn rr::sink::LogSink>]);
        digitus::report::run_blueprint()
            .send(&rec, rr::blueprint::BlueprintActivation::default())
            .unwrap();
        digitus::report::record_run(&rec, report, Some(scene)).unwrap();
        rec.flush_blocking().unwrap();
        handle.finish().unwrap();
        rec.disconnect();
    };
    g.bench_function("paper_toml_recorded", |b| {
        b.iter(|| {
            let (report, scene) = digitus::run::Run::new(&s).report_and_scene().unwrap();
            record(&report, &scene);
        })
    });
    // The recording alone, of a run already scored.
    let (report, scene) = digitus::run::Run::new(&s).report_and_scene().unwrap();
    g.bench_function("recording_only", |b| b.iter(|| record(&report, &scene)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
