//! A register model of the MPU-9250 (pure, synchronous) for the emulated
//! board's I2C bus: what the firmware's driver talks to.
//!
//! In: the bus's conditions as simavr's TWI gives them (start with the
//! address byte, written bytes, read requests, stop), and a sample of the
//! sensors in the board link's units ([`SCALED_IMU_DATA`] from the simulated
//! board's sensor model, `src/sitl/board.rs`). Out: acknowledges and register
//! bytes, as the chip would give them: WHO_AM_I 0x71, the 14-byte burst from
//! ACCEL_XOUT_H (big-endian accelerometer, temperature, gyro), and the AK8963
//! magnetometer at 0x0C once the bypass is on (INT_PIN_CFG bit 1), with its
//! WIA 0x48, factory adjustment in fuse-ROM mode, and the ST1 data-ready /
//! ST2 read-end protocol (little-endian data).
//!
//! Samples come at the chip's internal 1 kHz; the output registers hold the
//! mean of the last 20 (the firmware's 20 Hz DLPF, as a 20 ms boxcar), the
//! magnetometer a new measurement every 10 ms (continuous mode 2).
//! The sample is turned into raw counts with the ranges the firmware sets
//! (+-500 deg/s, +-2 g, 16-bit magnetometer) and the chip's axes (x forward,
//! y left, z up; the AK8963's x and y swapped and z down): the inverse of the
//! firmware's conversion, so the board reports what the sensor model made.

use mavlink::dialects::ardupilotmega::SCALED_IMU_DATA;

/// The MPU-6500 part's 7-bit address (AD0 low).
pub const MPU_ADDR: u8 = 0x68;
/// The AK8963's 7-bit address, reachable through the bypass.
pub const AK_ADDR: u8 = 0x0C;

const REG_INT_PIN_CFG: usize = 0x37;
const REG_ACCEL_XOUT_H: usize = 0x3B;
const REG_PWR_MGMT_1: usize = 0x6B;
const REG_WHO_AM_I: usize = 0x75;
const WHO_AM_I_VALUE: u8 = 0x71;

const AK_WIA: usize = 0x00;
const AK_ST1: usize = 0x02;
const AK_HXL: usize = 0x03;
const AK_ST2: usize = 0x09;
const AK_CNTL1: usize = 0x0A;
const AK_ASAX: usize = 0x10;
const AK_WIA_VALUE: u8 = 0x48;
/// Factory sensitivity adjustment the model's AK8963 reports (ASAX..Z).
const AK_ASA: [u8; 3] = [0xB0, 0xB4, 0xAC];

/// LSB per mrad/s at +-500 deg/s (65.5 LSB per deg/s).
const GYRO_LSB_PER_MRAD_S: f64 = 65.5 * 180.0 / std::f64::consts::PI / 1000.0;
/// LSB per mG at +-2 g.
const ACC_LSB_PER_MG: f64 = 16384.0 / 1000.0;
/// The AK8963's 16-bit output, mgauss per LSB (0.15 uT).
const MAG_MGAUSS_PER_LSB: f64 = 1.5;
/// Temperature: LSB per degC, and the offset at 21 degC.
const TEMP_LSB_PER_DEGC: f64 = 333.87;

/// The chip's internal sample rate with SMPLRT_DIV 0 and the DLPF on.
pub const INTERNAL_RATE_HZ: f64 = 1000.0;
/// The 20 Hz DLPF the firmware selects, modelled as the mean of the last
/// 20 internal samples (20 ms): read every 20 ms, whatever the phase, the
/// readings sum to the whole turn, as the board link expects.
const DLPF_SAMPLES: usize = 20;
/// The AK8963 in continuous mode 2 measures at 100 Hz: every 10th sample.
const MAG_EVERY: u32 = 10;

/// simavr's TWI conditions (`avr_twi.h`).
pub mod cond {
    pub const START: u8 = 1 << 0;
    pub const STOP: u8 = 1 << 1;
    pub const ADDR: u8 = 1 << 2;
    pub const ACK: u8 = 1 << 3;
    pub const WRITE: u8 = 1 << 4;
    pub const READ: u8 = 1 << 5;
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Device {
    Mpu,
    Ak,
}

/// The chip's registers and the bus transaction in progress.
#[derive(Debug, Clone)]
pub struct Mpu9250 {
    /// The MPU-6500's register file.
    mpu: [u8; 128],
    /// The AK8963's register file (fuse ROM at 0x10..0x12).
    ak: [u8; 0x13],
    /// Device addressed since the last start, if any answered.
    selected: Option<Device>,
    /// Bytes written since the address: the first sets the register pointer.
    written: usize,
    /// Register pointer of the selected device.
    pointer: usize,
    /// Times WHO_AM_I was read (the firmware's check).
    pub who_am_i_reads: u32,
    /// Times a 14-byte motion burst started at ACCEL_XOUT_H.
    pub burst_reads: u32,
    /// The last internal samples (accel xyz, temperature, gyro xyz), counts.
    window: std::collections::VecDeque<[f64; 7]>,
    /// Internal samples since power-up.
    samples: u32,
}

impl Default for Mpu9250 {
    fn default() -> Self {
        Self::new()
    }
}

impl Mpu9250 {
    /// A chip just powered up.
    pub fn new() -> Mpu9250 {
        let mut m = Mpu9250 {
            mpu: [0; 128],
            ak: [0; 0x13],
            selected: None,
            written: 0,
            pointer: 0,
            who_am_i_reads: 0,
            burst_reads: 0,
            window: std::collections::VecDeque::with_capacity(DLPF_SAMPLES + 1),
            samples: 0,
        };
        m.reset();
        m
    }

