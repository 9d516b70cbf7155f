//! [`Plant`]: the rapier world, the vehicle and the per-step force model.

use glam::{DQuat, DVec3};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

use crate::bvh::{self, Bvh};
use crate::rng::{self, stream};
use crate::scene::{object_id, Scene};

use super::airframe::{Layout, GEAR_FOOT_RADIUS_M, GRAVITY_MPS2, MOTOR_SPIN};
use super::battery::{self, Battery, BatteryState};
use super::colliders::{self, decode_tag, q32, v32, PitHook, VehiclePart};
use super::motors::Motors;
use super::rigid::{self, RigidState};
use super::touchdown::{ContactHit, Crash, Touchdown, TouchdownDetector, TOUCH_DISTANCE_M};
use super::wind::Wind;
use super::{PlantConfig, PlantError};

/// Distance beyond the vehicle's bounding sphere at which rapier takes over, m.
const HANDOVER_MARGIN_M: f64 = 0.1;
/// Bound on the body rate, rad/s (a real gyro saturates far below; keeps absurd
/// configurations finite).
const MAX_BODY_RATE_RPS: f64 = 300.0;
/// Applied load, as a fraction of the weight, above which a resting (sleeping) body is woken.
/// Below it the load can neither lift the vehicle nor slide it (friction ≥ 0.1) nor tip it
/// (the feet are ±0.12 m out, the centre of mass ≈ 0.13 m up).
const WAKE_FORCE_FRACTION: f64 = 0.1;
/// Initial gap added below the gear when starting on the terrain, m (so the start pose
/// never reads as overlapping).
const START_GAP_M: f64 = 5e-4;

/// A vehicle collider reduced to its support function (body frame, about the centre of mass).
#[derive(Debug, Clone, Copy)]
enum Support {
    /// Ball of radius `r` at `c`.
    Ball { c: DVec3, r: f64 },
    /// Disc (cylinder about body z) of radius `r`, half height `h`, centre `c`.
    Disc { c: DVec3, r: f64, h: f64 },
    /// Box of half extents `half` at `c`, body-aligned.
    Box { c: DVec3, half: DVec3 },
}

impl Support {
    /// Largest extent of the shape along unit direction `d` (body frame), from the centre of
    /// mass.
    #[inline]
    fn extent(&self, d: DVec3) -> f64 {
        match *self {
            Support::Ball { c, r } => c.dot(d) + r,
            Support::Disc { c, r, h } => c.dot(d) + r * d.x.hypot(d.y) + h * d.z.abs(),
            Support::Box { c, half } => c.dot(d) + (half * d.abs()).element_sum(),
        }
    }
}

fn supports(layout: &Layout, prop_radius_m: f64) -> [Support; 9] {
    let mut out = [Support::Box {
        c: layout.body_box_center_m,
        half: layout.body_box_half_m,
    }; 9];
    for (i, r) in layout.rotor_positions_m.iter().enumerate() {
        out[1 + i] = Support::Disc {
            c: *r,
            r: prop_radius_m,
            h: super::airframe::ROTOR_DISC_HALF_HEIGHT_M,
        };
    }
    for (i, f) in layout.gear_feet_m.iter().enumerate() {
        out[5 + i] = Support::Ball {
            c: *f,
            r: GEAR_FOOT_RADIUS_M,
        };
    }
    out
}

/// The true state of the vehicle after the last step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TruthState {
    /// Centre-of-mass position, world ENU, m.
    pub position_m: DVec3,
    /// Velocity, world ENU, m/s.
    pub velocity_mps: DVec3,
    /// Attitude, body (FLU) → world (ENU).
    pub attitude: DQuat,
    /// Angular velocity in body axes (FLU), rad/s.
    pub angular_velocity_body_rps: DVec3,
    /// What an ideal accelerometer reads: (a − g) in body axes, m/s² (+9.81 z at rest).
    pub specific_force_body_mps2: DVec3,
    /// Thrust of each rotor, N (index 0..3 = motors 1..4).
    pub thrusts_n: [f64; 4],
    /// Whether a gear foot touches static geometry.
    pub on_ground: bool,
}

