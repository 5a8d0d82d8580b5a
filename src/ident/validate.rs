//! Validation of a fitted model, as the paper's section 5 does it: the fit
//! percentage of the simulated output on data not used for the fit, and the
//! residual tests (autocorrelation of the residuals, cross-correlation of
//! input and residuals) against 99 % confidence bands.

/// Lags the residual tests look at (MATLAB's `resid` default).
pub const MAX_LAG: usize = 25;

/// `100 (1 - |y - yhat| / |y - mean y|)`, the normalised root-mean-square fit.
pub fn fit_pct(y: &[f64], yhat: &[f64]) -> f64 {
    let n = y.len().max(1) as f64;
    let mean = y.iter().sum::<f64>() / n;
    let err: f64 = y.iter().zip(yhat).map(|(a, b)| (a - b).powi(2)).sum();
    let var: f64 = y.iter().map(|a| (a - mean).powi(2)).sum();
    if var == 0.0 {
        return f64::NAN;
    }
    100.0 * (1.0 - (err / var).sqrt())
}

fn centred(x: &[f64]) -> Vec<f64> {
    let m = x.iter().sum::<f64>() / x.len().max(1) as f64;
    x.iter().map(|v| v - m).collect()
}

fn corr(a: &[f64], b: &[f64], lag: isize) -> f64 {
    // sum_k a_{k+lag} b_k / N
    let n = a.len() as isize;
    let mut s = 0.0;
    for k in 0..n {
        let j = k + lag;
        if j >= 0 && j < n {
            s += a[j as usize] * b[k as usize];
        }
    }
    s / n as f64
}

/// Normalised autocorrelation of `e` at lags 1..=max_lag.
pub fn acf(e: &[f64], max_lag: usize) -> Vec<f64> {
    let e = centred(e);
    let r0 = corr(&e, &e, 0);
    (1..=max_lag as isize)
        .map(|l| corr(&e, &e, l) / r0)
        .collect()
}

/// Normalised cross-correlation of residuals and input, `r_eu(lag)` for
/// lags -max_lag..=max_lag (positive: the residual after the input).
pub fn ccf(u: &[f64], e: &[f64], max_lag: usize) -> Vec<f64> {
    let (u, e) = (centred(u), centred(e));
    let norm = (corr(&u, &u, 0) * corr(&e, &e, 0)).sqrt();
    let m = max_lag as isize;
    (-m..=m).map(|l| corr(&e, &u, l) / norm).collect()
}

/// The residual tests' outcome.
///
/// Each correlation has a 99 % band, +-2.58 / sqrt(N), as MATLAB's `resid`
/// draws it. With 25 (or 51) lags a white residual pokes out of a 99 % band
/// at some lag one time in five, so the pass/fail verdict is the portmanteau
/// form of the same test: `Q = N sum r^2` against the 99 % quantile of
/// chi-squared with as many degrees of freedom as lags (Box-Pierce).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Whiteness {
    /// The 99 % band of a single correlation.
    pub band: f64,
    pub acf: Vec<f64>,
    pub ccf: Vec<f64>,
    /// Largest |correlation|, to compare with the band.
    pub acf_max: f64,
    pub ccf_max: f64,
    /// The portmanteau statistics and their 99 % limits.
    pub acf_q: f64,
    pub acf_q_limit: f64,
    pub ccf_q: f64,
    pub ccf_q_limit: f64,
    pub acf_pass: bool,
    pub ccf_pass: bool,
}

/// The 99 % quantile of chi-squared with `k` degrees of freedom
/// (Wilson-Hilferty; within 0.1 % for k >= 10).
pub fn chi2_99(k: usize) -> f64 {
    let k = k as f64;
    let h = 2.0 / (9.0 * k);
    k * (1.0 - h + 2.326_348 * h.sqrt()).powi(3)
}

/// Order of the autoregression the input is prewhitened with.
const PREWHITEN_ORDER: usize = 10;

