//! The rapier model: a fixed base and three phalanx bodies chained by revolute multibody
//! joints about +z (reduced coordinates: the hinges cannot drift apart), with joint limits,
//! Coulomb pin friction (rapier's per-DoF dry friction, its limit set every step from the pin's
//! load where the pin's friction depends on it) and gravity from rapier. The tendons and hinge
//! springs are not rapier objects: their torques are computed from the current joint angles
//! and the tendons' state at every step ([`Tendons`]: one tension along each tendon, or
//! segments that stick and slip over their wraps) and applied as equal and opposite torques on
//! the two bodies of each hinge; an external torque (an instrument's cable) acts on its
//! phalanx alone.
//!
//! The world holds no colliders. The phalanges take part in no contact (cylinders that meet at
//! a point hinge overlap as soon as the joint flexes; the real phalanges are shaped to clear
//! each other), the masses come from the mechanism, and the instruments cast their rays
//! against their own closed-form shapes placed at the link poses (`instrument::Scene`).
//! Colliders would only cost their AABB and broad-phase updates at every step.

use rapier3d_f64::math::{Rotation, Vector};
use rapier3d_f64::prelude::*;

use super::error::PhysicsError;
use super::mechanism::Mechanism;
use super::tendon::Tendons;
use super::truth::LinkPose;

/// Damping ratio of the numerical joint damping against the softest hinge spring. Well below
/// critical: the tendon couples the joints, so the slow modes see several joints' damping, and
/// an overdamped slow mode creeps for seconds against pin friction.
const DAMPING_RATIO: f64 = 0.2;

/// The angular-z DoF of a revolute joint in rapier's spatial layout is its only free DoF.
pub struct FingerWorld {
    pub world: PhysicsWorld,
    pub base: RigidBodyHandle,
    pub links: [RigidBodyHandle; 3],
    joints: [MultibodyJointHandle; 3],
    mech: Mechanism,
    /// Numerical dashpot in series with the actuator tendon, N·s/m (see [`FingerWorld::new`]).
    tendon_damping: f64,
    /// Motor angle of the previous step, for the shaft speed.
    last_motor: Option<f64>,
    /// The rubbing tendons' slips and the pulley's place in the backlash.
    tendons: Tendons,
    /// The generalized coordinate of each hinge (set once rapier has laid out the DoFs).
    dofs: [usize; 3],
}

/// Angle of `child` relative to `parent` about +z.
fn relative_angle(parent: &Rotation, child: &Rotation) -> f64 {
    let v = (parent.inverse() * *child) * Vector::X;
    v.y.atan2(v.x)
}

impl FingerWorld {
    /// Builds the finger open, every joint on its lower limit, at rest.
    ///
    /// Numerical settings derived here (they change how fast the model settles, not where):
    /// a per-DoF armature that keeps the stiffest tendon mode at ω·dt ≈ 0.5 so the explicit
    /// tendon force stays stable; a dashpot on the tendon's stretch rate that critically damps
    /// that stiff mode alone; and a joint damping that critically damps the softest hinge
    /// spring against the armature. All vanish at rest, so none enters the static equilibrium.
    pub fn new(mech: &Mechanism, dt: f64) -> Result<FingerWorld, PhysicsError> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(mech.gravity[0], mech.gravity[1], mech.gravity[2]);
        world.integration_parameters.dt = dt;
        // 16 PGS iterations a step (8 let pin friction creep past the settle tolerance), as 4
        // substeps of 4: rapier rebuilds the multibody mass matrix every substep, so this is
        // 2.4× faster than 16 substeps of one, with the same settled poses (ARCHITECTURE.md).
        world.integration_parameters.num_solver_iterations = 4;
        world.integration_parameters.num_internal_pgs_iterations = 4;

        let base = world.insert_body(RigidBodyBuilder::fixed());

