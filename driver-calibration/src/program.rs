//! Pedal programs: what the test driver does in an experiment, phase by phase. Each phase holds both pedals
//! and ends when one of its conditions is met (a speed reached, the speed settled, the vehicle standing) or its
//! longest time has passed, so an experiment's length follows the vehicle: a van reaches a speed sooner than a
//! 40 t truck, and the program moves on as soon as it has.
//!
//! Time is counted in whole samples, so the same program on the same vehicle gives the same record.

use serde::Serialize;

/// What the test driver sees at a sample (working units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Vehicle speed \[m/s\].
    pub speed_mps: f64,
}

/// Both pedals \[%\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pedals {
    /// Accelerator \[%\].
    pub gas_pct: f64,
    /// Brake \[%\].
    pub brake_pct: f64,
}

/// A condition that ends a phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Until {
    /// The speed is at least this \[m/s\].
    SpeedAtLeast(f64),
    /// The speed is at most this \[m/s\].
    SpeedAtMost(f64),
    /// The speed has moved this far from its value at the phase start, either way \[m/s\].
    SpeedChangedBy(f64),
    /// The speed is at most this fraction of its value at the phase start.
    SpeedFallenTo(f64),
    /// The vehicle has stood (speed at most 0.01 m/s) this long \[s\].
    Standing(f64),
    /// The speed has settled: over the last `window_s` its mean rate of change is at most `fraction` of the
    /// largest such rate seen in the phase (and at most `floor_mps2` counts as settled whatever the peak).
    Settled {
        /// The window \[s\].
        window_s: f64,
        /// Fraction of the phase's peak rate.
        fraction: f64,
        /// A rate that always counts as settled \[m/s²\].
        floor_mps2: f64,
    },
}

/// One phase: pedals held until a condition is met or `max_s` has passed (and at least `min_s`).
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    /// What the phase is (`full gas`, `brake 20 %`), for the report.
    pub label: String,
    /// The pedals.
    pub pedals: Pedals,
    /// Any of these ends the phase.
    pub until: Vec<Until>,
    /// Shortest time \[s\].
    pub min_s: f64,
    /// Longest time \[s\].
    pub max_s: f64,
}

impl Phase {
    /// A phase of `label` with the pedals `gas_pct`, `brake_pct`, ending by `until` or after `max_s`.
    pub fn new(
        label: impl Into<String>,
        gas_pct: f64,
        brake_pct: f64,
        until: Vec<Until>,
        max_s: f64,
    ) -> Self {
        Self {
            label: label.into(),
            pedals: Pedals { gas_pct, brake_pct },
            until,
            min_s: 0.0,
            max_s,
        }
    }

    /// The same phase with a shortest time.
    pub fn at_least(mut self, min_s: f64) -> Self {
        self.min_s = min_s;
        self
    }
}

/// How a phase went, for the record and the analyses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhaseMark {
    /// The phase's label.
    pub label: String,
    /// First sample of the phase.
    pub start: usize,
    /// Sample after its last (the next phase's first).
    pub end: usize,
    /// Whether a condition ended it (else its longest time did, or the experiment's limit).
    pub condition_met: bool,
}

/// Speed at or below which the vehicle stands \[m/s\].
pub const STANDING_MPS: f64 = 0.01;

/// Runs a list of phases sample by sample.
#[derive(Debug, Clone)]
pub struct PhaseProgram {
    phases: Vec<Phase>,
    current: usize,
    sample: usize,
    state: PhaseState,
    marks: Vec<PhaseMark>,
}

/// What the running phase has seen.
#[derive(Debug, Clone)]
struct PhaseState {
    sample_time_s: f64,
    start_sample: usize,
    /// NaN before the phase's first sample.
    start_speed_mps: f64,
    standing_since: Option<usize>,
    /// Speeds of the phase so far (for the settled test).
    speeds: Vec<f64>,
    peak_rate_mps2: f64,
}

impl PhaseProgram {
    /// The program of `phases`, decided every `sample_time_s`.
    pub fn new(phases: Vec<Phase>, sample_time_s: f64) -> Self {
        Self {
            phases,
            current: 0,
            sample: 0,
            state: PhaseState {
                sample_time_s,
                start_sample: 0,
                start_speed_mps: f64::NAN,
                standing_since: None,
                speeds: Vec::new(),
                peak_rate_mps2: 0.0,
            },
            marks: Vec::new(),
        }
    }

    /// The pedals from this sample on, or `None` when the program has ended.
    pub fn next(&mut self, sample: &Sample) -> Option<Pedals> {
        let k = self.sample;
        self.sample += 1;
        loop {
            let phase = self.phases.get(self.current)?;
            let state = &mut self.state;
            if state.start_speed_mps.is_nan() {
                state.start_sample = k;
                state.start_speed_mps = sample.speed_mps;
                state.standing_since = None;
                state.speeds.clear();
                state.peak_rate_mps2 = 0.0;
            }
            state.speeds.push(sample.speed_mps);
            let elapsed = k - state.start_sample;
            // Evaluated every sample, so that the standing time and the peak rate are kept up to date.
            let condition = state.condition_met(phase, sample.speed_mps, k);
            let met = elapsed >= state.samples(phase.min_s) && condition;
            let timed_out = elapsed >= state.samples(phase.max_s);
            if !(met || timed_out) {
                return Some(phase.pedals);
            }
            self.marks.push(PhaseMark {
                label: phase.label.clone(),
                start: state.start_sample,
                end: k,
                condition_met: met,
            });
            self.current += 1;
            state.start_speed_mps = f64::NAN;
        }
    }

