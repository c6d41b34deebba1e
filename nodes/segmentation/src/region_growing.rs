//! 8-connected region growing (paper section 2.2) over a binary mask, with
//! each region's extremal x/y window and area in pixels.
//!
//! Run-based, with union-find: see [`label_mask`]. Linear in the number of
//! words of the mask and in the number of runs of set pixels.

use crate::bitmask::BitMask;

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

/// One run of set cells: its row, first and last column, provisional label.
struct Run {
    row: u32,
    start: u32,
    end: u32,
    label: u32,
}

/// Labels the 8-connected components of a bit mask, run by run: each row's
/// runs of set cells are read from the words, a run takes the label of the
/// runs of the row above that it touches (overlapping or diagonally
/// adjacent), joining their labels when it touches several; the equivalences
/// are resolved once, the regions' areas and windows summed from the runs and
/// the label image filled span by span. The work is in the runs, not the
/// cells (a 2-Mpixel tabletop has a few thousand).
#[allow(clippy::cast_possible_truncation)]
pub fn label_mask(mask: &BitMask) -> (Vec<u32>, Vec<Region>) {
    let (width, height) = (mask.width(), mask.height());
    let mut runs: Vec<Run> = Vec::new();
    let mut parent: Vec<u32> = vec![0];
    let mut row_runs: Vec<(u32, u32)> = Vec::new();
    let mut prev = 0..0;
    for v in 0..height {
        mask.runs(v, &mut row_runs);
        let first = runs.len();
        let mut j = prev.start;
        for &(start, end) in &row_runs {
            while j < prev.end && runs[j].end + 1 < start {
                j += 1;
            }
            let mut label = 0u32;
            let mut k = j;
            while k < prev.end && runs[k].start <= end + 1 {
                let above = runs[k].label;
                label = if label == 0 {
                    find(&mut parent, above)
                } else {
                    union(&mut parent, label, above)
                };
                k += 1;
            }
            // The last run touched may reach the next run of this row too.
            j = k.saturating_sub(1).max(j);
            if label == 0 {
                label = parent.len() as u32;
                parent.push(label);
            }
            runs.push(Run {
                row: v as u32,
                start,
                end,
                label,
            });
        }
        prev = first..runs.len();
    }
    // Compact labels in raster order of first appearance.
    let mut compact = vec![0u32; parent.len()];
    let mut regions: Vec<Region> = Vec::new();
    let mut labels = vec![0u32; width * height];
    for run in &runs {
        let root = find(&mut parent, run.label) as usize;
        let (u0, u1, v) = (run.start as usize, run.end as usize, run.row as usize);
        if compact[root] == 0 {
            regions.push(Region {
                label: regions.len() as u32 + 1,
                area: 0,
                min_x: u0,
                max_x: u1,
                min_y: v,
                max_y: v,
            });
            compact[root] = regions.len() as u32;
        }
        let c = compact[root];
        let r = &mut regions[c as usize - 1];
        r.area += u1 - u0 + 1;
        r.min_x = r.min_x.min(u0);
        r.max_x = r.max_x.max(u1);
        r.max_y = v;
        labels[v * width + u0..=v * width + u1].fill(c);
    }
    (labels, regions)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn label_regions(mask: &[bool], width: usize, height: usize) -> (Vec<u32>, Vec<Region>) {
        label_mask(&BitMask::from_bools(mask, width, height))
    }

    /// Reference: flood fill with an explicit stack.
    fn flood(mask: &[bool], w: usize, h: usize) -> Vec<(usize, usize, usize, usize, usize)> {
        let mut seen = vec![false; w * h];
        let mut areas = Vec::new();
        for s in 0..w * h {
            if !mask[s] || seen[s] {
                continue;
            }
            let mut stack = vec![s];
            seen[s] = true;
            let mut n = 0;
            let (mut x0, mut x1, mut y0, mut y1) = (w, 0, h, 0);
            while let Some(p) = stack.pop() {
                n += 1;
                x0 = x0.min(p % w);
                x1 = x1.max(p % w);
                y0 = y0.min(p / w);
                y1 = y1.max(p / w);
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
            areas.push((n, x0, x1, y0, y1));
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
        for (density, w, h) in [(0.3, 64, 48), (0.5, 130, 40), (0.7, 64, 48), (0.6, 7, 9)] {
            let m: Vec<bool> = (0..w * h).map(|_| rng.uniform() < density).collect();
            let (labels, regions) = label_regions(&m, w, h);
            let mut want = flood(&m, w, h);
            let mut got: Vec<_> = regions
                .iter()
                .map(|r| (r.area, r.min_x, r.max_x, r.min_y, r.max_y))
                .collect();
            want.sort_unstable();
            got.sort_unstable();
            assert_eq!(got, want);
            assert!(labels.iter().zip(&m).all(|(l, s)| (*l > 0) == *s));
            // Each label's cells are its region's: the areas add up.
            for r in &regions {
                assert_eq!(labels.iter().filter(|l| **l == r.label).count(), r.area);
            }
        }
    }
}
