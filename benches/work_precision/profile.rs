//! Where the time of a cold solve and of a warm step goes on the paper circle: the pieces
//! (building the net, the energy, the sector solve of the initial guess, gradient, Hessian,
//! symbolic and numeric factorisation, triangular solves, outputs) timed one by one through the
//! public API, and the lower bounds that follow.

use crate::common::median;
use crate::problem::{codend_spec, Problem};
use crate::runs::guess_of;
use crate::{Mode, PAPER_MESHES_ALONG};
use codend::model::{AxisymmetricCodend, LoadModel};
use codend::net::{Codend, CONE_STRETCH};
use codend::scene::{Scene, SceneConfig};
use codend::solver::{Newton, NewtonParams, Objective, SparseCholesky, SparseHessian};
use nalgebra::Vector3;
use std::fmt::Write as _;
use std::time::Instant;

/// The one-sector problem of the initial guess, as the solvers see it (as src/scene/initial.rs).
struct Sector<'a>(&'a AxisymmetricCodend);

impl Objective for Sector<'_> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn value(&mut self, x: &[f64]) -> f64 {
        self.0.value(x)
    }
    fn value_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
        self.0.value_gradient(x, g)
    }
    fn residual(&self, g: &[f64]) -> f64 {
        self.0.max_knot_force(g)
    }
}

impl SparseHessian for Sector<'_> {
    fn hessian_pattern(&self) -> (&[usize], &[usize]) {
        self.0.pattern()
    }
    fn hessian_values(&mut self, x: &[f64], values: &mut [f64]) {
        self.0.hessian_values(x, values)
    }
}

/// The sector solve of the initial guess on its own (1e-9 N, from its cone), s.
fn sector_solve(config: &SceneConfig) -> f64 {
    let codend = Codend::new(codend_spec(config), config.opening).expect("cod-end");
    let points = codend.opening_positions();
    let perimeter: f64 = (0..points.len())
        .map(|c| (points[(c + 1) % points.len()] - points[c]).norm())
        .sum();
    // As src/scene/initial.rs: a circle's own radius, else the equal-perimeter circle's.
    let radius = match config.opening {
        codend::net::Opening::Ellipse { a, b } if a == b => a,
        _ => perimeter / (2.0 * std::f64::consts::PI),
    };
    let (axial, radial) = match config.loads {
        LoadModel::Paper {
            drag_per_knot,
            lift_per_knot,
            reference_speed,
        } => {
            let s = (Vector3::from(config.flow).norm() / reference_speed).powi(2);
            (drag_per_knot * s, lift_per_knot * s)
        }
        _ => panic!("the benchmark uses the paper's loads"),
    };
    let t = Instant::now();
    let problem = AxisymmetricCodend::new(
        codend.spec.meshes_around,
        codend.spec.rows(),
        codend.spec.mesh_side,
        radius,
        config.law.clone(),
        axial,
        radial,
    );
    let mut z = problem.cone(CONE_STRETCH);
    let mut sector = Sector(&problem);
    let mut newton = Newton::new(&sector).expect("sector pattern");
    let params = NewtonParams {
        tolerance: 1e-9,
        max_iterations: 500,
        ..Default::default()
    };
    let report = newton.minimise(&mut sector, &mut z, &params, |_| {});
    assert!(
        report.termination.converged(),
        "sector solve: {}",
        report.termination
    );
    t.elapsed().as_secs_f64()
}

