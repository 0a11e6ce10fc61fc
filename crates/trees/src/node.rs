//! A tree's node (12 bytes: a threshold or a leaf's value, and one 32-bit link) and the packing
//! of an internal node's right child and feature in its link.

/// One node of a tree, 12 bytes.
///
/// An internal node sends an input x to its left child (the next node in the array, since nodes
/// are stored in depth-first preorder) if x[feature] ≤ threshold, and to its right child
/// otherwise; `link` holds the right child's index and the feature, packed by the tree's
/// [`Links`]. A leaf holds its value in place of the threshold, and in `link` the flag [`LEAF`]
/// with its number among the tree's leaves (in preorder), which indexes its samples.
#[derive(Debug, Clone, Copy)]
#[repr(C, packed(4))]
pub(crate) struct Node {
    threshold: f64,
    link: u32,
}

/// The flag of a leaf's `link`; an internal node's link is below it.
const LEAF: u32 = 1 << 31;

/// Nodes are equal when their thresholds (or values) have the same bits.
impl PartialEq for Node {
    fn eq(&self, other: &Self) -> bool {
        let (a, b) = (self.threshold, other.threshold);
        a.to_bits() == b.to_bits() && { self.link } == { other.link }
    }
}

impl Node {
    #[inline(always)]
    pub(crate) fn is_leaf(&self) -> bool {
        self.link & LEAF != 0
    }

    /// The node's leaf number (garbage for an internal node) and a mask of all ones for a leaf,
    /// zero for an internal node: for passes over every node that must not branch on its kind.
    #[inline(always)]
    fn leaf_mask(&self) -> (usize, u64) {
        let link = self.link;
        (
            (link & !LEAF) as usize,
            0u64.wrapping_sub(u64::from(link >> 31)),
        )
    }

    /// A leaf of value `value` and number `number`.
    pub(crate) fn leaf(value: f64, number: u32) -> Self {
        debug_assert!(number < LEAF);
        Node {
            threshold: value,
            link: LEAF | number,
        }
    }

    /// A leaf's position in an array by leaf number with a spare last slot at `spare`: its
    /// number, or `spare` for an internal node (without a branch, for passes over every node).
    #[inline(always)]
    pub(crate) fn leaf_slot(&self, spare: usize) -> usize {
        let (k, mask) = self.leaf_mask();
        (k & mask as usize) | (spare & !mask as usize)
    }

    /// A leaf's value becomes `values[its number]`; an internal node is left as it is (without a
    /// branch, for passes over every node).
    #[inline(always)]
    pub(crate) fn set_leaf_value(&mut self, values: &[f64]) {
        let (k, mask) = self.leaf_mask();
        let new = values[k & mask as usize].to_bits() & mask;
        let old = self.threshold.to_bits() & !mask;
        self.threshold = f64::from_bits(new | old);
    }

    /// A leaf's value (an internal node's threshold).
    #[inline(always)]
    pub(crate) fn value(&self) -> f64 {
        self.threshold
    }

    /// Whether two nodes are the same test, or the same leaf whatever its value.
    pub(crate) fn same_structure(&self, other: &Self) -> bool {
        if self.is_leaf() {
            let (a, b) = (self.link, other.link);
            a == b
        } else {
            self == other
        }
    }

    /// An internal node's threshold.
    #[inline(always)]
    pub(crate) fn threshold(&self) -> f64 {
        self.threshold
    }
}

/// How an internal node's `link` packs its right child's index r and its feature j:
/// `r << bits | j`, below [`LEAF`], with `bits` the fewest that hold every feature of the input
/// dimension (0 for one attribute, 1 for two). A tree of n samples has fewer than 2n nodes, so
/// that r fits in the 31 − `bits` bits left for n ≤ 2^(30 − `bits`) ([`max_samples`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Links {
    bits: u32,
}

impl Links {
    /// The packing for inputs of `dim` attributes (at least 1).
    pub(crate) fn new(dim: usize) -> Self {
        Links {
            bits: usize::BITS - (dim.max(1) - 1).leading_zeros(),
        }
    }

    /// An internal node that tests x[feature] ≤ threshold, its right child not yet known.
    pub(crate) fn internal(self, threshold: f64, feature: usize) -> Node {
        Node {
            threshold,
            link: feature as u32,
        }
    }

    /// Sets the right child of internal node `node`.
    pub(crate) fn set_right(self, node: &mut Node, right: u32) {
        let feature = node.link & self.feature_mask();
        node.link = (right << self.bits) | feature;
        debug_assert!(node.link < LEAF && self.right(node) == right);
    }

    #[inline(always)]
    fn feature_mask(self) -> u32 {
        (1u32 << self.bits) - 1
    }

    /// An internal node's feature.
    #[inline(always)]
    pub(crate) fn feature(self, node: &Node) -> usize {
        (node.link & self.feature_mask()) as usize
    }

    /// An internal node's right child.
    #[inline(always)]
    pub(crate) fn right(self, node: &Node) -> u32 {
        node.link >> self.bits
    }

    /// One step of the lookup of `x` from internal node `at`.
    #[inline(always)]
    pub(crate) fn step(self, node: &Node, at: u32, x: &[f64]) -> u32 {
        if x[self.feature(node)] <= node.threshold() {
            at + 1
        } else {
            self.right(node)
        }
    }
}

/// The most training samples that a tree over `dim` attributes can index (see [`Links`]).
pub(crate) fn max_samples(dim: usize) -> usize {
    let bits = Links::new(dim).bits;
    if bits > 30 {
        // Only a tree of one leaf, which links nothing.
        1
    } else {
        1usize << (30 - bits)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn links_hold_every_feature_and_right_child_they_allow() {
        for (dim, bits) in [(1, 0), (2, 1), (3, 2), (4, 2), (5, 3), (1000, 10)] {
            let links = Links::new(dim);
            assert_eq!(links.bits, bits, "dim {dim}");
            let max = max_samples(dim);
            assert_eq!(max, 1 << (30 - bits));
            // The largest right child of a tree of `max` samples (fewer than 2 max nodes) and
            // the last feature come back unchanged.
            let right = (2 * max - 2) as u32;
            let mut node = links.internal(0.5, dim - 1);
            links.set_right(&mut node, right);
            assert_eq!((links.feature(&node), links.right(&node)), (dim - 1, right));
            assert!(!node.is_leaf());
        }
        assert_eq!(max_samples(1 << 30), 1);
        assert_eq!(max_samples((1 << 30) + 1), 1);
        assert_eq!(std::mem::size_of::<Node>(), 12);
    }
}
