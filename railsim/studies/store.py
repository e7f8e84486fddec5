"""The output directory of a study: one JSON file per finished case, written atomically, read back on a rerun.

Layout of DIR::

    study.json            the study's content and fingerprint (a rerun must match it)
    cases/case_007.json   one record per finished case (ok or failed), see railsim.studies.responses
    results.nc, results.csv, summary.json, report.txt, box_plots.png, level_means.png   (the analysis)

Every file is written to a temporary name in the same directory, flushed to
disk and renamed over its final name (``os.replace``, atomic on POSIX), so a
killed run leaves either the whole record or none; leftover temporaries are
removed when a study opens the directory and are never read as results.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from railsim.atomic import TMP_PREFIX, atomic_write
from railsim.jsonout import dumps
from railsim.studies.spec import StudyError, StudySpec

CASES = "cases"


def case_path(out: Path, number: int) -> Path:
    return Path(out) / CASES / f"case_{number:03d}.json"


class StudyStore:
    """The finished cases of one study in ``out``.

    Opening checks (or writes) ``study.json`` — a directory holding another
    study is refused — and removes temporaries left by a killed run.
    """

    def __init__(self, out: str | Path, spec: StudySpec | None = None) -> None:
        self.out = Path(out)
        meta = self.out / "study.json"
        if spec is None:
            if not meta.is_file():
                raise StudyError(f"{self.out}: not a study directory (no study.json)")
            try:
                self.meta = json.loads(meta.read_text())
            except json.JSONDecodeError as exc:
                raise StudyError(f"{meta}: unreadable ({exc})") from None
            return
        try:
            (self.out / CASES).mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StudyError(f"{self.out}: cannot create the study directory ({exc.strerror})") from None
        wanted = {
            "fingerprint": spec.fingerprint,
            "name": spec.name,
            "source": spec.source,
            "study": spec.as_dict(),
            "display": [{"param": f.param, "label": f.label, "unit": f.unit} for f in spec.factors],
        }
        if meta.is_file():
            try:
                have = json.loads(meta.read_text())
            except json.JSONDecodeError:
                have = {}
            if have.get("fingerprint") != spec.fingerprint:
                raise StudyError(
                    f"{self.out}: holds the results of a different study ({have.get('source') or 'unknown'}); "
                    "use another --out directory"
                )
        else:
            atomic_write(meta, dumps(wanted, indent=2) + "\n")
        self.meta = wanted
        for stale in (self.out / CASES).glob(TMP_PREFIX + "*"):
            stale.unlink(missing_ok=True)

    def records(self) -> dict[int, dict]:
        """The stored records by case number (unreadable files are reported on stderr and skipped)."""
        out = {}
        for p in sorted((self.out / CASES).glob("case_*.json")):
            try:
                rec = json.loads(p.read_text())
                out[int(rec["case"])] = rec
            except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
                print(f"railsim study: {p}: unreadable record skipped ({exc})", file=sys.stderr)
        return out

    def write(self, record: dict) -> Path:
        """Store one finished case atomically."""
        return atomic_write(case_path(self.out, int(record["case"])), dumps(record, indent=1) + "\n")