    fn reset(&mut self) {
        self.mpu = [0; 128];
        self.mpu[REG_PWR_MGMT_1] = 0x01;
        self.mpu[REG_WHO_AM_I] = WHO_AM_I_VALUE;
        self.ak = [0; 0x13];
        self.ak[AK_WIA] = AK_WIA_VALUE;
    }

    /// Whether the AK8963 is on the bus (the bypass is enabled).
    pub fn bypass(&self) -> bool {
        self.mpu[REG_INT_PIN_CFG] & 0x02 != 0
    }

    /// Takes one bus condition; returns the answer (condition, address byte,
    /// data), or None where the chip stays silent (a NACK).
    pub fn bus(&mut self, msg: u8, addr_byte: u8, data: u8) -> Option<(u8, u8, u8)> {
        if msg & cond::STOP != 0 {
            self.selected = None;
        }
        if msg & cond::START != 0 {
            self.selected = match addr_byte >> 1 {
                MPU_ADDR => Some(Device::Mpu),
                AK_ADDR if self.bypass() => Some(Device::Ak),
                _ => None,
            };
            self.written = 0;
            return self.selected.map(|_| (cond::ACK, addr_byte, 1));
        }
        let dev = self.selected?;
        if msg & cond::WRITE != 0 {
            if self.written == 0 {
                self.pointer = data as usize;
            } else {
                self.write(dev, data);
                self.pointer += 1;
            }
            self.written += 1;
            return Some((cond::ACK, addr_byte, 1));
        }
        if msg & cond::READ != 0 {
            let v = self.read(dev);
            self.pointer += 1;
            return Some((cond::READ, addr_byte, v));
        }
        None
    }

    fn write(&mut self, dev: Device, v: u8) {
        match dev {
            Device::Mpu => {
                let r = self.pointer & 0x7F;
                if r == REG_PWR_MGMT_1 && v & 0x80 != 0 {
                    self.reset();
                } else if r != REG_WHO_AM_I {
                    self.mpu[r] = v;
                }
            }
            Device::Ak => {
                if self.pointer == AK_CNTL1 {
                    self.ak[AK_CNTL1] = v;
                    // Fuse-ROM access mode shows the factory adjustment.
                    let rom = v & 0x0F == 0x0F;
                    for (i, a) in AK_ASA.iter().enumerate() {
                        self.ak[AK_ASAX + i] = if rom { *a } else { 0 };
                    }
                }
            }
        }
    }

    fn read(&mut self, dev: Device) -> u8 {
        match dev {
            Device::Mpu => {
                let r = self.pointer & 0x7F;
                if r == REG_WHO_AM_I {
                    self.who_am_i_reads += 1;
                }
                if r == REG_ACCEL_XOUT_H {
                    self.burst_reads += 1;
                }
                self.mpu[r]
            }
            Device::Ak => {
                let r = self.pointer % self.ak.len();
                let v = self.ak[r];
                if r == AK_ST2 {
                    // Reading ST2 ends the read: data-ready clears.
                    self.ak[AK_ST1] &= !0x01;
                }
                v
            }
        }
    }

