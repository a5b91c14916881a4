//! One pedal's quadratic program, built and solved: when the pedal can be pressed (the final stage run ahead),
//! the move blocks and their bounds, the inputs per model sample, the free response, the sensitivities of the
//! speed to each move, and the program's matrices.
//!
//! Each stage is kept out of line (`#[inline(never)]`, one call per program) so that a profile of a release
//! build names it (docs/benchmarks.md).

use super::qp::{upper_index, QpOutcome};
use super::{MpcDriver, Plan, NEGLIGIBLE, NO_PLAN, OFF};
use crate::human_limits::{HumanLimits, Pedal, PedalRequest};

/// The sizes of one program over the horizon, in ticks, model samples and driver samples from the observer's
/// estimate.
#[derive(Debug, Clone, Copy)]
struct Horizon {
    /// Ticks from the observer's estimate to now.
    known: usize,
    /// Model samples from the observer's estimate past the horizon's end.
    steps: usize,
    /// The program's pedal moves.
    moves: usize,
    /// Driver samples from now to the end of the last model sample.
    future_samples: usize,
    /// The first future sample at which the pedal can be above 0 (the foot is on it).
    free_from: usize,
}

impl MpcDriver {
    /// Builds and solves one pedal's program.
    pub(super) fn plan_pedal(
        &mut self,
        index: usize,
        pedal: Pedal,
        stage: &HumanLimits,
        own_now_pct: f64,
        forced_off: bool,
    ) -> Plan {
        let k = self.ticks_per_sample;
        let m = self.ticks_per_step;
        let known = self.known_ticks();
        let steps = self.steps_total();
        let ticks = steps * m;
        let future_samples = (ticks - known) / k;
        let free_from = self.foot_ahead(pedal, stage, future_samples);
        let horizon = Horizon {
            known,
            steps,
            moves: self.programs[index].moves(),
            future_samples,
            free_from,
        };
        let switching = free_from > 0;
        let now_fraction = if switching { 0.0 } else { own_now_pct / 100.0 };
        let first_free_move = self.set_moves(&horizon, switching, forced_off, now_fraction);
        self.set_tick_pedals(pedal, &horizon);
        self.set_step_inputs(pedal, &horizon);
        self.free_response(&horizon);
        self.sensitivities(pedal, &horizon);
        let constant = self.set_program_data(index, &horizon, now_fraction);
        self.solve(index, horizon.moves, first_free_move, constant)
    }

    /// When can this pedal be pressed, and how does the other come off? The final stage, run ahead: the first
    /// future sample the pedal can be above 0, with the other pedal's release up to it in `other_release`.
    #[inline(never)]
    fn foot_ahead(&mut self, pedal: Pedal, stage: &HumanLimits, future_samples: usize) -> usize {
        let mut ahead = stage.clone();
        let mut free_from = future_samples;
        let wanting = match pedal {
            Pedal::Accelerator => PedalRequest {
                accelerator_pct: 100.0,
                brake_pct: 0.0,
            },
            Pedal::Brake => PedalRequest {
                accelerator_pct: 0.0,
                brake_pct: 100.0,
            },
        };
        for sample in 0..future_samples.min(self.other_release.len()) {
            let (gas, brake) = ahead.apply(wanting);
            let (own, other) = match pedal {
                Pedal::Accelerator => (gas, brake),
                Pedal::Brake => (brake, gas),
            };
            if own > 0.0 {
                free_from = sample;
                break;
            }
            self.other_release[sample] = other;
        }
        free_from
    }

