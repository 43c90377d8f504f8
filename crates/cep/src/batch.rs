//! Contiguous sample buffers, coordinate-major: coordinate j of every sample is one slice, so the
//! energy loops run over samples and vectorise.

/// A read-only batch of `n` samples of dimension `dim`: `data[j * n + k]` is coordinate j of
/// sample k.
#[derive(Debug, Clone, Copy)]
pub struct Batch<'a> {
    data: &'a [f64],
    dim: usize,
    n: usize,
}

impl<'a> Batch<'a> {
    /// Wraps `data` (`dim * n` entries, coordinate-major).
    ///
    /// # Panics
    /// If `data.len() != dim * n` (a programmer error).
    pub fn new(data: &'a [f64], dim: usize, n: usize) -> Self {
        assert_eq!(
            data.len(),
            dim * n,
            "batch buffer holds {} entries, not {dim} × {n}",
            data.len()
        );
        Self { data, dim, n }
    }

    /// Dimension of each sample.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the batch holds no sample.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Coordinate `j` of every sample.
    pub fn coord(&self, j: usize) -> &'a [f64] {
        &self.data[j * self.n..(j + 1) * self.n]
    }

    /// Sample `k` copied into `out` (`dim` entries).
    pub fn sample_into(&self, k: usize, out: &mut [f64]) {
        for (j, o) in out.iter_mut().enumerate().take(self.dim) {
            *o = self.data[j * self.n + k];
        }
    }
}
