//! The sparse Cholesky on the paper net's Hessian (30,903 unknowns): symbolic analysis,
//! numeric factorisation and solve, for faer's supernodal and simplicial factorisations with
//! the scalar AMD ordering and with AMD on the 3×3 node blocks. Medians of repeated runs.
//!
//! Then faer's two factorisations (and its own choice between them) on the Hessians the
//! solver factorises: three nets, each whole, folded on the mirror in z = 0 (a half) and on
//! both mirrors (a quarter), at the equilibrium on the 0.8 m circle at 1 m/s.
//!
//! `cargo bench --bench cholesky` (env `CODEND_BENCH_REPEATS`, default 9, or 3 with
//! `CODEND_BENCH_QUICK=1`). Prints a Markdown section and writes it to `target/bench/cholesky.md`.

use codend::model::{LoadModel, SlackStiffness, TotalEnergy};
use codend::net::{CodendSpec, Mirror, Opening};
use codend::scene::{NetSource, Scene, SceneConfig};
use codend::solver::{Precision, SparseCholesky, Variant};
use nalgebra::Vector3;
use std::fmt::Write as _;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let quick = std::env::var("CODEND_BENCH_QUICK").is_ok_and(|v| !v.is_empty() && v != "0");
    let repeats: usize = std::env::var("CODEND_BENCH_REPEATS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(if quick { 3 } else { 9 })
        .max(1);
    let mut md = String::new();
    let config = SceneConfig::builtin("paper-circle").expect("built-in");
    let scene = Scene::new(&config, None).expect("paper net solves");
    let codend = scene.codend().expect("cod-end");
    let mut energy = TotalEnergy::new(scene.net(), scene.law().clone(), SlackStiffness::default());
    energy.set_reference(scene.positions());
    let radial: Vec<_> = (0..scene.net().nodes.len())
        .map(|i| codend.radial_direction(i))
        .collect();
    let mut loads = vec![Vector3::zeros(); radial.len()];
    LoadModel::paper().nodal_loads(scene.net(), &radial, Vector3::x(), &mut loads);
    energy.set_loads(&loads);
    let z = vec![0.0; energy.dim()];
    let pattern = energy.pattern().clone();
    let mut values = vec![0.0; pattern.row_idx.len()];
    energy.hessian_values(&z, &mut values);
    let mut rhs0 = vec![0.0; energy.dim()];
    energy.value_gradient(&z, &mut rhs0);
    rhs0.iter_mut().for_each(|v| *v = 1.0 + *v);

    writeln!(
        md,
        "## Sparse Cholesky on the paper net's Hessian ({} unknowns, {} stored lower entries)\n\n\
         Command: `{}cargo bench --bench cholesky`; medians of {repeats} runs, sequential.\n",
        pattern.dim,
        pattern.row_idx.len(),
        if quick { "CODEND_BENCH_QUICK=1 " } else { "" },
    )
    .unwrap();
    writeln!(
        md,
        "| variant | symbolic ms | numeric ms | solve ms | faer's solve ms | factor entries | supernodal |"
    )
    .unwrap();
    writeln!(md, "|---|---|---|---|---|---|---|").unwrap();
    for (name, block) in [
        ("faer, AMD on unknowns", 1),
        ("faer, AMD on node blocks", 3),
    ] {
        let mut symbolic = Vec::new();
        let mut numeric = Vec::new();
        let mut solve = Vec::new();
        let mut faer_solve = Vec::new();
        let mut last = None;
        for _ in 0..repeats {
            let t = Instant::now();
            let mut chol =
                SparseCholesky::with_blocks(pattern.dim, &pattern.col_ptr, &pattern.row_idx, block)
                    .expect("pattern");
            symbolic.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            chol.factorise(&values)
                .expect("positive definite at equilibrium");
            numeric.push(t.elapsed().as_secs_f64() * 1e3);
            let mut rhs = rhs0.clone();
            let t = Instant::now();
            chol.solve_in_place(&mut rhs);
            solve.push(t.elapsed().as_secs_f64() * 1e3);
            let mut rhs = rhs0.clone();
            let t = Instant::now();
            chol.solve_columns_by_faer(&mut rhs, 1);
            faer_solve.push(t.elapsed().as_secs_f64() * 1e3);
            last = Some(chol);
        }
        let chol = last.expect("ran");
        writeln!(
            md,
            "| {name} | {:.1} | {:.1} | {:.2} | {:.2} | {} | {} |",
            median(symbolic),
            median(numeric),
            median(solve),
            median(faer_solve),
            chol.factor_entries(),
            chol.is_supernodal()
        )
        .unwrap();
    }
    variants(&mut md, repeats);
    print!("{md}");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).expect("target/bench");
    std::fs::write(dir.join("cholesky.md"), &md).expect("write");
}

