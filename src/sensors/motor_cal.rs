//! The motor-interference calibration, per thruster (pure): each thruster
//! in turn is run through its range (forward to 70 %, back through
//! neutral to 70 % reverse) while the others rest, and the field it adds
//! per amp is fitted by least squares. A rear thruster alone turns the
//! vehicle: the field the earth gives is predicted from the compass at the
//! segment's start turned by the gyro's yaw since, so only what the
//! current adds is left to fit.
//!
//! In: time, the compass corrected for hard and soft iron (no motor
//! compensation), the gyro's yaw rate and each thruster's signed current.
//! Out: the pulse offsets to drive (a fraction of full, per thruster), the
//! progress for COMPASSMOT_STATUS, and each thruster's field per amp
//! (mGauss/A), whose negative is the compensation.

/// Seconds each thruster's run takes.
pub const SEGMENT_S: f64 = 14.0;
/// The largest offset driven, a fraction of full.
pub const MAX_THRUST: f64 = 0.7;

/// The offset (fraction of full) `t_s` into a thruster's run: 2 s at rest
/// (the reference), up to +70 % in 3 s, held 1 s, down to 0 in 2 s, to
/// -70 % in 3 s, held 1 s, back to 0 in 2 s.
pub fn thrust_at(t_s: f64) -> f64 {
    let ramp = |t: f64, t0: f64, t1: f64, a: f64, b: f64| a + (b - a) * ((t - t0) / (t1 - t0));
    let m = MAX_THRUST;
    match t_s {
        t if t < 2.0 => 0.0,
        t if t < 5.0 => ramp(t, 2.0, 5.0, 0.0, m),
        t if t < 6.0 => m,
        t if t < 8.0 => ramp(t, 6.0, 8.0, m, 0.0),
        t if t < 11.0 => ramp(t, 8.0, 11.0, 0.0, -m),
        t if t < 12.0 => -m,
        t if t < SEGMENT_S => ramp(t, 12.0, SEGMENT_S, -m, 0.0),
        _ => 0.0,
    }
}

/// One thruster's sums for the least-squares fit.
#[derive(Debug, Clone, Default)]
struct Sums {
    ri: [f64; 3],
    ii: f64,
}

/// The calibration's state.
#[derive(Debug, Clone)]
pub struct MotorCal {
    start_us: u64,
    /// The field at the reference of the current segment, and the yaw
    /// turned since, rad.
    reference: Option<[f64; 3]>,
    turned_rad: f64,
    last_us: Option<u64>,
    last_rate: f64,
    sums: [Sums; 3],
    /// The latest interference seen (thruster, current A, mGauss).
    pub latest: (usize, f64, f64),
}

impl MotorCal {
    pub fn new(now_us: u64) -> MotorCal {
        MotorCal {
            start_us: now_us,
            reference: None,
            turned_rad: 0.0,
            last_us: None,
            last_rate: 0.0,
            sums: Default::default(),
            latest: (0, 0.0, 0.0),
        }
    }

    fn at(&self, now_us: u64) -> (usize, f64) {
        let t = now_us.saturating_sub(self.start_us) as f64 * 1e-6;
        ((t / SEGMENT_S) as usize, t % SEGMENT_S)
    }

    /// Whether every thruster has had its run.
    pub fn done(&self, now_us: u64) -> bool {
        self.at(now_us).0 >= 3
    }

    /// The offsets to drive now (fractions of full): one thruster at a time.
    pub fn thrust(&self, now_us: u64) -> [f64; 3] {
        let (k, t) = self.at(now_us);
        let mut out = [0.0; 3];
        if k < 3 {
            out[k] = thrust_at(t);
        }
        out
    }

    /// Folds in one sample: `now_us` on the schedule's clock, `sample_us`
    /// the sample's own time (the gyro is integrated over it: a simulation
    /// faster than real time runs the two apart).
    pub fn push(
        &mut self,
        now_us: u64,
        sample_us: u64,
        field: [f64; 3],
        yaw_rate_rad_s: f64,
        currents_a: [f64; 3],
    ) {
        let (k, t) = self.at(now_us);
        if k >= 3 || !field.iter().chain(currents_a.iter()).all(|v| v.is_finite()) {
            return;
        }
        if let Some(l) = self.last_us {
            let dt = sample_us.saturating_sub(l) as f64 * 1e-6;
            self.turned_rad += 0.5 * (yaw_rate_rad_s + self.last_rate) * dt.min(0.5);
        }
        self.last_us = Some(sample_us);
        self.last_rate = yaw_rate_rad_s;
        if t < 1.5 {
            // At rest before the run: the next reference is taken at 1.5 s.
            self.reference = None;
            return;
        }
        let reference = *self.reference.get_or_insert_with(|| {
            self.turned_rad = 0.0;
            field
        });
        // The body turned by `turned`: the earth's field turned the other way.
        let (s, c) = self.turned_rad.sin_cos();
        let pred = [
            c * reference[0] + s * reference[1],
            -s * reference[0] + c * reference[1],
            reference[2],
        ];
        let i = currents_a[k];
        let sums = &mut self.sums[k];
        let mut mag = 0.0;
        for a in 0..3 {
            let r = field[a] - pred[a];
            sums.ri[a] += r * i;
            mag += r * r;
        }
        sums.ii += i * i;
        self.latest = (k, i, mag.sqrt());
    }

    /// Each thruster's field per amp (mGauss/A), once it has run.
    pub fn per_amp(&self) -> [Option<[f64; 3]>; 3] {
        std::array::from_fn(|k| {
            let s = &self.sums[k];
            (s.ii > 1.0).then(|| s.ri.map(|v| v / s.ii))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_run_goes_forward_and_back_one_thruster_at_a_time() {
        assert_eq!(thrust_at(1.0), 0.0);
        assert!((thrust_at(5.5) - 0.7).abs() < 1e-12);
        assert!((thrust_at(11.5) + 0.7).abs() < 1e-12);
        let c = MotorCal::new(0);
        assert_eq!(c.thrust(14_000_000 + 3_500_000)[1], thrust_at(3.5));
        assert_eq!(c.thrust(15_000_000), [0.0; 3]);
        assert!(c.done(42_000_001));
    }

    #[test]
    fn finds_each_thrusters_field_while_the_vehicle_turns() {
        let k = [[8.0, -6.0, 4.0], [5.6, 4.2, 2.8], [10.4, -7.8, 5.2]];
        let mut c = MotorCal::new(0);
        let mut yaw: f64 = 0.3;
        for n in 0..(50 * 42) {
            let now = n * 20_000u64;
            let thrust = c.thrust(now);
            let currents = thrust.map(|f| f * 10.0);
            // The rear thrusters turn the vehicle.
            let rate = 0.2 * (thrust[0] - thrust[1]);
            yaw += rate * 0.02;
            let (s, co) = yaw.sin_cos();
            let mut f = [200.0 * co, -200.0 * s, 400.0];
            for (t, kt) in k.iter().enumerate() {
                for a in 0..3 {
                    f[a] += kt[a] * currents[t];
                }
            }
            c.push(now, now, f, rate, currents);
        }
        for (t, got) in c.per_amp().iter().enumerate() {
            let got = got.expect("each thruster ran");
            for a in 0..3 {
                assert!((got[a] - k[t][a]).abs() < 0.3, "thruster {t}: {got:?}");
            }
        }
    }
}