    /// Moves: block boundaries in samples from now, growing linearly in length, and each move's bounds (rates,
    /// off until the foot is on the pedal, or off as fast as it can be when `forced_off`). Returns the first
    /// move the pedal can make.
    #[inline(never)]
    fn set_moves(
        &mut self,
        horizon: &Horizon,
        switching: bool,
        forced_off: bool,
        now_fraction: f64,
    ) -> usize {
        let Horizon {
            moves,
            future_samples,
            free_from,
            ..
        } = *horizon;
        let total = moves * (moves + 1);
        self.boundaries[0] = 0;
        for j in 1..=moves {
            let at = (future_samples * j * (j + 1) + total / 2) / total;
            self.boundaries[j] = at.max(self.boundaries[j - 1] + 1).min(future_samples);
        }
        self.boundaries[moves] = future_samples;
        let mut first_free_move = moves;
        for j in 0..moves {
            let (start, end) = (self.boundaries[j], self.boundaries[j + 1]);
            let rise = if j == 0 {
                1
            } else {
                start - self.boundaries[j - 1]
            };
            self.bounds.rise[j] = self.press_step * rise.max(1) as f64;
            self.bounds.fall[j] = self.release_step * rise.max(1) as f64;
            self.bounds.upper[j] = if forced_off {
                // Off as fast as the release rate lets it: the fastest release is then the only plan.
                (now_fraction - self.release_step * (start + 1) as f64).max(0.0) + OFF
            } else if end <= free_from {
                OFF
            } else {
                1.0
            };
            if end > free_from && first_free_move == moves {
                first_free_move = j;
                if switching {
                    // The pedal the foot arrives on starts from 0.
                    self.bounds.rise[j] = self.press_step;
                }
            }
        }
        self.bounds.now = now_fraction;
        first_free_move
    }

    /// Pedals per tick from now: the move or the other pedal's release.
    #[inline(never)]
    fn set_tick_pedals(&mut self, pedal: Pedal, horizon: &Horizon) {
        let k = self.ticks_per_sample;
        let Horizon {
            known,
            moves,
            free_from,
            ..
        } = *horizon;
        // The samples only grow, so the move they fall in is found by walking on from the last one.
        let mut current_move = 0;
        for offset in known..horizon.steps * self.ticks_per_step {
            let sample = (offset - known) / k;
            let move_index = if sample >= free_from {
                while current_move + 1 < moves && sample >= self.boundaries[current_move + 1] {
                    current_move += 1;
                }
                current_move
            } else {
                usize::MAX
            };
            self.tick_move[offset] = move_index;
            let other = if sample < free_from {
                self.other_release[sample.min(self.other_release.len() - 1)]
            } else {
                0.0
            };
            match pedal {
                Pedal::Accelerator => {
                    self.tick_gas[offset] = 0.0;
                    self.tick_brake[offset] = other;
                }
                Pedal::Brake => {
                    self.tick_gas[offset] = other;
                    self.tick_brake[offset] = 0.0;
                }
            }
        }
    }

    /// Inputs per model sample: a known part and the moves' weights; the gas with the observer's gain.
    #[inline(never)]
    fn set_step_inputs(&mut self, pedal: Pedal, horizon: &Horizon) {
        let m = self.ticks_per_step;
        let Horizon {
            known,
            steps,
            moves,
            ..
        } = *horizon;
        let u0 = self.model.gas_offset_pct();
        let gain = self.bank[self.state.anchor].filter.gas_gain();
        self.step_weight[..steps * moves].fill(0.0);
        for step in 0..steps {
            let mut gas_in = 0.0;
            let mut brake_in = 0.0;
            for offset in step * m..(step + 1) * m {
                let factor = gain * self.tick_factor[offset];
                gas_in += factor * (self.tick_gas[offset] + u0);
                brake_in += self.tick_brake[offset];
                if offset >= known {
                    let move_index = self.tick_move[offset];
                    if move_index != usize::MAX {
                        let per_percent = match pedal {
                            Pedal::Accelerator => factor,
                            Pedal::Brake => 1.0,
                        };
                        self.step_weight[step * moves + move_index] +=
                            100.0 * per_percent / m as f64;
                    }
                }
            }
            self.step_gas[step] = gas_in / m as f64;
            self.step_brake[step] =
                brake_in / m as f64 + self.bank[self.state.anchor].filter.disturbance_pct();
        }
    }

