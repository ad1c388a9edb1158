"""The limits every edge of uvrp checks against, in one place (the engine has its own copies of
the numeric ranges of problem data: `crates/engine/src/problem.rs`)."""

#: Seeds are unsigned 64-bit integers everywhere (numpy's SeedSequence and the engine).
MAX_SEED = 2**64 - 1
#: Iteration limits and integer solver parameters are 64-bit unsigned integers in the engine.
MAX_COUNT = 2**64 - 1
#: The longest time limit anywhere (s, about four months): beyond it, limits are typing mistakes.
MAX_TIME_LIMIT_S = 1e7
