//! The learned linear coefficients against the linearised geometric model (eqs. 9–10), as
//! markdown.

use std::fmt::Write as _;

use nalgebra::SMatrix;

use neck_host::table::Table;

use crate::geometry::Coefficients;

fn matrix_md(m: &SMatrix<f64, 6, 4>) -> String {
    let names = [
        "x (mm/mm)",
        "y (mm/mm)",
        "z (mm/mm)",
        "θx (deg/mm)",
        "θy (deg/mm)",
        "θz (deg/mm)",
    ];
    let mut t = Table::new(["", "l1", "l2", "l3", "l4"]);
    for (r, name) in names.iter().enumerate() {
        t.row(std::iter::once(name.to_string()).chain((0..4).map(|c| format!("{:.2}", m[(r, c)]))));
    }
    t.text().to_string()
}

/// The section on eqs. 9–10.
pub(super) fn markdown(coef: &Coefficients) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Learned linear coefficients vs the linearised model (eqs. 9–10)\n"
    );
    let _ = writeln!(
        md,
        "Seed 1, linear model on the 4 tendon readings (the stage-4 model masking l5..l8), 20 poses, ridge; \
         coefficients in pose units per mm of reading (the blob's coefficients divided by the sensor scales).\n\n\
         Learned (eq. 9):\n\n{}\n\
         Linearised geometric model at the straight pose, ∂q/∂l as the pseudo-inverse of the nominal 4×6 length \
         Jacobian (eq. 10; 4 lengths cannot determine 6 DoF, so this is the minimum-norm inverse):\n\n{}\n\
         Linearised along the equilibrium family (the poses tendon tension can reach): ∂q/∂T·(∂l/∂T)⁻¹ at equal \
         mid-range tensions on the true neck:\n\n{}",
        matrix_md(&coef.learned),
        matrix_md(&coef.pinv_nominal),
        matrix_md(&coef.manifold)
    );
    let rel = |a: &SMatrix<f64, 6, 4>, b: &SMatrix<f64, 6, 4>| (a - b).norm() / b.norm();
    let signs = |a: &SMatrix<f64, 6, 4>, b: &SMatrix<f64, 6, 4>| {
        a.iter()
            .zip(b.iter())
            .filter(|(x, y)| x.abs() > 0.05 && y.abs() > 0.05 && x.signum() == y.signum())
            .count()
    };
    let big = |b: &SMatrix<f64, 6, 4>| b.iter().filter(|y| y.abs() > 0.05).count();
    let _ = writeln!(
        md,
        "Relative difference ‖learned − M‖/‖M‖: {:.2} to the pseudo-inverse (eq. 10), {:.2} to the equilibrium-family \
         linearisation; signs agree on {} of {} and {} of {} entries larger than 0.05. \
         The calibration poses lie on the 4-dimensional equilibrium family, where (for example) x moves with θy, so the \
         regression attributes to each tendon the whole coupled pose change, whereas the minimum-norm inverse spreads a \
         length change over all 6 DoF as if any pose were reachable — the paper's observation that \"the magnitude of \
         the values differs largely\".\n",
        rel(&coef.learned, &coef.pinv_nominal),
        rel(&coef.learned, &coef.manifold),
        signs(&coef.learned, &coef.pinv_nominal),
        big(&coef.pinv_nominal),
        signs(&coef.learned, &coef.manifold),
        big(&coef.manifold)
    );

    md
}
