//! Telemetry streams as ArduCopter sends them: SYS_STATUS, ATTITUDE, GLOBAL_POSITION_INT,
//! LOCAL_POSITION_NED, VFR_HUD, GPS_RAW_INT, EXTENDED_SYS_STATE, HOME_POSITION,
//! BATTERY_STATUS, MISSION_CURRENT, NAV_CONTROLLER_OUTPUT, RC_CHANNELS, SERVO_OUTPUT_RAW,
//! DISTANCE_SENSOR, EKF_STATUS_REPORT and SYSTEM_TIME, built from the [`Status`] snapshot,
//! with per-message rates a ground station sets by REQUEST_DATA_STREAM or
//! MAV_CMD_SET_MESSAGE_INTERVAL. GPS_GLOBAL_ORIGIN is sent on request.
//!
//! The world origin (ENU `(0, 0, 0)`) sits at a configurable [`GeoOrigin`]; positions are
//! turned into latitude/longitude with a local flat-earth (equirectangular) projection, which
//! is exact to millimetres over the few hundred metres a scenario spans.
//!
//! Every conversion out of the internal frames goes through [`super::frames`].

// MAV_DATA_STREAM (REQUEST_DATA_STREAM) is deprecated in MAVLink but still what
// QGroundControl and MAVProxy send, and what ArduCopter honours.
#![allow(deprecated)]

use ::mavlink::dialects::ardupilotmega::{
    EkfStatusFlags, GpsFixType, MavBatteryFunction, MavBatteryType, MavDataStream,
    MavDistanceSensor, MavLandedState, MavMessage, MavSensorOrientation, MavSysStatusSensor,
    MavVtolState, ATTITUDE_DATA, BATTERY_STATUS_DATA, DISTANCE_SENSOR_DATA, EKF_STATUS_REPORT_DATA,
    EXTENDED_SYS_STATE_DATA, GLOBAL_POSITION_INT_DATA, GPS_GLOBAL_ORIGIN_DATA, GPS_RAW_INT_DATA,
    HOME_POSITION_DATA, LOCAL_POSITION_NED_DATA, MISSION_CURRENT_DATA, NAV_CONTROLLER_OUTPUT_DATA,
    RC_CHANNELS_DATA, SERVO_OUTPUT_RAW_DATA, SYSTEM_TIME_DATA, SYS_STATUS_DATA, VFR_HUD_DATA,
};
use ::mavlink::MessageData;
use glam::DVec3;

use super::frames::{enu_to_ned, flu_to_frd, yaw_enu_to_ned};
use crate::failsafe::Failsafe;
use crate::{LandedState, Status};

/// Mean earth radius used by the local projection, m (WGS-84 equatorial radius, as
/// ArduPilot's `Location` uses).
pub const EARTH_RADIUS_M: f64 = 6_378_137.0;

/// Where the world origin is on the earth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoOrigin {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
    /// Altitude above mean sea level, m.
    pub alt_m: f64,
}

impl Default for GeoOrigin {
    /// ArduPilot SITL's default home (CMAC, Canberra: −35.363261, 149.165230, 584 m).
    fn default() -> Self {
        GeoOrigin {
            lat_deg: -35.363261,
            lon_deg: 149.165230,
            alt_m: 584.0,
        }
    }
}

impl GeoOrigin {
    /// Latitude and longitude (degrees) of the ENU point `p` (m from the origin).
    pub fn lat_lon_deg(&self, p: DVec3) -> (f64, f64) {
        let dlat = (p.y / EARTH_RADIUS_M).to_degrees();
        let coslat = self.lat_deg.to_radians().cos().max(1e-6);
        let dlon = (p.x / (EARTH_RADIUS_M * coslat)).to_degrees();
        (self.lat_deg + dlat, self.lon_deg + dlon)
    }

    /// The ENU horizontal position (m from the origin) of latitude `lat_deg`, longitude
    /// `lon_deg` — the inverse of [`GeoOrigin::lat_lon_deg`].
    pub fn enu_of(&self, lat_deg: f64, lon_deg: f64) -> glam::DVec2 {
        let coslat = self.lat_deg.to_radians().cos().max(1e-6);
        let dlon = wrap_lon(lon_deg - self.lon_deg);
        glam::DVec2::new(
            dlon.to_radians() * EARTH_RADIUS_M * coslat,
            (lat_deg - self.lat_deg).to_radians() * EARTH_RADIUS_M,
        )
    }

    /// Latitude, longitude in degE7 and altitude AMSL in mm of the ENU point `p`.
    pub fn to_mavlink(&self, p: DVec3) -> (i32, i32, i32) {
        let (lat, lon) = self.lat_lon_deg(p);
        (
            sat_i32(lat * 1e7),
            sat_i32(wrap_lon(lon) * 1e7),
            sat_i32((self.alt_m + p.z) * 1e3),
        )
    }
}

fn wrap_lon(lon: f64) -> f64 {
    (lon + 180.0).rem_euclid(360.0) - 180.0
}

