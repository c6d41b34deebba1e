//! Lateral approach (paper section 3.5, fig. 8): for a hull object, the
//! neighbours within `d_a` block angular intervals of approach directions;
//! the largest free interval inside the hull's exterior angle that is at
//! least `alpha_min` wide and free for `l_min` gives the approach, along its
//! bisector.

use retrieval_geometry::Vec2;

/// A neighbour as seen from the target: centre and the radius it blocks
/// (its circumscribed radius plus the hand's half width).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// Centre in the plane.
    pub centre: Vec2,
    /// Blocking radius.
    pub radius: f64,
}

/// The approach cone found: the direction the wrist comes in from (unit,
/// pointing from the target outwards) and the free interval's width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachCone {
    /// Unit direction from the target towards the approaching wrist.
    pub outward: Vec2,
    /// Width of the free interval, radians.
    pub alpha: f64,
}

fn wrap(a: f64) -> f64 {
    a.rem_euclid(std::f64::consts::TAU)
}

/// Searches the exterior interval `[start, start + width]` (radians,
/// counter-clockwise) around `target` for the widest free interval. The
/// approach is its bisector (the paper's rule); with `prefer` (the direction
/// from the target towards the arm) it is moved from the bisector towards
/// that side as far as the interval allows while keeping `alpha_min` free
/// about it, so the wrist does not have to reach around the object.
#[allow(clippy::cast_precision_loss)]
pub fn find_cone(
    target: Vec2,
    obstacles: &[Obstacle],
    start: f64,
    width: f64,
    l_min: f64,
    alpha_min: f64,
    prefer: Option<Vec2>,
) -> Result<ApproachCone, String> {
    let steps = 720usize;
    let free = free_directions(target, obstacles, start, width, l_min, steps);
    let (mut best, mut best_len) = ((0, 0), 0usize);
    let mut k = 0;
    while k <= steps {
        if free[k] {
            let s = k;
            while k <= steps && free[k] {
                k += 1;
            }
            if k - s > best_len {
                best_len = k - s;
                best = (s, k - 1);
            }
        } else {
            k += 1;
        }
    }
    let alpha = if best_len <= 1 {
        0.0
    } else {
        width * (best.1 - best.0) as f64 / steps as f64
    };
    if alpha < alpha_min {
        return Err(format!(
            "no lateral approach cone: the widest free interval is {:.0} deg, {:.0} deg needed",
            alpha.to_degrees(),
            alpha_min.to_degrees()
        ));
    }
    let mid = start + width * (best.0 + best.1) as f64 / 2.0 / steps as f64;
    let mid = match prefer {
        // Within the free interval, keep a cone of alpha_min about the
        // direction; move it from the bisector towards the preferred side.
        Some(pref) => {
            let lo = start + width * best.0 as f64 / steps as f64 + alpha_min / 2.0;
            let hi = start + width * best.1 as f64 / steps as f64 - alpha_min / 2.0;
            let p = pref.y.atan2(pref.x);
            // the turn of p nearest to the interval's middle
            let p = p + std::f64::consts::TAU * ((mid - p) / std::f64::consts::TAU).round();
            p.clamp(lo.min(hi), hi.max(lo))
        }
        None => mid,
    };
    Ok(ApproachCone {
        outward: Vec2::new(mid.cos(), mid.sin()),
        alpha,
    })
}

/// Half the angle of approach directions about the direction to `rel` (an
/// obstacle's centre from the target) in which the approach segment of
/// length `l` comes within `r` of it: `None` when none does, pi when every
/// one does. The segment's distance to the centre grows with the direction's
/// angle from `rel`: while the tangent point lies on the segment, the
/// blocked cone is the tangent cone, asin(r / |rel|); beyond, it is where
/// the segment's end is inside the disc.
fn blocked_half_angle(rel: Vec2, r: f64, l: f64) -> Option<f64> {
    let d = rel.norm();
    if d <= r {
        return Some(std::f64::consts::PI);
    }
    if l <= 0.0 || d - l > r {
        return None;
    }
    let tangent = (d * d - r * r).sqrt();
    if tangent <= l {
        return Some((r / d).asin());
    }
    let c = (d * d + l * l - r * r) / (2.0 * d * l);
    (c < 1.0).then(|| c.max(-1.0).acos())
}

