//! Ensemble parameters: unchecked (serde, public fields) and validated.

use serde::{Deserialize, Serialize};

use crate::TreesError;

/// How the trees of an ensemble are grown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Extremely randomized trees (Geurts, Ernst & Wehenkel 2006): at each node, `k` attributes
    /// are drawn without replacement among those not constant in the node, each gets one cut
    /// point drawn uniformly in the node's range of it, and the candidate with the largest
    /// variance reduction is kept. A node whose outputs are all equal is a leaf. No bootstrap.
    ExtraTrees,
    /// Totally randomized trees (Ernst, Geurts & Wehenkel 2005, §4.3): one attribute drawn among
    /// the non-constant ones and one uniform cut point, the outputs never looked at, not even to
    /// stop at a constant output. The structure of a tree depends on the inputs and the seed only,
    /// so that with the structure frozen ([`Forest::refit`](crate::Forest::refit)) the ensemble is
    /// a fixed averager of the targets. `k` is ignored (it is 1).
    TotallyRandomized,
    /// Tree bagging (Breiman 1996; Ernst, Geurts & Wehenkel 2005, §4.2): each tree is a CART tree
    /// grown on its own bootstrap replicate of the training set (n draws with replacement), split
    /// at every node by the best cut over all attributes and all thresholds (halfway between
    /// consecutive distinct values) by variance reduction. A node whose outputs are all equal is a
    /// leaf. `k` is ignored (every attribute is tried).
    TreeBagging,
}

impl Method {
    /// The method's name as serialized (`extra-trees`, `totally-randomized`, `tree-bagging`).
    pub fn name(self) -> &'static str {
        match self {
            Self::ExtraTrees => "extra-trees",
            Self::TotallyRandomized => "totally-randomized",
            Self::TreeBagging => "tree-bagging",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// Unchecked parameters of a tree ensemble. Turn them into [`ValidForestParams`] with
/// [`check`](Self::check); only validated parameters fit a [`Forest`](crate::Forest).
///
/// The presets hold Ernst, Geurts & Wehenkel's (2005) settings for the car on the hill.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForestParams {
    /// How the trees are grown.
    pub method: Method,
    /// The number of trees M, at least 1; 50 in Ernst et al.
    pub n_trees: u32,
    /// The number K of attributes tried at each split, at least 1 and at most the input
    /// dimension (checked at fit); Ernst et al. take all inputs (2 for the car on the hill).
    /// Ignored by [`Method::TotallyRandomized`] (K = 1) and [`Method::TreeBagging`] (all).
    pub k: u32,
    /// The minimum number of samples n_min of a node that is split, at least 2: a node with
    /// fewer samples is a leaf. 2 in Ernst et al. (trees fully grown).
    pub n_min: u32,
}

impl ForestParams {
    /// Ernst et al.'s Extra-Trees for an input of dimension `dim`: M = 50, K = `dim` (all
    /// inputs), n_min = 2.
    pub fn extra_trees(dim: u32) -> Self {
        Self {
            method: Method::ExtraTrees,
            n_trees: 50,
            k: dim,
            n_min: 2,
        }
    }

    /// Ernst et al.'s totally randomized trees: M = 50, K = 1, n_min = 2.
    pub fn totally_randomized() -> Self {
        Self {
            method: Method::TotallyRandomized,
            n_trees: 50,
            k: 1,
            n_min: 2,
        }
    }

    /// Ernst et al.'s tree bagging: M = 50 CART trees on bootstrap replicates, n_min = 2 (fully
    /// grown); `k` (ignored) is 1.
    pub fn tree_bagging() -> Self {
        Self {
            method: Method::TreeBagging,
            n_trees: 50,
            k: 1,
            n_min: 2,
        }
    }

    /// Validates every field that can be checked without data (`k` against the input dimension
    /// is checked at fit).
    ///
    /// # Errors
    /// [`TreesError::InvalidParameter`] naming the first field out of range: `n_trees` = 0,
    /// `k` = 0, or `n_min` < 2.
    pub fn check(&self) -> Result<ValidForestParams, TreesError> {
        let invalid = |field, expected: &str, value: u32| TreesError::InvalidParameter {
            field,
            expected: expected.to_owned(),
            value: value.to_string(),
        };
        if self.n_trees == 0 {
            return Err(invalid("n_trees", "at least 1", self.n_trees));
        }
        if self.k == 0 {
            return Err(invalid("k", "at least 1", self.k));
        }
        if self.n_min < 2 {
            return Err(invalid("n_min", "at least 2", self.n_min));
        }
        Ok(ValidForestParams(*self))
    }
}

/// Validated ensemble parameters: the only way to fit a [`Forest`](crate::Forest).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ValidForestParams(ForestParams);

impl ValidForestParams {
    /// The parameters as they were checked.
    pub fn params(&self) -> &ForestParams {
        &self.0
    }

    /// How the trees are grown.
    pub fn method(&self) -> Method {
        self.0.method
    }

    /// The number of trees, at least 1.
    pub fn n_trees(&self) -> usize {
        self.0.n_trees as usize
    }

    /// The number of attributes drawn at each split: `k` for Extra-Trees, 1 for totally
    /// randomized trees, and 0 for tree bagging, which draws none and tries every attribute.
    pub fn k(&self) -> usize {
        match self.0.method {
            Method::ExtraTrees => self.0.k as usize,
            Method::TotallyRandomized => 1,
            Method::TreeBagging => 0,
        }
    }

    /// The minimum size of a node that is split, at least 2.
    pub fn n_min(&self) -> usize {
        self.0.n_min as usize
    }
}
