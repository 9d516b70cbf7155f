//! The sampled trajectory of a run: what `trajectory.csv` holds and what
//! `trajectory_sha256` hashes.

use sha2::{Digest, Sha256};

/// Trajectory samples per simulated second (every 24th physics step at 1200 Hz).
pub const SAMPLE_HZ: u32 = 50;
/// Physics steps per trajectory sample (every loop records at [`SAMPLE_HZ`]).
pub const STEPS_PER_SAMPLE: u64 = (super::PHYSICS_HZ / SAMPLE_HZ) as u64;

/// One row of the trajectory: the true state of the vehicle and what the autopilot was doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    /// Simulated time, seconds.
    pub time_s: f64,
    /// True position, world ENU metres.
    pub position_m: [f64; 3],
    /// True velocity, world ENU m/s.
    pub velocity_mps: [f64; 3],
    /// True attitude [roll, pitch, yaw] in degrees (aviation sense: roll right, pitch up and
    /// yaw counter-clockwise from east positive).
    pub attitude_deg: [f64; 3],
    /// The autopilot's flight mode (ArduCopter custom_mode number).
    pub mode: u32,
    /// Whether the motors were armed.
    pub armed: bool,
    /// Battery voltage under load, volts.
    pub battery_v: f64,
    /// The position the autopilot was steering to, world metres (NaN where it had none).
    pub target_m: [f64; 3],
}

/// The CSV header matching [`TrajectorySample::csv_row`].
pub const CSV_HEADER: &str =
    "time_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,roll_deg,pitch_deg,yaw_deg,mode,armed,battery_v,target_x_m,target_y_m,target_z_m";

impl TrajectorySample {
    /// The sample as one CSV line (no newline).
    pub fn csv_row(&self) -> String {
        let p = self.position_m;
        let v = self.velocity_mps;
        let a = self.attitude_deg;
        format!(
            "{:.4},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.4},{:.4},{:.4},{},{},{:.4},{:.5},{:.5},{:.5}",
            self.time_s,
            p[0],
            p[1],
            p[2],
            v[0],
            v[1],
            v[2],
            a[0],
            a[1],
            a[2],
            self.mode,
            u8::from(self.armed),
            self.battery_v,
            self.target_m[0],
            self.target_m[1],
            self.target_m[2]
        )
    }

    /// Feeds the exact bits of every field to a hash.
    fn hash_into(&self, h: &mut Sha256) {
        h.update(self.time_s.to_le_bytes());
        for x in self
            .position_m
            .iter()
            .chain(&self.velocity_mps)
            .chain(&self.attitude_deg)
        {
            h.update(x.to_le_bytes());
        }
        h.update(self.mode.to_le_bytes());
        h.update([u8::from(self.armed)]);
        h.update(self.battery_v.to_le_bytes());
        for x in self.target_m {
            h.update(x.to_le_bytes());
        }
    }
}

/// SHA-256 over the exact bits of every sample, as lowercase hex: equal hashes mean
/// bit-identical trajectories.
pub fn trajectory_sha256(samples: &[TrajectorySample]) -> String {
    let mut h = Sha256::new();
    for s in samples {
        s.hash_into(&mut h);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64) -> TrajectorySample {
        TrajectorySample {
            time_s: t,
            position_m: [1.0, 2.0, 3.0],
            velocity_mps: [0.0; 3],
            attitude_deg: [0.0; 3],
            mode: 4,
            armed: true,
            battery_v: 12.0,
            target_m: [f64::NAN; 3],
        }
    }

    #[test]
    fn hash_sees_the_smallest_change() {
        let a = vec![sample(0.0), sample(0.02)];
        let mut b = a.clone();
        b[1].position_m[2] = f64::from_bits(b[1].position_m[2].to_bits() + 1);
        assert_ne!(trajectory_sha256(&a), trajectory_sha256(&b));
        assert_eq!(trajectory_sha256(&a), trajectory_sha256(&a.clone()));
    }

    #[test]
    fn csv_row_has_a_field_per_header_column() {
        let n = CSV_HEADER.split(',').count();
        assert_eq!(sample(0.0).csv_row().split(',').count(), n);
    }
}
