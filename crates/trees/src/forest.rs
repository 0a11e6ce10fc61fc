//! The ensemble: fitting the trees in parallel, predicting, refitting with the structure frozen.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::Method;
use crate::cart::grow_bagged;
use crate::tree::{GrowParams, Samples, Scratch, Tree, grow};
use crate::{TreesError, ValidForestParams, lookup};

/// An ensemble of regression trees fitted on (inputs, targets); its prediction is the mean of
/// its trees' predictions.
///
/// Inputs are row-major `&[f64]`, `dim` values per sample. The forest keeps, per tree, the
/// permutation of the training samples that growing left behind and where each leaf's samples
/// begin in it (8 bytes per sample and tree at most), so that the leaf values can be recomputed
/// from new targets with the structure kept ([`refit`](Self::refit)) and the predictions at the
/// training inputs, summed at every fit and refit and kept (8 bytes per sample), come without a
/// lookup ([`training_predictions`](Self::training_predictions)). A forest that will not be
/// refitted can drop the sample order ([`forget_samples`](Self::forget_samples)).
#[derive(Debug, Clone, PartialEq)]
pub struct Forest {
    params: ValidForestParams,
    dim: usize,
    n_samples: usize,
    trees: Vec<Tree>,
    /// The predictions at the training inputs, computed at every fit and refit.
    training: Vec<f64>,
    /// Whether the trees forgot their samples ([`Forest::forget_samples`]).
    forgot: bool,
}

/// The leaf of every tree of a [`Forest`] at each of a set of inputs ([`Forest::leaves`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Leaves {
    n_trees: usize,
    /// By chunks of [`lookup::CHUNK`] rows, each tree after tree: the leaf node of tree t at row
    /// r of a chunk of `len` rows is `chunk[t * len + r]`, so that [`Forest::predict_at_leaves`]
    /// reads one tree's nodes at a time.
    leaves: Vec<u32>,
}

impl Leaves {
    /// The number of inputs.
    pub fn len(&self) -> usize {
        self.leaves.len().checked_div(self.n_trees).unwrap_or(0)
    }

    /// Whether there are no inputs.
    pub fn is_empty(&self) -> bool {
        self.leaves.is_empty()
    }
}

impl Forest {
    /// Fits `params.n_trees()` trees on `inputs` (n × `dim`, row-major) and `targets` (n).
    ///
    /// Tree t draws from ChaCha8 seeded with `seed` (`seed_from_u64`) on stream t, so each tree
    /// is a function of (seed, t, data) alone; the trees are grown in parallel on the current
    /// rayon pool and kept in index order, so the forest is bit-identical whatever the number of
    /// threads.
    ///
    /// # Errors
    /// [`TreesError::InvalidParameter`] if `dim` is 0 or `k` exceeds `dim` (for Extra-Trees);
    /// [`TreesError::ShapeMismatch`] if `inputs` does not hold `dim` values per target;
    /// [`TreesError::Empty`] without samples; [`TreesError::NonFinite`] for a NaN or infinite
    /// input or target; [`TreesError::TooManySamples`] beyond 2^(30 − ⌈log₂ dim⌉) samples (2²⁹
    /// for two attributes), the most whose nodes the trees' 32-bit links can index.
    pub fn fit(
        params: &ValidForestParams,
        inputs: &[f64],
        dim: usize,
        targets: &[f64],
        seed: u64,
    ) -> Result<Self, TreesError> {
        check_training(params, inputs, dim, targets)?;
        let trees = grow_trees(params, inputs, dim, targets, seed, Vec::new());
        let mut forest = Self {
            params: *params,
            dim,
            n_samples: targets.len(),
            trees,
            training: Vec::new(),
            forgot: false,
        };
        forest.training = forest.sum_training_predictions();
        Ok(forest)
    }

    /// [`fit`](Self::fit) in the place of this forest: it becomes the forest that `fit` returns
    /// for these arguments, bit for bit, grown in the memory of its trees (the method's and
    /// the sizes' whatever they were). Fitted Q iteration replaces its ensembles at every
    /// iteration; fitting them again in place keeps their memory in use, rather than handing
    /// it back to the system and taking it again, page by page, for the next ensembles.
    ///
    /// # Errors
    /// Those of [`fit`](Self::fit), and the forest is then left as it was.
    pub fn fit_again(
        &mut self,
        params: &ValidForestParams,
        inputs: &[f64],
        dim: usize,
        targets: &[f64],
        seed: u64,
    ) -> Result<(), TreesError> {
        check_training(params, inputs, dim, targets)?;
        let old = std::mem::take(&mut self.trees);
        self.trees = grow_trees(params, inputs, dim, targets, seed, old);
        (self.params, self.dim, self.n_samples) = (*params, dim, targets.len());
        self.forgot = false;
        self.training = self.sum_training_predictions();
        Ok(())
    }

