"""The progress line ``Scene.run(progress=True)`` writes on stderr."""

import sys


def stderr_line(done: int, total: int) -> None:
    """Rewrites one line: periods done of planned, and the share."""
    share = 100.0 * done / total if total else 100.0
    end = "\n" if done >= total else ""
    sys.stderr.write(f"\r{done}/{total} periods ({share:.0f} %){end}")
    sys.stderr.flush()
