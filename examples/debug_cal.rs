use digitus::physics::{TargetCurves, calibrate};
fn main() {
    let s = digitus::scenario::load_file(std::path::Path::new("scenarios/paper.toml")).unwrap();
    let text = std::fs::read_to_string("scenarios/targets/table1.csv").unwrap();
    let t = TargetCurves::from_csv(&text, "t").unwrap();
    let start = std::time::Instant::now();
    let r = calibrate(&s, &t, 0).unwrap();
    println!("{:?} evals={} rms={:?} max={:?}", start.elapsed(), r.evaluations, r.rms_deg, r.max_deg);
    println!("{}", toml::to_string_pretty(&r.scenario).unwrap());
}
