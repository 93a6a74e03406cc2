//! The finger's statics in SI units: hinge springs and limits, the two tendons and their
//! moment arms, the masses under gravity. Both the rapier sweep and the oracle evaluate the
//! tendon forces through this one definition, so they differ only in how they find equilibrium.

use glam::DVec3;

use super::truth::LinkPose;
use crate::Phalanx;
use crate::scenario::Scenario;

const MM: f64 = 1e-3;
const DEG: f64 = std::f64::consts::PI / 180.0;

/// One hinge with the actuator-tendon moment arm r(x) = c0 + c1·x + c2·x², x = q − lower (rad).
#[derive(Clone, Debug, PartialEq)]
pub struct JointModel {
    pub lower: f64,
    pub upper: f64,
    /// Torsional stiffness, N·m/rad.
    pub stiffness: f64,
    /// Spring rest angle, rad.
    pub rest: f64,
    /// Coulomb friction torque, N·m.
    pub friction: f64,
    /// Moment arm coefficients: m, m/rad, m/rad².
    pub arm: [f64; 3],
    /// Antagonist moment arm, m.
    pub antagonist_arm: f64,
}

impl JointModel {
    /// Actuator moment arm at joint angle `q`.
    pub fn moment_arm(&self, q: f64) -> f64 {
        let x = q - self.lower;
        self.arm[0] + x * (self.arm[1] + x * self.arm[2])
    }

    /// Actuator tendon taken up by the joint from its lower limit to `q`: ∫ r dq.
    pub fn excursion(&self, q: f64) -> f64 {
        let x = q - self.lower;
        x * (self.arm[0] + x * (self.arm[1] / 2.0 + x * self.arm[2] / 3.0))
    }

    /// Derivative of the moment arm with respect to q.
    pub fn moment_arm_slope(&self, q: f64) -> f64 {
        self.arm[1] + 2.0 * self.arm[2] * (q - self.lower)
    }
}

/// What rubs beyond the pins' constant friction, and the servo's lost motion (issue 21), in
/// SI units. [`FrictionModel::none`] is a finger whose tendons carry one tension each.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrictionModel {
    /// Capstan coefficient of the actuator tendon in its channels.
    pub actuator_mu: f64,
    /// Actuator tendon's wrap at each joint with the joint on its lower limit, rad.
    pub actuator_wrap: [f64; 3],
    /// Actuator tendon from the pulley to the proximal joint's wrap, m.
    pub actuator_routing: f64,
    pub antagonist_mu: f64,
    pub antagonist_wrap: [f64; 3],
    pub antagonist_routing: f64,
    /// Axial stiffness of the antagonist line over its whole free length, N/m.
    pub antagonist_line_stiffness: f64,
    /// Each joint's pin radius, m, and its Coulomb coefficient: friction μ·r·|reaction|.
    pub pin_radius: [f64; 3],
    pub pin_mu: [f64; 3],
    /// Lost motion between servo and pulley, rad.
    pub backlash: f64,
}

impl FrictionModel {
    pub fn none() -> FrictionModel {
        FrictionModel::default()
    }

    /// Whether anything of issue 21 is on: a rubbing tendon, a pin's load-dependent friction or
    /// backlash (the routing lengths alone change nothing).
    pub fn is_on(&self) -> bool {
        self.actuator_mu > 0.0
            || self.antagonist_mu > 0.0
            || self.loads_pins()
            || self.backlash > 0.0
    }

    /// Whether any pin's friction depends on its load.
    pub fn loads_pins(&self) -> bool {
        (0..3).any(|j| self.pin_mu[j] * self.pin_radius[j] > 0.0)
    }
}