/// Rounds to i32, saturating; NaN → 0.
fn sat_i32(x: f64) -> i32 {
    if x.is_finite() {
        x.round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    } else {
        0
    }
}

fn sat_i16(x: f64) -> i16 {
    if x.is_finite() {
        x.round().clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16
    } else {
        0
    }
}

fn sat_u16(x: f64) -> u16 {
    if x.is_finite() {
        x.round().clamp(0.0, f64::from(u16::MAX)) as u16
    } else {
        0
    }
}

/// Heading (ENU yaw, rad) as MAVLink centidegrees 0…35999, clockwise from north.
pub fn heading_cdeg(yaw_enu: f64) -> u16 {
    let deg = yaw_enu_to_ned(yaw_enu).to_degrees().rem_euclid(360.0);
    (deg * 100.0).round() as u16 % 36000
}

fn time_boot_ms(s: &Status) -> u32 {
    (s.time_us / 1000) as u32
}

/// The messages this module streams, each with its MAVLink message id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    /// SYS_STATUS (1).
    SysStatus,
    /// GPS_RAW_INT (24).
    GpsRawInt,
    /// ATTITUDE (30).
    Attitude,
    /// LOCAL_POSITION_NED (32).
    LocalPositionNed,
    /// GLOBAL_POSITION_INT (33).
    GlobalPositionInt,
    /// VFR_HUD (74).
    VfrHud,
    /// BATTERY_STATUS (147).
    BatteryStatus,
    /// HOME_POSITION (242); sent only once home is set.
    HomePosition,
    /// EXTENDED_SYS_STATE (245).
    ExtendedSysState,
    /// MISSION_CURRENT (42).
    MissionCurrent,
    /// NAV_CONTROLLER_OUTPUT (62).
    NavControllerOutput,
    /// RC_CHANNELS (65).
    RcChannels,
    /// SERVO_OUTPUT_RAW (36).
    ServoOutputRaw,
    /// DISTANCE_SENSOR (132), from the downward rangefinder.
    DistanceSensor,
    /// EKF_STATUS_REPORT (193).
    EkfStatusReport,
    /// SYSTEM_TIME (2).
    SystemTime,
    /// GPS_GLOBAL_ORIGIN (49): on request only (default stopped), once the origin is set.
    GpsGlobalOrigin,
}

/// How many streams there are.
const N_STREAMS: usize = Stream::ALL.len();

impl Stream {
    /// Every stream, in the order messages are emitted within a tick.
    pub const ALL: [Stream; 17] = [
        Stream::SysStatus,
        Stream::GpsRawInt,
        Stream::Attitude,
        Stream::LocalPositionNed,
        Stream::GlobalPositionInt,
        Stream::VfrHud,
        Stream::BatteryStatus,
        Stream::HomePosition,
        Stream::ExtendedSysState,
        Stream::MissionCurrent,
        Stream::NavControllerOutput,
        Stream::RcChannels,
        Stream::ServoOutputRaw,
        Stream::DistanceSensor,
        Stream::EkfStatusReport,
        Stream::SystemTime,
        Stream::GpsGlobalOrigin,
    ];

    /// The MAVLink message id.
    pub fn message_id(self) -> u32 {
        match self {
            Stream::SysStatus => SYS_STATUS_DATA::ID,
            Stream::GpsRawInt => GPS_RAW_INT_DATA::ID,
            Stream::Attitude => ATTITUDE_DATA::ID,
            Stream::LocalPositionNed => LOCAL_POSITION_NED_DATA::ID,
            Stream::GlobalPositionInt => GLOBAL_POSITION_INT_DATA::ID,
            Stream::VfrHud => VFR_HUD_DATA::ID,
            Stream::BatteryStatus => BATTERY_STATUS_DATA::ID,
            Stream::HomePosition => HOME_POSITION_DATA::ID,
            Stream::ExtendedSysState => EXTENDED_SYS_STATE_DATA::ID,
            Stream::MissionCurrent => MISSION_CURRENT_DATA::ID,
            Stream::NavControllerOutput => NAV_CONTROLLER_OUTPUT_DATA::ID,
            Stream::RcChannels => RC_CHANNELS_DATA::ID,
            Stream::ServoOutputRaw => SERVO_OUTPUT_RAW_DATA::ID,
            Stream::DistanceSensor => DISTANCE_SENSOR_DATA::ID,
            Stream::EkfStatusReport => EKF_STATUS_REPORT_DATA::ID,
            Stream::SystemTime => SYSTEM_TIME_DATA::ID,
            Stream::GpsGlobalOrigin => GPS_GLOBAL_ORIGIN_DATA::ID,
        }
    }

    /// The stream for message id `id`, if this module produces it.
    pub fn from_message_id(id: u32) -> Option<Stream> {
        Stream::ALL.into_iter().find(|s| s.message_id() == id)
    }