    /// How each phase went (the one running at the end is closed at `end_sample`).
    pub fn finish(mut self, end_sample: usize) -> Vec<PhaseMark> {
        if let Some(phase) = self.phases.get(self.current) {
            if !self.state.start_speed_mps.is_nan() {
                self.marks.push(PhaseMark {
                    label: phase.label.clone(),
                    start: self.state.start_sample,
                    end: end_sample,
                    condition_met: false,
                });
            }
        }
        self.marks
    }
}

impl PhaseState {
    fn samples(&self, duration_s: f64) -> usize {
        (duration_s / self.sample_time_s).round().max(0.0) as usize
    }

    fn condition_met(&mut self, phase: &Phase, v: f64, k: usize) -> bool {
        if v <= STANDING_MPS {
            self.standing_since.get_or_insert(k);
        } else {
            self.standing_since = None;
        }
        let mut any = false;
        for until in &phase.until {
            let met = match *until {
                Until::SpeedAtLeast(target) => v >= target,
                Until::SpeedAtMost(target) => v <= target,
                Until::SpeedChangedBy(change) => (v - self.start_speed_mps).abs() >= change,
                Until::SpeedFallenTo(fraction) => v <= fraction * self.start_speed_mps,
                Until::Standing(hold_s) => self
                    .standing_since
                    .is_some_and(|since| k - since >= self.samples(hold_s)),
                Until::Settled {
                    window_s,
                    fraction,
                    floor_mps2,
                } => {
                    let window = self.samples(window_s).max(1);
                    let n = self.speeds.len();
                    if n > window {
                        let rate = (self.speeds[n - 1] - self.speeds[n - 1 - window]).abs()
                            / (window as f64 * self.sample_time_s);
                        self.peak_rate_mps2 = self.peak_rate_mps2.max(rate);
                        rate <= floor_mps2.max(fraction * self.peak_rate_mps2)
                    } else {
                        false
                    }
                }
            };
            any |= met;
        }
        any
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds the program a speed that rises by `rate` per sample up to `cap`, then holds.
    fn run(
        program: &mut PhaseProgram,
        speed: impl Fn(usize) -> f64,
        samples: usize,
    ) -> Vec<Pedals> {
        (0..samples)
            .map_while(|k| {
                program.next(&Sample {
                    speed_mps: speed(k),
                })
            })
            .collect()
    }

    #[test]
    fn a_phase_ends_at_its_speed_and_the_next_begins_in_the_same_sample() {
        let mut program = PhaseProgram::new(
            vec![
                Phase::new("up", 100.0, 0.0, vec![Until::SpeedAtLeast(5.0)], 100.0),
                Phase::new("brake", 0.0, 30.0, vec![Until::Standing(0.2)], 100.0),
            ],
            0.1,
        );
        let speed = |k: usize| if k <= 10 { k as f64 * 0.5 } else { 0.0 };
        let pedals = run(&mut program, speed, 100);
        assert_eq!(pedals[9].gas_pct, 100.0);
        assert_eq!(
            pedals[10].brake_pct, 30.0,
            "5 m/s at sample 10: braking from there"
        );
        // Standing from sample 11, 0.2 s = 2 samples later the program ends.
        assert_eq!(pedals.len(), 13);
        let marks = program.finish(13);
        assert_eq!(
            (marks[0].start, marks[0].end, marks[0].condition_met),
            (0, 10, true)
        );
        assert_eq!((marks[1].start, marks[1].end), (10, 13));
    }

    #[test]
    fn a_phase_that_never_meets_its_condition_ends_at_its_longest_time() {
        let mut program = PhaseProgram::new(
            vec![Phase::new(
                "up",
                100.0,
                0.0,
                vec![Until::SpeedAtLeast(5.0)],
                1.0,
            )],
            0.1,
        );
        let pedals = run(&mut program, |_| 0.0, 100);
        assert_eq!(pedals.len(), 10);
        assert!(!program.finish(10)[0].condition_met);
    }

    #[test]
    fn settled_waits_for_the_rate_to_fall_below_a_fraction_of_its_peak() {
        let mut program = PhaseProgram::new(
            vec![Phase::new(
                "up",
                100.0,
                0.0,
                vec![Until::Settled {
                    window_s: 1.0,
                    fraction: 0.05,
                    floor_mps2: 0.0,
                }],
                1000.0,
            )],
            0.1,
        );
        // A first-order rise with a 5 s time constant: the rate falls to 5 % of its peak after about 15 s.
        let speed = |k: usize| 20.0 * (1.0 - (-(k as f64) * 0.1 / 5.0).exp());
        let pedals = run(&mut program, speed, 10_000);
        let settled_s = pedals.len() as f64 * 0.1;
        assert!((14.0..18.0).contains(&settled_s), "{settled_s}");
    }

    #[test]
    fn the_shortest_time_holds_a_phase_whose_condition_is_met_at_once() {
        let mut program = PhaseProgram::new(
            vec![Phase::new("hold", 0.0, 30.0, vec![Until::Standing(0.0)], 10.0).at_least(1.0)],
            0.1,
        );
        assert_eq!(run(&mut program, |_| 0.0, 100).len(), 10);
    }
}