    /// Recomputes every leaf value from `targets` with the structure of every tree kept: each
    /// leaf becomes the mean of the new targets of the training samples it holds.
    ///
    /// The result is bit-identical to what fitting on `targets` gives where fitting grows the
    /// same structure, which totally randomized trees do for any targets (their structure depends
    /// on the inputs and the seed only). With the structure frozen, the forest's prediction at
    /// any point is a fixed convex combination of the targets: an averager.
    ///
    /// # Errors
    /// [`TreesError::ShapeMismatch`] if `targets` does not hold one value per training sample;
    /// [`TreesError::NonFinite`] for a NaN or infinite target; [`TreesError::SamplesForgotten`]
    /// after [`forget_samples`](Self::forget_samples) (the forest is left unchanged).
    pub fn refit(&mut self, targets: &[f64]) -> Result<(), TreesError> {
        if self.forgot_samples() {
            return Err(TreesError::SamplesForgotten);
        }
        if targets.len() != self.n_samples {
            return Err(TreesError::ShapeMismatch {
                what: "number of targets",
                expected: self.n_samples,
                actual: targets.len(),
            });
        }
        check_finite("targets", targets)?;
        self.trees.par_iter_mut().for_each(|t| t.refit(targets));
        self.training = self.sum_training_predictions();
        Ok(())
    }

    /// The prediction at every row of `inputs` (row-major, [`dim`](Self::dim) values per row).
    ///
    /// The mean over the trees is summed in tree order for every row; rows are shared among the
    /// threads of the current rayon pool in chunks (as few as there are threads, of 16,384 to
    /// 65,536 rows), and the result does not depend on the number of threads. An input that is
    /// NaN in an attribute goes right at every test of it.
    ///
    /// # Errors
    /// [`TreesError::ShapeMismatch`] if `inputs.len()` is not a multiple of the dimension.
    pub fn predict(&self, inputs: &[f64]) -> Result<Vec<f64>, TreesError> {
        let mut out = vec![0.0; inputs.len() / self.dim.max(1)];
        self.predict_into(inputs, &mut out)?;
        Ok(out)
    }

    /// [`predict`](Self::predict) into a caller's buffer of one value per row.
    ///
    /// # Errors
    /// [`TreesError::ShapeMismatch`] if `inputs.len()` is not `out.len()` × the dimension.
    pub fn predict_into(&self, inputs: &[f64], out: &mut [f64]) -> Result<(), TreesError> {
        if inputs.len() != out.len() * self.dim {
            return Err(TreesError::ShapeMismatch {
                what: "number of input values",
                expected: out.len() * self.dim,
                actual: inputs.len(),
            });
        }
        let chunk = lookup::prediction_chunk(out.len(), rayon::current_num_threads());
        out.par_chunks_mut(chunk)
            .zip(inputs.par_chunks(chunk * self.dim))
            .for_each(|(out, inputs)| lookup::predict_chunk(&self.trees, self.dim, inputs, out));
        Ok(())
    }

    /// The leaf of every tree at every row of `inputs`, for predicting at those inputs again
    /// after [`refit`](Self::refit)s, which keep every leaf where it is
    /// ([`predict_at_leaves`](Self::predict_at_leaves)).
    ///
    /// # Errors
    /// [`TreesError::ShapeMismatch`] if `inputs.len()` is not a multiple of the dimension.
    pub fn leaves(&self, inputs: &[f64]) -> Result<Leaves, TreesError> {
        if !inputs.len().is_multiple_of(self.dim) {
            return Err(TreesError::ShapeMismatch {
                what: "number of input values",
                expected: inputs.len() / self.dim * self.dim,
                actual: inputs.len(),
            });
        }
        let (n, m, chunk) = (inputs.len() / self.dim, self.trees.len(), lookup::CHUNK);
        let mut leaves = vec![0; n * m];
        leaves
            .par_chunks_mut(chunk * m)
            .zip(inputs.par_chunks(chunk * self.dim))
            .for_each(|(leaves, inputs)| {
                lookup::leaves_chunk(&self.trees, self.dim, inputs, leaves.len() / m, leaves)
            });
        Ok(Leaves { n_trees: m, leaves })
    }

