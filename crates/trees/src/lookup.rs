//! The fast batched lookup: a batch of inputs goes down each tree together, partitioned at every
//! node the way growing partitions the training samples.
//!
//! A lookup one input at a time is a chain of dependent loads (a node, then the child it names),
//! with a test, a select and a bounds check at every level. Here the inputs of a chunk are
//! copied by column, and each tree is walked depth first once for the whole chunk: at a node, the
//! indices of the inputs that reached it are moved to the other of two buffers, those that go
//! left forward from the start and the others backward from the end (branch-free: each index is
//! written at both ends and only one end moves on), so every node is read once per chunk and
//! every step is a few independent loads. An input that reaches a leaf adds the leaf's value to
//! its sum; a node reached by few inputs sends them on one at a time, with the plain step. Each
//! row's sum runs over the trees in tree order, exactly as the plain lookup's
//! ([`Forest::predict_one`](crate::Forest::predict_one)) does, so the bits are the same.

use crate::tree::Tree;

/// Rows per chunk of stored leaves ([`Forest::leaves`](crate::Forest::leaves)), and the fewest
/// per chunk of a prediction ([`prediction_chunk`]).
pub(crate) const CHUNK: usize = 16384;

/// The rows of each chunk of a prediction of `rows` rows on `threads` threads: the rows shared
/// evenly among the threads, at least [`CHUNK`] per chunk and at most 4 [`CHUNK`]. Every chunk
/// walks every tree once, so fewer chunks walk the nodes fewer times; the bounds keep the work
/// items worth a thread and a chunk's copy of its inputs in the caches' reach. Every row is
/// summed on its own, so the chunks never change the result.
pub(crate) fn prediction_chunk(rows: usize, threads: usize) -> usize {
    rows.div_ceil(threads.max(1)).clamp(CHUNK, 4 * CHUNK)
}

/// A node reached by at most this many inputs sends them down one at a time.
const FEW: usize = 8;

/// A node still to be visited, with the inputs that reached it.
#[derive(Debug, Clone, Copy)]
struct Visit {
    node: u32,
    start: u32,
    end: u32,
    /// Which of the two index buffers holds the inputs (positions `start..end`).
    buffer: u8,
}

/// The forest's prediction at every row of `inputs` (`out.len()` rows of `dim` values).
pub(crate) fn predict_chunk(trees: &[Tree], dim: usize, inputs: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    walk_chunk(trees, dim, inputs, out.len(), |_, i, _, value| {
        out[i as usize] += value;
    });
    let m = trees.len() as f64;
    for o in out {
        *o /= m;
    }
}

/// The leaf node of every tree at every row of `inputs` (`n` rows of `dim` values), `leaves[t *
/// n + i]` for row i and tree t.
pub(crate) fn leaves_chunk(
    trees: &[Tree],
    dim: usize,
    inputs: &[f64],
    n: usize,
    leaves: &mut [u32],
) {
    walk_chunk(trees, dim, inputs, n, |t, i, node, _| {
        leaves[t * n + i as usize] = node
    });
}

