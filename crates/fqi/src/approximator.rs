//! FQI's interface to a Q-function approximator (model.md §5.10), the "supervised learning
//! method" of the paper's Fig. 1: [`ActionValues`] reads Q̂, [`Approximator`] fits it (two small
//! traits, in the manner of linfa's `Fit`/`Predict`). The four CMAC learners implement both
//! through [`Cmac`](crate::Cmac).

use nalgebra::SVector;
use rand::Rng;

use crate::error::FqiError;
use crate::transitions::Transitions;

/// A Q-function over continuous states (`&[f64]`, of the plant's dimension) and the discrete
/// actions 0 … `n_actions − 1`. Reads are pure (the same value until the next
/// [`fit`](Approximator::fit) or [`reset`](Approximator::reset)), and an overridden method gives
/// the numbers of its provided version (model.md §5.10).
pub trait ActionValues {
    /// The number of discrete actions, at least 1.
    fn n_actions(&self) -> usize;

    /// Q̂(s, u) for `state` s and `action` u < [`n_actions`](Self::n_actions).
    fn value(&self, state: &[f64], action: usize) -> f64;

    /// `out[u]` = Q̂(s, u) for every action; `out` has one slot per action.
    fn action_values(&self, state: &[f64], out: &mut [f64]) {
        for (u, o) in out.iter_mut().enumerate() {
            *o = self.value(state, u);
        }
    }

    /// max_u Q̂(s, u), a running maximum from −∞ in action order that a NaN value makes NaN (so
    /// that divergence stays visible in the targets).
    fn max_value(&self, state: &[f64]) -> f64 {
        let mut best = f64::NEG_INFINITY;
        for u in 0..self.n_actions() {
            let v = self.value(state, u);
            if v.is_nan() {
                return v;
            }
            if v > best {
                best = v;
            }
        }
        best
    }

    /// The greedy action of evaluation: the first action of highest value (ties to the lowest
    /// index); a NaN value is never preferred, and if every value is NaN the result is action 0.
    fn greedy_action(&self, state: &[f64]) -> usize {
        fqi_cmac::greedy_action_of(self.n_actions(), |u| self.value(state, u))
    }

    /// The greedy action of exploration: ties broken uniformly at random, with one draw from
    /// `rng` only when two or more actions tie; a NaN value is never preferred, and if every
    /// value is NaN all actions tie.
    fn greedy_action_random_ties<R: Rng + ?Sized>(&self, state: &[f64], rng: &mut R) -> usize {
        fqi_cmac::greedy_action_random_ties_of(self.n_actions(), |u| self.value(state, u), rng)
    }

    /// `out[j]` = [`greedy_action`](Self::greedy_action) of `states[j]`: the evaluation's test
    /// episodes, stepped together.
    fn greedy_actions<const D: usize>(&self, states: &[SVector<f64, D>], out: &mut [usize]) {
        for (s, o) in states.iter().zip(out) {
            *o = self.greedy_action(s.as_slice());
        }
    }
}

/// A Q-function approximator that fitted Q iteration can fit: the "supervised learning method"
/// of the paper's Fig. 1, with the contract of model.md §5.10.
///
/// Per round, fitted Q iteration explores (reading Q̂ through [`ActionValues`]), appends the new
/// transitions to F and calls [`encode`](Self::encode); then, per iteration N, it takes the
/// [`targets`](Self::targets) of Q̂_{N−1} on F, calls [`reset`](Self::reset) if the configuration
/// asks for weight reset, [`fit`](Self::fit)s Q̂_N (**warm start**: from the current parameters),
/// and takes Q̂_N's [`values`](Self::values) on F for the Bellman residual BR_N (model.md §5.3).
/// Results must depend only on the inputs and the approximator's own seeded state, so that a run
/// is bit-identical for any thread count; an overridden provided method (such as a fused
/// [`targets_and_values`](Self::targets_and_values)) gives the numbers of the provided version.
pub trait Approximator: ActionValues {
    /// What the approximator computes once per transition of F and keeps (the CMAC's active
    /// features of (s, u) and base features of s′); `()` if it reads the transitions themselves.
    type Encoding;

