//! One tree: the flat node array, its growing (Geurts et al.'s algorithm) and its leaf lookup.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::Method;
use crate::cart::weighted_mean;
use crate::node::{Links, Node};
use crate::partition::{Kernels, destination, partition};
use crate::split::{W, best_candidate, keep, range};

/// A grown tree.
///
/// `order` is the permutation of the training samples that growing left behind (for a bagged
/// tree, of the samples drawn into its bootstrap replicate): leaf k holds the samples
/// `order[starts[k]..starts[k + 1]]` (the last leaf's run to the end), since leaves come in
/// preorder and each takes the next run. A leaf's value is the mean of its samples' targets
/// (weighted by `weights` for a bagged tree), summed in that order, so that [`Tree::refit`] on
/// the same targets gives the same bits as growing. A forest that forgets its samples empties
/// `starts`, `order`, `weights` and `out_of_bag`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tree {
    pub(crate) links: Links,
    pub(crate) nodes: Vec<Node>,
    /// The number of leaves.
    pub(crate) n_leaves: u32,
    /// Where every leaf's samples begin in `order`, by leaf number.
    pub(crate) starts: Vec<u32>,
    pub(crate) order: Vec<u32>,
    /// A bagged tree's weights, aligned with `order`: how many times each sample was drawn
    /// (empty for the other methods, whose samples all count once).
    pub(crate) weights: Vec<u32>,
    /// A bagged tree's samples never drawn, each with the node of the leaf it falls in (empty
    /// otherwise).
    pub(crate) out_of_bag: Vec<(u32, u32)>,
}

impl Tree {
    /// An empty tree over `dim` attributes with room for `n` training samples.
    pub(crate) fn with_capacity(n: usize, dim: usize) -> Self {
        Tree {
            order: Vec::with_capacity(n),
            ..Tree::without_order(n, dim)
        }
    }

    /// The same with no room for the sample order, for a grower that builds the order itself
    /// and moves it in.
    pub(crate) fn without_order(n: usize, dim: usize) -> Self {
        Tree {
            links: Links::new(dim),
            nodes: Vec::with_capacity(2 * n),
            n_leaves: 0,
            starts: Vec::with_capacity(n),
            order: Vec::new(),
            weights: Vec::new(),
            out_of_bag: Vec::new(),
        }
    }

    /// `old`'s memory made an empty tree over `dim` attributes with room for `n` training
    /// samples, for a tree grown in its place (its contents are dropped, its buffers kept).
    pub(crate) fn recycled(mut old: Tree, n: usize, dim: usize) -> Self {
        for v in [&mut old.starts, &mut old.order, &mut old.weights] {
            v.clear();
        }
        old.nodes.clear();
        old.out_of_bag.clear();
        old.nodes.reserve(2 * n);
        old.starts.reserve(n);
        old.order.reserve(n);
        Tree {
            links: Links::new(dim),
            n_leaves: 0,
            ..old
        }
    }

    /// Appends a leaf of value `value`, its samples beginning at position `start` of `order`.
    pub(crate) fn push_leaf(&mut self, value: f64, start: u32) {
        self.nodes.push(Node::leaf(value, self.n_leaves));
        self.n_leaves += 1;
        self.starts.push(start);
    }

    /// Appends an internal node that tests x[feature] ≤ threshold, its right child not yet
    /// known.
    pub(crate) fn push_internal(&mut self, threshold: f64, feature: usize) {
        self.nodes.push(self.links.internal(threshold, feature));
    }

    /// Makes node `right` the right child of internal node `node`.
    pub(crate) fn set_right(&mut self, node: u32, right: u32) {
        let links = self.links;
        links.set_right(&mut self.nodes[node as usize], right);
    }

    /// Gives back the room that growing reserved and did not use.
    pub(crate) fn shrink(&mut self) {
        self.nodes.shrink_to_fit();
        self.starts.shrink_to_fit();
    }

    /// The node of the leaf that `x` falls in, one node at a time (the plain lookup).
    pub(crate) fn leaf_of(&self, x: &[f64]) -> u32 {
        let mut at = 0u32;
        loop {
            let node = &self.nodes[at as usize];
            if node.is_leaf() {
                return at;
            }
            at = self.links.step(node, at, x);
        }
    }

    /// The tree's prediction at `x`.
    pub(crate) fn predict(&self, x: &[f64]) -> f64 {
        self.nodes[self.leaf_of(x) as usize].value()
    }

