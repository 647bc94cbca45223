//! Factorising a symmetric matrix that may not be positive definite (slack twines leave the
//! elastic Hessian singular): the smallest diagonal shift of a schedule with which the
//! Cholesky factorisation succeeds, added in place and taken back after each failure, without
//! allocating. Newton, the warm steps' corrector and Newton–Krylov's preconditioner each use it
//! with their own schedule.

use super::cholesky::{CholeskyError, SparseCholesky};

/// The diagonal shifts tried in turn, relative to the largest absolute diagonal entry: `start`
/// (0: the matrix as it is), then after each failure `first` if the last try was unshifted,
/// else `growth` times the last shift; no shift above `largest`, and at most `tries`
/// factorisations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShiftSchedule {
    pub start: f64,
    pub first: f64,
    pub growth: f64,
    pub largest: f64,
    pub tries: usize,
}

/// What a shifted factorisation did: the relative shift that worked (or why none did), and
/// the numeric factorisations it took.
#[derive(Clone, Debug, PartialEq)]
pub struct Shifted {
    pub result: Result<f64, CholeskyError>,
    pub factorisations: usize,
}

impl SparseCholesky {
    /// Factorises `values` (pattern order) with the first shift of `schedule` that succeeds.
    /// On success `values` holds the shifted matrix that was factorised; on failure the
    /// matrix as given (each shift subtracted again, to rounding). A failure other than
    /// [`CholeskyError::NotPositiveDefinite`] ends the tries.
    pub fn factorise_shifted(&mut self, values: &mut [f64], schedule: &ShiftSchedule) -> Shifted {
        let scale = self
            .diagonal_positions()
            .iter()
            .map(|&p| values[p].abs())
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let mut relative = schedule.start;
        let mut factorisations = 0;
        while factorisations < schedule.tries && relative <= schedule.largest {
            let added = relative * scale;
            self.add_to_diagonal(values, added);
            factorisations += 1;
            match self.factorise(values) {
                Ok(()) => {
                    return Shifted {
                        result: Ok(relative),
                        factorisations,
                    }
                }
                Err(CholeskyError::NotPositiveDefinite) => {
                    self.add_to_diagonal(values, -added);
                    relative = if relative == 0.0 {
                        schedule.first
                    } else {
                        relative * schedule.growth
                    };
                }
                Err(e) => {
                    return Shifted {
                        result: Err(e),
                        factorisations,
                    }
                }
            }
        }
        Shifted {
            result: Err(CholeskyError::NotPositiveDefinite),
            factorisations,
        }
    }

    fn add_to_diagonal(&self, values: &mut [f64], added: f64) {
        if added != 0.0 {
            for &p in self.diagonal_positions() {
                values[p] += added;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 2×2 matrix [[d, 1], [1, d]] (lower triangle): positive definite iff d > 1.
    fn two_by_two(d: f64) -> (SparseCholesky, Vec<f64>) {
        let cholesky = SparseCholesky::new(2, &[0, 2, 3], &[0, 1, 1]).unwrap();
        (cholesky, vec![d, 1.0, d])
    }

    const SCHEDULE: ShiftSchedule = ShiftSchedule {
        start: 0.0,
        first: 1e-3,
        growth: 10.0,
        largest: 1.0,
        tries: 10,
    };

    #[test]
    fn a_positive_definite_matrix_is_factorised_unshifted() {
        let (mut c, mut v) = two_by_two(2.0);
        let s = c.factorise_shifted(&mut v, &SCHEDULE);
        assert_eq!(s.result, Ok(0.0));
        assert_eq!(s.factorisations, 1);
        assert_eq!(v, vec![2.0, 1.0, 2.0]);
    }

    #[test]
    fn the_first_shift_of_the_schedule_that_works_is_taken() {
        // d = 0.25 needs a shift above 0.75, relative to the diagonal above 3: 0, 1e-3,
        // 1e-2, 1e-1 and 1 fail, and 10 is past the largest shift.
        let (mut c, mut v) = two_by_two(0.25);
        let s = c.factorise_shifted(&mut v, &SCHEDULE);
        assert_eq!(s.result, Err(CholeskyError::NotPositiveDefinite));
        assert_eq!(s.factorisations, 5);
        // Each failed shift taken back, to rounding of the diagonal's size.
        assert!(
            (v[0] - 0.25).abs() < 1e-15 && (v[2] - 0.25).abs() < 1e-15,
            "{v:?}"
        );
        // d = 0.9 needs more than 0.1 / 0.9 ≈ 0.111 relative: 1e-3, 1e-2, 1e-1 fail, 1 works.
        let (mut c, mut v) = two_by_two(0.9);
        let s = c.factorise_shifted(&mut v, &SCHEDULE);
        assert_eq!(s.result, Ok(1.0));
        assert_eq!(s.factorisations, 5);
        assert!((v[0] - 1.8).abs() < 1e-15, "{v:?}");
    }

    #[test]
    fn the_tries_cap_the_factorisations() {
        let (mut c, mut v) = two_by_two(0.25);
        let schedule = ShiftSchedule {
            tries: 2,
            ..SCHEDULE
        };
        let s = c.factorise_shifted(&mut v, &schedule);
        assert_eq!(s.result, Err(CholeskyError::NotPositiveDefinite));
        assert_eq!(s.factorisations, 2);
    }

    #[test]
    fn a_remembered_shift_is_tried_first() {
        let (mut c, mut v) = two_by_two(0.9);
        let schedule = ShiftSchedule {
            start: 1.0,
            ..SCHEDULE
        };
        let s = c.factorise_shifted(&mut v, &schedule);
        assert_eq!(s.result, Ok(1.0));
        assert_eq!(s.factorisations, 1);
    }
}