    /// Every stream REQUEST_DATA_STREAM(ALL) switches.
    pub const ALL_STREAMED: [Stream; 16] = {
        let mut out = [Stream::SysStatus; 16];
        let mut i = 0;
        while i < 16 {
            out[i] = Stream::ALL[i];
            i += 1;
        }
        out
    };

    /// Index into per-stream tables.
    fn index(self) -> usize {
        self as usize
    }

    /// The interval used when a client asks for the default (SET_MESSAGE_INTERVAL with 0),
    /// and before anyone asks, µs. Chosen so that a client that never configures streams
    /// (pymavlink scripts, MAVSDK before its first request) sees everything it waits for:
    /// 4 Hz for attitude/position/HUD, 1 Hz for status, 0.5 Hz for home. GPS_GLOBAL_ORIGIN
    /// is not streamed unless asked for ([`Stream::streams_by_default`]).
    pub fn default_interval_us(self) -> u64 {
        match self {
            Stream::Attitude
            | Stream::GlobalPositionInt
            | Stream::LocalPositionNed
            | Stream::VfrHud => 250_000,
            Stream::HomePosition => 2_000_000,
            _ => 1_000_000,
        }
    }

    /// Whether the stream runs before anyone asks (all but GPS_GLOBAL_ORIGIN, which
    /// ArduPilot sends once when the origin is set and on request).
    pub fn streams_by_default(self) -> bool {
        self != Stream::GpsGlobalOrigin
    }

    /// The streams REQUEST_DATA_STREAM's `stream` switches, grouped as ArduCopter groups
    /// them (EXTENDED_STATUS: SYS_STATUS, GPS_RAW_INT, EXTENDED_SYS_STATE, MISSION_CURRENT,
    /// NAV_CONTROLLER_OUTPUT; POSITION: GLOBAL_POSITION_INT, LOCAL_POSITION_NED;
    /// RC_CHANNELS: RC_CHANNELS, SERVO_OUTPUT_RAW; EXTRA1: ATTITUDE; EXTRA2: VFR_HUD; EXTRA3:
    /// BATTERY_STATUS, HOME_POSITION, DISTANCE_SENSOR, EKF_STATUS_REPORT, SYSTEM_TIME).
    /// `MAV_DATA_STREAM_ALL` switches every stream but GPS_GLOBAL_ORIGIN.
    pub fn group(stream: MavDataStream) -> &'static [Stream] {
        use MavDataStream::*;
        match stream {
            MAV_DATA_STREAM_ALL => &Stream::ALL_STREAMED,
            MAV_DATA_STREAM_EXTENDED_STATUS => &[
                Stream::SysStatus,
                Stream::GpsRawInt,
                Stream::ExtendedSysState,
                Stream::MissionCurrent,
                Stream::NavControllerOutput,
            ],
            MAV_DATA_STREAM_POSITION => &[Stream::GlobalPositionInt, Stream::LocalPositionNed],
            MAV_DATA_STREAM_RC_CHANNELS => &[Stream::RcChannels, Stream::ServoOutputRaw],
            MAV_DATA_STREAM_EXTRA1 => &[Stream::Attitude],
            MAV_DATA_STREAM_EXTRA2 => &[Stream::VfrHud],
            MAV_DATA_STREAM_EXTRA3 => &[
                Stream::BatteryStatus,
                Stream::HomePosition,
                Stream::DistanceSensor,
                Stream::EkfStatusReport,
                Stream::SystemTime,
            ],
            _ => &[],
        }
    }

    /// Builds this stream's message from `s`; `None` when it has nothing to say (no home yet).
    pub fn build(self, s: &Status, origin: &GeoOrigin) -> Option<MavMessage> {
        Some(match self {
            Stream::SysStatus => sys_status(s),
            Stream::GpsRawInt => gps_raw_int(s, origin),
            Stream::Attitude => attitude(s),
            Stream::LocalPositionNed => local_position_ned(s),
            Stream::GlobalPositionInt => global_position_int(s, origin),
            Stream::VfrHud => vfr_hud(s, origin),
            Stream::BatteryStatus => battery_status(s),
            Stream::HomePosition => home_position(s, origin)?,
            Stream::ExtendedSysState => extended_sys_state(s),
            Stream::MissionCurrent => mission_current(s),
            Stream::NavControllerOutput => nav_controller_output(s),
            Stream::RcChannels => rc_channels(s),
            Stream::ServoOutputRaw => servo_output_raw(s),
            Stream::DistanceSensor => distance_sensor(s)?,
            Stream::EkfStatusReport => ekf_status_report(s),
            Stream::SystemTime => system_time(s),
            Stream::GpsGlobalOrigin => gps_global_origin(s, origin)?,
        })
    }
}

/// Per-stream schedule: intervals and when each is next due.
#[derive(Debug, Clone)]
pub struct Streams {
    /// Interval per stream, µs; `None` = stopped.
    interval_us: [Option<u64>; N_STREAMS],
    /// When each stream is next due, µs (autopilot time).
    next_due_us: [u64; N_STREAMS],
    /// Earliest of `next_due_us` over running streams (`u64::MAX` when none run).
    earliest_us: u64,
}

