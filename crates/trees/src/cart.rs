//! Tree bagging (Breiman 1996; Ernst, Geurts & Wehenkel 2005, §4.2): a CART tree fully grown on a
//! bootstrap replicate of the training set.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::tree::Tree;

/// Grows one CART tree on a bootstrap replicate of (`inputs`, n × `dim` row-major; `targets`, n).
///
/// The replicate is n draws with replacement (`random_range(0..n)` on `u32`, the tree's whole use
/// of `rng`); it is held as weights, the number of times each distinct sample was drawn. A node
/// is a leaf if it holds fewer than `n_min` draws (weights summed), if every attribute or the
/// output is constant in it; otherwise it is split by the best test x_j ≤ c over every attribute
/// j and every cut c halfway between two consecutive distinct values of x_j in the node, the best
/// by the weighted variance reduction, scored as (Σ_l w y)²/Σ_l w + (Σ_r w y)²/Σ_r w (which orders
/// cuts as the reduction does; the derivation is in `tree.rs`, with weights). Of equal scores the
/// first attribute and the smallest cut win. The samples are sorted by each attribute once per
/// tree, and every split partitions the sorted lists stably. A leaf's value is Σ w y / Σ w over
/// its samples, in the order growing left them.
///
/// The samples never drawn (out of bag) are sent down the grown tree and their leaves recorded,
/// so that the predictions at every training input come without a lookup.
pub(crate) fn grow_bagged(
    n_min: usize,
    inputs: &[f64],
    dim: usize,
    targets: &[f64],
    rng: &mut ChaCha8Rng,
) -> Tree {
    let n = targets.len();
    let mut counts = vec![0u32; n];
    for _ in 0..n {
        counts[rng.random_range(0..n as u32) as usize] += 1;
    }
    let mut order: Vec<u32> = (0..n as u32).filter(|&i| counts[i as usize] > 0).collect();
    let m = order.len();
    let x = |i: u32, j: usize| inputs[i as usize * dim + j];
    let w = |i: u32| f64::from(counts[i as usize]);
    let mut tree = Tree::without_order(m, dim);
    // The node's samples sorted by each attribute: attribute j's list is
    // `by_attribute[j * m..(j + 1) * m]`, a node's samples at its positions `start..end`. They are
    // sorted once, stably from the index order (so equal values keep the index order), and each
    // split partitions every list stably, so every node's list is its samples sorted by x_j,
    // equal values in index order (a node's `order` is always in index order: the partitions of
    // it are stable too).
    let mut by_attribute: Vec<u32> = Vec::with_capacity(dim * m);
    for j in 0..dim {
        let start = by_attribute.len();
        by_attribute.extend_from_slice(&order);
        by_attribute[start..].sort_by(|&a, &b| x(a, j).total_cmp(&x(b, j)));
    }
    // (start, end, parent, is_right), in depth-first preorder, left child first.
    let mut stack = vec![(0usize, m, u32::MAX, false)];
    let mut sorted: Vec<u32> = Vec::with_capacity(m);
    while let Some((start, end, parent, is_right)) = stack.pop() {
        let at = tree.nodes.len() as u32;
        if is_right {
            tree.set_right(parent, at);
        }
        let samples = &order[start..end];
        let mut weight = 0.0;
        let mut weighted_sum = 0.0;
        let (mut y_lo, mut y_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &i in samples {
            let y = targets[i as usize];
            weight += w(i);
            weighted_sum += w(i) * y;
            y_lo = y_lo.min(y);
            y_hi = y_hi.max(y);
        }
        // The best (score, attribute, cut).
        let mut best: Option<(f64, usize, f64)> = None;
        if weight >= n_min as f64 && y_lo < y_hi {
            for j in 0..dim {
                let sorted = &by_attribute[j * m + start..j * m + end];
                let (mut w_left, mut sum_left) = (0.0, 0.0);
                for pair in sorted.windows(2) {
                    let (i, next) = (pair[0], pair[1]);
                    w_left += w(i);
                    sum_left += w(i) * targets[i as usize];
                    let (lo, hi) = (x(i, j), x(next, j));
                    if lo < hi {
                        let sum_right = weighted_sum - sum_left;
                        let score = sum_left * sum_left / w_left
                            + sum_right * sum_right / (weight - w_left);
                        if best.is_none_or(|(s, _, _)| score > s) {
                            let mut cut = lo + 0.5 * (hi - lo);
                            if cut >= hi {
                                cut = lo;
                            }
                            best = Some((score, j, cut));
                        }
                    }
                }
            }
        }
        let Some((_, feature, cut)) = best else {
            let value = weighted_mean(
                samples
                    .iter()
                    .map(|&i| (counts[i as usize], targets[i as usize])),
            );
            tree.push_leaf(value, start as u32);
            continue;
        };
        // Stable partitions: the left side, then the right side, each in its list's order.
        let goes_left = |i: u32| x(i, feature) <= cut;
        sorted.clear();
        sorted.extend(samples.iter().filter(|&&i| goes_left(i)));
        let middle = start + sorted.len();
        sorted.extend(samples.iter().filter(|&&i| !goes_left(i)));
        order[start..end].copy_from_slice(&sorted);
        for j in 0..dim {
            let list = &mut by_attribute[j * m + start..j * m + end];
            sorted.clear();
            sorted.extend(list.iter().filter(|&&i| goes_left(i)));
            sorted.extend(list.iter().filter(|&&i| !goes_left(i)));
            list.copy_from_slice(&sorted);
        }
        debug_assert!(middle > start && middle < end);
        tree.push_internal(cut, feature);
        stack.push((middle, end, at, true));
        stack.push((start, middle, at, false));
    }
    tree.weights = order.iter().map(|&i| counts[i as usize]).collect();
    tree.out_of_bag = (0..n as u32)
        .filter(|&i| counts[i as usize] == 0)
        .map(|i| {
            let row = &inputs[i as usize * dim..(i as usize + 1) * dim];
            (i, tree.leaf_of(row))
        })
        .collect();
    tree.order = order;
    tree.shrink();
    tree
}

/// Σ w y / Σ w over (w, y) pairs, summed in their order.
pub(crate) fn weighted_mean(samples: impl Iterator<Item = (u32, f64)>) -> f64 {
    let (mut weight, mut sum) = (0.0, 0.0);
    for (w, y) in samples {
        let w = f64::from(w);
        weight += w;
        sum += w * y;
    }
    sum / weight
}
