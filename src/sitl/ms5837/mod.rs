//! A model of the Blue Robotics Bar30 and Bar02 depth sensors (pure,
//! synchronous): TE Connectivity's MS5837-30BA and MS5837-02BA on I2C at
//! 0x76, after their datasheets, not after the firmware that talks to it.
//!
//! The command set: RESET (0x1E; the PROM reloads, 2.8 ms during which the
//! chip does not acknowledge), CONVERT D1 (pressure, 0x40 + 2·OSR index) and
//! D2 (temperature, 0x50 + 2·OSR index) at OSR 256 to 8192, ADC READ (0x00:
//! the 24-bit result, or 0 when no conversion has completed since the last
//! read, as the datasheet says), PROM READ (0xA0 + 2·word, words 0-6: word 0
//! holds the CRC-4 in its top bits and the part's version, words 1-6 the
//! calibration coefficients C1-C6).
//!
//! The raw values come from the water the simulated board is in:
//! [`conversion`] inverts the datasheet's first- and second-order
//! compensation, so a driver that follows the datasheet reads back the
//! pressure and temperature set with [`Ms5837::set_water`] to its
//! resolution.
//!
//! In: simavr's TWI conditions (start with the address byte, written bytes,
//! read requests, stop), time, the water's pressure and temperature, the
//! noise of each pressure conversion (seeded), faults a test injects (a PROM
//! with a bad CRC, the chip absent, its power cycled). Out: acknowledges
//! and bytes as the chip would give them.

pub mod conversion;
#[cfg(test)]
mod ms5837_tests;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::mpu9250::cond;
use conversion::{Coefficients, Variant};

/// The 7-bit address of both parts.
pub const ADDR: u8 = 0x76;

/// Commands.
pub const CMD_RESET: u8 = 0x1E;
pub const CMD_CONVERT_D1: u8 = 0x40;
pub const CMD_CONVERT_D2: u8 = 0x50;
pub const CMD_ADC_READ: u8 = 0x00;
pub const CMD_PROM_READ: u8 = 0xA0;

/// The family's largest conversion times by OSR index (256, 512, 1024,
/// 2048, 4096, 8192), us: a result is ready only after them.
pub const CONVERSION_US: [u64; 6] = [600, 1_170, 2_280, 4_540, 9_040, 18_080];

/// How long the chip is away after a RESET, us (the PROM reload).
pub const RESET_US: u64 = 2_800;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Pressure,
    Temperature,
}

/// What the last command leaves to read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Reading {
    Nothing,
    Adc,
    Prom(usize),
}

/// The chip's state.
#[derive(Debug, Clone)]
pub struct Ms5837 {
    pub variant: Variant,
    prom: [u16; 7],
    /// The water it reads, Pa and degC.
    pa: f64,
    temp_c: f64,
    now_us: u64,
    /// A conversion running: what, at which OSR, done when.
    converting: Option<(Kind, usize, u64)>,
    /// The completed conversion's result, until read.
    adc: Option<u32>,
    reading: Reading,
    /// Bytes of the current read already given.
    read_pos: usize,
    selected: bool,
    first_byte: bool,
    /// Until when a RESET keeps it away.
    away_until_us: u64,
    /// Not on the bus at all (a missing or unplugged sensor).
    pub absent: bool,
    /// Conversions started, for tests.
    pub conversions: u32,
    /// Each pressure conversion's noise: standard deviation, Pa, and its
    /// generator.
    noise: Option<(f64, ChaCha8Rng)>,
}

impl Ms5837 {
    /// A part with its factory coefficients, in air at the surface.
    pub fn new(variant: Variant) -> Ms5837 {
        Ms5837 {
            variant,
            prom: Coefficients::factory(variant).prom(),
            pa: 101_325.0,
            temp_c: 20.0,
            now_us: 0,
            converting: None,
            adc: None,
            reading: Reading::Nothing,
            read_pos: 0,
            selected: false,
            first_byte: false,
            away_until_us: 0,
            absent: false,
            conversions: 0,
            noise: None,
        }
    }

    /// Gives each pressure conversion white noise of `sd_pa` (0: none).
    pub fn set_noise(&mut self, sd_pa: f64, seed: u64) {
        self.noise =
            (sd_pa > 0.0 && sd_pa.is_finite()).then(|| (sd_pa, ChaCha8Rng::seed_from_u64(seed)));
    }

    /// The supply drops and comes back: as a RESET (the PROM reloads, the
    /// chip away for its reload time), whatever was converting is lost.
    pub fn power_cycle(&mut self) {
        self.command(CMD_RESET);
    }

