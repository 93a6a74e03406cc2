//! A tendon that rubs in its channels (issue 21): the tendon as four elastic segments — pulley
//! to the proximal joint, then one inside each phalanx up to the fingertip anchor — separated
//! by its wraps over the channel exits at the three joints. Across a wrap of angle β the
//! tension may differ by at most the capstan ratio e^(±μβ); while it stays inside, the wrap
//! sticks (no tendon crosses it), and where it would leave, the wrap slips just enough to sit
//! on the bound, in the direction the tendon slides (a return mapping, as in plasticity: stick
//! is exact, not a steep viscous law, so a settled finger stays where friction holds it).
//!
//! State: the tendon moved distally across each wrap since the finger was built open (m).
//! Tension of segment k is its stiffness times its stretch (never negative: a tendon only
//! pulls); the stretches sum to the whole tendon's stretch, whatever the slips, so with μ = 0
//! the four tensions are equal and the tendon is the single spring [`Mechanism`] describes.
//!
//! The segment joining wrap j to wrap j + 1 runs inside phalanx j; the span across joint j
//! (what the joint's flexion takes up, `excursion`) belongs to the segment distal of the wrap,
//! since the wrap is lumped at the proximal link's channel exit. The torque on joint j is that
//! segment's tension times the moment arm.

use super::mechanism::Mechanism;

/// Gauss–Seidel sweeps over the three wraps before the one-by-one return mapping stops (each
/// sweep is exact for its wrap; three coupled wraps take about forty to reach round-off).
const MAX_SWEEPS: usize = 200;
/// Relative excess over the capstan ratio a wrap tolerates before it slips: well above the
/// round-off of the slips' solve, and than what the one-by-one mapping leaves (a tenth of it).
const RATIO_TOL: f64 = 1e-9;

/// One tendon's segments and slip state.
#[derive(Clone, Debug, PartialEq)]
pub struct Tendon {
    /// Stiffness of each segment, N/m.
    stiffness: [f64; 4],
    /// Capstan coefficient.
    mu: f64,
    /// Wrap at each joint's lower limit, rad; it grows one for one with the flexion.
    wrap: [f64; 3],
    lower: [f64; 3],
    /// Stretch of each segment with the finger open at zero drive and no slip, m.
    rest: [f64; 4],
    /// Tendon moved distally across each wrap, m.
    slip: [f64; 3],
}

impl Tendon {
    /// A tendon of these segment stiffnesses whose whole stretch, open at zero drive, is
    /// `reference_stretch` (m), shared out as one tension would share it.
    pub fn new(
        stiffness: [f64; 4],
        mu: f64,
        wrap: [f64; 3],
        lower: [f64; 3],
        reference_stretch: f64,
    ) -> Tendon {
        let compliance: f64 = stiffness.iter().map(|k| 1.0 / k).sum();
        Tendon {
            stiffness,
            mu,
            wrap,
            lower,
            rest: stiffness.map(|k| reference_stretch / (k * compliance)),
            slip: [0.0; 3],
        }
    }

    /// The actuator tendon of `m`, or None when it does not rub (one tension along it).
    pub fn actuator(m: &Mechanism) -> Option<Tendon> {
        let f = &m.friction;
        if f.actuator_mu == 0.0 {
            return None;
        }
        let lengths = segment_lengths(f.actuator_routing, &m.lengths);
        let whole: f64 = lengths.iter().sum();
        let stiffness = lengths.map(|l| m.tendon_stiffness * whole / l);
        Some(Tendon::new(
            stiffness,
            f.actuator_mu,
            f.actuator_wrap,
            m.joints.clone().map(|j| j.lower),
            m.pretension,
        ))
    }

    /// The antagonist line and its elastic element, or None when it does not rub.
    pub fn antagonist(m: &Mechanism) -> Option<Tendon> {
        let f = &m.friction;
        if f.antagonist_mu == 0.0 {
            return None;
        }
        let lengths = segment_lengths(f.antagonist_routing, &m.lengths);
        let whole: f64 = lengths.iter().sum();
        let axial = f.antagonist_line_stiffness * whole;
        let mut stiffness = lengths.map(|l| axial / l);
        // The elastic element sits in the first segment, in series with its share of line.
        stiffness[0] = 1.0 / (1.0 / m.antagonist_stiffness + 1.0 / stiffness[0]);
        let compliance: f64 = stiffness.iter().map(|k| 1.0 / k).sum();
        Some(Tendon::new(
            stiffness,
            f.antagonist_mu,
            f.antagonist_wrap,
            m.joints.clone().map(|j| j.lower),
            m.antagonist_preload * compliance,
        ))
    }

