//! The board's I2C bus as the emulated ATmega2560's TWI master meets it
//! (pure, synchronous): every chip on it hears every condition and the one
//! addressed answers, as open-drain lines do. On it: the MPU-9250 (with the
//! AK8963 behind its bypass) at 0x68 and the Bar30/Bar02 depth sensor
//! (MS5837) at 0x76, each optional (unplugged).
//!
//! In: simavr's TWI conditions with the emulated time, and the lines as the
//! firmware drives them as pins. Out: the answer of the chip addressed, and
//! whether a chip holds the bus (the MPU's stuck SDA holds it for all).

use super::mpu9250::Mpu9250;
use super::ms5837::Ms5837;

/// The chips on the bus.
#[derive(Debug, Clone, Default)]
pub struct I2cBus {
    pub mpu: Option<Mpu9250>,
    pub depth: Option<Ms5837>,
}

impl I2cBus {
    /// Takes one bus condition at `now_us`; returns the answer (condition,
    /// address byte, data), or None where nothing answers (a NACK).
    pub fn bus(&mut self, msg: u8, addr_byte: u8, data: u8, now_us: u64) -> Option<(u8, u8, u8)> {
        if let Some(d) = self.depth.as_mut() {
            d.advance_to_us(now_us);
        }
        let mpu = self.mpu.as_mut().and_then(|m| m.bus(msg, addr_byte, data));
        let depth = self
            .depth
            .as_mut()
            .and_then(|d| d.bus(msg, addr_byte, data));
        mpu.or(depth)
    }

    /// Whether a chip keeps the bus from completing anything.
    pub fn holds_bus(&self) -> bool {
        self.mpu.as_ref().is_some_and(|m| m.holds_bus())
    }

    /// Whether a chip pulls SDA low now.
    pub fn holds_sda(&self) -> bool {
        self.mpu.as_ref().is_some_and(|m| m.holds_sda())
    }

    /// The firmware drives SCL and SDA as pins (the TWI off).
    pub fn lines(&mut self, scl: bool, sda: bool) {
        if let Some(m) = self.mpu.as_mut() {
            m.lines(scl, sda);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::mpu9250::cond;
    use super::super::ms5837::{conversion::Variant, ADDR, CMD_PROM_READ};
    use super::*;

    /// A read of `n` bytes after writing `cmd` to 7-bit address `addr`.
    fn transfer(bus: &mut I2cBus, addr: u8, cmd: u8, n: usize, t_us: u64) -> Option<Vec<u8>> {
        bus.bus(cond::START, addr << 1, 0, t_us)?;
        bus.bus(cond::WRITE, addr << 1, cmd, t_us)?;
        bus.bus(cond::START, (addr << 1) | 1, 0, t_us)?;
        let out = (0..n)
            .map(|_| {
                bus.bus(cond::READ, (addr << 1) | 1, 0, t_us)
                    .map_or(0xFF, |a| a.2)
            })
            .collect();
        bus.bus(cond::STOP, 0, 0, t_us);
        Some(out)
    }

    #[test]
    fn each_chip_answers_at_its_own_address_only() {
        let mut mpu = Mpu9250::new();
        mpu.skip_startup_ms(1_000);
        let mut bus = I2cBus {
            mpu: Some(mpu),
            depth: Some(Ms5837::new(Variant::Ba30)),
        };
        let prom = bus.depth.as_ref().unwrap().prom();
        let got = transfer(&mut bus, ADDR, CMD_PROM_READ + 2, 2, 10_000).unwrap();
        assert_eq!(u16::from_be_bytes([got[0], got[1]]), prom[1]);
        // WHO_AM_I of the MPU-9250, with the depth sensor beside it.
        assert_eq!(transfer(&mut bus, 0x68, 0x75, 1, 10_000), Some(vec![0x71]));
        // Nothing at 0x77; the depth sensor unplugged no longer answers.
        assert_eq!(transfer(&mut bus, 0x77, 0, 1, 10_000), None);
        bus.depth = None;
        assert_eq!(transfer(&mut bus, ADDR, CMD_PROM_READ, 2, 10_000), None);
    }
}