        let mut links = Vec::with_capacity(3);
        let mut x = 0.0;
        for j in 0..3 {
            let (l, r, m) = (mech.lengths[j], mech.radii[j], mech.masses[j]);
            // Inertia of a solid cylinder about its centre: ½mr² along the axis (x), m(3r²+l²)/12 across.
            let across = m * (3.0 * r * r + l * l) / 12.0;
            let props = MassProperties::new(
                Vector::new(mech.com[j] - 0.5 * l, 0.0, 0.0),
                m,
                Vector::new(0.5 * m * r * r, across, across),
            );
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .translation(Vector::new(x + 0.5 * l, 0.0, 0.0))
                    .additional_mass_properties(props)
                    .can_sleep(false),
            );
            links.push(body);
            x += l;
        }
        let links: [RigidBodyHandle; 3] = [links[0], links[1], links[2]];

        let mut joints = Vec::with_capacity(3);
        for j in 0..3 {
            let parent = if j == 0 { base } else { links[j - 1] };
            let anchor1 = if j == 0 {
                Vector::ZERO
            } else {
                Vector::new(0.5 * mech.lengths[j - 1], 0.0, 0.0)
            };
            let jm = &mech.joints[j];
            let joint = RevoluteJointBuilder::new(Vector::Z)
                .local_anchor1(anchor1)
                .local_anchor2(Vector::new(-0.5 * mech.lengths[j], 0.0, 0.0))
                .limits([jm.lower, jm.upper])
                .contacts_enabled(false);
            let h = world
                .insert_multibody_joint(parent, links[j], joint)
                .ok_or_else(|| PhysicsError::Build(format!("joint {j} was refused by rapier")))?;
            joints.push(h);
        }
        let joints: [MultibodyJointHandle; 3] = [joints[0], joints[1], joints[2]];

        let mut fw = FingerWorld {
            world,
            base,
            links,
            joints,
            mech: mech.clone(),
            tendon_damping: 0.0,
            last_motor: None,
            tendons: Tendons::new(mech),
            dofs: [0; 3],
        };
        // One step with no tendon force lets rapier settle the multibody's DoF layout (the fixed
        // root collapses to zero DoFs), after which per-DoF settings can be written.
        fw.world.step();
        fw.configure_dofs(dt)?;
        let lower: [f64; 3] = std::array::from_fn(|i| mech.joints[i].lower);
        fw.set_joint_angles(&lower)?;
        Ok(fw)
    }

    /// The generalized-coordinate index of each hinge.
    fn dofs(&self) -> Result<[usize; 3], PhysicsError> {
        let mut dofs = [0usize; 3];
        for (j, h) in self.joints.iter().enumerate() {
            let (mb, link_id) = self
                .world
                .multibody_joints
                .get(*h)
                .ok_or_else(|| PhysicsError::Build("multibody joint vanished".into()))?;
            dofs[j] = mb
                .link(link_id)
                .ok_or_else(|| PhysicsError::Build("multibody link vanished".into()))?
                .assembly_id();
            if dofs[j] >= mb.damping().len() {
                return Err(PhysicsError::Build(format!("joint {j} has no free DoF")));
            }
        }
        Ok(dofs)
    }

    fn multibody_mut(&mut self) -> Result<&mut Multibody, PhysicsError> {
        self.world
            .multibody_joints
            .get_mut(self.joints[0])
            .map(|(mb, _)| mb)
            .ok_or_else(|| PhysicsError::Build("multibody joint vanished".into()))
    }

    fn configure_dofs(&mut self, dt: f64) -> Result<(), PhysicsError> {
        let k_stiff = self.mech.stiffest_mode();
        let armature = 4.0 * k_stiff * dt * dt;
        let damping = 2.0 * DAMPING_RATIO * (self.mech.softest_mode() * armature).sqrt();
        // Critical damping of the stretch mode: c·|r|² = 2·sqrt(k_t·|r|²·a), with
        // |r|² ≈ k_stiff / k_t (the tendon dominates the stiffest mode).
        let arms2 = (k_stiff / self.mech.tendon_stiffness).max(1e-12);
        self.tendon_damping = 2.0 * (self.mech.tendon_stiffness * arms2 * armature).sqrt() / arms2;
        let frictions = self.mech.joints.clone().map(|j| j.friction);
        let dofs = self.dofs()?;
        self.dofs = dofs;
        let mb = self.multibody_mut()?;
        for j in 0..3 {
            mb.damping_mut()[dofs[j]] = damping;
            mb.armature_mut()[dofs[j]] = armature;
            mb.frictions_mut()[dofs[j]] = frictions[j];
        }
        Ok(())
    }

    /// Puts the joints at `q` with zero velocity.
    pub fn set_joint_angles(&mut self, q: &[f64; 3]) -> Result<(), PhysicsError> {
        let now = self.joint_angles();
        let dofs = self.dofs()?;
        let mb = self.multibody_mut()?;
        let mut disp = vec![0.0; mb.generalized_velocity().len()];
        for j in 0..3 {
            disp[dofs[j]] = q[j] - now[j];
        }
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().fill(0.0);
        let mb = self
            .world
            .multibody_joints
            .get_mut(self.joints[0])
            .map(|(mb, _)| mb)
            .ok_or_else(|| PhysicsError::Build("multibody joint vanished".into()))?;
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, false);
        for h in self.links {
            if let Some(b) = self.world.bodies.get_mut(h) {
                b.set_linvel(Vector::ZERO, false);
                b.set_angvel(Vector::ZERO, false);
            }
        }
        Ok(())
    }

    /// Relative joint angles (rad) read from the bodies' orientations.
    pub fn joint_angles(&self) -> [f64; 3] {
        let rot = |h: RigidBodyHandle| *self.world.bodies[h].rotation();
        let base = rot(self.base);
        let r: [Rotation; 3] = self.links.map(rot);
        [
            relative_angle(&base, &r[0]),
            relative_angle(&r[0], &r[1]),
            relative_angle(&r[1], &r[2]),
        ]
    }

    /// Relative joint speeds about +z, rad/s.
    pub fn joint_speeds(&self) -> [f64; 3] {
        let w = |h: RigidBodyHandle| self.world.bodies[h].angvel().z;
        let base = w(self.base);
        let l = self.links.map(w);
        [l[0] - base, l[1] - l[0], l[2] - l[1]]
    }

    /// Advances one step with the motor shaft at `motor` (rad). Returns the joint angles the
    /// tendon torques were computed from.
    pub fn step(&mut self, motor: f64) -> [f64; 3] {
        let q = self.joint_angles();
        let qd = self.joint_speeds();
        let dt = self.world.integration_parameters.dt;
        let motor_speed = self.last_motor.map_or(0.0, |m| (motor - m) / dt);
        self.last_motor = Some(motor);
        self.tendons.update(&self.mech, motor, &q);
        let pulley = self.tendons.pulley();
        // Every segment's tension once per step: the torques, the dashpot's clamp and the pins'
        // load all read them.
        let segments = self.tendons.crossing_segments(&self.mech, &q);
        let tendons = self.tendons.torques_of(&self.mech, &q, &segments);
        let springs = self.mech.spring_torques(&q);
        // The dashpot acts only on a taut tendon and never makes it push.
        let mut damper = 0.0;
        if self.mech.actuator_stretch(pulley, &q) > 0.0 {
            let arms: [f64; 3] = std::array::from_fn(|i| self.mech.joints[i].moment_arm(q[i]));
            let rate = self.mech.pulley_radius * motor_speed
                - (0..3).map(|i| arms[i] * qd[i]).sum::<f64>();
            let t = segments[0][0];
            damper = (self.tendon_damping * rate).max(-t);
        }
        let tau: [f64; 3] = std::array::from_fn(|i| {
            tendons[i] + springs[i] + damper * self.mech.joints[i].moment_arm(q[i])
        });
        if self.mech.friction.loads_pins() {
            let [a, n] = segments;
            let crossing = std::array::from_fn(|j| a[j + 1] + n[j + 1]);
            let limits = self.mech.pin_friction(&q, crossing);
            let dofs = self.dofs;
            if let Some((mb, _)) = self.world.multibody_joints.get_mut(self.joints[0]) {
                for j in 0..3 {
                    mb.frictions_mut()[dofs[j]] = limits[j];
                }
            }
        }
        for h in self.links {
            self.world.bodies[h].reset_torques(false);
        }
        for j in 0..3 {
            let torque = Vector::new(0.0, 0.0, tau[j]);
            let external = Vector::new(0.0, 0.0, self.mech.external_torques[j]);
            self.world.bodies[self.links[j]].add_torque(torque + external, false);
            if j > 0 {
                self.world.bodies[self.links[j - 1]].add_torque(-torque, false);
            }
        }
        self.world.step();
        q
    }

    /// The tendons' state: their tensions along each segment and the pulley's angle.
    pub fn tendons(&self) -> &Tendons {
        &self.tendons
    }

    /// The mechanism this world was built from.
    pub fn mechanism(&self) -> &Mechanism {
        &self.mech
    }

    /// Poses of the three phalanges in the base frame.
    pub fn link_poses(&self) -> [LinkPose; 3] {
        let base_rot = *self.world.bodies[self.base].rotation();
        std::array::from_fn(|j| {
            let b = &self.world.bodies[self.links[j]];
            let axis = *b.rotation() * Vector::X;
            let centre = b.translation();
            // rapier's `Vector` is glam's `DVec3` (glamx re-exports glam): handed on as it is.
            LinkPose {
                hinge: centre - axis * (0.5 * self.mech.lengths[j]),
                axis,
                angle: relative_angle(&base_rot, b.rotation()),
            }
        })
    }
}
