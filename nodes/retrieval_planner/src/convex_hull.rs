//! Graham's method (paper section 3.2, fig. 6): the convex hull of a group's
//! centroids in counter-clockwise order, the onion layers (hull, then the
//! hull of what is left, ...), and the hull angle at each hull object.
//!
//! The start point is the lowest (then leftmost) point. The others are sorted
//! by polar angle about it, ties by distance; a right turn (or a straight
//! line) deletes the middle point of the triplet. Duplicate points keep one
//! representative on the hull; the others fall to the next layer. Groups of
//! one or two are their own hull.

use retrieval_geometry::Vec2;

fn cross(o: Vec2, a: Vec2, b: Vec2) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// Indices (into `points`) of the convex hull of `subset`, counter-clockwise
/// from the lowest-leftmost point; collinear boundary points are not hull
/// vertices.
pub fn graham_hull(points: &[Vec2], subset: &[usize]) -> Vec<usize> {
    let mut idx: Vec<usize> = subset.to_vec();
    idx.sort_by(|&a, &b| {
        points[a]
            .y
            .total_cmp(&points[b].y)
            .then(points[a].x.total_cmp(&points[b].x))
            .then(a.cmp(&b))
    });
    idx.dedup_by(|a, b| (points[*a] - points[*b]).norm() < 1e-12);
    if idx.len() <= 2 {
        return idx;
    }
    let start = idx[0];
    let s = points[start];
    let mut rest: Vec<usize> = idx[1..].to_vec();
    rest.sort_by(|&a, &b| {
        let (pa, pb) = (points[a] - s, points[b] - s);
        pa.y.atan2(pa.x)
            .total_cmp(&pb.y.atan2(pb.x))
            .then(pa.norm().total_cmp(&pb.norm()))
    });
    let mut hull = vec![start];
    for i in rest {
        while hull.len() >= 2
            && cross(
                points[hull[hull.len() - 2]],
                points[hull[hull.len() - 1]],
                points[i],
            ) <= 1e-15
        {
            hull.pop();
        }
        hull.push(i);
    }
    if hull.len() == 2 && idx.len() > 2 {
        // All points on one line: the hull is its two ends.
        return hull;
    }
    hull
}

/// The onion: hull layers of `subset`, outermost first.
pub fn onion_layers(points: &[Vec2], subset: &[usize]) -> Vec<Vec<usize>> {
    let mut left: Vec<usize> = subset.to_vec();
    let mut layers = Vec::new();
    while !left.is_empty() {
        let hull = graham_hull(points, &left);
        left.retain(|i| !hull.contains(i));
        layers.push(hull);
    }
    layers
}

/// The interior angle of the hull polygon at each of its vertices, radians;
/// pi for a hull of one or two points (a lone object is open on every side).
/// The exterior angle (2 pi minus it) is where a lateral approach can come
/// from: the more acute the interior angle, the better the clearance.
pub fn hull_angles(points: &[Vec2], hull: &[usize]) -> Vec<f64> {
    let n = hull.len();
    if n <= 2 {
        return vec![std::f64::consts::PI; n];
    }
    (0..n)
        .map(|k| {
            let prev = points[hull[(k + n - 1) % n]];
            let here = points[hull[k]];
            let next = points[hull[(k + 1) % n]];
            let (u, v) = ((prev - here).normalize(), (next - here).normalize());
            u.dot(&v).clamp(-1.0, 1.0).acos()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(v: &[(f64, f64)]) -> Vec<Vec2> {
        v.iter().map(|&(x, y)| Vec2::new(x, y)).collect()
    }

    #[test]
    fn square_with_centre_collinear_and_duplicate_points() {
        // Square corners 0..3, centre 4, a point on an edge 5, a duplicate corner 6.
        let p = pts(&[
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (0.5, 0.5),
            (0.5, 0.0),
            (1.0, 1.0),
        ]);
        let all: Vec<usize> = (0..7).collect();
        assert_eq!(graham_hull(&p, &all), vec![0, 1, 2, 3]);
        let layers = onion_layers(&p, &all);
        assert_eq!(layers[0], vec![0, 1, 2, 3]);
        let inner: Vec<usize> = layers[1..].concat();
        assert_eq!(inner.len(), 3);
        for i in [4, 5, 6] {
            assert!(inner.contains(&i));
        }
        let a = hull_angles(&p, &layers[0]);
        assert!(
            a.iter()
                .all(|x| (x - std::f64::consts::FRAC_PI_2).abs() < 1e-12)
        );
    }

    #[test]
    fn small_and_degenerate_groups() {
        let p = pts(&[(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (3.0, 3.0)]);
        assert_eq!(graham_hull(&p, &[2]), vec![2]);
        assert_eq!(graham_hull(&p, &[1, 0]), vec![0, 1]);
        // Collinear: the two ends.
        assert_eq!(graham_hull(&p, &[0, 1, 2, 3]), vec![0, 3]);
        assert_eq!(
            onion_layers(&p, &[0, 1, 2, 3]),
            vec![vec![0, 3], vec![1, 2]]
        );
        assert_eq!(hull_angles(&p, &[0, 3]), vec![std::f64::consts::PI; 2]);
    }

    #[test]
    fn matches_a_brute_force_hull_on_random_points() {
        let mut rng = retrieval_geometry::SplitMix64::new(5);
        for _ in 0..50 {
            let p: Vec<Vec2> = (0..30)
                .map(|_| Vec2::new(rng.uniform(), rng.uniform()))
                .collect();
            let all: Vec<usize> = (0..30).collect();
            let mut hull = graham_hull(&p, &all);
            // Brute force: i is a hull vertex when some line through it has every other point strictly on one side.
            let mut brute: Vec<usize> = (0..30)
                .filter(|&i| {
                    (0..30).filter(|&j| j != i).any(|j| {
                        let on_left = (0..30)
                            .filter(|&k| k != i && k != j)
                            .all(|k| cross(p[i], p[j], p[k]) > 0.0);
                        let on_right = (0..30)
                            .filter(|&k| k != i && k != j)
                            .all(|k| cross(p[i], p[j], p[k]) < 0.0);
                        on_left || on_right
                    })
                })
                .collect();
            hull.sort_unstable();
            brute.sort_unstable();
            assert_eq!(hull, brute);
        }
    }
}
