//! Algorithms: free functions over a [`Model`](crate::Model) and a [`Data`](crate::Data).
//!
//! Each public function checks the sizes of its arguments once and then runs unchecked loops.
//! All are in body coordinates with `[angular; linear]` spatial vectors (`docs/notation.md`).

pub mod aba;
pub mod batch;
pub mod crba;
pub mod kinematics;
pub mod lanes;
pub mod rnea;
pub mod terms;

use crate::error::{Error, Result};

pub use aba::forward_dynamics;
pub use crba::mass_matrix;
pub use kinematics::{forward_kinematics, jacobian, tool_pose};
pub use rnea::{base_wrench, bias, drag, gravity, inverse_dynamics, rnea, Terms};
pub use terms::{torque_terms, TorqueTerms, TERM_NAMES};

/// Check that `x` has `n` entries, all finite.
pub(crate) fn check_len(arg: &str, x: &[f64], n: usize) -> Result<()> {
    if x.len() != n {
        return Err(Error::shape(arg, format!("({n},)"), format!("({},)", x.len())));
    }
    // x · 0 is NaN exactly where x is not finite: one pass without branches
    if x.iter().map(|v| v * 0.0).sum::<f64>().is_nan() {
        let k = x.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(Error::value(arg, format!("entry {k} is not finite ({})", x[k])));
    }
    Ok(())
}
