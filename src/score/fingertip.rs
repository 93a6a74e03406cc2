//! The fingertip of eqs. 11–12: the end of the distal phalanx in the proximal hinge's frame
//! [Xᵢ, Yᵢ], from the three relative joint angles and the hinge-to-hinge lengths.

use crate::paper::Logistic;

/// Eq. 11: fingertip (x, y), mm, for relative joint angles (degrees) and lengths (mm).
pub fn fingertip_mm(length_mm: [f64; 3], joint_deg: [f64; 3]) -> [f64; 2] {
    let mut phi = 0.0;
    let mut tip = [0.0; 2];
    for j in 0..3 {
        phi += joint_deg[j].to_radians();
        tip[0] += length_mm[j] * phi.cos();
        tip[1] += length_mm[j] * phi.sin();
    }
    tip
}

/// Eq. 12: the fingertip as a function of motor rotation θ (degrees), through the fitted
/// rotation laws p(θ), m(θ), d(θ).
pub fn fingertip_at(length_mm: [f64; 3], laws: &[Logistic; 3], theta_deg: f64) -> [f64; 2] {
    fingertip_mm(length_mm, laws.map(|l| l.eval(theta_deg)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_and_right_angled_fingers() {
        let l = [40.0, 25.0, 20.0];
        let t = fingertip_mm(l, [0.0; 3]);
        assert!((t[0] - 85.0).abs() < 1e-12 && t[1].abs() < 1e-12);
        // Proximal at 90°, the others straight: the finger points along +y.
        let t = fingertip_mm(l, [90.0, 0.0, 0.0]);
        assert!(t[0].abs() < 1e-9 && (t[1] - 85.0).abs() < 1e-9);
        // Medial turned back by 180°: the medial runs back down, the distal (straight on it)
        // too.
        let t = fingertip_mm(l, [0.0, 180.0, 0.0]);
        assert!((t[0] - (40.0 - 25.0 - 20.0)).abs() < 1e-9);
    }
}
