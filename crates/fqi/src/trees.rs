//! Tree ensembles as FQI approximators (model.md §5.11): one ensemble per action, as Ernst,
//! Geurts & Wehenkel (2005) fit Q̂(·, u) for each action u on the transitions that took it.

use fqi_plants::Plant;
use fqi_transitions::TransitionSet;
use fqi_trees::{Forest, Leaves, Method, ValidForestParams};
use nalgebra::SVector;

use crate::approximator::{ActionValues, Approximator};
use crate::check::ValidRunConfig;
use crate::error::FqiError;
use crate::seeds::{SeedPart::Int, learner_seed, stream_seed};
use crate::transitions::{Transitions, check_fits};

/// Q̂(s, u) = the prediction of action u's tree ensemble at s, 0 before the first fit and for an
/// action that no transition of F took.
///
/// Each [`fit`](Approximator::fit) grows every ensemble anew on the transitions of its action
/// (Extra-Trees and tree bagging: their structure follows the targets), from a seed drawn from
/// the approximator's seed, the fit's number and the action. With [`frozen`](Self::frozen)
/// structure, an ensemble grown on a set is kept while F stays that set, and later fits only
/// recompute its leaves from the new targets ([`Forest::refit`]): for totally randomized trees,
/// whose structure never reads the targets, the fits of one set then iterate one fixed averager,
/// which converges (Ernst et al. 2005, §4.3). There is no warm start: a fit replaces Q̂.
#[derive(Debug, Clone)]
pub struct TreeEnsembles {
    params: ValidForestParams,
    dim: usize,
    seed: u64,
    frozen: bool,
    fits: u64,
    forests: Vec<Option<Forest>>,
    /// Per action, for a frozen forest: the size of F it was stored for and the forest's leaves at
    /// the next states it looks up.
    leaves: Vec<Option<(usize, Leaves)>>,
}

/// The transitions of F split by action: what a [`TreeEnsembles`] fits each ensemble on.
#[derive(Debug, Clone, Default)]
pub struct ByAction {
    /// Per action, the states of its transitions, row-major.
    inputs: Vec<Vec<f64>>,
    /// Per action, the indices in F of its transitions.
    rows: Vec<Vec<usize>>,
    /// Per transition, its row among its action's transitions.
    position: Vec<usize>,
    /// Per transition l, the transition m = l + 1 whose state is s′_l bit for bit (within an
    /// episode, the next transition), if there is one: action u_m's ensemble holds s′_l as a
    /// training input, and its value there comes from the leaves without a lookup.
    link: Vec<Option<usize>>,
}

impl TreeEnsembles {
    /// Ensembles of `params` over states of dimension `dim` with `n_actions` actions, seeded
    /// with `seed`; with `frozen`, an ensemble's structure is kept across the fits of one set.
    ///
    /// # Errors
    /// [`FqiError::OutOfRange`] if `dim` or `n_actions` is 0.
    pub fn new(
        params: ValidForestParams,
        dim: usize,
        n_actions: usize,
        seed: u64,
        frozen: bool,
    ) -> Result<Self, FqiError> {
        for (field, value) in [("state dimension", dim), ("n_actions", n_actions)] {
            if value == 0 {
                return Err(FqiError::range(field, "at least 1", 0));
            }
        }
        Ok(TreeEnsembles {
            params,
            dim,
            seed,
            frozen,
            fits: 0,
            forests: vec![None; n_actions],
            leaves: vec![None; n_actions],
        })
    }

    /// The configured tree learner of run `run` of `config` on `plant`'s states, not yet fitted:
    /// the approximator of [`run_configured`](crate::run_configured), seeded from the learner
    /// stream of model.md §5.6.
    ///
    /// # Errors
    /// [`FqiError::OutOfRange`] if the configuration's learner is not a tree learner.
    pub fn for_run<const D: usize, P: Plant<D>>(
        config: &ValidRunConfig,
        plant: &P,
        run: u32,
    ) -> Result<Self, FqiError> {
        let learner = &config.config().learner;
        let (Some(params), Some(trees)) = (config.forest_params()?, learner.trees) else {
            let expected =
                "a tree learner (`extra-trees`, `totally-randomized-trees`, `tree-bagging`)";
            return Err(FqiError::range("learner.kind", expected, learner.name()));
        };
        let seed = &config.config().seed;
        let seed = learner_seed(seed.master, &seed.key, &learner.name(), run);
        Self::new(params, D, plant.n_actions(), seed, trees.frozen)
    }

    /// The tree method of the ensembles.
    pub fn method(&self) -> Method {
        self.params.method()
    }

    /// Whether the structure is kept across the fits of one set.
    pub fn frozen(&self) -> bool {
        self.frozen
    }