    /// The PROM as the chip holds it (word 0 with its CRC).
    pub fn prom(&self) -> [u16; 7] {
        self.prom
    }

    /// Spoils the PROM's CRC (a fault a driver must catch).
    pub fn corrupt_prom(&mut self) {
        self.prom[3] ^= 0x0100;
    }

    /// The water at the sensor.
    pub fn set_water(&mut self, pa: f64, temp_c: f64) {
        if pa.is_finite() && temp_c.is_finite() {
            self.pa = pa;
            self.temp_c = temp_c;
        }
    }

    /// Time passes; a conversion due completes.
    pub fn advance_to_us(&mut self, now_us: u64) {
        self.now_us = self.now_us.max(now_us);
        if let Some((kind, osr, done)) = self.converting {
            if self.now_us >= done {
                self.converting = None;
                let c = Coefficients::from_prom(&self.prom);
                let noise_pa = match (&mut self.noise, kind) {
                    (Some((sd, rng)), Kind::Pressure) => {
                        Normal::new(0.0, *sd).map_or(0.0, |d| d.sample(rng))
                    }
                    _ => 0.0,
                };
                let (d1, d2) =
                    conversion::raw_for(self.variant, &c, self.pa + noise_pa, self.temp_c, osr);
                self.adc = Some(match kind {
                    Kind::Pressure => d1,
                    Kind::Temperature => d2,
                });
            }
        }
    }

    fn answers(&self) -> bool {
        !self.absent && self.now_us >= self.away_until_us
    }

    /// Takes one bus condition; returns the answer (condition, address
    /// byte, data), or None where the chip stays silent (a NACK).
    pub fn bus(&mut self, msg: u8, addr_byte: u8, data: u8) -> Option<(u8, u8, u8)> {
        if msg & cond::STOP != 0 {
            self.selected = false;
        }
        if msg & cond::START != 0 {
            self.selected = addr_byte >> 1 == ADDR && self.answers();
            self.first_byte = true;
            self.read_pos = 0;
            return self.selected.then_some((cond::ACK, addr_byte, 1));
        }
        if !self.selected || !self.answers() {
            return None;
        }
        if msg & cond::WRITE != 0 {
            if self.first_byte {
                self.first_byte = false;
                self.command(data);
            }
            return Some((cond::ACK, addr_byte, 1));
        }
        if msg & cond::READ != 0 {
            let v = self.read_byte();
            self.read_pos += 1;
            return Some((cond::READ, addr_byte, v));
        }
        None
    }

    fn command(&mut self, c: u8) {
        match c {
            CMD_RESET => {
                *self = Ms5837 {
                    prom: self.prom,
                    pa: self.pa,
                    temp_c: self.temp_c,
                    now_us: self.now_us,
                    away_until_us: self.now_us + RESET_US,
                    conversions: self.conversions,
                    absent: self.absent,
                    noise: self.noise.take(),
                    ..Ms5837::new(self.variant)
                };
            }
            0x40..=0x4A | 0x50..=0x5A if c & 1 == 0 => {
                let osr = ((c & 0x0F) >> 1) as usize;
                let kind = if c < 0x50 {
                    Kind::Pressure
                } else {
                    Kind::Temperature
                };
                // A new conversion replaces a result not yet read.
                self.adc = None;
                self.converting = Some((kind, osr, self.now_us + CONVERSION_US[osr]));
                self.conversions += 1;
                self.reading = Reading::Nothing;
            }
            CMD_ADC_READ => self.reading = Reading::Adc,
            0xA0..=0xAE if c & 1 == 0 => self.reading = Reading::Prom(((c >> 1) & 7) as usize),
            _ => self.reading = Reading::Nothing,
        }
    }

    fn read_byte(&mut self) -> u8 {
        match self.reading {
            Reading::Adc => {
                // 0 before a conversion completes, and for a repeated read.
                let v = if self.converting.is_some() {
                    0
                } else {
                    self.adc.unwrap_or(0)
                };
                if self.read_pos == 2 {
                    self.adc = None;
                }
                match self.read_pos {
                    0 => (v >> 16) as u8,
                    1 => (v >> 8) as u8,
                    2 => v as u8,
                    _ => 0,
                }
            }
            Reading::Prom(w) => {
                let v = self.prom.get(w).copied().unwrap_or(0);
                match self.read_pos {
                    0 => (v >> 8) as u8,
                    1 => v as u8,
                    _ => 0,
                }
            }
            Reading::Nothing => 0,
        }
    }
}
