"""Run a study's pending cases on a local process pool or a Dask cluster, storing each as it finishes.

In: a :class:`~railsim.studies.spec.StudySpec`, an output directory and the
execution choice: ``workers`` local processes (default: the number of cores)
or a Dask scheduler address (``tcp://HOST:PORT``, ``distributed.Client``).
Out: :class:`StudyRun` — every case's record (stored and new), how many were
computed and how many reused, and the analysis.

The cases are independent, so they go to the workers as plain data (the
study's content and the case): each worker builds or loads the compiled
vehicle from its own cache (:mod:`railsim.studies.responses`); nothing
compiled is pickled.  The parent writes every record as soon as its case
finishes (:class:`~railsim.studies.store.StudyStore`, atomic), so killing the
run loses at most the cases in flight, and a rerun with the same directory
computes only the cases not yet stored.  Progress (cases done out of total,
and the ETA) goes to stderr.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from railsim.errors import InputError
from railsim.studies.responses import run_case
from railsim.studies.spec import StudyError, StudySpec, check_study
from railsim.studies.store import StudyStore


@dataclass
class StudyRun:
    """The result of :func:`run_study`: records by case number and the counts."""

    spec: StudySpec
    out: Path
    records: list[dict]
    computed: int
    reused: int
    wall_s: float = 0.0
    executor: str = ""


class _Progress:
    """Cases done out of total, and the ETA from the throughput so far (which already counts the workers)."""

    def __init__(self, total: int, reused: int, enabled: bool) -> None:
        self.total, self.done, self.enabled = total, reused, enabled
        self.start = time.perf_counter()
        self.computed = 0

    def tick(self, record: dict) -> None:
        self.done += 1
        self.computed += 1
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        left = self.total - self.done
        eta = elapsed / self.computed * left if self.computed else float("nan")
        status = "ok" if record["status"] == "ok" else f"FAILED ({record['error']})"
        value = f"{record['response']:.4g} {record.get('unit', '')}" if record["response"] is not None else "-"
        sys.stderr.write(
            f"study: {self.done}/{self.total} cases done, case {record['case']}: {value} {status}; "
            f"ETA {_duration(eta)}\n"
        )
        sys.stderr.flush()


def _duration(seconds: float) -> str:
    if seconds != seconds:
        return "?"
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.1f} min"


def _local(study: dict, cases: list[dict], workers: int):
    """Records as they finish from a local pool of ``workers`` processes (spawned: a clean interpreter each)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("spawn"), initializer=_ignore_sigint
    )
    try:
        futures = [pool.submit(run_case, study, c) for c in cases]
        for f in as_completed(futures):
            yield f.result()
    except BaseException:  # SIGINT/SIGTERM in the parent, or the caller stopped: end the workers now
        for process in list(getattr(pool, "_processes", {}).values()):
            process.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


def _ignore_sigint() -> None:
    """Workers leave Ctrl-C to the parent, which stores what is finished and stops them (no worker tracebacks),
    and run their ensembles on one thread each (the pool's processes already share the cores:
    :func:`railsim.running.ensemble.default_threads`)."""
    import os
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("RAILSIM_THREADS", "1")


#: How long connecting to a Dask scheduler may take before the study is refused [s].
CONNECT_TIMEOUT_S = 20


def _dask_client(scheduler):
    """``(client, own)``: a client of the Dask ``scheduler`` (an address, connected now) or the client given.

    Called before anything is written, so that a bad address or a scheduler
    that does not answer leaves no study directory behind.
    """
    import distributed

    if not isinstance(scheduler, str):
        return scheduler, False
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, location = parse_address(scheduler, strict=False)
        if scheme in ("tcp", "tls"):
            parse_host_port(location)
    except (ValueError, TypeError) as exc:
        raise StudyError(f"--scheduler {scheduler!r}: {exc}; expected an address such as tcp://HOST:8786") from None
    try:
        client = distributed.Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
    except (OSError, TimeoutError) as exc:
        raise StudyError(f"--scheduler {scheduler}: no Dask scheduler answered ({exc})") from None
    return client, True


def _dask(study: dict, cases: list[dict], client):
    """Records as they finish from a Dask cluster (a connected ``distributed.Client``)."""
    import distributed

    futures = client.map(run_case, [study] * len(cases), cases, pure=False)
    for f in distributed.as_completed(futures):
        yield f.result()


