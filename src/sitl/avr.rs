//! The emulated ATmega2560 (simavr through `simavr-ffi`): the one place that
//! touches simavr's C interface.
//!
//! In: a firmware ELF, bytes for the link UART's receive line (UART0, 1, 2
//! or 3, chosen at [`Avr::new`]), millivolts for the analog pins, and the
//! I2C bus's chips ([`I2cBus`]) answering the TWI master (a chip holding the
//! bus keeps the TWI from completing anything, and sees the lines PD0/PD1
//! while the firmware drives them as pins).
//! Out: that UART's transmitted bytes stamped with the emulated cycle their stop
//! bit ends at, and the edges of the output pins (the timers' compare
//! outputs), measured as pulse widths. Time is the CPU's cycle counter. A
//! byte's time on the line, both ways, is the one the firmware's baud
//! setting (UBRRn, U2Xn) gives 8N1.

use std::collections::VecDeque;
use std::ffi::{c_void, CString};
use std::path::{Path, PathBuf};
use std::ptr::NonNull;

use simavr_ffi as ffi;

use super::i2c_bus::I2cBus;
use super::mpu9250::Mpu9250;
use super::ms5837::Ms5837;
use super::usart::{find_uart, rx_cycles_per_byte, usart_settings, UsartRegs};

/// Why the emulator could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum AvrError {
    #[error("{path}: {why}")]
    Firmware { path: PathBuf, why: String },
    #[error("simavr: {0}")]
    Sim(String),
    #[error("the firmware stopped (simavr state {0}: crashed or halted)")]
    Halted(i32),
}

/// A pin whose edges are measured: (port letter, bit).
pub type PinId = (char, u8);

/// One complete high pulse seen on a pin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    /// Index of the pin in the list given to [`Avr::new`].
    pub pin: usize,
    /// Cycle of the rising edge.
    pub rise_cycle: u64,
    /// Width, microseconds.
    pub width_us: f64,
}

/// What simavr's callbacks write into; lives in a Box so its address is stable.
struct Shared {
    avr: *mut ffi::avr_t,
    /// Cycles run before the last reset (simavr restarts its counter at a
    /// reset; ours runs on).
    cycle_base: u64,
    /// Bytes the firmware sent, with the cycle their transmission ends.
    tx: VecDeque<(u64, u8)>,
    /// The UART's receive FIFO has room.
    xon: bool,
    /// The link UART's registers (data-space addresses).
    regs: UsartRegs,
    /// simavr's model of that UART (its byte time is corrected: see
    /// [`Avr::run_until`]).
    uart: *mut ffi::avr_uart_t,
    /// Per measured pin: cycle of the last rising edge while high.
    rise: Vec<Option<u64>>,
    /// Per measured pin: the level.
    level: Vec<bool>,
    pulses: VecDeque<Pulse>,
    /// The pins' callback parameters (pin index and a pointer back here).
    pin_params: Vec<(usize, *mut Shared)>,
    twi_in: *mut ffi::avr_irq_t,
    twi_bus: I2cBus,
    /// The TWI's interrupt vector, and whether its flag was just kept from
    /// rising (a device holds the bus: nothing on it completes).
    twi_vector: *mut ffi::avr_int_vector_t,
    twi_blocked: bool,
    /// The I2C lines as the firmware drives them as pins (SCL PD0, SDA PD1).
    i2c_lines: (bool, bool),
    /// Whether the device's hold on SDA shows on the pins now.
    sda_held_shown: bool,
    /// Set while we drive the lines ourselves (their callbacks ignore it).
    driving_lines: bool,
    /// Resets the watchdog made.
    watchdog_resets: u32,
}

/// An emulated ATmega2560 at 16 MHz running one firmware.
pub struct Avr {
    raw: NonNull<ffi::avr_t>,
    shared: *mut Shared,
    uart_in: *mut ffi::avr_irq_t,
    /// Bytes waiting for the receive line, and the cycle the line is free.
    rx: VecDeque<u8>,
    rx_free_cycle: u64,
}