/// Which of the `steps + 1` directions `start + width k / steps` are free:
/// the approach segment of length `l_min` from `target` misses every
/// obstacle's disc. Each obstacle blocks one angular interval, found in
/// closed form ([`blocked_half_angle`]) and marked, so the cost is the
/// directions plus the obstacles, not their product (which was a fifth of
/// planning).
#[allow(
    clippy::cast_precision_loss,
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss
)]
fn free_directions(
    target: Vec2,
    obstacles: &[Obstacle],
    start: f64,
    width: f64,
    l_min: f64,
    steps: usize,
) -> Vec<bool> {
    use std::f64::consts::TAU;
    let mut free = vec![true; steps + 1];
    let step = width / steps as f64;
    for o in obstacles {
        let rel = o.centre - target;
        let Some(half) = blocked_half_angle(rel, o.radius, l_min) else {
            continue;
        };
        let phi = rel.y.atan2(rel.x);
        if half >= std::f64::consts::PI {
            free.iter_mut().for_each(|f| *f = false);
            continue;
        }
        if step <= 0.0 || step.is_nan() {
            // The one direction `start`, repeated.
            if wrap(start - phi + half) <= 2.0 * half {
                free.iter_mut().for_each(|f| *f = false);
            }
            continue;
        }
        // The turns of the blocked interval that meet [start, start + width].
        let first_turn = ((start - phi - half) / TAU).floor() - 1.0;
        for m in 0..4 {
            let c = phi + TAU * (first_turn + f64::from(m));
            let lo = ((c - half - start) / step).ceil().max(0.0);
            let hi = ((c + half - start) / step).floor().min(steps as f64);
            if lo <= hi {
                free[lo as usize..=hi as usize]
                    .iter_mut()
                    .for_each(|f| *f = false);
            }
        }
    }
    free
}

