//! Model fits on uniformly sampled input `u` and output `y`:
//! - ARX by linear least squares (normal equations);
//! - ARMAX by extended least squares, refined by Gauss-Newton steps on the
//!   prediction error (the prediction-error method);
//! - an output-error model by Steiglitz-McBride iterations (the start of the
//!   continuous fit);
//! - a continuous transfer function (as equation 18) by Levenberg-Marquardt on
//!   the simulation error, simulated exactly through the zero-order hold.

use nalgebra::{Complex, DMatrix, DVector};

use super::IdentError;
use crate::model::lti::{DiscretePlant, StateSpace, TransferFunction};

/// A discrete model `A(q) y = B(q) q^-nk u + C(q) e`.
#[derive(Debug, Clone, PartialEq)]
pub struct Discrete {
    /// [1, a1, .., a_na].
    pub a: Vec<f64>,
    /// [b1, .., b_nb]: the coefficients of u_{k-nk}, .., u_{k-nk-nb+1}.
    pub b: Vec<f64>,
    /// [1, c1, .., c_nc] ([1] without a noise model).
    pub c: Vec<f64>,
    pub nk: usize,
}

/// Roots of `a` read as a polynomial in z, highest power first.
pub fn roots_z(a: &[f64]) -> Vec<Complex<f64>> {
    crate::model::poly::roots(a)
}

fn at(v: &[f64], k: isize) -> f64 {
    if k < 0 {
        0.0
    } else {
        v[k as usize]
    }
}

/// Least squares through the normal equations, rows from `row(k)`.
fn least_squares(
    n_rows: usize,
    p: usize,
    mut row: impl FnMut(usize, &mut [f64]) -> f64,
) -> Result<Vec<f64>, IdentError> {
    let mut ata = DMatrix::<f64>::zeros(p, p);
    let mut aty = DVector::<f64>::zeros(p);
    let mut phi = vec![0.0; p];
    for k in 0..n_rows {
        let y = row(k, &mut phi);
        for i in 0..p {
            aty[i] += phi[i] * y;
            for j in 0..=i {
                ata[(i, j)] += phi[i] * phi[j];
            }
        }
    }
    for i in 0..p {
        for j in 0..i {
            ata[(j, i)] = ata[(i, j)];
        }
    }
    let x = ata.cholesky().ok_or(IdentError::Singular)?.solve(&aty);
    if x.iter().all(|v| v.is_finite()) {
        Ok(x.iter().copied().collect())
    } else {
        Err(IdentError::Singular)
    }
}

/// Fills one regression row: `-y` lags, `u` lags (from `nk`), `e` lags.
#[allow(clippy::too_many_arguments)]
fn regressor(
    phi: &mut [f64],
    k: isize,
    y: &[f64],
    u: &[f64],
    e: Option<&[f64]>,
    na: usize,
    nb: usize,
    nk: usize,
) {
    let (pa, rest) = phi.split_at_mut(na);
    for (i, p) in pa.iter_mut().enumerate() {
        *p = -at(y, k - 1 - i as isize);
    }
    let (pb, pc) = rest.split_at_mut(nb);
    for (i, p) in pb.iter_mut().enumerate() {
        *p = at(u, k - (nk + i) as isize);
    }
    if let Some(e) = e {
        for (i, p) in pc.iter_mut().enumerate() {
            *p = at(e, k - 1 - i as isize);
        }
    }
}

fn check(u: &[f64], y: &[f64], need: usize) -> Result<(), IdentError> {
    if u.len() != y.len() || u.len() < need {
        return Err(IdentError::TooShort(u.len()));
    }
    Ok(())
}

/// ARX(na, nb, nk) by least squares.
pub fn arx(u: &[f64], y: &[f64], na: usize, nb: usize, nk: usize) -> Result<Discrete, IdentError> {
    check(u, y, 10 * (na + nb) + nk + 10)?;
    let th = least_squares(y.len(), na + nb, |k, phi| {
        regressor(phi, k as isize, y, u, None, na, nb, nk);
        y[k]
    })?;
    let mut a = vec![1.0];
    a.extend_from_slice(&th[..na]);
    Ok(Discrete {
        a,
        b: th[na..].to_vec(),
        c: vec![1.0],
        nk,
    })
}

/// `x` filtered by `1 / den` (den[0] = 1).
fn filter_inv(den: &[f64], x: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; x.len()];
    for k in 0..x.len() {
        let mut v = x[k];
        for (j, d) in den.iter().enumerate().skip(1) {
            if k >= j {
                v -= d * out[k - j];
            }
        }
        out[k] = v;
    }
    out
}

