//! The reactive-motion benchmark, the paper's first experiment ("Reactive Motion Generation"),
//! beside the controllers it compares: its protocol and one episode ([`episode`]), the runner over
//! methods × environments × starts into tables, episodes and pictures ([`bench`](mod@bench), `train
//! reactive`), the scenes' calibration on the baselines ([`calibrate`], `train calibrate`) and an
//! episode's outcome and failure cause ([`scene`]). The controllers it compares (CEP, APF, RMP)
//! are this crate's; the arm, its collision model and the scenes are `arm`'s. `train reactive`
//! and `train calibrate` are thin calls into it.

pub mod bench;
pub mod calibrate;
pub mod episode;
mod picture;
pub mod scene;

pub use picture::{PICTURE_SIZE, arm_episode_rgb};
