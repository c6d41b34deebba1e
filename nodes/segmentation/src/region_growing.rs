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

fn union(parent: &mut [u32], a: u32, b: u32) -> u32 {
    let (ra, rb) = (find(parent, a), find(parent, b));
    let (lo, hi) = (ra.min(rb), ra.max(rb));
    parent[hi as usize] = lo;
    lo
}

/// Labels the 8-connected components of `mask`; returns the label image
/// (0 = background) and the regions.
///
/// The first pass follows the decision tree of Wu, Otoo & Suzuki (SAUF):
/// when the pixel above is set it carries the label and no merge is needed
/// (it touches both upper diagonals and the left pixel); otherwise only the
/// upper-right neighbour can join two labels.
#[allow(clippy::cast_possible_truncation)]
pub fn label_regions(mask: &[bool], width: usize, height: usize) -> (Vec<u32>, Vec<Region>) {
    let mut labels = vec![0u32; width * height];
    let mut parent: Vec<u32> = vec![0];
    for v in 0..height {
        let row = v * width;
        for u in 0..width {
            if !mask[row + u] {
                continue;
            }
            let get = |du: isize, dv: usize| -> u32 {
                if dv > v {
                    return 0;
                }
                let x = u as isize + du;
                if x < 0 || x as usize >= width {
                    return 0;
                }
                labels[(v - dv) * width + x as usize]
            };
            let n = get(0, 1);
            let l = if n != 0 {
                n
            } else {
                let (ne, w, nw) = (get(1, 1), get(-1, 0), get(-1, 1));
                if ne != 0 {
                    if w != 0 {
                        union(&mut parent, ne, w)
                    } else if nw != 0 {
                        union(&mut parent, ne, nw)
                    } else {
                        ne
                    }
                } else if w != 0 {
                    w
                } else if nw != 0 {
                    nw
                } else {
                    let l = parent.len() as u32;
                    parent.push(l);
                    l
                }
            };
            labels[row + u] = l;
        }
    }
    // Flatten the equivalences to compact labels in raster order of first appearance.
    let mut compact = vec![0u32; parent.len()];
    let mut next = 0u32;
    let mut regions: Vec<Region> = Vec::new();
    for v in 0..height {
        for u in 0..width {
            let l = labels[v * width + u];
            if l == 0 {
                continue;
            }
            let c = if compact[l as usize] != 0 {
                compact[l as usize]
            } else {
                let root = find(&mut parent, l) as usize;
                if compact[root] == 0 {
                    next += 1;
                    compact[root] = next;
                    regions.push(Region {
                        label: next,
                        area: 0,
                        min_x: u,
                        max_x: u,
                        min_y: v,
                        max_y: v,
                    });
                }
                compact[l as usize] = compact[root];
                compact[root]
            };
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