/// How a chip is reset, and the MCUSR flag each sets (ATmega2560
/// datasheet, 12.5.1: PORF bit 0, EXTRF 1, BORF 2, WDRF 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ResetKind {
    PowerOn,
    /// The reset pin: the button, or the USB port's DTR (auto-reset).
    External,
    BrownOut,
    Watchdog,
}

impl ResetKind {
    pub const ALL: [ResetKind; 4] = [
        ResetKind::PowerOn,
        ResetKind::External,
        ResetKind::BrownOut,
        ResetKind::Watchdog,
    ];

    fn mcusr_bit(self) -> u8 {
        match self {
            ResetKind::PowerOn => 1 << 0,
            ResetKind::External => 1 << 1,
            ResetKind::BrownOut => 1 << 2,
            ResetKind::Watchdog => 1 << 3,
        }
    }
}

/// MCUSR's data-space address on the ATmega2560.
const MCUSR: usize = 0x54;
/// The internal SRAM.
const SRAM_START: usize = 0x200;
const SRAM_END: usize = 0x21FF;
/// The flash, and the lowest start of the boot section (BOOTSZ = 4 KW).
const FLASH_BYTES: u32 = 256 * 1024;
const BOOT_SECTION_MIN: u32 = 0x3E000;

/// The CPU clock of an Arduino Mega 2560.
pub const F_CPU_HZ: u64 = 16_000_000;
/// The default line: 115200 baud, 10 bits per byte.
pub const LINE_BYTES_PER_S: u64 = 11_520;

const fn ioctl(a: u8, b: u8, c: u8, d: u8) -> u32 {
    (a as u32) << 24 | (b as u32) << 16 | (c as u32) << 8 | d as u32
}

/// Checks that `path` is an AVR ELF before simavr (which exits the process
/// on some broken files) sees it.
fn check_elf(path: &Path) -> Result<(), AvrError> {
    let err = |why: &str| AvrError::Firmware {
        path: path.to_path_buf(),
        why: why.to_string(),
    };
    let head = std::fs::read(path).map_err(|e| err(&e.to_string()))?;
    if head.len() < 52 || &head[..4] != b"\x7fELF" {
        return Err(err(
            "not an ELF file (build it with scripts/build-firmware.sh)",
        ));
    }
    // e_machine at offset 18, little-endian: 83 is EM_AVR.
    if u16::from_le_bytes([head[18], head[19]]) != 83 {
        return Err(err("an ELF file, but not for the AVR"));
    }
    Ok(())
}

unsafe extern "C" fn on_uart_out(_: *mut ffi::avr_irq_t, value: u32, p: *mut c_void) {
    let s = &mut *(p as *mut Shared);
    let end = s.cycle_base + (*s.avr).cycle + usart_settings(&s.regs, (*s.avr).data).frame_cycles();
    s.tx.push_back((end, value as u8));
}

unsafe extern "C" fn on_xon(_: *mut ffi::avr_irq_t, _: u32, p: *mut c_void) {
    (*(p as *mut Shared)).xon = true;
}

unsafe extern "C" fn on_xoff(_: *mut ffi::avr_irq_t, _: u32, p: *mut c_void) {
    (*(p as *mut Shared)).xon = false;
}

unsafe extern "C" fn on_pin(_: *mut ffi::avr_irq_t, value: u32, p: *mut c_void) {
    let (pin, s) = *(p as *const (usize, *mut Shared));
    let s = &mut *s;
    let now = s.cycle_base + (*s.avr).cycle;
    // The timers raise the level with flags above bit 0 (AVR_IOPORT_OUTPUT).
    let high = value & 1 != 0;
    if high == s.level[pin] {
        return;
    }
    s.level[pin] = high;
    if high {
        s.rise[pin] = Some(now);
    } else if let Some(r) = s.rise[pin].take() {
        s.pulses.push_back(Pulse {
            pin,
            rise_cycle: r,
            width_us: (now - r) as f64 * 1e6 / F_CPU_HZ as f64,
        });
        // Bounded: a consumer that stops reading loses the oldest.
        if s.pulses.len() > 4096 {
            s.pulses.pop_front();
        }
    }
}

