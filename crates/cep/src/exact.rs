//! The exact argmax of a tree whose experts are all Gaussians and linear constraints (Go-To,
//! damping, N(μ_H, Σ_H), half-spaces such as the approach limits, boxes): a convex quadratic
//! programme, solved by clarabel's interior-point method (a well-kept pure-Rust conic solver).
//! `optimizer.solver = "exact"` picks it instead of the paper's sampling optimiser; a tree it
//! cannot solve is a clear error, never a silent fallback.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};

use crate::energy::Energy;
use crate::energy_tree::Qp;
use crate::error::CepError;
use crate::search::{Outcome, Solution};

/// Each constraint is tightened by this (relative to its size) before solving, so that the
/// interior-point solution, exact only to the solver's tolerance, lies inside the original one
/// and scores a finite energy.
const TIGHTEN: f64 = 1e-9;

/// Column-compressed `m × n` from a dense row-major matrix, keeping the entries `keep` selects.
fn csc(
    m: usize,
    n: usize,
    at: impl Fn(usize, usize) -> f64,
    keep: impl Fn(usize, usize) -> bool,
) -> CscMatrix<f64> {
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for c in 0..n {
        for r in 0..m {
            let v = at(r, c);
            if keep(r, c) && v != 0.0 {
                rowval.push(r);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// clarabel's solution of min ½ xᵀ P x + qᵀ x s.t. A x + s = b, s >= 0 (quiet).
fn solved(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
) -> Result<DefaultSolver<f64>, CepError> {
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let cones = [NonnegativeConeT(b.len())];
    let mut solver =
        DefaultSolver::new(p, q, a, b, &cones, settings).map_err(|e| CepError::Solver {
            status: format!("{e:?}"),
        })?;
    solver.solve();
    Ok(solver)
}

/// argmax of `energy` when it is a tree of quadratics and linear constraints:
/// [`Outcome::Feasible`] with the optimum, [`Outcome::Infeasible`] when the constraints admit no
/// action.
pub(crate) fn solve(energy: &dyn Energy) -> Result<Outcome, CepError> {
    let tree = energy.as_tree().ok_or(CepError::NotQuadratic {
        what: "an energy that is not an energy tree",
    })?;
    let Qp { h, g, rows, bounds } = tree.as_qp()?;
    let (d, m) = (g.len(), rows.len());
    // min ½ aᵀ H a - gᵀ a  s.t.  rows · a + s = bounds, s >= 0; P is H's upper triangle.
    let p = csc(d, d, |r, c| h[r * d + c], |r, c| r <= c);
    let a = csc(m, d, |r, c| rows[r][c], |_, _| true);
    let q: Vec<f64> = g.iter().map(|v| -v).collect();
    let b: Vec<f64> = bounds
        .iter()
        .map(|v| v - TIGHTEN * (1.0 + v.abs()))
        .collect();
    let solver = solved(&p, &q, &a, &b)?;
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let action = solver.solution.x.clone();
            let energy = tree.energy(&action);
            Ok(Outcome::Feasible(Solution {
                // The solver's own objective when rounding leaves the optimum a hair outside
                // a constraint.
                energy: if energy.is_finite() {
                    energy
                } else {
                    -solver.solution.obj_val
                },
                action,
                feasible_fraction: 1.0,
                widened: 0,
            }))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Ok(Outcome::Infeasible { samples: 0 })
        }
        // (A tree's energy is bounded above: a direction no Gaussian covers is flat, so the
        // programme is never unbounded.)
        other => Err(CepError::Solver {
            status: format!("{other:?}"),
        }),
    }
}

/// The action in the box `lo..=hi` whose worst linear constraint keeps the most room: maximise
/// t subject to `rows[k] · a + t · scales[k] <= bounds[k]` for every k, a linear programme
/// solved by clarabel. Returns (a, t*): t* >= 0 when some action in the box meets every row, and
/// then `a` meets them all; otherwise no action does, and `a` violates the worst row the least
/// (in the units the scales give each row's slack).
pub fn least_violating(
    rows: &[Vec<f64>],
    bounds: &[f64],
    scales: &[f64],
    lo: &[f64],
    hi: &[f64],
) -> Result<(Vec<f64>, f64), CepError> {
    let d = lo.len();
    // x = (a, t); rows, then a <= hi, −a <= −lo, and t <= 1 (room beyond that is never needed
    // and keeps the programme bounded without rows).
    let m = rows.len() + 2 * d + 1;
    let at = |r: usize, c: usize| -> f64 {
        let k = rows.len();
        if r < k {
            if c < d { rows[r][c] } else { scales[r] }
        } else if r < k + d {
            f64::from(u8::from(c == r - k))
        } else if r < k + 2 * d {
            -f64::from(u8::from(c == r - k - d))
        } else {
            f64::from(u8::from(c == d))
        }
    };
    let a = csc(m, d + 1, at, |_, _| true);
    let mut b: Vec<f64> = bounds.to_vec();
    b.extend_from_slice(hi);
    b.extend(lo.iter().map(|v| -v));
    b.push(1.0);
    let p = csc(d + 1, d + 1, |_, _| 0.0, |_, _| false);
    let mut q = vec![0.0; d + 1];
    q[d] = -1.0;
    let solver = solved(&p, &q, &a, &b)?;
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solver.solution.x;
            let action: Vec<f64> = (0..d).map(|i| x[i].clamp(lo[i], hi[i])).collect();
            Ok((action, x[d]))
        }
        other => Err(CepError::Solver {
            status: format!("{other:?}"),
        }),
    }
}