    /// Takes one internal sample (at [`INTERNAL_RATE_HZ`]): the output
    /// registers show the low-pass filtered value, the magnetometer's a new
    /// measurement every 10 ms.
    pub fn set_sample(&mut self, s: &SCALED_IMU_DATA) {
        let raw = |v: f64| v.round().clamp(-32768.0, 32767.0) as i16;
        // Link axes forward-right-down to the chip's forward-left-up.
        let sign = [1.0, -1.0, -1.0];
        let acc = [s.xacc, s.yacc, s.zacc];
        let gyro = [s.xgyro, s.ygyro, s.zgyro];
        let mut counts = [0f64; 7];
        for k in 0..3 {
            counts[k] = sign[k] * acc[k] as f64 * ACC_LSB_PER_MG;
            counts[4 + k] = sign[k] * gyro[k] as f64 * GYRO_LSB_PER_MRAD_S;
        }
        counts[3] = (s.temperature as f64 / 100.0 - 21.0) * TEMP_LSB_PER_DEGC;
        self.window.push_back(counts);
        if self.window.len() > DLPF_SAMPLES {
            self.window.pop_front();
        }
        let n = self.window.len() as f64;
        let words: Vec<i16> = (0..7)
            .map(|i| raw(self.window.iter().map(|c| c[i]).sum::<f64>() / n))
            .collect();
        self.samples = self.samples.wrapping_add(1);
        for (i, w) in words.iter().enumerate() {
            let [hi, lo] = w.to_be_bytes();
            self.mpu[REG_ACCEL_XOUT_H + 2 * i] = hi;
            self.mpu[REG_ACCEL_XOUT_H + 2 * i + 1] = lo;
        }
        // Continuous modes (CNTL1 low nibble 2 or 6) measure; others do not.
        let mode = self.ak[AK_CNTL1] & 0x0F;
        if (mode == 0x02 || mode == 0x06) && self.samples % MAG_EVERY == 1 {
            // Link axes (f, r, d) = (hy, -hx, hz) in the AK8963's axes.
            let h = [-(s.ymag as f64), s.xmag as f64, s.zmag as f64];
            for k in 0..3 {
                let adj = (AK_ASA[k] as f64 - 128.0) / 256.0 + 1.0;
                let [lo, hi] = raw(h[k] / (adj * MAG_MGAUSS_PER_LSB)).to_le_bytes();
                self.ak[AK_HXL + 2 * k] = lo;
                self.ak[AK_HXL + 2 * k + 1] = hi;
            }
            self.ak[AK_ST2] = 0x10; // BITM: 16-bit output, no overflow
            self.ak[AK_ST1] |= 0x01;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reads `n` registers of the 7-bit address `addr` from `reg`, as the
    /// firmware's driver does (write the pointer, repeated start, read).
    fn read(m: &mut Mpu9250, addr: u8, reg: u8, n: usize) -> Option<Vec<u8>> {
        m.bus(cond::START | cond::ADDR, addr << 1, 0)?;
        m.bus(cond::WRITE, addr << 1, reg)?;
        m.bus(cond::START | cond::ADDR, addr << 1 | 1, 0)?;
        let v = (0..n)
            .map(|_| m.bus(cond::READ, addr << 1 | 1, 0).map(|r| r.2))
            .collect();
        m.bus(cond::STOP, 0, 0);
        v
    }

    fn write(m: &mut Mpu9250, addr: u8, reg: u8, v: u8) {
        m.bus(cond::START | cond::ADDR, addr << 1, 0);
        m.bus(cond::WRITE, addr << 1, reg);
        m.bus(cond::WRITE, addr << 1, v);
        m.bus(cond::STOP, 0, 0);
    }

    #[test]
    fn answers_who_am_i_and_hides_the_magnetometer_until_the_bypass() {
        let mut m = Mpu9250::new();
        assert_eq!(read(&mut m, MPU_ADDR, 0x75, 1), Some(vec![0x71]));
        assert_eq!(m.who_am_i_reads, 1);
        assert_eq!(read(&mut m, AK_ADDR, 0x00, 1), None);
        assert_eq!(read(&mut m, 0x50, 0x00, 1), None);
        write(&mut m, MPU_ADDR, 0x37, 0x02);
        assert_eq!(read(&mut m, AK_ADDR, 0x00, 1), Some(vec![0x48]));
    }

    #[test]
    fn a_sample_reads_back_in_chip_axes_and_the_magnetometer_handshake() {
        let mut m = Mpu9250::new();
        write(&mut m, MPU_ADDR, 0x37, 0x02);
        write(&mut m, AK_ADDR, 0x0A, 0x16);
        m.set_sample(&SCALED_IMU_DATA {
            zacc: -1000,
            zgyro: 100,
            xmag: 200,
            ymag: -50,
            temperature: 2500,
            ..Default::default()
        });
        let b = read(&mut m, MPU_ADDR, 0x3B, 14).unwrap();
        let w = |i: usize| i16::from_be_bytes([b[2 * i], b[2 * i + 1]]);
        assert_eq!(w(2), 16384, "1 g up on the chip's z");
        // 100 mrad/s = 5.73 deg/s = 375 LSB at 65.5 LSB per deg/s, z down.
        assert_eq!(w(6), -375);
        assert_eq!(w(3), (4.0 * TEMP_LSB_PER_DEGC).round() as i16);
        assert_eq!(read(&mut m, AK_ADDR, 0x02, 1), Some(vec![0x01]));
        let d = read(&mut m, AK_ADDR, 0x03, 7).unwrap();
        let hx = i16::from_le_bytes([d[0], d[1]]) as f64;
        let adj = (AK_ASA[0] as f64 - 128.0) / 256.0 + 1.0;
        assert!((hx * adj * 1.5 - 50.0).abs() < 1.0, "hx = -right = 50");
        assert_eq!(read(&mut m, AK_ADDR, 0x02, 1), Some(vec![0x00]), "ST2 read");
    }
}
