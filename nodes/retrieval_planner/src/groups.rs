//! Groups in the plane (paper section 3.2, figs. 4 and 5): the pairwise
//! centroid distances in an `n (n + 1) / 2` table, edges below `d_t`, and the
//! connected components of that graph.

use retrieval_geometry::Vec2;

/// The triangular table of pairwise distances (the diagonal included, as the
/// paper counts `n (n + 1) / 2` storage locations).
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceTable {
    n: usize,
    d: Vec<f64>,
}

impl DistanceTable {
    /// Builds the table.
    pub fn new(points: &[Vec2]) -> Self {
        let n = points.len();
        let mut d = Vec::with_capacity(n * (n + 1) / 2);
        for i in 0..n {
            for j in 0..=i {
                d.push((points[i] - points[j]).norm());
            }
        }
        Self { n, d }
    }

    /// Storage locations used.
    pub fn len(&self) -> usize {
        self.d.len()
    }

    /// Whether the table is empty.
    pub fn is_empty(&self) -> bool {
        self.d.is_empty()
    }

    /// Distance between `i` and `j`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (a, b) = if i >= j { (i, j) } else { (j, i) };
        self.d[a * (a + 1) / 2 + b]
    }

    /// The connected components of the graph with edges `d < d_t`, each sorted,
    /// in order of their smallest member.
    pub fn groups(&self, d_t: f64) -> Vec<Vec<usize>> {
        let mut label = vec![usize::MAX; self.n];
        let mut out = Vec::new();
        for s in 0..self.n {
            if label[s] != usize::MAX {
                continue;
            }
            let g = out.len();
            let mut stack = vec![s];
            label[s] = g;
            let mut members = Vec::new();
            while let Some(i) = stack.pop() {
                members.push(i);
                for (j, l) in label.iter_mut().enumerate() {
                    if *l == usize::MAX && self.get(i, j) < d_t {
                        *l = g;
                        stack.push(j);
                    }
                }
            }
            members.sort_unstable();
            out.push(members);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fig5_like_components() {
        let p = [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.1, 0.0),
            Vec2::new(0.2, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.05, 1.0),
        ];
        let t = DistanceTable::new(&p);
        assert_eq!(t.len(), 15);
        assert!((t.get(0, 2) - 0.2).abs() < 1e-12 && (t.get(2, 0) - 0.2).abs() < 1e-12);
        // The chain 0-1-2 holds together although 0 and 2 are 0.2 apart.
        assert_eq!(t.groups(0.12), vec![vec![0, 1, 2], vec![3, 4]]);
        assert_eq!(
            t.groups(0.01),
            vec![vec![0], vec![1], vec![2], vec![3], vec![4]]
        );
    }
}
