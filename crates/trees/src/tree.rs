//! One tree: the flat node array, its growing (Geurts et al.'s algorithm) and its leaf lookup.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::Method;

/// One node of a tree, 16 bytes.
///
/// An internal node sends an input x to its left child (the next node in the array, since nodes
/// are stored in depth-first preorder) if x[feature] ≤ threshold, and to node `right` otherwise.
/// A leaf has threshold NaN and `right` equal to its own index, so that the same step leaves it
/// where it is: x ≤ NaN is false for every x. The lookup is then one branch-free step repeated,
/// and many lookups can advance side by side.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node {
    pub(crate) threshold: f64,
    pub(crate) feature: u32,
    pub(crate) right: u32,
}

/// Nodes are equal when their thresholds have the same bits (every leaf's NaN included).
impl PartialEq for Node {
    fn eq(&self, other: &Self) -> bool {
        self.threshold.to_bits() == other.threshold.to_bits()
            && self.feature == other.feature
            && self.right == other.right
    }
}

impl Node {
    pub(crate) fn is_leaf(&self) -> bool {
        self.threshold.is_nan()
    }

    /// One step of the lookup from node `at`.
    #[inline(always)]
    pub(crate) fn step(&self, at: u32, x: &[f64]) -> u32 {
        if x[self.feature as usize] <= self.threshold {
            at + 1
        } else {
            self.right
        }
    }
}

/// A leaf: its node and the range of the tree's sample order that holds its training samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Leaf {
    pub(crate) node: u32,
    pub(crate) start: u32,
    pub(crate) end: u32,
}

/// A grown tree.
///
/// `order` is the permutation of the training samples that growing left behind: the samples of
/// every leaf are `order[start..end]`. A leaf's value is the mean of its samples' targets, summed
/// in that order, so that [`Tree::refit`] on the same targets gives the same bits as growing.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tree {
    pub(crate) nodes: Vec<Node>,
    /// The value of every node (0 for internal nodes), indexed like `nodes`.
    pub(crate) values: Vec<f64>,
    pub(crate) leaves: Vec<Leaf>,
    pub(crate) order: Vec<u32>,
}

impl Tree {
    /// The leaf that `x` falls in, one node at a time (the plain lookup).
    pub(crate) fn leaf_of(&self, x: &[f64]) -> u32 {
        let mut at = 0u32;
        loop {
            let node = &self.nodes[at as usize];
            if node.is_leaf() {
                return at;
            }
            at = node.step(at, x);
        }
    }

    /// The tree's prediction at `x`.
    pub(crate) fn predict(&self, x: &[f64]) -> f64 {
        self.values[self.leaf_of(x) as usize]
    }

    /// New leaf values from new targets, the structure kept: every leaf becomes the mean of the
    /// targets of its training samples, summed in the order growing summed them.
    pub(crate) fn refit(&mut self, targets: &[f64]) {
        for leaf in &self.leaves {
            let samples = &self.order[leaf.start as usize..leaf.end as usize];
            let mut sum = 0.0;
            for &i in samples {
                sum += targets[i as usize];
            }
            self.values[leaf.node as usize] = sum / samples.len() as f64;
        }
    }
}

/// Buffers reused from tree to tree (one set per worker thread), so that growing allocates
/// nothing per node.
///
/// The samples are stored by column: attribute j of the sample in row r is `x[b][j * n + r]`,
/// its output `y[b][r]`, its index `index[b][r]`. There are two sets (b = 0, 1): a node's rows
/// lie in one, its children's in the other, at the same positions.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    x: [Vec<f64>; 2],
    y: [Vec<f64>; 2],
    index: [Vec<u32>; 2],
    stack: Vec<Pending>,
    /// The current node's attribute bounds: d minima, then d maxima.
    bounds: Vec<f64>,
    /// The non-constant attributes of the current node.
    attributes: Vec<usize>,
    /// The current node's candidate splits (attribute, cut point).
    candidates: Vec<(usize, f64)>,
    /// Where each row of the current node goes.
    positions: Vec<u32>,
}

/// A node still to be processed.
#[derive(Debug, Clone, Copy)]
struct Pending {
    start: u32,
    end: u32,
    /// The parent's node index (u32::MAX for the root).
    parent: u32,
    /// Whether this is its parent's right child (the left child needs no link: it is the next
    /// node).
    is_right: bool,
    /// Which of the two buffer sets holds the node's rows.
    buffer: u8,
}

/// The tree-growing settings that [`grow`] needs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GrowParams {
    pub(crate) method: Method,
    pub(crate) k: usize,
    pub(crate) n_min: usize,
}

