//! The board's real firmware in the loop: the `.elf` in an emulated
//! ATmega2560 ([`super::avr`]), an MPU-9250 register model on its I2C bus,
//! and the simulated board's plant and sensor model ([`SitlBoard`], reused
//! as it is) between the pins and the IMU.
//!
//! In: the ELF, the board's settings, bytes from the topside for the link's
//! UART ([`FirmwareConfig::link_uart`], UART0 by default).
//! Out: that UART's bytes (paced as the firmware's baud setting carries them
//! 8N1: 115200 by default), and what the
//! thruster and lights pins carry, read for the build's drivers by
//! [`super::pins`]. Every millisecond of emulated time (the MPU's internal
//! rate) the commands the pins stand for drive the plant
//! one step and its sensor sample goes into the MPU's filter and registers,
//! as the chip samples at its own rate whatever the firmware does. [`run_pty`] runs it in real time on
//! a pseudo-terminal for `rovpilot run --board serial:PTY`.

use std::io::{Read, Write};
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;

pub use super::avr::Avr;
pub use super::avr::ResetKind;
use super::avr::{AvrError, Pulse, F_CPU_HZ};
use super::board::{BoardConfig, SitlBoard, BOARD_COMP_ID};
use super::i2c_bus::I2cBus;
use super::mpu9250::Mpu9250;
use super::ms5837::{conversion::Variant, Ms5837};
pub use super::pins::OutputKind;
use super::pins::{PinReader, CHANNELS, MEASURED_PINS};
use super::pty::{open_pty, symlink_replace, PtyError};
use crate::mav::{Encoder, Frame, Splitter};

/// ADC channels of the turbidity sensor and the supply divider.
const ADC_TURBIDITY: u32 = 0;
const ADC_SUPPLY: u32 = 1;
/// The supply divider's ratio (`SUPPLY_DIVIDER_RATIO` in pins.h).
const SUPPLY_DIVIDER: u32 = 4;

/// The ATmega2560's start-up delay after a power-on or brown-out reset
/// (the Mega's fuses: 16K CK + 65 ms), which simavr does not spend.
const AVR_STARTUP_MS: u32 = 65;