/// Numeric factorisation and solve times of each of faer's variants on the Hessians of three
/// nets, whole and folded.
fn variants(md: &mut String, repeats: usize) {
    writeln!(
        md,
        "\n### Supernodal or simplicial: the factorisations the solver runs\n\n\
         Each net at its equilibrium on the 0.8 m circle (the 20×10 net on a 0.4 m one) at \
         1 m/s under the paper's loads; its Hessian whole, folded on the mirror in z = 0 \
         (half) and on both mirrors (quarter). Numeric factorisation and one solve, medians \
         of {repeats}; `auto` is faer's own choice (by flops per factor entry). The supernodal \
         numeric factorisation and solve are codend's own (`supernodal_factor.rs`, \
         `supernodal_solve.rs`), faer's on the same structure beside them (timed alternately \
         in the same loop); f32: the factor in single precision, as the corrector keeps it.\n\n\
         | net | reduction | unknowns | auto picks | supernodal numeric ms | faer's supernodal numeric ms | f32 numeric ms | faer's f32 numeric ms | simplicial numeric ms | supernodal solve ms | faer's supernodal solve ms | f32 solve ms | faer's f32 solve ms | simplicial solve ms |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    .unwrap();
    let nets = [
        (
            "20×10",
            CodendSpec {
                meshes_around: 20,
                meshes_along: 10,
                mesh_side: 0.1,
            },
            0.4,
        ),
        (
            "50×26",
            CodendSpec {
                meshes_around: 50,
                meshes_along: 26,
                mesh_side: 0.1,
            },
            0.8,
        ),
        ("paper 100×52", CodendSpec::paper(), 0.8),
    ];
    let mut lu_md = format!(
        "\n### codend's supernodal LU: the Morison preconditioner's factorisation\n\n\
         The same Hessians factorised as an LU without pivoting (`factorise_lu` with both \
         triangles the Hessian's: the factorisation the corrector runs on the Morison Jacobian, \
         `supernodal_lu.rs`, on the Cholesky's structure), timed in the same loop as the \
         supernodal Cholesky beside it; medians of {repeats}.\n\n\
         | net | reduction | unknowns | LU numeric ms | Cholesky numeric ms | f32 LU numeric ms | f32 Cholesky numeric ms |\n\
         |---|---|---|---|---|---|---|\n"
    );
    for (label, spec, radius) in nets {
        let config = SceneConfig {
            net: NetSource::Codend(spec),
            opening: Opening::Ellipse {
                a: radius,
                b: radius,
            },
            ..Default::default()
        };
        let scene = Scene::new(&config, None).expect("the circle solves");
        let codend = scene.codend().expect("cod-end");
        let net = scene.net();
        let radial: Vec<_> = (0..net.nodes.len())
            .map(|i| codend.radial_direction(i))
            .collect();
        let mut loads = vec![Vector3::zeros(); radial.len()];
        LoadModel::paper().nodal_loads(net, &radial, Vector3::x(), &mut loads);
        let mirrors: Vec<Mirror> = [2, 1]
            .into_iter()
            .map(|axis| Mirror::in_plane(net, axis).expect("an even diamond net is symmetric"))
            .collect();
        for (reduction, kept) in [("whole", 0), ("half", 1), ("quarter", 2)] {
            let mut energy = TotalEnergy::new(net, scene.law().clone(), SlackStiffness::default());
            energy.set_mirrors(&mirrors[..kept]);
            energy.set_reference(scene.positions());
            energy.set_loads(&loads);
            let z = vec![0.0; energy.dim()];
            let pattern = energy.pattern().clone();
            let mut values = vec![0.0; pattern.row_idx.len()];
            energy.hessian_values(&z, &mut values);
            let analyse = |variant| {
                SparseCholesky::with_variant(
                    pattern.dim,
                    &pattern.col_ptr,
                    &pattern.row_idx,
                    1,
                    usize::MAX,
                    variant,
                )
                .expect("pattern")
            };
            let auto = if analyse(Variant::Auto).is_supernodal() {
                "supernodal"
            } else {
                "simplicial"
            };
            // (numeric, codend's solve, faer's solve, faer's numeric, LU numeric) of each
            // variant and precision.
            let mut times = Vec::new();
            for (variant, precision) in [
                (Variant::Supernodal, Precision::Double),
                (Variant::Supernodal, Precision::Single),
                (Variant::Simplicial, Precision::Double),
            ] {
                let mut chol = analyse(variant);
                chol.set_precision(precision);
                let (mut numeric, mut solve, mut faer) = (Vec::new(), Vec::new(), Vec::new());
                let mut faer_numeric = Vec::new();
                let mut lu = Vec::new();
                for _ in 0..repeats {
                    if variant == Variant::Supernodal {
                        // The Hessian as an LU's two triangles: the factorisation of the
                        // Morison Jacobian's preconditioner on the same structure.
                        let t = Instant::now();
                        chol.factorise_lu(&values, &values)
                            .expect("regular leading minors at equilibrium");
                        lu.push(t.elapsed().as_secs_f64() * 1e3);
                    }
                    let t = Instant::now();
                    chol.factorise_by_faer(&values)
                        .expect("positive definite at equilibrium");
                    faer_numeric.push(t.elapsed().as_secs_f64() * 1e3);
                    let t = Instant::now();
                    chol.factorise(&values)
                        .expect("positive definite at equilibrium");
                    numeric.push(t.elapsed().as_secs_f64() * 1e3);
                    let mut rhs = vec![1.0; pattern.dim];
                    let t = Instant::now();
                    chol.solve_in_place(&mut rhs);
                    solve.push(t.elapsed().as_secs_f64() * 1e3);
                    let mut rhs = vec![1.0; pattern.dim];
                    let t = Instant::now();
                    chol.solve_columns_by_faer(&mut rhs, 1);
                    faer.push(t.elapsed().as_secs_f64() * 1e3);
                }
                times.push((
                    median(numeric),
                    median(solve),
                    median(faer),
                    median(faer_numeric),
                    if lu.is_empty() { f64::NAN } else { median(lu) },
                ));
            }
            let [double, single, simplicial] = [times[0], times[1], times[2]];
            writeln!(
                lu_md,
                "| {label} | {reduction} | {} | {:.2} | {:.2} | {:.2} | {:.2} |",
                pattern.dim, double.4, double.0, single.4, single.0
            )
            .unwrap();
            writeln!(
                md,
                "| {label} | {reduction} | {} | {auto} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
                pattern.dim,
                double.0,
                double.3,
                single.0,
                single.3,
                simplicial.0,
                double.1,
                double.2,
                single.1,
                single.2,
                simplicial.1
            )
            .unwrap();
        }
    }
    md.push_str(&lu_md);
}
