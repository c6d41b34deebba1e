//! Statistical removal of sparse points: a measured surface is sampled
//! densely, stray returns are scattered through the volume, so a point whose
//! mean distance to its k nearest neighbours is far above the typical one is
//! dropped (the filter of PCL's `StatisticalOutlierRemoval`, with the median
//! as the robust typical value).

use std::num::NonZero;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use retrieval_geometry::Vec3;

/// The points whose mean distance to their `k` nearest neighbours is at most
/// `ratio` times the median of that distance. Fewer than `k + 2` points, or
/// `k == 0`, are returned as they are.
#[must_use]
pub fn drop_sparse_points(points: &[Vec3], k: usize, ratio: f64) -> Vec<Vec3> {
    if k == 0 || points.len() < k + 2 {
        return points.to_vec();
    }
    let entries: Vec<[f64; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let tree = ImmutableKdTree::new_from_slice(&entries).expect("finite points");
    let want = NonZero::new(k + 1).expect("k + 1 > 0");
    #[allow(clippy::cast_precision_loss)]
    let mean_nn: Vec<f64> = entries
        .iter()
        .map(|q| {
            let found = tree
                .query(q)
                .nearest_n::<SquaredEuclidean<f64>>(want)
                .execute();
            // The first hit is the point itself.
            found.iter().skip(1).map(|n| n.distance.sqrt()).sum::<f64>() / k as f64
        })
        .collect();
    let mut sorted = mean_nn.clone();
    let mid = sorted.len() / 2;
    let median = *sorted.select_nth_unstable_by(mid, f64::total_cmp).1;
    let cut = ratio * median;
    points
        .iter()
        .zip(&mean_nn)
        .filter(|(_, d)| **d <= cut)
        .map(|(p, _)| *p)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use retrieval_geometry::SplitMix64;

    #[test]
    fn scattered_points_are_dropped_and_the_surface_kept() {
        let mut rng = SplitMix64::new(3);
        // A dense unit square of 900 points and 100 points scattered in a 4 m cube.
        let mut pts: Vec<Vec3> = (0..30)
            .flat_map(|i| {
                (0..30).map(move |j| Vec3::new(f64::from(i) / 30.0, f64::from(j) / 30.0, 0.0))
            })
            .collect();
        let stray: Vec<Vec3> = (0..100)
            .map(|_| {
                Vec3::new(
                    rng.range(-2.0, 2.0),
                    rng.range(-2.0, 2.0),
                    rng.range(0.3, 2.0),
                )
            })
            .collect();
        pts.extend(&stray);
        let kept = drop_sparse_points(&pts, 8, 3.0);
        let strays_kept = kept.iter().filter(|p| p.z > 0.1).count();
        let surface_kept = kept.iter().filter(|p| p.z == 0.0).count();
        assert!(strays_kept <= 5, "{strays_kept} scattered points kept");
        assert_eq!(surface_kept, 900);
    }

    #[test]
    fn small_inputs_pass_through() {
        let pts = vec![Vec3::zeros(); 5];
        assert_eq!(drop_sparse_points(&pts, 8, 3.0).len(), 5);
        assert_eq!(drop_sparse_points(&pts, 0, 3.0).len(), 5);
    }
}
