//! The MS5837 model against its datasheet: the worked example, the CRC,
//! the command set and conversion timing, through the bus as a driver
//! meets it.

use super::conversion::*;
use super::*;

#[test]
fn the_datasheets_worked_example() {
    // MS5837-30BA: C1..C6 = 34982 36352 20328 22354 26646 26146,
    // D1 = 4958179, D2 = 6815414: dT = -5962, TEMP = 1981 (19.81 degC),
    // P = 39998 (3999.8 mbar).
    let co = Coefficients::factory(Variant::Ba30);
    let r = compensate(Variant::Ba30, &co, 4_958_179, 6_815_414);
    assert_eq!(r.d_t, -5962);
    assert_eq!(r.temp1, 1981);
    assert_eq!(r.off1, 2_381_323_464);
    assert_eq!(r.sens1, 1_145_816_755);
    assert_eq!(r.p1, 39998);
    // Below 20 degC the second order applies: a little warmer, less pressure.
    assert!(r.temp2 <= r.temp1 && r.p2 <= r.p1, "{r:?}");
}

#[test]
fn the_prom_carries_its_crc_and_a_flipped_bit_is_caught() {
    for v in [Variant::Ba30, Variant::Ba02] {
        let p = Coefficients::factory(v).prom();
        assert!(check_prom(&p));
        assert_eq!(Variant::from_version((p[0] >> 5) & 0x7F), Some(v));
        for w in 0..7 {
            for bit in 0..16 {
                if w == 0 && bit >= 12 {
                    continue;
                }
                let mut bad = p;
                bad[w] ^= 1 << bit;
                assert!(!check_prom(&bad), "word {w} bit {bit}");
            }
        }
    }
}

#[test]
fn raw_values_read_back_as_the_water_for_each_part() {
    for (v, pa, t) in [
        (Variant::Ba30, 101_325.0 + 9_806.65 * 4.0, 14.2),
        (Variant::Ba30, 2_500_000.0, 2.0),
        (Variant::Ba30, 101_325.0, 25.0),
        (Variant::Ba02, 101_325.0 + 9_806.65 * 1.5, 17.5),
        (Variant::Ba02, 150_000.0, 24.0),
    ] {
        let co = Coefficients::factory(v);
        let (d1, d2) = raw_for(v, &co, pa, t, 5);
        let (p, temp) = read(v, &co, d1, d2);
        assert!((p - pa).abs() <= v.pa_per_unit(), "{v:?} {p} vs {pa}");
        assert!((temp - t).abs() <= 0.01 + 1e-9, "{v:?} {temp} vs {t}");
    }
}

/// A driver's transfer: a command byte, then (for reads) `n` bytes.
fn transfer(chip: &mut Ms5837, cmd: u8, n: usize) -> Option<Vec<u8>> {
    let w = ADDR << 1;
    chip.bus(cond::START, w, 0)?;
    chip.bus(cond::WRITE, w, cmd)?;
    chip.bus(cond::STOP, w, 0);
    if n == 0 {
        return Some(Vec::new());
    }
    let r = w | 1;
    chip.bus(cond::START, r, 0)?;
    let out = (0..n)
        .map(|_| chip.bus(cond::READ, r, 0).map_or(0xFF, |(_, _, b)| b))
        .collect();
    chip.bus(cond::STOP, r, 0);
    Some(out)
}

fn adc(chip: &mut Ms5837) -> u32 {
    let b = transfer(chip, CMD_ADC_READ, 3).unwrap();
    (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32
}

#[test]
fn a_driver_that_follows_the_datasheet_reads_the_water() {
    let mut chip = Ms5837::new(Variant::Ba30);
    chip.set_water(101_325.0 + 9_806.65 * 2.0, 13.0);
    transfer(&mut chip, CMD_RESET, 0).unwrap();
    // Away while the PROM reloads.
    assert!(transfer(&mut chip, CMD_PROM_READ, 2).is_none());
    chip.advance_to_us(RESET_US);
    let mut prom = [0u16; 7];
    for (w, word) in prom.iter_mut().enumerate() {
        let b = transfer(&mut chip, CMD_PROM_READ + 2 * w as u8, 2).unwrap();
        *word = (b[0] as u16) << 8 | b[1] as u16;
    }
    assert!(check_prom(&prom));
    let co = Coefficients::from_prom(&prom);
    // D1 at OSR 8192: 0 before the conversion time, the value after.
    let mut t = RESET_US;
    transfer(&mut chip, CMD_CONVERT_D1 + 10, 0).unwrap();
    chip.advance_to_us(t + CONVERSION_US[5] - 100);
    assert_eq!(adc(&mut chip), 0, "read during the conversion");
    t += CONVERSION_US[5];
    transfer(&mut chip, CMD_CONVERT_D1 + 10, 0).unwrap();
    t += CONVERSION_US[5];
    chip.advance_to_us(t);
    let d1 = adc(&mut chip);
    assert_eq!(adc(&mut chip), 0, "a repeated read gives 0");
    transfer(&mut chip, CMD_CONVERT_D2 + 10, 0).unwrap();
    t += CONVERSION_US[5];
    chip.advance_to_us(t);
    let d2 = adc(&mut chip);
    let (pa, temp) = read(Variant::Ba30, &co, d1, d2);
    assert!((pa - (101_325.0 + 9_806.65 * 2.0)).abs() <= 10.0, "{pa}");
    assert!((temp - 13.0).abs() <= 0.011, "{temp}");
    // A coarser OSR is quicker and coarser.
    transfer(&mut chip, CMD_CONVERT_D1, 0).unwrap();
    chip.advance_to_us(t + CONVERSION_US[0]);
    assert_eq!(adc(&mut chip) & 0x1F, 0);
}

#[test]
fn an_absent_chip_never_acknowledges_and_a_corrupt_prom_fails_its_crc() {
    let mut chip = Ms5837::new(Variant::Ba02);
    chip.absent = true;
    assert!(transfer(&mut chip, CMD_RESET, 0).is_none());
    let mut chip = Ms5837::new(Variant::Ba02);
    chip.corrupt_prom();
    assert!(!check_prom(&chip.prom()));
}