/// The simulated vehicle in its scene.
pub struct Plant {
    scene: Scene,
    config: PlantConfig,
    layout: Layout,
    world: PhysicsWorld,
    hook: PitHook,
    body: RigidBodyHandle,
    vehicle: Vec<(ColliderHandle, VehiclePart)>,
    ground: ColliderHandle,
    /// World boxes of the static colliders other than the ground.
    static_aabbs: Bvh,
    ground_normal: DVec3,
    vehicle_radius: f64,
    supports: [Support; 9],
    motors: Motors,
    battery: Battery,
    wind: Wind,
    state: RigidState,
    in_rapier: bool,
    rapier_everywhere: bool,
    tick: u64,
    thrusts: [f64; 4],
    specific_force: DVec3,
    detector: TouchdownDetector,
    contacts: Vec<ContactHit>,
    gravity: DVec3,
    dt: f64,
}

impl std::fmt::Debug for Plant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Plant")
            .field("tick", &self.tick)
            .field("state", &self.state)
            .field("stepped_by_rapier", &self.in_rapier)
            .field("touchdowns", &self.detector.touchdowns().len())
            .field("crash", &self.detector.crash())
            .finish_non_exhaustive()
    }
}

impl Plant {
    /// Physics steps per second.
    pub const STEP_HZ: u32 = 1200;

