use digitus::physics::{Mechanism, oracle_sweep};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let s = digitus::scenario::load_file(std::path::Path::new(&path)).unwrap();
    let m = Mechanism::from_scenario(&s);
    let motors: Vec<f64> = (0..=180)
        .step_by(6)
        .map(|d| (d as f64).to_radians())
        .collect();
    let q = oracle_sweep(&m, &motors).unwrap();
    for (t, qk) in motors.iter().zip(&q) {
        let tt = t.to_degrees();
        let p = digitus::paper::table1_deg(tt);
        println!(
            "{tt:5.0} {:7.2} {:7.2} | {:7.2} {:7.2} | {:7.2} {:7.2} | T={:.2} Ta={:.2}",
            qk[0].to_degrees(),
            p[0],
            qk[1].to_degrees(),
            p[1],
            qk[2].to_degrees(),
            p[2],
            m.actuator_tension(*t, qk),
            m.antagonist_tension(*t, qk)
        );
    }
}
