//! Gain and phase margins of a loop from its frequency response, by a
//! logarithmic sweep refined with bisection at each crossing: of a
//! continuous loop gain `L(s)` ([`margins`]), and of the loop as the
//! vehicle runs it ([`sampled_margins`]): the discrete PI on the plant seen
//! through the board's sampler and the thrusters' zero-order hold.

use nalgebra::{Complex, DMatrix};

use crate::model::lti::{DiscretePlant, PlantError, StateSpace, TransferFunction};
use crate::model::poly;

/// Stability margins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Gain margin, dB (`None`: infinite, the phase never crosses -180 deg).
    pub gain_margin_db: Option<f64>,
    /// Frequency of the phase crossover, rad/s.
    pub phase_crossover_rad_s: Option<f64>,
    /// Phase margin, degrees (`None`: |L| never crosses 1).
    pub phase_margin_deg: Option<f64>,
    /// Frequency of the gain crossover, rad/s.
    pub gain_crossover_rad_s: Option<f64>,
}

fn response(l: &TransferFunction, w: f64) -> Complex<f64> {
    let s = Complex::new(0.0, w);
    poly::eval(&l.num, s) / poly::eval(&l.den, s)
}

/// Phase in degrees, unwrapped along the sweep by the caller.
fn phase_deg(c: Complex<f64>) -> f64 {
    c.im.atan2(c.re).to_degrees()
}

