//! Compressed sparse rows of `u32` indices: the one row storage of the crate (the
//! boundaries and co-boundaries of the incidence complex, the derived topology of a tissue
//! mesh, the STEM feature skeleton).

/// Rows of `u32` indices stored contiguously: row `i` is `values[offsets[i]..offsets[i + 1]]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Csr {
    /// Row starts, `len() + 1` entries, the last one equal to `values.len()`.
    pub offsets: Vec<u32>,
    /// Concatenated rows.
    pub values: Vec<u32>,
}

impl Default for Csr {
    fn default() -> Self {
        Csr::with_capacity(0, 0)
    }
}

impl Csr {
    /// Builds the rows from any list of lists.
    pub fn from_rows<R: AsRef<[u32]>>(rows: impl IntoIterator<Item = R>) -> Self {
        let mut csr = Csr::default();
        for row in rows {
            csr.push_row(row.as_ref().iter().copied());
        }
        csr
    }

    /// Builds `rows` rows from `(row, value)` pairs by counting sort; within a row the
    /// values keep the order in which `pairs` yields them.
    pub fn from_pairs(rows: usize, pairs: impl Iterator<Item = (u32, u32)> + Clone) -> Csr {
        let mut offsets = vec![0u32; rows + 1];
        for (r, _) in pairs.clone() {
            offsets[r as usize + 1] += 1;
        }
        for i in 0..rows {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut values = vec![0u32; offsets[rows] as usize];
        for (r, v) in pairs {
            values[fill[r as usize] as usize] = v;
            fill[r as usize] += 1;
        }
        Csr { offsets, values }
    }

    /// No row yet, with room for `rows` rows of `values` values in all, to fill row by row
    /// with [`Csr::push_row`].
    pub fn with_capacity(rows: usize, values: usize) -> Csr {
        let mut offsets = Vec::with_capacity(rows + 1);
        offsets.push(0);
        Csr {
            offsets,
            values: Vec::with_capacity(values),
        }
    }

    /// Appends one row.
    pub fn push_row(&mut self, row: impl IntoIterator<Item = u32>) {
        self.values.extend(row);
        self.offsets.push(self.values.len() as u32);
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[u32] {
        &self.values[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// All values, row after row.
    pub fn items(&self) -> &[u32] {
        &self.values
    }

    /// Iterates over the rows in order.
    pub fn rows(&self) -> impl Iterator<Item = &[u32]> + '_ {
        (0..self.len()).map(move |i| self.row(i))
    }

    /// The transposed relation over `targets` columns: row j lists (sorted) the rows that
    /// contain j. Every item must be below `targets`.
    pub fn transpose(&self, targets: usize) -> Csr {
        let mut counts = vec![0u32; targets + 1];
        for &j in &self.values {
            counts[j as usize + 1] += 1;
        }
        for j in 0..targets {
            counts[j + 1] += counts[j];
        }
        let offsets = counts.clone();
        let mut fill = counts;
        let mut items = vec![0u32; self.values.len()];
        for i in 0..self.len() {
            for &j in self.row(i) {
                items[fill[j as usize] as usize] = i as u32;
                fill[j as usize] += 1;
            }
        }
        // Rows are visited in increasing order, so every transposed row is sorted; a row
        // listing j twice gives i twice, which is kept (multiplicity is information).
        Csr {
            offsets,
            values: items,
        }
    }
}
