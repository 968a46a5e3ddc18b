//! Whether an obstacle's outline is a simple polygon, in time that grows with its corners
//! as `n log n` for the outlines people survey, and a limit on the corners.
//!
//! geo's `Validation` answers the same question by testing every edge against every other:
//! an outline of 100,000 corners took 50 s to load. Here the edges are sorted by their
//! lowest x and each is tested only against the edges that start before it ends in x (the
//! sweep of geo's `sweep::Intersections`, written as a loop: that iterator recurses once per
//! edge, and 100,000 edges is a deep stack). An outline whose edges mostly overlap in x (a
//! star of long spikes) still costs a test per overlapping pair, so the corners are also
//! limited to [`MAX_CORNERS`], which bounds the worst case to a fraction of a second.

use geo::algorithm::validation::{InvalidPolygon, RingRole};
use geo::{Intersects, Line, LineString, RemoveRepeatedPoints};

/// The most corners an obstacle may have. A surveyed pond or waterway has hundreds.
pub const MAX_CORNERS: usize = 10_000;

/// geo's verdict on an exterior ring (no holes, finite corners), in geo's words: too few
/// distinct corners, or two edges that meet other than where neighbours join.
pub(super) fn check_ring(ring: &LineString<f64>) -> Result<(), InvalidPolygon> {
    // A closed ring of 3 distinct corners has 4 points (geo's `check_too_few_points`).
    if ring.remove_repeated_points().0.len() < 4 {
        return Err(InvalidPolygon::TooFewPointsInRing(RingRole::Exterior));
    }
    if self_intersects(ring) {
        return Err(InvalidPolygon::SelfIntersection(RingRole::Exterior));
    }
    Ok(())
}

/// Whether two edges of `ring` meet, other than where one ends and the other starts (geo's
/// `linestring_has_self_intersection`, which tests the same pairs: `a.start != b.end &&
/// a.end != b.start` for intersecting `a`, `b`).
fn self_intersects(ring: &LineString<f64>) -> bool {
    let mut edges: Vec<(f64, f64, Line<f64>)> =
        ring.lines().map(|l| (l.start.x.min(l.end.x), l.start.x.max(l.end.x), l)).collect();
    edges.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (i, &(_, max_x, a)) in edges.iter().enumerate() {
        for &(min_x, _, b) in &edges[i + 1..] {
            if min_x > max_x {
                break;
            }
            if a.start != b.end && a.end != b.start && a.intersects(&b) {
                return true;
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use geo::{Polygon, Validation, coord};
    use rand::{Rng, SeedableRng};

    use super::*;

    fn ring(corners: &[(f64, f64)]) -> LineString<f64> {
        let coords = corners.iter().map(|&(x, y)| coord! { x: x, y: y }).collect();
        // Polygon::new closes the ring, as the field loader's does.
        Polygon::new(LineString::new(coords), Vec::new()).exterior().clone()
    }

    #[test]
    fn agrees_with_geo_on_random_outlines() {
        // geo's all-pairs check is the oracle; small integer grids make touching, collinear
        // and repeated corners common.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        let mut verdicts = [0usize; 3];
        for _ in 0..4000 {
            let n = rng.random_range(3..9);
            let corners: Vec<(f64, f64)> = (0..n)
                .map(|_| (f64::from(rng.random_range(0..5)), f64::from(rng.random_range(0..5))))
                .collect();
            let r = ring(&corners);
            let ours = check_ring(&r);
            let geo = Polygon::new(r.clone(), Vec::new()).check_validation();
            assert_eq!(ours, geo, "{corners:?}");
            verdicts[match ours {
                Ok(()) => 0,
                Err(InvalidPolygon::SelfIntersection(_)) => 1,
                Err(_) => 2,
            }] += 1;
        }
        assert!(verdicts.iter().all(|&v| v > 50), "every verdict is exercised: {verdicts:?}");
    }

    #[test]
    fn regression_obstacle_of_100000_corners_takes_quadratic_time() {
        // A circle of 100,000 corners: each edge overlaps only its neighbours' x ranges and
        // the one across, so the sweep does about 3n tests where geo did n^2 = 10^10.
        let n = 100_000;
        let corners: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * f64::from(i) / f64::from(n);
                (10.0 + 2.0 * a.cos(), -3.0 + a.sin())
            })
            .collect();
        assert_eq!(check_ring(&ring(&corners)), Ok(()));
        let mut crossed = corners.clone();
        crossed.swap(10, 50_000);
        assert_eq!(
            check_ring(&ring(&crossed)),
            Err(InvalidPolygon::SelfIntersection(RingRole::Exterior))
        );
    }
}
