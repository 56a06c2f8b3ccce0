//! # hydroarm
//!
//! Dynamics of underwater manipulators: recursive Newton–Euler inverse dynamics, the mass
//! matrix and forward dynamics of serial arms, in vacuum and in water — buoyancy, added mass
//! inside the mass matrix, strip-theory drag integrated exactly, currents.
//!
//! A [`Model`] is built once (from a model file, [`io::load`]) and never changes; every
//! algorithm works in a [`Data`] workspace, one per thread:
//!
//! ```
//! use hydroarm::{io, Data};
//! let arm = io::load_builtin("lin2010").unwrap();
//! let mut data = Data::new(&arm);
//! let q = [0.1, 0.5, -0.3];
//! let tau = hydroarm::inverse_dynamics(&arm, &mut data, &q, &[0.2, 0.0, 0.1], &[0.0; 3]).unwrap().to_vec();
//! let qdd = hydroarm::forward_dynamics(&arm, &mut data, &q, &[0.2, 0.0, 0.1], &tau, None).unwrap();
//! assert!(qdd.iter().all(|a| a.abs() < 1e-9));
//! ```
//!
//! Conventions (`docs/notation.md`): SI units, spatial vectors `[angular; linear]` in body
//! coordinates, gravity and current given in the base frame.
//!
//! The recursions (RNEA, ABA) and the drag kernel are written once over a scalar type,
//! [`lanes::Real`]: one `f64`, or several states in SIMD lanes, which is how
//! [`algo::lanes`] runs a batch (8 states per instruction with AVX-512, 4 with AVX2, picked
//! at run time).
#![warn(missing_docs)]

pub mod algo;
pub mod error;
pub mod hydro;
pub mod io;
pub mod lanes;
pub mod model;
pub mod sim;
pub mod spatial;

pub use algo::{
    base_wrench, bias, drag, forward_dynamics, forward_kinematics, gravity, inverse_dynamics, jacobian, mass_matrix,
    rnea, tool_pose, torque_terms, Terms, TorqueTerms,
};
pub use error::{Error, Result};
pub use hydro::{Cylinder, DragCoefficient, Fluid};
pub use model::{Data, Joint, JointKind, Link, Model, Payload};

#[cfg(test)]
mod tests;
