//! Problem data: drones, missions, and the distance tables every evaluation reads.

use std::fmt;

pub type Point = [f64; 2];

/// Weights within this relative tolerance of a multiple of the capacity need exactly that
/// multiple of drones (so `w = 2C` needs 2 even after a round trip through decimal JSON).
pub const WEIGHT_TOLERANCE: f64 = 1e-9;

/// Above this many table entries the approach distances are computed on the fly instead.
const MAX_TABLE_ENTRIES: usize = 16_000_000;

/// Accepted ranges. Inside them every distance, time and objective of any plan is a finite
/// float with room to spare (a leg is at most `2.9e7` m and `2.9e13` s; ten million of them sum
/// to under `1e21`), so no computation can overflow to infinity or divide by a denormal.
/// Most drones and missions: what the solvers handle within a few hundred MB (memory, not the
/// model, sets these).
pub const MAX_DRONES: usize = 10_000;
pub const MAX_MISSIONS: usize = 200_000;
/// Largest absolute coordinate (m): 10,000 km.
pub const MAX_COORDINATE: f64 = 1e7;
/// Slowest and fastest speed (m/s).
pub const MIN_SPEED: f64 = 1e-6;
pub const MAX_SPEED: f64 = 1e6;
/// Longest service time (s), about 30 years.
pub const MAX_SERVICE_TIME: f64 = 1e9;
/// Smallest and largest capacity and weight (any unit, the same for both).
pub const MIN_WEIGHT: f64 = 1e-9;
pub const MAX_WEIGHT: f64 = 1e12;

#[derive(Debug, Clone, PartialEq)]
pub struct ProblemError(pub String);

impl fmt::Display for ProblemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ProblemError {}

#[inline]
pub fn distance(a: Point, b: Point) -> f64 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    (dx * dx + dy * dy).sqrt()
}

/// Drones needed for a payload of `weight` when each lifts `capacity`.
/// Saturates at `usize::MAX` for a ratio that is not finite or too large (never fewer drones
/// than needed, so such a payload is refused as infeasible).
pub fn required_drones(weight: f64, capacity: f64) -> usize {
    let ratio = weight / capacity;
    if !ratio.is_finite() || ratio >= usize::MAX as f64 {
        return usize::MAX;
    }
    // Within the tolerance of a whole number: that number (w = 2C after a round trip through
    // decimal JSON); otherwise the next one up.
    let nearest = ratio.round();
    let needed = if (ratio - nearest).abs() <= WEIGHT_TOLERANCE * nearest.max(1.0) { nearest } else { ratio.ceil() };
    // In range by the check above; `as` only drops the (zero) fraction.
    needed.max(1.0) as usize
}

/// Checks that `v` is finite and in `[lo, hi]`, naming `name`.
fn in_range(name: &str, v: f64, lo: f64, hi: f64) -> Result<(), ProblemError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ProblemError(format!("{name}: must be a number in [{}, {}], got {}", short(lo), short(hi), shown(v))))
    }
}

/// `0`, `1e-9`, `1e7`: range ends as a reader writes them.
fn short(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x:e}")
    }
}

/// A number as an error message shows it: as written when that is short, else in exponent form
/// (Rust writes 1e-320 and 1e308 with all their digits, which would make a line of hundreds).
pub fn shown(x: f64) -> String {
    let plain = format!("{x}");
    if plain.len() <= 24 {
        plain
    } else {
        format!("{x:e}")
    }
}

fn check_point(name: &str, p: Point) -> Result<(), ProblemError> {
    if p.iter().all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE) {
        Ok(())
    } else {
        Err(ProblemError(format!(
            "{name}: coordinates must be finite numbers within +-{} m, got [{}, {}]",
            short(MAX_COORDINATE), shown(p[0]), shown(p[1])
        )))
    }
}

