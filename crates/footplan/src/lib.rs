//! Quadruped footplans for the IS-MPC gaits of the seed report (sections 3-5, 7, 9).
//!
//! Frame: x forward, y left, z up; lengths in m, times in s, angles in rad. Arrays `[_; 4]` are
//! indexed by [`Leg::index`] (LF, LH, RF, RH).
//!
//! - [`Footplan`]: nominal steps for trot or walk along a heading, shortened to the kinematic
//!   boxes; [`Footplan::replace_landing`] after a foot replacement.
//! - [`support_point`], [`diagonal_crossing`], [`centroid`]: the ideal biped's fictitious feet;
//!   [`walk_swing_point`], [`pull_inside`]: the walk's ZMP point while one foot swings;
//!   [`support_margin`]: distance of a point to the support polygon. The ideal biped's kinematic
//!   limits are `quadgait_ismpc::BipedLimits::of_foot_box`.
//! - [`Timeline`], [`fictitious_feet`]: timing, fictitious ZMP feet and their moving constraint,
//!   phase queries, foot references.
//! - [`swing_point`], [`swing_acceleration`]: swing-foot trajectory.
//! - [`needs_replacement`], [`replace_feet`]: disturbance check and foot-replacement QP (clarabel).
//!
//! ```
//! use quadgait_footplan::*;
//! let params = FootplanParams {
//!     kind: GaitKind::Trot,
//!     step_length: 0.15,
//!     heading_rad: 0.0,
//!     length: 0.74,
//!     half_width: 0.2,
//!     kin: KinematicBox { forward: 0.2, backward: 0.1, inside: 0.05, outside: 0.08 },
//!     steps: 10,
//! };
//! let plan = Footplan::new(&params)?;
//! let timing = Timing { initial_stance: 0.5, step_time: 0.8, swing_time: 0.5 };
//! let tl = Timeline::new(plan, timing)?;
//! let phase = tl.phase_at(0.75)?; // middle of the first swing
//! assert_eq!(phase.airborne, vec![Leg::LH, Leg::RF]);
//! let zmp = tl.zmp_center_at(0.75)?; // halfway between the first two fictitious feet
//! let feet = tl.feet_at(0.75, 0.02, 0.0)?; // LH and RF at the 2 cm apex
//! assert!((feet[Leg::LH.index()].pos.z - 0.02).abs() < 1e-12);
//! # let _ = zmp;
//! # Ok::<(), FootplanError>(())
//! ```

mod biped;
mod error;
mod leg;
mod params;
mod plan;
mod replace;
mod swing;
mod timeline;

pub use biped::{centroid, diagonal_crossing, pull_inside, support_margin, support_point, walk_swing_point};
pub use error::FootplanError;
pub use leg::{GaitKind, Leg, WalkOrder, TROT_PAIRS, WALK_ORDER, WALK_ORDER_MIRRORED};
pub use params::{FootplanParams, KinematicBox, MAX_STEPS};
pub use plan::{Footplan, Step, SwingCut};
pub use replace::{
    needs_replacement, replace_feet, replace_feet_yawed, replace_for_triangle, replace_for_triangle_yawed,
    SUPPORT_WEIGHT,
};
pub use swing::{swing_acceleration, swing_point};
pub use timeline::{
    fictitious_feet, fictitious_feet_with, FictitiousFoot, FootState, Phase, PhaseKind, Replacement, Timeline, Timing,
    WalkZmp, TIME_EPS,
};

/// Planar point or vector, m.
pub type V2 = nalgebra::Vector2<f64>;
/// Spatial point or vector, m.
pub type V3 = nalgebra::Vector3<f64>;