    /// The value of every leaf, by leaf number.
    pub(crate) fn leaf_values(&self) -> Vec<f64> {
        // One pass over the nodes that writes every node's threshold or value, an internal
        // node's to a spare last slot: without a branch, since which nodes are leaves is
        // unpredictable.
        let n = self.n_leaves as usize;
        let mut values = vec![0.0; n + 1];
        for node in &self.nodes {
            values[node.leaf_slot(n)] = node.value();
        }
        values.truncate(n);
        values
    }

    /// The positions in `order` of every leaf's samples, by leaf number.
    pub(crate) fn leaf_ranges(&self) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        leaf_ranges(&self.starts, self.order.len())
    }

    /// New leaf values from new targets, the structure kept: every leaf becomes the mean of the
    /// targets of its training samples, summed in the order growing summed them.
    pub(crate) fn refit(&mut self, targets: &[f64]) {
        let ranges = leaf_ranges(&self.starts, self.order.len());
        let values: Vec<f64> = ranges
            .map(|range| {
                if self.weights.is_empty() {
                    let samples = &self.order[range];
                    let mut sum = 0.0;
                    for &i in samples {
                        sum += targets[i as usize];
                    }
                    sum / samples.len() as f64
                } else {
                    let samples = self.order[range.clone()].iter().zip(&self.weights[range]);
                    weighted_mean(samples.map(|(&i, &w)| (w, targets[i as usize])))
                }
            })
            .collect();
        // Into the leaves' nodes in one pass, without a branch (as in `leaf_values`): an
        // internal node keeps its threshold.
        for node in &mut self.nodes {
            node.set_leaf_value(&values);
        }
    }
}

/// The runs of a sample order of `len` samples whose leaves begin at `starts`.
fn leaf_ranges(starts: &[u32], len: usize) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
    let ends = starts.iter().skip(1).map(|&s| s as usize);
    let ends = ends.chain(std::iter::once(len));
    starts.iter().zip(ends).map(|(&s, e)| s as usize..e)
}

/// The training samples by column, built once per forest and shared by its trees: attribute j
/// of sample i is `x[j * n + i]`, its output `y[i]`, and `index[i]` = i. The root of every tree
/// reads them; the nodes below read and write the [`Scratch`] sets.
#[derive(Debug)]
pub(crate) struct Samples {
    dim: usize,
    x: Vec<f64>,
    y: Vec<f64>,
    index: Vec<u32>,
}

impl Samples {
    /// `inputs` (n × `dim`, row-major) and `targets` (n) by column.
    pub(crate) fn new(inputs: &[f64], dim: usize, targets: &[f64]) -> Self {
        let n = targets.len();
        let mut x = vec![0.0; n * dim];
        for (i, row) in inputs.chunks_exact(dim).enumerate() {
            for (j, &v) in row.iter().enumerate() {
                x[j * n + i] = v;
            }
        }
        Self {
            dim,
            x,
            y: targets.to_vec(),
            index: (0..n as u32).collect(),
        }
    }
}

/// The buffer set of a tree's root: the shared [`Samples`].
const ROOT: u8 = 2;

/// Buffers reused from tree to tree (one set per worker thread), so that growing allocates
/// nothing per node.
///
/// The samples are stored by column, as in [`Samples`]: attribute j of the sample in row r is
/// `x[b][j * n + r]`, its output `y[b][r]`, its index `index[b][r]`. There are two sets
/// (b = 0, 1): a node's rows lie in one (or in the [`Samples`], for the root), its children's in
/// the other, at the same positions.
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
}

/// A node's buffers (columns, outputs, indices) to read, and its children's to write.
type SourceAndDestination<'a> = (
    &'a [f64],
    &'a mut [f64],
    &'a [f64],
    &'a mut [f64],
    &'a [u32],
    &'a mut [u32],
);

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
    /// Which buffer set holds the node's rows: 0 or 1 of the scratch sets, or [`ROOT`].
    buffer: u8,
    /// Whether `bounds` holds the node's attribute bounds (of two attributes), found by the
    /// parent's partition.
    has_bounds: bool,
    /// Minima of attributes 0 and 1, then maxima.
    bounds: [f64; 4],
}

/// The tree-growing settings that [`grow`] needs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GrowParams {
    pub(crate) method: Method,
    pub(crate) k: usize,
    pub(crate) n_min: usize,
    /// The vector kernels for nodes of two attributes ([`Kernels::detect`]; the tests also grow
    /// with the portable loops, for the same trees).
    pub(crate) kernels: Kernels,
}