/// Why the firmware board could not run.
#[derive(Debug, thiserror::Error)]
pub enum FirmwareError {
    #[error(transparent)]
    Avr(#[from] AvrError),
    #[error("the plant: {0}")]
    Plant(#[from] crate::model::lti::PlantError),
    #[error(transparent)]
    Pty(#[from] PtyError),
}

/// Settings of the emulated board.
#[derive(Debug, Clone)]
pub struct FirmwareConfig {
    pub elf: PathBuf,
    /// Plant, sensor noise, seed (its `imu_rate_hz` is the MPU's latch rate).
    pub board: BoardConfig,
    /// An MPU-9250 on the bus; false: nothing answers at 0x68.
    pub mpu_present: bool,
    /// The depth sensor on the bus (at 0x76, when `board.depth_sensor`):
    /// a Bar30 or a Bar02.
    pub depth_variant: Variant,
    /// The supply rail, millivolts.
    pub supply_mv: u32,
    /// The turbidity sensor's output, millivolts.
    pub turbidity_mv: u32,
    /// A bootloader image (Intel HEX) in the boot section, run at every
    /// reset as on a real Mega ([`MEGA_BOOTLOADER`]); None: the chip starts
    /// at the application, as an ISP-flashed board without one does.
    pub bootloader: Option<PathBuf>,
    /// The thruster drivers the build drives, so its pins are read as
    /// those drivers read them.
    pub outputs: OutputKind,
    /// The UART the firmware's link is on ('0'..'3'; its `ROV_LINK_PORT`):
    /// the topside's bytes go there and its bytes are read from there.
    pub link_uart: char,
}

/// Debian's stk500v2 bootloader for the Mega 2560 (`arduino-core-avr`).
pub const MEGA_BOOTLOADER: &str =
    "/usr/share/arduino/hardware/arduino/avr/bootloaders/stk500v2/stk500boot_v2_mega2560.hex";

impl FirmwareConfig {
    pub fn new(elf: impl Into<PathBuf>, board: BoardConfig) -> FirmwareConfig {
        FirmwareConfig {
            elf: elf.into(),
            board,
            mpu_present: true,
            depth_variant: Variant::Ba30,
            supply_mv: 12_000,
            turbidity_mv: 4_100,
            bootloader: None,
            outputs: OutputKind::HBridge,
            link_uart: '0',
        }
    }
}

/// The emulated board: firmware, IMU model and plant.
pub struct FirmwareBoard {
    avr: Avr,
    model: SitlBoard,
    /// Encodes the measured pulses as the model's input frames.
    enc: Encoder,
    /// Cycle of the next model step.
    next_step_cycle: u64,
    step_cycles: u64,
    /// The pulses last measured on each channel's pin.
    pins: PinReader,
    outputs: OutputKind,
    /// Every pulse measured since the last [`Self::take_pulses`].
    log: Vec<Pulse>,
    /// The world's SIM_STATE frames waiting for the line.
    sim_out: Vec<Frame>,
}

impl FirmwareBoard {
    pub fn new(cfg: &FirmwareConfig) -> Result<FirmwareBoard, FirmwareError> {
        // The model steps at the MPU's internal 1 kHz: the plant sees each
        // pulse within a millisecond of its edge, and the chip's filter
        // (in the register model) makes the 50 Hz samples of it.
        // White noise per internal sample, scaled so the filtered 50 Hz
        // samples keep the noise the settings give them.
        let mut board = cfg.board.clone();
        let k = (super::mpu9250::INTERNAL_RATE_HZ / board.imu_rate_hz).sqrt();
        board.gyro_noise_rad_s *= k;
        board.accel_noise_mg *= k;
        board.imu_rate_hz = super::mpu9250::INTERNAL_RATE_HZ;
        let model = SitlBoard::new(board)?;
        let depth = cfg.board.depth_sensor.then(|| {
            let mut d = Ms5837::new(cfg.depth_variant);
            d.set_noise(cfg.board.baro_noise_pa, cfg.board.seed ^ 0x5837);
            d
        });
        let bus = I2cBus {
            mpu: cfg.mpu_present.then(Mpu9250::new),
            depth,
        };
        let mut avr = Avr::new(&cfg.elf, &MEASURED_PINS, bus, cfg.link_uart)?;
        if let Some(hex) = &cfg.bootloader {
            avr.load_bootloader(hex)?;
        }
        avr.set_analog_mv(ADC_SUPPLY, cfg.supply_mv / SUPPLY_DIVIDER);
        avr.set_analog_mv(ADC_TURBIDITY, cfg.turbidity_mv);
        let step_cycles = model.period_us() * (F_CPU_HZ / 1_000_000);
        let mut b = FirmwareBoard {
            avr,
            enc: Encoder::new(cfg.board.sys_id, 1),
            model,
            next_step_cycle: 0,
            step_cycles,
            pins: PinReader::default(),
            outputs: cfg.outputs,
            log: Vec::new(),
            sim_out: Vec::new(),
        };
        b.step_model();
        Ok(b)
    }

    /// Emulated time, microseconds.
    pub fn time_us(&self) -> u64 {
        self.avr.time_us()
    }

    /// Resets the chip as `kind` does (see [`Avr::reset`]). A power-on or a
    /// brown-out also takes the IMU's supply: it comes back with its
    /// registers at their power-on values. Bytes already on their way keep
    /// arriving, as on the wire: the bootloader hears them.
    pub fn reset(&mut self, kind: ResetKind, seed: u64) {
        self.avr.reset(kind, seed);
        if matches!(kind, ResetKind::PowerOn | ResetKind::BrownOut) {
            if let Some(mpu) = self.avr.mpu() {
                // Its start-up time passes in the Mega's own (65 ms, which
                // the emulated chip skips).
                mpu.power_cycle();
                mpu.skip_startup_ms(AVR_STARTUP_MS);
            }
            if let Some(d) = self.avr.depth_sensor().as_mut() {
                d.power_cycle();
            }
        }
    }

    /// The emulated chip, for fault injection (a patched flash, the supply).
    pub fn avr_mut(&mut self) -> &mut Avr {
        &mut self.avr
    }

    /// Resets the watchdog has made since the start.
    pub fn watchdog_resets(&self) -> u32 {
        self.avr.watchdog_resets()
    }

    /// The emulated chip, for what only a test looks at (MCUSR, the PC).
    pub fn avr(&self) -> &Avr {
        &self.avr
    }

    /// SIM_STATE frames made since the last call: the world's truth, which
    /// the runner puts on the line between the board's frames.
    pub fn take_sim_frames(&mut self) -> Vec<Frame> {
        std::mem::take(&mut self.sim_out)
    }

    /// A frame from the topside: a PARAM_SET of a `SIM_*` value is the
    /// world's (the firmware gets it too, and ignores it).
    pub fn apply_sim_param(&mut self, frame: &Frame) {
        self.model.take_sim_param(frame);
    }

    /// The plant's true heading, rad.
    pub fn yaw_rad(&self) -> f64 {
        self.model.yaw_rad()
    }

    /// The register model, when one is on the bus.
    pub fn mpu(&mut self) -> Option<&mut Mpu9250> {
        self.avr.mpu()
    }

    /// The depth sensor's model (None: unplugged; set it so to unplug it).
    pub fn depth_sensor(&mut self) -> &mut Option<Ms5837> {
        self.avr.depth_sensor()
    }

    /// The world's water: the true depth, pressure and temperature.
    pub fn water(&self) -> &super::water::Water {
        self.model.water()
    }

    /// Bytes for the firmware's link UART.
    pub fn send(&mut self, bytes: &[u8]) {
        self.avr.send(bytes);
    }

    /// Bytes the firmware sent, with the emulated microsecond each ended.
    pub fn take_tx(&mut self) -> Vec<(u64, u8)> {
        let per_us = F_CPU_HZ / 1_000_000;
        self.avr
            .take_tx()
            .into_iter()
            .map(|(c, b)| (c / per_us, b))
            .collect()
    }

    /// Pulses measured on the pins since the last call (pin = channel - 1).
    pub fn take_pulses(&mut self) -> Vec<Pulse> {
        std::mem::take(&mut self.log)
    }

    /// The command each channel's pins stand for now, as a pulse width in
    /// microseconds (1500 neutral; see [`super::pins`]). None: an ESC or the
    /// lights without signal.
    pub fn outputs_us(&self) -> [Option<f64>; CHANNELS] {
        self.pins.command_us(
            self.outputs,
            self.avr.pin_levels(),
            self.avr.cycle(),
            F_CPU_HZ / 1_000_000,
        )
    }

    /// The measured pins' levels now, in [`MEASURED_PINS`] order.
    pub fn pin_levels(&self) -> Vec<bool> {
        self.avr.pin_levels().to_vec()
    }

    /// Runs the emulation for `us` microseconds of emulated time.
    pub fn run_for_us(&mut self, us: u64) -> Result<(), FirmwareError> {
        let end = self.avr.cycle() + us * (F_CPU_HZ / 1_000_000);
        while self.avr.cycle() < end {
            let stop = end.min(self.next_step_cycle);
            self.avr.run_until(stop)?;
            self.collect_pulses();
            if self.avr.cycle() >= self.next_step_cycle {
                self.step_model();
            }
        }
        Ok(())
    }

    fn collect_pulses(&mut self) {
        for p in self.avr.take_pulses() {
            self.pins.on_pulse(&p);
            self.log.push(p);
        }
        if self.log.len() > 100_000 {
            self.log.drain(..50_000);
        }
    }

    /// One plant step with what the pins carry, then the new sample into
    /// the MPU's registers.
    fn step_model(&mut self) {
        self.next_step_cycle += self.step_cycles;
        let p = self.outputs_us();
        let us = |i: usize, none: u16| p[i].map_or(none, |w| w.round() as u16);
        let cmd = self.enc.encode(&MavMessage::RC_CHANNELS_OVERRIDE(
            RC_CHANNELS_OVERRIDE_DATA {
                chan1_raw: us(0, 1500),
                chan2_raw: us(1, 1500),
                chan3_raw: us(2, 1500),
                chan4_raw: us(3, 1100),
                target_system: self.model.config.sys_id,
                target_component: BOARD_COMP_ID,
                ..Default::default()
            },
        ));
        self.model.handle(&cmd);
        let frames = self.model.step();
        let (pa, temp_c) = (
            self.model.water().pressure_pa(),
            self.model.water().temperature_c(),
        );
        if let Some(d) = self.avr.depth_sensor().as_mut() {
            d.set_water(pa, temp_c);
        }
        for f in frames {
            match f.decode() {
                Ok(MavMessage::SCALED_IMU(s)) => {
                    if let Some(m) = self.avr.mpu() {
                        m.set_sample(&s);
                    }
                }
                // The simulator's truth, beside the board's own frames.
                Ok(MavMessage::SIM_STATE(_)) if self.sim_out.len() < 16 => self.sim_out.push(f),
                _ => {}
            }
        }
    }
}

/// How the emulation meets the world: its pace, and the line's noise.
#[derive(Debug, Clone, Copy)]
pub struct Pacing {
    /// Emulated seconds per wall second (1: real time, for the daemon).
    pub speed: f64,
    /// Emulated time run between looks at the pty, microseconds.
    pub slice_us: u64,
    /// A noisy tether: the chance that a byte on the line has one bit
    /// flipped, each way (0: a clean line).
    pub corrupt_per_byte: f64,
    /// Seeds the line's noise.
    pub noise_seed: u64,
}

impl Default for Pacing {
    fn default() -> Self {
        Pacing {
            speed: 1.0,
            slice_us: 500,
            corrupt_per_byte: 0.0,
            noise_seed: 1,
        }
    }
}

/// The line's noise: flips one bit in a byte now and then (xorshift64*).
struct Noise {
    per_byte: f64,
    state: u64,
    /// Bytes corrupted so far.
    corrupted: u64,
}

/// The line's noise, one per direction (their own seeds).
struct Line {
    up: Noise,
    down: Noise,
}

impl Noise {
    fn next(&mut self) -> u64 {
        self.state ^= self.state >> 12;
        self.state ^= self.state << 25;
        self.state ^= self.state >> 27;
        self.state.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn apply(&mut self, bytes: &mut [u8]) {
        if self.per_byte <= 0.0 {
            return;
        }
        for b in bytes {
            if ((self.next() >> 11) as f64 / (1u64 << 53) as f64) < self.per_byte {
                *b ^= 1 << (self.next() % 8);
                self.corrupted += 1;
            }
        }
    }
}

/// Commands to a running [`run_pty`] from its owner (tests).
#[derive(Debug)]
pub enum PtyControl {
    /// Close the pty (the cable pulled); the firmware keeps running.
    Unplug,
    /// A new pty behind the same link path.
    Replug,
    /// Reset the chip as this kind of reset does (the pty stays open, as a
    /// serial tether's line does; the USB port's own re-enumeration is not
    /// modelled).
    Reset(ResetKind),
    Stop,
}

/// A frame the firmware sent or got, with its emulated time (for figures).
#[derive(Debug, Clone)]
pub struct Timed {
    pub t_us: u64,
    pub frame: Frame,
}

/// What a run saw, for figures: every frame each way and every pulse.
#[derive(Debug, Default)]
pub struct Trace {
    pub up: Vec<Timed>,
    pub down: Vec<Timed>,
    pub pulses: Vec<Pulse>,
    pub bytes_up: u64,
    pub bytes_down: u64,
    /// Wall time behind emulated time at the worst, microseconds.
    pub worst_lag_us: u64,
    /// Every moment the emulation was more than 10 ms behind the wall
    /// clock: (emulated us, how far behind in us).
    pub lags: Vec<(u64, u64)>,
    /// The plant's true heading every 20 ms: (emulated us, rad).
    pub yaw: Vec<(u64, f64)>,
    /// Bytes the line's noise corrupted, board to topside and back.
    pub corrupted_up: u64,
    pub corrupted_down: u64,
    /// The resets [`PtyControl::Reset`] made: (emulated us, kind).
    pub resets: Vec<(u64, ResetKind)>,
    /// What the output pins stood for, at the same times as `yaw`.
    pub outputs: Vec<(u64, [Option<f64>; CHANNELS])>,
    /// Wall instant and emulated time the run started at.
    pub wall_start: Option<Instant>,
    pub start_us: u64,
}

/// Runs `board` in real time (`pacing.speed`) on a new pseudo-terminal;
/// prints its path (and links `link` to it). `control` may unplug and replug
/// the pty; the run ends at [`PtyControl::Stop`] or when `control` closes.
/// With `trace`, returns what went each way. At real time the calling
/// thread is raised to [`crate::realtime`]'s priority, as a board's.
pub fn run_pty(
    mut board: FirmwareBoard,
    link: Option<PathBuf>,
    pacing: Pacing,
    control: Option<std::sync::mpsc::Receiver<PtyControl>>,
    trace: bool,
) -> Result<Trace, FirmwareError> {
    // The board keeps its pace whatever else the computer runs: at real
    // time this thread runs at the control loop's priority where the system
    // allows (faster than real time, it is a simulation and stays normal).
    if pacing.speed <= 1.0 {
        crate::realtime::raise(crate::realtime::DEFAULT_RT_PRIORITY);
    }
    let mut pty = Some(plug(link.as_deref())?);
    let mut t = Trace::default();
    let (mut split_up, mut split_down) = (Splitter::new(), Splitter::new());
    // Where the board's frames end on the line (the world's SIM_STATE goes
    // between them), and the topside's frames the world reads (SIM_*).
    let (mut boundary, mut to_world) = (Splitter::new(), Splitter::new());
    let mut app_spoke_us: Option<u64> = None;
    let t0 = Instant::now();
    let t0_us = board.time_us();
    t.wall_start = Some(t0);
    t.start_us = t0_us;
    let mut buf = [0u8; 4096];
    let mut pending_out: Vec<u8> = Vec::new();
    let noise = |salt: u64| Noise {
        per_byte: pacing.corrupt_per_byte,
        state: (pacing.noise_seed ^ salt) | 1,
        corrupted: 0,
    };
    let mut line = Line {
        up: noise(0),
        down: noise(0x9e37_79b9_7f4a_7c15),
    };
    loop {
        if let Some(rx) = &control {
            match rx.try_recv() {
                Ok(PtyControl::Unplug) => pty = None,
                Ok(PtyControl::Replug) => pty = Some(plug(link.as_deref())?),
                Ok(PtyControl::Reset(kind)) => {
                    t.resets.push((board.time_us(), kind));
                    board.reset(kind, 0x5eed ^ t.resets.len() as u64);
                }
                Ok(PtyControl::Stop) | Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    t.pulses.extend(board.take_pulses());
                    t.corrupted_up = line.up.corrupted;
                    t.corrupted_down = line.down.corrupted;
                    return Ok(t);
                }
                Err(_) => {}
            }
        }
        board.run_for_us(pacing.slice_us)?;
        let now_us = board.time_us();
        let tx = board.take_tx();
        let from = pending_out.len();
        pending_out.extend(tx.iter().map(|(_, b)| *b));
        line.up.apply(&mut pending_out[from..]);
        // The world's truth rides only beside a running application: after
        // a frame of its own, and never while the bootloader has the line
        // (a MAVLink frame then would wake the topside's link, and its
        // answer would hold the bootloader in its programming loop).
        let mut spoke = false;
        boundary.push(&pending_out[from..], |_| spoke = true);
        if spoke {
            app_spoke_us = Some(now_us);
        }
        if spoke && boundary.pending() == 0 {
            for f in board.take_sim_frames() {
                pending_out.extend_from_slice(f.bytes());
            }
        } else if app_spoke_us.is_none_or(|t| now_us.saturating_sub(t) > 40_000) {
            board.take_sim_frames();
        }
        t.bytes_up += tx.len() as u64;
        if trace {
            for (at, b) in &tx {
                split_up.push(&[*b], |f| {
                    t.up.push(Timed {
                        t_us: *at,
                        frame: f,
                    })
                });
            }
            if t.yaw.last().is_none_or(|(at, _)| now_us >= at + 20_000) {
                t.yaw.push((now_us, board.yaw_rad()));
                t.outputs.push((now_us, board.outputs_us()));
            }
            if t.pulses.len() < 200_000 {
                t.pulses.extend(board.take_pulses());
            }
        } else {
            board.take_pulses();
        }
        if let Some(p) = pty.as_mut() {
            // A full pty (nobody reading) drops what the wire would have
            // carried to no one.
            match p.master.write(&pending_out) {
                Ok(n) => drop(pending_out.drain(..n)),
                Err(_) => pending_out.clear(),
            }
            if let Ok(n) = p.master.read(&mut buf) {
                t.bytes_down += n as u64;
                // The trace keeps what the topside sent; the board gets
                // what the line made of it.
                if trace {
                    split_down.push(&buf[..n], |f| {
                        t.down.push(Timed {
                            t_us: now_us,
                            frame: f,
                        })
                    });
                }
                to_world.push(&buf[..n], |f| board.apply_sim_param(&f));
                line.down.apply(&mut buf[..n]);
                board.send(&buf[..n]);
            }
        } else {
            pending_out.clear();
        }
        // Real time: wait for the wall clock to catch up with the emulation.
        let due = Duration::from_secs_f64((now_us - t0_us) as f64 * 1e-6 / pacing.speed);
        let el = t0.elapsed();
        if due > el {
            std::thread::sleep(due - el);
        } else {
            let lag_us = (el - due).as_micros() as u64;
            t.worst_lag_us = t.worst_lag_us.max(lag_us);
            if lag_us > 10_000 && t.lags.len() < 100_000 {
                t.lags.push((now_us, lag_us));
            }
        }
    }
}

/// A new pty in non-blocking mode, linked from `link`.
fn plug(link: Option<&Path>) -> Result<super::pty::Pty, FirmwareError> {
    use nix::fcntl::{fcntl, FcntlArg, OFlag};
    let p = open_pty()?;
    let fd = p.master.as_raw_fd();
    let fl = fcntl(fd, FcntlArg::F_GETFL).map_err(PtyError::Open)?;
    fcntl(
        fd,
        FcntlArg::F_SETFL(OFlag::from_bits_truncate(fl) | OFlag::O_NONBLOCK),
    )
    .map_err(PtyError::Open)?;
    match link {
        Some(l) => {
            symlink_replace(&p.slave_path, l)?;
            println!(
                "sitl: firmware board on {} (linked from {})",
                p.slave_path.display(),
                l.display()
            );
        }
        None => println!("sitl: firmware board on {}", p.slave_path.display()),
    }
    Ok(p)
}
