"""The browser replay: one self-contained HTML file (no network, no server) that animates a
simulation log, or the predicted timeline of a plan, with play/pause, speed and a time slider.
A log is checked first (`uvrp.viewer.log`): a damaged one raises `UvrpError` naming the field."""

from .replay import predicted_log, replay_html, write_replay

__all__ = ["predicted_log", "replay_html", "write_replay"]