/// Grows one tree on the `samples`, following Geurts, Ernst &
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
///
/// Nodes are processed in depth-first preorder, left child first, and every node that is split
/// draws from `rng` in that order, so a tree is a function of (inputs, targets, rng).
///
/// With `recycled`, the tree is grown in that tree's memory (the same tree), which is then
/// kept at the size it reached rather than shrunk, so that growing in it again allocates
/// nothing.
pub(crate) fn grow(
    p: GrowParams,
    samples: &Samples,
    rng: &mut ChaCha8Rng,
    scratch: &mut Scratch,
    recycled: Option<Tree>,
) -> Tree {
    let (n, dim) = (samples.y.len(), samples.dim);
    let Scratch {
        x,
        y,
        index,
        stack,
        bounds,
        attributes,
        candidates,
    } = scratch;
    // Every position a node reads was written by its parent's partition, so the buffers are
    // only sized, never cleared.
    for b in 0..2 {
        if x[b].len() < n * dim {
            x[b].resize(n * dim, 0.0);
        }
        if y[b].len() < n {
            y[b].resize(n, 0.0);
            index[b].resize(n, 0);
        }
    }
    bounds.clear();
    bounds.resize(2 * dim, 0.0);
    stack.clear();
    // Leaves come in depth-first preorder, left first, so their sample ranges come in order:
    // each leaf appends its own to `order`.
    let fresh = recycled.is_none();
    let mut tree = match recycled {
        Some(old) => Tree::recycled(old, n, dim),
        None => Tree::with_capacity(n, dim),
    };
    stack.push(Pending {
        start: 0,
        end: n as u32,
        parent: u32::MAX,
        is_right: false,
        buffer: ROOT,
        has_bounds: false,
        bounds: [0.0; 4],
    });
    let kernels = if dim == 2 {
        p.kernels
    } else {
        Kernels::Portable
    };
    let reads_outputs = p.method != Method::TotallyRandomized;
    while let Some(node) = stack.pop() {
        let at = tree.nodes.len() as u32;
        if node.is_right {
            tree.set_right(node.parent, at);
        }
        let (start, end) = (node.start as usize, node.end as usize);
        let size = end - start;
        let [x_a, x_b] = x;
        let [y_a, y_b] = y;
        let [i_a, i_b] = index;
        let (xs, xd, ys, yd, is, id): SourceAndDestination<'_> = match node.buffer {
            ROOT => (&samples.x, x_a, &samples.y, y_a, &samples.index, i_a),
            0 => (x_a, x_b, y_a, y_b, i_a, i_b),
            _ => (x_b, x_a, y_b, y_a, i_b, i_a),
        };
        let node_y = &ys[start..end];
        if dim == 2 && size <= SMALL {
            let mut rows = [Row::default(); SMALL];
            for (r, row) in rows[..size].iter_mut().enumerate() {
                *row = Row {
                    x: [xs[start + r], xs[n + start + r]],
                    y: node_y[r],
                    index: is[start + r],
                };
            }
            let mut spare = [Row::default(); SMALL];
            grow_small(
                p,
                reads_outputs,
                &mut rows[..size],
                &mut spare[..size],
                node.start,
                rng,
                &mut tree,
            );
            continue;
        }

        // The node's attribute ranges; the non-constant attributes.
        let split = size >= p.n_min;
        attributes.clear();
        if split {
            for j in 0..dim {
                let (lo, hi) = if node.has_bounds {
                    // Of equal values the parent's partition may have kept another than a pass
                    // in row order keeps, which matters only for the sign of a zero (a cut
                    // point can be the lower bound itself).
                    let (lo, hi) = (node.bounds[j], node.bounds[2 + j]);
                    if lo == 0.0 || hi == 0.0 {
                        range(kernels, &xs[j * n + start..j * n + end])
                    } else {
                        (lo, hi)
                    }
                } else {
                    range(kernels, &xs[j * n + start..j * n + end])
                };
                bounds[j] = lo;
                bounds[dim + j] = hi;
                if lo < hi {
                    attributes.push(j);
                }
            }
        }
        // Every output equal to the first is the same test as min = max (no output is NaN),
        // and stops at the first that differs.
        let constant_output = reads_outputs
            && split
            && !attributes.is_empty()
            && node_y.iter().all(|&v| v == node_y[0]);
        if attributes.is_empty() || constant_output {
            let mut sum = 0.0;
            for &v in node_y {
                sum += v;
            }
            tree.push_leaf(sum / size as f64, node.start);
            debug_assert_eq!(tree.order.len(), start);
            tree.order.extend_from_slice(&is[start..end]);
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
            best_candidate(
                kernels,
                candidates,
                |a| &xs[a * n + start..a * n + end],
                node_y,
            )
        };

        // Partition into the other buffers in one pass: the left side forward from `start`, the
        // right side backward from `end` (both in a fixed order, so the tree is a function of
        // its inputs).
        let (src, dst) = ((xs, ys, is), (xd, yd, id));
        let (left, child_bounds) = partition(kernels, n, dim, start, end, feature, cut, src, dst);
        debug_assert!(left > start && left < end);
        tree.push_internal(cut, feature);
        let buffer = u8::from(node.buffer == 0);
        stack.push(Pending {
            start: left as u32,
            end: node.end,
            parent: at,
            is_right: true,
            buffer,
            has_bounds: child_bounds.is_some(),
            bounds: child_bounds.map_or([0.0; 4], |b| b.1),
        });
        stack.push(Pending {
            start: node.start,
            end: left as u32,
            parent: at,
            is_right: false,
            buffer,
            has_bounds: child_bounds.is_some(),
            bounds: child_bounds.map_or([0.0; 4], |b| b.0),
        });
    }
    if fresh {
        tree.shrink();
    }
    tree
}

