//! Where the time of a cold solve and of a warm step goes on the paper circle: the pieces
//! (building the net, the energy, the sector solve of the initial guess, gradient, Hessian,
//! symbolic and numeric factorisation, triangular solves, outputs) timed one by one through the
//! public API, and the lower bounds that follow.

use crate::common::median;
use crate::problem::{codend_spec, Problem};
use crate::runs::guess_of;
use crate::{Mode, PAPER_MESHES_ALONG};
use codend::net::Codend;
use codend::scene::{Scene, SceneConfig};
use codend::solver::SparseCholesky;
use nalgebra::Vector3;
use std::fmt::Write as _;
use std::time::Instant;

/// The library's initial guess on its own (`codend::scene::initial_guess`: the sector solve to
/// 1e-9 N, by continuation in the law's stiffness where it is stiff for its load, and its
/// mapping onto the net), s.
fn initial_guess(config: &SceneConfig) -> f64 {
    let codend = Codend::new(codend_spec(config), config.opening).expect("cod-end");
    let speed = Vector3::from(config.flow).norm();
    let t = Instant::now();
    let guess = codend::scene::initial_guess(&codend, &config.law, &config.loads, speed);
    let elapsed = t.elapsed().as_secs_f64();
    assert_eq!(guess.len(), codend.net.nodes.len());
    elapsed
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
    let sector = median((0..repeats).map(|_| initial_guess(&config)).collect());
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
        codend::model::largest_residual_force(
            &problem.net,
            &problem.law,
            None,
            &guess,
            &problem.loads,
        );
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
         | of which the initial guess: the sector solve (~{} unknowns, Newton to 1e-9 N) and its mapping onto the net (`scene::initial_guess`) | {} |\n\
         | of which the outputs of the guess (as the row below) | {} |\n\
         | of which the rest (the scene's own set-up) | {} |\n\
         | one value + gradient evaluation | {} |\n\
         | one Hessian assembly | {} |\n\
         | symbolic analysis (AMD, supernodes; once per net) | {} |\n\
         | one numeric factorisation{} | {} |\n\
         | one triangular solve pair | {} |\n\
         | outputs (twine forces, nodal residual) | {} |\n\n\
         Lower bounds with this design: a cold solve costs at least the scene build, the \
         symbolic analysis (done before the first iteration even when none is needed) and one \
         gradient: **{} ms** as the code stands, **{} ms** without the scene's own set-up; each Newton \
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
