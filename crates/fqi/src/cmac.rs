//! The four CMAC learners of `fqi-cmac` (model.md §4) as an [`Approximator`]: a tile-coding
//! layout that turns states into features, and a learner over those features.
//!
//! Every transition is encoded once ([`CmacEncoding`]); an iteration is then passes over flat
//! index arrays, with the targets and values fused for large weights (the same numbers).

use fqi_cmac::{FeatureMatrix, Learner, QFunction, RowLinks};
use fqi_plants::Plant;
use fqi_tiles::Layout;
use nalgebra::SVector;
use rand::Rng;

use crate::approximator::{ActionValues, Approximator};
use crate::check::ValidRunConfig;
use crate::error::FqiError;
use crate::transitions::{Transitions, check_fits};

/// A CMAC Q-function approximator: a tile-coding [`Layout`] and an `fqi_cmac` [`Learner`] (the
/// LMS CMAC, the A-CMAC, the AE-CMAC or the exact-mean CMAC) sized for it.
///
/// Its [`fit`](Approximator::fit) is the learner's fit (model.md §4.8) from the current
/// weights; [`reset`](Approximator::reset) is `Learner::reset`.
#[derive(Debug, Clone)]
pub struct Cmac {
    layout: Layout,
    learner: Learner,
}

/// The CMAC's encoding of F: per transition, the m active features of (s, u) and the m base
/// features of s′ (action a's are base + a), and for weights above 256 KiB the [`RowLinks`] of
/// the fused pass.
#[derive(Debug, Clone)]
pub struct CmacEncoding {
    features: FeatureMatrix,
    next_bases: FeatureMatrix,
    links: Option<RowLinks>,
}

/// F with the CMAC's encoding: what a run on a built-in learner collects.
pub type EncodedTransitions = Transitions<CmacEncoding>;

/// The rows [`CmacEncoding::extend`] encodes at a time.
const ENCODE_CHUNK_ROWS: usize = 1024;

/// Below this many bytes of weights (which then sit in L1/L2) the target and the value pass run
/// separately; above it they are fused (docs/performance.md). The bits are the same either way.
const FUSE_MIN_WEIGHT_BYTES: usize = 256 << 10;

/// Runs `f` on a buffer of `m` indices, on the stack for up to 32.
fn with_buffer<T>(m: usize, f: impl FnOnce(&mut [u32]) -> T) -> T {
    const ON_STACK: usize = 32;
    if m <= ON_STACK {
        f(&mut [0u32; ON_STACK][..m])
    } else {
        f(&mut vec![0u32; m])
    }
}

/// Runs `f` on the base features of `state`.
fn with_bases<T>(layout: &Layout, state: &[f64], f: impl FnOnce(&[u32]) -> T) -> T {
    with_buffer(layout.n_grids(), |bases| {
        layout.encode_base(state, bases);
        f(bases)
    })
}

impl Cmac {
    /// The approximator of `learner` on `layout`.
    ///
    /// # Errors
    /// [`FqiError::Learner`] if the learner is not sized for the layout (features, grids,
    /// actions).
    pub fn new(layout: Layout, learner: Learner) -> Result<Self, FqiError> {
        learner.q_function().check_layout(&layout)?;
        Ok(Cmac { layout, learner })
    }

    /// The configured learner of run `run` of `config` on `plant`'s state box, all weights 0:
    /// the approximator of [`fitted_q_iteration`](crate::fitted_q_iteration), for
    /// [`fitted_q_iteration_on`](crate::fitted_q_iteration_on) on a plant of the caller's.
    ///
    /// # Errors
    /// [`FqiError::Tiles`] if the layout does not fit the plant's state box; errors of the
    /// learner's parameters.
    pub fn for_run<const D: usize, P: Plant<D>>(
        config: &ValidRunConfig,
        plant: &P,
        run: u32,
    ) -> Result<Self, FqiError> {
        let params = config.layout_params(&plant.state_box(), plant.n_actions());
        let layout = params.check()?;
        let learner = Learner::for_layout(&config.learner_params(run)?, &layout)?;
        Ok(Cmac { layout, learner })
    }

    /// The layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The learner.
    pub fn learner(&self) -> &Learner {
        &self.learner
    }

    /// The current Q-function over the layout's features.
    pub fn q_function(&self) -> &QFunction {
        self.learner.q_function()
    }

    /// The layout and the learner.
    pub fn into_parts(self) -> (Layout, Learner) {
        (self.layout, self.learner)
    }

    /// Whether the targets and the values take the fused pass.
    fn fuses(&self) -> bool {
        self.layout.n_features() * std::mem::size_of::<f64>() > FUSE_MIN_WEIGHT_BYTES
    }
}

impl CmacEncoding {
    fn empty(n_grids: usize) -> Result<Self, FqiError> {
        Ok(CmacEncoding {
            features: FeatureMatrix::new(n_grids)?,
            next_bases: FeatureMatrix::new(n_grids)?,
            links: None,
        })
    }