/// Grows one tree on `inputs` (n × `dim`, row-major) and `targets` (n), following Geurts, Ernst &
/// Wehenkel's (2006) "Build an extra tree ensemble", Table 1, with a branch for totally
/// randomized trees.
///
/// A node of S samples is a leaf if |S| < n_min, if every attribute is constant in S, or (not
/// for totally randomized trees) if the output is constant in S; its value is the mean output.
/// Otherwise K′ = min(K, number of non-constant attributes) attributes are drawn without
/// replacement among the non-constant ones (a partial Fisher–Yates shuffle of them in index
/// order), each gets a cut point a_c = lo + u (hi − lo) with u uniform in [0, 1) (and a_c = lo if
/// rounding gives hi), so both sides are non-empty with the test x ≤ a_c; with K′ > 1 the
/// candidate of the largest variance reduction is kept (the first of equal ones).
pub(crate) fn grow(
    p: GrowParams,
    inputs: &[f64],
    dim: usize,
    targets: &[f64],
    rng: &mut ChaCha8Rng,
    scratch: &mut Scratch,
) -> Tree {
    let n = targets.len();
    let Scratch {
        x,
        y,
        index,
        stack,
        bounds,
        attributes,
        candidates,
        positions,
    } = scratch;
    for b in 0..2 {
        x[b].clear();
        x[b].resize(n * dim, 0.0);
        y[b].clear();
        y[b].resize(n, 0.0);
        index[b].clear();
        index[b].resize(n, 0);
    }
    for (i, row) in inputs.chunks_exact(dim).enumerate() {
        for (j, &v) in row.iter().enumerate() {
            x[0][j * n + i] = v;
        }
        index[0][i] = i as u32;
    }
    y[0].copy_from_slice(targets);
    bounds.clear();
    bounds.resize(2 * dim, 0.0);
    stack.clear();
    let mut tree = Tree {
        nodes: Vec::with_capacity(2 * n),
        values: Vec::with_capacity(2 * n),
        leaves: Vec::with_capacity(n),
        order: vec![0; n],
    };
    stack.push(Pending {
        start: 0,
        end: n as u32,
        parent: u32::MAX,
        is_right: false,
        buffer: 0,
    });
    while let Some(node) = stack.pop() {
        let at = tree.nodes.len() as u32;
        if node.is_right {
            tree.nodes[node.parent as usize].right = at;
        }
        let (start, end) = (node.start as usize, node.end as usize);
        let size = end - start;
        let [x_a, x_b] = x;
        let [y_a, y_b] = y;
        let [i_a, i_b] = index;
        let (xs, xd): (&[f64], &mut [f64]) = if node.buffer == 0 {
            (x_a, x_b)
        } else {
            (x_b, x_a)
        };
        let (ys, yd): (&[f64], &mut [f64]) = if node.buffer == 0 {
            (y_a, y_b)
        } else {
            (y_b, y_a)
        };
        let (is, id): (&[u32], &mut [u32]) = if node.buffer == 0 {
            (i_a, i_b)
        } else {
            (i_b, i_a)
        };
        let column = |j: usize| &xs[j * n + start..j * n + end];
        let node_y = &ys[start..end];

        // The node's attribute ranges; the non-constant attributes.
        let split = size >= p.n_min;
        attributes.clear();
        if split {
            for j in 0..dim {
                let (lo, hi) = range(column(j));
                bounds[j] = lo;
                bounds[dim + j] = hi;
                if lo < hi {
                    attributes.push(j);
                }
            }
        }
        let constant_output = p.method != Method::TotallyRandomized && split && {
            let (lo, hi) = range(node_y);
            lo == hi
        };
        if !split || attributes.is_empty() || constant_output {
            let mut sum = 0.0;
            for &v in node_y {
                sum += v;
            }
            tree.nodes.push(Node {
                threshold: f64::NAN,
                feature: 0,
                right: at,
            });
            tree.values.push(sum / size as f64);
            tree.leaves.push(Leaf {
                node: at,
                start: node.start,
                end: node.end,
            });
            tree.order[start..end].copy_from_slice(&is[start..end]);
            continue;
        }

        // K′ candidate splits.
        let k = p.k.min(attributes.len());
        candidates.clear();
        for j in 0..k {
            let r = rng.random_range(j..attributes.len());
            attributes.swap(j, r);
            let a = attributes[j];
            let (lo, hi) = (bounds[a], bounds[dim + a]);
            let u: f64 = rng.random();
            let mut cut = lo + u * (hi - lo);
            if cut >= hi {
                cut = lo;
            }
            candidates.push((a, cut));
        }
        let (feature, cut) = if k == 1 {
            candidates[0]
        } else {
            let sum = lane_sum(node_y);
            let mut best = candidates[0];
            let mut best_score = f64::NEG_INFINITY;
            for &(a, cut) in candidates.iter() {
                let (n_left, sum_left) = left_count_and_sum(column(a), node_y, cut);
                let sum_right = sum - sum_left;
                let score =
                    sum_left * sum_left / n_left + sum_right * sum_right / (size as f64 - n_left);
                if score > best_score {
                    best_score = score;
                    best = (a, cut);
                }
            }
            best
        };

        // Partition into the other buffers: the left side forward from `start`, the right side
        // backward from `end` (both in a fixed order, so the tree is a function of its inputs).
        // The destinations are computed once, then every column is moved.
        let split_column = column(feature);
        let mut left = start;
        let mut right = end;
        positions.clear();
        for &v in split_column {
            let goes_left = v <= cut;
            // `black_box` keeps the compiler from turning the mask back into a branch, which
            // would be mispredicted for about every other row.
            let mask = std::hint::black_box(0usize.wrapping_sub(usize::from(goes_left)));
            positions.push(((left & mask) | ((right - 1) & !mask)) as u32);
            left += usize::from(goes_left);
            right -= usize::from(!goes_left);
        }
        for j in 0..dim {
            let src = &xs[j * n + start..j * n + end];
            let dst = &mut xd[j * n..(j + 1) * n];
            for (&to, &v) in positions.iter().zip(src) {
                dst[to as usize] = v;
            }
        }
        for (&to, &v) in positions.iter().zip(node_y) {
            yd[to as usize] = v;
        }
        for (&to, &i) in positions.iter().zip(&is[start..end]) {
            id[to as usize] = i;
        }
        debug_assert!(left == right && left > start && left < end);
        tree.nodes.push(Node {
            threshold: cut,
            feature: feature as u32,
            right: 0,
        });
        tree.values.push(0.0);
        let buffer = 1 - node.buffer;
        stack.push(Pending {
            start: left as u32,
            end: node.end,
            parent: at,
            is_right: true,
            buffer,
        });
        stack.push(Pending {
            start: node.start,
            end: left as u32,
            parent: at,
            is_right: false,
            buffer,
        });
    }
    tree
}