/// The whole finger in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Mechanism {
    pub joints: [JointModel; 3],
    /// Hinge-to-hinge lengths, m.
    pub lengths: [f64; 3],
    pub radii: [f64; 3],
    pub masses: [f64; 3],
    /// Distance of each phalanx's centre of mass from its proximal hinge along its axis, m.
    pub com: [f64; 3],
    pub base_length: f64,
    pub base_radius: f64,
    /// Motor pulley radius, m.
    pub pulley_radius: f64,
    /// Actuator tendon stiffness, N/m.
    pub tendon_stiffness: f64,
    /// Actuator tendon stretch at zero shaft rotation, joints on their lower stops, m.
    pub pretension: f64,
    pub antagonist_pulley_radius: f64,
    /// Elastic element stiffness, N/m.
    pub antagonist_stiffness: f64,
    /// Elastic element tension at zero shaft rotation, joints on their lower stops, N.
    pub antagonist_preload: f64,
    /// Gravity in the base frame, m/s².
    pub gravity: [f64; 3],
    /// Radial clearance of each phalanx's proximal pin in its hole, m.
    pub clearance: [f64; 3],
    /// Torque on each phalanx from outside the finger (an instrument's cable), about +z,
    /// N·m; reacted by the world, not by the neighbouring phalanx.
    pub external_torques: [f64; 3],
    pub friction: FrictionModel,
}

impl Mechanism {
    pub fn from_scenario(s: &Scenario) -> Mechanism {
        let joint = |p: Phalanx| {
            let j = s.joints.get(p);
            JointModel {
                lower: j.lower_limit_deg * DEG,
                upper: j.upper_limit_deg * DEG,
                stiffness: j.spring_stiffness_nmm_per_deg * MM / DEG,
                rest: j.spring_rest_deg * DEG,
                friction: j.friction_nmm * MM,
                arm: [
                    j.moment_arm_mm * MM,
                    j.moment_arm_slope_mm_per_deg * MM / DEG,
                    j.moment_arm_curvature_mm_per_deg2 * MM / (DEG * DEG),
                ],
                antagonist_arm: j.antagonist_moment_arm_mm * MM,
            }
        };
        let g = |p: Phalanx| s.phalanges.get(p);
        Mechanism {
            joints: Phalanx::ALL.map(joint),
            lengths: Phalanx::ALL.map(|p| g(p).length_mm * MM),
            radii: Phalanx::ALL.map(|p| g(p).radius_mm * MM),
            masses: Phalanx::ALL.map(|p| g(p).mass_g * 1e-3),
            com: Phalanx::ALL.map(|p| 0.5 * g(p).length_mm * MM),
            base_length: s.base.length_mm * MM,
            base_radius: s.base.radius_mm * MM,
            pulley_radius: s.actuator.pulley_radius_mm * MM,
            tendon_stiffness: s.actuator.tendon_stiffness_n_per_mm / MM,
            pretension: s.actuator.pretension_mm * MM,
            antagonist_pulley_radius: s.antagonist.pulley_radius_mm * MM,
            antagonist_stiffness: s.antagonist.stiffness_n_per_mm / MM,
            antagonist_preload: s.antagonist.preload_n,
            gravity: s.physics.gravity_mm_per_s2.map(|a| a * MM),
            clearance: Phalanx::ALL.map(|p| g(p).pin.clearance_mm * MM),
            external_torques: [0.0; 3],
            friction: FrictionModel {
                actuator_mu: s.actuator.channel_friction,
                actuator_wrap: Phalanx::ALL.map(|p| s.joints.get(p).tendon_wrap_deg * DEG),
                actuator_routing: s.actuator.routing_length_mm * MM,
                antagonist_mu: s.antagonist.channel_friction,
                antagonist_wrap: Phalanx::ALL.map(|p| s.joints.get(p).antagonist_wrap_deg * DEG),
                antagonist_routing: s.antagonist.routing_length_mm * MM,
                antagonist_line_stiffness: s.antagonist.line_stiffness_n_per_mm / MM,
                pin_radius: Phalanx::ALL.map(|p| g(p).pin.radius_mm * MM),
                pin_mu: Phalanx::ALL.map(|p| g(p).pin.friction_coefficient),
                backlash: s.actuator.backlash_deg * DEG,
            },
        }
    }

