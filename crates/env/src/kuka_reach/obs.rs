//! Entries of the reaching task's observation ([`KukaReach`](super::KukaReach)), each a block of
//! the arm's.

/// q, 7 entries.
pub const Q: usize = 0;
/// q̇, 7 entries.
pub const QD: usize = 7;
/// The flange position x, 3 entries.
pub const FLANGE: usize = 14;
/// The target x*, 3 entries.
pub const TARGET: usize = 17;
/// x − x*, 3 entries.
pub const ERROR: usize = 20;
/// The observation's length.
pub const DIM: usize = 23;
