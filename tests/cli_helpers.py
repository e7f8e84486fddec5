"""Helpers of the command-line tests: run ``railsim`` in this process."""

from __future__ import annotations

from railsim.cli.main import main


def run_main(capsys, *argv: str) -> tuple[int, str, str]:
    """``railsim ARGV`` in this process: exit status, stdout, stderr (argparse's SystemExit included)."""
    try:
        rc = main(list(argv))
    except SystemExit as exc:
        rc = exc.code if isinstance(exc.code, int) else 1
    out, err = capsys.readouterr()
    return rc, out, err