/// Where the time of a cold solve and of a warm step goes on the paper circle, and the lower
/// bounds that follow: the pieces timed one by one through the public API.
pub fn profile_section(md: &mut String, mode: &Mode) {
    let repeats = if mode.quick { 3 } else { 9 };
    let config = SceneConfig::builtin("paper-circle").expect("built-in");
    let problem = Problem::new(&config);
    let time = |f: &mut dyn FnMut()| {
        median(
            (0..repeats)
                .map(|_| {
                    let t = Instant::now();
                    f();
                    t.elapsed().as_secs_f64()
                })
                .collect(),
        )
    };
    let spec = codend_spec(&config);
    let net_build = time(&mut || {
        Codend::new(spec, config.opening).expect("cod-end");
    });
    let unsolved = time(&mut || {
        Scene::unsolved(&config, None).expect("scene");
    });
    let energy_build = time(&mut || {
        problem.energy();
    });
    let sector = median((0..repeats).map(|_| sector_solve(&config)).collect());
    let guess = guess_of(&config);
    let mut energy = problem.energy();
    energy.set_reference(&guess);
    energy.set_loads(&problem.loads);
    let z = vec![0.0; energy.dim()];
    let mut grad = vec![0.0; energy.dim()];
    let gradient = time(&mut || {
        energy.value_gradient(&z, &mut grad);
    });
    let pattern = energy.pattern().clone();
    let mut values = vec![0.0; pattern.row_idx.len()];
    let hessian = time(&mut || energy.hessian_values(&z, &mut values));
    let symbolic = time(&mut || {
        SparseCholesky::new(pattern.dim, &pattern.col_ptr, &pattern.row_idx).expect("pattern");
    });
    let mut cholesky =
        SparseCholesky::new(pattern.dim, &pattern.col_ptr, &pattern.row_idx).expect("pattern");
    let mut factorised = true;
    let numeric = time(&mut || factorised &= cholesky.factorise(&values).is_ok());
    let mut rhs = grad.clone();
    let solve = time(&mut || {
        rhs.copy_from_slice(&grad);
        cholesky.solve_in_place(&mut rhs);
    });
    let outputs = time(&mut || {
        problem.answer(&guess, 0.0);
        codend::scene::nodal_residual(&problem.net, &problem.law, &guess, &problem.loads);
    });
    let guess_rest = unsolved - net_build - energy_build - sector - outputs;
    let cold_bound = unsolved + symbolic + gradient;
    let newton_step = hessian + numeric + solve + gradient;
    let warm_bound = solve + 2.0 * gradient;
    let ms = |v: f64| format!("{:.2}", v * 1e3);
    writeln!(
        md,
        "## Where the time goes (paper-circle, medians of {repeats})\n\n\
         | piece | ms |\n|---|---|\n\
         | `Scene::unsolved`: net, energy, sector guess, outputs of the guess | {} |\n\
         | of which building the net (`Codend::new`) | {} |\n\
         | of which the energy and its Hessian pattern (`TotalEnergy::new`) | {} |\n\
         | of which the sector solve (~{} unknowns, Newton to 1e-9 N) | {} |\n\
         | of which the outputs of the guess (as the row below) | {} |\n\
         | of which the rest: mapping the sector onto the net (`map_to_net`) | {} |\n\
         | one value + gradient evaluation | {} |\n\
         | one Hessian assembly | {} |\n\
         | symbolic analysis (AMD, supernodes; once per net) | {} |\n\
         | one numeric factorisation{} | {} |\n\
         | one triangular solve pair | {} |\n\
         | outputs (twine forces, nodal residual) | {} |\n\n\
         Lower bounds with this design: a cold solve costs at least the scene build, the \
         symbolic analysis (done before the first iteration even when none is needed) and one \
         gradient: **{} ms** as the code stands, **{} ms** without the mapping; each Newton \
         step adds a Hessian, a factorisation, a solve and a gradient (**{} ms**). A warm step \
         needs at least one solve with a kept factorisation and two gradients (the step and the \
         check): **{} ms**; without a factorisation to reuse, one step more.\n",
        ms(unsolved),
        ms(net_build),
        ms(energy_build),
        2 * (2 * PAPER_MESHES_ALONG - 1) + 1,
        ms(sector),
        ms(outputs),
        ms(guess_rest),
        ms(gradient),
        ms(hessian),
        ms(symbolic),
        if factorised {
            ""
        } else {
            " (**failed: not positive definite at the guess**)"
        },
        ms(numeric),
        ms(solve),
        ms(outputs),
        ms(cold_bound),
        ms(cold_bound - guess_rest),
        ms(newton_step),
        ms(warm_bound),
    )
    .unwrap();
}
