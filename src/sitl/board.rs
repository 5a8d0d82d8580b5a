//! The simulated board (pure, synchronous): what the vehicle's Arduino does,
//! in software, around a plant model.
//!
//! In: RC_CHANNELS_OVERRIDE frames (thruster pulses, channel 1 port rear,
//! 2 starboard rear, 3 vertical; channel 4 the lights). Out, every sample
//! period: SERVO_OUTPUT_RAW (servo 1-3 thrusters, 4 lights), SCALED_IMU from a
//! model of the MPU-9250 (gyro with white noise, accelerometer, magnetometer
//! rotated by the true heading), a HEARTBEAT once a second, POWER_STATUS
//! at [`BoardConfig::supply_report_hz`] with the supply rail (the tether feed)
//! in `Vservo`, sagging under thrust ([`SitlBoard::supply_v`]), and the
//! depth sensor's SCALED_PRESSURE2 at [`BARO_HZ`] from the vehicle's heave in
//! its water ([`super::water`]). Thrusters fall back to neutral when
//! commands stop for [`BoardConfig::override_timeout_s`].

use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::mav::{Encoder, Frame};
use crate::mixer::{Outputs, NEUTRAL, NEUTRAL_PWM};
use crate::model::lti::PlantError;
use crate::model::plants::{Plant, PlantSpec};
use crate::model::wrap_pi;
use nalgebra::Vector3;

use super::water::{Water, GRAVITY_M_S2};
use super::world::{to_body, SimParams, Truth};

pub use crate::mav::{BOARD_COMP_ID, VEHICLE_COMP_ID};

/// What the board reports its motion with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SensorOutput {
    /// SCALED_IMU from the MPU-9250 model: the daemon's estimator makes the
    /// attitude (the default, as the paper's board).
    #[default]
    Imu,
    /// ATTITUDE, for a board that runs its own filter: the plant's heading
    /// (wrapped to +-pi) and its yaw rate with the gyro's noise and bias.
    Attitude,
}

impl std::str::FromStr for SensorOutput {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "imu" => Ok(SensorOutput::Imu),
            "attitude" => Ok(SensorOutput::Attitude),
            _ => Err(format!("`{s}`: expected imu or attitude")),
        }
    }
}

/// Settings of the simulated board.
#[derive(Debug, Clone)]
pub struct BoardConfig {
    /// Plant from differential PWM to yaw (rad), with its effects.
    pub plant: PlantSpec,
    /// IMU sample rate.
    pub imu_rate_hz: f64,
    /// Standard deviation of the gyro's white noise, rad/s.
    pub gyro_noise_rad_s: f64,
    /// Gyro bias at start, rad/s (all axes).
    pub gyro_bias_rad_s: f64,
    /// Random walk of the gyro bias, rad/s per sqrt(s).
    pub gyro_bias_walk: f64,
    /// Standard deviation of the accelerometer's noise, mG.
    pub accel_noise_mg: f64,
    /// Standard deviation of the magnetometer's noise, mGauss.
    pub mag_noise_mgauss: f64,
    /// Whether the IMU has its magnetometer (false: the field reads 0).
    pub magnetometer: bool,
    /// The world around the plant: the earth's field, the board's magnetic
    /// distortions, the gyro's bias, the bench tumble (`SIM_*`, settable
    /// while running by PARAM_SET from the vehicle).
    pub sim: SimParams,
    /// Seed of the noise generator.
    pub seed: u64,
    /// Commands older than this are replaced by neutral.
    pub override_timeout_s: f64,
    /// Heading at start, rad.
    pub initial_yaw_rad: f64,
    /// MAVLink system id of the vehicle the board belongs to.
    pub sys_id: u8,
    /// A constant disturbance torque, as the differential PWM that would
    /// produce it (added to the plant's input).
    pub disturbance_pwm: f64,
    /// SCALED_IMU or ATTITUDE.
    pub sensor: SensorOutput,
    /// Thrusters wired backwards (port rear, starboard rear, vertical): they
    /// push the other way for the pulse they are given.
    pub reversed: [bool; 3],
    /// Open-circuit voltage of the supply at the tether's top end, V.
    pub supply_v: f64,
    /// Source resistance of supply and tether together, ohm.
    pub supply_resistance_ohm: f64,
    /// Current of one thruster at full PWM offset (400 us), A; it scales
    /// linearly with the offset.
    pub thruster_full_a: f64,
    /// Current of the electronics alone, A.
    pub idle_a: f64,
    /// POWER_STATUS rate, Hz (0: none).
    pub supply_report_hz: f64,
    /// Whether the board has its depth sensor (false: no SCALED_PRESSURE2).
    pub depth_sensor: bool,
    /// Standard deviation of the depth sensor's pressure noise, Pa (the
    /// Bar30's resolution at OSR 8192 is 20 Pa, 2 mm of water).
    pub baro_noise_pa: f64,
    /// Depth at start, m (0: floating at the surface).
    pub initial_depth_m: f64,
}

