//! A rigid-body X-quad with the plant's constants (2.4 kg, 0.31 m arms, T_max 9.51 N at
//! 11.1 V, thrust ∝ (1−e)a + e a², motor lag 0.04 s, prop torque k = 0.016 m), a flat
//! ground at z = 0, a simple battery, and noisy sensors. ENU world, FLU body.

use autopilot_shim::hal::{PositionFix, SensorInput};
use glam::{DMat3, DQuat, DVec3};

/// Model constants.
#[derive(Debug, Clone, Copy)]
pub struct QuadConfig {
    /// Mass, kg.
    pub mass: f64,
    /// Arm length, m.
    pub arm: f64,
    /// Max thrust per motor at 11.1 V, N.
    pub t_max: f64,
    /// Thrust expo.
    pub expo: f64,
    /// Motor lag, s.
    pub tau: f64,
    /// Prop torque / thrust, m.
    pub k: f64,
    /// Inertia diagonal, kg·m².
    pub inertia: DVec3,
    /// Sensor noise on (gyro 0.005 rad/s, accel 0.05 m/s², baro 0.1 m, fix 0.05 m / 0.05 m/s).
    pub noise: bool,
    /// Battery capacity, mAh.
    pub capacity_mah: f64,
    /// Battery full voltage, V.
    pub v_full: f64,
    /// Fix latency, s.
    pub fix_delay: f64,
    /// Position fix available.
    pub fix_enabled: bool,
    /// Initial heading (ENU yaw), rad.
    pub start_yaw: f64,
    /// A constant body-frame torque (FLU, N·m), e.g. an off-centre payload.
    pub disturbance_torque: DVec3,
}

impl Default for QuadConfig {
    fn default() -> Self {
        QuadConfig {
            mass: 2.4,
            arm: 0.31,
            t_max: 0.970 * 9.80665,
            expo: 0.65,
            tau: 0.04,
            k: 0.016,
            inertia: DVec3::new(0.03, 0.03, 0.05),
            noise: true,
            capacity_mah: 4000.0,
            v_full: 12.4,
            fix_delay: 0.1,
            fix_enabled: true,
            start_yaw: 0.0,
            disturbance_torque: DVec3::ZERO,
        }
    }
}

/// Motor angles (clockwise from the nose, deg) and yaw reaction sign (−1 CCW, +1 CW).
const MOTORS: [(f64, f64); 4] = [(45.0, -1.0), (-135.0, -1.0), (-45.0, 1.0), (135.0, 1.0)];
const G: f64 = 9.80665;

/// The model.
pub struct Quad {
    /// Constants.
    pub cfg: QuadConfig,
    pos: DVec3,
    vel: DVec3,
    q: DQuat,
    w: DVec3,
    act: [f64; 4],
    thrust: [f64; 4],
    specific_force: DVec3,
    time_us: u64,
    steps: u64,
    consumed_mah: f64,
    current_a: f64,
    rng: u64,
    hist: Vec<(u64, DVec3, DVec3)>,
    on_ground: bool,
    /// Vertical speed at the last touchdown (m/s, positive down) and when.
    pub touchdown: Option<(f64, f64)>,
    /// Extra voltage drop applied (to emulate a failing battery), V.
    pub voltage_offset: f64,
}

impl Quad {
    /// On the ground at the origin, level, heading east.
    pub fn new(cfg: QuadConfig) -> Quad {
        Quad {
            cfg,
            pos: DVec3::ZERO,
            vel: DVec3::ZERO,
            q: DQuat::from_rotation_z(cfg.start_yaw),
            w: DVec3::ZERO,
            act: [0.0; 4],
            thrust: [0.0; 4],
            specific_force: DVec3::new(0.0, 0.0, G),
            time_us: 0,
            steps: 0,
            consumed_mah: 0.0,
            current_a: 0.0,
            rng: 0x9E37_79B9_7F4A_7C15,
            hist: Vec::new(),
            on_ground: true,
            touchdown: None,
            voltage_offset: 0.0,
        }
    }

    /// Time, s.
    pub fn time_s(&self) -> f64 {
        self.time_us as f64 * 1e-6
    }
    /// Position, m.
    pub fn position(&self) -> DVec3 {
        self.pos
    }
    /// Velocity, m/s.
    pub fn velocity(&self) -> DVec3 {
        self.vel
    }
    /// Attitude.
    pub fn attitude(&self) -> DQuat {
        self.q
    }
    /// Roll, pitch, yaw (ZYX).
    pub fn euler(&self) -> DVec3 {
        let (y, p, r) = self.q.to_euler(glam::EulerRot::ZYX);
        DVec3::new(r, p, y)
    }
    /// Thrust per motor, N.
    pub fn thrust(&self) -> [f64; 4] {
        self.thrust
    }
    /// On the ground.
    pub fn on_ground(&self) -> bool {
        self.on_ground
    }
    /// Battery terminal voltage, V.
    pub fn voltage(&self) -> f64 {
        let soc = (1.0 - self.consumed_mah / self.cfg.capacity_mah).clamp(0.0, 1.0);
        let ocv = self.cfg.v_full - (1.0 - soc) * 2.2;
        ocv - 0.02 * self.current_a - self.voltage_offset
    }