    /// The free response (the speed with the moves at 0) and the weight of each model sample's speed error.
    #[inline(never)]
    fn free_response(&mut self, horizon: &Horizon) {
        let m = self.ticks_per_step;
        let known = horizon.known;
        self.x
            .copy_from_slice(self.bank[self.state.anchor].filter.state());
        let mut gear = self.state.observer_gear;
        for step in 0..horizon.steps {
            let end = (step + 1) * m - 1;
            let reference = self.reference[step];
            self.model.step(
                &self.x,
                &mut self.x_next,
                self.step_gas[step],
                self.step_brake[step],
                true,
            );
            // The drag's tangent at the desired speed: the speed the plan aims at.
            self.model
                .add_speed_squared(&self.x, &mut self.x_next, gear, reference.max(0.0), true);
            // `step` overwrites all of `x_next`: a swap, not a copy (a copy of a runtime length is a call).
            std::mem::swap(&mut self.x, &mut self.x_next);
            let next_gear = self.tick_gear[end];
            if next_gear != gear && self.model.rescales_at_shifts() {
                self.model
                    .rescale_for_gear_change(&mut self.x, gear, next_gear, true);
            }
            gear = next_gear;
            self.y_free[step] = self.model.output(&self.x, gear, true);
            let influenced = (step + 1) * m > known;
            // A stop: a predicted speed at or below 0 is no error (the truck stands; the linear model would
            // go on backwards and ask for gas to hold it at 0).
            let stands = reference <= 0.0 && self.y_free[step] <= 0.0;
            // Near errors weigh most: the far end of the horizon, where the prediction is least sure, is for
            // seeing what comes (a step, a stop), not for fine tracking. (`decay_by_ticks`: exp(-t / decay),
            // tabulated once.)
            let decay = self.decay_by_ticks[((step + 1) * m).saturating_sub(known)];
            self.error_weight[step] = if influenced && !stands {
                self.speed_weight * self.step_s * decay
            } else {
                0.0
            };
        }
    }

    /// Sensitivities of the speed to each move: every move's zero-state response to its weights, all moves
    /// stepped together through each model sample (the same arithmetic as `PredictionModel::step` and
    /// `PredictionModel::add_speed_squared` without the affine parts, in one loop: the per-call work was most
    /// of it for a model of two states).
    fn sensitivities(&mut self, pedal: Pedal, horizon: &Horizon) {
        match self.model.state_count() {
            1 => self.sensitivities_of::<1>(pedal, horizon),
            2 => self.sensitivities_of::<2>(pedal, horizon),
            3 => self.sensitivities_of::<3>(pedal, horizon),
            4 => self.sensitivities_of::<4>(pedal, horizon),
            _ => self.sensitivities_of::<0>(pedal, horizon),
        }
    }

    /// [`Self::sensitivities`] for a model of `STATES` states, or of any number with `STATES` = 0: a state
    /// count known when compiling lets the small loops over the states unroll (the same additions in the same
    /// order, so the same figures), which halves this stage's time for the models of 1 to 4 states.
    #[inline(never)]
    fn sensitivities_of<const STATES: usize>(&mut self, pedal: Pedal, horizon: &Horizon) {
        let m = self.ticks_per_step;
        let n = if STATES > 0 {
            STATES
        } else {
            self.model.state_count()
        };
        let Horizon { steps, moves, .. } = *horizon;
        let states = &mut self.move_states[..moves * n];
        states.fill(0.0);
        // Before a move's first model sample its response is exactly 0.
        for (j, first) in self.move_first_step[..moves].iter_mut().enumerate() {
            *first = (0..steps)
                .find(|&step| self.step_weight[step * moves + j] != 0.0)
                .unwrap_or(steps);
        }
        let model = &self.model;
        let a = &model.a()[..n * n];
        let column = match pedal {
            Pedal::Accelerator => model.gas_column(),
            Pedal::Brake => model.brake_column(),
        };
        // Sliced to the state count, so that with `STATES` > 0 every loop below has a length known when compiling.
        let c = &model.output_coefficients()[..n];
        let drag = model.speed_squared_gain();
        let drag = &drag[..drag.len().min(n)];
        let column = &column[..n];
        let next = &mut self.x_next[..n];
        let mut gear = self.state.observer_gear;
        for step in 0..steps {
            let nominal_mps = self.reference[step].max(0.0);
            let next_gear = self.tick_gear[(step + 1) * m - 1];
            let scale_now = model.output_scale(gear);
            let rescale = (next_gear != gear && model.rescales_at_shifts())
                .then(|| model.output_scale(gear) / model.output_scale(next_gear));
            let scale_next = model.output_scale(next_gear);
            for j in 0..moves {
                if step < self.move_first_step[j] {
                    self.sensitivity[j * steps + step] = 0.0;
                    continue;
                }
                let weight = self.step_weight[step * moves + j];
                let x = &mut states[j * n..(j + 1) * n];
                for (i, next) in next.iter_mut().enumerate() {
                    let mut ax = 0.0;
                    for (a, x) in a[i * n..(i + 1) * n].iter().zip(x.iter()) {
                        ax += a * x;
                    }
                    *next = ax + column[i] * weight;
                }
                if !drag.is_empty() {
                    let mut cx = 0.0;
                    for (c, x) in c.iter().zip(x.iter()) {
                        cx += c * x;
                    }
                    let term = 2.0 * nominal_mps * (scale_now * cx);
                    for (next, gain) in next.iter_mut().zip(drag) {
                        *next += gain * term;
                    }
                }
                let mut y = 0.0;
                for ((x, next), c) in x.iter_mut().zip(next.iter()).zip(c) {
                    *x = match rescale {
                        Some(scale) => scale * next,
                        None => *next,
                    };
                    y += c * *x;
                }
                self.sensitivity[j * steps + step] = scale_next * y;
            }
            gear = next_gear;
        }
    }

