use digitus::physics::{Mechanism, ORACLE_ITERATIONS, oracle_sweep};
use rand::Rng;
fn main() {
    let s = digitus::scenario::load_file(std::path::Path::new("scenarios/paper.toml")).unwrap();
    let m0 = Mechanism::from_scenario(&s);
    let motors: Vec<f64> = (0..=180).map(|d| (d as f64).to_radians()).collect();
    let mut r = digitus::rng::stream(1, "x", 0);
    for trial in 0..40 {
        let mut m = m0.clone();
        for j in m.joints.iter_mut() {
            j.stiffness *= (r.random_range(-1.0..1.0f64) * 0.7).exp();
            j.rest += r.random_range(-0.3..0.3);
            j.arm[0] *= (r.random_range(-1.0..1.0f64) * 0.5).exp();
        }
        m.antagonist_stiffness *= (r.random_range(-1.0..1.0f64) * 1.5).exp();
        m.antagonist_preload *= (r.random_range(-1.0..1.0f64) * 1.5).exp();
        let before = ORACLE_ITERATIONS.with(|c| c.get());
        let t = std::time::Instant::now();
        let q = oracle_sweep(&m, &motors);
        let it = ORACLE_ITERATIONS.with(|c| c.get()) - before;
        println!("{trial} {:?} iters={it} ok={}", t.elapsed(), q.is_ok());
    }
}