impl Default for Streams {
    fn default() -> Self {
        let mut s = Streams {
            interval_us: [None; N_STREAMS],
            next_due_us: [0; N_STREAMS],
            earliest_us: 0,
        };
        for st in Stream::ALL.into_iter().filter(|s| s.streams_by_default()) {
            s.interval_us[st.index()] = Some(st.default_interval_us());
        }
        s.recompute_earliest();
        s
    }
}

/// The highest stream rate honoured, Hz: ArduPilot's stream-rate parameters (`SRn_*`, which
/// REQUEST_DATA_STREAM sets) range over 0–50 Hz, and ArduCopter's main loop schedules
/// telemetry no faster; a faster request (REQUEST_DATA_STREAM up to 65535 Hz,
/// SET_MESSAGE_INTERVAL down to 1 µs) is accepted and capped here, so one ground station
/// cannot make the vehicle flood every link.
pub const MAX_RATE_HZ: u64 = 50;

/// The shortest interval accepted, µs (1 / [`MAX_RATE_HZ`]).
pub const MIN_INTERVAL_US: u64 = 1_000_000 / MAX_RATE_HZ;

impl Streams {
    /// Streams at their default rates.
    pub fn new() -> Streams {
        Streams::default()
    }

    fn recompute_earliest(&mut self) {
        self.earliest_us = Stream::ALL
            .iter()
            .filter(|s| self.interval_us[s.index()].is_some())
            .map(|s| self.next_due_us[s.index()])
            .min()
            .unwrap_or(u64::MAX);
    }

    /// The interval of `stream`, µs, `None` when stopped.
    pub fn interval_us(&self, stream: Stream) -> Option<u64> {
        self.interval_us[stream.index()]
    }

    /// Sets `stream` to `interval_us` (clamped to at least [`MIN_INTERVAL_US`], i.e. at most
    /// [`MAX_RATE_HZ`]) or stops it (`None`). The stream is next sent at the next poll.
    pub fn set_interval_us(&mut self, stream: Stream, interval_us: Option<u64>) {
        self.interval_us[stream.index()] = interval_us.map(|i| i.max(MIN_INTERVAL_US));
        self.next_due_us[stream.index()] = 0;
        self.recompute_earliest();
    }

    /// REQUEST_DATA_STREAM: every stream of `group` at `rate_hz` (capped at
    /// [`MAX_RATE_HZ`]) when `start`, else stopped (a rate of 0 also stops). Returns how many
    /// streams changed.
    pub fn request_data_stream(
        &mut self,
        group: MavDataStream,
        rate_hz: u16,
        start: bool,
    ) -> usize {
        let streams = Stream::group(group);
        for &st in streams {
            let interval = (start && rate_hz > 0).then(|| 1_000_000 / u64::from(rate_hz));
            self.set_interval_us(st, interval);
        }
        streams.len()
    }

    /// Whether any stream is due at `time_us` (cheap: one comparison).
    pub fn any_due(&self, time_us: u64) -> bool {
        time_us >= self.earliest_us
    }

    /// The messages due at `time_us`, built from `status`; their schedules advance.
    /// A stream that fell more than one interval behind restarts from `time_us` instead of
    /// sending a burst.
    pub fn poll(&mut self, status: &Status, origin: &GeoOrigin, time_us: u64) -> Vec<MavMessage> {
        let mut out = Vec::new();
        if !self.any_due(time_us) {
            return out;
        }
        for st in Stream::ALL {
            let i = st.index();
            let Some(interval) = self.interval_us[i] else {
                continue;
            };
            if time_us < self.next_due_us[i] {
                continue;
            }
            let next = self.next_due_us[i].saturating_add(interval);
            self.next_due_us[i] = if next <= time_us {
                time_us.saturating_add(interval)
            } else {
                next
            };
            if let Some(m) = st.build(status, origin) {
                out.push(m);
            }
        }
        self.recompute_earliest();
        out
    }
}