    /// The encoding of an empty F.
    fn new_encoding(&self) -> Self::Encoding;

    /// Extends `encoding`, which covers the first transitions of `transitions` (F only grows), to
    /// all of them. The provided version does nothing.
    ///
    /// # Errors
    /// An error of the approximator for transitions it cannot encode.
    fn encode(
        &self,
        transitions: &fqi_transitions::TransitionSet,
        encoding: &mut Self::Encoding,
    ) -> Result<(), FqiError> {
        let _ = (transitions, encoding);
        Ok(())
    }

    /// Fits Q̂_N to TF: the training inputs (s_l, u_l) of `data` with `targets[l]` each, one per
    /// transition in collection order (how often and in what order it presents each is its own
    /// business), starting from the current parameters. Returns whether every parameter is
    /// finite afterwards; `false` stops the run as diverged (model.md §5.5).
    ///
    /// # Errors
    /// An error of the approximator (a shape it does not take); the run stops with it.
    fn fit(
        &mut self,
        data: &Transitions<Self::Encoding>,
        targets: &[f64],
    ) -> Result<bool, FqiError>;

    /// Back to Q̂₀, the state the approximator was built in (for the CMACs: zero weights, no
    /// weight updated yet).
    fn reset(&mut self);

    /// `out[l]` = r_l if transition l is terminal, else r_l + `discount` · max_u Q̂(s′_l, u).
    ///
    /// # Errors
    /// An error of the approximator.
    fn targets(
        &self,
        data: &Transitions<Self::Encoding>,
        discount: f64,
        out: &mut [f64],
    ) -> Result<(), FqiError> {
        let (rewards, terminal) = (data.rewards(), data.terminal());
        for (l, o) in out.iter_mut().enumerate().take(data.len()) {
            *o = if terminal[l] {
                rewards[l]
            } else {
                rewards[l] + discount * self.max_value(data.next_state(l))
            };
        }
        Ok(())
    }

    /// `out[l]` = Q̂(s_l, u_l) for every transition of `data`.
    ///
    /// # Errors
    /// An error of the approximator.
    fn values(&self, data: &Transitions<Self::Encoding>, out: &mut [f64]) -> Result<(), FqiError> {
        for (l, o) in out.iter_mut().enumerate().take(data.len()) {
            *o = self.value(data.state(l), data.action(l));
        }
        Ok(())
    }

    /// [`targets`](Self::targets) into `targets` and [`values`](Self::values) into `values`,
    /// from the same parameters.
    ///
    /// # Errors
    /// As [`targets`](Self::targets) and [`values`](Self::values).
    fn targets_and_values(
        &self,
        data: &Transitions<Self::Encoding>,
        discount: f64,
        targets: &mut [f64],
        values: &mut [f64],
    ) -> Result<(), FqiError> {
        self.targets(data, discount, targets)?;
        self.values(data, values)
    }
}

/// BR_N = (1/|F|) Σ_l (Q̂_N(x_l) − Q̂_{N−1}(x_l))² from the values `new` of Q̂_N and `old` of
/// Q̂_{N−1} on F, the squares summed in collection order (model.md §5.3); 0 for an empty F.
pub(crate) fn bellman_residual(new: &[f64], old: &[f64]) -> f64 {
    if new.is_empty() {
        return 0.0;
    }
    let sum: f64 = new.iter().zip(old).map(|(a, b)| (a - b) * (a - b)).sum();
    sum / new.len() as f64
}

impl<E> Transitions<E> {
    /// F holding the transitions of `set`, encoded by `approximator` (an open last episode is
    /// closed as truncated): the inference loop's input for a set of the caller's.
    ///
    /// # Errors
    /// The approximator's encoding errors; [`FqiError::Transitions`] if the open episode cannot
    /// be closed.
    pub fn encoded<A: Approximator<Encoding = E>>(
        set: fqi_transitions::TransitionSet,
        approximator: &A,
    ) -> Result<Self, FqiError> {
        let mut data = Transitions::from_parts(set, approximator.new_encoding())?;
        let (set, encoding) = data.set_and_encoding();
        approximator.encode(set, encoding)?;
        Ok(data)
    }
}
