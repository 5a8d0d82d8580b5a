//! Telemetry streams: which messages the vehicle sends on its own, how often,
//! and how they are built from the vehicle's state.
//!
//! Rates come from defaults, MAV_CMD_SET_MESSAGE_INTERVAL and
//! REQUEST_DATA_STREAM (ArduPilot's grouping of messages into streams).

use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;

use super::Vehicle;
use crate::model::wrap_pi;

/// A message the vehicle can stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    SysStatus,
    Attitude,
    GlobalPositionInt,
    VfrHud,
    ServoOutputRaw,
    SystemTime,
    /// PID_TUNING for the yaw axis, while a heading is held (or ACRO's rate loop runs).
    PidTuning,
    /// NAMED_VALUE_FLOAT "HDG_TGT" (heading target, deg), while a heading is held.
    HeadingTarget,
    /// GPS_RAW_INT saying "no GPS" (ArduSub sends it without a GPS too;
    /// dronekit waits for it).
    GpsRawInt,
    /// BATTERY_STATUS id 0: the board's supply as the battery.
    BatteryStatus,
    /// SCALED_IMU: the board's latest IMU sample, as the vehicle's own
    /// (ArduSub's RAW_SENSORS group; the board's frames stay behind).
    ScaledImu,
    /// ArduSub's indicators, NAMED_VALUE_FLOAT `CamTilt` ... `RFTarget`
    /// ([`super::indicators`]; the EXTENDED_STATUS group, as ArduSub).
    Indicators,
    /// AHRS2: attitude and depth (Cockpit's depth widget; EXTRA3).
    Ahrs2,
    /// SCALED_PRESSURE2: the depth sensor's pressure and the water's
    /// temperature, as the vehicle's own (RAW_SENSORS).
    ScaledPressure2,
}

/// How many streams there are.
const N_STREAMS: usize = 14;

impl Stream {
    pub const ALL: [Stream; N_STREAMS] = [
        Stream::SysStatus,
        Stream::Attitude,
        Stream::GlobalPositionInt,
        Stream::VfrHud,
        Stream::ServoOutputRaw,
        Stream::SystemTime,
        Stream::PidTuning,
        Stream::HeadingTarget,
        Stream::GpsRawInt,
        Stream::BatteryStatus,
        Stream::ScaledImu,
        Stream::Indicators,
        Stream::Ahrs2,
        Stream::ScaledPressure2,
    ];

    pub fn msg_id(self) -> u32 {
        match self {
            Stream::SysStatus => SYS_STATUS_DATA::ID,
            Stream::Attitude => ATTITUDE_DATA::ID,
            Stream::GlobalPositionInt => GLOBAL_POSITION_INT_DATA::ID,
            Stream::VfrHud => VFR_HUD_DATA::ID,
            Stream::ServoOutputRaw => SERVO_OUTPUT_RAW_DATA::ID,
            Stream::SystemTime => SYSTEM_TIME_DATA::ID,
            Stream::PidTuning => PID_TUNING_DATA::ID,
            Stream::HeadingTarget => NAMED_VALUE_FLOAT_DATA::ID,
            Stream::GpsRawInt => GPS_RAW_INT_DATA::ID,
            Stream::BatteryStatus => BATTERY_STATUS_DATA::ID,
            Stream::ScaledImu => SCALED_IMU_DATA::ID,
            Stream::Indicators => NAMED_VALUE_FLOAT_DATA::ID,
            Stream::Ahrs2 => AHRS2_DATA::ID,
            Stream::ScaledPressure2 => SCALED_PRESSURE2_DATA::ID,
        }
    }

    pub fn from_msg_id(id: u32) -> Option<Stream> {
        Stream::ALL.into_iter().find(|s| s.msg_id() == id)
    }

