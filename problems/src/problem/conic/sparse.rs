//! The compressed-sparse-column matrix of a [`super::ConicForm`] (Clarabel's layout).

use crate::error::ProblemError;

/// A sparse matrix in compressed sparse column form (Clarabel's `CscMatrix` layout):
/// the nonzeros of column `j` are `values[col_ptr[j]..col_ptr[j+1]]` in rows
/// `row_idx[col_ptr[j]..col_ptr[j+1]]`, rows strictly increasing within a column.
///
/// Stored entries are *structural*: an entry whose value happens to be zero is kept, so that
/// the pattern depends on which coefficients the program has, not on their values, and
/// consecutive instances of a trajectory share it (what Clarabel's data updates need).
#[derive(Debug, Clone, PartialEq)]
pub struct SparseMatrix {
    /// Number of rows m.
    pub nrows: usize,
    /// Number of columns n.
    pub ncols: usize,
    /// Column pointers, length n + 1.
    pub col_ptr: Vec<usize>,
    /// Row index of every nonzero.
    pub row_idx: Vec<usize>,
    /// Value of every nonzero.
    pub values: Vec<f64>,
}

impl SparseMatrix {
    /// Build from `(row, col, value)` triplets: duplicates are summed, every position given
    /// is stored, zero or not (type docs). Triplets outside `nrows x ncols` give
    /// [`ProblemError::Dimension`].
    pub fn from_triplets(nrows: usize, ncols: usize, triplets: &[(usize, usize, f64)]) -> Result<Self, ProblemError> {
        let mut t: Vec<(usize, usize, f64)> = Vec::with_capacity(triplets.len());
        for &(i, j, v) in triplets {
            if i >= nrows || j >= ncols {
                return Err(ProblemError::Dimension {
                    field: "conic.A".into(),
                    expected: format!("entries inside {nrows} x {ncols}"),
                    found: format!("entry ({i}, {j})"),
                });
            }
            t.push((i, j, v));
        }
        t.sort_by_key(|x| (x.1, x.0));
        let mut col_ptr = vec![0usize; ncols + 1];
        let mut row_idx = Vec::with_capacity(t.len());
        let mut values = Vec::with_capacity(t.len());
        let mut cols = Vec::with_capacity(t.len());
        let mut k = 0;
        while k < t.len() {
            let (i, j, mut v) = t[k];
            k += 1;
            while k < t.len() && t[k].0 == i && t[k].1 == j {
                v += t[k].2;
                k += 1;
            }
            row_idx.push(i);
            values.push(v);
            cols.push(j);
        }
        for &j in &cols {
            col_ptr[j + 1] += 1;
        }
        for j in 0..ncols {
            col_ptr[j + 1] += col_ptr[j];
        }
        Ok(Self { nrows, ncols, col_ptr, row_idx, values })
    }

    /// Number of stored entries (structural, some may be zero).
    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// Every stored entry as `(row, col, value)`, column by column (CBF's `ACOORD` order is
    /// free).
    pub fn triplets(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        (0..self.ncols).flat_map(move |j| {
            (self.col_ptr[j]..self.col_ptr[j + 1]).map(move |k| (self.row_idx[k], j, self.values[k]))
        })
    }

    /// `A x` (panics only if `x.len() != ncols`, a caller bug).
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        assert_eq!(x.len(), self.ncols, "SparseMatrix::mul_vec: length of x");
        let mut out = vec![0.0; self.nrows];
        for (i, j, v) in self.triplets() {
            out[i] += v * x[j];
        }
        out
    }

    /// The dense matrix (for tests and small exports).
    pub fn to_dense(&self) -> nalgebra::DMatrix<f64> {
        let mut d = nalgebra::DMatrix::zeros(self.nrows, self.ncols);
        for (i, j, v) in self.triplets() {
            d[(i, j)] = v;
        }
        d
    }
}
