//! Compressed sparse rows of `u32` indices: the storage of boundaries and co-boundaries.

/// Rows of `u32` indices stored contiguously (`offsets[i]..offsets[i + 1]` is row i).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Csr {
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl Default for Csr {
    fn default() -> Self {
        Csr {
            offsets: vec![0],
            items: Vec::new(),
        }
    }
}

impl Csr {
    /// Builds the rows from any list of lists.
    pub fn from_rows<R: AsRef<[u32]>>(rows: impl IntoIterator<Item = R>) -> Self {
        let mut csr = Csr::default();
        for row in rows {
            csr.push_row(row.as_ref());
        }
        csr
    }

    /// Appends one row.
    pub fn push_row(&mut self, row: &[u32]) {
        self.items.extend_from_slice(row);
        self.offsets.push(self.items.len() as u32);
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[u32] {
        &self.items[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// All items, row after row.
    pub fn items(&self) -> &[u32] {
        &self.items
    }

    /// Iterates over the rows.
    pub fn rows(&self) -> impl Iterator<Item = &[u32]> + '_ {
        (0..self.len()).map(move |i| self.row(i))
    }

    /// The transposed relation over `targets` columns: row j lists (sorted) the rows that
    /// contain j. Every item must be below `targets`.
    pub fn transpose(&self, targets: usize) -> Csr {
        let mut counts = vec![0u32; targets + 1];
        for &j in &self.items {
            counts[j as usize + 1] += 1;
        }
        for j in 0..targets {
            counts[j + 1] += counts[j];
        }
        let offsets = counts.clone();
        let mut fill = counts;
        let mut items = vec![0u32; self.items.len()];
        for i in 0..self.len() {
            for &j in self.row(i) {
                items[fill[j as usize] as usize] = i as u32;
                fill[j as usize] += 1;
            }
        }
        // Rows are visited in increasing order, so every transposed row is sorted; a row
        // listing j twice gives i twice, which is kept (multiplicity is information).
        Csr { offsets, items }
    }
}