def check_expression_names(spec: StudySpec) -> None:
    """Refuse an expression response that names a signal the study's vehicle does not have, before any case runs.

    The vehicle is loaded here as the workers load it (:mod:`railsim.studies.responses`); its
    output channels, states, ``t`` and parameters are the names an expression may use.
    """
    if spec.response != "expression":
        return
    from railsim.studies.expressions import SignalExpression
    from railsim.studies.responses import _vehicle

    model = _vehicle(spec.aero, spec.contact, spec.track, spec.vehicle_spec)
    try:
        SignalExpression.parse(
            spec.response_spec.fields["expr"],
            series=["t", *model.state_names, *model.output_names],
            scalars=model.param_names,
            where=f"{spec.source or '<study>'}: [study] response expr",
        )
    except InputError as exc:
        raise StudyError(str(exc)) from None


def run_study(
    spec: StudySpec,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler=None,
    retry_failed: bool = False,
    only=None,
    progress: bool = True,
) -> StudyRun:
    """Compute the study's cases not yet in ``out`` and store each one as it finishes.

    Besides the design's cases (numbered from 1) the nominal vehicle is case 0
    (every factor at its default), the reference of the paper's variation range.

    Parameters
    ----------
    spec : StudySpec
        The study, checked (:func:`~railsim.studies.spec.check_study`) before the directory is created.
    out : path
        Output directory (created; a directory of another study is refused).
    workers : int, optional
        Local worker processes (default: the number of cores); 0: one case after
        the other in this process (a notebook, or a script without an
        ``if __name__ == "__main__"`` guard, which the spawned workers would run again).
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (``tcp://HOST:PORT``) or client: run there instead.
    retry_failed : bool
        Also recompute the cases stored as failed.
    only : sequence of int, optional
        Compute only these case numbers (0 is the nominal vehicle); the others stay as stored.
    progress : bool
        Cases done, total and ETA on stderr.
    """
    if workers is not None and scheduler is not None:
        raise StudyError("give either workers or a scheduler, not both")
    if workers is not None and workers < 0:
        raise StudyError(f"workers must be at least 1 (or 0: in this process), got {workers}")
    check_study(spec)  # a study no case could run is refused before anything is written
    check_expression_names(spec)
    client, own_client = _dask_client(scheduler) if scheduler is not None else (None, False)
    try:
        return _run(spec, out, workers, scheduler, client, retry_failed, only, progress)
    finally:
        if own_client:
            client.close()


def _run(spec: StudySpec, out, workers, scheduler, client, retry_failed: bool, only, progress: bool) -> StudyRun:
    """:func:`run_study` once the study is checked and the Dask ``client`` (if any) connected."""
    start = time.perf_counter()
    cases = [spec.nominal_case(), *spec.cases()]
    if only is not None:  # checked before the directory is made
        wanted = {int(k) for k in only}
        unknown = wanted - {c.number for c in cases}
        if unknown:
            shown = sorted(unknown)[:5]
            raise StudyError(f"no case(s) {shown} in the study (cases 0 to {len(cases) - 1})")
        cases = [c for c in cases if c.number in wanted]
    store = StudyStore(out, spec)
    stored = store.records()
    pending = [c for c in cases if c.number not in stored or (retry_failed and stored[c.number]["status"] != "ok")]
    reused = len(cases) - len(pending)
    n = (os.cpu_count() or 1) if workers is None else workers
    executor = (
        f"dask {scheduler}"
        if scheduler is not None
        else "this process"
        if n == 0
        else f"local pool of {min(n, max(1, len(pending)))}"
    )
    if progress:
        sys.stderr.write(f"study: {len(cases)} cases, {reused} stored, {len(pending)} to compute on {executor}\n")
    study = spec.as_dict()
    todo = [c.as_dict() for c in pending]
    bar = _Progress(len(cases), reused, progress)
    if todo:
        if client is not None:
            results = _dask(study, todo, client)
        elif n == 0:
            results = (run_case(study, c) for c in todo)
        else:
            results = _local(study, todo, min(n, len(todo)))
        for record in results:
            store.write(record)
            stored[record["case"]] = record
            bar.tick(record)
    return StudyRun(
        spec=spec,
        out=Path(out),
        records=[stored[c.number] for c in cases if c.number in stored],
        computed=len(todo),
        reused=reused,
        wall_s=time.perf_counter() - start,
        executor=executor,
    )