    /// Writes the calibratable values back into a scenario (the inverse of `from_scenario`
    /// for the fields calibration changes).
    pub fn write_into(&self, s: &mut Scenario) {
        for p in Phalanx::ALL {
            let m = &self.joints[p.index()];
            let j = s.joints.get_mut(p);
            j.spring_stiffness_nmm_per_deg = m.stiffness / MM * DEG;
            j.spring_rest_deg = m.rest / DEG;
            j.moment_arm_mm = m.arm[0] / MM;
            j.moment_arm_slope_mm_per_deg = m.arm[1] / MM * DEG;
            j.moment_arm_curvature_mm_per_deg2 = m.arm[2] / MM * DEG * DEG;
            j.antagonist_moment_arm_mm = m.antagonist_arm / MM;
        }
        s.actuator.pretension_mm = self.pretension / MM;
        s.antagonist.pulley_radius_mm = self.antagonist_pulley_radius / MM;
        s.antagonist.stiffness_n_per_mm = self.antagonist_stiffness * MM;
        s.antagonist.preload_n = self.antagonist_preload;
    }

    /// Actuator tendon stretch at shaft rotation `motor` (rad) and joint angles `q`.
    pub fn actuator_stretch(&self, motor: f64, q: &[f64; 3]) -> f64 {
        let taken: f64 = (0..3).map(|i| self.joints[i].excursion(q[i])).sum();
        self.pretension + self.pulley_radius * motor - taken
    }

    /// Actuator tendon tension, N (a tendon only pulls).
    pub fn actuator_tension(&self, motor: f64, q: &[f64; 3]) -> f64 {
        self.tendon_stiffness * self.actuator_stretch(motor, q).max(0.0)
    }

    /// Elastic-element stretch beyond its slack length, m.
    fn antagonist_extension(&self, motor: f64, q: &[f64; 3]) -> f64 {
        let paid: f64 = (0..3)
            .map(|i| self.joints[i].antagonist_arm * (q[i] - self.joints[i].lower))
            .sum();
        paid - self.antagonist_pulley_radius * motor
            + self.antagonist_preload / self.antagonist_stiffness
    }

    /// Antagonist tendon tension, N.
    pub fn antagonist_tension(&self, motor: f64, q: &[f64; 3]) -> f64 {
        self.antagonist_stiffness * self.antagonist_extension(motor, q).max(0.0)
    }

    /// Generalized torques of the two tendons on each joint (positive closes), N·m.
    pub fn tendon_torques(&self, motor: f64, q: &[f64; 3]) -> [f64; 3] {
        let t = self.actuator_tension(motor, q);
        let ta = self.antagonist_tension(motor, q);
        std::array::from_fn(|i| {
            t * self.joints[i].moment_arm(q[i]) - ta * self.joints[i].antagonist_arm
        })
    }

    /// Generalized torques of the hinge springs, N·m.
    pub fn spring_torques(&self, q: &[f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| -self.joints[i].stiffness * (q[i] - self.joints[i].rest))
    }

    /// Absolute angles of the phalanx axes in the base frame (from +x, about +z).
    pub fn absolute_angles(q: &[f64; 3]) -> [f64; 3] {
        [q[0], q[0] + q[1], q[0] + q[1] + q[2]]
    }

    /// Hinge positions (proximal, medial, distal hinges) and the fingertip, m, in the xy-plane.
    pub fn hinge_points(&self, q: &[f64; 3]) -> [[f64; 2]; 4] {
        let phi = Self::absolute_angles(q);
        let mut pts = [[0.0; 2]; 4];
        for j in 0..3 {
            pts[j + 1] = [
                pts[j][0] + self.lengths[j] * phi[j].cos(),
                pts[j][1] + self.lengths[j] * phi[j].sin(),
            ];
        }
        pts
    }

