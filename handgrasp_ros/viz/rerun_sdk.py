"""The Rerun SDK (``rr``), imported with the allocator setting a long recording needs.

Rerun's native side allocates with its own mimalloc, which keeps freed pages for ``purge_delay``
(1,000 ms by default in the mimalloc 3.1 of Rerun 0.41) before it returns them to the system.
Under a steady stream of chunks that retention never ends: rerun_node grew 0.2-0.4 MB per
minute with flat Python memory (tracemalloc) and no growth with its logging calls stubbed out,
and the same logging calls alone grew +3.1 MB in 8 simulated minutes at Rerun's default against
+0.1 MB with ``purge_delay`` 0, at ~5 % more CPU (issue 20's soak, ``python -m bench.bench_soak
--compare-allocator``). So this module sets ``MIMALLOC_PURGE_DELAY=0`` before the SDK's library
loads (the allocator reads its options once, at load); a value already in the environment wins,
and a process that imported ``rerun`` before this module keeps the allocator as it was.
Import ``rr`` from here, not ``rerun`` directly.
"""

from __future__ import annotations

import os

#: mimalloc's delay before freed memory is returned to the system, ms (see the module docstring).
PURGE_DELAY_MS = "0"

os.environ.setdefault("MIMALLOC_PURGE_DELAY", PURGE_DELAY_MS)

import rerun as rr  # noqa: E402 - after the allocator option, which must be set before the library loads

__all__ = ["rr"]
