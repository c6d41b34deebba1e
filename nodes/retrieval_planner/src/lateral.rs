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
    // The directions start + width k / steps, each the one before turned by
    // one step (a rotation, not 721 sines and cosines: those were a fifth of
    // planning); the drift over 720 turns is a few 1e-14 rad.
    let (s1, c1) = (width / steps as f64).sin_cos();
    let mut d = Vec2::new(start.cos(), start.sin());
    let free: Vec<bool> = (0..=steps)
        .map(|k| {
            if k > 0 {
                d = Vec2::new(c1 * d.x - s1 * d.y, s1 * d.x + c1 * d.y);
            }
            obstacles.iter().all(|o| {
                // The approach segment of length l_min misses the obstacle's disc.
                let rel = o.centre - target;
                let t = rel.dot(&d).clamp(0.0, l_min);
                (rel - d * t).norm_squared() > o.radius * o.radius
            })
        })
        .collect();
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