    /// Generalized gravity torques (−∂V_g/∂q), N·m.
    pub fn gravity_torques(&self, q: &[f64; 3]) -> [f64; 3] {
        let phi = Self::absolute_angles(q);
        let [gx, gy, _] = self.gravity;
        // Force on each mass: m·g. Torque about hinge i from mass j ≥ i: (c_j − h_i) × F.
        let pts = self.hinge_points(q);
        let com: [[f64; 2]; 3] = std::array::from_fn(|j| {
            [
                pts[j][0] + self.com[j] * phi[j].cos(),
                pts[j][1] + self.com[j] * phi[j].sin(),
            ]
        });
        std::array::from_fn(|i| {
            (i..3)
                .map(|j| {
                    let dx = com[j][0] - pts[i][0];
                    let dy = com[j][1] - pts[i][1];
                    self.masses[j] * (dx * gy - dy * gx)
                })
                .sum()
        })
    }

    /// Gravity potential energy, J.
    fn gravity_potential(&self, q: &[f64; 3]) -> f64 {
        let phi = Self::absolute_angles(q);
        let pts = self.hinge_points(q);
        let [gx, gy, _] = self.gravity;
        (0..3)
            .map(|j| {
                let cx = pts[j][0] + self.com[j] * phi[j].cos();
                let cy = pts[j][1] + self.com[j] * phi[j].sin();
                -self.masses[j] * (gx * cx + gy * cy)
            })
            .sum()
    }