/// Sensor bits: (present, enabled, healthy).
pub fn sensor_bits(s: &Status) -> (MavSysStatusSensor, MavSysStatusSensor, MavSysStatusSensor) {
    use MavSysStatusSensor as B;
    let imu = B::MAV_SYS_STATUS_SENSOR_3D_GYRO | B::MAV_SYS_STATUS_SENSOR_3D_ACCEL;
    let control = B::MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
        | B::MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
        | B::MAV_SYS_STATUS_SENSOR_YAW_POSITION
        | B::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
        | B::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
        | B::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS;
    let present = imu
        | B::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
        | B::MAV_SYS_STATUS_SENSOR_GPS
        | B::MAV_SYS_STATUS_SENSOR_LASER_POSITION
        | control
        | B::MAV_SYS_STATUS_AHRS
        | B::MAV_SYS_STATUS_SENSOR_BATTERY
        | B::MAV_SYS_STATUS_PREARM_CHECK;
    let mut enabled = present;
    if !s.armed {
        // ArduCopter clears the control bits while disarmed (motors stopped).
        enabled.remove(control);
    }
    let mut health = present;
    // No fence: ArduCopter sets the GEOFENCE health bit alone (not present, not enabled,
    // not failed), which ground stations read as "no breach".
    health |= B::MAV_SYS_STATUS_GEOFENCE;
    if !s.position_ok {
        health.remove(B::MAV_SYS_STATUS_SENSOR_GPS | B::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL);
    }
    if s.rangefinder_alt.is_none() {
        health.remove(B::MAV_SYS_STATUS_SENSOR_LASER_POSITION);
    }
    if s.failsafes.contains(&Failsafe::BatteryLow)
        || s.failsafes.contains(&Failsafe::BatteryCritical)
    {
        health.remove(B::MAV_SYS_STATUS_SENSOR_BATTERY);
    }
    if s.prearm_failure.is_some() {
        health.remove(B::MAV_SYS_STATUS_PREARM_CHECK);
    }
    (present, enabled, health)
}

fn remaining_pct(s: &Status) -> i8 {
    s.battery_remaining_pct
        .filter(|r| r.is_finite())
        .map_or(-1, |r| r.round().clamp(0.0, 100.0) as i8)
}

/// SYS_STATUS: sensors, battery voltage (mV), current (cA), remaining (%).
pub fn sys_status(s: &Status) -> MavMessage {
    let (present, enabled, health) = sensor_bits(s);
    MavMessage::SYS_STATUS(SYS_STATUS_DATA {
        onboard_control_sensors_present: present,
        onboard_control_sensors_enabled: enabled,
        onboard_control_sensors_health: health,
        load: 0,
        voltage_battery: sat_u16(s.battery_voltage_v * 1e3),
        current_battery: sat_i16(s.battery_current_a * 100.0),
        battery_remaining: remaining_pct(s),
        ..Default::default()
    })
}

/// ATTITUDE: roll, pitch, yaw (NED/FRD, rad) and body rates (FRD, rad/s).
pub fn attitude(s: &Status) -> MavMessage {
    let rates = flu_to_frd(s.gyro);
    MavMessage::ATTITUDE(ATTITUDE_DATA {
        time_boot_ms: time_boot_ms(s),
        roll: s.euler.x as f32,
        pitch: -s.euler.y as f32,
        yaw: yaw_enu_to_ned(s.euler.z) as f32,
        rollspeed: rates.x as f32,
        pitchspeed: rates.y as f32,
        yawspeed: rates.z as f32,
    })
}

fn home_z(s: &Status) -> f64 {
    s.home.map_or(0.0, |h| h.z)
}

/// GLOBAL_POSITION_INT: degE7, mm AMSL, mm above home, cm/s NED, cdeg heading.
pub fn global_position_int(s: &Status, origin: &GeoOrigin) -> MavMessage {
    let (lat, lon, alt) = origin.to_mavlink(s.position);
    let v = enu_to_ned(s.velocity) * 100.0;
    MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
        time_boot_ms: time_boot_ms(s),
        lat,
        lon,
        alt,
        relative_alt: sat_i32((s.position.z - home_z(s)) * 1e3),
        vx: sat_i16(v.x),
        vy: sat_i16(v.y),
        vz: sat_i16(v.z),
        hdg: heading_cdeg(s.euler.z),
    })
}

/// LOCAL_POSITION_NED: position and velocity from the world origin, NED, m and m/s.
pub fn local_position_ned(s: &Status) -> MavMessage {
    let p = enu_to_ned(s.position);
    let v = enu_to_ned(s.velocity);
    MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
        time_boot_ms: time_boot_ms(s),
        x: p.x as f32,
        y: p.y as f32,
        z: p.z as f32,
        vx: v.x as f32,
        vy: v.y as f32,
        vz: v.z as f32,
    })
}

/// VFR_HUD: ground speed (also as airspeed: no airspeed sensor, no wind estimate), heading
/// (deg), throttle (% of the mean motor output), altitude AMSL (m) and climb rate (m/s).
pub fn vfr_hud(s: &Status, origin: &GeoOrigin) -> MavMessage {
    let ground = s.velocity.truncate().length();
    let throttle = s.motors.iter().sum::<f64>() / s.motors.len() as f64 * 100.0;
    MavMessage::VFR_HUD(VFR_HUD_DATA {
        airspeed: ground as f32,
        groundspeed: ground as f32,
        alt: (origin.alt_m + s.position.z) as f32,
        climb: s.velocity.z as f32,
        heading: (heading_cdeg(s.euler.z) / 100) as i16,
        throttle: sat_u16(throttle.clamp(0.0, 100.0)),
    })
}

