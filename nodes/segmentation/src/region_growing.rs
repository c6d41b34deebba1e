//! 8-connected region growing (paper section 2.2) over a binary mask, with
//! each region's extremal x/y window and area in pixels.
//!
//! Two passes with union-find: the first gives each set pixel the label of a
//! set neighbour among the four already visited (W, NW, N, NE) and records
//! equivalences; the second resolves them. Linear in the number of pixels.

/// One region.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Region {
    /// Label (1-based, in raster order of first pixel).
    pub label: u32,
    /// Pixels.
    pub area: usize,
    /// Extremal columns and rows (inclusive): the subwindow.
    pub min_x: usize,
    /// Largest column.
    pub max_x: usize,
    /// Smallest row.
    pub min_y: usize,
    /// Largest row.
    pub max_y: usize,
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        parent[x as usize] = parent[parent[x as usize] as usize];
        x = parent[x as usize];
    }
    x
}

/// Labels the 8-connected components of `mask`; returns the label image
/// (0 = background) and the regions.
#[allow(clippy::cast_possible_truncation)]
pub fn label_regions(mask: &[bool], width: usize, height: usize) -> (Vec<u32>, Vec<Region>) {
    let mut labels = vec![0u32; width * height];
    let mut parent: Vec<u32> = vec![0];
    for v in 0..height {
        for u in 0..width {
            if !mask[v * width + u] {
                continue;
            }
            let mut neigh = [0u32; 4];
            if u > 0 {
                neigh[0] = labels[v * width + u - 1];
            }
            if v > 0 {
                let up = (v - 1) * width;
                if u > 0 {
                    neigh[1] = labels[up + u - 1];
                }
                neigh[2] = labels[up + u];
                if u + 1 < width {
                    neigh[3] = labels[up + u + 1];
                }
            }
            let mut l = 0;
            for &n in &neigh {
                if n == 0 {
                    continue;
                }
                if l == 0 {
                    l = find(&mut parent, n);
                } else {
                    let (a, b) = (find(&mut parent, l), find(&mut parent, n));
                    if a != b {
                        let (lo, hi) = (a.min(b), a.max(b));
                        parent[hi as usize] = lo;
                        l = lo;
                    }
                }
            }
            if l == 0 {
                l = parent.len() as u32;
                parent.push(l);
            }
            labels[v * width + u] = l;
        }
    }
    // Resolve to compact labels in raster order.
    let mut compact = vec![0u32; parent.len()];
    let mut regions: Vec<Region> = Vec::new();
    for v in 0..height {
        for u in 0..width {
            let l = labels[v * width + u];
            if l == 0 {
                continue;
            }
            let root = find(&mut parent, l) as usize;
            if compact[root] == 0 {
                regions.push(Region {
                    label: regions.len() as u32 + 1,
                    area: 0,
                    min_x: u,
                    max_x: u,
                    min_y: v,
                    max_y: v,
                });
                compact[root] = regions.len() as u32;
            }
            let c = compact[root];
            labels[v * width + u] = c;
            let r = &mut regions[c as usize - 1];
            r.area += 1;
            r.min_x = r.min_x.min(u);
            r.max_x = r.max_x.max(u);
            r.min_y = r.min_y.min(v);
            r.max_y = r.max_y.max(v);
        }
    }
    (labels, regions)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: flood fill with an explicit stack.
    fn flood(mask: &[bool], w: usize, h: usize) -> Vec<usize> {
        let mut seen = vec![false; w * h];
        let mut areas = Vec::new();
        for s in 0..w * h {
            if !mask[s] || seen[s] {
                continue;
            }
            let mut stack = vec![s];
            seen[s] = true;
            let mut n = 0;
            while let Some(p) = stack.pop() {
                n += 1;
                let (u, v) = ((p % w) as i64, (p / w) as i64);
                for dv in -1..=1 {
                    for du in -1..=1 {
                        let (x, y) = (u + du, v + dv);
                        if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                            let q = y as usize * w + x as usize;
                            if mask[q] && !seen[q] {
                                seen[q] = true;
                                stack.push(q);
                            }
                        }
                    }
                }
            }
            areas.push(n);
        }
        areas
    }

    #[test]
    fn diagonal_touch_joins_and_windows_are_extremal() {
        // X.. / .X. / ..X   one region (8-connected); plus a separate block.
        let (w, h) = (5, 3);
        let m: Vec<bool> = "X...X.X..X..X..".chars().map(|c| c == 'X').collect();
        let (_, regions) = label_regions(&m, w, h);
        assert_eq!(regions.len(), 2);
        assert_eq!(
            regions[0],
            Region {
                label: 1,
                area: 3,
                min_x: 0,
                max_x: 2,
                min_y: 0,
                max_y: 2
            }
        );
        assert_eq!(regions[1].area, 2);
    }

    #[test]
    fn u_shapes_merge_and_random_masks_match_flood_fill() {
        let mut rng = retrieval_geometry::SplitMix64::new(9);
        for density in [0.3, 0.5, 0.7] {
            let (w, h) = (64, 48);
            let m: Vec<bool> = (0..w * h).map(|_| rng.uniform() < density).collect();
            let (labels, regions) = label_regions(&m, w, h);
            let mut want = flood(&m, w, h);
            let mut got: Vec<usize> = regions.iter().map(|r| r.area).collect();
            want.sort_unstable();
            got.sort_unstable();
            assert_eq!(got, want);
            assert!(labels.iter().zip(&m).all(|(l, s)| (*l > 0) == *s));
        }
    }
}