    /// Generalized torques of the external torques on the phalanges, N·m: a torque on
    /// phalanx j turns every joint proximal of it (its absolute angle is q₀ + … + q_j).
    pub fn external_joint_torques(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.external_torques[i..].iter().sum())
    }

    /// Total potential energy (tendons, elastic element, hinge springs, gravity, the external
    /// torques as constant torques), J. Its negative gradient is [`Self::net_torques`].
    pub fn potential(&self, motor: f64, q: &[f64; 3]) -> f64 {
        let e = self.actuator_stretch(motor, q).max(0.0);
        let a = self.antagonist_extension(motor, q).max(0.0);
        let springs: f64 = (0..3)
            .map(|i| 0.5 * self.joints[i].stiffness * (q[i] - self.joints[i].rest).powi(2))
            .sum();
        let phi = Self::absolute_angles(q);
        let external: f64 = (0..3).map(|j| self.external_torques[j] * phi[j]).sum();
        0.5 * self.tendon_stiffness * e * e
            + 0.5 * self.antagonist_stiffness * a * a
            + springs
            + self.gravity_potential(q)
            - external
    }

    /// Sum of all generalized torques except friction and limits, N·m.
    pub fn net_torques(&self, motor: f64, q: &[f64; 3]) -> [f64; 3] {
        let t = self.tendon_torques(motor, q);
        let s = self.spring_torques(q);
        let g = self.gravity_torques(q);
        let x = self.external_joint_torques();
        std::array::from_fn(|i| t[i] + s[i] + g[i] + x[i])
    }

    /// The links as they sit in their pins' clearance: each phalanx, and everything distal of
    /// it, displaced from its nominal place on its proximal pin by that pin's clearance, in
    /// the direction of the load the pin carries — the force the rest of the finger puts on
    /// the chain from that phalanx to the tip, in the flexion plane (the clearance is radial).
    /// That force is the subchain's weight and the two tendons' tensions; each tendon pulls
    /// the subchain towards the base along the bisector of the two links it joins there (an
    /// assumption of this model, which has moment arms, not tendon paths: the tendon crosses
    /// the joint between the channels of both links). The statics keep the nominal hinge: a
    /// clearance of hundredths of a millimetre changes the moment arms by well under 1 %.
    /// Joint angles, the rotations about the pins, are unchanged. `links` in m; `crossing`:
    /// the two tendons' tensions summed where they cross each joint, N (see [`Self::pin_loads`]).
    pub fn seated_links(&self, links: [LinkPose; 3], crossing: [f64; 3]) -> [LinkPose; 3] {
        if self.clearance.iter().all(|c| *c == 0.0) {
            return links;
        }
        let loads = self.pin_loads(links.map(|l| l.axis), crossing);
        let mut out = links;
        let mut shift = DVec3::ZERO;
        for p in 0..3 {
            // No load, no preferred side: the link stays centred.
            if self.clearance[p] > 0.0 && loads[p].length() > 1e-12 {
                shift += loads[p].normalize() * self.clearance[p];
            }
            out[p].hinge += shift;
        }
        out
    }

    /// The force each pin carries, N, in the flexion plane: the weight of the chain from its
    /// phalanx to the tip and the pull of the tendons crossing the joint (`crossing`: the two
    /// tendons' tensions summed), which pull that chain towards the base along the bisector of
    /// the two links the joint joins — an assumption of this model, which has moment arms,
    /// not tendon paths. `axes`: the phalanges' directions in the base frame.
    pub fn pin_loads(&self, axes: [DVec3; 3], crossing: [f64; 3]) -> [DVec3; 3] {
        let [gx, gy, _] = self.gravity;
        std::array::from_fn(|p| {
            let before = if p == 0 { DVec3::X } else { axes[p - 1] };
            let bisector = (before + axes[p]).normalize_or_zero();
            let weight: f64 = self.masses[p..].iter().sum();
            let mut load = -bisector * crossing[p].max(0.0) + DVec3::new(gx, gy, 0.0) * weight;
            load.z = 0.0;
            load
        })
    }

    /// Each pin's friction torque at angles `q` with these crossing tensions (the two
    /// tendons' summed), N·m: its constant part and μ·r·|load|.
    pub fn pin_friction(&self, q: &[f64; 3], crossing: [f64; 3]) -> [f64; 3] {
        let f = &self.friction;
        let constant = self.joints.clone().map(|j| j.friction);
        if !f.loads_pins() {
            return constant;
        }
        let phi = Self::absolute_angles(q);
        let axes = phi.map(|a| DVec3::new(a.cos(), a.sin(), 0.0));
        let loads = self.pin_loads(axes, crossing);
        std::array::from_fn(|j| constant[j] + f.pin_mu[j] * f.pin_radius[j] * loads[j].length())
    }

    /// Upper bound of the joint-space stiffness of the tendons and springs, N·m/rad: sizes the
    /// numerical armature of the rapier model.
    pub fn stiffest_mode(&self) -> f64 {
        let arms: f64 = self
            .joints
            .iter()
            .map(|j| {
                let r = (0..=20)
                    .map(|k| {
                        j.moment_arm(j.lower + (j.upper - j.lower) * k as f64 / 20.0)
                            .abs()
                    })
                    .fold(0.0, f64::max);
                r * r
            })
            .sum();
        let anta: f64 = self.joints.iter().map(|j| j.antagonist_arm.powi(2)).sum();
        let springs = self.joints.iter().map(|j| j.stiffness).fold(0.0, f64::max);
        // A rubbing tendon's sticking wraps leave a joint against one segment alone, stiffer
        // than the whole tendon by the ratio of their lengths.
        let tendon = super::tendon::Tendon::actuator(self)
            .map_or(self.tendon_stiffness, |t| t.stiffest_segment());
        let antagonist = super::tendon::Tendon::antagonist(self)
            .map_or(self.antagonist_stiffness, |t| t.stiffest_segment());
        tendon * arms + antagonist * anta + springs
    }

    /// The softest hinge spring, N·m/rad: sizes the numerical damping.
    pub fn softest_mode(&self) -> f64 {
        self.joints
            .iter()
            .map(|j| j.stiffness)
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mech() -> Mechanism {
        let j = JointModel {
            lower: 0.1,
            upper: 1.5,
            stiffness: 0.02,
            rest: -0.3,
            friction: 0.0,
            arm: [0.006, -0.001, 0.0005],
            antagonist_arm: 0.003,
        };
        Mechanism {
            joints: [j.clone(), j.clone(), j],
            lengths: [0.045, 0.03, 0.025],
            radii: [0.008; 3],
            masses: [0.009, 0.007, 0.005],
            com: [0.0225, 0.015, 0.0125],
            base_length: 0.03,
            base_radius: 0.009,
            pulley_radius: 0.01,
            tendon_stiffness: 2e5,
            pretension: 0.001,
            antagonist_pulley_radius: 0.004,
            antagonist_stiffness: 500.0,
            antagonist_preload: 2.0,
            gravity: [0.0, -9.81, 0.0],
            clearance: [0.0; 3],
            external_torques: [0.0; 3],
            friction: FrictionModel::none(),
        }
    }

    #[test]
    fn torques_are_the_negative_gradient_of_the_potential() {
        let m = mech();
        let q = [0.4, 0.7, 0.3];
        let motor = 1.2;
        let tau = m.net_torques(motor, &q);
        for i in 0..3 {
            let h = 1e-7;
            let mut a = q;
            let mut b = q;
            a[i] += h;
            b[i] -= h;
            let grad = (m.potential(motor, &a) - m.potential(motor, &b)) / (2.0 * h);
            assert!(
                (tau[i] + grad).abs() < 1e-6 * tau[i].abs().max(1e-3),
                "joint {i}: {} vs {}",
                tau[i],
                -grad
            );
        }
    }

    /// The links of `m` at `q` as the rapier world reports them: on their nominal pins.
    fn nominal_links(m: &Mechanism, q: &[f64; 3]) -> [LinkPose; 3] {
        let pts = m.hinge_points(q);
        let phi = Mechanism::absolute_angles(q);
        std::array::from_fn(|j| LinkPose {
            hinge: DVec3::new(pts[j][0], pts[j][1], 0.0),
            axis: DVec3::new(phi[j].cos(), phi[j].sin(), 0.0),
            angle: phi[j],
        })
    }

    #[test]
    fn clearance_seats_each_link_its_clearance_away_along_the_load() {
        let mut m = mech();
        m.clearance = [20e-6, 0.0, 50e-6];
        let q = [0.3, 0.9, 0.6];
        let nominal = nominal_links(&m, &q);
        // Without gravity the load is the tendons' pull towards the base, along the bisector
        // of the links each pin joins (the base runs along +x into the proximal pin).
        m.gravity = [0.0; 3];
        let seated = m.seated_links(nominal, [5.5; 3]);
        let end = |l: &LinkPose, j: usize| l.hinge + l.axis * m.lengths[j];
        for j in 0..3 {
            assert_eq!(seated[j].axis, nominal[j].axis, "a clearance turns no link");
            let seat = if j == 0 {
                DVec3::ZERO
            } else {
                end(&seated[j - 1], j - 1)
            };
            let gap = seated[j].hinge - seat;
            assert!(
                (gap.length() - m.clearance[j]).abs() < 1e-15,
                "link {j}: {gap}"
            );
            if m.clearance[j] > 0.0 {
                let before = if j == 0 {
                    DVec3::X
                } else {
                    nominal[j - 1].axis
                };
                let bisector = (before + nominal[j].axis).normalize();
                let cos = gap.normalize().dot(-bisector);
                assert!(
                    (cos - 1.0).abs() < 1e-12,
                    "link {j}: along {cos} of the pull"
                );
            }
        }
        // Slack tendons: each subchain hangs on its pin, displaced along gravity.
        m.gravity = [0.0, -9.81, 0.0];
        let hanging = m.seated_links(nominal, [0.0; 3]);
        let drop = hanging[0].hinge - nominal[0].hinge;
        assert!(
            (drop - DVec3::new(0.0, -20e-6, 0.0)).length() < 1e-15,
            "{drop}"
        );
        let drop = hanging[2].hinge - nominal[2].hinge;
        assert!(
            (drop - DVec3::new(0.0, -70e-6, 0.0)).length() < 1e-15,
            "{drop}"
        );
        // No clearance: the links as given, bit for bit.
        m.clearance = [0.0; 3];
        assert_eq!(m.seated_links(nominal, [5.5; 3]), nominal);
    }

    #[test]
    fn excursion_integrates_the_moment_arm() {
        let j = &mech().joints[0];
        let n = 10_000;
        let (a, b) = (j.lower, 1.2);
        let h = (b - a) / n as f64;
        let trap: f64 = (0..n)
            .map(|k| {
                0.5 * h * (j.moment_arm(a + k as f64 * h) + j.moment_arm(a + (k + 1) as f64 * h))
            })
            .sum();
        assert!((trap - j.excursion(b)).abs() < 1e-10);
    }
}