/// TWCR's data-space address, and its TWINT and TWEN bits.
const TWCR: usize = 0xBC;
const TWINT: u8 = 0x80;
const TWEN: u8 = 0x04;
/// The TWI's vector number on the ATmega2560.
const TWI_VECTOR: u8 = 39;

/// The TWI's next state is due: while the device holds the bus it never
/// comes (SDA low: no START, no byte completes), so its flag is kept from
/// rising by marking the vector pending for simavr's raise (undone after).
unsafe extern "C" fn on_twi_status(_: *mut ffi::avr_irq_t, _: u32, p: *mut c_void) {
    let s = &mut *(p as *mut Shared);
    if s.twi_bus.holds_bus() && !s.twi_vector.is_null() {
        (*s.twi_vector).set_pending(1);
        s.twi_blocked = true;
    }
}

/// PD0 (SCL) or PD1 (SDA) changed; while the TWI is off the firmware is
/// driving the bus as pins (a bus recovery): the device sees the levels.
unsafe extern "C" fn on_i2c_line(irq: *mut ffi::avr_irq_t, value: u32, p: *mut c_void) {
    let s = &mut *(p as *mut Shared);
    if s.driving_lines {
        return;
    }
    let high = value & 1 != 0;
    if (*irq).irq == 0 {
        s.i2c_lines.0 = high;
    } else {
        s.i2c_lines.1 = high;
    }
    let twi_on = *(*s.avr).data.add(TWCR) & TWEN != 0;
    if !twi_on {
        s.twi_bus.lines(s.i2c_lines.0, s.i2c_lines.1);
    }
}

unsafe extern "C" fn on_twi(_: *mut ffi::avr_irq_t, value: u32, p: *mut c_void) {
    let s = &mut *(p as *mut Shared);
    let [_, msg, addr, data] = value.to_le_bytes();
    let now_us = (s.cycle_base + (*s.avr).cycle) / (F_CPU_HZ / 1_000_000);
    if let Some((m, a, d)) = s.twi_bus.bus(msg, addr, data, now_us) {
        ffi::avr_raise_irq(s.twi_in, u32::from_le_bytes([0, m, a, d]));
    }
}

