//! uvrp engine: instances, exact evaluation, solvers. Pure computation, no I/O.

pub mod assignment;
pub mod bounds;
pub mod evaluate;
mod nearest;
pub mod problem;
pub mod solution;
pub mod solvers;

pub use assignment::Budget;
pub use bounds::{lower_bounds, lower_bounds_with, lower_bounds_within, Bounds};
pub use evaluate::{evaluate, Cost, Evaluation, Evaluator};
pub use problem::{Point, Problem, ProblemError};
pub use solution::{check, Solution, SolutionError};
pub use solvers::{Limits, Progress, SolveOutput};