/// `A(q) y - B(q) q^-nk u` at every sample.
fn equation_error(m: &Discrete, u: &[f64], y: &[f64]) -> Vec<f64> {
    (0..y.len() as isize)
        .map(|k| {
            let mut v = y[k as usize];
            for (i, a) in m.a.iter().enumerate().skip(1) {
                v += a * at(y, k - i as isize);
            }
            for (i, b) in m.b.iter().enumerate() {
                v -= b * at(u, k - (m.nk + i) as isize);
            }
            v
        })
        .collect()
}

/// One-step prediction errors `e = (A y - B u) / C`.
pub fn prediction_errors(m: &Discrete, u: &[f64], y: &[f64]) -> Vec<f64> {
    filter_inv(&m.c, &equation_error(m, u, y))
}

/// The model's output from rest, driven by `u` alone: `y = B / A u`.
pub fn simulate(m: &Discrete, u: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; u.len()];
    for k in 0..u.len() as isize {
        let mut v = 0.0;
        for (i, b) in m.b.iter().enumerate() {
            v += b * at(u, k - (m.nk + i) as isize);
        }
        for (i, a) in m.a.iter().enumerate().skip(1) {
            v -= a * at(&y, k - i as isize);
        }
        y[k as usize] = v;
    }
    y
}

fn stable(p: &[f64]) -> bool {
    roots_z(p).iter().all(|r| r.norm() < 1.0)
}

fn sum_sq(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum()
}

/// ARMAX(na, nb, nc, nk): extended least squares, then Gauss-Newton on the
/// prediction error with step halving.
pub fn armax(
    u: &[f64],
    y: &[f64],
    na: usize,
    nb: usize,
    nc: usize,
    nk: usize,
) -> Result<Discrete, IdentError> {
    let mut m = arx(u, y, na, nb, nk)?;
    let p = na + nb + nc;
    m.c = vec![0.0; nc + 1];
    m.c[0] = 1.0;
    // Extended least squares: past residuals stand in for the noise.
    let mut e = equation_error(&m, u, y);
    for _ in 0..10 {
        let th = least_squares(y.len(), p, |k, phi| {
            regressor(phi, k as isize, y, u, Some(&e), na, nb, nk);
            y[k]
        })?;
        m = unpack(&th, na, nb, nc, nk);
        if !stable(&m.c) {
            m.c = vec![1.0; 1]
                .into_iter()
                .chain(std::iter::repeat_n(0.0, nc))
                .collect();
        }
        e = prediction_errors(&m, u, y);
    }
    // Gauss-Newton on V = sum e^2: the gradient of e is the regressor
    // filtered by 1 / C.
    let mut v = sum_sq(&e);
    for _ in 0..20 {
        let fy = filter_inv(&m.c, y);
        let fu = filter_inv(&m.c, u);
        let fe = filter_inv(&m.c, &e);
        let g = least_squares(y.len(), p, |k, phi| {
            regressor(phi, k as isize, &fy, &fu, Some(&fe), na, nb, nk);
            e[k]
        })?;
        let th = pack(&m);
        let mut step = 1.0;
        let mut improved = false;
        while step > 1e-3 {
            let cand: Vec<f64> = th.iter().zip(&g).map(|(t, d)| t + step * d).collect();
            let mc = unpack(&cand, na, nb, nc, nk);
            if stable(&mc.c) {
                let ec = prediction_errors(&mc, u, y);
                let vc = sum_sq(&ec);
                if vc < v {
                    improved = (v - vc) > 1e-10 * v;
                    m = mc;
                    e = ec;
                    v = vc;
                    break;
                }
            }
            step /= 2.0;
        }
        if !improved {
            break;
        }
    }
    Ok(m)
}

fn pack(m: &Discrete) -> Vec<f64> {
    m.a[1..]
        .iter()
        .chain(&m.b)
        .chain(&m.c[1..])
        .copied()
        .collect()
}

fn unpack(th: &[f64], na: usize, nb: usize, nc: usize, nk: usize) -> Discrete {
    let mut a = vec![1.0];
    a.extend_from_slice(&th[..na]);
    let mut c = vec![1.0];
    c.extend_from_slice(&th[na + nb..na + nb + nc]);
    Discrete {
        a,
        b: th[na..na + nb].to_vec(),
        c,
        nk,
    }
}

