use digitus::physics::{Mechanism, oracle_sweep};
fn main() {
    let s = digitus::scenario::load_file(std::path::Path::new("scenarios/paper.toml")).unwrap();
    let m = Mechanism::from_scenario(&s);
    let motors: Vec<f64> = (0..=180).map(|d| (d as f64).to_radians()).collect();
    let t = std::time::Instant::now();
    let q = oracle_sweep(&m, &motors);
    println!("{:?} {:?}", t.elapsed(), q.as_ref().map(|v| v[180]));
}