    /// The program's matrices: P = 2 (Gᵀ W G + effort + change), q = 2 (Gᵀ W (y_free - r) - change u_now e0).
    /// Returns the part of the cost that does not depend on the moves.
    #[inline(never)]
    fn set_program_data(&mut self, index: usize, horizon: &Horizon, now_fraction: f64) -> f64 {
        let Horizon { steps, moves, .. } = *horizon;
        let effort = self.effort_weight[index] * self.sample_time_s;
        let change = |_: usize| self.change_weight;
        let mut constant = change(0) * now_fraction * now_fraction;
        for step in 0..steps {
            let error = self.y_free[step] - self.reference[step];
            constant += self.error_weight[step] * error * error;
        }
        // A move's sensitivities are exactly 0 before its first model sample, so the sums start there (the
        // terms left out are zeros: the same figures).
        for j in 0..moves {
            let length = (self.boundaries[j + 1] - self.boundaries[j]) as f64;
            let first_j = self.move_first_step[j];
            for i in 0..=j {
                let mut value = 0.0;
                for step in first_j.max(self.move_first_step[i])..steps {
                    value += self.sensitivity[i * steps + step]
                        * self.error_weight[step]
                        * self.sensitivity[j * steps + step];
                }
                if i == j {
                    value += effort * length
                        + change(j)
                        + if j + 1 < moves { change(j + 1) } else { 0.0 };
                } else if i + 1 == j {
                    value -= change(j);
                }
                self.p_upper[upper_index(i, j)] = 2.0 * value;
            }
            let mut linear = 0.0;
            for step in first_j..steps {
                linear += self.sensitivity[j * steps + step]
                    * self.error_weight[step]
                    * (self.y_free[step] - self.reference[step]);
            }
            if j == 0 {
                linear -= change(0) * now_fraction;
            }
            self.q[j] = 2.0 * linear;
        }
        constant
    }

    /// Solves the program set up by [`Self::set_program_data`]: its outcome, total cost and the pedal to ask
    /// for now (the first move the pedal can make).
    #[inline(never)]
    fn solve(&mut self, index: usize, moves: usize, first_free_move: usize, constant: f64) -> Plan {
        let program = &mut self.programs[index];
        program.set_data(&self.p_upper, &self.q, &self.bounds);
        let outcome = program.solve();
        if outcome != QpOutcome::Solved {
            return Plan { outcome, ..NO_PLAN };
        }
        self.state.stats.programs_solved += 1;
        self.state.stats.iterations += u64::from(program.iterations());
        self.state.stats.programs_certified += u64::from(program.certified());
        let solution = program.solution();
        let first = solution[first_free_move.min(moves - 1)];
        let request_pct = if first < NEGLIGIBLE {
            0.0
        } else {
            (100.0 * first).clamp(0.0, 100.0)
        };
        Plan {
            outcome,
            cost: program.objective() + constant,
            request_pct,
        }
    }
}