/// Sends the `n` rows of `inputs` down every tree, tree after tree, and calls
/// `leaf(t, i, node, value)` for the leaf `node` of tree t that row i reaches, and its value.
fn walk_chunk(
    trees: &[Tree],
    dim: usize,
    inputs: &[f64],
    n: usize,
    mut leaf: impl FnMut(usize, u32, u32, f64),
) {
    // Position r holds row order[r], attribute j of it at `x[j * n + r]`: the rows in Morton
    // order of their attributes, so that the inputs that reach a node, which lie in its box,
    // lie near one another in `x` too.
    let order = morton_order(inputs, dim, n);
    let mut x = vec![0.0; n * dim];
    for (r, &i) in order.iter().enumerate() {
        let row = &inputs[i as usize * dim..(i as usize + 1) * dim];
        for (j, &v) in row.iter().enumerate() {
            x[j * n + r] = v;
        }
    }
    let mut leaf =
        |t: usize, r: u32, node: u32, value: f64| leaf(t, order[r as usize], node, value);
    let mut index = [(0..n as u32).collect::<Vec<u32>>(), vec![0; n]];
    let mut stack = Vec::new();
    for (t, tree) in trees.iter().enumerate() {
        let (nodes, links) = (&tree.nodes, tree.links);
        // Every tree starts from the rows in order in buffer 0; the root's children are in 1.
        for (r, i) in index[0].iter_mut().enumerate() {
            *i = r as u32;
        }
        stack.push(Visit {
            node: 0,
            start: 0,
            end: n as u32,
            buffer: 0,
        });
        while let Some(visit) = stack.pop() {
            let (start, end) = (visit.start as usize, visit.end as usize);
            let [i_a, i_b] = &mut index;
            let (is, id): (&[u32], &mut [u32]) = if visit.buffer == 0 {
                (i_a, i_b)
            } else {
                (i_b, i_a)
            };
            let is = &is[start..end];
            let node = nodes[visit.node as usize];
            if node.is_leaf() {
                for &i in is {
                    leaf(t, i, visit.node, node.value());
                }
                continue;
            }
            if is.len() <= FEW {
                for &i in is {
                    let mut at = visit.node;
                    loop {
                        let node = &nodes[at as usize];
                        if node.is_leaf() {
                            leaf(t, i, at, node.value());
                            break;
                        }
                        let v = x[links.feature(node) * n + i as usize];
                        at = if v <= node.threshold() {
                            at + 1
                        } else {
                            links.right(node)
                        };
                    }
                }
                continue;
            }
            let feature = links.feature(&node);
            let column = &x[feature * n..(feature + 1) * n];
            let threshold = node.threshold();
            let id = &mut id[start..end];
            let (mut left, mut right) = (0usize, is.len());
            // Each index is written at both ends and only one end moves on: a write at the end
            // that stays is overwritten by the next index to go there, or is the same index.
            for &i in is {
                let goes_left = column[i as usize] <= threshold;
                id[left] = i;
                id[right - 1] = i;
                left += usize::from(goes_left);
                right -= usize::from(!goes_left);
            }
            let middle = (start + left) as u32;
            let buffer = 1 - visit.buffer;
            if middle < visit.end {
                stack.push(Visit {
                    node: links.right(&node),
                    start: middle,
                    end: visit.end,
                    buffer,
                });
            }
            if middle > visit.start {
                stack.push(Visit {
                    node: visit.node + 1,
                    start: visit.start,
                    end: middle,
                    buffer,
                });
            }
        }
    }
}

/// The rows of `inputs` (`n` rows of `dim` values) in Morton order: each attribute scaled to
/// integers over its range among the rows, their bits interleaved, the rows sorted by the code
/// (ties in any order, and NaN as the smallest value: the order never changes a row's result).
fn morton_order(inputs: &[f64], dim: usize, n: usize) -> Vec<u32> {
    let bits = (64 / dim.max(1)).min(20) as u32;
    let mut lo = vec![f64::INFINITY; dim];
    let mut hi = vec![f64::NEG_INFINITY; dim];
    for row in inputs.chunks_exact(dim) {
        for j in 0..dim {
            lo[j] = lo[j].min(row[j]);
            hi[j] = hi[j].max(row[j]);
        }
    }
    let top = f64::from((1u32 << bits) - 1);
    let scale: Vec<f64> = (0..dim)
        .map(|j| {
            if hi[j] > lo[j] {
                top / (hi[j] - lo[j])
            } else {
                0.0
            }
        })
        .collect();
    let mut keyed: Vec<(u64, u32)> = inputs
        .chunks_exact(dim)
        .take(n)
        .enumerate()
        .map(|(i, row)| {
            let mut code = 0u64;
            for b in (0..bits).rev() {
                for j in 0..dim {
                    // `as` saturates, and sends NaN to 0.
                    let q = ((row[j] - lo[j]) * scale[j]) as u32;
                    code = (code << 1) | u64::from((q >> b) & 1);
                }
            }
            (code, i as u32)
        })
        .collect();
    keyed.sort_unstable_by_key(|&(code, _)| code);
    keyed.into_iter().map(|(_, i)| i).collect()
}