/// The exterior interval at hull vertex `here` between its hull neighbours
/// `prev` and `next` (counter-clockwise hull): `(start, width)`. A lone
/// object is open all round; one of two is open on the half-plane away from
/// the other.
pub fn exterior_interval(here: Vec2, prev: Option<Vec2>, next: Option<Vec2>) -> (f64, f64) {
    match (prev, next) {
        (Some(p), Some(n)) if (p - n).norm() > 1e-12 => {
            // Counter-clockwise hull: going from the direction of next round to prev
            // counter-clockwise sweeps the inside; the outside is from prev to next.
            let ap = wrap((p - here).y.atan2((p - here).x));
            let an = wrap((n - here).y.atan2((n - here).x));
            (ap, wrap(an - ap))
        }
        (Some(o), _) | (_, Some(o)) => {
            let away = wrap((here - o).y.atan2((here - o).x));
            (away - std::f64::consts::FRAC_PI_2, std::f64::consts::PI)
        }
        _ => (0.0, std::f64::consts::TAU),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::cast_precision_loss)]
    fn the_blocked_intervals_are_the_directions_whose_segment_meets_a_disc() {
        // Against the direct test of every direction: the segment's distance
        // to each centre (allowing only ties within 1e-9 m).
        let mut rng = retrieval_geometry::SplitMix64::new(11);
        let steps = 720;
        for _ in 0..300 {
            let target = Vec2::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2));
            let obstacles: Vec<Obstacle> = (0..rng.range(1.0, 6.0) as usize)
                .map(|_| Obstacle {
                    centre: target + Vec2::new(rng.range(-0.25, 0.25), rng.range(-0.25, 0.25)),
                    radius: rng.range(0.01, 0.08),
                })
                .collect();
            let (start, width) = (rng.range(-7.0, 7.0), rng.range(0.1, std::f64::consts::TAU));
            let l_min = rng.range(0.0, 0.2);
            let free = free_directions(target, &obstacles, start, width, l_min, steps);
            for (k, f) in free.iter().enumerate() {
                let a = start + width * k as f64 / steps as f64;
                let d = Vec2::new(a.cos(), a.sin());
                let margin = obstacles
                    .iter()
                    .map(|o| {
                        let rel = o.centre - target;
                        let t = rel.dot(&d).clamp(0.0, l_min);
                        (rel - d * t).norm() - o.radius
                    })
                    .fold(f64::INFINITY, f64::min);
                if margin.abs() > 1e-9 {
                    assert_eq!(*f, margin > 0.0, "direction {k} ({a} rad): margin {margin}");
                }
            }
        }
    }

    #[test]
    fn lone_object_gets_a_cone_away_from_its_neighbour() {
        let target = Vec2::zeros();
        let obstacles = [Obstacle {
            centre: Vec2::new(0.1, 0.0),
            radius: 0.05,
        }];
        let cone = find_cone(
            target,
            &obstacles,
            0.0,
            std::f64::consts::TAU,
            0.15,
            0.6,
            None,
        )
        .expect("free");
        assert!(cone.outward.x < -0.99, "{:?}", cone.outward);
        assert!(cone.alpha > 3.0);
    }

    #[test]
    fn the_cone_turns_towards_the_arm_within_the_free_interval() {
        let obstacles = [Obstacle {
            centre: Vec2::new(0.1, 0.0),
            radius: 0.05,
        }];
        // The arm is at -y: the approach leaves the bisector (-x) for -y.
        let cone = find_cone(
            Vec2::zeros(),
            &obstacles,
            0.0,
            std::f64::consts::TAU,
            0.15,
            0.6,
            Some(Vec2::new(0.0, -1.0)),
        )
        .expect("free");
        assert!(cone.outward.y < -0.99, "{:?}", cone.outward);
        // Towards the obstacle it stops at the edge of the free interval, alpha_min / 2 away.
        let toward = find_cone(
            Vec2::zeros(),
            &obstacles,
            0.0,
            std::f64::consts::TAU,
            0.15,
            0.6,
            Some(Vec2::new(1.0, 0.0)),
        )
        .expect("free");
        assert!(toward.outward.x < 0.9, "{:?}", toward.outward);
    }

    #[test]
    fn surrounded_object_has_no_cone() {
        let obstacles: Vec<Obstacle> = (0..8)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::FRAC_PI_4;
                Obstacle {
                    centre: Vec2::new(0.08 * a.cos(), 0.08 * a.sin()),
                    radius: 0.05,
                }
            })
            .collect();
        let err = find_cone(
            Vec2::zeros(),
            &obstacles,
            0.0,
            std::f64::consts::TAU,
            0.15,
            0.6,
            None,
        )
        .expect_err("blocked");
        assert!(err.contains("no lateral approach cone"));
    }

    #[test]
    fn exterior_interval_of_a_square_corner_faces_outwards() {
        // Corner (1, 0) of the ccw square (0,0),(1,0),(1,1),(0,1): prev (0,0), next (1,1).
        let (s, w) = exterior_interval(
            Vec2::new(1.0, 0.0),
            Some(Vec2::new(0.0, 0.0)),
            Some(Vec2::new(1.0, 1.0)),
        );
        assert!((w - 1.5 * std::f64::consts::PI).abs() < 1e-9, "{w}");
        let mid = s + w / 2.0;
        let d = Vec2::new(mid.cos(), mid.sin());
        assert!(
            d.x > 0.6 && d.y < -0.6,
            "bisector points away from the square: {d}"
        );
    }
}