    /// Interval with no request, microseconds (`None`: off).
    pub fn default_interval_us(self) -> Option<u64> {
        match self {
            Stream::SysStatus => Some(1_000_000),
            Stream::Attitude => Some(100_000),
            Stream::GlobalPositionInt => Some(250_000),
            Stream::VfrHud => Some(250_000),
            Stream::ServoOutputRaw => Some(250_000),
            Stream::SystemTime => None,
            Stream::PidTuning => Some(100_000),
            Stream::HeadingTarget => Some(100_000),
            Stream::GpsRawInt => Some(1_000_000),
            Stream::BatteryStatus => Some(1_000_000),
            Stream::ScaledImu => None,
            // ArduSub's SR0_EXT_STAT default.
            Stream::Indicators => Some(500_000),
            Stream::Ahrs2 => Some(250_000),
            Stream::ScaledPressure2 => Some(500_000),
        }
    }

    fn index(self) -> usize {
        Stream::ALL.iter().position(|s| *s == self).unwrap_or(0)
    }

    /// The messages of one of ArduPilot's REQUEST_DATA_STREAM groups.
    // REQUEST_DATA_STREAM is deprecated but still what QGroundControl's
    // ArduSub plugin and MAVProxy send.
    #[allow(deprecated)]
    fn group(id: MavDataStream) -> &'static [Stream] {
        match id {
            MavDataStream::MAV_DATA_STREAM_ALL => &Stream::ALL,
            MavDataStream::MAV_DATA_STREAM_RAW_SENSORS => {
                &[Stream::ScaledImu, Stream::ScaledPressure2]
            }
            MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS => {
                &[Stream::SysStatus, Stream::GpsRawInt, Stream::Indicators]
            }
            MavDataStream::MAV_DATA_STREAM_RC_CHANNELS => &[Stream::ServoOutputRaw],
            MavDataStream::MAV_DATA_STREAM_POSITION => &[Stream::GlobalPositionInt],
            MavDataStream::MAV_DATA_STREAM_EXTRA1 => &[Stream::Attitude, Stream::PidTuning],
            MavDataStream::MAV_DATA_STREAM_EXTRA2 => &[Stream::VfrHud],
            MavDataStream::MAV_DATA_STREAM_EXTRA3 => {
                &[Stream::SystemTime, Stream::BatteryStatus, Stream::Ahrs2]
            }
            _ => &[],
        }
    }
}

/// Fastest rate any stream is sent at (the control rate).
pub const MIN_INTERVAL_US: u64 = 20_000;

/// The stream scheduler.
#[derive(Debug, Clone)]
pub struct Streams {
    /// Interval per stream (`None`: off), indexed like [`Stream::ALL`].
    interval_us: [Option<u64>; N_STREAMS],
    /// When each stream is next due.
    next_us: [u64; N_STREAMS],
}

impl Default for Streams {
    fn default() -> Self {
        Streams {
            interval_us: Stream::ALL.map(|s| s.default_interval_us()),
            next_us: [0; N_STREAMS],
        }
    }
}

impl Streams {
    /// Sets a stream's interval (`None` stops it); returns the interval applied.
    pub fn set_interval(
        &mut self,
        s: Stream,
        interval_us: Option<u64>,
        now_us: u64,
    ) -> Option<u64> {
        let v = interval_us.map(|i| i.max(MIN_INTERVAL_US));
        self.interval_us[s.index()] = v;
        self.next_us[s.index()] = now_us;
        v
    }

    pub fn interval(&self, s: Stream) -> Option<u64> {
        self.interval_us[s.index()]
    }

    /// REQUEST_DATA_STREAM: a group at `rate_hz`, or stopped.
    #[allow(deprecated)]
    pub fn request_data_stream(
        &mut self,
        id: MavDataStream,
        rate_hz: u16,
        start: bool,
        now_us: u64,
    ) {
        for &s in Stream::group(id) {
            let iv = (start && rate_hz > 0).then(|| 1_000_000 / rate_hz as u64);
            self.set_interval(s, iv, now_us);
        }
    }

