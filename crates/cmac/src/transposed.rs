//! The transposed index of a feature matrix: for each feature, the ascending list of the rows
//! that activate it (a CSR), with the features ordered by the length of their list.
//!
//! The averager passes in [`Order::Sweeps`](crate::Order::Sweeps) and
//! [`Order::Consecutive`](crate::Order::Consecutive) order run weight by weight over it (see
//! [`crate::kernels::average_transposed`]). A [`FeatureMatrix`](crate::FeatureMatrix) builds it on
//! first use and keeps it until it is extended, so fitted Q iteration builds it once per
//! transition-set growth and reuses it in every iteration of the round.

/// The transposed index of an `n × m` matrix of feature indices.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Transposed {
    /// The features that at least one row activates, by ascending length of their row list
    /// (ties by ascending feature index), so that the features a block of the averager pass runs
    /// side by side have lists of about the same length.
    pub(crate) features: Vec<u32>,
    /// `rows[starts[b]..starts[b + 1]]` are the rows of `features[b]`; `features.len() + 1`
    /// entries.
    pub(crate) starts: Vec<usize>,
    /// The row lists, each ascending; a row that holds a feature k times is listed k times.
    /// `n · m` entries in all.
    pub(crate) rows: Vec<u32>,
}

impl Transposed {
    /// Transposes the row-major `idx` (`m` indices per row) whose largest entry is `max_index`.
    ///
    /// The caller guarantees that the matrix has fewer than 2³² rows (a row id is a `u32`) and
    /// that `max_index` is the largest entry (`None` iff `idx` is empty).
    pub(crate) fn build(idx: &[u32], m: usize, max_index: Option<u32>) -> Self {
        let Some(max) = max_index else {
            return Self {
                features: Vec::new(),
                starts: vec![0],
                rows: Vec::new(),
            };
        };
        let mut count = vec![0usize; max as usize + 1];
        let mut first = vec![u32::MAX; max as usize + 1];
        for (l, row) in idx.chunks_exact(m).enumerate() {
            for &i in row {
                count[i as usize] += 1;
                first[i as usize] = first[i as usize].min(l as u32);
            }
        }
        let mut features: Vec<u32> = (0..=max).filter(|&i| count[i as usize] > 0).collect();
        // Equal lengths by first row: features first seen together mostly appear in the same
        // rows (one episode passes through them), so a block reads the same targets. Ties by
        // feature index: the index is a function of the matrix alone.
        features.sort_unstable_by_key(|&i| (count[i as usize], first[i as usize], i));
        drop(first);
        let mut starts = Vec::with_capacity(features.len() + 1);
        // `count` becomes each feature's write cursor into `rows`.
        let mut at = 0;
        starts.push(0);
        for &f in &features {
            let c = count[f as usize];
            count[f as usize] = at;
            at += c;
            starts.push(at);
        }
        let mut rows = vec![0u32; idx.len()];
        for (l, row) in idx.chunks_exact(m).enumerate() {
            for &i in row {
                let cursor = &mut count[i as usize];
                rows[*cursor] = l as u32;
                *cursor += 1;
            }
        }
        Self {
            features,
            starts,
            rows,
        }
    }
}