/// GPS_RAW_INT from the position estimate: 3D fix while the estimate is usable.
pub fn gps_raw_int(s: &Status, origin: &GeoOrigin) -> MavMessage {
    let (lat, lon, alt) = origin.to_mavlink(s.position);
    let ground = s.velocity.truncate();
    let cog = if ground.length() > 0.2 {
        heading_cdeg(ground.y.atan2(ground.x))
    } else {
        heading_cdeg(s.euler.z)
    };
    let fix = s.position_ok;
    MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
        time_usec: s.time_us,
        lat: if fix { lat } else { 0 },
        lon: if fix { lon } else { 0 },
        alt: if fix { alt } else { 0 },
        eph: if fix { 100 } else { u16::MAX },
        epv: if fix { 150 } else { u16::MAX },
        vel: if fix {
            sat_u16(ground.length() * 100.0)
        } else {
            u16::MAX
        },
        cog: if fix { cog } else { u16::MAX },
        fix_type: if fix {
            GpsFixType::GPS_FIX_TYPE_3D_FIX
        } else {
            GpsFixType::GPS_FIX_TYPE_NO_FIX
        },
        satellites_visible: if fix { 12 } else { 0 },
        ..Default::default()
    })
}

/// MAV_LANDED_STATE of a [`LandedState`].
pub fn landed_state(l: LandedState) -> MavLandedState {
    match l {
        LandedState::OnGround => MavLandedState::MAV_LANDED_STATE_ON_GROUND,
        LandedState::InAir => MavLandedState::MAV_LANDED_STATE_IN_AIR,
        LandedState::Takeoff => MavLandedState::MAV_LANDED_STATE_TAKEOFF,
        LandedState::Landing => MavLandedState::MAV_LANDED_STATE_LANDING,
    }
}

/// EXTENDED_SYS_STATE: landed state (VTOL state undefined, as a multicopter reports it).
pub fn extended_sys_state(s: &Status) -> MavMessage {
    MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
        vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
        landed_state: landed_state(s.landed_state),
    })
}

/// HOME_POSITION, `None` before home is set (when the position estimate is ready).
pub fn home_position(s: &Status, origin: &GeoOrigin) -> Option<MavMessage> {
    let home = s.home?;
    let (latitude, longitude, altitude) = origin.to_mavlink(home);
    let local = enu_to_ned(home);
    Some(MavMessage::HOME_POSITION(HOME_POSITION_DATA {
        latitude,
        longitude,
        altitude,
        x: local.x as f32,
        y: local.y as f32,
        z: local.z as f32,
        q: [1.0, 0.0, 0.0, 0.0],
        ..Default::default()
    }))
}

/// MISSION_CURRENT: the current item and the number of items (home included).
pub fn mission_current(s: &Status) -> MavMessage {
    MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
        seq: s.mission_current,
        total: s.mission_count,
        ..Default::default()
    })
}

/// Bearing from `a` to `b` (ENU), MAVLink degrees clockwise from north.
fn bearing_deg(a: DVec3, b: DVec3) -> i16 {
    let d = (b - a).truncate();
    (heading_cdeg(d.y.atan2(d.x)) / 100) as i16
}

/// NAV_CONTROLLER_OUTPUT: attitude target (deg), bearing and distance to the target
/// position, altitude error (m).
pub fn nav_controller_output(s: &Status) -> MavMessage {
    let target = euler_of(s.attitude_target);
    let (bearing, dist, alt_err) = match s.target_position {
        Some(t) => {
            let xy = DVec3::new(t.x, t.y, s.position.z);
            let dist = if t.x.is_finite() && t.y.is_finite() {
                (xy - s.position).length()
            } else {
                0.0
            };
            let alt_err = if t.z.is_finite() {
                t.z - s.position.z
            } else {
                0.0
            };
            let b = if dist > 0.0 {
                bearing_deg(s.position, xy)
            } else {
                0
            };
            (b, dist, alt_err)
        }
        None => (0, 0.0, s.target_altitude.map_or(0.0, |z| z - s.position.z)),
    };
    MavMessage::NAV_CONTROLLER_OUTPUT(NAV_CONTROLLER_OUTPUT_DATA {
        nav_roll: target.x.to_degrees() as f32,
        nav_pitch: (-target.y).to_degrees() as f32,
        alt_error: alt_err as f32,
        aspd_error: 0.0,
        xtrack_error: 0.0,
        nav_bearing: bearing,
        target_bearing: bearing,
        wp_dist: sat_u16(dist),
    })
}

fn euler_of(q: glam::DQuat) -> DVec3 {
    crate::control::attitude::euler(q)
}

/// Stick in [−1, 1] as PWM (1500 ± 500).
fn stick_pwm(x: f64) -> u16 {
    sat_u16(1500.0 + 500.0 * x.clamp(-1.0, 1.0))
}

