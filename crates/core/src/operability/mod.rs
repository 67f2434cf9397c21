//! What the crew and the autonomy stack ask of a motion forecast: the motions at named points
//! (helideck, crane tip, davit, bridge), the probability that an operation's limits are
//! exceeded, go/no-go now and the next quiescent window — from every member's trajectory, not
//! from a mean and a σ per DoF at the CG (a point mixes heave, roll and pitch nonlinearly, and
//! an exceedance over a window is a property of whole trajectories).
//!
//! - [`config`]: `[points]` and `[operations.<name>]`, their units and checks; the defaults
//!   with their sources are `config/operability.toml`;
//! - [`kinematics`]: a point's vertical displacement, velocity and acceleration, the lateral
//!   acceleration across its deck, roll, pitch and inclination, from a 6-DoF trajectory;
//! - [`derivative`]: the local polynomial fits that give the velocities and accelerations;
//! - [`assess`]: exceedance probabilities, go/no-go, the next window;
//! - [`step`]: the daemon's operability step, the answers into the `/operability` payload.
//!
//! Pure computation on trajectories; owns no I/O (publishing and recording are the daemon's). The daemon's tick hands it the ensemble's
//! members, the evaluation a voyage's true states.

pub mod assess;
pub mod config;
pub mod derivative;
pub mod kinematics;
pub mod step;

pub use assess::{
    OperationAssessment, POINT_QUANTITIES, Trajectories, Window, Workspace, assess, assess_into,
    spread_members,
};
pub use config::{ConfigError, Limit, Measure, OperabilityConfig, Operation, Quantity};
pub use derivative::Differentiator;
pub use kinematics::{G, PointMotion, point_motion, vertical_displacement};
pub use step::{ForecastHead, OperabilityStep};

#[cfg(test)]
mod tests;
