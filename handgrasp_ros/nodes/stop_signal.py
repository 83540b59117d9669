"""SIGINT / SIGTERM as a flag, for nodes that must finish their work before rclpy shuts down.

rclpy's own handler shuts the context down at once, so a recorder could no longer take the
messages still queued. Nodes that drain or finalise call ``rclpy.init(...,
signal_handler_options=SignalHandlerOptions.NO)`` and poll the event this returns.
"""

from __future__ import annotations

import signal
import threading


def stop_on_signals() -> threading.Event:
    """An event set by the first SIGINT or SIGTERM (a second one exits at once, code 130)."""
    stop = threading.Event()

    def handler(signum: int, _frame) -> None:
        if stop.is_set():
            raise SystemExit(128 + signum)
        stop.set()

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    return stop
