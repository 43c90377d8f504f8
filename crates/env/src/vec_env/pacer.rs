//! Which threads step the next batch: all of them, or the calling thread alone.
//!
//! On idle cores every thread gains; when another process holds a worker's core, the time the
//! caller waits for that worker's last env can cost more than the worker gave. So the runner
//! times its steps in each mode and takes the faster one, probing the other now and then: after
//! a probe that confirms the choice the next probe comes twice as late (up to
//! [`MAX_INTERVAL`] steps), after one that overturns it, soon. The mode never changes which
//! env is stepped with which action, so it never changes a number.
//!
//! The first step after a change of mode is not counted: it moves the envs' state between the
//! cores' caches, and the very first step of all also pays for the first touch of its memory.

/// How a batch step is stepped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Mode {
    /// By the calling thread alone; the workers stay parked.
    Alone,
    /// By every thread.
    All,
}

impl Mode {
    fn other(self) -> Self {
        match self {
            Self::Alone => Self::All,
            Self::All => Self::Alone,
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// Steps between probes, at first and after a probe that changed the mode.
const MIN_INTERVAL: u32 = 16;
/// The longest run of steps between probes.
pub(super) const MAX_INTERVAL: u32 = 256;
/// Consecutive steps of a probe, the first of which is not counted.
const PROBE_STEPS: u32 = 3;
/// Weight of a new measurement in a mode's running estimate.
const WEIGHT: f64 = 0.25;
/// A probe overturns the choice when its mode is faster by this factor: on this VM one step's
/// time varies by a factor of two or more, and a switch costs a step of cache moves.
const MARGIN: f64 = 0.9;

/// The mode of each step, from the measured time of the steps before.
#[derive(Debug, Clone)]
pub(super) struct Pacer {
    /// Seconds per env step of each mode (running estimate), by [`Mode::index`].
    estimate: [Option<f64>; 2],
    /// The faster mode as measured.
    chosen: Mode,
    /// Steps until the next probe.
    until_probe: u32,
    interval: u32,
    /// Probe steps still to take, and the probe's own measurements so far.
    probe_left: u32,
    probe: Vec<f64>,
    /// The mode of the step before, `None` before the first.
    last: Option<Mode>,
}

impl Pacer {
    /// Starts with every thread; the first probe of the caller alone comes after
    /// [`MIN_INTERVAL`] steps.
    pub(super) fn new() -> Self {
        Self {
            estimate: [None, None],
            chosen: Mode::All,
            until_probe: MIN_INTERVAL,
            interval: MIN_INTERVAL,
            probe_left: 0,
            probe: Vec::new(),
            last: None,
        }
    }

    /// The mode of the next step.
    pub(super) fn next(&mut self) -> Mode {
        if self.probe_left == 0 && self.until_probe == 0 {
            self.probe_left = PROBE_STEPS;
            self.probe.clear();
        }
        if self.probe_left > 0 {
            self.chosen.other()
        } else {
            self.until_probe -= 1;
            self.chosen
        }
    }

    /// Records that a step in `mode` took `seconds_per_env` per env.
    pub(super) fn record(&mut self, mode: Mode, seconds_per_env: f64) {
        let warm_up = self.last != Some(mode);
        self.last = Some(mode);
        if mode == self.chosen {
            if warm_up {
                return;
            }
            let e = &mut self.estimate[mode.index()];
            *e = Some(e.map_or(seconds_per_env, |e| {
                (1.0 - WEIGHT) * e + WEIGHT * seconds_per_env
            }));
            return;
        }
        if !warm_up {
            self.probe.push(seconds_per_env);
        }
        self.probe_left -= 1;
        if self.probe_left > 0 {
            return;
        }
        let probed = self.probe.iter().sum::<f64>() / self.probe.len() as f64;
        self.estimate[mode.index()] = Some(probed);
        let current = self.estimate[self.chosen.index()].unwrap_or(f64::INFINITY);
        if probed < MARGIN * current {
            self.chosen = mode;
            self.interval = MIN_INTERVAL;
        } else {
            self.interval = (self.interval * 2).min(MAX_INTERVAL);
        }
        self.until_probe = self.interval;
    }

    /// The mode it would take outside a probe.
    #[cfg(test)]
    fn chosen(&self) -> Mode {
        self.chosen
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `steps` steps where each mode takes the given seconds per env; returns the modes.
    fn drive(pacer: &mut Pacer, steps: usize, alone: f64, all: f64) -> Vec<Mode> {
        (0..steps)
            .map(|_| {
                let mode = pacer.next();
                pacer.record(mode, if mode == Mode::All { all } else { alone });
                mode
            })
            .collect()
    }

    fn count(modes: &[Mode], mode: Mode) -> usize {
        modes.iter().filter(|&&m| m == mode).count()
    }

    /// The most probe steps a run of `steps` steps holds once probes are as rare as they get.
    fn rarest_probes(steps: usize) -> usize {
        PROBE_STEPS as usize * (steps / MAX_INTERVAL as usize + 1)
    }

    #[test]
    fn it_keeps_every_thread_while_they_are_faster_and_probes_ever_more_rarely() {
        let mut pacer = Pacer::new();
        let modes = drive(&mut pacer, 4000, 2.0, 1.0);
        assert_eq!(pacer.chosen(), Mode::All);
        // Probes back off to one of PROBE_STEPS steps every MAX_INTERVAL.
        assert!(count(&modes[2000..], Mode::Alone) <= rarest_probes(2000));
        assert!(modes[2000..].contains(&Mode::Alone), "it still probes");
    }

    #[test]
    fn the_first_step_after_a_change_of_mode_is_not_counted() {
        let mut pacer = Pacer::new();
        // The very first step is slow (first touch of memory), the rest fast.
        assert_eq!(pacer.next(), Mode::All);
        pacer.record(Mode::All, 50.0);
        drive(&mut pacer, MIN_INTERVAL as usize - 1, 2.0, 1.0);
        // The probe of the caller alone starts with a slow step (the envs move caches), then is
        // fast, though not as fast as every thread.
        assert_eq!(pacer.next(), Mode::Alone);
        pacer.record(Mode::Alone, 40.0);
        drive(&mut pacer, PROBE_STEPS as usize - 1, 1.5, 1.0);
        assert_eq!(pacer.chosen(), Mode::All);
    }

    #[test]
    fn it_falls_back_to_the_caller_alone_when_that_is_faster_and_returns_when_the_load_goes() {
        let mut pacer = Pacer::new();
        drive(&mut pacer, 1000, 2.0, 1.0);
        // Another process takes a worker's core: all threads now lose to the caller alone.
        let busy = drive(&mut pacer, 2000, 1.0, 1.4);
        assert_eq!(pacer.chosen(), Mode::Alone);
        assert!(count(&busy[1000..], Mode::All) <= rarest_probes(1000));
        // The load goes: it finds all threads faster again within one probe interval.
        let idle = drive(&mut pacer, 2 * MAX_INTERVAL as usize, 2.0, 1.0);
        assert_eq!(pacer.chosen(), Mode::All);
        assert!(count(&idle, Mode::All) > idle.len() * 2 / 5);
    }
}
