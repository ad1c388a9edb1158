"""The paper's experiments, reproducible from the CLI, run through a pluggable runner."""

from .runners import ProcessRunner, Runner, SerialRunner, default_runner

__all__ = ["ProcessRunner", "Runner", "SerialRunner", "default_runner"]
