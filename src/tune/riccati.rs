//! A continuous algebraic Riccati equation solver (nalgebra has none), two
//! ways: the matrix sign function of the Hamiltonian, and Newton-Kleinman
//! iteration from it. Each solution is checked by its residual.
//!
//! In: the matrices A, B, Q, R. Out: the stabilising solution P, or an
//! [`LqrError`]. Pure linear algebra: it imports nothing of the tuners, so
//! the LQR tuner ([`super::lqr`]) and the tuners' error type sit above it.

use nalgebra::{DMatrix, DVector};

/// Why the Riccati equation could not be solved.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LqrError {
    #[error("matrix sizes do not fit together")]
    Shape,
    #[error("the LQR design needs a plant b0 / (s^2 + a1 s + a0) (no zeros, second order)")]
    NotSecondOrder,
    #[error("R is not invertible")]
    SingularR,
    #[error("the iteration did not converge (is (A, B) stabilisable?)")]
    NoConvergence,
    #[error("a matrix to invert is singular")]
    Singular,
}

/// `max |A'P + PA - P B R^-1 B' P + Q|`.
pub fn residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let ri = r
        .clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(r.nrows(), r.ncols(), f64::NAN));
    let res = a.transpose() * p + p * a - p * b * ri * b.transpose() * p + q;
    res.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

fn check(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, LqrError> {
    let n = a.nrows();
    if a.ncols() != n
        || b.nrows() != n
        || q.shape() != (n, n)
        || r.shape() != (b.ncols(), b.ncols())
    {
        return Err(LqrError::Shape);
    }
    r.clone().try_inverse().ok_or(LqrError::SingularR)
}

/// CARE by the matrix sign function of the Hamiltonian (with determinant scaling).
pub fn care_sign(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, LqrError> {
    let ri = check(a, b, q, r)?;
    let n = a.nrows();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n))
        .copy_from(&(-(b * &ri * b.transpose())));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let mut z = h;
    let mut converged = false;
    for _ in 0..100 {
        let det = z.determinant().abs();
        let c = if det > 0.0 && det.is_finite() {
            det.powf(-1.0 / (2 * n) as f64)
        } else {
            1.0
        };
        let zi = (&z * c).try_inverse().ok_or(LqrError::Singular)?;
        let next = (&z * c + zi) * 0.5;
        let diff = (&next - &z).norm() / next.norm().max(1e-300);
        z = next;
        if diff < 1e-14 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(LqrError::NoConvergence);
    }
    let w11 = z.view((0, 0), (n, n)).into_owned();
    let w12 = z.view((0, n), (n, n)).into_owned();
    let w21 = z.view((n, 0), (n, n)).into_owned();
    let w22 = z.view((n, n), (n, n)).into_owned();
    let id = DMatrix::<f64>::identity(n, n);
    let mut m = DMatrix::zeros(2 * n, n);
    m.view_mut((0, 0), (n, n)).copy_from(&w12);
    m.view_mut((n, 0), (n, n)).copy_from(&(&w22 + &id));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(&w11 + &id)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-w21));
    let mtm = (m.transpose() * &m)
        .try_inverse()
        .ok_or(LqrError::Singular)?;
    let p = mtm * m.transpose() * rhs;
    Ok((&p + p.transpose()) * 0.5)
}

/// Solves `A' X + X A = -M` for small systems (Kronecker form).
fn lyapunov(a: &DMatrix<f64>, m: &DMatrix<f64>) -> Result<DMatrix<f64>, LqrError> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let at = a.transpose();
    let big = id.kronecker(&at) + at.kronecker(&id);
    let rhs = DVector::from_iterator(n * n, m.iter().map(|v| -v));
    let x = big.lu().solve(&rhs).ok_or(LqrError::Singular)?;
    Ok(DMatrix::from_iterator(n, n, x.iter().copied()))
}

/// CARE by Newton-Kleinman iteration from a stabilising gain `k0`.
pub fn care_newton(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    k0: &DMatrix<f64>,
) -> Result<DMatrix<f64>, LqrError> {
    let ri = check(a, b, q, r)?;
    let mut k = k0.clone();
    let mut p_prev: Option<DMatrix<f64>> = None;
    for _ in 0..200 {
        let ak = a - b * &k;
        let m = q + k.transpose() * r * &k;
        let p = lyapunov(&ak, &m)?;
        k = &ri * b.transpose() * &p;
        if let Some(pp) = &p_prev {
            if (&p - pp).norm() <= 1e-13 * p.norm().max(1.0) {
                return Ok(p);
            }
        }
        p_prev = Some(p);
    }
    Err(LqrError::NoConvergence)
}