/// RC_CHANNELS: the pilot input in use as PWM on channels 1–4 (roll, pitch, throttle,
/// yaw), the SITL receiver's 1500 on channels 5–16.
pub fn rc_channels(s: &Status) -> MavMessage {
    let p = &s.pilot;
    MavMessage::RC_CHANNELS(RC_CHANNELS_DATA {
        time_boot_ms: time_boot_ms(s),
        chan1_raw: stick_pwm(p.roll),
        chan2_raw: stick_pwm(p.pitch),
        chan3_raw: sat_u16(1000.0 + 1000.0 * p.throttle.clamp(0.0, 1.0)),
        chan4_raw: stick_pwm(p.yaw),
        chan5_raw: 1500,
        chan6_raw: 1500,
        chan7_raw: 1500,
        chan8_raw: 1500,
        chan9_raw: 1500,
        chan10_raw: 1500,
        chan11_raw: 1500,
        chan12_raw: 1500,
        chan13_raw: 1500,
        chan14_raw: 1500,
        chan15_raw: 1500,
        chan16_raw: 1500,
        chan17_raw: 0,
        chan18_raw: 0,
        chancount: 16,
        rssi: 255,
    })
}

/// SERVO_OUTPUT_RAW: the four motor outputs as PWM (1000 + 1000·output, MOT_PWM_MIN/MAX
/// defaults), in the autopilot's motor order.
pub fn servo_output_raw(s: &Status) -> MavMessage {
    let pwm = |i: usize| sat_u16(1000.0 + 1000.0 * s.motors[i].clamp(0.0, 1.0));
    MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
        time_usec: s.time_us as u32,
        servo1_raw: pwm(0),
        servo2_raw: pwm(1),
        servo3_raw: pwm(2),
        servo4_raw: pwm(3),
        port: 0,
        ..Default::default()
    })
}

/// The rangefinder's range, cm (RNGFND1_MIN_CM / MAX_CM of the 0.15–6 m sensor).
const RANGEFINDER_MIN_CM: u16 = 15;
const RANGEFINDER_MAX_CM: u16 = 600;

/// DISTANCE_SENSOR from the downward rangefinder. Out of range it reports its limit, as
/// ArduPilot does: the minimum on the ground (closer than it can measure), else one past
/// the maximum.
pub fn distance_sensor(s: &Status) -> Option<MavMessage> {
    let cm = match s.rangefinder_alt {
        Some(h) => sat_u16(h * 100.0),
        None if s.landed_state == LandedState::OnGround => RANGEFINDER_MIN_CM,
        None => RANGEFINDER_MAX_CM + 1,
    };
    Some(MavMessage::DISTANCE_SENSOR(DISTANCE_SENSOR_DATA {
        time_boot_ms: time_boot_ms(s),
        min_distance: RANGEFINDER_MIN_CM,
        max_distance: RANGEFINDER_MAX_CM,
        current_distance: cm,
        mavtype: MavDistanceSensor::MAV_DISTANCE_SENSOR_LASER,
        id: 0,
        orientation: MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270,
        covariance: 0,
        ..Default::default()
    }))
}

/// EKF_STATUS_REPORT: attitude always, velocity and position once the estimate is usable
/// (constant-position mode before), variances as fractions of the failsafe limits.
pub fn ekf_status_report(s: &Status) -> MavMessage {
    use EkfStatusFlags as F;
    let mut flags = F::EKF_ATTITUDE | F::EKF_VELOCITY_VERT | F::EKF_POS_VERT_ABS;
    if s.position_ok {
        flags |= F::EKF_VELOCITY_HORIZ
            | F::EKF_POS_HORIZ_REL
            | F::EKF_POS_HORIZ_ABS
            | F::EKF_PRED_POS_HORIZ_REL
            | F::EKF_PRED_POS_HORIZ_ABS;
    } else {
        flags |= F::EKF_CONST_POS_MODE;
    }
    if s.rangefinder_alt.is_some() {
        flags |= F::EKF_POS_VERT_AGL;
    }
    let pos_var = if s.position_ok { 0.05 } else { 1.0 };
    MavMessage::EKF_STATUS_REPORT(EKF_STATUS_REPORT_DATA {
        velocity_variance: pos_var,
        pos_horiz_variance: pos_var,
        pos_vert_variance: 0.05,
        compass_variance: 0.0,
        terrain_alt_variance: 0.0,
        flags,
        ..Default::default()
    })
}

/// SYSTEM_TIME: boot time; no UNIX time (0: unknown), so runs stay deterministic.
pub fn system_time(s: &Status) -> MavMessage {
    MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
        time_unix_usec: 0,
        time_boot_ms: time_boot_ms(s),
    })
}

/// GPS_GLOBAL_ORIGIN: the EKF origin (the world origin), once the position estimate has
/// set it (with home).
pub fn gps_global_origin(s: &Status, origin: &GeoOrigin) -> Option<MavMessage> {
    s.home?;
    let (latitude, longitude, altitude) = origin.to_mavlink(DVec3::ZERO);
    Some(MavMessage::GPS_GLOBAL_ORIGIN(GPS_GLOBAL_ORIGIN_DATA {
        latitude,
        longitude,
        altitude,
        ..Default::default()
    }))
}

