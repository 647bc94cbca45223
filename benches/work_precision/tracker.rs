//! One instrumented run: the iterate at each tolerance, from a single minimisation. The
//! `Tracker` sees every evaluation and every accepted iterate of a solver (through `Tracked`,
//! the energy as the solvers see it) and keeps, for each tolerance, the first iterate whose
//! residual reaches it, timed with the bookkeeping subtracted; a `Run` is what it found.

use crate::problem::{Answer, Problem};
use crate::{LEVELS, TOLERANCES};
use codend::model::TotalEnergy;
use codend::scene::EnergyObjective;
use codend::solver::{Objective, Progress, SparseHessian, Termination};
use std::cell::RefCell;
use std::time::Instant;

#[derive(Clone, Copy, Debug)]
pub struct Point {
    /// Time from the start of the run, s (bookkeeping subtracted).
    pub seconds: f64,
    pub iteration: usize,
    pub answer: Answer,
}

#[derive(Clone, Debug)]
pub struct Run {
    /// Where the residual first reached each tolerance (None: never).
    pub reached: [Option<Point>; LEVELS],
    /// The starting point.
    pub start: Point,
    /// Where the run stopped.
    pub end: Point,
    pub termination: Termination,
}

#[derive(Default)]
pub struct TrackState {
    /// Bookkeeping time to subtract, s.
    overhead: f64,
    /// First tolerance not reached yet.
    next: usize,
    pub reached: [Option<Point>; LEVELS],
    pub start: Option<Point>,
    /// Evaluated points of the current iteration whose residual reaches `TOLERANCES[next]`:
    /// (value, residual, x). The accepted point is one of them, identified by its value and
    /// residual, which the solver reports bit for bit.
    candidates: Vec<(f64, f64, Vec<f64>)>,
    spare: Vec<Vec<f64>>,
    evaluations: usize,
}

pub struct Tracker<'a> {
    problem: &'a Problem,
    energy: &'a TotalEnergy,
    start: Instant,
    pub state: RefCell<TrackState>,
}

impl<'a> Tracker<'a> {
    /// Times from `start`, minus `untimed` seconds already spent on work the library would not
    /// do (a duplicate of a structure the scene built).
    pub fn new(
        problem: &'a Problem,
        energy: &'a TotalEnergy,
        start: Instant,
        untimed: f64,
    ) -> Self {
        Tracker {
            problem,
            energy,
            start,
            state: RefCell::new(TrackState {
                overhead: untimed,
                ..Default::default()
            }),
        }
    }

    pub fn seconds(&self, now: Instant, s: &TrackState) -> f64 {
        (now - self.start).as_secs_f64() - s.overhead
    }

    pub fn answer(&self, z: &[f64], residual: f64) -> Answer {
        let mut positions = Vec::new();
        self.energy.positions(z, &mut positions);
        self.problem.answer(&positions, residual)
    }

    /// Called after every value-and-gradient evaluation.
    fn evaluated(&self, x: &[f64], value: f64, grad: &[f64]) {
        let now = Instant::now();
        let mut s = self.state.borrow_mut();
        let residual = TotalEnergy::max_nodal_force(grad);
        if s.next < LEVELS && residual <= TOLERANCES[s.next] {
            let mut buffer = s.spare.pop().unwrap_or_default();
            buffer.clear();
            buffer.extend_from_slice(x);
            s.candidates.push((value, residual, buffer));
        }
        s.evaluations += 1;
        if s.evaluations == 1 {
            // The starting point: tolerances it already meets stop the solver right here.
            s.start = Some(Point {
                seconds: self.seconds(now, &s),
                iteration: 0,
                answer: self.answer(x, residual),
            });
            self.accepted(&mut s, now, 0, value, residual);
        }
        s.overhead += now.elapsed().as_secs_f64();
    }

    /// Called once per iteration with the accepted point.
    pub fn progress(&self, p: Progress) {
        let now = Instant::now();
        let mut s = self.state.borrow_mut();
        self.accepted(&mut s, now, p.iteration, p.value, p.residual);
        s.overhead += now.elapsed().as_secs_f64();
    }

    fn accepted(
        &self,
        s: &mut TrackState,
        now: Instant,
        iteration: usize,
        value: f64,
        residual: f64,
    ) {
        if s.next < LEVELS && residual <= TOLERANCES[s.next] {
            let seconds = self.seconds(now, s);
            let i = s
                .candidates
                .iter()
                .position(|c| {
                    c.0.to_bits() == value.to_bits() && c.1.to_bits() == residual.to_bits()
                })
                .expect("the accepted point is one of the evaluated ones");
            let answer = self.answer(&s.candidates[i].2, residual);
            while s.next < LEVELS && residual <= TOLERANCES[s.next] {
                let k = s.next;
                s.reached[k] = Some(Point {
                    seconds,
                    iteration,
                    answer,
                });
                s.next += 1;
            }
        }
        let done = std::mem::take(&mut s.candidates);
        s.spare.extend(done.into_iter().map(|c| c.2));
    }
}

/// The energy as the solvers see it, reporting each evaluation to the tracker.
pub struct Tracked<'t, 'a>(pub &'t Tracker<'a>);

impl Objective for Tracked<'_, '_> {
    fn dim(&self) -> usize {
        self.0.energy.dim()
    }
    fn value(&mut self, x: &[f64]) -> f64 {
        self.0.energy.value(x)
    }
    fn value_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        let value = self.0.energy.value_gradient(x, grad);
        self.0.evaluated(x, value, grad);
        value
    }
    fn residual(&self, grad: &[f64]) -> f64 {
        TotalEnergy::max_nodal_force(grad)
    }
    fn value_offset(&self) -> f64 {
        self.0.energy.value_offset()
    }
}

impl SparseHessian for Tracked<'_, '_> {
    fn hessian_pattern(&self) -> (&[usize], &[usize]) {
        let p = self.0.energy.pattern();
        (&p.col_ptr, &p.row_idx)
    }
    fn hessian_values(&mut self, x: &[f64], values: &mut [f64]) {
        self.0.energy.hessian_values(x, values)
    }
    // Every method of the trait goes to the library's adaptor: a default left in place here
    // would make these runs differ from the scene's.
    fn set_regularisation(&mut self, scale: f64) {
        EnergyObjective(self.0.energy).set_regularisation(scale)
    }
}
