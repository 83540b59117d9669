"""A ROS service call that survives the discovery race of a new client.

``wait_for_service`` (or ``service_is_ready``) sees the server in the ROS graph, which does not
mean the server has matched this client's endpoints yet: a request, or its response, sent
before that is lost, and the call never completes. For idempotent services (parameters) the
request is simply sent again while it goes unanswered. Used by the demo and the integration
tests; the nodes' own start-up copy (``nodes.object_input``) does the same from a timer.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

#: seconds after which an unanswered request is sent again
RESEND_S = 3.0


def call_until_answered(client, request, timeout: float, wait: Callable[[float], None] = time.sleep,
                        resend_s: float = RESEND_S) -> Any:
    """Call an idempotent service, sending ``request`` again every ``resend_s`` s until one of the
    requests is answered; returns that response.

    ``wait(seconds)`` lets time pass: ``time.sleep`` when an executor spins the client's node in
    another thread, a spin of the node otherwise. Raises TimeoutError after ``timeout`` s.
    """
    start = time.monotonic()
    futures = []
    while True:
        elapsed = time.monotonic() - start
        if len(futures) * resend_s <= elapsed:
            futures.append(client.call_async(request))
        done = next((f for f in futures if f.done()), None)
        if done is not None:
            return done.result()
        if elapsed > timeout:
            raise TimeoutError(f"no answer from {client.srv_name} within {timeout:g} s ({len(futures)} requests)")
        wait(0.01)


__all__ = ["RESEND_S", "call_until_answered"]
