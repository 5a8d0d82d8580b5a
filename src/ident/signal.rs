//! Excitation signals for identification experiments (pure): a doublet
//! square wave (+A for half the period, -A for the other half, repeated) or
//! a seeded pseudo-random binary sequence (the sign redrawn every period).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Which signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    Doublet,
    Prbs,
}

impl std::str::FromStr for Signal {
    type Err = String;
    fn from_str(s: &str) -> Result<Signal, String> {
        match s {
            "doublet" => Ok(Signal::Doublet),
            "prbs" => Ok(Signal::Prbs),
            _ => Err(format!("`{s}`: expected doublet or prbs")),
        }
    }
}

/// A signal with its amplitude and timing.
#[derive(Debug, Clone)]
pub struct Excitation {
    pub signal: Signal,
    pub amplitude_pwm: f64,
    /// Doublet: the square wave's period; PRBS: the time between redraws.
    pub period_s: f64,
    pub seed: u64,
    /// PRBS signs, one per period, drawn as needed.
    bits: Vec<f64>,
    rng: ChaCha8Rng,
}

impl Excitation {
    pub fn new(signal: Signal, amplitude_pwm: f64, period_s: f64, seed: u64) -> Excitation {
        Excitation {
            signal,
            amplitude_pwm,
            period_s,
            seed,
            bits: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The input at `t_s` after the start.
    pub fn at(&mut self, t_s: f64) -> f64 {
        if !(t_s >= 0.0 && self.period_s > 0.0) {
            return 0.0;
        }
        let cycles = t_s / self.period_s;
        match self.signal {
            Signal::Doublet => {
                if cycles.fract() < 0.5 {
                    self.amplitude_pwm
                } else {
                    -self.amplitude_pwm
                }
            }
            Signal::Prbs => {
                let k = cycles as usize;
                while self.bits.len() <= k {
                    let b = if self.rng.random::<bool>() { 1.0 } else { -1.0 };
                    self.bits.push(b);
                }
                self.bits[k] * self.amplitude_pwm
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doublet_and_prbs() {
        let mut d = Excitation::new(Signal::Doublet, 50.0, 4.0, 1);
        assert_eq!(
            (d.at(0.0), d.at(1.9), d.at(2.1), d.at(4.1)),
            (50.0, 50.0, -50.0, 50.0)
        );
        let mut p = Excitation::new(Signal::Prbs, 30.0, 1.0, 5);
        let a: Vec<f64> = (0..200).map(|k| p.at(k as f64 * 0.5)).collect();
        assert!(a.iter().all(|v| v.abs() == 30.0));
        // Held for a period, both signs, same again with the same seed.
        assert_eq!(a[0], a[1]);
        assert!(a.contains(&30.0) && a.contains(&-30.0));
        let mut q = Excitation::new(Signal::Prbs, 30.0, 1.0, 5);
        assert_eq!(
            a,
            (0..200).map(|k| q.at(k as f64 * 0.5)).collect::<Vec<_>>()
        );
        assert_eq!(p.at(-1.0), 0.0);
    }
}
