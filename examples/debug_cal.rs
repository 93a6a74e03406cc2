use digitus::physics::{TargetCurves, calibrate};
fn main() {
    let path = std::env::args()
        .nth(2)
        .unwrap_or("scenarios/paper.toml".into());
    let s = digitus::scenario::load_file(std::path::Path::new(&path)).unwrap();
    let text = std::fs::read_to_string("scenarios/targets/table1.csv").unwrap();
    let t = TargetCurves::from_csv(&text, "t").unwrap();
    let start = std::time::Instant::now();
    let r = calibrate(
        &s,
        &t,
        std::env::args().nth(1).map_or(0, |a| a.parse().unwrap()),
    )
    .unwrap();
    eprintln!(
        "{:?} evals={} rms={:?} max={:?} costs={:?}",
        start.elapsed(),
        r.evaluations,
        r.rms_deg,
        r.max_deg,
        r.attempt_costs
    );
    println!("{}", toml::to_string_pretty(&r.scenario).unwrap());
}
