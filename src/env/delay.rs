//! The actuation delay: the line of the last control steps' commands, and which of them a control step
//! runs on.

use crate::model::Inputs;

/// Longest actuation delay, in control steps.
pub const MAX_DELAY_CONTROL_STEPS: usize = 10;

/// The commands of the last control steps, for an actuation delay of `delay` physics steps: the
/// command issued at control step j takes effect at physics step j·S + delay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelayLine {
    /// Ring of the last commands; `history[head]` is the newest.
    history: [Inputs; MAX_DELAY_CONTROL_STEPS + 1],
    head: usize,
}

impl DelayLine {
    /// A line whose past commands are all `u` (the rates the episode starts with).
    pub fn filled(u: Inputs) -> Self {
        DelayLine {
            history: [u; MAX_DELAY_CONTROL_STEPS + 1],
            head: 0,
        }
    }

    /// Pushes the newest command.
    #[inline]
    pub fn push(&mut self, u: Inputs) {
        self.head = (self.head + 1) % self.history.len();
        self.history[self.head] = u;
    }

    /// The command issued `age` control steps ago (0: the newest).
    #[inline]
    pub fn back(&self, age: usize) -> &Inputs {
        let n = self.history.len();
        &self.history[(self.head + n - age) % n]
    }

    pub fn as_slice(&self) -> (&[Inputs], usize) {
        (&self.history, self.head)
    }

    pub fn from_parts(history: [Inputs; MAX_DELAY_CONTROL_STEPS + 1], head: usize) -> Self {
        DelayLine {
            history,
            head: head % (MAX_DELAY_CONTROL_STEPS + 1),
        }
    }
}

/// The segments of one control step of `substeps` physics steps under a delay of `delay` physics
/// steps: (age of the command in control steps, number of physics steps), oldest first. At most two.
#[inline]
pub fn delay_segments(delay: usize, substeps: usize) -> [(usize, usize); 2] {
    // Physics step j of the control step runs the command issued floor((j − delay)/S) control steps
    // from now: age a = ceil(delay/S) for j < delay mod S (when that is non-zero), else floor(delay/S).
    let whole = delay / substeps;
    let part = delay % substeps;
    if part == 0 {
        [(whole, substeps), (0, 0)]
    } else {
        [(whole + 1, part), (whole, substeps - part)]
    }
}