impl Avr {
    /// Loads `elf` into a new ATmega2560; measures the pins `pins`; puts
    /// the chips of `twi_bus` on the I2C bus; the link is UART `uart`
    /// ('0'..'3').
    pub fn new(elf: &Path, pins: &[PinId], twi_bus: I2cBus, uart: char) -> Result<Avr, AvrError> {
        check_elf(elf)?;
        let regs = UsartRegs::of(uart)
            .ok_or_else(|| AvrError::Sim(format!("no UART '{uart}' (the ATmega2560 has 0..3)")))?;
        let path =
            CString::new(elf.as_os_str().as_encoded_bytes()).map_err(|_| AvrError::Firmware {
                path: elf.to_path_buf(),
                why: "a NUL in the path".into(),
            })?;
        let mcu = CString::new("atmega2560").unwrap_or_default();
        // SAFETY: simavr's documented start-up sequence (run_avr.c): make the
        // core, init it, read and load the firmware; every pointer checked.
        unsafe {
            let mut fw: ffi::elf_firmware_t = std::mem::zeroed();
            if ffi::elf_read_firmware(path.as_ptr(), &mut fw) != 0 {
                return Err(AvrError::Firmware {
                    path: elf.to_path_buf(),
                    why: "simavr could not read it".into(),
                });
            }
            let raw = NonNull::new(ffi::avr_make_mcu_by_name(mcu.as_ptr()))
                .ok_or_else(|| AvrError::Sim("no atmega2560 core".into()))?;
            if ffi::avr_init(raw.as_ptr()) != 0 {
                return Err(AvrError::Sim("avr_init failed".into()));
            }
            let a = raw.as_ptr();
            (*a).frequency = F_CPU_HZ as u32;
            (*a).vcc = 5000;
            (*a).avcc = 5000;
            (*a).aref = 5000;
            ffi::avr_load_firmware(a, &mut fw);
            (*a).frequency = F_CPU_HZ as u32;

            let shared = Box::into_raw(Box::new(Shared {
                avr: a,
                cycle_base: 0,
                tx: VecDeque::new(),
                xon: true,
                regs,
                uart: std::ptr::null_mut(),
                rise: vec![None; pins.len()],
                level: vec![false; pins.len()],
                pulses: VecDeque::new(),
                pin_params: Vec::new(),
                twi_in: std::ptr::null_mut(),
                twi_bus,
                twi_vector: std::ptr::null_mut(),
                twi_blocked: false,
                i2c_lines: (true, true),
                sda_held_shown: false,
                driving_lines: false,
                watchdog_resets: 0,
            }));
            let s = &mut *shared;
            // Every UART off simavr's stdout (the link's bytes come to us),
            // and none sleeps (in real time) whenever the firmware polls it
            // idle, as the bootloader polls UART0 all through its wait
            // whichever UART the link is on.
            let u = uart as u8;
            for n in b'0'..=b'3' {
                let mut flags: u32 = 0;
                ffi::avr_ioctl(
                    a,
                    ioctl(b'u', b'a', b'g', n),
                    &mut flags as *mut u32 as *mut c_void,
                );
                flags &= !(ffi::AVR_UART_FLAG_STDIO | ffi::AVR_UART_FLAG_POLL_SLEEP);
                ffi::avr_ioctl(
                    a,
                    ioctl(b'u', b'a', b's', n),
                    &mut flags as *mut u32 as *mut c_void,
                );
            }
            let uart = ioctl(b'u', b'a', b'r', u);
            let irq = |ctl: u32, n: u32| {
                let p = ffi::avr_io_getirq(a, ctl, n as i32);
                if p.is_null() {
                    Err(AvrError::Sim(format!("no IRQ {ctl:#x}/{n}")))
                } else {
                    Ok(p)
                }
            };
            let sp = shared as *mut c_void;
            ffi::avr_irq_register_notify(irq(uart, ffi::UART_IRQ_OUTPUT)?, Some(on_uart_out), sp);
            ffi::avr_irq_register_notify(irq(uart, ffi::UART_IRQ_OUT_XON)?, Some(on_xon), sp);
            ffi::avr_irq_register_notify(irq(uart, ffi::UART_IRQ_OUT_XOFF)?, Some(on_xoff), sp);
            let uart_in = irq(uart, ffi::UART_IRQ_INPUT)?;
            s.uart = find_uart(a, u)
                .ok_or_else(|| AvrError::Sim(format!("no UART '{uart}' in simavr's core")))?;
            let twi = ioctl(b't', b'w', b'i', 0);
            s.twi_in = irq(twi, ffi::TWI_IRQ_INPUT)?;
            ffi::avr_irq_register_notify(irq(twi, ffi::TWI_IRQ_OUTPUT)?, Some(on_twi), sp);
            ffi::avr_irq_register_notify(irq(twi, ffi::TWI_IRQ_STATUS)?, Some(on_twi_status), sp);
            let table = &(*a).interrupts;
            s.twi_vector = table.vector[..table.vector_count as usize]
                .iter()
                .copied()
                .find(|v| !v.is_null() && (**v).vector == TWI_VECTOR)
                .unwrap_or(std::ptr::null_mut());
            for bit in [0, 1] {
                let p = irq(ioctl(b'i', b'o', b'g', b'D'), bit)?;
                ffi::avr_irq_register_notify(p, Some(on_i2c_line), sp);
            }
            s.pin_params = (0..pins.len()).map(|i| (i, shared)).collect();
            for (i, (port, bit)) in pins.iter().enumerate() {
                let p = irq(ioctl(b'i', b'o', b'g', *port as u8), *bit as u32)?;
                let param = &mut s.pin_params[i] as *mut (usize, *mut Shared) as *mut c_void;
                ffi::avr_irq_register_notify(p, Some(on_pin), param);
            }
            Ok(Avr {
                raw,
                shared,
                uart_in,
                rx: VecDeque::new(),
                rx_free_cycle: 0,
            })
        }
    }

