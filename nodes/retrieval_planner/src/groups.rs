//! Groups in the plane (paper section 3.2, figs. 4 and 5): the pairwise
//! centroid distances in an `n (n + 1) / 2` table, edges below `d_t`, and the
//! connected components of that graph.

use retrieval_geometry::Vec2;

/// The triangular table of pairwise distances (the diagonal included, as the
/// paper counts `n (n + 1) / 2` storage locations). It holds their squares:
/// grouping compares them with the threshold's square, and [`Self::get`]
/// takes the root of the one it is asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceTable {
    n: usize,
    d2: Vec<f64>,
}

impl DistanceTable {
    /// Builds the table.
    pub fn new(points: &[Vec2]) -> Self {
        let n = points.len();
        let mut d2 = Vec::with_capacity(n * (n + 1) / 2);
        for i in 0..n {
            for j in 0..=i {
                d2.push((points[i] - points[j]).norm_squared());
            }
        }
        Self { n, d2 }
    }

    /// Storage locations used.
    pub fn len(&self) -> usize {
        self.d2.len()
    }

    /// Whether the table is empty.
    pub fn is_empty(&self) -> bool {
        self.d2.is_empty()
    }

    /// Distance between `i` and `j`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (a, b) = if i >= j { (i, j) } else { (j, i) };
        self.d2[a * (a + 1) / 2 + b].sqrt()
    }

    /// The connected components of the graph with edges `d < d_t`, each sorted,
    /// in order of their smallest member. One pass over the table, in its
    /// storage order, joining the ends of each edge (union-find); a search
    /// from each vertex looked the table up n times per vertex.
    pub fn groups(&self, d_t: f64) -> Vec<Vec<usize>> {
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        let mut parent: Vec<usize> = (0..self.n).collect();
        // d < d_t as d^2 < d_t^2 (no distance is below a threshold <= 0).
        let t2 = if d_t > 0.0 {
            d_t * d_t
        } else {
            f64::NEG_INFINITY
        };
        let mut k = 0;
        for i in 0..self.n {
            for j in 0..=i {
                if j < i && self.d2[k] < t2 {
                    let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                    // The smaller index is the root: a component's root is its smallest member.
                    parent[a.max(b)] = a.min(b);
                }
                k += 1;
            }
        }
        let mut index = vec![usize::MAX; self.n];
        let mut out: Vec<Vec<usize>> = Vec::new();
        for i in 0..self.n {
            let r = root(&mut parent, i);
            if index[r] == usize::MAX {
                index[r] = out.len();
                out.push(Vec::new());
            }
            out[index[r]].push(i);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn components_equal_a_graph_search() {
        // Against a breadth-first search of the same graph.
        let mut rng = retrieval_geometry::SplitMix64::new(3);
        for n in [1usize, 2, 5, 30, 80] {
            let p: Vec<Vec2> = (0..n)
                .map(|_| Vec2::new(rng.range(0.0, 1.0), rng.range(0.0, 1.0)))
                .collect();
            let t = DistanceTable::new(&p);
            for d_t in [0.05, 0.15, 0.4] {
                let mut seen = vec![false; n];
                let mut want = Vec::new();
                for s in 0..n {
                    if seen[s] {
                        continue;
                    }
                    seen[s] = true;
                    let (mut queue, mut members) = (vec![s], Vec::new());
                    while let Some(i) = queue.pop() {
                        members.push(i);
                        for j in 0..n {
                            if !seen[j] && t.get(i, j) < d_t {
                                seen[j] = true;
                                queue.push(j);
                            }
                        }
                    }
                    members.sort_unstable();
                    want.push(members);
                }
                assert_eq!(t.groups(d_t), want, "n {n} d_t {d_t}");
            }
        }
    }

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