/// Lanes of the vectorised passes.
const W: usize = 4;

/// The smallest and largest value (in W lanes, a form the compiler vectorises).
fn range(v: &[f64]) -> (f64, f64) {
    let mut lo = [f64::INFINITY; W];
    let mut hi = [f64::NEG_INFINITY; W];
    let chunks = v.chunks_exact(W);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..W {
            lo[l] = if c[l] < lo[l] { c[l] } else { lo[l] };
            hi[l] = if c[l] > hi[l] { c[l] } else { hi[l] };
        }
    }
    for (l, &v) in rest.iter().enumerate() {
        lo[l] = if v < lo[l] { v } else { lo[l] };
        hi[l] = if v > hi[l] { v } else { hi[l] };
    }
    let lo = lo.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let hi = hi.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    (lo, hi)
}

/// The sum of `v` in W lanes (for scores only: leaf values are summed in row order).
fn lane_sum(v: &[f64]) -> f64 {
    let mut s = [0.0; W];
    let chunks = v.chunks_exact(W);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..W {
            s[l] += c[l];
        }
    }
    for (l, &v) in rest.iter().enumerate() {
        s[l] += v;
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// The number of values of `column` at most `cut`, and the sum of their outputs `y`.
///
/// Candidates are compared by (Σ_l y)²/|S_l| + (Σ_r y)²/|S_r|, which orders them as Geurts et
/// al.'s relative variance reduction (var(S) − |S_l|/|S| var(S_l) − |S_r|/|S| var(S_r)) / var(S)
/// does: within one node var(S) and |S| are fixed, |S| var(S) = Σy² − (Σy)²/|S|, and
/// |S_l| var(S_l) + |S_r| var(S_r) = Σy² − (Σ_l y)²/|S_l| − (Σ_r y)²/|S_r|.
fn left_count_and_sum(column: &[f64], y: &[f64], cut: f64) -> (f64, f64) {
    let mut count = [0.0; W];
    let mut sum = [0.0; W];
    let xc = column.chunks_exact(W);
    let yc = y.chunks_exact(W);
    let (xr, yr) = (xc.remainder(), yc.remainder());
    // Branch-free: a mask keeps y or makes it +0.0 (the sides are unpredictable).
    let step = |count: &mut f64, sum: &mut f64, x: f64, y: f64| {
        let mask = 0u64.wrapping_sub(u64::from(x <= cut));
        *count += f64::from_bits(1f64.to_bits() & mask);
        *sum += f64::from_bits(y.to_bits() & mask);
    };
    for (xc, yc) in xc.zip(yc) {
        for l in 0..W {
            step(&mut count[l], &mut sum[l], xc[l], yc[l]);
        }
    }
    for l in 0..xr.len() {
        step(&mut count[l], &mut sum[l], xr[l], yr[l]);
    }
    (
        (count[0] + count[1]) + (count[2] + count[3]),
        (sum[0] + sum[1]) + (sum[2] + sum[3]),
    )
}