    /// When the next stream is due (`None`: all off).
    pub fn next_due_us(&self) -> Option<u64> {
        (0..Stream::ALL.len())
            .filter(|&i| self.interval_us[i].is_some())
            .map(|i| self.next_us[i])
            .min()
    }

    /// Streams due at `now_us`; each is rescheduled.
    pub fn due(&mut self, now_us: u64) -> Vec<Stream> {
        let mut v = Vec::new();
        for s in Stream::ALL {
            let i = s.index();
            if let Some(iv) = self.interval_us[i] {
                if now_us >= self.next_us[i] {
                    // Keep the cadence; skip missed slots rather than bursting.
                    self.next_us[i] = (self.next_us[i] + iv).max(now_us + iv / 2);
                    v.push(s);
                }
            }
        }
        v
    }
}

impl Vehicle {
    /// One stream's messages now: most streams are one message, the
    /// indicators several.
    pub(super) fn stream_messages(&self, s: Stream, now_us: u64) -> Vec<MavMessage> {
        match s {
            Stream::Indicators => self.indicators(now_us),
            _ => self.build_stream(s, now_us).into_iter().collect(),
        }
    }

    /// Builds one stream's message from the current state (`None` for the
    /// heading-hold streams outside heading hold, and for the indicators,
    /// which are several: [`Vehicle::stream_messages`]).
    fn build_stream(&self, s: Stream, now_us: u64) -> Option<MavMessage> {
        let time_boot_ms = (now_us / 1000) as u32;
        let att = self.estimator.attitude().unwrap_or_default();
        let heading_deg = wrap_pi(att.yaw_rad).to_degrees().rem_euclid(360.0);
        let holding = self.armed && self.mode.holds_heading();
        let (alt_m, climb_m_s) = self.reported_alt(now_us);
        Some(match s {
            Stream::SysStatus => MavMessage::SYS_STATUS(self.sys_status(now_us)),
            Stream::Attitude => MavMessage::ATTITUDE(ATTITUDE_DATA {
                time_boot_ms,
                roll: att.roll_rad,
                pitch: att.pitch_rad,
                yaw: att.yaw_rad,
                rollspeed: att.roll_rate_rad_s,
                pitchspeed: att.pitch_rate_rad_s,
                yawspeed: att.yaw_rate_rad_s,
            }),
            Stream::GlobalPositionInt => {
                // Depth as ArduSub reports it with no position: home at
                // the surface, so alt and relative_alt agree (mm, up).
                let alt_mm = (alt_m * 1000.0).round() as i32;
                MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                    time_boot_ms,
                    alt: alt_mm,
                    relative_alt: alt_mm,
                    vz: (-climb_m_s * 100.0).round() as i16,
                    hdg: ((heading_deg * 100.0).round() as u16) % 36000,
                    ..Default::default()
                })
            }
            Stream::VfrHud => MavMessage::VFR_HUD(VFR_HUD_DATA {
                heading: (heading_deg.round() as i16) % 360,
                throttle: (((self.outputs[0] as f32 + self.outputs[1] as f32) / 2.0 - 1500.0).abs()
                    / 4.0) as u16,
                alt: alt_m,
                climb: climb_m_s,
                ..Default::default()
            }),
            Stream::ServoOutputRaw => MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
                time_usec: now_us as u32,
                servo1_raw: self.outputs[0],
                servo2_raw: self.outputs[1],
                servo3_raw: self.outputs[2],
                // The lights, on the board's channel 4 (SERVO4_FUNCTION).
                servo4_raw: self.js.lights_pwm,
                ..Default::default()
            }),
            Stream::SystemTime => MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
                time_unix_usec: self
                    .wall_offset_us
                    .map_or(0, |o| (now_us as i64).saturating_add(o).max(0) as u64),
                time_boot_ms,
            }),
            // The heading the controller steers to this cycle (YAW_INPUT_TC's
            // shaped target; HDG_TGT below is the one commanded).
            Stream::PidTuning if holding => MavMessage::PID_TUNING(PID_TUNING_DATA {
                desired: self.hold.shaped_target_rad().to_degrees(),
                achieved: att.yaw_rad.to_degrees(),
                P: self.hold.terms_pwm().0,
                I: self.hold.terms_pwm().1,
                D: self.hold.terms_pwm().2,
                axis: PidTuningAxis::PID_TUNING_YAW,
                ..Default::default()
            }),
            // A mode's own loop (ACRO's yaw rate), in deg/s.
            Stream::PidTuning if self.armed && self.active.own_loop().is_some() => {
                let l = self.active.own_loop()?;
                MavMessage::PID_TUNING(PID_TUNING_DATA {
                    desired: l.desired,
                    achieved: l.achieved,
                    P: l.terms.p_pwm,
                    I: l.terms.i_pwm,
                    axis: PidTuningAxis::PID_TUNING_YAW,
                    ..Default::default()
                })
            }
            Stream::HeadingTarget if holding => {
                MavMessage::NAMED_VALUE_FLOAT(NAMED_VALUE_FLOAT_DATA {
                    time_boot_ms,
                    name: "HDG_TGT".into(),
                    value: self.hold.target_rad.to_degrees().rem_euclid(360.0),
                })
            }
            Stream::PidTuning | Stream::HeadingTarget | Stream::Indicators => return None,
            Stream::GpsRawInt => MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
                time_usec: now_us,
                fix_type: GpsFixType::GPS_FIX_TYPE_NO_GPS,
                eph: u16::MAX,
                epv: u16::MAX,
                vel: u16::MAX,
                cog: u16::MAX,
                satellites_visible: 0,
                ..Default::default()
            }),
            Stream::BatteryStatus => MavMessage::BATTERY_STATUS(self.battery_status(now_us)),
            Stream::ScaledImu => MavMessage::SCALED_IMU(SCALED_IMU_DATA {
                time_boot_ms,
                ..self.board_imu.clone()?
            }),
            Stream::Ahrs2 => MavMessage::AHRS2(self.ahrs2(now_us)),
            Stream::ScaledPressure2 => {
                MavMessage::SCALED_PRESSURE2(self.scaled_pressure2(time_boot_ms)?)
            }
        })
    }

    /// SYS_STATUS as ArduSub fills it: the board's IMU as gyro, accel (and
    /// mag), the AHRS, the motor outputs, the supply as the battery, the
    /// pre-arm check (healthy exactly when arming would pass) and the fence
    /// bit healthy though absent (ArduPilot's "not breached"; without it
    /// MAVProxy announces "fence breach" on connect).
    fn sys_status(&self, now_us: u64) -> SYS_STATUS_DATA {
        use MavSysStatusSensor as S;
        let imu = S::MAV_SYS_STATUS_SENSOR_3D_GYRO | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL;
        let mut present = imu
            | S::MAV_SYS_STATUS_AHRS
            | S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
            | S::MAV_SYS_STATUS_PREARM_CHECK;
        if self.board_has_mag {
            present |= S::MAV_SYS_STATUS_SENSOR_3D_MAG;
        }
        if self.depth_present() {
            present |= S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE;
        }
        let supply_mv = self.supply_mv(now_us);
        if self.supply.is_some() {
            present |= S::MAV_SYS_STATUS_SENSOR_BATTERY;
        }
        let mut health = S::MAV_SYS_STATUS_GEOFENCE;
        if self.attitude_fresh(now_us) {
            health |= present & (imu | S::MAV_SYS_STATUS_SENSOR_3D_MAG | S::MAV_SYS_STATUS_AHRS);
            if self.board_mag_unhealthy {
                health.remove(S::MAV_SYS_STATUS_SENSOR_3D_MAG);
            }
        }
        if self.board_alive(now_us) {
            health |= S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS;
        }
        if self.depth_status(now_us).healthy {
            health |= S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE;
        }
        if self.prearm_failure(now_us).is_none() {
            health |= S::MAV_SYS_STATUS_PREARM_CHECK;
        }
        if supply_mv.is_some() && !self.fs.battery {
            health |= S::MAV_SYS_STATUS_SENSOR_BATTERY;
        }
        SYS_STATUS_DATA {
            onboard_control_sensors_present: present,
            onboard_control_sensors_enabled: present,
            onboard_control_sensors_health: health,
            voltage_battery: supply_mv.unwrap_or(u16::MAX),
            current_battery: -1,
            battery_remaining: -1,
            ..Default::default()
        }
    }

    /// BATTERY_STATUS id 0: the supply's voltage in cell 0 (the others
    /// unknown), current and charge unknown.
    fn battery_status(&self, now_us: u64) -> BATTERY_STATUS_DATA {
        let mut voltages = [u16::MAX; 10];
        voltages[0] = self.supply_mv(now_us).unwrap_or(u16::MAX);
        let charge_state = match (self.supply_mv(now_us), self.fs.battery) {
            (None, _) => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_UNDEFINED,
            (Some(_), true) => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_LOW,
            (Some(_), false) => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_OK,
        };
        BATTERY_STATUS_DATA {
            current_consumed: -1,
            energy_consumed: -1,
            temperature: i16::MAX,
            voltages,
            current_battery: -1,
            id: 0,
            battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
            mavtype: MavBatteryType::MAV_BATTERY_TYPE_UNKNOWN,
            battery_remaining: -1,
            charge_state,
            ..Default::default()
        }
    }
}