    /// Encodes the transitions of `set` that the matrices do not hold yet.
    fn extend(
        &mut self,
        layout: &Layout,
        set: &fqi_transitions::TransitionSet,
    ) -> Result<(), FqiError> {
        let (from, m) = (self.features.n_rows(), layout.n_grids());
        // A chunk of rows at a time through two small buffers, so that encoding a round holds no
        // copy of its rows beside the matrices.
        let chunk = ENCODE_CHUNK_ROWS.min(set.len().saturating_sub(from));
        let mut features = vec![0u32; chunk * m];
        let mut next_bases = vec![0u32; chunk * m];
        let mut start = from;
        while start < set.len() {
            let end = (start + chunk).min(set.len());
            let rows = (end - start) * m;
            for (i, l) in (start..end).enumerate() {
                let row = i * m..(i + 1) * m;
                let action = set.actions()[l] as usize;
                layout.encode(set.state(l), action, &mut features[row.clone()]);
                layout.encode_base(set.next_state(l), &mut next_bases[row]);
            }
            // The layout's indices are below n_features ≤ 2³² (checked when it was built), so
            // the matrices accept them.
            self.features.extend_from_slice(&features[..rows])?;
            self.next_bases.extend_from_slice(&next_bases[..rows])?;
            start = end;
        }
        Ok(())
    }
}

impl Transitions<CmacEncoding> {
    /// Encodes every transition of `set` with `layout` (offline mode, or the inference loop on a
    /// given set). An open last episode is closed as truncated, so that new episodes start after
    /// it.
    ///
    /// # Errors
    /// [`FqiError::TransitionsMismatch`] if the set's state dimension or number of actions is not
    /// the layout's.
    pub fn from_set(
        set: fqi_transitions::TransitionSet,
        layout: &Layout,
    ) -> Result<Self, FqiError> {
        check_fits(&set, layout.dim(), layout.n_actions())?;
        let mut data = Transitions::from_parts(set, CmacEncoding::empty(layout.n_grids())?)?;
        let (set, encoding) = data.set_and_encoding();
        encoding.extend(layout, set)?;
        Ok(data)
    }

    /// The active features of every training input (s, u).
    pub fn features(&self) -> &FeatureMatrix {
        &self.encoding().features
    }

    /// The base features of every next state s′ (action a's are base + a).
    pub fn next_bases(&self) -> &FeatureMatrix {
        &self.encoding().next_bases
    }
}

impl ActionValues for Cmac {
    fn n_actions(&self) -> usize {
        self.layout.n_actions()
    }

    fn value(&self, state: &[f64], action: usize) -> f64 {
        with_buffer(self.layout.n_grids(), |features| {
            self.layout.encode(state, action, features);
            self.q_function().value(features)
        })
    }

    fn action_values(&self, state: &[f64], out: &mut [f64]) {
        with_bases(&self.layout, state, |b| {
            self.q_function().action_values(b, out)
        });
    }

    fn greedy_action(&self, state: &[f64]) -> usize {
        with_bases(&self.layout, state, |b| self.q_function().greedy_action(b))
    }

    fn greedy_action_random_ties<R: Rng + ?Sized>(&self, state: &[f64], rng: &mut R) -> usize {
        with_bases(&self.layout, state, |b| {
            self.q_function().greedy_action_random_ties(b, rng)
        })
    }

    fn greedy_actions<const D: usize>(&self, states: &[SVector<f64, D>], out: &mut [usize]) {
        let (q, mut bases) = (self.q_function(), vec![0u32; self.layout.n_grids()]);
        for (s, o) in states.iter().zip(out) {
            self.layout.encode_base(s.as_slice(), &mut bases);
            *o = q.greedy_action(&bases);
        }
    }
}

impl Approximator for Cmac {
    type Encoding = CmacEncoding;

    fn new_encoding(&self) -> CmacEncoding {
        // The layout has at least one grid, which is all a matrix needs.
        CmacEncoding::empty(self.layout.n_grids())
            .unwrap_or_else(|_| unreachable!("a layout has at least one grid"))
    }

    fn encode(
        &self,
        set: &fqi_transitions::TransitionSet,
        encoding: &mut CmacEncoding,
    ) -> Result<(), FqiError> {
        check_fits(set, self.layout.dim(), self.layout.n_actions())?;
        if encoding.features.n_rows() == set.len() && (encoding.links.is_some() || !self.fuses()) {
            return Ok(());
        }
        encoding.extend(&self.layout, set)?;
        let (f, b) = (&encoding.features, &encoding.next_bases);
        encoding.links = self
            .fuses()
            .then(|| RowLinks::new(f, b, self.layout.n_actions()))
            .transpose()?;
        Ok(())
    }

    fn fit(&mut self, data: &EncodedTransitions, targets: &[f64]) -> Result<bool, FqiError> {
        Ok(self.learner.fit(data.features(), targets)?.finite)
    }

    fn reset(&mut self) {
        self.learner.reset();
    }

    fn targets(
        &self,
        data: &EncodedTransitions,
        discount: f64,
        out: &mut [f64],
    ) -> Result<(), FqiError> {
        let (rewards, terminal) = (data.rewards(), data.terminal());
        Ok(self
            .q_function()
            .targets(data.next_bases(), rewards, terminal, discount, out)?)
    }

    fn values(&self, data: &EncodedTransitions, out: &mut [f64]) -> Result<(), FqiError> {
        Ok(self.q_function().values(data.features(), out)?)
    }

    fn targets_and_values(
        &self,
        data: &EncodedTransitions,
        discount: f64,
        targets: &mut [f64],
        values: &mut [f64],
    ) -> Result<(), FqiError> {
        match &data.encoding().links {
            Some(links) if self.fuses() && links.len() == data.len() => {
                let (rewards, terminal) = (data.rewards(), data.terminal());
                let (features, next_bases) = (data.features(), data.next_bases());
                Ok(self.q_function().targets_and_values(
                    features, next_bases, links, rewards, terminal, discount, targets, values,
                )?)
            }
            _ => {
                self.targets(data, discount, targets)?;
                self.values(data, values)
            }
        }
    }
}