    /// The ensemble of `action`, if it has been fitted.
    pub fn forest(&self, action: usize) -> Option<&Forest> {
        self.forests.get(action)?.as_ref()
    }

    /// `out[k]` = Q̂(s′_l, u) for l = `open[k]`: from the training leaves of `forest` where s′_l
    /// is the state of a transition of action u that the forest was grown on, else looked up,
    /// at the stored leaves of a frozen forest on this set (the same bits every way).
    fn next_values(
        &self,
        data: &Transitions<ByAction>,
        open: &[usize],
        u: usize,
        forest: &Forest,
        out: &mut [f64],
    ) -> Result<(), FqiError> {
        let by = data.encoding();
        let covers = forest.n_samples() == by.rows[u].len();
        let trained = if covers {
            forest.training_predictions()
        } else {
            &[]
        };
        let mut lookup = Vec::new();
        for (k, &l) in open.iter().enumerate() {
            match by.link[l] {
                Some(m) if covers && data.action(m) == u => out[k] = trained[by.position[m]],
                _ => lookup.push(k),
            }
        }
        let mut looked_up = vec![0.0; lookup.len()];
        match &self.leaves[u] {
            Some((len, leaves)) if *len == data.len() => {
                forest.predict_at_leaves(leaves, &mut looked_up)
            }
            _ => forest.predict_into(&lookup_states(data, open, &lookup), &mut looked_up),
        }
        .map_err(FqiError::Trees)?;
        for (&k, v) in lookup.iter().zip(looked_up) {
            out[k] = v;
        }
        Ok(())
    }

    /// For a frozen forest of action `u` that covers its transitions of `data`: its leaves at the
    /// next states that [`next_values`](Self::next_values) looks up, kept for the later fits of
    /// the same set.
    fn store_leaves(&mut self, data: &Transitions<ByAction>, u: usize) -> Result<(), FqiError> {
        let Some(forest) = &self.forests[u] else {
            self.leaves[u] = None;
            return Ok(());
        };
        let by = data.encoding();
        let open: Vec<usize> = (0..data.len()).filter(|&l| !data.terminal()[l]).collect();
        let lookup: Vec<usize> = (0..open.len())
            .filter(|&k| by.link[open[k]].is_none_or(|m| data.action(m) != u))
            .collect();
        let leaves = forest
            .leaves(&lookup_states(data, &open, &lookup))
            .map_err(FqiError::Trees)?;
        self.leaves[u] = Some((data.len(), leaves));
        Ok(())
    }
}

impl ActionValues for TreeEnsembles {
    fn n_actions(&self) -> usize {
        self.forests.len()
    }

    /// NaN for a state that is not of the ensembles' dimension.
    fn value(&self, state: &[f64], action: usize) -> f64 {
        match &self.forests[action] {
            None => 0.0,
            Some(forest) => forest.predict_one(state).unwrap_or(f64::NAN),
        }
    }

    /// Every action's ensemble looked up at all the states in one batch (the same bits as
    /// [`value`](Self::value)), then the evaluation's rule: the first action of highest value,
    /// never a NaN one.
    fn greedy_actions<const D: usize>(&self, states: &[SVector<f64, D>], out: &mut [usize]) {
        let flat: Vec<f64> = states.iter().flat_map(|s| s.iter().copied()).collect();
        let mut best = vec![f64::NEG_INFINITY; states.len()];
        let mut values = vec![0.0; states.len()];
        out.iter_mut().for_each(|o| *o = 0);
        for (u, forest) in self.forests.iter().enumerate() {
            let read = match forest {
                Some(f) if D == self.dim => f.predict_into(&flat, &mut values).is_ok(),
                Some(_) => false,
                None => {
                    values.fill(0.0);
                    true
                }
            };
            if !read {
                values.fill(f64::NAN);
            }
            for ((o, b), &v) in out.iter_mut().zip(&mut best).zip(&values) {
                if v > *b {
                    (*o, *b) = (u, v);
                }
            }
        }
    }
}

impl Approximator for TreeEnsembles {
    type Encoding = ByAction;

    fn new_encoding(&self) -> ByAction {
        ByAction {
            inputs: vec![Vec::new(); self.forests.len()],
            rows: vec![Vec::new(); self.forests.len()],
            position: Vec::new(),
            link: Vec::new(),
        }
    }

    fn encode(&self, set: &TransitionSet, encoding: &mut ByAction) -> Result<(), FqiError> {
        check_fits(set, self.dim, self.forests.len())?;
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        for l in encoding.position.len()..set.len() {
            let u = set.actions()[l] as usize;
            encoding.position.push(encoding.rows[u].len());
            encoding.inputs[u].extend_from_slice(set.state(l));
            encoding.rows[u].push(l);
            // The link of l − 1 waits for transition l.
            if l > 0 && same(set.next_state(l - 1), set.state(l)) {
                encoding.link[l - 1] = Some(l);
            }
            encoding.link.push(None);
        }
        Ok(())
    }