fn bisect(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    let flo = f(lo);
    for _ in 0..100 {
        let mid = (lo * hi).sqrt();
        if (f(mid) > 0.0) == (flo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo * hi).sqrt()
}

/// Margins of `l` over 1e-4 .. 1e4 rad/s (the smallest of each kind).
pub fn margins(l: &TransferFunction) -> Margins {
    margins_of(|w| response(l, w), 1e4, Some(low_frequency_phase_deg(l)))
}

/// The phase `l` starts from as the frequency goes to zero: -90 deg per
/// integrator (poles at the origin less zeros there), -180 more for a
/// negative gain. The sweep's phase is unwrapped from this branch, so a
/// loop with two integrators starts at -180 deg, not +180.
fn low_frequency_phase_deg(l: &TransferFunction) -> f64 {
    let trailing = |p: &[f64]| p.iter().rev().take_while(|c| **c == 0.0).count();
    let (zn, zd) = (trailing(&l.num), trailing(&l.den));
    let lowest = |p: &[f64], z: usize| p.len().checked_sub(z + 1).map_or(1.0, |i| p[i]);
    let sign = lowest(&l.num, zn) / lowest(&l.den, zd);
    -90.0 * (zd as f64 - zn as f64) + if sign < 0.0 { -180.0 } else { 0.0 }
}

/// Margins of `l` seen through a pure delay of `delay_s` (the phase lag
/// `w delay_s` exactly, no Pade approximation), up to the Nyquist frequency
/// of a loop sampled every `dt_s`: how a sampled loop of any controller is
/// judged where only its continuous loop gain is known (the depth loop's
/// cascade: the hold's half period plus the periods of transport).
pub fn delayed_margins(l: &TransferFunction, delay_s: f64, dt_s: f64) -> Margins {
    let resp = |w: f64| response(l, w) * Complex::from_polar(1.0, -w * delay_s);
    margins_of(
        resp,
        std::f64::consts::PI / dt_s * (1.0 - 1e-6),
        Some(low_frequency_phase_deg(l)),
    )
}

/// Margins of the sampled loop: the PI stepped every `dt_s` as
/// [`crate::control::Pi`] steps it (the integral takes the current error
/// before the output is formed: `C(z) = kp + ki dt z / (z - 1)`), on the
/// plant `g` driven through a zero-order hold over each period and sampled
/// at its start (the hold's exact discretisation, `G(z) = c (zI - Ad)^-1
/// Bd`), over 1e-4 rad/s to just below the Nyquist frequency `pi / dt`.
/// The sampler's delay (half a period at low frequency) shows as the lost
/// phase, and a finite gain margin near Nyquist.
pub fn sampled_margins(
    g: &TransferFunction,
    kp: f64,
    ki: f64,
    dt_s: f64,
) -> Result<Margins, PlantError> {
    let (num, den) = zoh_transfer_function(g, dt_s)?;
    let response = |w: f64| {
        let z = Complex::from_polar(1.0, w * dt_s);
        let gz = poly::eval(&num, z) / poly::eval(&den, z);
        let cz = Complex::new(kp, 0.0) + z / (z - 1.0) * (ki * dt_s);
        cz * gz
    };
    Ok(margins_of(
        response,
        std::f64::consts::PI / dt_s * (1.0 - 1e-6),
        None,
    ))
}

/// `g` held by a zero-order hold over `dt_s` and sampled: the pulse transfer
/// function `G(z) = c (zI - Ad)^-1 Bd` of its exact discretisation, as
/// (numerator, denominator) in z, highest power first, by Faddeev-LeVerrier
/// (`adj(zI - Ad) = sum M_k z^(n-k)`, `det(zI - Ad) = sum c_k z^k`).
pub fn zoh_transfer_function(
    g: &TransferFunction,
    dt_s: f64,
) -> Result<(Vec<f64>, Vec<f64>), PlantError> {
    let plant = DiscretePlant::new(StateSpace::from_tf(g)?, dt_s)?;
    let (ad, bd) = plant.matrices();
    let c = &plant.ss.c;
    let n = ad.nrows();
    let mut m = DMatrix::<f64>::identity(n, n);
    let mut den = vec![1.0];
    let mut num = Vec::with_capacity(n);
    for k in 1..=n {
        num.push(c.dot(&(&m * bd)));
        let am = ad * &m;
        let ck = -am.trace() / k as f64;
        den.push(ck);
        m = am + DMatrix::identity(n, n) * ck;
    }
    Ok((num, den))
}

/// Margins of the frequency response `resp` over 1e-4 rad/s .. `w_max`,
/// the phase unwrapped from the branch nearest `start_deg` when given. The
/// gain margin is the smallest upward one (at a -180 deg crossing where
/// `|L| < 1`); a conditionally stable loop's lower margin is not reported.
fn margins_of(resp: impl Fn(f64) -> Complex<f64>, w_max: f64, start_deg: Option<f64>) -> Margins {
    let n = 20_000;
    let span = w_max.log10() + 4.0;
    let ws: Vec<f64> = (0..=n)
        .map(|k| 10f64.powf(-4.0 + span * k as f64 / n as f64))
        .collect();
    let mut unwrapped = Vec::with_capacity(ws.len());
    let mut prev: Option<f64> = None;
    for &w in &ws {
        let p = phase_deg(resp(w));
        let p = match (prev, start_deg) {
            (Some(q), _) | (None, Some(q)) => p + 360.0 * ((q - p) / 360.0).round(),
            (None, None) => p,
        };
        unwrapped.push(p);
        prev = Some(p);
    }
    let mut out = Margins {
        gain_margin_db: None,
        phase_crossover_rad_s: None,
        phase_margin_deg: None,
        gain_crossover_rad_s: None,
    };
    for k in 0..n {
        let (w0, w1) = (ws[k], ws[k + 1]);
        let (m0, m1) = (resp(w0).norm(), resp(w1).norm());
        if out.phase_margin_deg.is_none() && (m0 - 1.0) * (m1 - 1.0) <= 0.0 && m0 != m1 {
            let wc = bisect(w0, w1, |w| resp(w).norm() - 1.0);
            let ph = unwrapped[k] + (phase_deg(resp(wc)) - unwrapped[k] + 180.0).rem_euclid(360.0)
                - 180.0;
            out.gain_crossover_rad_s = Some(wc);
            out.phase_margin_deg = Some(180.0 + ph);
        }
        let (p0, p1) = (unwrapped[k] + 180.0, unwrapped[k + 1] + 180.0);
        // A crossing of -180 deg (mod 360).
        let c0 = (p0 / 360.0).floor();
        let c1 = (p1 / 360.0).floor();
        if out.gain_margin_db.is_none() && c0 != c1 {
            let target = c0.max(c1) * 360.0 - 180.0;
            let wp = bisect(w0, w1, |w| {
                let p = phase_deg(resp(w));
                let u = unwrapped[k] + (p - unwrapped[k] + 180.0).rem_euclid(360.0) - 180.0;
                u - target
            });
            if resp(wp).norm() < 1.0 {
                out.phase_crossover_rad_s = Some(wp);
                out.gain_margin_db = Some(-20.0 * resp(wp).norm().log10());
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tune::{closed_loop, loop_gain};

    #[test]
    fn textbook_loops() {
        // 1/(s (s + 1)): PM = 90 - atan(wc) with wc^2 sqrt(1 + wc^2) ... = 51.8 deg, GM infinite.
        let l = TransferFunction {
            num: vec![1.0],
            den: vec![1.0, 1.0, 0.0],
        };
        let m = margins(&l);
        assert!((m.phase_margin_deg.unwrap() - 51.827).abs() < 0.01, "{m:?}");
        assert!(m.gain_margin_db.is_none());
        // 1/(s+1)^3 with gain 2: phase -180 at w = sqrt(3), |L| = 2/8 -> GM = 12.04 dB.
        let l = TransferFunction {
            num: vec![2.0],
            den: vec![1.0, 3.0, 3.0, 1.0],
        };
        let m = margins(&l);
        assert!((m.phase_crossover_rad_s.unwrap() - 3f64.sqrt()).abs() < 1e-6);
        assert!((m.gain_margin_db.unwrap() - 20.0 * 4f64.log10()).abs() < 1e-6);
    }

    #[test]
    fn the_pulse_transfer_function_is_the_holds() {
        // 1/(s + 1) held over dt: (1 - e^-dt) / (z - e^-dt).
        let g = TransferFunction {
            num: vec![1.0],
            den: vec![1.0, 1.0],
        };
        let (num, den) = zoh_transfer_function(&g, 0.1).unwrap();
        let e = (-0.1f64).exp();
        assert!((num[0] - (1.0 - e)).abs() < 1e-12, "{num:?}");
        assert!((den[1] + e).abs() < 1e-12, "{den:?}");
        // Equation 18's steady state: G(1) = G(0).
        let g = TransferFunction::paper_tf();
        let (num, den) = zoh_transfer_function(&g, 0.02).unwrap();
        let one = nalgebra::Complex::new(1.0, 0.0);
        let dc = (poly::eval(&num, one) / poly::eval(&den, one)).re;
        assert!((dc - g.dc_gain()).abs() < 1e-9 * g.dc_gain().abs(), "{dc}");
    }

    #[test]
    fn the_sampled_loop_loses_the_holds_half_period_of_phase() {
        let g = TransferFunction::paper_tf();
        let cont = margins(&loop_gain(&g, 260.0, 70.0));
        let wc = cont.gain_crossover_rad_s.unwrap();
        // A fast sampler is the continuous loop.
        let fast = sampled_margins(&g, 260.0, 70.0, 1e-4).unwrap();
        assert!(
            (fast.phase_margin_deg.unwrap() - cont.phase_margin_deg.unwrap()).abs() < 0.05,
            "{fast:?} {cont:?}"
        );
        // At 50 Hz: about wc dt / 2 of phase lost (the hold's delay), and a
        // finite gain margin where the continuous loop has none.
        let dt = 0.02;
        let s = sampled_margins(&g, 260.0, 70.0, dt).unwrap();
        let lost = cont.phase_margin_deg.unwrap() - s.phase_margin_deg.unwrap();
        let delay = (wc * dt / 2.0).to_degrees();
        assert!(
            (lost - delay).abs() < 0.3,
            "lost {lost} deg, hold {delay} deg"
        );
        assert!(cont.gain_margin_db.is_none());
        let gm = s.gain_margin_db.expect("a finite gain margin");
        assert!(gm > 10.0 && gm < 60.0, "{gm}");
        assert!(s.phase_crossover_rad_s.unwrap() < std::f64::consts::PI / dt);
        assert!(sampled_margins(&g, 260.0, 70.0, 0.0).is_err());
    }

    #[test]
    fn the_papers_table_7_margins_are_those_of_the_closed_loop() {
        // Table 7: PM 73.4 deg (hand-tuned 225/110, equation 28) and 84.2 deg
        // (GA 260/70, equation 32), GM infinite. They are the margins of the
        // closed-loop transfer function read as if it were a loop gain; the
        // real loop gain C(s)G(s) has 43.4 and 49.6 deg.
        let g = TransferFunction::paper_tf();
        let cl = |kp, ki| margins(&closed_loop(&g, kp, ki));
        let lg = |kp, ki| margins(&loop_gain(&g, kp, ki));
        assert!((cl(225.0, 110.0).phase_margin_deg.unwrap() - 73.4).abs() < 0.05);
        assert!((cl(260.0, 70.0).phase_margin_deg.unwrap() - 84.2).abs() < 0.05);
        assert!(cl(260.0, 70.0).gain_margin_db.is_none());
        assert!((lg(225.0, 110.0).phase_margin_deg.unwrap() - 43.4).abs() < 0.1);
        assert!((lg(260.0, 70.0).phase_margin_deg.unwrap() - 49.6).abs() < 0.1);
        assert!(lg(260.0, 70.0).gain_margin_db.is_none());
    }
}
