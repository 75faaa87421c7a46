//! The vehicle body of the paper (Eq. 1 to 4, Table 1) as pure physics, with the road-load
//! extensions of issue #15 (a linear road-load term, the inertia of the rotating parts, wind).
//!
//! Nothing here knows about FMI: the exported C API and the verification both call
//! [`advance`] and [`forces`].
//!
//! ```text
//! (m + m_rot) dv/dt = F_t - F_b - m g sin(theta) - Cr m g cos(theta) - F1 v - k (v + w)|v + w|
//! ```
//!
//! with `k = 1/2 rho_a C_d A_f` and `w` the wind speed (headwind positive). With `m_rot = 0`,
//! `F1 = 0` and `w = 0` this is the paper's Eq. 1 to 4, computed by exactly the code that computed
//! it before the extension (the "fast path"), so those results are bit for bit what they were.
//!
//! Inputs are held constant over a step, and the step is integrated exactly in closed form.
//!
//! The parts, each with its tests:
//! - `params`: [`Params`], [`ParamError`], [`Inputs`], [`State`];
//! - `forces`: [`Forces`], [`forces`] and its exact Jacobian, [`forces_jacobian`];
//! - `closed_form`: [`advance`], [`advance_with_energy`] and the step without `F1` and wind;
//! - `wind`: the general step, with `F1` or wind;
//! - `energy`: [`Energy`], the flows' rates and their closed forms per segment.
//!
//! The transcendental functions come from the pure-Rust `libm` crate, not the platform's C
//! library, so the FMU's binaries for every platform give bit-identical results (glibc and
//! MinGW's msvcrt differ in the last bits of `expm1`, `atan`, `log1p`).

mod closed_form;
mod energy;
mod forces;
mod params;
#[cfg(test)]
pub(crate) mod test_support;
mod wind;

pub use closed_form::*;
pub use energy::*;
pub use forces::*;
pub use params::*;
