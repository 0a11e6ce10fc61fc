//! The fast batched lookup: many inputs go down one tree side by side.
//!
//! A lookup is a chain of dependent loads (a node, then the child it names), so one input at a
//! time waits on memory at every level. Here `LANES` inputs advance one level per round, each
//! step branch-free (a leaf steps to itself, [`Node`](crate::tree::Node)), so their loads overlap;
//! the rounds end when no lane moved. Each row's sum runs over the trees in tree order, exactly as
//! the plain lookup's ([`Forest::predict_one`](crate::Forest::predict_one)) does, so the bits are
//! the same.

use crate::tree::Tree;

/// Inputs that advance side by side through one tree.
const LANES: usize = 16;

/// Rows per parallel work item (fixed, so the split among threads does not change the result;
/// it would not anyway, since every row is summed on its own).
pub(crate) const CHUNK: usize = 8192;

/// The forest's prediction at every row of `inputs` (`out.len()` rows of `dim` values).
pub(crate) fn predict_chunk(trees: &[Tree], dim: usize, inputs: &[f64], out: &mut [f64]) {
    let n = out.len();
    out.fill(0.0);
    for tree in trees {
        let nodes = &tree.nodes;
        let values = &tree.values;
        for start in (0..n).step_by(LANES) {
            let lanes = LANES.min(n - start);
            // A short last block repeats its last row in the spare lanes.
            let mut rows = [0usize; LANES];
            for (l, r) in rows.iter_mut().enumerate() {
                *r = (start + l.min(lanes - 1)) * dim;
            }
            let mut at = [0u32; LANES];
            loop {
                let mut moved = false;
                for l in 0..LANES {
                    let node = &nodes[at[l] as usize];
                    let v = inputs[rows[l] + node.feature as usize];
                    let next = select(v <= node.threshold, at[l] + 1, node.right);
                    moved |= next != at[l];
                    at[l] = next;
                }
                if !moved {
                    break;
                }
            }
            for l in 0..lanes {
                out[start + l] += values[at[l] as usize];
            }
        }
    }
    let m = trees.len() as f64;
    for o in out {
        *o /= m;
    }
}

/// `if c { a } else { b }` without a branch, which would be mispredicted at about every other
/// level: the compiler turns a plain `if`, a mask select or an index into a pair back into a
/// branch here, and `black_box` on the mask keeps it from seeing through the arithmetic.
#[inline(always)]
fn select(c: bool, a: u32, b: u32) -> u32 {
    let mask = std::hint::black_box(0u32.wrapping_sub(u32::from(c)));
    (a & mask) | (b & !mask)
}
