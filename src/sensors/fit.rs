//! Magnetometer fits (pure maths, on nalgebra and the `levenberg-marquardt`
//! crate): a sphere (offsets and one radius), then an ellipsoid (offsets
//! and the symmetric soft-iron matrix, the radius held), in three
//! dimensions for a vehicle tumbled on the bench or two for one turned in
//! the water.
//!
//! In: samples (mGauss) and a starting model. Out: the model that makes
//! `|D * (s + offsets)|` closest to the radius for every sample, in
//! ArduPilot's convention (`COMPASS_OFS` are the offsets, `COMPASS_DIA/ODI`
//! the matrix D), and the fit's RMS residual, mGauss (ArduPilot's fitness).

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::storage::Owned;
use nalgebra::{DMatrix, DVector, Dyn};

/// Offsets, soft-iron matrix and radius in `N` = 2 or 3 dimensions.
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipsoid {
    /// Added to a sample before the matrix, mGauss.
    pub offsets: Vec<f64>,
    /// The symmetric matrix D, row-major N x N.
    pub matrix: DMatrix<f64>,
    /// The field's strength the corrected samples lie at, mGauss.
    pub radius: f64,
}

impl Ellipsoid {
    /// No correction, at `radius`, in `n` dimensions.
    pub fn identity(n: usize, radius: f64) -> Ellipsoid {
        Ellipsoid {
            offsets: vec![0.0; n],
            matrix: DMatrix::identity(n, n),
            radius,
        }
    }

    /// The corrected sample `D * (s + offsets)`.
    pub fn correct(&self, s: &[f64]) -> DVector<f64> {
        let v = DVector::from_iterator(s.len(), s.iter().zip(&self.offsets).map(|(a, b)| a + b));
        &self.matrix * v
    }

    /// RMS of `radius - |corrected|` over `samples`, mGauss.
    pub fn fitness(&self, samples: &[Vec<f64>]) -> f64 {
        if samples.is_empty() {
            return f64::INFINITY;
        }
        let ss: f64 = samples
            .iter()
            .map(|s| (self.radius - self.correct(s).norm()).powi(2))
            .sum();
        (ss / samples.len() as f64).sqrt()
    }

    /// Diagonal, then off-diagonal (xy, xz, yz; or xy alone in 2-D).
    pub fn diag_offdiag(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.offsets.len();
        let d = (0..n).map(|i| self.matrix[(i, i)]).collect();
        let o = if n == 3 {
            vec![
                self.matrix[(0, 1)],
                self.matrix[(0, 2)],
                self.matrix[(1, 2)],
            ]
        } else {
            vec![self.matrix[(0, 1)]]
        };
        (d, o)
    }
}

/// Which terms a fit moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Terms {
    /// Offsets and radius (the matrix held).
    Sphere,
    /// Offsets and matrix (the radius held).
    Ellipsoid,
}

struct Problem<'a> {
    samples: &'a [Vec<f64>],
    model: Ellipsoid,
    terms: Terms,
}

/// The matrix entries a parameter vector moves: (row, col) pairs, the
/// diagonal first.
fn matrix_entries(n: usize) -> Vec<(usize, usize)> {
    let mut e: Vec<(usize, usize)> = (0..n).map(|i| (i, i)).collect();
    for i in 0..n {
        for j in i + 1..n {
            e.push((i, j));
        }
    }
    e
}

impl Problem<'_> {
    fn n(&self) -> usize {
        self.model.offsets.len()
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        let n = self.n();
        self.model.offsets.copy_from_slice(&x.as_slice()[..n]);
        match self.terms {
            Terms::Sphere => self.model.radius = x[n],
            Terms::Ellipsoid => {
                for (k, (i, j)) in matrix_entries(n).into_iter().enumerate() {
                    self.model.matrix[(i, j)] = x[n + k];
                    self.model.matrix[(j, i)] = x[n + k];
                }
            }
        }
    }

    fn params(&self) -> DVector<f64> {
        let n = self.n();
        let mut p = self.model.offsets.clone();
        match self.terms {
            Terms::Sphere => p.push(self.model.radius),
            Terms::Ellipsoid => p.extend(matrix_entries(n).iter().map(|e| self.model.matrix[*e])),
        }
        DVector::from_vec(p)
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        Some(DVector::from_iterator(
            self.samples.len(),
            self.samples
                .iter()
                .map(|s| self.model.radius - self.model.correct(s).norm()),
        ))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let n = self.n();
        let cols = self.params().len();
        let mut jac = DMatrix::zeros(self.samples.len(), cols);
        for (row, s) in self.samples.iter().enumerate() {
            let w =
                DVector::from_iterator(n, s.iter().zip(&self.model.offsets).map(|(a, b)| a + b));
            let v = &self.model.matrix * &w;
            let norm = v.norm();
            if norm <= 0.0 {
                return None;
            }
            let u = v / norm;
            // d|D w| / d offsets = u^T D.
            let du = self.model.matrix.transpose() * &u;
            for k in 0..n {
                jac[(row, k)] = -du[k];
            }
            match self.terms {
                Terms::Sphere => jac[(row, n)] = 1.0,
                Terms::Ellipsoid => {
                    for (k, (i, j)) in matrix_entries(n).into_iter().enumerate() {
                        let d = if i == j {
                            u[i] * w[i]
                        } else {
                            u[i] * w[j] + u[j] * w[i]
                        };
                        jac[(row, n + k)] = -d;
                    }
                }
            }
        }
        Some(jac)
    }
}

