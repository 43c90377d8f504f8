//! The reactive-motion benchmark's runner (the robot crate holds the arm, the controllers, the
//! scenes and the episodes): [`bench`] reads a `[reactive]` config and writes results.md,
//! results.csv, episodes.csv and one picture per environment.

pub mod bench;
mod picture;

pub use picture::PICTURE_SIZE;