impl Default for BoardConfig {
    fn default() -> Self {
        BoardConfig {
            plant: PlantSpec::default(),
            imu_rate_hz: 50.0,
            gyro_noise_rad_s: 0.002,
            gyro_bias_rad_s: 0.0,
            gyro_bias_walk: 0.0,
            accel_noise_mg: 5.0,
            mag_noise_mgauss: 2.0,
            magnetometer: true,
            sim: SimParams::default(),
            seed: 1,
            override_timeout_s: 0.5,
            initial_yaw_rad: 0.0,
            sys_id: 1,
            disturbance_pwm: 0.0,
            sensor: SensorOutput::Imu,
            reversed: [false; 3],
            supply_v: 12.0,
            supply_resistance_ohm: 0.1,
            thruster_full_a: 10.0,
            idle_a: 0.3,
            supply_report_hz: 2.0,
            depth_sensor: true,
            baro_noise_pa: 10.0,
            initial_depth_m: 0.0,
        }
    }
}

/// The simulated board's state.
pub struct SitlBoard {
    pub config: BoardConfig,
    plant: Plant,
    /// Current gyro bias, rad/s (x, y, z).
    bias: [f64; 3],
    rng: ChaCha8Rng,
    enc: Encoder,
    /// Simulated time since start, microseconds.
    t_us: u64,
    /// Time of the last thruster command.
    last_cmd_us: Option<u64>,
    /// Pulses being applied.
    pulses: Outputs,
    /// Lights pulse (channel 4), PWM.
    lights_pwm: u16,
    /// Time the next HEARTBEAT is due.
    next_hb_us: u64,
    /// Yaw rate over the last sample period (what the gyro reports).
    mean_rate_rad_s: f64,
    /// Time the next POWER_STATUS is due.
    next_power_us: u64,
    /// The true attitude (level in the water, or the bench tumble).
    truth: Truth,
    /// Time the next SIM_STATE is due.
    next_state_us: u64,
    /// Heave and surge in the water.
    water: Water,
    /// Time the next SCALED_PRESSURE2 is due.
    next_baro_us: u64,
    /// The depth sensor's noise, drawn apart so the IMU's noise sequence
    /// stays the seed's.
    baro_rng: ChaCha8Rng,
}

/// SIM_STATE's rate: the truth a test compares the estimate with.
pub const SIM_STATE_HZ: f64 = 10.0;

/// The depth sensor's rate (the firmware's D1/D2 cycle at OSR 4096), Hz.
pub const BARO_HZ: f64 = 25.0;

impl SitlBoard {
    pub fn new(config: BoardConfig) -> Result<SitlBoard, PlantError> {
        let dt = 1.0 / config.imu_rate_hz;
        let plant = config.plant.build(dt, config.seed)?;
        if ![
            config.gyro_noise_rad_s,
            config.gyro_bias_rad_s,
            config.gyro_bias_walk,
            config.imu_rate_hz,
        ]
        .iter()
        .all(|v| v.is_finite())
        {
            return Err(PlantError::NotFinite);
        }
        let water = Water::new(
            Default::default(),
            Default::default(),
            config.initial_depth_m,
        );
        let baro_seed = config.seed ^ 0xBA30;
        Ok(SitlBoard {
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            enc: Encoder::new(config.sys_id, BOARD_COMP_ID),
            plant,
            bias: [config.gyro_bias_rad_s; 3],
            config,
            t_us: 0,
            last_cmd_us: None,
            pulses: NEUTRAL,
            lights_pwm: 1100,
            next_hb_us: 0,
            mean_rate_rad_s: 0.0,
            next_power_us: 0,
            truth: Truth::default(),
            next_state_us: 0,
            water,
            next_baro_us: 0,
            baro_rng: ChaCha8Rng::seed_from_u64(baro_seed),
        })
    }

    /// The true attitude as (roll, pitch, yaw) in rad, yaw wrapped to +-pi.
    pub fn attitude_rad(&self) -> (f64, f64, f64) {
        let (r, p, y) = self.truth.attitude(self.yaw_rad()).euler_angles();
        (r, p, wrap_pi(y))
    }

    /// The vehicle in its water: true depth, vertical speed, surge.
    pub fn water(&self) -> &Water {
        &self.water
    }

