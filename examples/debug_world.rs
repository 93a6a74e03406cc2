use digitus::physics::{FingerWorld, Mechanism, equilibrium};
fn main() {
    let s = digitus::scenario::load_file(std::path::Path::new("scenarios/paper.toml")).unwrap();
    let m = Mechanism::from_scenario(&s);
    let lo = [m.joints[0].lower, m.joints[1].lower, m.joints[2].lower];
    println!("oracle {:?}", equilibrium(&m, 0.0, lo));
    let mut fw = FingerWorld::new(&m, 2e-3).unwrap();
    for k in 0..3000 {
        let q = fw.step(0.0);
        if k % 300 == 0 {
            println!(
                "{k} q={:?} w={:?} tau={:?} T={}",
                q,
                fw.joint_speeds(),
                m.net_torques(0.0, &q),
                m.actuator_tension(0.0, &q)
            );
        }
    }
}
