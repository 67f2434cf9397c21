//! The ship: hull sections from a mesh, mass properties, hydrodynamic forces, propulsion,
//! rudders, the PID autopilot, scenarios, the 6-DoF time-domain simulator and a virtual wave
//! sensor it can carry.

pub mod bem;
pub mod envelope;
pub mod forces;
pub mod hull;
pub mod hydrostatics;
pub mod plots;
pub mod radiation;
pub mod rao;
pub mod scenario;
pub mod sea;
pub mod sensor;
pub mod ship;
pub mod sim;
pub mod validation;
