//! Polynomials (coefficients highest power first): arithmetic, evaluation at
//! complex points, roots (eigenvalues of the companion matrix).

use nalgebra::{Complex, DMatrix};

/// Product of two polynomials.
pub fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    let mut r = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            r[i + j] += x * y;
        }
    }
    r
}

/// Sum of two polynomials (aligned on the constant term).
pub fn add(a: &[f64], b: &[f64]) -> Vec<f64> {
    let n = a.len().max(b.len());
    let mut r = vec![0.0; n];
    for (k, v) in a.iter().rev().enumerate() {
        r[n - 1 - k] += v;
    }
    for (k, v) in b.iter().rev().enumerate() {
        r[n - 1 - k] += v;
    }
    r
}

/// Value at a complex point (Horner).
pub fn eval(p: &[f64], s: Complex<f64>) -> Complex<f64> {
    p.iter().fold(Complex::new(0.0, 0.0), |acc, c| acc * s + c)
}

/// Roots, sorted by real part then imaginary part. Leading zeros are dropped.
pub fn roots(p: &[f64]) -> Vec<Complex<f64>> {
    let p: Vec<f64> = p.iter().copied().skip_while(|c| *c == 0.0).collect();
    if p.len() < 2 || !p.iter().all(|c| c.is_finite()) {
        return Vec::new();
    }
    let n = p.len() - 1;
    let mut m = DMatrix::zeros(n, n);
    for j in 0..n {
        m[(0, j)] = -p[j + 1] / p[0];
    }
    for i in 1..n {
        m[(i, i - 1)] = 1.0;
    }
    let mut r: Vec<Complex<f64>> = m.complex_eigenvalues().iter().copied().collect();
    r.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_and_roots() {
        assert_eq!(mul(&[1.0, 1.0], &[1.0, -1.0]), vec![1.0, 0.0, -1.0]);
        assert_eq!(add(&[1.0, 0.0, 0.0], &[2.0, 3.0]), vec![1.0, 2.0, 3.0]);
        let r = roots(&[1.0, 0.0, 1.0]);
        assert!((r[0].im + 1.0).abs() < 1e-12 && (r[1].im - 1.0).abs() < 1e-12);
        let r = roots(&[2.0, -6.0, 4.0]);
        assert!((r[0].re - 1.0).abs() < 1e-12 && (r[1].re - 2.0).abs() < 1e-12);
        let v = eval(&[1.0, 0.0, 1.0], Complex::new(0.0, 1.0));
        assert!(v.norm() < 1e-15);
    }
}