    fn fit(&mut self, data: &Transitions<ByAction>, targets: &[f64]) -> Result<bool, FqiError> {
        let by = data.encoding();
        let fit = self.fits;
        let keep: Vec<bool> = (0..self.forests.len())
            .map(|u| {
                self.frozen
                    && self.forests[u]
                        .as_ref()
                        .is_some_and(|f| f.n_samples() == by.rows[u].len())
            })
            .collect();
        for (u, &keep) in keep.iter().enumerate() {
            let y: Vec<f64> = by.rows[u].iter().map(|&l| targets[l]).collect();
            if keep {
                let forest = self.forests[u].as_mut().expect("kept above");
                forest.refit(&y).map_err(FqiError::Trees)?;
            } else if y.is_empty() {
                // An action without samples keeps no ensemble.
                self.forests[u] = None;
            } else {
                // The seed of action u's ensemble in fit number `fit`.
                let seed = stream_seed("trees", &[Int(self.seed), Int(fit), Int(u as u64)]);
                let (params, inputs) = (&self.params, &by.inputs[u]);
                // The new ensemble replaces the old one, which the targets no longer need, tree
                // by tree in its memory: a fit never holds two generations of an ensemble (and an
                // error leaves none).
                let fitted = match self.forests[u].take() {
                    Some(mut forest) => forest
                        .fit_again(params, inputs, self.dim, &y, seed)
                        .map(|()| forest),
                    None => Forest::fit(params, inputs, self.dim, &y, seed),
                };
                let forest = self.forests[u].insert(fitted.map_err(FqiError::Trees)?);
                // A forest grown anew at every fit is never refitted: only its lookups and its
                // training predictions are needed, not the samples behind them.
                if !self.frozen {
                    forest.forget_samples();
                }
            }
            let stored = self.leaves[u]
                .as_ref()
                .is_some_and(|(len, _)| *len == data.len());
            if self.frozen && !(keep && stored) {
                self.store_leaves(data, u)?;
            }
        }
        self.fits += 1;
        // A leaf is a mean of finite targets (the forest refuses others), so Q̂ stays finite.
        Ok(true)
    }

    fn reset(&mut self) {
        self.fits = 0;
        self.forests.iter_mut().for_each(|f| *f = None);
        self.leaves.iter_mut().for_each(|l| *l = None);
    }

    fn targets(
        &self,
        data: &Transitions<ByAction>,
        discount: f64,
        out: &mut [f64],
    ) -> Result<(), FqiError> {
        let (rewards, terminal) = (data.rewards(), data.terminal());
        let open: Vec<usize> = (0..data.len()).filter(|&l| !terminal[l]).collect();
        // max_u Q̂(s′, u) as ActionValues::max_value takes it: from −∞ in action order, NaN wins.
        let mut best = vec![f64::NEG_INFINITY; open.len()];
        let mut values = vec![0.0; open.len()];
        for (u, forest) in self.forests.iter().enumerate() {
            match forest {
                Some(f) => self.next_values(data, &open, u, f, &mut values)?,
                None => values.fill(0.0),
            }
            for (b, &v) in best.iter_mut().zip(&values) {
                if !b.is_nan() && (v.is_nan() || v > *b) {
                    *b = v;
                }
            }
        }
        for (l, o) in out.iter_mut().enumerate().take(data.len()) {
            *o = rewards[l];
        }
        for (&l, b) in open.iter().zip(best) {
            out[l] = rewards[l] + discount * b;
        }
        Ok(())
    }

    fn values(&self, data: &Transitions<ByAction>, out: &mut [f64]) -> Result<(), FqiError> {
        let by = data.encoding();
        for (u, forest) in self.forests.iter().enumerate() {
            let rows = &by.rows[u];
            match forest {
                // The leaves that hold the training samples: the same bits as a lookup.
                Some(f) if f.n_samples() == rows.len() => {
                    for (&l, &v) in rows.iter().zip(f.training_predictions()) {
                        out[l] = v;
                    }
                }
                Some(_) => {
                    for &l in rows {
                        out[l] = self.value(data.state(l), u);
                    }
                }
                None => rows.iter().for_each(|&l| out[l] = 0.0),
            }
        }
        Ok(())
    }
}

/// The next states s′_l, l = `open[k]` for k in `lookup`, row-major.
fn lookup_states(data: &Transitions<ByAction>, open: &[usize], lookup: &[usize]) -> Vec<f64> {
    lookup
        .iter()
        .flat_map(|&k| data.next_state(open[k]).iter().copied())
        .collect()
}