impl Vehicle {
    pub fn send_heartbeat(&mut self) {
        let m = self.heartbeat();
        self.send(&m);
    }

    /// This component's HEARTBEAT as of now.
    pub fn heartbeat(&self) -> MavMessage {
        let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            | MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED;
        if self.armed {
            base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        if self.mode.requires_attitude() {
            base |= MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED;
        }
        if self.mode.info().guided {
            base |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED;
        }
        let status = if self.armed {
            MavState::MAV_STATE_ACTIVE
        } else {
            MavState::MAV_STATE_STANDBY
        };
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: self.mode.number(),
            mavtype: MavType::MAV_TYPE_SUBMARINE,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: base,
            system_status: status,
            mavlink_version: 3,
        })
    }
}

#[cfg(test)]
#[allow(deprecated)]
mod tests {
    use super::*;

    #[test]
    fn default_rates_and_requests() {
        let mut s = Streams::default();
        assert_eq!(s.interval(Stream::Attitude), Some(100_000));
        s.request_data_stream(MavDataStream::MAV_DATA_STREAM_EXTRA1, 20, true, 0);
        assert_eq!(s.interval(Stream::Attitude), Some(50_000));
        s.request_data_stream(MavDataStream::MAV_DATA_STREAM_ALL, 0, false, 0);
        assert!(Stream::ALL.iter().all(|x| s.interval(*x).is_none()));
        assert_eq!(
            s.set_interval(Stream::Attitude, Some(1), 0),
            Some(MIN_INTERVAL_US)
        );
    }

    #[test]
    fn raw_sensors_is_the_imu_and_off_by_default() {
        let mut s = Streams::default();
        assert_eq!(s.interval(Stream::ScaledImu), None);
        s.request_data_stream(MavDataStream::MAV_DATA_STREAM_RAW_SENSORS, 2, true, 0);
        assert_eq!(s.interval(Stream::ScaledImu), Some(500_000));
        assert_eq!(Stream::from_msg_id(26), Some(Stream::ScaledImu));
    }

    #[test]
    fn due_keeps_cadence() {
        let mut s = Streams::default();
        s.request_data_stream(MavDataStream::MAV_DATA_STREAM_ALL, 0, false, 0);
        s.set_interval(Stream::Attitude, Some(100_000), 0);
        let mut n = 0;
        for t in (0..1_000_000).step_by(1_000) {
            n += s.due(t).len();
        }
        assert_eq!(n, 10);
    }
}