    /// Builds the world for `scene` and the vehicle of `config`; `seed` feeds the wind.
    ///
    /// Errors: invalid parameters or scene, and a start pose overlapping an obstacle or a
    /// pit wall (named).
    pub fn new(scene: &Scene, config: &PlantConfig, seed: u64) -> Result<Plant, PlantError> {
        config.validate()?;
        scene.validate()?;
        let dt = 1.0 / Self::STEP_HZ as f64;
        let layout = Layout::new(&config.airframe);
        let mut world = PhysicsWorld {
            gravity: Vector::new(0.0, 0.0, -GRAVITY_MPS2 as f32),
            ..PhysicsWorld::default()
        };
        world.integration_parameters.dt = dt as f32;
        // Touchdown detection reads the manifolds' separations: they must be fresh each step.
        world.integration_parameters.contact_recycling = false;
        // At 1200 Hz one solver sub-step is already finer than rapier's default 4 × 60 Hz.
        world.integration_parameters.num_solver_iterations = 1;

        let mut ground = None;
        let mut static_aabbs = Vec::new();
        for c in colliders::static_colliders(scene)? {
            let is_ground = c.user_data == colliders::static_tag(object_id::GROUND);
            let aabb = c.compute_aabb();
            let h = world.colliders.insert(c);
            if is_ground {
                ground = Some(h);
            } else {
                static_aabbs.push(bvh::Aabb {
                    lo: aabb.mins.as_dvec3(),
                    hi: aabb.maxs.as_dvec3(),
                });
            }
        }
        let ground = ground.ok_or_else(|| {
            PlantError::InvalidScene(crate::scene::SceneError {
                field: "ground".into(),
                message: "no ground collider".into(),
            })
        })?;

        let [sx, sy, sz] = config.start_position_m;
        let attitude = DQuat::from_rotation_z(config.start_yaw_deg.to_radians());
        let com_z = layout
            .gear_feet_m
            .iter()
            .map(|f| {
                let w = attitude * *f;
                scene.terrain_height_at(sx + w.x, sy + w.y) + sz + GEAR_FOOT_RADIUS_M - f.z
            })
            .fold(f64::NEG_INFINITY, f64::max)
            + START_GAP_M;
        let state = RigidState {
            position: DVec3::new(sx, sy, com_z),
            velocity: DVec3::ZERO,
            attitude,
            angular_velocity_body: DVec3::ZERO,
        };
        let inertia = layout.inertia_kg_m2;
        let body = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(Pose::from_parts(v32(state.position), q32(attitude)))
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    config.airframe.mass_kg as f32,
                    v32(inertia),
                ))
                .can_sleep(true),
        );
        let mut vehicle = Vec::new();
        for c in colliders::vehicle_colliders(&config.airframe, &layout) {
            let part = decode_tag(c.user_data).unwrap_or(VehiclePart::Body);
            let h = world.insert_collider(c, Some(body));
            vehicle.push((h, part));
        }
        let hook = PitHook {
            pits: scene.pits.clone(),
        };
        world.detect_collisions(&hook, &());

        let mut plant = Plant {
            scene: scene.clone(),
            config: config.clone(),
            vehicle_radius: layout.bounding_radius_m(config.airframe.prop_radius_m()),
            supports: supports(&layout, config.airframe.prop_radius_m()),
            layout,
            world,
            hook,
            body,
            vehicle,
            ground,
            static_aabbs: Bvh::new(&static_aabbs),
            ground_normal: DVec3::from(scene.ground.normal()),
            motors: Motors::new(&config.airframe, dt),
            battery: Battery::new(&config.battery),
            wind: Wind::new(&config.wind, dt, rng::stream_rng(seed, stream::WIND)),
            state,
            in_rapier: false,
            rapier_everywhere: false,
            tick: 0,
            thrusts: [0.0; 4],
            specific_force: DVec3::new(0.0, 0.0, 0.0),
            detector: TouchdownDetector::default(),
            contacts: Vec::with_capacity(16),
            gravity: DVec3::new(0.0, 0.0, -GRAVITY_MPS2),
            dt,
        };
        plant.check_start_overlap()?;
        plant.specific_force = plant.state.attitude.inverse() * -plant.gravity;
        // A vehicle starting on a surface (the terrain, or an obstacle's top) is not touching
        // down: read the contacts of the start pose.
        plant.scan_contacts();
        let gear_down = plant
            .contacts
            .iter()
            .any(|c| matches!(c.part, VehiclePart::GearFoot(_)));
        plant.detector.set_gear_in_contact(gear_down);
        Ok(plant)
    }

    fn check_start_overlap(&self) -> Result<(), PlantError> {
        for &(h, _) in &self.vehicle {
            let co = &self.world.colliders[h];
            let hits =
                self.world
                    .intersect_shape(*co.position(), co.shape(), QueryFilter::only_fixed());
            for (_, other) in hits {
                match decode_tag(other.user_data) {
                    Err(object_id::GROUND) | Ok(_) => {}
                    Err(object_id::DROP_OFF) => {
                        return Err(PlantError::StartOverlap {
                            name: "a pit wall".into(),
                            object: object_id::DROP_OFF,
                        })
                    }
                    Err(id) => {
                        let name = object_id::obstacle_index(id)
                            .filter(|&i| i < self.scene.obstacles.len())
                            .map(|i| format!("obstacle '{}'", self.scene.obstacle_name(i)))
                            .unwrap_or_else(|| format!("object {id}"));
                        return Err(PlantError::StartOverlap { name, object: id });
                    }
                }
            }
        }
        Ok(())
    }

    /// Uses rapier for every step, not only near geometry (for checking that the two
    /// integration paths agree, and for benchmarks).
    pub fn set_rapier_everywhere(&mut self, on: bool) {
        self.rapier_everywhere = on;
    }

    /// Whether the last step was integrated by rapier (near geometry) rather than the
    /// free-flight integrator.
    pub fn stepped_by_rapier(&self) -> bool {
        self.in_rapier
    }

    /// Advances the plant 1/1200 s with ESC commands `actuators` ∈ [0, 1] per motor
    /// (index 0..3 = motors 1..4; clamped, NaN treated as 0).
    pub fn step(&mut self, actuators: [f64; 4]) {
        let dt = self.dt;
        let af = &self.config.airframe;
        self.motors.update(actuators);
        let thrusts = self.motors.thrusts_n(self.battery.state().voltage_v);
        self.thrusts = thrusts;
        self.wind.update();
        let wind = self.wind.velocity();

        let s = self.state;
        let q = s.attitude;
        let mass = af.mass_kg;
        let inertia = self.layout.inertia_kg_m2;
        let mut f_body = DVec3::ZERO;
        let mut tau_body = DVec3::ZERO;
        let mut power = af.avionics_power_w;
        for i in 0..4 {
            let t = thrusts[i];
            let f = DVec3::new(0.0, 0.0, t);
            f_body += f;
            tau_body += self.layout.rotor_positions_m[i].cross(f);
            tau_body.z += MOTOR_SPIN[i].yaw_sign() * af.yaw_torque_per_thrust_m * t;
            power += battery::rotor_power_w(
                t,
                af.prop_radius_m(),
                af.air_density_kg_m3,
                af.rotor_figure_of_merit,
                af.drive_efficiency,
            );
        }
        // Drag, limited so that one step can at most stop the relative motion (stability for
        // extreme coefficients; inactive in any realistic regime).
        let v_air = q.inverse() * (s.velocity - wind);
        let drag = af.drag.force_body(v_air);
        let drag_cap = v_air.abs() * (mass / dt);
        f_body += drag.clamp(-drag_cap, drag_cap);
        let w = s.angular_velocity_body;
        let damp = af.drag.torque_body(w);
        let damp_cap = w.abs() * inertia / dt;
        tau_body += damp.clamp(-damp_cap, damp_cap);
        let f_world = q * f_body;

        self.battery.update(power, dt);
        self.detector.history.push(s.velocity);

        if self.rapier_everywhere || self.near_geometry(&s) {
            self.rapier_step(f_world, q * tau_body);
        } else {
            if self.in_rapier {
                self.in_rapier = false;
                self.detector.set_gear_in_contact(false);
            }
            rigid::integrate(
                &mut self.state,
                f_world,
                tau_body,
                mass,
                inertia,
                self.gravity,
                dt,
            );
            let rate = self.state.angular_velocity_body;
            if rate.length() > MAX_BODY_RATE_RPS {
                self.state.angular_velocity_body = rate * (MAX_BODY_RATE_RPS / rate.length());
            }
        }
        self.tick += 1;
        let accel = (self.state.velocity - s.velocity) / dt;
        self.specific_force = self.state.attitude.inverse() * (accel - self.gravity);
    }

    fn near_geometry(&self, s: &RigidState) -> bool {
        let travel = HANDOVER_MARGIN_M + 2.0 * s.velocity.length() * self.dt;
        let p = s.position;
        // Ground plane: the vehicle's exact extent towards it at the present attitude.
        let down_body = s.attitude.inverse() * -self.ground_normal;
        let reach = self
            .supports
            .iter()
            .map(|sp| sp.extent(down_body))
            .fold(f64::NEG_INFINITY, f64::max);
        if self.ground_normal.dot(p) - reach < travel {
            return true;
        }
        // Everything else: bounding sphere against the collider's AABB (through the
        // hierarchy: the same answer as testing every box, in log(colliders)).
        let r = self.vehicle_radius + travel;
        self.static_aabbs.any(|b| b.distance_squared(p) < r * r)
    }

    fn rapier_step(&mut self, f_world: DVec3, tau_world: DVec3) {
        let s = self.state;
        let Some(rb) = self.world.bodies.get_mut(self.body) else {
            return;
        };
        if !self.in_rapier {
            rb.set_position(Pose::from_parts(v32(s.position), q32(s.attitude)), true);
            rb.set_linvel(v32(s.velocity), true);
            rb.set_angvel(v32(s.attitude * s.angular_velocity_body), true);
            self.in_rapier = true;
        }
        // A body resting under small applied loads may sleep (rapier decides when); loads that
        // could lift, slide or tip it wake it.
        let weight = self.config.airframe.mass_kg * GRAVITY_MPS2;
        let wake = f_world.length() > WAKE_FORCE_FRACTION * weight
            || tau_world.length()
                > WAKE_FORCE_FRACTION * weight * 0.5 * self.config.airframe.gear_foot_spread_m;
        rb.reset_forces(false);
        rb.reset_torques(false);
        rb.add_force(v32(f_world), wake);
        rb.add_torque(v32(tau_world), wake);
        self.world.step_with_events(&self.hook, &());
        let Some(rb) = self.world.bodies.get(self.body) else {
            return;
        };
        let pose = rb.position();
        let attitude = pose.rotation.as_dquat().normalize();
        let new = RigidState {
            position: pose.translation.as_dvec3(),
            velocity: rb.linvel().as_dvec3(),
            attitude,
            angular_velocity_body: attitude.inverse() * rb.angvel().as_dvec3(),
        };
        if new.position.is_finite() && new.velocity.is_finite() && new.attitude.is_finite() {
            self.state = new;
        }
        self.scan_contacts();
        let tilt = self.tilt_deg();
        self.detector.update(
            self.time_s(),
            &self.contacts,
            self.state.position,
            self.state.attitude,
            tilt,
        );
    }

    fn scan_contacts(&mut self) {
        self.contacts.clear();
        for &(h, part) in &self.vehicle {
            let Some(own) = self.world.colliders.get(h) else {
                continue;
            };
            for pair in self.world.narrow_phase.contact_pairs_with(h) {
                let (other, vehicle_first) = if pair.collider1 == h {
                    (pair.collider2, true)
                } else {
                    (pair.collider1, false)
                };
                let Some(co) = self.world.colliders.get(other) else {
                    continue;
                };
                let Err(object) = decode_tag(co.user_data) else {
                    continue;
                };
                let hit = pair.manifolds().iter().find_map(|m| {
                    m.points.iter().find_map(|pt| {
                        if f64::from(pt.dist) > TOUCH_DISTANCE_M {
                            return None;
                        }
                        let local = if vehicle_first {
                            pt.local_p1
                        } else {
                            pt.local_p2
                        };
                        let wp = own.position().transform_point(local).as_dvec3();
                        if object == object_id::GROUND && self.hook.in_pit(wp.x, wp.y) {
                            return None;
                        }
                        Some(wp)
                    })
                });
                if let Some(point) = hit {
                    self.contacts.push(ContactHit {
                        part,
                        object,
                        point,
                    });
                }
            }
        }
    }

    fn tilt_deg(&self) -> f64 {
        let up = self.state.attitude * DVec3::Z;
        up.z.clamp(-1.0, 1.0).acos().to_degrees()
    }

    /// Steps taken so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Simulation time, s (tick / 1200).
    pub fn time_s(&self) -> f64 {
        self.tick as f64 * self.dt
    }

    /// The true state after the last step.
    pub fn truth(&self) -> TruthState {
        TruthState {
            position_m: self.state.position,
            velocity_mps: self.state.velocity,
            attitude: self.state.attitude,
            angular_velocity_body_rps: self.state.angular_velocity_body,
            specific_force_body_mps2: self.specific_force,
            thrusts_n: self.thrusts,
            on_ground: self.detector.gear_in_contact(),
        }
    }

    /// The battery now.
    pub fn battery(&self) -> BatteryState {
        self.battery.state()
    }

    /// The wind velocity now (mean + gust), world ENU, m/s.
    pub fn wind_mps(&self) -> DVec3 {
        self.wind.velocity()
    }

    /// Every airborne → gear-contact transition so far.
    pub fn touchdowns(&self) -> &[Touchdown] {
        self.detector.touchdowns()
    }

    /// The first crash, if any.
    pub fn crash(&self) -> Option<&Crash> {
        self.detector.crash()
    }

    /// Casts a ray against the static geometry (ground, pits, obstacles): returns the
    /// distance along the unit direction of `dir` and the object id of the first hit within
    /// `max_m`, or `None`.
    pub fn ray_cast(&self, origin: DVec3, dir: DVec3, max_m: f64) -> Option<(f64, u16)> {
        let d = dir.normalize_or_zero();
        if d == DVec3::ZERO || !origin.is_finite() || max_m.is_nan() || max_m <= 0.0 {
            return None;
        }
        let ray = Ray::new(v32(origin), v32(d));
        let max = max_m.min(1e6) as f32;
        let qp = self
            .world
            .query_pipeline_with_filter(QueryFilter::only_fixed());
        let (h, toi) = qp.cast_ray(&ray, max, true)?;
        let mut hit = (h, toi);
        if h == self.ground && !self.hook.pits.is_empty() {
            let p = origin + d * f64::from(toi);
            if self.hook.in_pit(p.x, p.y) {
                let qp = self.world.query_pipeline_with_filter(
                    QueryFilter::only_fixed().exclude_collider(self.ground),
                );
                hit = qp.cast_ray(&ray, max, true)?;
            }
        }
        let object = self
            .world
            .colliders
            .get(hit.0)
            .and_then(|c| decode_tag(c.user_data).err())
            .unwrap_or(object_id::NONE);
        Some((f64::from(hit.1), object))
    }

    /// The scene the plant was built from.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The configuration the plant was built from.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }

    /// The airframe layout (centre of mass, inertia, rotor and gear positions).
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The lagged actuator state of each motor.
    pub fn actuator_states(&self) -> [f64; 4] {
        self.motors.actuator_states()
    }
}
