//! Tests of `cholesky.rs`.

use super::*;

#[test]
fn solves_a_tridiagonal_system() {
    let n = 50;
    let mut col_ptr = vec![0];
    let mut row_idx = Vec::new();
    let mut values = Vec::new();
    for j in 0..n {
        row_idx.push(j);
        values.push(4.0);
        if j + 1 < n {
            row_idx.push(j + 1);
            values.push(-1.0);
        }
        col_ptr.push(row_idx.len());
    }
    let mut chol = SparseCholesky::new(n, &col_ptr, &row_idx).unwrap();
    chol.factorise(&values).unwrap();
    let x: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let mut b: Vec<f64> = (0..n)
        .map(|i| {
            4.0 * x[i] - if i > 0 { x[i - 1] } else { 0.0 } - if i + 1 < n { x[i + 1] } else { 0.0 }
        })
        .collect();
    chol.solve_in_place(&mut b);
    for i in 0..n {
        // well-conditioned (κ ≤ 3): error at rounding level
        assert!((b[i] - x[i]).abs() < 1e-13, "{i}");
    }
    values[0] = -1.0;
    assert_eq!(
        chol.factorise(&values),
        Err(CholeskyError::NotPositiveDefinite)
    );
}

/// Several right-hand sides in one pass give each column what it gets alone (to rounding),
/// in double and in single precision.
#[test]
fn solves_several_columns_as_each_alone() {
    let n = 30;
    let mut col_ptr = vec![0];
    let mut row_idx = Vec::new();
    let mut values = Vec::new();
    for j in 0..n {
        row_idx.push(j);
        values.push(3.0 + (j as f64).cos());
        if j + 1 < n {
            row_idx.push(j + 1);
            values.push(-1.0);
        }
        col_ptr.push(row_idx.len());
    }
    for precision in [Precision::Double, Precision::Single] {
        let mut chol = SparseCholesky::new(n, &col_ptr, &row_idx).unwrap();
        chol.set_precision(precision);
        chol.factorise(&values).unwrap();
        let columns = MAX_COLUMNS;
        let b: Vec<f64> = (0..n * columns)
            .map(|k| ((k * 7 + 3) as f64).sin())
            .collect();
        let mut together = b.clone();
        chol.solve_columns_in_place(&mut together, columns);
        for (j, column) in b.chunks(n).enumerate() {
            let mut alone = column.to_vec();
            chol.solve_in_place(&mut alone);
            // The supernodal solve blocks several columns differently from one (the same
            // sums in another order): equal to the rounding of the factor's precision in a
            // solve this well conditioned (κ ≤ 3), ε·n with a margin.
            let bound = match precision {
                Precision::Double => 1e-14,
                Precision::Single => 1e-6,
            };
            let scale = alone.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
            for (i, (a, b)) in together[j * n..(j + 1) * n].iter().zip(&alone).enumerate() {
                assert!(
                    (a - b).abs() <= bound * scale,
                    "{precision:?} column {j} row {i}: {a} against {b}"
                );
            }
        }
    }
}

/// A net-like matrix: `side × side` nodes of 3 unknowns on a grid, each coupled to its four
/// neighbours by a 3×3 block; strictly diagonally dominant (κ below ~10), so a solve's error
/// is a few ε of its factor's precision. Lower-triangle CSC pattern and values.
fn grid_of_blocks(side: usize) -> (usize, Vec<usize>, Vec<usize>, Vec<f64>) {
    let nodes = side * side;
    let dim = 3 * nodes;
    let neighbour = |a: usize, b: usize| {
        let (ra, ca, rb, cb) = (a / side, a % side, b / side, b % side);
        ra.abs_diff(rb) + ca.abs_diff(cb) == 1
    };
    let (mut col_ptr, mut row_idx, mut values) = (vec![0], Vec::new(), Vec::new());
    for j in 0..dim {
        let (nj, dj) = (j / 3, j % 3);
        for i in j..dim {
            let (ni, di) = (i / 3, i % 3);
            let value = if ni == nj {
                if di == dj {
                    20.0 + (j as f64).sin()
                } else {
                    0.5
                }
            } else if neighbour(ni, nj) {
                -1.0 + 0.1 * ((di + 2 * dj) as f64)
            } else {
                continue;
            };
            row_idx.push(i);
            values.push(value);
        }
        col_ptr.push(row_idx.len());
    }
    (dim, col_ptr, row_idx, values)
}