    /// The CPU's cycle counter since the emulator started (it runs on
    /// through resets).
    pub fn cycle(&self) -> u64 {
        // SAFETY: raw is the live core and shared its state; only this
        // thread touches them, outside simavr's calls.
        unsafe { (*self.shared).cycle_base + (*self.raw.as_ptr()).cycle }
    }

    /// Puts a bootloader image (Intel HEX, such as Debian's
    /// `stk500boot_v2_mega2560.hex`) into flash beside the application and
    /// starts the chip there, as a Mega's fuses (BOOTRST) do: every reset
    /// runs the bootloader first.
    pub fn load_bootloader(&mut self, hex: &Path) -> Result<u32, AvrError> {
        let err = |why: String| AvrError::Firmware {
            path: hex.to_path_buf(),
            why,
        };
        let text = std::fs::read_to_string(hex).map_err(|e| err(e.to_string()))?;
        let chunks = super::ihex::parse(&text).map_err(|e| err(e.to_string()))?;
        let start = chunks
            .iter()
            .map(|c| c.address)
            .min()
            .ok_or_else(|| err("an empty image".into()))?;
        if !(BOOT_SECTION_MIN..FLASH_BYTES).contains(&start) {
            return Err(err(format!(
                "starts at {start:#x}, not in the boot section ({BOOT_SECTION_MIN:#x}..{FLASH_BYTES:#x})"
            )));
        }
        let a = self.raw.as_ptr();
        for c in &chunks {
            if c.address as usize + c.bytes.len() > FLASH_BYTES as usize {
                return Err(err(format!("{:#x}: past the end of flash", c.address)));
            }
            let mut bytes = c.bytes.clone();
            // SAFETY: the live core; simavr copies the bytes into its flash
            // (checked above to fit).
            unsafe { ffi::avr_loadcode(a, bytes.as_mut_ptr(), bytes.len() as u32, c.address) };
        }
        // SAFETY: as above; the fields are plain data of the core.
        unsafe {
            (*a).reset_pc = start;
            (*a).pc = start;
        }
        Ok(start)
    }

