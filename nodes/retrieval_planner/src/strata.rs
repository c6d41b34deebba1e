//! Height strata (paper section 3, fig. 2): objects sorted by height, a new
//! stratum where consecutive heights differ by more than `gap`; strata are
//! processed from the tallest to the shortest.

/// Indices of `heights` grouped into strata, tallest stratum first, each
/// sorted by decreasing height.
pub fn height_strata(heights: &[f64], gap: f64) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..heights.len()).collect();
    order.sort_by(|&a, &b| heights[b].total_cmp(&heights[a]).then(a.cmp(&b)));
    let mut out: Vec<Vec<usize>> = Vec::new();
    for i in order {
        match out.last_mut() {
            Some(s) if heights[*s.last().unwrap_or(&i)] - heights[i] <= gap => s.push(i),
            _ => out.push(vec![i]),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fig2_like_strata() {
        // Heights 15, 14, 9, 8.5, 3 cm with a 3 cm gap: {15, 14}, {9, 8.5}, {3}.
        let h = [0.09, 0.15, 0.03, 0.14, 0.085];
        assert_eq!(
            height_strata(&h, 0.03),
            vec![vec![1, 3], vec![0, 4], vec![2]]
        );
        assert!(height_strata(&[], 0.03).is_empty());
        // Chained heights within the gap stay together.
        assert_eq!(
            height_strata(&[0.10, 0.08, 0.06], 0.03),
            vec![vec![0, 1, 2]]
        );
    }
}
