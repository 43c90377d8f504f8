//! What the env benches share: the CPU-bound process that keeps the other core busy, and the
//! median of a bench's interleaved rounds.

use std::process::Command;

/// A CPU-bound process beside the bench (its own binary with `BENCH_SPIN` set, which spins in
/// [`spin_if_asked`]), stopped when dropped.
pub struct Spinner(std::process::Child);

impl Spinner {
    pub fn start() -> std::io::Result<Self> {
        Command::new(std::env::current_exe()?)
            .env("BENCH_SPIN", "1")
            .spawn()
            .map(Self)
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Spins forever if this process is a [`Spinner`]; the first call of a bench's `main`.
pub fn spin_if_asked() {
    if std::env::var_os("BENCH_SPIN").is_some() {
        let mut x = 0u64;
        loop {
            x = std::hint::black_box(x.wrapping_add(1));
        }
    }
}

pub fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}
