"""One arm process of a multi-process run (``python -m kairos._arm arm --name NAME``).

The world (``Scenario.run(in_process=False)``) spawns it with the arm's setup on stdin, as
the ``kairos`` command spawns ``kairos arm``. Ctrl-C and SIGTERM reach the whole process
group: the world stops its arms itself after its own clean stop, so they are ignored here.
"""

import signal
import sys

from kairos import _kairos


def main() -> int:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        _kairos.serve_arm()
    except _kairos.KairosError as e:
        print(f"kairos: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