/// The largest node of two attributes whose subtree [`grow_small`] grows.
const SMALL: usize = 16;

/// One sample of a small node of two attributes.
#[derive(Debug, Clone, Copy, Default)]
struct Row {
    x: [f64; 2],
    y: f64,
    index: u32,
}

/// Grows the subtree of a node of at most [`SMALL`] samples of two attributes, `rows` in the
/// node's order, its first row at position `start` of the tree's sample order: the same
/// algorithm, draws, arithmetic (the same lanes in the score sums) and row order as [`grow`]'s
/// loop, on samples held on the stack, recursively in depth-first preorder. The children's rows
/// go to `spare` (as long as `rows`), and theirs back to `rows`.
fn grow_small(
    p: GrowParams,
    reads_outputs: bool,
    rows: &mut [Row],
    spare: &mut [Row],
    start: u32,
    rng: &mut ChaCha8Rng,
    tree: &mut Tree,
) {
    let at = tree.nodes.len() as u32;
    let size = rows.len();
    let mut attributes = [0usize; 2];
    let mut n_attributes = 0;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut leaf = size < p.n_min;
    if !leaf {
        for r in rows.iter() {
            for j in 0..2 {
                lo[j] = if r.x[j] < lo[j] { r.x[j] } else { lo[j] };
                hi[j] = if r.x[j] > hi[j] { r.x[j] } else { hi[j] };
            }
        }
        for j in 0..2 {
            if lo[j] < hi[j] {
                attributes[n_attributes] = j;
                n_attributes += 1;
            }
        }
        leaf = n_attributes == 0
            || (reads_outputs && {
                let first = rows[0].y;
                rows.iter().all(|r| r.y == first)
            });
    }
    if leaf {
        let mut sum = 0.0;
        for r in rows.iter() {
            sum += r.y;
        }
        tree.push_leaf(sum / size as f64, start);
        debug_assert_eq!(tree.order.len(), start as usize);
        tree.order.extend(rows.iter().map(|r| r.index));
        return;
    }
    let k = p.k.min(n_attributes);
    let mut candidates = [(0usize, 0.0f64); 2];
    for j in 0..k {
        let r = rng.random_range(j..n_attributes);
        attributes.swap(j, r);
        let a = attributes[j];
        let u: f64 = rng.random();
        let mut cut = lo[a] + u * (hi[a] - lo[a]);
        if cut >= hi[a] {
            cut = lo[a];
        }
        candidates[j] = (a, cut);
    }
    let (feature, cut) = if k == 1 {
        candidates[0]
    } else {
        // As `left_count_and_sum_2`: row r in lane r mod W, the lanes folded pairwise.
        let [(a, cut_a), (b, cut_b)] = candidates;
        let mut total = [0.0; W];
        let (mut sum_a, mut sum_b) = ([0.0; W], [0.0; W]);
        let (mut count_a, mut count_b) = (0usize, 0usize);
        let mut add = |l: usize, r: &Row| {
            total[l] += r.y;
            let (left_a, left_b) = (r.x[a] <= cut_a, r.x[b] <= cut_b);
            count_a += usize::from(left_a);
            count_b += usize::from(left_b);
            sum_a[l] += keep(left_a, r.y);
            sum_b[l] += keep(left_b, r.y);
        };
        // Whole groups of W rows with the lane known at compile time (the sums stay in
        // registers), then the last rows in lanes 0, 1, ...
        let groups = rows.chunks_exact(W);
        let rest = groups.remainder();
        for g in groups {
            for (l, r) in g.iter().enumerate() {
                add(l, r);
            }
        }
        for (l, r) in rest.iter().enumerate() {
            add(l, r);
        }
        let fold = |s: [f64; W]| (s[0] + s[1]) + (s[2] + s[3]);
        let total = fold(total);
        let score = |count: usize, sum_left: f64| {
            let (n_left, sum_right) = (count as f64, total - sum_left);
            sum_left * sum_left / n_left + sum_right * sum_right / (size as f64 - n_left)
        };
        let score_a = score(count_a, fold(sum_a));
        let score_b = score(count_b, fold(sum_b));
        // The first of equal scores wins, and a NaN score never does (as in `best_candidate`).
        if score_a > f64::NEG_INFINITY {
            if score_b > score_a {
                candidates[1]
            } else {
                candidates[0]
            }
        } else if score_b > f64::NEG_INFINITY {
            candidates[1]
        } else {
            candidates[0]
        }
    };
    // Branch-free, as the side is unpredictable: the left side forward, the right backward.
    let (mut left, mut right) = (0usize, size);
    for r in rows.iter() {
        spare[destination(r.x[feature] <= cut, &mut left, &mut right)] = *r;
    }
    tree.push_internal(cut, feature);
    let (rows_left, rows_right) = rows.split_at_mut(left);
    let (spare_left, spare_right) = spare.split_at_mut(left);
    // A child of one row is a leaf whatever the settings (its attributes are constant), made
    // here without the call.
    match spare_left {
        [one] => push_one(tree, one, start),
        _ => grow_small(p, reads_outputs, spare_left, rows_left, start, rng, tree),
    }
    tree.set_right(at, tree.nodes.len() as u32);
    let start = start + left as u32;
    match spare_right {
        [one] => push_one(tree, one, start),
        _ => grow_small(p, reads_outputs, spare_right, rows_right, start, rng, tree),
    }
}

