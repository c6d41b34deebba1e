//! Per-column stripe detection with a sub-pixel peak.
//!
//! In each column the brightest row is the stripe candidate; below
//! `min_peak` grey levels the column has no return. The sub-pixel row is the
//! centre of mass of the background-subtracted profile over `±window` rows
//! around the peak (pixel centres at `row + 0.5`).

/// The stripe's row in each column of a mono8 frame (`width` x `rows`),
/// `None` where there is no return.
#[allow(clippy::cast_precision_loss)]
pub fn detect_stripe(
    image: &[u8],
    width: usize,
    rows: usize,
    step: usize,
    min_peak: u8,
    window: usize,
) -> Vec<Option<f64>> {
    let mut best_val = vec![0u8; width];
    let mut best_row = vec![0usize; width];
    // Row-major scan keeps memory access sequential; the per-column maximum
    // is kept in two small arrays.
    for r in 0..rows {
        let row = &image[r * step..r * step + width];
        for (c, &v) in row.iter().enumerate() {
            if v > best_val[c] {
                best_val[c] = v;
                best_row[c] = r;
            }
        }
    }
    let bg = f64::from(min_peak) / 2.0;
    (0..width)
        .map(|c| {
            if best_val[c] < min_peak {
                return None;
            }
            let r0 = best_row[c].saturating_sub(window);
            let r1 = (best_row[c] + window).min(rows - 1);
            let (mut sw, mut swr) = (0.0, 0.0);
            for r in r0..=r1 {
                let w = f64::from(image[r * step + c]) - bg;
                if w > 0.0 {
                    sw += w;
                    swr += w * (r as f64 + 0.5);
                }
            }
            (sw > 0.0).then(|| swr / sw)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Naive reference: the same rule, column by column.
    fn reference(
        image: &[u8],
        width: usize,
        rows: usize,
        min_peak: u8,
        window: usize,
    ) -> Vec<Option<f64>> {
        (0..width)
            .map(|c| {
                let (mut bv, mut br) = (0u8, 0usize);
                for r in 0..rows {
                    if image[r * width + c] > bv {
                        bv = image[r * width + c];
                        br = r;
                    }
                }
                if bv < min_peak {
                    return None;
                }
                let bg = f64::from(min_peak) / 2.0;
                let (mut sw, mut swr) = (0.0, 0.0);
                for r in br.saturating_sub(window)..=(br + window).min(rows - 1) {
                    let w = f64::from(image[r * width + c]) - bg;
                    if w > 0.0 {
                        sw += w;
                        #[allow(clippy::cast_precision_loss)]
                        let rf = r as f64 + 0.5;
                        swr += w * rf;
                    }
                }
                (sw > 0.0).then(|| swr / sw)
            })
            .collect()
    }

    #[test]
    fn symmetric_profile_centres_between_rows_and_dark_columns_have_no_return() {
        // Column 0: equal values at rows 4 and 5 -> centre at row 5.0 (between their centres 4.5 and 5.5).
        let (w, h) = (2, 10);
        let mut img = vec![0u8; w * h];
        img[4 * w] = 200;
        img[5 * w] = 200;
        img[3 * w] = 100;
        img[6 * w] = 100;
        let got = detect_stripe(&img, w, h, w, 40, 3);
        assert!((got[0].expect("return") - 5.0).abs() < 1e-12);
        assert_eq!(got[1], None);
    }

    #[test]
    fn matches_the_naive_reference_on_random_frames() {
        let mut rng = retrieval_geometry::SplitMix64::new(3);
        for _ in 0..20 {
            let (w, h) = (37, 50);
            #[allow(clippy::cast_possible_truncation)]
            let img: Vec<u8> = (0..w * h).map(|_| (rng.next_u64() % 256) as u8).collect();
            assert_eq!(
                detect_stripe(&img, w, h, w, 60, 3),
                reference(&img, w, h, 60, 3)
            );
        }
    }
}