/// An output-error model `y = B / A u + e` by Steiglitz-McBride: ARX fits on
/// data filtered by the last `1 / A`.
pub fn output_error(
    u: &[f64],
    y: &[f64],
    na: usize,
    nb: usize,
    nk: usize,
) -> Result<Discrete, IdentError> {
    let mut m = arx(u, y, na, nb, nk)?;
    for _ in 0..30 {
        if !stable(&m.a) {
            break;
        }
        let fu = filter_inv(&m.a, u);
        let fy = filter_inv(&m.a, y);
        let next = arx(&fu, &fy, na, nb, nk)?;
        let done = next
            .a
            .iter()
            .chain(&next.b)
            .zip(m.a.iter().chain(&m.b))
            .all(|(x, y)| (x - y).abs() <= 1e-9 * y.abs().max(1e-9));
        m = next;
        if done {
            break;
        }
    }
    Ok(m)
}

/// Output of the continuous `tf` from rest, sampled every `dt_s` with `u`
/// held in between (None: not a usable model).
pub fn simulate_tf(tf: &TransferFunction, u: &[f64], dt_s: f64) -> Option<Vec<f64>> {
    let mut p = DiscretePlant::new(StateSpace::from_tf(tf).ok()?, dt_s).ok()?;
    let mut y = Vec::with_capacity(u.len());
    for &x in u {
        y.push(p.output());
        p.step(x);
    }
    y.iter().all(|v| v.is_finite()).then_some(y)
}

/// A continuous transfer function with `init`'s structure (numerator and
/// monic denominator degrees) fitted to the data by Levenberg-Marquardt on
/// the simulation error.
pub fn continuous_tf(
    u: &[f64],
    y: &[f64],
    dt_s: f64,
    init: &TransferFunction,
) -> Result<TransferFunction, IdentError> {
    let nn = init.num.len();
    let lead = init.den[0];
    let mut th: Vec<f64> = init
        .num
        .iter()
        .chain(&init.den[1..])
        .map(|c| c / lead)
        .collect();
    let build = |th: &[f64]| {
        let mut den = vec![1.0];
        den.extend_from_slice(&th[nn..]);
        TransferFunction {
            num: th[..nn].to_vec(),
            den,
        }
    };
    let hurwitz = |tf: &TransferFunction| {
        crate::model::poly::roots(&tf.den)
            .iter()
            .all(|r| r.re < 0.0)
    };
    let residual = |th: &[f64]| -> Option<Vec<f64>> {
        let tf = build(th);
        if !hurwitz(&tf) {
            return None;
        }
        let s = simulate_tf(&tf, u, dt_s)?;
        Some(y.iter().zip(&s).map(|(a, b)| a - b).collect())
    };
    let mut r = residual(&th).ok_or(IdentError::Unstable)?;
    let mut v = sum_sq(&r);
    let p = th.len();
    let mut mu = 1e-3;
    for _ in 0..100 {
        // Forward-difference Jacobian of the simulated output.
        let mut jac = DMatrix::<f64>::zeros(y.len(), p);
        for j in 0..p {
            // Forward, or backward at the edge of the stable models.
            let h = 1e-6 * th[j].abs().max(1e-8);
            let shifted = |h: f64| {
                let mut t2 = th.clone();
                t2[j] += h;
                residual(&t2).map(|r2| (h, r2))
            };
            let (h, r2) = shifted(h)
                .or_else(|| shifted(-h))
                .ok_or(IdentError::Unstable)?;
            for k in 0..y.len() {
                jac[(k, j)] = (r[k] - r2[k]) / h;
            }
        }
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * DVector::from_column_slice(&r);
        let mut accepted = false;
        while mu < 1e12 {
            let mut a = jtj.clone();
            for i in 0..p {
                a[(i, i)] += mu * jtj[(i, i)].max(1e-300);
            }
            let Some(d) = a.lu().solve(&jtr) else {
                mu *= 10.0;
                continue;
            };
            let cand: Vec<f64> = th.iter().zip(d.iter()).map(|(t, d)| t + d).collect();
            match residual(&cand) {
                Some(rc) if sum_sq(&rc) < v => {
                    let vc = sum_sq(&rc);
                    let gain = (v - vc) / v;
                    th = cand;
                    r = rc;
                    v = vc;
                    mu = (mu / 10.0).max(1e-12);
                    accepted = gain > 1e-12;
                    break;
                }
                _ => mu *= 10.0,
            }
        }
        if !accepted {
            break;
        }
    }
    Ok(build(&th))
}
