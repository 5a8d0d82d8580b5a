//! Discrete models to continuous transfer functions (the inverse of the
//! zero-order hold, as MATLAB's `d2c` turned the ARMAX fit into equation 20),
//! and polynomials from their roots.
//!
//! The discrete model `B(q) / A(q)` (delay one sample) is realised in
//! controllable canonical form `(Ad, Bd, C)`; `Ac = log(Ad) / T` by
//! Sylvester's formula on the (distinct) eigenvalues, `Bc = (Ad - I)^-1 Ac Bd`,
//! and the continuous transfer function follows from
//! `C adj(sI - A) B = det(sI - A + B C) - det(sI - A)`.

use nalgebra::{Complex, DMatrix};

use super::IdentError;
use crate::model::lti::TransferFunction;

type C64 = Complex<f64>;

/// Monic polynomial with these roots, highest power first (real parts: the
/// roots come in conjugate pairs).
pub fn poly_from_roots(roots: &[C64]) -> Vec<f64> {
    let mut p = vec![C64::new(1.0, 0.0)];
    for r in roots {
        let mut q = vec![C64::new(0.0, 0.0); p.len() + 1];
        for (i, c) in p.iter().enumerate() {
            q[i] += c;
            q[i + 1] -= c * r;
        }
        p = q;
    }
    p.iter().map(|c| c.re).collect()
}

fn char_poly(m: &DMatrix<f64>) -> Vec<f64> {
    let ev: Vec<C64> = m.complex_eigenvalues().iter().copied().collect();
    poly_from_roots(&ev)
}

/// `a` = [1, a1, .., an] and `b` = [b1, .., bm] (m <= n) of
/// `y_k + a1 y_{k-1} + .. = b1 u_{k-1} + .. + bm u_{k-m}`, sampled every
/// `dt_s`, as a continuous transfer function.
pub fn d2c(a: &[f64], b: &[f64], dt_s: f64) -> Result<TransferFunction, IdentError> {
    let n = a.len().saturating_sub(1);
    if n == 0 || b.is_empty() || b.len() > n || a[0] != 1.0 || dt_s.is_nan() || dt_s <= 0.0 {
        return Err(IdentError::Convert("needs 1 <= nb <= na and a0 = 1".into()));
    }
    let mut ad = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        ad[(0, j)] = -a[j + 1];
    }
    for i in 1..n {
        ad[(i, i - 1)] = 1.0;
    }
    let mut bd = DMatrix::<f64>::zeros(n, 1);
    bd[(0, 0)] = 1.0;
    let mut c = DMatrix::<f64>::zeros(1, n);
    for (j, bj) in b.iter().enumerate() {
        c[(0, j)] = *bj;
    }
    let lambda: Vec<C64> = super::fit::roots_z(a);
    for (i, l) in lambda.iter().enumerate() {
        if l.norm() < 1e-9 || !l.re.is_finite() {
            return Err(IdentError::Convert(
                "a pole at z = 0 has no continuous equivalent".into(),
            ));
        }
        if l.im.abs() < 1e-12 && l.re < 0.0 {
            return Err(IdentError::Convert(format!(
                "a real pole at z = {:.4} (negative) has no real continuous equivalent",
                l.re
            )));
        }
        for m in &lambda[..i] {
            if (l - m).norm() < 1e-9 {
                return Err(IdentError::Convert("repeated discrete poles".into()));
            }
        }
    }
    let adc: DMatrix<C64> = ad.map(|x| C64::new(x, 0.0));
    let eye = DMatrix::<C64>::identity(n, n);
    let mut logm = DMatrix::<C64>::zeros(n, n);
    for (i, li) in lambda.iter().enumerate() {
        let mut term = eye.clone() * li.ln();
        for (j, lj) in lambda.iter().enumerate() {
            if i != j {
                term = term * (&adc - &eye * *lj) / (li - lj);
            }
        }
        logm += term;
    }
    let ac = logm.map(|z| z.re / dt_s);
    let inv = (&ad - DMatrix::<f64>::identity(n, n))
        .try_inverse()
        .ok_or_else(|| IdentError::Convert("a pole at z = 1 (an integrator)".into()))?;
    let bc = inv * &ac * &bd;
    let den = char_poly(&ac);
    let closed = char_poly(&(&ac - &bc * &c));
    let num_full: Vec<f64> = closed.iter().zip(&den).map(|(x, y)| x - y).collect();
    // Degree below n: drop the (zero) leading coefficient.
    let num: Vec<f64> = num_full[1..].to_vec();
    Ok(TransferFunction { num, den })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::lti::{DiscretePlant, StateSpace};

    /// The ZOH discretisation of `tf` as (a, b), from the step responses of
    /// the exact discrete plant (Markov parameters, then a Hankel solve).
    fn c2d(tf: &TransferFunction, dt: f64) -> (Vec<f64>, Vec<f64>) {
        let n = tf.den.len() - 1;
        let mut p = DiscretePlant::new(StateSpace::from_tf(tf).unwrap(), dt).unwrap();
        // Impulse response of the sampled system: h_k, k >= 1.
        let mut h = Vec::new();
        p.step(1.0);
        h.push(p.output());
        for _ in 0..(3 * n) {
            p.step(0.0);
            h.push(p.output());
        }
        // a from the Hankel system sum a_j h_{k-j} = -h_k for k > n.
        let m = DMatrix::from_fn(n, n, |i, j| h[n + i - j - 1]);
        let r = DMatrix::from_fn(n, 1, |i, _| -h[n + i]);
        let x = m.lu().solve(&r).unwrap();
        let mut a = vec![1.0];
        a.extend(x.iter());
        // b_k = h_k + sum_{j=1}^{k-1} a_j h_{k-j}.
        let b: Vec<f64> = (0..n)
            .map(|k| h[k] + (1..=k).map(|j| a[j] * h[k - j]).sum::<f64>())
            .collect();
        (a, b)
    }

    #[test]
    fn inverts_the_zero_order_hold_of_equations_18_and_20() {
        for tf in [
            TransferFunction::paper_tf(),
            TransferFunction::paper_armax(),
        ] {
            let (a, b) = c2d(&tf, 0.02);
            let back = d2c(&a, &b, 0.02).unwrap();
            let k = back.den[0];
            for (x, y) in back.den.iter().zip(&tf.den) {
                assert!(
                    (x / k - y).abs() < 1e-6 * y.abs().max(1.0),
                    "{back:?} vs {tf:?}"
                );
            }
            let pad = back.num.len() - tf.num.len();
            assert!(back.num[..pad].iter().all(|c| c.abs() < 1e-9), "{back:?}");
            for (x, y) in back.num[pad..].iter().zip(&tf.num) {
                assert!(
                    (x / k - y).abs() < 1e-6 * y.abs().max(1e-3),
                    "{back:?} vs {tf:?}"
                );
            }
        }
    }

    #[test]
    fn complex_poles_and_refusals() {
        let tf = TransferFunction {
            num: vec![2.0],
            den: vec![1.0, 0.4, 4.0],
        };
        let (a, b) = c2d(&tf, 0.05);
        let back = d2c(&a, &b, 0.05).unwrap();
        assert!((back.den[2] - 4.0).abs() < 1e-6 && (back.num[1] - 2.0).abs() < 1e-6);
        assert!(d2c(&[1.0, -1.0], &[0.1], 0.02).is_err(), "integrator");
        assert!(
            d2c(&[1.0, 0.5], &[0.1], 0.02).is_err(),
            "negative real pole"
        );
        assert!(d2c(&[1.0, 0.5], &[0.1, 0.2], 0.02).is_err(), "nb > na");
    }
}