/// `A x` for the lower-triangle CSC values of a symmetric `A`.
fn symmetric_product(col_ptr: &[usize], row_idx: &[usize], values: &[f64], x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    for j in 0..x.len() {
        for k in col_ptr[j]..col_ptr[j + 1] {
            let i = row_idx[k];
            y[i] += values[k] * x[j];
            if i != j {
                y[j] += values[k] * x[i];
            }
        }
    }
    y
}

/// The supernodal factorisation of a pattern by node blocks of 3, in `precision`.
fn supernodal(
    dim: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
    precision: Precision,
) -> SparseCholesky {
    let mut chol =
        SparseCholesky::with_variant(dim, col_ptr, row_idx, 3, usize::MAX, Variant::Supernodal)
            .unwrap();
    chol.set_precision(precision);
    chol
}

/// codend's own supernodal solve (`supernodal_solve.rs`) recovers a known solution, for one and
/// for several right-hand sides, in both precisions, and agrees with faer's solve on the same
/// factor.
#[test]
fn the_supernodal_solve_recovers_a_known_solution_and_agrees_with_faer() {
    let (dim, col_ptr, row_idx, values) = grid_of_blocks(12);
    for precision in [Precision::Double, Precision::Single] {
        let mut chol = supernodal(dim, &col_ptr, &row_idx, precision);
        assert!(chol.is_supernodal() && chol.plan.is_some());
        chol.factorise(&values).unwrap();
        // κ < 10 (diagonal dominance: Gershgorin bounds the spectrum in [20 − 1 − 4·1.3, 21 +
        // 1 + 4·1.3]): errors are ~10 ε, bounded with a margin.
        let bound = match precision {
            Precision::Double => 1e-13,
            Precision::Single => 1e-5,
        };
        for columns in [1, 4] {
            let x: Vec<f64> = (0..dim * columns)
                .map(|k| ((k * 13 + 5) as f64).cos())
                .collect();
            let mut b: Vec<f64> = x
                .chunks(dim)
                .flat_map(|c| symmetric_product(&col_ptr, &row_idx, &values, c))
                .collect();
            let original = b.clone();
            chol.solve_columns_in_place(&mut b, columns);
            for (k, (got, want)) in b.iter().zip(&x).enumerate() {
                assert!(
                    (got - want).abs() <= bound,
                    "{precision:?} {columns} columns, {k}: {got} vs {want}"
                );
            }
            // faer's own supernodal solve on the same factor.
            let mut theirs = original;
            chol.solve_columns_by_faer(&mut theirs, columns);
            for (k, (ours, faer)) in b.iter().zip(&theirs).enumerate() {
                assert!(
                    (ours - faer).abs() <= bound,
                    "{precision:?} {columns} columns, {k}: {ours} vs faer {faer}"
                );
            }
        }
    }
}

/// The factor values of `chol`'s last factorisation, in double precision.
fn factor_values(chol: &SparseCholesky) -> Vec<f64> {
    match &chol.factor {
        Factor::Double(factor, _) => factor.clone(),
        Factor::Single { factor, .. } => factor.iter().map(|&v| v as f64).collect(),
    }
}