/// An immutable uVRP instance. Positions are "nodes": `0..n` are the depots, `n..n+m` the
/// deliveries, so a drone's position is always one node and every leg is a table lookup.
#[derive(Debug, Clone)]
pub struct Problem {
    depots: Vec<Point>,
    pickups: Vec<Point>,
    deliveries: Vec<Point>,
    weights: Vec<f64>,
    capacity: f64,
    speed: f64,
    pickup_time: f64,
    dropoff_time: f64,
    required: Vec<usize>,
    offsets: Vec<usize>,
    loaded: Vec<f64>,
    /// `|x_i - y_i| / v`, flying time of the loaded leg.
    carry_time: Vec<f64>,
    /// `sum_i c_i |x_i - y_i|`: loaded metres every plan flies.
    total_loaded: f64,
    /// `(n + m) x m` entries `[distance, distance / v]` from a node to pickup `i`, if small
    /// enough to store. Storing the time too keeps divisions (slow, and the evaluation's
    /// bottleneck) out of the hot loop while giving bit-identical values.
    approach: Option<Vec<[f64; 2]>>,
}

impl Problem {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        depots: Vec<Point>,
        pickups: Vec<Point>,
        deliveries: Vec<Point>,
        weights: Vec<f64>,
        capacity: f64,
        speed: f64,
        pickup_time: f64,
        dropoff_time: f64,
    ) -> Result<Self, ProblemError> {
        let err = |s: String| Err(ProblemError(s));
        let n = depots.len();
        let m = pickups.len();
        if n == 0 {
            return err("drones: at least one drone is needed".into());
        }
        if n > MAX_DRONES {
            return err(format!("drones: at most {MAX_DRONES} drones, got {n}"));
        }
        if m > MAX_MISSIONS {
            return err(format!("missions: at most {MAX_MISSIONS} missions, got {m}"));
        }
        if deliveries.len() != m || weights.len() != m {
            return err("missions: pickups, deliveries and weights differ in length".into());
        }
        in_range("capacity", capacity, MIN_WEIGHT, MAX_WEIGHT)?;
        in_range("speed", speed, MIN_SPEED, MAX_SPEED)?;
        in_range("pickup_time", pickup_time, 0.0, MAX_SERVICE_TIME)?;
        in_range("dropoff_time", dropoff_time, 0.0, MAX_SERVICE_TIME)?;
        for (k, &p) in depots.iter().enumerate() {
            check_point(&format!("drones[{k}].depot"), p)?;
        }
        let mut required = Vec::with_capacity(m);
        for i in 0..m {
            check_point(&format!("missions[{i}].pickup"), pickups[i])?;
            check_point(&format!("missions[{i}].delivery"), deliveries[i])?;
            let w = weights[i];
            in_range(&format!("missions[{i}].weight"), w, MIN_WEIGHT, MAX_WEIGHT)?;
            let c = required_drones(w, capacity);
            if c > n {
                let needs = if c == usize::MAX { "more drones than exist".to_string() } else { format!("{c} drones") };
                return err(format!("missions[{i}]: weight {w} needs {needs} but only {n} exist (infeasible)"));
            }
            required.push(c);
        }
        let mut offsets = Vec::with_capacity(m + 1);
        let mut total = 0;
        offsets.push(total);
        for &c in &required {
            total += c;
            offsets.push(total);
        }
        let loaded: Vec<f64> = (0..m).map(|i| distance(pickups[i], deliveries[i])).collect();
        let carry_time = loaded.iter().map(|d| d / speed).collect();
        let total_loaded = loaded.iter().zip(&required).map(|(d, &c)| d * c as f64).sum();
        let mut problem = Problem {
            depots,
            pickups,
            deliveries,
            weights,
            capacity,
            speed,
            pickup_time,
            dropoff_time,
            required,
            offsets,
            loaded,
            carry_time,
            total_loaded,
            approach: None,
        };
        if (n + m) * m <= MAX_TABLE_ENTRIES {
            let mut table = Vec::with_capacity((n + m) * m);
            for node in 0..n + m {
                let from = problem.node_point(node);
                table.extend(problem.pickups.iter().map(|&p| {
                    let d = distance(from, p);
                    [d, d / speed]
                }));
            }
            problem.approach = Some(table);
        }
        Ok(problem)
    }

    pub fn num_drones(&self) -> usize {
        self.depots.len()
    }
    pub fn num_missions(&self) -> usize {
        self.pickups.len()
    }
    pub fn depots(&self) -> &[Point] {
        &self.depots
    }
    pub fn pickups(&self) -> &[Point] {
        &self.pickups
    }
    pub fn deliveries(&self) -> &[Point] {
        &self.deliveries
    }
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
    pub fn capacity(&self) -> f64 {
        self.capacity
    }
    pub fn speed(&self) -> f64 {
        self.speed
    }
    pub fn pickup_time(&self) -> f64 {
        self.pickup_time
    }
    pub fn dropoff_time(&self) -> f64 {
        self.dropoff_time
    }
    /// Pickup plus drop-off service time of every mission.
    pub fn service_time(&self) -> f64 {
        self.pickup_time + self.dropoff_time
    }
    /// `c_i`: drones mission `i` needs.
    pub fn required(&self, mission: usize) -> usize {
        self.required[mission]
    }
    pub fn required_all(&self) -> &[usize] {
        &self.required
    }
    /// Start of mission `i`'s group in a flat assignment; `offsets()[m]` is its length.
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }
    pub fn group_slots(&self) -> usize {
        self.offsets[self.num_missions()]
    }
    /// `|x_i - y_i|`, the loaded leg of mission `i`.
    #[inline]
    pub fn loaded(&self, mission: usize) -> f64 {
        self.loaded[mission]
    }

    /// `sum_i c_i |x_i - y_i|`, the loaded metres of any plan.
    pub fn total_loaded(&self) -> f64 {
        self.total_loaded
    }

    /// `|x_i - y_i| / v`.
    #[inline]
    pub fn carry_time(&self, mission: usize) -> f64 {
        self.carry_time[mission]
    }

    /// Node of drone `k`'s depot.
    #[inline]
    pub fn depot_node(&self, drone: usize) -> usize {
        drone
    }
    /// Node of mission `i`'s delivery point.
    #[inline]
    pub fn delivery_node(&self, mission: usize) -> usize {
        self.depots.len() + mission
    }
    pub fn node_point(&self, node: usize) -> Point {
        let n = self.depots.len();
        if node < n {
            self.depots[node]
        } else {
            self.deliveries[node - n]
        }
    }

    /// Distance from a node to mission `i`'s pickup, and the time to fly it.
    #[inline]
    pub fn approach(&self, node: usize, mission: usize) -> [f64; 2] {
        match &self.approach {
            Some(t) => t[node * self.pickups.len() + mission],
            None => {
                let d = distance(self.node_point(node), self.pickups[mission]);
                [d, d / self.speed]
            }
        }
    }

    /// Distance from a node back to drone `k`'s depot.
    #[inline]
    pub fn home(&self, node: usize, drone: usize) -> f64 {
        if node == drone {
            0.0
        } else {
            distance(self.node_point(node), self.depots[drone])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny(weights: Vec<f64>, n: usize) -> Result<Problem, ProblemError> {
        let m = weights.len();
        Problem::new(vec![[0.0, 0.0]; n], vec![[1.0, 0.0]; m], vec![[1.0, 2.0]; m], weights, 1.0, 0.5, 0.0, 0.0)
    }

    #[test]
    fn required_drones_rounds_up_with_tolerance() {
        assert_eq!(required_drones(1.0, 1.0), 1);
        assert_eq!(required_drones(2.0, 1.0), 2);
        assert_eq!(required_drones(2.0000000000001, 1.0), 2);
        assert_eq!(required_drones(2.01, 1.0), 3);
        assert_eq!(required_drones(0.3, 1.0), 1);
        assert_eq!(required_drones(0.6, 0.2), 3);
    }

    #[test]
    fn tables_hold_distances() {
        let p = tiny(vec![1.0, 2.0], 2).unwrap();
        assert_eq!(p.offsets(), &[0, 1, 3]);
        assert_eq!(p.loaded(0), 2.0);
        assert_eq!(p.approach(p.depot_node(1), 0), [1.0, 2.0]);
        assert_eq!(p.approach(p.delivery_node(0), 1), [2.0, 4.0]);
        assert!((p.home(p.delivery_node(1), 0) - 5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_input_naming_the_field() {
        assert!(tiny(vec![3.0], 2).unwrap_err().0.starts_with("missions[0]"));
        assert!(tiny(vec![-1.0], 2).unwrap_err().0.contains("missions[0].weight"));
        assert!(tiny(vec![f64::NAN], 2).unwrap_err().0.contains("weight"));
        let e = Problem::new(vec![[f64::INFINITY, 0.0]], vec![], vec![], vec![], 1.0, 1.0, 0.0, 0.0);
        assert!(e.unwrap_err().0.contains("drones[0].depot"));
        let e = Problem::new(vec![[0.0, 0.0]], vec![], vec![], vec![], 1.0, 0.0, 0.0, 0.0);
        assert!(e.unwrap_err().0.contains("speed"));
    }

    /// Values that are finite but would overflow or divide to infinity are refused.
    #[test]
    fn refuses_what_cannot_be_computed_in_finite_floats() {
        let one = |depot: Point, pickup: Point, w: f64, cap: f64, speed: f64, service: f64| {
            Problem::new(vec![depot], vec![pickup], vec![[0.0, 0.0]], vec![w], cap, speed, service, 0.0)
        };
        let field = |r: Result<Problem, ProblemError>| r.unwrap_err().0.split(':').next().unwrap_or("").to_string();
        assert_eq!(field(one([2e154, 0.0], [0.0, 0.0], 1.0, 1.0, 1.0, 0.0)), "drones[0].depot");
        assert_eq!(field(one([0.0, 0.0], [-1e308, 0.0], 1.0, 1.0, 1.0, 0.0)), "missions[0].pickup");
        let long = one([0.0, 0.0], [-1e308, 0.0], 1.0, 1.0, 1.0, 0.0).unwrap_err().0;
        assert!(long.ends_with("got [-1e308, 0]"), "{long}"); // not 309 digits
        assert_eq!(field(one([0.0, 0.0], [1.0, 0.0], 1.0, 1.0, 1e-320, 0.0)), "speed");
        assert_eq!(field(one([0.0, 0.0], [1.0, 0.0], 1.0, 1e-320, 1.0, 0.0)), "capacity");
        assert_eq!(field(one([0.0, 0.0], [1.0, 0.0], 1e300, 1.0, 1.0, 0.0)), "missions[0].weight");
        assert_eq!(field(one([0.0, 0.0], [1.0, 0.0], 1.0, 1.0, 1.0, 1e300)), "pickup_time");
        // The edges of the ranges are accepted, and give finite costs.
        let p = one([1e7, -1e7], [-1e7, 1e7], 1e12, 1e12, 1e-6, 1e9).unwrap();
        let s = crate::solution::Solution::from_lists(&p, vec![0], &[vec![0]]).unwrap();
        let c = crate::evaluate::evaluate(&p, &s).cost;
        assert!(c.distance.is_finite() && c.time.is_finite());
        // A ratio of weight to capacity too large to count is infeasible, not one drone.
        assert!(required_drones(1e12, 1e-9) > 1_000_000);
        assert_eq!(required_drones(1e12, 1.0), 1_000_000_000_000);
        assert_eq!(required_drones(1e12 + 1.0, 1.0), 1_000_000_000_001);
        assert_eq!(required_drones(f64::INFINITY, 1.0), usize::MAX);
    }
}