    /// Each thruster's offset from neutral as it pushes (port and starboard
    /// forward, vertical up), us: a reversed thruster pushes the other way.
    pub fn thrust_offsets_pwm(&self) -> [f64; 3] {
        std::array::from_fn(|i| {
            let d = self.pulses[i] as f64 - NEUTRAL_PWM as f64;
            if self.config.reversed[i] {
                -d
            } else {
                d
            }
        })
    }

    /// Each thruster's signed current, A (port rear, starboard rear,
    /// vertical): in proportion to its pulse's offset, in the direction it
    /// drives its motor.
    pub fn thruster_currents_a(&self) -> [f64; 3] {
        self.thrust_offsets_pwm()
            .map(|d| self.config.thruster_full_a * (d / 400.0))
    }

    /// The turbidity sensor's output, mV: clear water with a slow plume
    /// drifting past (periods of 5 minutes and 47 s, no noise drawn, so the
    /// IMU's noise sequence stays the seed's).
    pub fn turbidity_mv(&self) -> f64 {
        let t = self.time_s();
        let tau = std::f64::consts::TAU;
        3850.0 + 120.0 * (tau * t / 300.0).sin() + 30.0 * (tau * t / 47.0).sin()
    }

    /// Simulated time, seconds.
    pub fn time_s(&self) -> f64 {
        self.t_us as f64 * 1e-6
    }

    /// True heading (accumulated, not wrapped), rad.
    pub fn yaw_rad(&self) -> f64 {
        self.config.initial_yaw_rad + self.plant.yaw_rad()
    }

    /// Pulses the thrusters are getting.
    pub fn pulses(&self) -> Outputs {
        self.pulses
    }

    /// Lights pulse, PWM (1100 off, 1900 full).
    pub fn lights_pwm(&self) -> u16 {
        self.lights_pwm
    }

    /// The plant's input: half the difference of the rear thrusters' thrust
    /// offsets (a reversed thruster's pulse pushes the other way).
    pub fn differential_pwm(&self) -> f64 {
        let [p, s, _] = self.thrust_offsets_pwm();
        (p - s) / 2.0
    }

    /// Current drawn from the supply now, A: the electronics plus each
    /// thruster in proportion to its pulse's offset from neutral.
    pub fn supply_current_a(&self) -> f64 {
        let offsets: f64 = self
            .pulses
            .iter()
            .map(|p| (*p as f64 - NEUTRAL_PWM as f64).abs() / 400.0)
            .sum();
        self.config.idle_a + self.config.thruster_full_a * offsets
    }

    /// Supply voltage at the board, V: the source's open-circuit voltage
    /// less the drop across its resistance (never below 0).
    pub fn supply_v(&self) -> f64 {
        let c = &self.config;
        (c.supply_v - c.supply_resistance_ohm * self.supply_current_a()).max(0.0)
    }

    /// Sample period, microseconds.
    pub fn period_us(&self) -> u64 {
        (1e6 / self.config.imu_rate_hz).round() as u64
    }

    /// Whether a thruster command has arrived since the last sample went out
    /// (the daemon has answered it).
    pub fn answered(&self) -> bool {
        self.last_cmd_us == Some(self.t_us)
    }

    /// Takes a frame from the topside.
    pub fn handle(&mut self, frame: &Frame) {
        // Thruster commands only from the vehicle (its system, component 1),
        // as the firmware takes them: a ground station's frame that reached
        // the board's link cannot drive the thrusters around the vehicle.
        if (frame.sys_id(), frame.comp_id()) != (self.config.sys_id, VEHICLE_COMP_ID) {
            return;
        }
        if self.take_sim_param(frame) {
            return;
        }
        if let Ok(MavMessage::RC_CHANNELS_OVERRIDE(o)) = frame.decode() {
            // Only commands addressed to the board itself: a ground station's
            // override for the autopilot (component 1, or 0) must not reach
            // the thrusters around it.
            if o.target_system != self.config.sys_id || o.target_component != BOARD_COMP_ID {
                return;
            }
            let ch = [o.chan1_raw, o.chan2_raw, o.chan3_raw];
            for (i, v) in ch.iter().enumerate() {
                // 0 and 65535 mean "no change" in RC_CHANNELS_OVERRIDE.
                if *v != 0 && *v != u16::MAX {
                    self.pulses[i] = (*v).clamp(1100, 1900);
                }
            }
            if o.chan4_raw != 0 && o.chan4_raw != u16::MAX {
                self.lights_pwm = o.chan4_raw.clamp(1100, 1900);
            }
            self.last_cmd_us = Some(self.t_us);
        }
    }

