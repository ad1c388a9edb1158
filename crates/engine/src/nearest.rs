//! Nearest points in the plane, for the solvers' neighbour lists and the bounds' nearest depots.
//!
//! An R*-tree (the `rstar` crate) over the distinct locations, each holding the indices of the
//! points there in ascending order, and each distinct query location asked once. A query costs
//! about O(log m + k) for clustered points, one far outlier or thousands at one spot. (A uniform
//! grid over the points' box put every point of a tight cluster into one cell when one point
//! lay far away, and took 13 s to set up 10,000 missions.) Ties go to the lower index, as a sort
//! by (distance, index) would give them, so a query equidistant from many distinct places (a
//! ring of pickups around one delivery) must look at all of them: O(m) for that query.

use crate::problem::{distance, Point};
use rstar::primitives::GeomWithData;
use rstar::RTree;

type Site = GeomWithData<Point, u32>;

pub(crate) struct Sites<'a> {
    points: &'a [Point],
    tree: RTree<Site>,
    /// Per distinct location, the indices of the points there, ascending.
    members: Vec<Vec<usize>>,
}

impl<'a> Sites<'a> {
    pub fn new(points: &'a [Point]) -> Self {
        let mut by_place: Vec<usize> = (0..points.len()).collect();
        let place = |a: usize, b: usize| points[a][0].total_cmp(&points[b][0]).then(points[a][1].total_cmp(&points[b][1]));
        by_place.sort_by(|&a, &b| place(a, b).then(a.cmp(&b)));
        let mut members: Vec<Vec<usize>> = Vec::new();
        let mut sites = Vec::new();
        for (at, &j) in by_place.iter().enumerate() {
            if at == 0 || place(by_place[at - 1], j).is_ne() {
                sites.push(Site::new(points[j], members.len() as u32));
                members.push(Vec::new());
            }
            members.last_mut().expect("a site was just added").push(j);
        }
        Sites { points, tree: RTree::bulk_load(sites), members }
    }

    /// Fills `out` with the (at most) `k` nearest points to `q` other than point `skip`.
    pub fn nearest_into(&self, q: Point, skip: usize, k: usize, out: &mut Vec<(f64, usize)>) {
        out.clear();
        if k == 0 {
            return;
        }
        let mut seen = 0;
        let mut kth = f64::INFINITY;
        for (site, d2) in self.tree.nearest_neighbor_iter_with_distance_2(&q) {
            // Past the k-th location, only ties can still come in; the margin keeps every
            // location whose rounded distance may equal the k-th's.
            if seen >= k && d2 > kth * (1.0 + 1e-12) {
                break;
            }
            let here = &self.members[site.data as usize];
            let others = here.iter().copied().filter(|&j| j != skip);
            out.extend(others.take(k).map(|j| (distance(q, self.points[j]), j)));
            seen += here.len() - usize::from(here.binary_search(&skip).is_ok());
            if seen >= k && kth == f64::INFINITY {
                kth = d2;
            }
        }
        out.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        out.truncate(k);
    }

    /// The distance from `q` to its `c`-th nearest point (`c` >= 1, counting points at one
    /// location separately), or infinity when there are fewer than `c` points.
    pub fn kth_distance(&self, q: Point, c: usize) -> f64 {
        let mut seen = 0;
        for site in self.tree.nearest_neighbor_iter(&q) {
            let here = &self.members[site.data as usize];
            seen += here.len();
            if seen >= c {
                return distance(q, self.points[here[0]]);
            }
        }
        f64::INFINITY
    }
}

/// For each query point `i`, the indices of the `k` nearest `points` other than `points[i]`
/// (ties to the lower index).
pub(crate) fn nearest(points: &[Point], queries: &[Point], k: usize) -> Vec<Vec<usize>> {
    let sites = Sites::new(points);
    // Queries at one place share one search for k + 1 (each then leaves itself out): many
    // deliveries at one hub, each equidistant from a ring of pickups, cost one O(m) search.
    let mut by_place: Vec<usize> = (0..queries.len()).collect();
    let place = |a: usize, b: usize| queries[a][0].total_cmp(&queries[b][0]).then(queries[a][1].total_cmp(&queries[b][1]));
    by_place.sort_by(|&a, &b| place(a, b).then(a.cmp(&b)));
    let mut out = vec![Vec::new(); queries.len()];
    let mut found = Vec::new();
    for (at, &i) in by_place.iter().enumerate() {
        if at == 0 || place(by_place[at - 1], i).is_ne() {
            sites.nearest_into(queries[i], usize::MAX, k.saturating_add(1), &mut found);
        }
        out[i] = found.iter().map(|e| e.1).filter(|&j| j != i).take(k).collect();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solvers::sampling::seeded;
    use rand::Rng;

    fn by_sorting(points: &[Point], queries: &[Point], k: usize) -> Vec<Vec<usize>> {
        (0..queries.len())
            .map(|i| {
                let mut others: Vec<usize> = (0..points.len()).filter(|&j| j != i).collect();
                others.sort_by(|&a, &b| distance(queries[i], points[a]).total_cmp(&distance(queries[i], points[b])).then(a.cmp(&b)));
                others.truncate(k);
                others
            })
            .collect()
    }

    /// Spread points, a tight cluster with one far outlier, many points at a few spots (ties),
    /// and a lattice (equal distances between distinct places).
    fn layouts() -> Vec<Vec<Point>> {
        let mut rng = seeded(5);
        let spread: Vec<Point> = (0..300).map(|_| [rng.random_range(0.0..4.0), rng.random_range(0.0..4.0)]).collect();
        let mut cluster: Vec<Point> = (0..200).map(|_| [rng.random_range(0.0..1e-3), rng.random_range(0.0..1e-3)]).collect();
        cluster.push([1e7, 1e7]);
        let spots: Vec<Point> = (0..150).map(|_| [rng.random_range(0..3) as f64, 1.0]).collect();
        let lattice: Vec<Point> = (0..144).map(|j| [(j % 12) as f64, (j / 12) as f64]).collect();
        vec![spread, cluster, spots, lattice]
    }

    #[test]
    fn the_nearest_are_those_a_sort_gives_with_ties_to_the_lower_index() {
        for points in layouts() {
            let mut rng = seeded(points.len() as u64);
            let queries: Vec<Point> = points.iter().map(|q| [q[0] + rng.random_range(-0.5..0.5), q[1]]).collect();
            for k in [0, 1, 3, 8, 40, 1000] {
                assert_eq!(nearest(&points, &points, k), by_sorting(&points, &points, k), "k={k}");
                assert_eq!(nearest(&points, &queries, k), by_sorting(&points, &queries, k), "k={k}");
            }
        }
    }

    #[test]
    fn the_kth_distance_counts_points_at_one_place_separately() {
        for points in layouts() {
            let sites = Sites::new(&points);
            for q in [[0.5, 0.5], [3.0, 1.0], [-5.0, 2.0]] {
                let mut d: Vec<f64> = points.iter().map(|&p| distance(q, p)).collect();
                d.sort_by(f64::total_cmp);
                for c in [1, 2, 5, points.len()] {
                    assert_eq!(sites.kth_distance(q, c), d[c - 1], "c={c}");
                }
                assert_eq!(sites.kth_distance(q, points.len() + 1), f64::INFINITY);
            }
        }
    }
}