fn minimize(samples: &[Vec<f64>], start: &Ellipsoid, terms: Terms, iterations: usize) -> Ellipsoid {
    let problem = Problem {
        samples,
        model: start.clone(),
        terms,
    };
    let (done, _report) = LevenbergMarquardt::new()
        .with_patience(iterations)
        .minimize(problem);
    done.model
}

/// Fits offsets and radius with the matrix held at `start`'s.
pub fn fit_sphere(samples: &[Vec<f64>], start: &Ellipsoid) -> Ellipsoid {
    minimize(samples, start, Terms::Sphere, 20)
}

/// Fits offsets and matrix with the radius held at `start`'s.
pub fn fit_ellipsoid(samples: &[Vec<f64>], start: &Ellipsoid) -> Ellipsoid {
    minimize(samples, start, Terms::Ellipsoid, 40)
}

/// The starting model ArduPilot's calibrator uses: offsets the negative
/// of the samples' mean, no soft iron, the mean distance from it as radius.
pub fn initial_guess(samples: &[Vec<f64>]) -> Ellipsoid {
    let n = samples.first().map_or(3, |s| s.len());
    let mut model = Ellipsoid::identity(n, 0.0);
    let count = samples.len().max(1) as f64;
    for k in 0..n {
        model.offsets[k] = -samples.iter().map(|s| s[k]).sum::<f64>() / count;
    }
    model.radius = samples.iter().map(|s| model.correct(s).norm()).sum::<f64>() / count;
    model
}

/// Sphere then ellipsoid from the initial guess: the whole fit.
pub fn fit(samples: &[Vec<f64>]) -> Ellipsoid {
    let sphere = fit_sphere(samples, &initial_guess(samples));
    fit_ellipsoid(samples, &sphere)
}

#[cfg(test)]
mod tests {
    use super::*;
    use levenberg_marquardt::differentiate_numerically;
    use nalgebra::{Matrix3, Vector3};

    /// Points of a sphere of `r` seen through `E^-1` less `ofs`: what a
    /// distorted magnetometer reads, as ArduPilot's SITL makes it.
    fn distorted(e: Matrix3<f64>, ofs: Vector3<f64>, r: f64, count: usize) -> Vec<Vec<f64>> {
        let inv = e.try_inverse().unwrap();
        (0..count)
            .map(|i| {
                // A Fibonacci sphere: even coverage.
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / count as f64;
                let t = i as f64 * 2.399_963;
                let rho = (1.0 - z * z).sqrt();
                let b = Vector3::new(rho * t.cos(), rho * t.sin(), z) * r;
                let m = inv * b - ofs;
                vec![m.x, m.y, m.z]
            })
            .collect()
    }

    #[test]
    fn the_jacobian_is_the_residuals_derivative() {
        let samples = distorted(
            Matrix3::identity() * 1.1,
            Vector3::new(10.0, -5.0, 3.0),
            400.0,
            30,
        );
        for terms in [Terms::Sphere, Terms::Ellipsoid] {
            let mut start = initial_guess(&samples);
            start.matrix[(0, 1)] = 0.05;
            start.matrix[(1, 0)] = 0.05;
            let mut p = Problem {
                samples: &samples,
                model: start,
                terms,
            };
            let numeric = differentiate_numerically(&mut p).unwrap();
            let analytic = p.jacobian().unwrap();
            assert!((numeric - analytic).abs().max() < 1e-4, "{terms:?}");
        }
    }

    #[test]
    fn finds_hard_and_soft_iron_in_three_dimensions() {
        let e = Matrix3::new(1.08, 0.03, -0.02, 0.03, 0.95, 0.04, -0.02, 0.04, 1.02);
        let ofs = Vector3::new(130.0, -90.0, 50.0);
        let samples = distorted(e, ofs, 447.0, 300);
        let m = fit(&samples);
        for k in 0..3 {
            assert!((m.offsets[k] - ofs[k]).abs() < 0.5, "{:?}", m.offsets);
        }
        assert!(m.fitness(&samples) < 0.5, "{}", m.fitness(&samples));
        // The matrix up to the radius's scale.
        let scale = m.radius / 447.0;
        assert!(
            (m.matrix.clone() * (1.0 / scale) - DMatrix::from_iterator(3, 3, e.iter().copied()))
                .abs()
                .max()
                < 0.01
        );
    }

    #[test]
    fn fits_a_circle_in_two_dimensions() {
        let samples: Vec<Vec<f64>> = (0..200)
            .map(|i| {
                let t = i as f64 * 0.07;
                vec![200.0 * t.cos() * 1.1 - 40.0, 200.0 * t.sin() * 0.9 + 25.0]
            })
            .collect();
        let m = fit(&samples);
        assert!(
            (m.offsets[0] - 40.0).abs() < 0.5 && (m.offsets[1] + 25.0).abs() < 0.5,
            "{:?}",
            m.offsets
        );
        assert!(m.fitness(&samples) < 0.5);
    }
}
