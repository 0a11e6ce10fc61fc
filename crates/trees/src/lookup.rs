//! The fast batched lookup: a batch of inputs goes down each tree together, partitioned at every
//! node the way growing partitions the training samples.
//!
//! A lookup one input at a time is a chain of dependent loads (a node, then the child it names),
//! and each step costs a test, a select and a bounds check whatever the cache does. Here the
//! inputs of a chunk are copied by column, and each tree is walked depth first once for the whole
//! chunk: at a node, the inputs that reached it are moved to the other of two buffers, those that
//! go left forward from the start and the others backward from the end (the same branch-free
//! partition as growing's), so every pass streams through memory and every node is read once.
//! An input that reaches a leaf adds the leaf's value to its sum; a node reached by few inputs
//! sends them on one at a time, with the plain step. Each row's sum runs over the trees in tree
//! order, exactly as the plain lookup's ([`Forest::predict_one`](crate::Forest::predict_one))
//! does, so the bits are the same.

use crate::tree::{Tree, destination};

/// Rows per parallel work item (fixed, so the split among threads does not change the result;
/// it would not anyway, since every row is summed on its own).
pub(crate) const CHUNK: usize = 8192;

/// A node reached by at most this many inputs sends them down one at a time.
const FEW: usize = 4;

/// A node still to be visited, with the inputs that reached it.
#[derive(Debug, Clone, Copy)]
struct Visit {
    node: u32,
    start: u32,
    end: u32,
    /// Which of the three buffer sets holds the inputs.
    buffer: u8,
}

/// The forest's prediction at every row of `inputs` (`out.len()` rows of `dim` values).
pub(crate) fn predict_chunk(trees: &[Tree], dim: usize, inputs: &[f64], out: &mut [f64]) {
    let n = out.len();
    out.fill(0.0);
    // Three buffer sets: attribute j of the input in position r is `x[b][j * n + r]`, its row
    // `index[b][r]`. Set 2 holds the inputs in row order and is only read (every tree starts
    // from it); a node's inputs lie in one set, its children's in another.
    let mut x = [vec![0.0; n * dim], vec![0.0; n * dim], vec![0.0; n * dim]];
    let mut index = [vec![0; n], vec![0; n], (0..n as u32).collect::<Vec<u32>>()];
    for (i, row) in inputs.chunks_exact(dim).enumerate() {
        for (j, &v) in row.iter().enumerate() {
            x[2][j * n + i] = v;
        }
    }
    let mut stack = Vec::new();
    for tree in trees {
        let (nodes, values) = (&tree.nodes, &tree.values);
        stack.push(Visit {
            node: 0,
            start: 0,
            end: n as u32,
            buffer: 2,
        });
        while let Some(visit) = stack.pop() {
            let (start, end) = (visit.start as usize, visit.end as usize);
            // The children's set: 1 for a node in set 0, else 0.
            let to_set = usize::from(visit.buffer == 0);
            let (xs, xd) = source_and_destination(&mut x, visit.buffer as usize, to_set);
            let (is, id) = source_and_destination(&mut index, visit.buffer as usize, to_set);
            let node = nodes[visit.node as usize];
            if node.is_leaf() {
                let value = values[visit.node as usize];
                for &i in &is[start..end] {
                    out[i as usize] += value;
                }
                continue;
            }
            if end - start <= FEW {
                for r in start..end {
                    let mut at = visit.node;
                    loop {
                        let node = &nodes[at as usize];
                        if node.is_leaf() {
                            break;
                        }
                        let v = xs[node.feature as usize * n + r];
                        at = if v <= node.threshold {
                            at + 1
                        } else {
                            node.right
                        };
                    }
                    out[is[r] as usize] += values[at as usize];
                }
                continue;
            }
            let feature = node.feature as usize;
            let column = &xs[feature * n + start..feature * n + end];
            let mut left = 0usize;
            let mut right = end - start;
            let (is, id) = (&is[start..end], &mut id[start..end]);
            if dim == 2 {
                let (x0, x1) = (&xs[start..end], &xs[n + start..n + end]);
                let (d0, d1) = xd.split_at_mut(n);
                let (d0, d1) = (&mut d0[start..end], &mut d1[start..end]);
                for (r, &v) in column.iter().enumerate() {
                    let to = destination(v <= node.threshold, &mut left, &mut right);
                    d0[to] = x0[r];
                    d1[to] = x1[r];
                    id[to] = is[r];
                }
            } else {
                for (r, &v) in column.iter().enumerate() {
                    let to = destination(v <= node.threshold, &mut left, &mut right);
                    for j in 0..dim {
                        xd[j * n + start + to] = xs[j * n + start + r];
                    }
                    id[to] = is[r];
                }
            }
            let middle = (start + left) as u32;
            let buffer = to_set as u8;
            if middle < visit.end {
                stack.push(Visit {
                    node: node.right,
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
    let m = trees.len() as f64;
    for o in out {
        *o /= m;
    }
}

/// Set `from` to read and set `to` (another one) to write.
fn source_and_destination<T>(sets: &mut [Vec<T>; 3], from: usize, to: usize) -> (&[T], &mut [T]) {
    let [a, b, c] = sets;
    match (from, to) {
        (0, 1) => (a, b),
        (1, 0) => (b, a),
        (2, 0) => (c, a),
        _ => unreachable!("a node's children are in set 0 or 1, in the other set"),
    }
}
