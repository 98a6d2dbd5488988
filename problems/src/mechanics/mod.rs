//! The mechanics of sections II-III: rigid bodies in SE(3) ([`geometry`]), the surfaces of
//! rolling joints and contacts ([`surface`]) and Montana's contact kinematics
//! ([`rolling`]), connections with their penalty springs ([`connection`]) and tendons
//! ([`tendon`]), the assembled grasp map and stiffness ([`mechanism`]), the force
//! distribution `G_K^R`, `E` ([`distribution`]) and the rigid-body dynamics ([`dynamics`]).

pub mod connection;
pub mod distribution;
pub mod dynamics;
pub mod geometry;
pub mod mechanism;
pub mod rolling;
pub mod surface;
pub mod tendon;