    /// A PARAM_SET from the vehicle to the board: the simulated world takes
    /// its `SIM_*` value (a name it does not have, or a value out of range,
    /// changes nothing). True when `frame` was a PARAM_SET.
    pub fn take_sim_param(&mut self, frame: &Frame) -> bool {
        if frame.msg_id() != PARAM_SET_DATA::ID
            || (frame.sys_id(), frame.comp_id()) != (self.config.sys_id, VEHICLE_COMP_ID)
        {
            return false;
        }
        if let Ok(MavMessage::PARAM_SET(p)) = frame.decode() {
            if (p.target_system, p.target_component) == (self.config.sys_id, BOARD_COMP_ID) {
                if let Ok(name) = p.param_id.to_str() {
                    self.config.sim.set(name, p.param_value as f64);
                }
            }
        }
        true
    }

    /// Advances one sample period; returns the frames the board sends.
    pub fn step(&mut self) -> Vec<Frame> {
        let stale = self
            .last_cmd_us
            .is_none_or(|t| (self.t_us - t) as f64 * 1e-6 > self.config.override_timeout_s);
        if stale {
            self.pulses = NEUTRAL;
        }
        let u = self.differential_pwm() + self.config.disturbance_pwm;
        let before = self.plant.yaw_rad();
        self.plant.step(u);
        let dt_s = 1.0 / self.config.imu_rate_hz;
        self.water
            .step(self.thrust_offsets_pwm(), &self.config.sim, dt_s);
        // The gyro reports the rate averaged over the sample period (the
        // MPU-9250's low-pass filter), so its samples sum to the turn made,
        // the coloured disturbance's included.
        self.mean_rate_rad_s = (self.plant.yaw_rad() - before) * self.config.imu_rate_hz;
        self.truth.step(
            self.config.sim.tumble_deg_s,
            self.yaw_rad(),
            self.mean_rate_rad_s,
            1.0 / self.config.imu_rate_hz,
        );
        self.t_us += self.period_us();
        let mut out = Vec::with_capacity(5);
        if self.t_us >= self.next_state_us {
            self.next_state_us = self.t_us + (1e6 / SIM_STATE_HZ) as u64;
            out.push(self.enc.encode(&MavMessage::SIM_STATE(self.sim_state())));
        }
        if self.config.depth_sensor && self.t_us >= self.next_baro_us {
            self.next_baro_us = self.t_us + (1e6 / BARO_HZ) as u64;
            let sd = self.config.baro_noise_pa;
            let n = if sd > 0.0 {
                Normal::new(0.0, sd).map_or(0.0, |d| d.sample(&mut self.baro_rng))
            } else {
                0.0
            };
            let m = self.water.scaled_pressure2((self.t_us / 1000) as u32, n);
            out.push(self.enc.encode(&MavMessage::SCALED_PRESSURE2(m)));
        }
        if self.t_us >= self.next_hb_us {
            self.next_hb_us = self.t_us + 1_000_000;
            out.push(self.enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
                ..Default::default()
            })));
            // The turbidity sensor, once a second as the firmware sends it.
            out.push(
                self.enc
                    .encode(&MavMessage::NAMED_VALUE_INT(NAMED_VALUE_INT_DATA {
                        time_boot_ms: (self.t_us / 1000) as u32,
                        name: "TURB_MV".into(),
                        value: self.turbidity_mv() as i32,
                    })),
            );
        }
        if self.config.supply_report_hz > 0.0 && self.t_us >= self.next_power_us {
            self.next_power_us = self.t_us + (1e6 / self.config.supply_report_hz) as u64;
            let mv = (self.supply_v() * 1000.0)
                .round()
                .clamp(0.0, u16::MAX as f64) as u16;
            out.push(
                self.enc
                    .encode(&MavMessage::POWER_STATUS(POWER_STATUS_DATA {
                        // The logic rail is regulated; the firmware measures it.
                        Vcc: 5000,
                        Vservo: mv,
                        flags: MavPowerStatus::MAV_POWER_STATUS_BRICK_VALID
                            | MavPowerStatus::MAV_POWER_STATUS_SERVO_VALID,
                    })),
            );
        }
        // What the thrusters were given over the period just ended, on the
        // board's clock: the input side of an identification, exactly.
        let [p1, p2, p3] = self.pulses;
        out.push(
            self.enc
                .encode(&MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
                    time_usec: self.t_us as u32,
                    servo1_raw: p1,
                    servo2_raw: p2,
                    servo3_raw: p3,
                    servo4_raw: self.lights_pwm,
                    ..Default::default()
                })),
        );
        let imu = self.imu(u);
        let msg = match self.config.sensor {
            SensorOutput::Imu => MavMessage::SCALED_IMU(imu),
            SensorOutput::Attitude => MavMessage::ATTITUDE(ATTITUDE_DATA {
                time_boot_ms: imu.time_boot_ms,
                yaw: wrap_pi(self.yaw_rad()) as f32,
                yawspeed: imu.zgyro as f32 * 1e-3,
                ..Default::default()
            }),
        };
        out.push(self.enc.encode(&msg));
        out
    }

    fn noise(&mut self, sd: f64) -> f64 {
        if sd > 0.0 {
            Normal::new(0.0, sd)
                .map(|n| n.sample(&mut self.rng))
                .unwrap_or(0.0)
        } else {
            0.0
        }
    }

    /// The specific force the accelerometer feels, in NED, m/s^2: the
    /// heave's acceleration less gravity (at rest, 1 g up).
    fn specific_force_ned(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.water.accel_down_m_s2() - GRAVITY_M_S2)
    }

    /// SIM_STATE: the true attitude, rates, specific force, depth (`alt`,
    /// negative below the surface) and velocity (`vd` down, `vn`/`ve` the
    /// surge along the heading).
    fn sim_state(&self) -> SIM_STATE_DATA {
        let q = self.truth.attitude(self.yaw_rad());
        let (roll, pitch, yaw) = self.attitude_rad();
        let w = self.truth.rates_rad_s();
        let f = to_body(&q, self.specific_force_ned());
        let u = self.water.surge_speed_m_s();
        SIM_STATE_DATA {
            q1: q.w as f32,
            q2: q.i as f32,
            q3: q.j as f32,
            q4: q.k as f32,
            roll: roll as f32,
            pitch: pitch as f32,
            yaw: yaw as f32,
            xacc: f.x as f32,
            yacc: f.y as f32,
            zacc: f.z as f32,
            xgyro: w.x as f32,
            ygyro: w.y as f32,
            zgyro: w.z as f32,
            alt: -self.water.depth_m() as f32,
            vd: self.water.speed_down_m_s() as f32,
            vn: (u * yaw.cos()) as f32,
            ve: (u * yaw.sin()) as f32,
            ..Default::default()
        }
    }

    /// The MPU-9250's sample: the true body rates with the gyro's bias and
    /// noise, gravity's specific force, and the field as the board's
    /// surroundings make it (rounded to the link's units).
    fn imu(&mut self, _u: f64) -> SCALED_IMU_DATA {
        let walk = self.config.gyro_bias_walk * (1.0 / self.config.imu_rate_hz).sqrt();
        for i in 0..3 {
            let w = self.noise(walk);
            self.bias[i] += w;
        }
        let att = self.truth.attitude(self.yaw_rad());
        let sim = &self.config.sim;
        let rate = self.truth.rates_rad_s()
            + Vector3::from(self.bias)
            + Vector3::from(sim.gyro_bias_rad_s);
        let field = sim.distort(
            to_body(&att, sim.earth_ned_mgauss()),
            self.thruster_currents_a(),
        );
        let force = to_body(&att, self.specific_force_ned() * (1000.0 / GRAVITY_M_S2));
        let gn = self.config.gyro_noise_rad_s;
        let gz = rate.z + self.noise(gn);
        let gx = rate.x + self.noise(gn);
        let gy = rate.y + self.noise(gn);
        let an = self.config.accel_noise_mg;
        let mn = self.config.mag_noise_mgauss;
        let has_mag = self.config.magnetometer;
        let mag = |v: f64, n: f64| {
            if has_mag {
                (v + n).round().clamp(i16::MIN as f64, i16::MAX as f64) as i16
            } else {
                0
            }
        };
        let (nx, ny, nz) = (self.noise(mn), self.noise(mn), self.noise(mn));
        let acc = |v: f64, n: f64| (v + n).round() as i16;
        let gyro = |v: f64| (v * 1000.0).round().clamp(i16::MIN as f64, i16::MAX as f64) as i16;
        SCALED_IMU_DATA {
            time_boot_ms: (self.t_us / 1000) as u32,
            xacc: acc(force.x, self.noise(an)),
            yacc: acc(force.y, self.noise(an)),
            zacc: acc(force.z, self.noise(an)),
            xgyro: gyro(gx),
            ygyro: gyro(gy),
            zgyro: gyro(gz),
            xmag: mag(field.x, nx),
            ymag: mag(field.y, ny),
            zmag: mag(field.z, nz),
            temperature: 2500,
        }
    }
}

#[cfg(test)]
#[path = "board_tests.rs"]
mod tests;