    /// The stiffest segment's stiffness, N/m.
    pub fn stiffest_segment(&self) -> f64 {
        self.stiffness.iter().copied().fold(0.0, f64::max)
    }

    /// The wrap at each joint at angles `q`, rad.
    pub fn wraps(&self, q: &[f64; 3]) -> [f64; 3] {
        std::array::from_fn(|j| (self.wrap[j] + q[j] - self.lower[j]).max(0.0))
    }

    /// The segments' stretches at `drive` (tendon wound in at the pulley, m) with each joint
    /// taking up `take_up` of the span across it (m).
    fn stretches(&self, drive: f64, take_up: &[f64; 3]) -> [f64; 4] {
        let s = self.slip;
        [
            self.rest[0] + drive + s[0],
            self.rest[1] - take_up[0] - s[0] + s[1],
            self.rest[2] - take_up[1] - s[1] + s[2],
            self.rest[3] - take_up[2] - s[2],
        ]
    }

    /// The four segments' tensions, N.
    pub fn tensions(&self, drive: f64, take_up: &[f64; 3]) -> [f64; 4] {
        let e = self.stretches(drive, take_up);
        std::array::from_fn(|k| self.stiffness[k] * e[k].max(0.0))
    }

    /// Lets each wrap slip where the tension ratio across it is past the capstan bound, until
    /// every wrap sits inside or on its bound. The wraps past their bound join the slipping
    /// set, and the slips of that set are solved at once (with the others held, the tensions
    /// are linear in them: one 3 × 3 system), until no held wrap is past its bound. Where the
    /// solution would leave a segment slack, the wraps are relaxed one at a time instead.
    pub fn relax(&mut self, drive: f64, take_up: &[f64; 3], q: &[f64; 3]) {
        let bounds = self.wraps(q).map(|b| (self.mu * b).exp());
        let mut slipping: [Option<f64>; 3] = [None; 3];
        for _ in 0..3 {
            let t = self.tensions(drive, take_up);
            let mut grew = false;
            for j in 0..3 {
                if slipping[j].is_some() {
                    continue;
                }
                // A wrap left on its bound by the last slip stays stuck through round-off.
                let past = bounds[j] * (1.0 + RATIO_TOL);
                if t[j + 1] > past * t[j] {
                    slipping[j] = Some(bounds[j]);
                    grew = true;
                } else if t[j] > past * t[j + 1] {
                    slipping[j] = Some(1.0 / bounds[j]);
                    grew = true;
                }
            }
            if !grew {
                return;
            }
            match self.solve_slips(drive, take_up, &slipping) {
                Some(slip) => self.slip = slip,
                None => {
                    // Holding the other wraps leaves a segment slack: relax them one at a
                    // time, then put those that ended on a bound exactly on it.
                    self.relax_one_by_one(drive, take_up, &bounds);
                    let t = self.tensions(drive, take_up);
                    let on: [Option<f64>; 3] = std::array::from_fn(|j| {
                        let near = |r: f64| (t[j + 1] - r * t[j]).abs() <= 1e-6 * t[j + 1];
                        if near(bounds[j]) {
                            Some(bounds[j])
                        } else if near(1.0 / bounds[j]) {
                            Some(1.0 / bounds[j])
                        } else {
                            None
                        }
                    });
                    if let Some(slip) = self.solve_slips(drive, take_up, &on) {
                        self.slip = slip;
                    }
                    return;
                }
            }
        }
    }