    /// The prediction at the inputs whose `leaves` this forest gave, from its current leaf
    /// values: the same bits as [`predict`](Self::predict) at those inputs while the structure
    /// is the one `leaves` was taken from (a [`refit`](Self::refit) keeps it; leaves of another
    /// forest give another forest's answer, or this error).
    ///
    /// # Errors
    /// [`TreesError::ShapeMismatch`] if `out` does not hold one value per row of `leaves`, or if
    /// `leaves` names other trees or nodes than the forest has (`out` is then partly written).
    pub fn predict_at_leaves(&self, leaves: &Leaves, out: &mut [f64]) -> Result<(), TreesError> {
        let m = self.trees.len();
        let mismatch = |expected, actual| TreesError::ShapeMismatch {
            what: "number of leaves",
            expected,
            actual,
        };
        if leaves.n_trees != m || leaves.leaves.len() != out.len() * m {
            return Err(mismatch(out.len() * m, leaves.leaves.len()));
        }
        // Each row's sum runs over the trees in tree order, as in the lookup.
        let blocks = leaves.leaves.chunks(lookup::CHUNK * m);
        for (out, block) in out.chunks_mut(lookup::CHUNK).zip(blocks) {
            out.fill(0.0);
            for (tree, block) in self.trees.iter().zip(block.chunks_exact(out.len())) {
                for (o, &leaf) in out.iter_mut().zip(block) {
                    match tree.nodes.get(leaf as usize) {
                        Some(node) if node.is_leaf() => *o += node.value(),
                        _ => return Err(mismatch(tree.nodes.len(), leaf as usize + 1)),
                    }
                }
            }
            for o in out {
                *o /= m as f64;
            }
        }
        Ok(())
    }

    /// The prediction at one input of [`dim`](Self::dim) values, one tree after another (the
    /// plain lookup, which [`predict`](Self::predict) matches bit for bit).
    ///
    /// # Errors
    /// [`TreesError::ShapeMismatch`] if `x` does not hold `dim` values.
    pub fn predict_one(&self, x: &[f64]) -> Result<f64, TreesError> {
        if x.len() != self.dim {
            return Err(TreesError::ShapeMismatch {
                what: "number of input values",
                expected: self.dim,
                actual: x.len(),
            });
        }
        let mut sum = 0.0;
        for tree in &self.trees {
            sum += tree.predict(x);
        }
        Ok(sum / self.trees.len() as f64)
    }

    /// The prediction at every training input, from the leaves that hold the training samples
    /// (no lookup): the same bits as [`predict`](Self::predict) on the training inputs, since a
    /// training sample was sent down by the same tests. (A bagged tree's samples out of its
    /// bootstrap replicate were sent down once, when it was grown.) They are summed once per
    /// fit or refit, and kept.
    pub fn training_predictions(&self) -> &[f64] {
        &self.training
    }

    /// [`training_predictions`](Self::training_predictions) from the leaves, each sample's sum
    /// over the trees in tree order.
    fn sum_training_predictions(&self) -> Vec<f64> {
        let mut sums = vec![0.0; self.n_samples];
        for tree in &self.trees {
            for (value, range) in tree.leaf_values().into_iter().zip(tree.leaf_ranges()) {
                for &i in &tree.order[range] {
                    sums[i as usize] += value;
                }
            }
            for &(i, leaf) in &tree.out_of_bag {
                sums[i as usize] += tree.nodes[leaf as usize].value();
            }
        }
        let m = self.trees.len() as f64;
        for s in &mut sums {
            *s /= m;
        }
        sums
    }

    /// Frees what only [`refit`](Self::refit) and
    /// [`training_predictions`](Self::training_predictions) need, each tree's sample order and
    /// leaf runs (and a bagged tree's weights and out-of-bag leaves); the training predictions
    /// stay. For a forest that will only be looked up, this takes its memory from about 32 to
    /// about 24 bytes per leaf and tree (fully grown trees have about one leaf per sample).
    /// Predictions keep their bits; `refit` is refused from then on.
    pub fn forget_samples(&mut self) {
        for tree in &mut self.trees {
            for v in [&mut tree.starts, &mut tree.order, &mut tree.weights] {
                *v = Vec::new();
            }
            tree.out_of_bag = Vec::new();
        }
        self.forgot = true;
    }