/// `A(q)` of an AR model of `x` (least squares), [1, a1, .., ap].
fn ar_fit(x: &[f64], p: usize) -> Vec<f64> {
    use nalgebra::{DMatrix, DVector};
    let mut ata = DMatrix::<f64>::zeros(p, p);
    let mut atb = DVector::<f64>::zeros(p);
    for k in p..x.len() {
        for i in 0..p {
            atb[i] -= x[k - 1 - i] * x[k];
            for j in 0..p {
                ata[(i, j)] += x[k - 1 - i] * x[k - 1 - j];
            }
        }
    }
    let mut a = vec![1.0];
    match ata.cholesky() {
        Some(c) => a.extend(c.solve(&atb).iter()),
        None => a.extend(std::iter::repeat_n(0.0, p)),
    }
    a
}

/// `A(q) x`.
fn fir(a: &[f64], x: &[f64]) -> Vec<f64> {
    (0..x.len())
        .map(|k| {
            a.iter()
                .enumerate()
                .filter(|(j, _)| *j <= k)
                .map(|(j, c)| c * x[k - j])
                .sum()
        })
        .collect()
}

/// Both tests on residuals `e` of input `u`. The cross-correlation is taken
/// after prewhitening: `u` and `e` both filtered by the `A(q)` that makes `u`
/// white (an AR(10) fit), so that the correlations at different lags are
/// independent under the null hypothesis, as the portmanteau test assumes; a
/// slowly varying input (a doublet, a PRBS with long bits) otherwise makes
/// one chance correlation show at every lag at once.
pub fn whiteness(u: &[f64], e: &[f64]) -> Whiteness {
    let n = e.len().max(1) as f64;
    let band = 2.576 / n.sqrt();
    let a = acf(e, MAX_LAG);
    let w = ar_fit(&centred(u), PREWHITEN_ORDER);
    let c = ccf(&fir(&w, &centred(u)), &fir(&w, &centred(e)), MAX_LAG);
    let q = |v: &[f64]| n * v.iter().map(|r| r * r).sum::<f64>();
    let max = |v: &[f64]| v.iter().fold(0.0f64, |m, r| m.max(r.abs()));
    let (acf_q, ccf_q) = (q(&a), q(&c));
    let (acf_q_limit, ccf_q_limit) = (chi2_99(a.len()), chi2_99(c.len()));
    Whiteness {
        band,
        acf_max: max(&a),
        ccf_max: max(&c),
        acf_pass: acf_q <= acf_q_limit,
        ccf_pass: ccf_q <= ccf_q_limit,
        acf_q,
        acf_q_limit,
        ccf_q,
        ccf_q_limit,
        acf: a,
        ccf: c,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    fn white(n: usize, seed: u64) -> Vec<f64> {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        (0..n).map(|_| StandardNormal.sample(&mut r)).collect()
    }

    #[test]
    fn white_noise_passes_and_coloured_noise_fails() {
        let e = white(20_000, 1);
        let u = white(20_000, 2);
        let w = whiteness(&u, &e);
        assert!(w.acf_pass && w.ccf_pass, "{w:?}");
        // Coloured: e_k + 0.5 e_{k-1}, lag-1 correlation 0.4.
        let c: Vec<f64> = (0..e.len())
            .map(|k| e[k] + if k > 0 { 0.5 * e[k - 1] } else { 0.0 })
            .collect();
        let w = whiteness(&u, &c);
        assert!(
            !w.acf_pass && (w.acf[0] - 0.4).abs() < 0.03,
            "{:?}",
            &w.acf[..3]
        );
        // Residuals that still hold the input: the cross-correlation fails.
        let leak: Vec<f64> = (0..e.len())
            .map(|k| e[k] + if k > 2 { 0.3 * u[k - 3] } else { 0.0 })
            .collect();
        assert!(!whiteness(&u, &leak).ccf_pass);
    }

    #[test]
    fn chi_squared_quantiles() {
        // Tables: 44.314 (25 dof), 77.386 (51 dof).
        assert!((chi2_99(25) - 44.314).abs() < 0.05);
        assert!((chi2_99(51) - 77.386).abs() < 0.05);
    }

    #[test]
    fn fit_of_a_perfect_and_a_mean_model() {
        let y = [1.0, 2.0, 3.0, 4.0];
        assert!((fit_pct(&y, &y) - 100.0).abs() < 1e-12);
        assert!(fit_pct(&y, &[2.5; 4]).abs() < 1e-12);
    }
}