    /// The slips that put every wrap of `slipping` on its ratio (T_{j+1} = ratio·T_j) and hold
    /// the others; None when a segment would go slack (the tensions are not linear there).
    fn solve_slips(
        &self,
        drive: f64,
        take_up: &[f64; 3],
        slipping: &[Option<f64>; 3],
    ) -> Option<[f64; 3]> {
        // Stretch of each segment without slip: e_0 = r_0 + s_0, e_k = r_k − s_{k−1} + s_k.
        let r = [
            self.rest[0] + drive,
            self.rest[1] - take_up[0],
            self.rest[2] - take_up[1],
            self.rest[3] - take_up[2],
        ];
        let k = self.stiffness;
        let mut a = nalgebra::Matrix3::<f64>::zeros();
        let mut rhs = nalgebra::Vector3::<f64>::zeros();
        for j in 0..3 {
            match slipping[j] {
                None => {
                    a[(j, j)] = 1.0;
                    rhs[j] = self.slip[j];
                }
                Some(t) => {
                    // k_{j+1}·e_{j+1} − t·k_j·e_j = 0.
                    a[(j, j)] = -k[j + 1] - t * k[j];
                    if j < 2 {
                        a[(j, j + 1)] = k[j + 1];
                    }
                    if j > 0 {
                        a[(j, j - 1)] = t * k[j];
                    }
                    rhs[j] = t * k[j] * r[j] - k[j + 1] * r[j + 1];
                }
            }
        }
        let s = a.lu().solve(&rhs)?;
        let slip = [s[0], s[1], s[2]];
        let e = [
            r[0] + slip[0],
            r[1] - slip[0] + slip[1],
            r[2] - slip[1] + slip[2],
            r[3] - slip[2],
        ];
        (e.iter().all(|x| *x > 0.0) && slip.iter().all(|x| x.is_finite())).then_some(slip)
    }

    /// The return mapping one wrap at a time (Gauss–Seidel), each exact with its neighbours
    /// held: slower to converge than [`Self::solve_slips`], but right where segments go slack.
    fn relax_one_by_one(&mut self, drive: f64, take_up: &[f64; 3], bounds: &[f64; 3]) {
        for _ in 0..MAX_SWEEPS {
            let mut moved = 0.0f64;
            for j in 0..3 {
                let e = self.stretches(drive, take_up);
                let (kp, kd) = (self.stiffness[j], self.stiffness[j + 1]);
                let (tp, td) = (kp * e[j].max(0.0), kd * e[j + 1].max(0.0));
                let past = bounds[j] * (1.0 + 0.1 * RATIO_TOL);
                let target = if td > past * tp {
                    bounds[j]
                } else if tp > past * td {
                    1.0 / bounds[j]
                } else {
                    continue;
                };
                // Segment j's stretch is a + s and segment j + 1's is b − s, s this wrap's slip.
                let s = self.slip[j];
                let (a, b) = (e[j] - s, e[j + 1] + s);
                let next = if a + b > 0.0 {
                    (kd * b - target * kp * a) / (kd + target * kp)
                } else {
                    // Both segments slack wherever the slip: none is needed to make them so.
                    s.clamp(b, -a)
                };
                moved = moved.max((next - s).abs());
                self.slip[j] = next;
            }
            if moved == 0.0 {
                break;
            }
        }
    }

    /// The four tensions with the ratio across wrap j set to e^(f_j·μβ_j), f_j ∈ [−1, 1], and
    /// the tendon's whole stretch shared out accordingly (the slips any history could have
    /// left). The oracle's dead band ranges over these.
    pub fn tensions_at_ratios(
        &self,
        drive: f64,
        take_up: &[f64; 3],
        q: &[f64; 3],
        fractions: &[f64; 3],
    ) -> [f64; 4] {
        let whole: f64 = self.stretches(drive, take_up).iter().sum();
        if whole <= 0.0 {
            // A segment cannot be taut beside a slack one across a finite ratio.
            return [0.0; 4];
        }
        let wraps = self.wraps(q);
        let mut relative = [1.0; 4];
        for j in 0..3 {
            relative[j + 1] =
                relative[j] * (fractions[j].clamp(-1.0, 1.0) * self.mu * wraps[j]).exp();
        }
        let compliance: f64 = (0..4).map(|k| relative[k] / self.stiffness[k]).sum();
        let first = whole / compliance;
        relative.map(|r| first * r)
    }
}

/// Lengths of the four segments: the routing from the pulley, then each phalanx.
fn segment_lengths(routing: f64, lengths: &[f64; 3]) -> [f64; 4] {
    [routing, lengths[0], lengths[1], lengths[2]]
}

/// What the pulley and the two tendons add to the world's state: the slips of each rubbing
/// tendon and where the pulley sits within the servo's backlash.
#[derive(Clone, Debug, PartialEq)]
pub struct Tendons {
    actuator: Option<Tendon>,
    antagonist: Option<Tendon>,
    /// Pulley angle, rad.
    pulley: f64,
}