/// codend's own supernodal numeric factorisation (`supernodal_factor.rs`) gives faer's factor
/// on the same structure, entry by entry, in both precisions; a second factorisation of other
/// values in the same storage gives what a fresh one does; a pivot that is not positive or not
/// a number is refused.
#[test]
fn the_supernodal_factorisation_agrees_with_faer() {
    let (dim, col_ptr, row_idx, values) = grid_of_blocks(12);
    for precision in [Precision::Double, Precision::Single] {
        let mut chol = supernodal(dim, &col_ptr, &row_idx, precision);
        assert!(chol.numeric.is_some());
        // Another matrix first, so the storage holds a stale factor.
        let other: Vec<f64> = values.iter().map(|v| v * 1.5 + 0.01).collect();
        chol.factorise(&other).unwrap();
        chol.factorise(&values).unwrap();
        let ours = factor_values(&chol);
        chol.factorise_by_faer(&values).unwrap();
        let theirs = factor_values(&chol);
        // The same sums in another order: entries of L are O(√20) and the matrix has κ < 10
        // (see the solve's test), so they agree to ~10 ε of the precision, with a margin.
        let bound = match precision {
            Precision::Double => 1e-13,
            Precision::Single => 1e-5,
        };
        // Only the lower triangle of a diagonal block is the factor (faer leaves other
        // values above it).
        let plan = chol.plan.as_ref().unwrap();
        let mut compared = 0;
        for sn in &plan.supernodes {
            let (w, ld) = (sn.ncols as usize, (sn.ncols + sn.rows_len) as usize);
            for c in 0..w {
                for r in c..ld {
                    let k = sn.values + c * ld + r;
                    let (a, b) = (ours[k], theirs[k]);
                    assert!(
                        (a - b).abs() <= bound,
                        "{precision:?} entry {k}: {a} vs faer {b}"
                    );
                    compared += usize::from(b != 0.0);
                }
            }
        }
        // Every structural entry of a factor of this size is compared, and most are not zero.
        assert!(compared > ours.len() / 2, "{compared} of {}", ours.len());
        let mut bad = values.clone();
        bad[chol.diagonal_positions()[dim / 2]] = -50.0;
        assert_eq!(
            chol.factorise(&bad),
            Err(CholeskyError::NotPositiveDefinite)
        );
        assert!(!chol.is_factorised());
        bad[chol.diagonal_positions()[dim / 2]] = f64::NAN;
        assert_eq!(
            chol.factorise(&bad),
            Err(CholeskyError::NotPositiveDefinite)
        );
    }
}

/// An exact factorisation asked of a single-precision factor (`set_exact`) is the
/// double-precision factor's, bit for bit, in its own storage (counted in `bytes` once
/// allocated); the next one not asked exact is the single-precision factor's again, bit for
/// bit, and the storage stays for the next exact one.
#[test]
fn an_exact_factorisation_beside_a_single_precision_factor_is_the_double_one() {
    let (dim, col_ptr, row_idx, values) = grid_of_blocks(12);
    let mut double = supernodal(dim, &col_ptr, &row_idx, Precision::Double);
    let mut single = supernodal(dim, &col_ptr, &row_idx, Precision::Single);
    let mut both = supernodal(dim, &col_ptr, &row_idx, Precision::Single);
    let other: Vec<f64> = values.iter().map(|v| v * 1.5 + 0.01).collect();
    let b: Vec<f64> = (0..dim).map(|k| ((k * 7 + 3) as f64).sin()).collect();
    let solve = |chol: &mut SparseCholesky| {
        let mut x = b.clone();
        chol.solve_in_place(&mut x);
        x
    };
    double.factorise(&values).unwrap();
    single.factorise(&other).unwrap();
    let (bytes, extra) = (both.bytes(), both.exact_bytes_to_allocate());
    assert!(extra > 0);
    both.set_exact(true);
    both.factorise(&values).unwrap();
    both.set_exact(false);
    assert!(both.is_exact());
    assert_eq!(both.bytes(), bytes + extra);
    assert_eq!(both.exact_bytes_to_allocate(), 0);
    assert_eq!(solve(&mut both), solve(&mut double));
    both.factorise(&other).unwrap();
    assert!(!both.is_exact());
    assert_eq!(solve(&mut both), solve(&mut single));
    // faer's factorisation goes to the same storage.
    both.set_exact(true);
    both.factorise_by_faer(&values).unwrap();
    double.factorise_by_faer(&values).unwrap();
    assert_eq!(solve(&mut both), solve(&mut double));
    assert_eq!(both.bytes(), bytes + extra);
}
