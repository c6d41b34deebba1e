//! Erosion against spurious returns (paper section 2.2).
//!
//! [`reject_speckles`] runs on each subscan before the merge: a return whose
//! 3 x 3 neighbourhood holds fewer than `min_support` returns within
//! `tolerance` of it is a spurious measurement (a stray reflection, a mixed
//! pixel) and becomes a no-return. The thresholded object mask is then eroded
//! by a square of `radius` ([`crate::bitmask::BitMask::eroded`]: a cell stays
//! set only when its whole neighbourhood is set), which also cuts one-cell
//! bridges between objects; its tests are here.

/// Drops unsupported returns of a row-major image; returns how many.
pub fn reject_speckles(
    data: &mut [f32],
    width: usize,
    height: usize,
    tolerance: f32,
    min_support: usize,
) -> usize {
    let src = data.to_vec();
    let mut dropped = 0;
    let (w, h) = (width as isize, height as isize);
    const NEIGHBOURS: [(isize, isize); 8] = [
        (-1, -1),
        (0, -1),
        (1, -1),
        (-1, 0),
        (1, 0),
        (-1, 1),
        (0, 1),
        (1, 1),
    ];
    for v in 0..h {
        for u in 0..w {
            #[allow(clippy::cast_sign_loss)]
            let at = |x: isize, y: isize| src[(y * w + x) as usize];
            let c = at(u, v);
            if !c.is_finite() {
                continue;
            }
            let interior = u > 0 && v > 0 && u + 1 < w && v + 1 < h;
            let mut support = 0;
            for (du, dv) in NEIGHBOURS {
                let (x, y) = (u + du, v + dv);
                if !interior && (x < 0 || y < 0 || x >= w || y >= h) {
                    continue;
                }
                // A NaN neighbour fails the comparison.
                if (at(x, y) - c).abs() <= tolerance {
                    support += 1;
                    if support >= min_support {
                        break;
                    }
                }
            }
            if support < min_support {
                #[allow(clippy::cast_sign_loss)]
                {
                    data[(v * w + u) as usize] = f32::NAN;
                }
                dropped += 1;
            }
        }
    }
    dropped
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bitmask::BitMask;

    fn erode_mask(mask: &[bool], width: usize, height: usize, radius: usize) -> Vec<bool> {
        BitMask::from_bools(mask, width, height)
            .eroded(radius)
            .to_bools()
    }

    #[test]
    fn a_lone_speckle_goes_and_a_surface_stays() {
        let (w, h) = (6, 5);
        let mut d = vec![0.01f32; w * h];
        d[2 * w + 2] = 0.15; // a spike on a flat surface
        d[4 * w + 5] = f32::NAN;
        let n = reject_speckles(&mut d, w, h, 0.003, 3);
        assert_eq!(n, 1);
        assert!(d[2 * w + 2].is_nan());
        assert_eq!(d.iter().filter(|v| v.is_finite()).count(), w * h - 2);
    }

    /// Reference: every cell of the square set.
    fn erode_reference(m: &[bool], w: usize, h: usize, r: usize) -> Vec<bool> {
        (0..w * h)
            .map(|i| {
                let (u, v) = (i % w, i / w);
                u >= r
                    && v >= r
                    && u + r < w
                    && v + r < h
                    && (v - r..=v + r).all(|y| (u - r..=u + r).all(|x| m[y * w + x]))
            })
            .collect()
    }

    #[test]
    fn erosion_matches_the_reference_on_random_masks() {
        let mut rng = retrieval_geometry::SplitMix64::new(4);
        for r in 1..4 {
            let (w, h) = (40, 31);
            let m: Vec<bool> = (0..w * h).map(|_| rng.uniform() < 0.85).collect();
            assert_eq!(
                erode_mask(&m, w, h, r),
                erode_reference(&m, w, h, r),
                "radius {r}"
            );
        }
    }

    #[test]
    fn erosion_cuts_a_one_cell_bridge_and_shrinks_blocks() {
        // Two 4x4 blocks joined by a 1-cell-wide bridge.
        let (w, h) = (11, 6);
        let mut m = vec![false; w * h];
        for v in 1..5 {
            for u in 0..4 {
                m[v * w + u] = true;
                m[v * w + u + 7] = true;
            }
        }
        for u in 4..7 {
            m[2 * w + u] = true;
        }
        let e = erode_mask(&m, w, h, 1);
        assert!(!e[2 * w + 5], "bridge cut");
        assert!(e[2 * w + 2] && e[3 * w + 8]);
        assert_eq!(e.iter().filter(|b| **b).count(), 2 * 2 + 2 * 2);
    }
}