impl Tendons {
    /// The tendons of `m`, built with the finger open and the pulley at zero.
    pub fn new(m: &Mechanism) -> Tendons {
        Tendons {
            actuator: Tendon::actuator(m),
            antagonist: Tendon::antagonist(m),
            pulley: 0.0,
        }
    }

    /// The pulley angle, rad.
    pub fn pulley(&self) -> f64 {
        self.pulley
    }

    /// Moves the pulley with the servo at `servo` (rad) within the backlash, to the side the
    /// tendons' load on it pulls (it floats where it is when the load is nil), then lets the
    /// wraps slip where they must.
    pub fn update(&mut self, m: &Mechanism, servo: f64, q: &[f64; 3]) {
        let half = 0.5 * m.friction.backlash;
        if half == 0.0 {
            self.pulley = servo;
        } else {
            let [act, ant] = self.at_pulley(m, q);
            // The actuator unwinds the pulley; the antagonist, paid out as it winds, winds it.
            let load = ant * m.antagonist_pulley_radius - act * m.pulley_radius;
            self.pulley = if load < 0.0 {
                servo - half
            } else if load > 0.0 {
                servo + half
            } else {
                self.pulley.clamp(servo - half, servo + half)
            };
        }
        let p = self.pulley;
        if let Some(t) = &mut self.actuator {
            t.relax(actuator_drive(m, p), &actuator_take_up(m, q), q);
        }
        if let Some(t) = &mut self.antagonist {
            t.relax(antagonist_drive(m, p), &antagonist_take_up(m, q), q);
        }
    }

    /// The actuator's and the antagonist's tensions at the pulley, N.
    pub fn at_pulley(&self, m: &Mechanism, q: &[f64; 3]) -> [f64; 2] {
        let [a, n] = self.crossing_segments(m, q);
        [a[0], n[0]]
    }

    /// Each tendon's four segment tensions (pulley side first), N.
    pub fn crossing_segments(&self, m: &Mechanism, q: &[f64; 3]) -> [[f64; 4]; 2] {
        let p = self.pulley;
        let act = match &self.actuator {
            Some(t) => t.tensions(actuator_drive(m, p), &actuator_take_up(m, q)),
            None => [m.actuator_tension(p, q); 4],
        };
        let ant = match &self.antagonist {
            Some(t) => t.tensions(antagonist_drive(m, p), &antagonist_take_up(m, q)),
            None => [m.antagonist_tension(p, q); 4],
        };
        [act, ant]
    }

    /// The tension of each tendon where it crosses each joint (the segment distal of the
    /// joint's wrap), N: `[actuator, antagonist]`.
    pub fn crossing(&self, m: &Mechanism, q: &[f64; 3]) -> [[f64; 3]; 2] {
        let [a, n] = self.crossing_segments(m, q);
        [[a[1], a[2], a[3]], [n[1], n[2], n[3]]]
    }

    /// Generalized torques of the two tendons on each joint (positive closes), N·m. Without
    /// rubbing or backlash, exactly [`Mechanism::tendon_torques`].
    pub fn torques(&self, m: &Mechanism, q: &[f64; 3]) -> [f64; 3] {
        self.torques_of(m, q, &self.crossing_segments(m, q))
    }

    /// [`Tendons::torques`] from segment tensions already computed by
    /// [`Tendons::crossing_segments`] at the same state, so that a step computes them once.
    pub fn torques_of(&self, m: &Mechanism, q: &[f64; 3], segments: &[[f64; 4]; 2]) -> [f64; 3] {
        if self.actuator.is_none() && self.antagonist.is_none() {
            return m.tendon_torques(self.pulley, q);
        }
        let [a, n] = segments;
        let crossing = |t: &[f64; 4]| [t[1], t[2], t[3]];
        joint_torques(m, q, &crossing(a), &crossing(n))
    }
}

/// Generalized torques of tendons of these crossing tensions, N·m.
pub(crate) fn joint_torques(
    m: &Mechanism,
    q: &[f64; 3],
    actuator: &[f64; 3],
    antagonist: &[f64; 3],
) -> [f64; 3] {
    std::array::from_fn(|j| {
        actuator[j] * m.joints[j].moment_arm(q[j]) - antagonist[j] * m.joints[j].antagonist_arm
    })
}

/// Actuator tendon wound in at pulley angle `p`, m.
pub(crate) fn actuator_drive(m: &Mechanism, p: f64) -> f64 {
    m.pulley_radius * p
}

