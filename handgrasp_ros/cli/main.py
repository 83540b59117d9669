"""``handgrasp``: the suite's command line (``handgrasp urdf``, ``handgrasp evaluate``, ``handgrasp batch``, ``handgrasp plan``, ``handgrasp study``, ``handgrasp simulate``)."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence


def _commands() -> dict[str, Callable[[Sequence[str]], int]]:
    from handgrasp_ros.cli import evaluate, plan, simulate, study
    from handgrasp_ros.hand import urdf

    return {"urdf": urdf.main, "evaluate": evaluate.main, "batch": evaluate.batch_main, "plan": plan.main, "study": study.main,
            "simulate": simulate.main}


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    commands = _commands()
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in commands:
        print(f"usage: handgrasp {{{','.join(commands)}}} ...", file=sys.stderr)
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    return commands[argv[0]](argv[1:])


if __name__ == "__main__":
    sys.exit(main())
