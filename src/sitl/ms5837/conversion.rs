//! The MS5837's arithmetic (pure): its PROM's CRC-4, the datasheet's
//! first- and second-order temperature compensation for each part, in the
//! datasheet's integer steps, and its inverse (the raw D1/D2 a given
//! pressure and temperature produce), which the chip model answers with.
//!
//! MS5837-30BA: pressure in 0.1 mbar, 0 to 30 bar; MS5837-02BA: 0.01 mbar,
//! 0.3 to 2 bar (so at most 10 m of water). Temperature in 0.01 degC.

/// Which part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// The Bar30 (30 bar).
    Ba30,
    /// The Bar02 (2 bar).
    Ba02,
}

impl Variant {
    /// The version field of PROM word 0 (bits 11..5), as Blue Robotics'
    /// library tells the parts apart.
    pub fn version(self) -> u16 {
        match self {
            Variant::Ba30 => 0x1A,
            Variant::Ba02 => 0x15,
        }
    }

    /// The part a PROM's version names.
    pub fn from_version(v: u16) -> Option<Variant> {
        match v {
            0x1A => Some(Variant::Ba30),
            0x00 | 0x15 => Some(Variant::Ba02),
            _ => None,
        }
    }

    /// Pascals per unit of the compensated pressure.
    pub fn pa_per_unit(self) -> f64 {
        match self {
            Variant::Ba30 => 10.0,
            Variant::Ba02 => 1.0,
        }
    }
}

/// The calibration coefficients C1-C6 and PROM word 0's version.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Coefficients {
    pub version: u16,
    /// C1..C6 at indices 1..=6 (index 0 unused, as the datasheet numbers them).
    pub c: [u16; 7],
}

impl Coefficients {
    /// The emulated parts' factory values: for the 30BA the datasheet's
    /// example, for the 02BA typical values of the family.
    pub fn factory(v: Variant) -> Coefficients {
        let c = match v {
            Variant::Ba30 => [0, 34982, 36352, 20328, 22354, 26646, 26146],
            Variant::Ba02 => [0, 46372, 43981, 29059, 27842, 31553, 28165],
        };
        Coefficients {
            version: v.version(),
            c,
        }
    }

    /// The seven PROM words, word 0 with the CRC-4 of all of them.
    pub fn prom(&self) -> [u16; 7] {
        let mut p = [0u16; 7];
        p[0] = (self.version & 0x7F) << 5;
        p[1..].copy_from_slice(&self.c[1..]);
        p[0] |= (crc4(&p) as u16) << 12;
        p
    }

    /// From PROM words as read (the CRC not checked here: [`check_prom`]).
    pub fn from_prom(p: &[u16; 7]) -> Coefficients {
        let mut c = [0u16; 7];
        c[1..].copy_from_slice(&p[1..]);
        Coefficients {
            version: (p[0] >> 5) & 0x7F,
            c,
        }
    }
}

/// The datasheet's CRC-4 over the PROM (word 0's CRC bits taken as 0, and
/// an eighth word of 0).
pub fn crc4(prom: &[u16; 7]) -> u8 {
    let mut words = [0u16; 8];
    words[..7].copy_from_slice(prom);
    words[0] &= 0x0FFF;
    let mut rem: u16 = 0;
    for cnt in 0..16 {
        let w = words[cnt >> 1];
        rem ^= if cnt % 2 == 1 { w & 0x00FF } else { w >> 8 };
        for _ in 0..8 {
            rem = if rem & 0x8000 != 0 {
                (rem << 1) ^ 0x3000
            } else {
                rem << 1
            };
        }
    }
    ((rem >> 12) & 0x0F) as u8
}

/// Whether a PROM read back is sound: its CRC-4 matches word 0's.
pub fn check_prom(prom: &[u16; 7]) -> bool {
    crc4(prom) as u16 == prom[0] >> 12
}

/// The datasheet's steps, each as it gives them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Compensated {
    pub d_t: i64,
    /// First-order temperature, 0.01 degC.
    pub temp1: i64,
    pub off1: i64,
    pub sens1: i64,
    /// First-order pressure, in the part's unit.
    pub p1: i64,
    /// Second-order temperature and pressure.
    pub temp2: i64,
    pub p2: i64,
}

