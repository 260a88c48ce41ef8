//! Quadruped footplans for the IS-MPC gaits of the seed report (sections 3-5, 7, 9).
//!
//! Frame: x forward, y left, z up; lengths in m, times in s, angles in rad. Arrays `[_; 4]` are
//! indexed by [`Leg::index`] (LF, LH, RF, RH).
//!
//! - [`Footplan`]: nominal steps for trot or walk along a heading, shortened to the kinematic boxes.
//! - [`support_point`], [`diagonal_crossing`], [`centroid`], [`biped_limits`]: the ideal biped.
//! - [`Timeline`], [`fictitious_feet`]: timing, fictitious ZMP feet, phase queries.
//! - [`swing_point`]: swing-foot trajectory.
//! - [`replace_feet`]: foot replacement QP after a disturbance (clarabel).

mod biped;
mod error;
mod leg;
mod params;
mod plan;
mod replace;
mod swing;
mod timeline;

pub use biped::{biped_limits, centroid, diagonal_crossing, support_margin, support_point, BipedLimits};
pub use error::FootplanError;
pub use leg::{GaitKind, Leg, TROT_PAIRS, WALK_ORDER};
pub use params::{FootplanParams, KinematicBox, MAX_STEPS};
pub use plan::{Footplan, Step};
pub use replace::{needs_replacement, replace_feet, SUPPORT_WEIGHT};
pub use swing::swing_point;
pub use timeline::{fictitious_feet, FictitiousFoot, FootState, Phase, PhaseKind, Timeline, Timing, TIME_EPS};

/// Planar point or vector, m.
pub type V2 = nalgebra::Vector2<f64>;
/// Spatial point or vector, m.
pub type V3 = nalgebra::Vector3<f64>;
