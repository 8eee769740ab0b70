"""How a program ends: its exit codes, and a clean stop that publishes a partial result.

Exit codes: 0 success, 1 an input error (one line, no traceback), 2 nothing won or a bad flag,
3 a closed loop below `--require-success`, `EXIT_MEMORY` (4) the memory cap, `EXIT_INTERRUPTED`
(130) Ctrl-C.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping
from typing import NoReturn

from envs import EnvInputError
from redax.errors import RedaxError
from redax_cli.jsondata import number, section
from redax_cli.outdir import OutputFolder

EXIT_MEMORY = 4
"""Exit code of a run stopped by the CUDD memory cap (--max-memory)."""
EXIT_INTERRUPTED = 130
"""Exit code of a run stopped by Ctrl-C (SIGINT)."""


def memory_message(args: argparse.Namespace, what: str) -> str:
    """What hitting the CUDD memory cap means, with dd's message."""
    what = what.replace("pointer.", "pointer").rstrip(".")  # dd's message ends in '.'
    return (f"FAILED: the BDD memory cap --max-memory {args.max_memory} bytes was exceeded: "
            f"{what}. Raise --max-memory, coarsen (--pre coarsening), or use fewer bits.")


def stop(folder: OutputFolder, code: int, message: str, saved: list[str],
         resume: str | None) -> NoReturn:
    """Publish what the run has (a partial result: no summary.json), say what and where it is
    on stderr, and exit with `code`."""
    folder.publish()
    lines = [message]
    lines.append(f"The partial result is saved in {', '.join(saved)}." if saved
                 else "Nothing was saved.")
    if resume:
        lines.append(f"Continue with {resume}.")
    print("\n".join(lines), file=sys.stderr)
    raise SystemExit(code)


def exit_code(summary: Mapping[str, object], require_success: float | None) -> int:
    """Non-zero when nothing was won or the closed loop fell short of `require_success`."""
    if number(summary["winning_states"]) <= number(summary["target_states"]):
        print("FAILED: the winning set is no larger than the target", file=sys.stderr)
        return 2
    rate = section(summary["closed_loop"])["success_rate"]
    if require_success is not None and number(rate) < require_success:
        print(f"FAILED: closed-loop success rate {rate:.3f} < required {require_success}",
              file=sys.stderr)
        return 3
    return 0


def run_main(main: Callable[[], int]) -> int:
    """Run a program's `main`: a redax or environment error (a corrupt file, a point outside
    a space, a bad flag value) is printed as one clear line with exit code 1, an interrupt
    gives 130, an allocation numpy cannot make `EXIT_MEMORY`; anything else is a bug and keeps
    its traceback."""
    try:
        return main()
    except (RedaxError, EnvInputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted: the result is partial, and none of it was written to --out",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    except MemoryError as exc:  # numpy: CUDD's cap is handled where it can be hit
        print(f"error: out of memory: {exc} Use fewer bits (or a smaller grid).",
              file=sys.stderr)
        return EXIT_MEMORY