    /// Overwrites flash at the byte address `addr` with `bytes` (fault
    /// injection: a test makes the firmware hang by putting `rjmp .-2`
    /// where a function starts); returns what was there.
    pub fn patch_flash(&mut self, addr: u32, bytes: &[u8]) -> Result<Vec<u8>, AvrError> {
        if addr as usize + bytes.len() > FLASH_BYTES as usize {
            return Err(AvrError::Sim(format!("{addr:#x}: past the end of flash")));
        }
        // SAFETY: the live core's flash (FLASH_BYTES long, checked above),
        // outside simavr's run.
        unsafe {
            let flash = (*self.raw.as_ptr()).flash.add(addr as usize);
            let old = std::slice::from_raw_parts(flash, bytes.len()).to_vec();
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), flash, bytes.len());
            Ok(old)
        }
    }

    /// The board's supply (Vcc and AVcc), millivolts: what the ADC's AVcc
    /// reference and the band-gap reading against it see.
    pub fn set_vcc_mv(&mut self, mv: u32) {
        // SAFETY: plain fields of the live core, outside simavr's run.
        unsafe {
            let a = self.raw.as_ptr();
            (*a).vcc = mv;
            (*a).avcc = mv;
        }
    }

    /// Resets the chip as `kind` does: the reset flag set in MCUSR (where
    /// flags add up until software clears them), the I/O registers cleared,
    /// execution from the reset vector (the bootloader, if one is loaded).
    /// A power-on also loses the SRAM's content: it comes up as a pattern
    /// from `seed`, as a real chip's is undefined.
    pub fn reset(&mut self, kind: ResetKind, seed: u64) {
        let a = self.raw.as_ptr();
        // SAFETY: the live core, outside simavr's run; `data` spans the
        // data space (RAMEND + 1 bytes).
        unsafe {
            let data = (*a).data;
            if kind == ResetKind::PowerOn {
                *data.add(MCUSR) = 0;
                let mut x = seed | 1;
                for i in SRAM_START..=SRAM_END {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    *data.add(i) = x as u8;
                }
            }
            // simavr keeps MCUSR's flags through its reset (and a watchdog
            // reset's flag leaves the watchdog on at 16 ms, as the chip does).
            *data.add(MCUSR) |= kind.mcusr_bit();
            (*self.shared).cycle_base += (*a).cycle;
            ffi::avr_reset(a);
        }
        self.rx_free_cycle = self.cycle();
    }

    /// Emulated time since reset, microseconds.
    pub fn time_us(&self) -> u64 {
        self.cycle() / (F_CPU_HZ / 1_000_000)
    }

    /// Sets an analog input (ADC channel 0..15), millivolts.
    pub fn set_analog_mv(&mut self, channel: u32, mv: u32) {
        // SAFETY: the ADC IRQs of the live core; simavr copies the value.
        unsafe {
            let p = ffi::avr_io_getirq(
                self.raw.as_ptr(),
                ioctl(b'a', b'd', b'c', b'0'),
                (ffi::ADC_IRQ_ADC0 + channel) as i32,
            );
            if !p.is_null() {
                ffi::avr_raise_irq(p, mv);
            }
        }
    }

    /// Queues bytes for the receive line; they arrive at the firmware's baud
    /// rate, 8N1 (the topside set as the board is).
    pub fn send(&mut self, bytes: &[u8]) {
        self.rx.extend(bytes);
    }

    /// Bytes waiting for the receive line.
    pub fn rx_pending(&self) -> usize {
        self.rx.len()
    }

    /// Runs until the cycle counter reaches `cycle`.
    pub fn run_until(&mut self, cycle: u64) -> Result<(), AvrError> {
        let a = self.raw.as_ptr();
        // SAFETY: single-threaded use of the live core; the callbacks'
        // state is only touched through `shared` inside simavr's calls.
        unsafe {
            // simavr advances (*a).cycle inside avr_run; a watchdog reset
            // inside it restarts that count, which the base takes up.
            let now = |s: *mut Shared| (*s).cycle_base + (*a).cycle;
            // simavr counts a parity bit in every frame (avr_uart.c,
            // avr_uart_baud_write: "1 /* parity */" whatever UPMn says), so
            // its 8N1 byte took 11 bits, 10 % too long: the byte time the
            // datasheet gives instead. Checked once a call (the model steps
            // every millisecond), not per instruction: a baud change is
            // taken up within a millisecond.
            let u = (*self.shared).uart;
            let want = usart_settings(&(*self.shared).regs, (*a).data).frame_cycles();
            if (*u).cycles_per_byte != want {
                (*u).cycles_per_byte = want;
            }
            while now(self.shared) < cycle {
                let t = now(self.shared);
                if !self.rx.is_empty() && t >= self.rx_free_cycle && (*self.shared).xon {
                    if let Some(b) = self.rx.pop_front() {
                        ffi::avr_raise_irq(self.uart_in, b as u32);
                        let per_byte = rx_cycles_per_byte(&(*self.shared).regs, (*a).data);
                        self.rx_free_cycle = t + per_byte;
                    }
                }
                let before = (*a).cycle;
                let state = ffi::avr_run(a);
                if state == ffi::cpu_Done as i32 || state == ffi::cpu_Crashed as i32 {
                    return Err(AvrError::Halted(state));
                }
                let sh = self.shared;
                if (*sh).twi_blocked {
                    (*(*sh).twi_vector).set_pending(0);
                    *(*a).data.add(TWCR) &= !TWINT;
                    (*sh).twi_blocked = false;
                }
                let held = (*sh).twi_bus.holds_sda();
                if held != (*sh).sda_held_shown {
                    self.show_sda_hold();
                }
                if (*a).cycle < before {
                    // The watchdog reset the chip (simavr's counter restarted).
                    (*self.shared).cycle_base += before;
                    (*self.shared).watchdog_resets += 1;
                }
            }
        }
        Ok(())
    }

    /// Shows the device's hold on SDA on PD1 (read low as a pin), the
    /// bus's pull-ups otherwise.
    unsafe fn show_sda_hold(&mut self) {
        let a = self.raw.as_ptr();
        let s = &mut *self.shared;
        let held = s.twi_bus.holds_sda();
        s.sda_held_shown = held;
        let mut ext: ffi::avr_ioport_external_t = std::mem::zeroed();
        ext.set_name(b'D' as _);
        ext.set_mask(0x03);
        ext.set_value(if held { 0x01 } else { 0x03 });
        let ctl = ioctl(b'i', b'o', b'p', b'D');
        ffi::avr_ioctl(a, ctl, &mut ext as *mut _ as *mut c_void);
        let sda = ffi::avr_io_getirq(a, ioctl(b'i', b'o', b'g', b'D'), 1);
        if !sda.is_null() {
            s.driving_lines = true;
            ffi::avr_raise_irq(sda, u32::from(!held));
            s.driving_lines = false;
        }
    }

    /// Bytes the firmware has sent whose stop bit has ended by now.
    pub fn take_tx(&mut self) -> Vec<(u64, u8)> {
        let now = self.cycle();
        // SAFETY: not inside simavr's run, so no callback holds `shared`.
        let s = unsafe { &mut *self.shared };
        let n = s.tx.iter().take_while(|(c, _)| *c <= now).count();
        s.tx.drain(..n).collect()
    }

    /// Pulses completed since the last call.
    pub fn take_pulses(&mut self) -> Vec<Pulse> {
        // SAFETY: as in take_tx.
        unsafe { (*self.shared).pulses.drain(..).collect() }
    }

    /// The measured pins' levels, in the order given to [`Avr::new`].
    pub fn pin_levels(&self) -> &[bool] {
        // SAFETY: as in take_tx; the slice lives no longer than `&self`,
        // and simavr's callbacks only run inside `&mut self` calls.
        unsafe { &(*self.shared).level }
    }

    /// MCUSR, the reset flags as software reads them now.
    pub fn mcusr(&self) -> u8 {
        // SAFETY: the live core's data space, outside simavr's run.
        unsafe { *(*self.raw.as_ptr()).data.add(MCUSR) }
    }

    /// The program counter (a byte address).
    pub fn pc(&self) -> u32 {
        // SAFETY: a plain field of the live core.
        unsafe { (*self.raw.as_ptr()).pc }
    }

    /// Resets the watchdog has made since the start.
    pub fn watchdog_resets(&self) -> u32 {
        // SAFETY: as in take_tx.
        unsafe { (*self.shared).watchdog_resets }
    }

    /// The IMU on the I2C bus.
    pub fn mpu(&mut self) -> Option<&mut Mpu9250> {
        // SAFETY: as in take_tx.
        unsafe { (*self.shared).twi_bus.mpu.as_mut() }
    }

    /// The depth sensor on the I2C bus (set it to None to unplug it).
    pub fn depth_sensor(&mut self) -> &mut Option<Ms5837> {
        // SAFETY: as in take_tx.
        unsafe { &mut (*self.shared).twi_bus.depth }
    }
}

// SAFETY: an Avr owns its simavr core and the callbacks' state outright
// (nothing else holds those pointers), so it may move to another thread; it
// is not Sync, so only one thread uses it at a time.
unsafe impl Send for Avr {}

impl Drop for Avr {
    fn drop(&mut self) {
        extern "C" {
            fn free(p: *mut c_void);
        }
        // SAFETY: the core was made by avr_make_mcu_by_name (malloc); after
        // avr_terminate no callback runs, so `shared` can go.
        unsafe {
            ffi::avr_terminate(self.raw.as_ptr());
            free(self.raw.as_ptr() as *mut c_void);
            drop(Box::from_raw(self.shared));
        }
    }
}