/// The datasheet's compensation of raw D1 (pressure) and D2 (temperature),
/// its divisions by powers of two as arithmetic shifts (which round toward
/// minus infinity, as the datasheet's figures do: TEMP 1981 in its example).
pub fn compensate(v: Variant, co: &Coefficients, d1: u32, d2: u32) -> Compensated {
    let c = co.c.map(|x| x as i64);
    let (d1, d2) = (d1 as i64, d2 as i64);
    let d_t = d2 - c[5] * (1 << 8);
    let temp = 2000 + ((d_t * c[6]) >> 23);
    let (off, sens) = match v {
        Variant::Ba30 => (
            c[2] * (1 << 16) + ((c[4] * d_t) >> 7),
            c[1] * (1 << 15) + ((c[3] * d_t) >> 8),
        ),
        Variant::Ba02 => (
            c[2] * (1 << 17) + ((c[4] * d_t) >> 6),
            c[1] * (1 << 16) + ((c[3] * d_t) >> 7),
        ),
    };
    let pressure = |sens: i64, off: i64| match v {
        Variant::Ba30 => (((d1 * sens) >> 21) - off) >> 13,
        Variant::Ba02 => (((d1 * sens) >> 21) - off) >> 15,
    };
    let p1 = pressure(sens, off);
    // Second order.
    let dt2 = d_t * d_t;
    let t20 = (temp - 2000) * (temp - 2000);
    let (ti, offi, sensi) = match v {
        Variant::Ba30 if temp < 2000 => {
            let (mut offi, mut sensi) = ((3 * t20) >> 1, (5 * t20) >> 3);
            if temp < -1500 {
                let t15 = (temp + 1500) * (temp + 1500);
                offi += 7 * t15;
                sensi += 4 * t15;
            }
            ((3 * dt2) >> 33, offi, sensi)
        }
        Variant::Ba30 => ((2 * dt2) >> 37, t20 >> 4, 0),
        Variant::Ba02 if temp < 2000 => ((11 * dt2) >> 35, (31 * t20) >> 3, (63 * t20) >> 5),
        Variant::Ba02 => (0, 0, 0),
    };
    Compensated {
        d_t,
        temp1: temp,
        off1: off,
        sens1: sens,
        p1,
        temp2: temp - ti,
        p2: pressure(sens - sensi, off - offi),
    }
}

/// The pressure (Pa) and temperature (degC) a driver that follows the
/// datasheet reads from D1 and D2.
pub fn read(v: Variant, co: &Coefficients, d1: u32, d2: u32) -> (f64, f64) {
    let r = compensate(v, co, d1, d2);
    (r.p2 as f64 * v.pa_per_unit(), r.temp2 as f64 / 100.0)
}

/// The raw D1 and D2 that read back as `pa` and `temp_c` (the nearest the
/// 24-bit ADC gives), at OSR index `osr`: a coarser OSR drops low bits, as
/// the part's resolution falls.
pub fn raw_for(v: Variant, co: &Coefficients, pa: f64, temp_c: f64, osr: usize) -> (u32, u32) {
    const MAX: u32 = (1 << 24) - 1;
    // Both compensated values grow with their raw value: search each.
    let search = |f: &dyn Fn(u32) -> i64, target: i64| -> u32 {
        let (mut lo, mut hi) = (0u32, MAX);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if f(mid) < target {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let t_target = (temp_c * 100.0).round() as i64;
    let d2 = search(&|d2| compensate(v, co, 0, d2).temp2, t_target);
    let p_target = (pa / v.pa_per_unit()).round() as i64;
    let d1 = search(&|d1| compensate(v, co, d1, d2).p2, p_target);
    // OSR 8192 resolves every bit; each halving loses one.
    let drop = 5usize.saturating_sub(osr.min(5)) as u32;
    let keep = |d: u32| (d >> drop) << drop;
    (keep(d1), keep(d2))
}
