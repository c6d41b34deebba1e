//! A bit-packed binary image for the front end: the height threshold writes
//! 64 cells per word, the erosion works a word at a time (shifts along the
//! rows, ANDs down the columns), and the labelling of
//! [`crate::region_growing`] reads runs of set cells straight from the words.
//!
//! Written by hand because it must be faster than the general libraries: the
//! whole front end of a 2-Mpixel map is benchmarked against OpenCV's
//! `connectedComponentsWithStats` (BBDT) in `tests/bench/frontend_vs_opencv.py`.

/// A binary image, row-major, each row padded to whole 64-cell words; bit
/// `i` of word `k` of a row is column `64 k + i`. Padding bits are zero.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BitMask {
    width: usize,
    height: usize,
    words_per_row: usize,
    words: Vec<u64>,
}

impl BitMask {
    /// An empty (all clear) mask.
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        let words_per_row = width.div_ceil(64);
        Self {
            width,
            height,
            words_per_row,
            words: vec![0; words_per_row * height],
        }
    }

    /// The cells of a row-major image above `threshold` (NaN, no return, is
    /// never above it).
    ///
    /// # Panics
    /// When `values` is not `width * height` long.
    #[must_use]
    pub fn above(values: &[f32], width: usize, height: usize, threshold: f32) -> Self {
        Self::pack(values, width, height, |v| *v > threshold)
    }

    /// The mask of a row-major `bool` image.
    ///
    /// # Panics
    /// When `cells` is not `width * height` long.
    #[must_use]
    pub fn from_bools(cells: &[bool], width: usize, height: usize) -> Self {
        Self::pack(cells, width, height, |b| *b)
    }

    /// The cells of a row-major image for which `set` holds, 64 to a word.
    #[inline]
    fn pack<T>(cells: &[T], width: usize, height: usize, set: impl Fn(&T) -> bool) -> Self {
        assert_eq!(cells.len(), width * height, "image size");
        let mut m = Self::new(width, height);
        if width == 0 {
            return m;
        }
        for (row, out) in cells
            .chunks_exact(width)
            .zip(m.words.chunks_exact_mut(m.words_per_row))
        {
            for (chunk, word) in row.chunks(64).zip(out.iter_mut()) {
                let mut w = 0u64;
                for (i, c) in chunk.iter().enumerate() {
                    w |= u64::from(set(c)) << i;
                }
                *word = w;
            }
        }
        m
    }

    /// The cells as a row-major `bool` image.
    #[must_use]
    pub fn to_bools(&self) -> Vec<bool> {
        let mut out = Vec::with_capacity(self.width * self.height);
        for v in 0..self.height {
            out.extend((0..self.width).map(|u| self.get(u, v)));
        }
        out
    }

    /// Width in cells.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in cells.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// Whether cell (`u`, `v`) is set.
    #[must_use]
    pub fn get(&self, u: usize, v: usize) -> bool {
        self.words[v * self.words_per_row + u / 64] >> (u % 64) & 1 == 1
    }

    /// The words of row `v`.
    #[must_use]
    pub fn row(&self, v: usize) -> &[u64] {
        &self.words[v * self.words_per_row..(v + 1) * self.words_per_row]
    }

    /// Erosion by a (2 `radius` + 1) square: a cell stays set only when its
    /// whole neighbourhood is set; cells closer than `radius` to the border
    /// are cleared. Separable: `radius` erosions by three cells along each
    /// row (word shifts carrying across words), then an AND of the
    /// 2 `radius` + 1 rows around each row.
    #[must_use]
    pub fn eroded(&self, radius: usize) -> Self {
        if radius == 0 {
            return self.clone();
        }
        let n = self.words_per_row;
        let mut rows = self.clone();
        for line in rows.words.chunks_exact_mut(n.max(1)) {
            for _ in 0..radius {
                let mut prev = 0u64;
                for k in 0..n {
                    let cur = line[k];
                    let next = if k + 1 < n { line[k + 1] } else { 0 };
                    line[k] = cur & (cur << 1 | prev >> 63) & (cur >> 1 | next << 63);
                    prev = cur;
                }
            }
        }
        let mut out = Self::new(self.width, self.height);
        if self.height < 2 * radius + 1 {
            return out;
        }
        for v in radius..self.height - radius {
            let dst = &mut out.words[v * n..(v + 1) * n];
            dst.copy_from_slice(&rows.words[(v - radius) * n..(v - radius + 1) * n]);
            for y in v - radius + 1..=v + radius {
                for (d, s) in dst.iter_mut().zip(&rows.words[y * n..(y + 1) * n]) {
                    *d &= *s;
                }
            }
        }
        out
    }

    /// The runs of set cells of row `v`, as inclusive column ranges in order.
    pub fn runs(&self, v: usize, out: &mut Vec<(u32, u32)>) {
        out.clear();
        let mut open: Option<u32> = None;
        for (k, &word) in self.row(v).iter().enumerate() {
            #[allow(clippy::cast_possible_truncation)]
            let base = (k * 64) as u32;
            let mut w = word;
            // Continue a run from the previous word.
            if let Some(s) = open {
                let ones = w.trailing_ones();
                if ones < 64 {
                    out.push((s, base + ones - 1));
                    open = None;
                    w &= !((1u64 << ones) - 1);
                } else {
                    continue;
                }
            }
            while w != 0 {
                let start = w.trailing_zeros();
                let ones = (w >> start).trailing_ones();
                if start + ones >= 64 {
                    open = Some(base + start);
                    break;
                }
                out.push((base + start, base + start + ones - 1));
                w &= !(((1u64 << ones) - 1) << start);
            }
        }
        if let Some(s) = open {
            #[allow(clippy::cast_possible_truncation)]
            out.push((s, (self.words_per_row * 64) as u32 - 1));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use retrieval_geometry::SplitMix64;

    #[test]
    fn threshold_and_bools_agree_and_padding_stays_clear() {
        let mut rng = SplitMix64::new(11);
        for (w, h) in [(1, 1), (63, 3), (64, 2), (65, 4), (130, 5)] {
            #[allow(clippy::cast_possible_truncation)]
            let img: Vec<f32> = (0..w * h)
                .map(|i| {
                    if i % 7 == 3 {
                        f32::NAN
                    } else {
                        rng.uniform() as f32
                    }
                })
                .collect();
            let m = BitMask::above(&img, w, h, 0.5);
            let b: Vec<bool> = img.iter().map(|v| *v > 0.5).collect();
            assert_eq!(m.to_bools(), b, "{w} x {h}");
            assert_eq!(m, BitMask::from_bools(&b, w, h));
            for v in 0..h {
                let last = *m.row(v).last().expect("a word");
                if w % 64 != 0 {
                    assert_eq!(last >> (w % 64), 0, "padding of row {v}");
                }
            }
        }
    }

    #[test]
    fn runs_cross_words_and_reach_the_row_end() {
        let w = 200;
        let mut cells = vec![false; w];
        for u in (0..3).chain(60..70).chain(127..=128).chain(190..200) {
            cells[u] = true;
        }
        cells[100] = true;
        let m = BitMask::from_bools(&cells, w, 1);
        let mut runs = Vec::new();
        m.runs(0, &mut runs);
        assert_eq!(
            runs,
            vec![(0, 2), (60, 69), (100, 100), (127, 128), (190, 199)]
        );
        let full = BitMask::from_bools(&[true; 128], 128, 1);
        full.runs(0, &mut runs);
        assert_eq!(runs, vec![(0, 127)]);
    }
}