    /// Whether [`forget_samples`](Self::forget_samples) was called.
    pub fn forgot_samples(&self) -> bool {
        self.forgot
    }

    /// The parameters the forest was fitted with.
    pub fn params(&self) -> &ValidForestParams {
        &self.params
    }

    /// The input dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The number of training samples.
    pub fn n_samples(&self) -> usize {
        self.n_samples
    }

    /// The number of trees.
    pub fn n_trees(&self) -> usize {
        self.trees.len()
    }

    /// The number of nodes of each tree, in tree order.
    pub fn n_nodes(&self) -> Vec<usize> {
        self.trees.iter().map(|t| t.nodes.len()).collect()
    }

    /// The number of leaves of each tree, in tree order.
    pub fn n_leaves(&self) -> Vec<usize> {
        self.trees.iter().map(|t| t.n_leaves as usize).collect()
    }

    /// Whether two forests have the same trees node for node (tests and thresholds, leaf
    /// sample sets, bootstrap weights), whatever their leaf values. A forest that forgot its
    /// samples has the structure of no forest that did not.
    pub fn same_structure(&self, other: &Self) -> bool {
        self.dim == other.dim
            && self.n_samples == other.n_samples
            && self.trees.len() == other.trees.len()
            && self.trees.iter().zip(&other.trees).all(|(a, b)| {
                a.starts == b.starts
                    && a.order == b.order
                    && a.weights == b.weights
                    && a.out_of_bag == b.out_of_bag
                    && a.nodes.len() == b.nodes.len()
                    && a.nodes
                        .iter()
                        .zip(&b.nodes)
                        .all(|(x, y)| x.same_structure(y))
            })
    }
}

/// The trees of a forest of `params` on (inputs, targets), tree t from ChaCha8 seeded with `seed`
/// on stream t, grown in parallel and kept in index order; tree t grown in the memory of
/// `old[t]` where there is one (tree bagging builds its trees anew).
fn grow_trees(
    params: &ValidForestParams,
    inputs: &[f64],
    dim: usize,
    targets: &[f64],
    seed: u64,
    old: Vec<Tree>,
) -> Vec<Tree> {
    let grow_params = GrowParams {
        method: params.method(),
        k: params.k(),
        n_min: params.n_min(),
        kernels: crate::partition::Kernels::detect(),
    };
    let samples = match grow_params.method {
        Method::TreeBagging => None,
        _ => Some(Samples::new(inputs, dim, targets)),
    };
    let m = params.n_trees();
    let mut old: Vec<Option<Tree>> = old.into_iter().map(Some).collect();
    old.resize_with(m, || None);
    old.truncate(m);
    old.into_par_iter()
        .enumerate()
        .map_init(Scratch::default, |scratch, (t, recycled)| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(t as u64);
            match &samples {
                Some(samples) => grow(grow_params, samples, &mut rng, scratch, recycled),
                None => grow_bagged(grow_params.n_min, inputs, dim, targets, &mut rng),
            }
        })
        .collect()
}

fn check_training(
    params: &ValidForestParams,
    inputs: &[f64],
    dim: usize,
    targets: &[f64],
) -> Result<(), TreesError> {
    if dim == 0 {
        return Err(TreesError::InvalidParameter {
            field: "dim",
            expected: "at least 1".to_owned(),
            value: "0".to_owned(),
        });
    }
    if params.k() > dim {
        return Err(TreesError::InvalidParameter {
            field: "k",
            expected: format!("in [1, {dim}] (the input dimension)"),
            value: params.k().to_string(),
        });
    }
    if targets.is_empty() {
        return Err(TreesError::Empty);
    }
    let max = crate::node::max_samples(dim);
    if targets.len() > max {
        return Err(TreesError::TooManySamples {
            max,
            actual: targets.len(),
        });
    }
    if inputs.len() != targets.len() * dim {
        return Err(TreesError::ShapeMismatch {
            what: "number of input values",
            expected: targets.len() * dim,
            actual: inputs.len(),
        });
    }
    check_finite("inputs", inputs)?;
    check_finite("targets", targets)
}

fn check_finite(what: &'static str, values: &[f64]) -> Result<(), TreesError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(TreesError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}