    fn gauss(&mut self) -> f64 {
        // xorshift64* + Box-Muller: deterministic
        let mut u = || {
            self.rng ^= self.rng >> 12;
            self.rng ^= self.rng << 25;
            self.rng ^= self.rng >> 27;
            ((self.rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5)
                / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }

    fn noise(&mut self, sigma: f64) -> f64 {
        if self.cfg.noise {
            sigma * self.gauss()
        } else {
            0.0
        }
    }

    /// Advance by `dt` with ESC commands `cmd`.
    pub fn step(&mut self, cmd: [f64; 4], dt: f64) {
        let c = self.cfg;
        let v_scale = (self.voltage() / 11.1).powi(2);
        let mut torque = DVec3::ZERO;
        let mut total = 0.0;
        self.current_a = 0.5;
        for i in 0..4 {
            let a_cmd = cmd[i].clamp(0.0, 1.0);
            self.act[i] += (a_cmd - self.act[i]) * (dt / c.tau).min(1.0);
            let a = self.act[i];
            let t = c.t_max * ((1.0 - c.expo) * a + c.expo * a * a) * v_scale;
            self.thrust[i] = t;
            total += t;
            let ang = MOTORS[i].0.to_radians();
            let x = c.arm * ang.cos();
            let y = -c.arm * ang.sin();
            torque += DVec3::new(y * t, -x * t, MOTORS[i].1 * c.k * t);
            self.current_a += 2.2 * t; // ≈ 13 A per motor at hover
        }
        torque += c.disturbance_torque;
        self.consumed_mah += self.current_a * dt / 3.6;
        let thrust_w = self.q * DVec3::new(0.0, 0.0, total);
        let drag = -0.15 * self.vel;
        let mut f = thrust_w + drag + DVec3::new(0.0, 0.0, -c.mass * G);
        // rigid body
        let inertia = DMat3::from_diagonal(c.inertia);
        let iw = inertia * self.w;
        let wdot = DMat3::from_diagonal(c.inertia.recip()) * (torque - self.w.cross(iw));
        if self.on_ground {
            if f.z > 0.0 {
                self.on_ground = false;
            } else {
                // resting on flat ground: normal force, friction, level
                f = DVec3::ZERO;
                self.vel = DVec3::ZERO;
                self.w = DVec3::ZERO;
                let (yaw, _, _) = self.q.to_euler(glam::EulerRot::ZYX);
                self.q = DQuat::from_rotation_z(yaw);
            }
        }
        if !self.on_ground {
            self.w += wdot * dt;
            self.q = (self.q * DQuat::from_scaled_axis(self.w * dt)).normalize();
            self.vel += f / c.mass * dt;
            self.pos += self.vel * dt;
            if self.pos.z <= 0.0 {
                self.touchdown = Some((-self.vel.z, self.time_s()));
                self.pos.z = 0.0;
                self.on_ground = true;
                self.vel = DVec3::ZERO;
                self.w = DVec3::ZERO;
                f = DVec3::ZERO;
            }
        }
        // specific force in body: (F_total − gravity)/m
        let sf_world = f / c.mass + DVec3::new(0.0, 0.0, G);
        self.specific_force = self.q.inverse() * sf_world;
        self.steps += 1;
        self.time_us = (self.steps as f64 * dt * 1e6).round() as u64;
        self.hist.push((self.time_us, self.pos, self.vel));
        if self.hist.len() > 2400 {
            self.hist.drain(..1200);
        }
    }

    /// Sensor sample for the autopilot at the current time.
    pub fn sample(&mut self) -> SensorInput {
        let loop_idx = self.time_us / 2500;
        let gyro = [
            self.w.x + self.noise(0.005),
            self.w.y + self.noise(0.005),
            self.w.z + self.noise(0.005),
        ];
        let accel = [
            self.specific_force.x + self.noise(0.05),
            self.specific_force.y + self.noise(0.05),
            self.specific_force.z + self.noise(0.05),
        ];
        let baro = if loop_idx.is_multiple_of(8) {
            Some(self.pos.z + self.noise(0.1))
        } else {
            None
        };
        let fix = if self.cfg.fix_enabled && loop_idx.is_multiple_of(40) {
            let t_meas = self
                .time_us
                .saturating_sub((self.cfg.fix_delay * 1e6) as u64);
            let (t, p, v) = self
                .hist
                .iter()
                .rev()
                .find(|(t, _, _)| *t <= t_meas)
                .copied()
                .unwrap_or((0, DVec3::ZERO, DVec3::ZERO));
            Some(PositionFix {
                position_m: [
                    p.x + self.noise(0.05),
                    p.y + self.noise(0.05),
                    p.z + self.noise(0.1),
                ],
                velocity_mps: [
                    v.x + self.noise(0.05),
                    v.y + self.noise(0.05),
                    v.z + self.noise(0.05),
                ],
                measured_at_us: t,
            })
        } else {
            None
        };
        let tilt = (self.q * DVec3::Z).z;
        let range = if tilt > 0.5 { self.pos.z / tilt } else { 100.0 };
        let rangefinder = (loop_idx.is_multiple_of(20) && (0.15..=6.0).contains(&range))
            .then(|| range + self.noise(0.01));
        SensorInput {
            time_us: self.time_us,
            gyro_rps: gyro,
            accel_mps2: accel,
            baro_altitude_m: baro,
            position_fix: fix,
            rangefinder_m: rangefinder,
            battery_voltage_v: self.voltage(),
            battery_current_a: self.current_a,
            battery_consumed_mah: self.consumed_mah,
        }
    }
}