/// The leaf of one row, at position `start` of the tree's sample order, as [`grow_small`]
/// makes it: its value summed from +0.0 (so that an output of −0.0 gives +0.0) and divided by
/// 1, which changes nothing.
#[inline(always)]
fn push_one(tree: &mut Tree, row: &Row, start: u32) {
    let mut sum = 0.0;
    sum += row.y;
    tree.push_leaf(sum, start);
    debug_assert_eq!(tree.order.len(), start as usize);
    tree.order.push(row.index);
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// Every kernel set the CPU runs grows the trees that the portable loops grow, node for node
    /// and bit for bit, on inputs with ties and signed zeros.
    #[test]
    fn every_kernel_grows_the_portable_trees() {
        let available = [
            Kernels::detect(),
            #[cfg(target_arch = "x86_64")]
            if crate::avx2::available() {
                Kernels::Avx2
            } else {
                Kernels::Portable
            },
        ];
        let mut data = ChaCha8Rng::seed_from_u64(11);
        for n in [1, 2, 17, 40, 333, 3000] {
            let value = |rng: &mut ChaCha8Rng| match rng.random_range(0..8) {
                0 => 0.0,
                1 => -0.0,
                2 => 0.25,
                _ => rng.random::<f64>() - 0.5,
            };
            let inputs: Vec<f64> = (0..2 * n).map(|_| value(&mut data)).collect();
            let targets: Vec<f64> = (0..n).map(|_| value(&mut data)).collect();
            let samples = Samples::new(&inputs, 2, &targets);
            for (method, k, n_min) in [
                (Method::ExtraTrees, 2, 2),
                (Method::ExtraTrees, 1, 2),
                (Method::ExtraTrees, 2, 5),
                (Method::TotallyRandomized, 1, 2),
            ] {
                let grow_with = |kernels| {
                    let p = GrowParams {
                        method,
                        k,
                        n_min,
                        kernels,
                    };
                    let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
                    grow(p, &samples, &mut rng, &mut Scratch::default(), None)
                };
                let portable = grow_with(Kernels::Portable);
                for &kernels in &available {
                    assert!(
                        grow_with(kernels) == portable,
                        "{kernels:?}, n {n}, {method:?}"
                    );
                }
            }
        }
    }
}
