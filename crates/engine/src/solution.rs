//! Solutions `(order, groups)` and the independent validity check every solver output passes.

use crate::problem::Problem;
use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub struct SolutionError(pub String);

impl fmt::Display for SolutionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SolutionError {}

/// `order` is the paper's pi (a permutation of missions); `groups` is Psi stored flat: mission
/// `i`'s drones are `groups[offsets[i]..offsets[i + 1]]` (see [`Problem::offsets`]).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Solution {
    pub order: Vec<usize>,
    pub groups: Vec<u32>,
}

impl Solution {
    /// Builds a solution from per-mission drone lists, checking it.
    pub fn from_lists(problem: &Problem, order: Vec<usize>, drones: &[Vec<usize>]) -> Result<Self, SolutionError> {
        let m = problem.num_missions();
        if drones.len() != m {
            return Err(SolutionError(format!(
                "drones: has {} groups but the problem has {m} missions",
                drones.len()
            )));
        }
        let mut groups = Vec::with_capacity(problem.group_slots());
        for (i, g) in drones.iter().enumerate() {
            for &k in g {
                if k >= problem.num_drones() {
                    return Err(SolutionError(format!(
                        "mission {i}: drone {k} does not exist (there are {})",
                        problem.num_drones()
                    )));
                }
            }
            if g.len() != problem.required(i) {
                return Err(SolutionError(format!(
                    "mission {i}: needs {} drones, got {}",
                    problem.required(i),
                    g.len()
                )));
            }
            groups.extend(g.iter().map(|&k| k as u32));
        }
        let s = Solution { order, groups };
        check(problem, &s)?;
        Ok(s)
    }

    pub fn group<'a>(&'a self, problem: &Problem, mission: usize) -> &'a [u32] {
        let o = problem.offsets();
        &self.groups[o[mission]..o[mission + 1]]
    }

    pub fn to_lists(&self, problem: &Problem) -> Vec<Vec<usize>> {
        (0..problem.num_missions())
            .map(|i| self.group(problem, i).iter().map(|&k| k as usize).collect())
            .collect()
    }
}

/// Checks that `order` is a permutation of all missions and every group has `c_i` distinct,
/// existing drones. Written independently of any solver, so it can judge their output.
pub fn check(problem: &Problem, s: &Solution) -> Result<(), SolutionError> {
    let (m, n) = (problem.num_missions(), problem.num_drones());
    if s.order.len() != m {
        return Err(SolutionError(format!(
            "order: has {} entries but the problem has {m} missions",
            s.order.len()
        )));
    }
    let mut seen = vec![false; m];
    for &i in &s.order {
        if i >= m {
            return Err(SolutionError(format!("order: mission {i} does not exist (there are {m})")));
        }
        if seen[i] {
            return Err(SolutionError(format!("order: mission {i} appears twice")));
        }
        seen[i] = true;
    }
    if s.groups.len() != problem.group_slots() {
        return Err(SolutionError(format!(
            "drones: {} drone slots given, the missions need {}",
            s.groups.len(),
            problem.group_slots()
        )));
    }
    let mut used = vec![usize::MAX; n];
    for i in 0..m {
        for &k in s.group(problem, i) {
            let k = k as usize;
            if k >= n {
                return Err(SolutionError(format!("mission {i}: drone {k} does not exist (there are {n})")));
            }
            if used[k] == i {
                return Err(SolutionError(format!("mission {i}: drone {k} is listed twice")));
            }
            used[k] = i;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem() -> Problem {
        Problem::new(
            vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]],
            vec![[0.0, 1.0], [1.0, 1.0]],
            vec![[0.0, 2.0], [1.0, 2.0]],
            vec![2.0, 1.0],
            1.0,
            1.0,
            0.0,
            0.0,
        )
        .unwrap()
    }

    #[test]
    fn accepts_a_valid_solution() {
        let p = problem();
        let s = Solution::from_lists(&p, vec![1, 0], &[vec![0, 2], vec![1]]).unwrap();
        assert_eq!(s.groups, vec![0, 2, 1]);
        assert_eq!(s.to_lists(&p), vec![vec![0, 2], vec![1]]);
    }

    #[test]
    fn names_the_mission_at_fault() {
        let p = problem();
        let bad = |order: Vec<usize>, d: &[Vec<usize>]| Solution::from_lists(&p, order, d).unwrap_err().0;
        assert!(bad(vec![0, 0], &[vec![0, 1], vec![1]]).contains("mission 0 appears twice"));
        assert!(bad(vec![0], &[vec![0, 1], vec![1]]).contains("order"));
        assert!(bad(vec![0, 1], &[vec![0], vec![1]]).contains("mission 0: needs 2"));
        assert!(bad(vec![0, 1], &[vec![1, 1], vec![1]]).contains("mission 0: drone 1 is listed twice"));
        assert!(bad(vec![0, 1], &[vec![0, 1], vec![7]]).contains("mission 1: drone 7 does not exist"));
        assert!(bad(vec![0, 5], &[vec![0, 1], vec![1]]).contains("mission 5 does not exist"));
    }
}