/// Actuator tendon each joint takes up across its span, m.
pub(crate) fn actuator_take_up(m: &Mechanism, q: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|j| m.joints[j].excursion(q[j]))
}

/// Antagonist line wound in at pulley angle `p` (it is paid out: negative), m.
pub(crate) fn antagonist_drive(m: &Mechanism, p: f64) -> f64 {
    -m.antagonist_pulley_radius * p
}

/// Antagonist line each joint takes up across its span (flexion pays it out: negative), m.
pub(crate) fn antagonist_take_up(m: &Mechanism, q: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|j| -m.joints[j].antagonist_arm * (q[j] - m.joints[j].lower))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tendon(mu: f64) -> Tendon {
        Tendon::new(
            [4e4, 9e4, 1.3e5, 1.6e5],
            mu,
            [0.3, 0.5, 0.2],
            [0.0; 3],
            1e-4,
        )
    }

    #[test]
    fn without_friction_every_segment_carries_the_tension_of_one_spring() {
        let mut t = tendon(0.0);
        let (drive, take_up, q) = (3e-3, [1e-3, 4e-4, 7e-4], [0.4, 0.6, 0.5]);
        t.relax(drive, &take_up, &q);
        let tensions = t.tensions(drive, &take_up);
        let whole = 1e-4 + drive - take_up.iter().sum::<f64>();
        let series = 1.0 / t.stiffness.iter().map(|k| 1.0 / k).sum::<f64>();
        for k in 0..4 {
            assert!(
                (tensions[k] - series * whole).abs() < 1e-12 * tensions[k],
                "{tensions:?}"
            );
        }
    }

    #[test]
    fn a_slipping_wrap_sits_on_its_capstan_bound_and_a_sticking_one_holds() {
        let mut t = tendon(0.2);
        let q = [0.4, 0.6, 0.5];
        let take_up = [1e-3, 4e-4, 7e-4];
        // Wind in: the tendon slides towards the pulley, tension falls distally at e^(−μβ).
        t.relax(3e-3, &take_up, &q);
        let wound = t.tensions(3e-3, &take_up);
        let wraps = t.wraps(&q);
        for j in 0..3 {
            let expected = (-0.2 * wraps[j]).exp();
            assert!(
                (wound[j + 1] / wound[j] - expected).abs() < 1e-9,
                "wrap {j}: {wound:?}"
            );
        }
        // Give back a little: every ratio lies inside its bounds, nothing slips.
        let before = t.slip;
        t.relax(2.99e-3, &take_up, &q);
        assert_eq!(t.slip, before);
        let held = t.tensions(2.99e-3, &take_up);
        for j in 0..3 {
            let r = held[j + 1] / held[j];
            let b = (0.2 * wraps[j]).exp();
            assert!(r > 1.0 / b && r < b, "wrap {j}: {r}");
        }
        // Give back a lot: the tendon slides distally, tension rises at e^(+μβ).
        t.relax(2.2e-3, &take_up, &q);
        let unwound = t.tensions(2.2e-3, &take_up);
        for j in 0..3 {
            assert!(
                (unwound[j + 1] / unwound[j] - (0.2 * wraps[j]).exp()).abs() < 1e-9,
                "wrap {j}: {unwound:?}"
            );
        }
        // The whole stretch is shared, not lost.
        let e = t.stretches(2.2e-3, &take_up);
        let whole = 1e-4 + 2.2e-3 - take_up.iter().sum::<f64>();
        assert!((e.iter().sum::<f64>() - whole).abs() < 1e-15);
    }

    #[test]
    fn ratios_span_the_tensions_a_history_can_leave() {
        let mut t = tendon(0.2);
        let q = [0.4, 0.6, 0.5];
        let take_up = [1e-3, 4e-4, 7e-4];
        t.relax(3e-3, &take_up, &q);
        let wound = t.tensions(3e-3, &take_up);
        let closing = t.tensions_at_ratios(3e-3, &take_up, &q, &[-1.0; 3]);
        for k in 0..4 {
            assert!(
                (wound[k] - closing[k]).abs() < 1e-9 * wound[0],
                "{wound:?} {closing:?}"
            );
        }
        assert_eq!(
            t.tensions_at_ratios(-1.0, &take_up, &q, &[0.0; 3]),
            [0.0; 4]
        );
    }
}