/// BATTERY_STATUS: one LiPo, total voltage in cell slot 0 (as ArduPilot does without
/// per-cell monitoring), current (cA), charge drawn (mAh), remaining (%).
pub fn battery_status(s: &Status) -> MavMessage {
    let mut voltages = [u16::MAX; 10];
    voltages[0] = sat_u16(s.battery_voltage_v * 1e3).min(u16::MAX - 1);
    MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
        current_consumed: sat_i32(s.battery_consumed_mah),
        energy_consumed: -1,
        temperature: i16::MAX,
        voltages,
        current_battery: sat_i16(s.battery_current_a * 100.0),
        id: 0,
        battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
        mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
        battery_remaining: remaining_pct(s),
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_metre_north_is_one_metre_of_latitude() {
        let o = GeoOrigin {
            lat_deg: 0.0,
            lon_deg: 0.0,
            alt_m: 10.0,
        };
        let (lat, lon, alt) = o.to_mavlink(DVec3::new(0.0, 1.0, 2.0));
        // 1 m / R rad = 8.983e-6 deg = 89.83 degE7
        let expect = (1.0 / EARTH_RADIUS_M).to_degrees() * 1e7;
        assert_eq!(lat, expect.round() as i32);
        assert_eq!(lon, 0);
        assert_eq!(alt, 12_000);
    }

    #[test]
    fn longitude_scales_with_cos_latitude() {
        let o = GeoOrigin {
            lat_deg: 60.0,
            lon_deg: 10.0,
            alt_m: 0.0,
        };
        let (_, lon) = o.lat_lon_deg(DVec3::new(1000.0, 0.0, 0.0));
        let dlon = lon - 10.0;
        let expect = (1000.0 / (EARTH_RADIUS_M * 0.5)).to_degrees();
        assert!((dlon - expect).abs() < 1e-12, "{dlon} vs {expect}");
    }

    #[test]
    fn heading_is_clockwise_from_north() {
        assert_eq!(heading_cdeg(std::f64::consts::FRAC_PI_2), 0); // facing north
        assert_eq!(heading_cdeg(0.0), 9000); // facing east
        assert_eq!(heading_cdeg(std::f64::consts::PI), 27000); // facing west
    }

    #[test]
    fn saturating_conversions_never_wrap() {
        assert_eq!(sat_i16(1e9), i16::MAX);
        assert_eq!(sat_i16(f64::NAN), 0);
        assert_eq!(sat_u16(-5.0), 0);
        assert_eq!(sat_i32(f64::NEG_INFINITY), 0);
    }

    #[test]
    fn data_stream_groups_cover_every_stream() {
        use MavDataStream::*;
        let mut seen = std::collections::HashSet::new();
        for g in [
            MAV_DATA_STREAM_EXTENDED_STATUS,
            MAV_DATA_STREAM_POSITION,
            MAV_DATA_STREAM_EXTRA1,
            MAV_DATA_STREAM_EXTRA2,
            MAV_DATA_STREAM_EXTRA3,
        ] {
            seen.extend(Stream::group(g).iter().copied());
        }
        seen.extend(Stream::group(MAV_DATA_STREAM_RC_CHANNELS).iter().copied());
        seen.insert(Stream::GpsGlobalOrigin);
        assert_eq!(seen.len(), Stream::ALL.len());
        assert_eq!(
            Stream::group(MAV_DATA_STREAM_ALL).len(),
            Stream::ALL.len() - 1
        );
    }

    #[test]
    fn message_ids_match_the_mavlink_common_set() {
        assert_eq!(Stream::SysStatus.message_id(), 1);
        assert_eq!(Stream::GpsRawInt.message_id(), 24);
        assert_eq!(Stream::Attitude.message_id(), 30);
        assert_eq!(Stream::GlobalPositionInt.message_id(), 33);
        assert_eq!(Stream::ExtendedSysState.message_id(), 245);
        assert_eq!(Stream::from_message_id(242), Some(Stream::HomePosition));
        assert_eq!(Stream::from_message_id(0), None);
    }

    #[test]
    fn stream_rates_are_capped_at_50_hz_as_ardupilot() {
        let mut s = Streams::new();
        s.request_data_stream(MavDataStream::MAV_DATA_STREAM_ALL, u16::MAX, true);
        for st in Stream::ALL_STREAMED {
            assert_eq!(
                s.interval_us(st),
                Some(20_000),
                "{st:?} at 65535 Hz → 50 Hz"
            );
        }
        s.set_interval_us(Stream::Attitude, Some(1));
        assert_eq!(
            s.interval_us(Stream::Attitude),
            Some(20_000),
            "1 µs → 20 ms"
        );
        s.request_data_stream(MavDataStream::MAV_DATA_STREAM_EXTRA1, 10, true);
        assert_eq!(s.interval_us(Stream::Attitude), Some(100_000), "10 Hz kept");
    }
}
