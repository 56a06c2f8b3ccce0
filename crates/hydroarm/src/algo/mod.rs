//! Algorithms: free functions over a [`Model`](crate::Model) and a [`Data`] workspace, in
//! pipeline order — kinematics, the body forces ([`forces`]: weight, buoyancy, added-mass
//! velocity terms, drag), RNEA, CRBA, ABA, the torque breakdown, the inertial regressor, and batches of states.
//!
//! Each public function checks the sizes of its arguments once and then runs unchecked loops.
//! All are in body coordinates with `[angular; linear]` spatial vectors (`docs/notation.md`),
//! and loop over the tree's parent array.

pub mod aba;
pub mod batch;
pub(crate) mod coeffs;
pub mod crba;
pub mod data;
pub mod floating;
pub mod forces;
pub mod kinematics;
pub mod regressor;
pub mod rnea;
pub mod terms;

use crate::error::{Error, Result};

pub use aba::forward_dynamics;
pub use crba::mass_matrix;
pub use data::Data;
pub use forces::{Terms, BIAS, DRAG, GRAVITY};
pub use kinematics::{forward_kinematics, frame_jacobian, frame_pose, jacobian, tool_pose};
pub use regressor::{inertial_parameters, regressor, PARAMETER_NAMES};
pub use rnea::{base_wrench, bias, drag, gravity, inverse_dynamics, rnea};
pub use terms::{torque_terms, TorqueTerms, TERM_NAMES};

/// Check that `x` has `n` entries, all finite.
pub(crate) fn check_len(arg: &str, x: &[f64], n: usize) -> Result<()> {
    if x.len() != n {
        return Err(Error::shape(arg, format!("({n},)"), format!("({},)", x.len())));
    }
    if !all_finite(x) {
        let k = x.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(Error::value(arg, format!("entry {k} is not finite ({})", x[k])));
    }
    Ok(())
}

/// Whether every value is finite: an OR of the exponent-is-all-ones test, one pass without
/// branches that vectorises (a sum of `x · 0`, which is NaN for the same values, is a chain of
/// dependent additions, about 4 cycles each).
#[inline]
pub(crate) fn all_finite(x: &[f64]) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    x.iter().fold(0u64, |bad, v| bad | ((v.to_bits() & EXP == EXP) as u64)) == 0
}
