"""The batch engine: candidates in chunks over all grasps (threads or Dask), rows written to CSV or
Parquet as they finish (:func:`run_batch`, :func:`run_batch_dask`, :class:`BatchResult`).
"""

from __future__ import annotations

import csv
import io
import os
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..core.rank import DEFAULT_RTOL
from ..io.sanitize import csv_cell
from .candidates import Candidates, _err, _stack, align_candidates
from .fast import DEFAULT_CHUNK, evaluate_fast, precompute, result_columns
from .require import Requirement, parse_require

__all__ = ["run_batch", "run_batch_dask", "BatchResult"]

# ================================================================================================
# Engine: chunks of candidates, all grasps, written as they finish
# ================================================================================================

def _chunk_data(S_list: Sequence[dict], start: int, end: int) -> list:
    """The candidates ``start .. end`` of every grasp: ``[{ns: (positions in the chunk, stack)}]``."""
    out = []
    for per in S_list:
        d = {}
        for ns, (idx, S) in per.items():
            lo, hi = np.searchsorted(idx, [start, end])
            if hi > lo:
                d[ns] = (idx[lo:hi] - start, S[lo:hi])
        out.append(d)
    return out


def _chunk_table(pres: Sequence[dict], data: Sequence[dict], start: int, n: int,
                 names: Sequence[str] | None, requirement: Requirement | None) -> dict:
    """Rows for candidates ``start .. start + n`` and every grasp (candidate-major order).

    ``pres[g]``: ``ns -> BatchPrecomputation`` of grasp g; ``data[g]``: ``ns -> (positions, stack)`` from
    :func:`_chunk_data` (candidates grouped by their number of synergies).
    """
    per = []
    names_r = result_columns(next(iter(pres[0].values())))
    for pg, dg in zip(pres, data):
        cols = {}
        for ns, (pos, S) in dg.items():
            r = evaluate_fast(pg[ns], S)
            for c in names_r:
                if c not in cols:
                    cols[c] = np.zeros(n, dtype=r[c].dtype)
                cols[c][pos] = r[c]
        per.append(cols)
    G = len(pres)
    cols: dict = {"candidate": np.repeat(np.arange(start, start + n), G)}
    if names is not None:
        cols["name"] = np.repeat(np.asarray(names, dtype=object), G)
    cols["grasp"] = np.tile(np.array([next(iter(p.values())).name for p in pres], dtype=object), n)
    for c in names_r:
        cols[c] = np.stack([r[c] for r in per], axis=1).reshape(-1)
    cols["pass"] = requirement(cols) if requirement is not None else np.ones(n * G, dtype=bool)
    return cols


def _fmt(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def _cell(v) -> str:
    """A CSV cell: numbers as :func:`_fmt`, text neutralised against spreadsheet formulas
    (:func:`graspkit.io.sanitize.csv_cell`: names such as ``=HYPERLINK(...)`` get a leading ``'``)."""
    if isinstance(v, (str, np.str_)):
        return csv_cell(v)
    return _fmt(v)


class TableWriter:
    """Writes result chunks to ``.csv`` (appended, flushed and synced per chunk) or ``.parquet``
    (pyarrow), through a :class:`graspkit.io.output.LockedOutput`.

    ``out``: a path (locked and truncated here: library use, after the caller has checked its
    inputs), a :class:`~graspkit.io.output.LockedOutput` already locked by the caller (the CLI
    locks after loading every input, and this writer truncates it), ``-`` (standard output, CSV
    only) or None (nothing written).
    """

    def __init__(self, out, inputs=None):
        from ..io.output import LockedOutput, check_output

        self.path = None if out is None else Path(out.name if isinstance(out, LockedOutput) else out)
        self.rows = 0
        self._pq = None
        self._header = None
        self._own = False
        self.out = None
        if out is None:
            return
        kind = out.kind if isinstance(out, LockedOutput) else check_output(out, inputs)
        suf = self.path.suffix.lower()
        if kind in ("stdout", "device"):
            self.kind = "csv"
        elif suf == ".parquet":
            try:
                import pyarrow  # noqa: F401
                import pyarrow.parquet  # noqa: F401
            except ImportError:
                raise _err("parquet output needs pyarrow (pip install pyarrow), or write .csv", self.path,
                           "--out") from None
            self.kind = "parquet"
        elif suf in (".csv", ".txt"):
            self.kind = "csv"
        else:
            raise _err(f"unknown output type {suf!r}; use .csv or .parquet", self.path, "--out")
        if isinstance(out, LockedOutput):
            self.out = out
        else:
            self.out, self._own = LockedOutput(out, inputs), True
        self.out.start()                                   # truncate: a new run, a new table

    def write(self, cols: Mapping[str, np.ndarray]) -> None:
        if self.out is None:
            self.rows += len(cols["candidate"])
            return
        n = len(cols["candidate"])
        if self.kind == "csv":
            buf = io.StringIO()
            w = csv.writer(buf, lineterminator="\n")
            if self._header is None:
                self._header = list(cols)
                w.writerow(self._header)
            arrays = [cols[c] for c in self._header]
            for i in range(n):
                w.writerow([_cell(a[i]) for a in arrays])
            self.out.write(buf.getvalue())
        else:
            import pyarrow as pa
            import pyarrow.parquet as pq
            table = pa.table({c: (v.astype(str) if v.dtype == object else v) for c, v in cols.items()})
            if self._pq is None:
                self._fh = self.out.fileobj()
                self._pq = pq.ParquetWriter(self._fh, table.schema)
            self._pq.write_table(table)
        self.rows += n

    def close(self) -> None:
        if self._pq is not None:
            self._pq.close()
            self._pq = None
            self._fh.close()
        if self._own and self.out is not None:
            self.out.close()
            self.out = None


@dataclass
class BatchResult:
    """The whole table (column arrays, candidate-major rows) and run statistics."""

    columns: dict
    grasps: tuple
    n_candidates: int
    elapsed: float
    engine: str
    out: str | None = None
    requirement: str | None = None

    @property
    def n_rows(self) -> int:
        return len(self.columns["candidate"]) if self.columns else 0

    def rows(self) -> list[dict]:
        keys = list(self.columns)
        return [{k: self.columns[k][i] for k in keys} for i in range(self.n_rows)]

    def grasp_rows(self, grasp: str) -> dict:
        sel = self.columns["grasp"] == grasp
        return {k: v[sel] for k, v in self.columns.items()}

    def to_dict(self) -> dict:
        """Run statistics and the table as column lists."""
        return {"grasps": list(self.grasps), "n_candidates": self.n_candidates, "n_rows": self.n_rows,
                "elapsed": self.elapsed, "engine": self.engine, "out": self.out, "requirement": self.requirement,
                "columns": {k: np.asarray(v).tolist() for k, v in self.columns.items()}}


def _concat(chunks: list[dict]) -> dict:
    if not chunks:
        return {}
    return {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}


def _progress(total: int, enabled: bool | None):
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    console = Console(stderr=True)
    disable = (not console.is_terminal) if enabled is None else (not enabled)
    return Progress(TextColumn("[bold]batch"), BarColumn(), MofNCompleteColumn(), TextColumn("candidates"),
                    TimeRemainingColumn(), console=console, disable=disable, transient=False)


def _prepare(grasps, cands: Candidates, rtol: float | None):
    """Per grasp: ``{ns: precompute}`` and ``{ns: (candidate indices, stack in its joint order)}``."""
    if isinstance(grasps, Mapping):
        grasps = list(grasps.items())
    pres, S_list, seen = [], [], set()
    widths = cands.by_width()
    for item in grasps:
        name, lin, g_rtol, friction = (*item, None, None)[:4]
        if name in seen:
            raise _err(f"two grasps are named {name!r}", None)
        seen.add(name)
        p, d = {}, {}
        for ns, (idx, S) in widths.items():
            A = align_candidates(Candidates(S, cands.joint_names, source=cands.source), lin.joint_names, name)
            p[ns] = precompute(lin, ns, Ks=cands.Ks, name=name,
                               rtol=rtol if rtol is not None else (g_rtol or DEFAULT_RTOL))
            if friction is not None:
                p[ns] = replace(p[ns], friction=friction)
            d[ns] = (idx, np.ascontiguousarray(A))
        pres.append(p)
        S_list.append(d)
    return pres, S_list


#: the precomputation and requirement of a worker process of :func:`_worker_pool`
_WORKER_STATE: tuple | None = None


def _worker_init(pres, requirement) -> None:
    global _WORKER_STATE
    _WORKER_STATE = (pres, requirement)


def _worker_chunk(data, start: int, n: int, names) -> dict:
    """:func:`_chunk_table` in a worker process, on the precomputation it was started with."""
    pres, requirement = _WORKER_STATE
    return _chunk_table(pres, data, start, n, names, requirement)


def _worker_pool(n: int, pres, requirement):
    """A pool of ``n`` worker processes holding ``pres`` and ``requirement``, started now.

    Forked where the platform has ``fork`` (Linux): the workers inherit the precomputation instead
    of receiving it pickled, and start in milliseconds; elsewhere spawned (each imports graspkit and
    receives the precomputation once). Started before the caller's progress-bar thread exists, so
    no other thread of this process is forked mid-operation."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    pool = ProcessPoolExecutor(n, mp_context=mp.get_context(method), initializer=_worker_init,
                               initargs=(pres, requirement))
    for f in [pool.submit(os.getpid) for _ in range(n)]:   # launch the workers (fork: all at once)
        f.result()
    return pool


def run_batch(grasps, cands: Candidates | np.ndarray, *, out=None, require: str | Requirement | None = None,
              chunk: int = DEFAULT_CHUNK, rtol: float | None = None, progress: bool | None = None,
              client=None, keep: bool = True, threads: int | None = None,
              processes: int | None = None) -> BatchResult:
    """Evaluate every candidate on every grasp with the fast path; write chunks as they finish.

    Args:
        grasps: ``{name: Linearization}`` or a sequence of ``(name, Linearization[, rtol])``.
        cands: :class:`Candidates` (or a stack N x nq x ns in every grasp's joint order).
        out: ``.csv`` / ``.parquet`` path (or ``-``, or a locked :class:`~graspkit.io.output.LockedOutput`),
            or None (table kept in memory only); truncated only after every candidate is checked
            against every grasp.
        require: ``--require`` expression (string or parsed); sets the ``pass`` column.
        chunk: candidates per chunk (one task per chunk with Dask).
        client: a ``dask.distributed.Client``: chunks run on its cluster (same table).
        progress: show a rich progress bar (default: when stderr is a terminal).
        keep: keep the whole table in memory (``BatchResult.columns``).
        threads: local engine only: chunks evaluated by this many threads (default: CPU count, at
            most 4; the batched LAPACK calls release the GIL). Rows are written in order either way.
        processes: local engine only: chunks evaluated by this many worker processes instead of
            threads (:func:`_worker_pool`: forked where the platform allows, so the precomputation is
            inherited, not sent). A chunk's many small numpy calls hold the GIL, so threads add
            little; processes scale with the cores. Same rows (a row does not depend on its chunk).
    """
    t0 = time.perf_counter()
    if not isinstance(cands, Candidates):
        cands = Candidates(_stack(cands, None))
    req = parse_require(require) if isinstance(require, (str, type(None))) else require
    pres, S_list = _prepare(grasps, cands, rtol)      # every check before the output is truncated
    writer = TableWriter(out)
    N = cands.n
    chunk = max(1, int(chunk))
    starts = list(range(0, N, chunk))
    names = cands.names
    done: list[dict] = []

    def emit(cols, bar, task):
        writer.write(cols)
        if keep:
            done.append(cols)
        bar.advance(task, len(cols["candidate"]) // max(1, len(pres)))

    def piece(s):
        """The arguments of chunk ``s`` after the precomputation: data, start, size, names."""
        e = min(N, s + chunk)
        return _chunk_data(S_list, s, e), s, e - s, None if names is None else names[s:e]

    pool = None
    try:
        nproc = 1 if client is not None or len(starts) < 2 else max(1, int(processes or 1))
        if nproc > 1:
            pool = _worker_pool(nproc, pres, req)   # before the progress bar's thread exists
        with _progress(N, progress) as bar:
            task = bar.add_task("batch", total=N)
            if client is None:
                job = lambda s: _chunk_table(pres, *piece(s), req)  # noqa: E731
                nthreads = max(1, int(threads if threads is not None else min(os.cpu_count() or 1, 4)))
                if pool is not None:
                    submit = lambda ex, s: ex.submit(_worker_chunk, *piece(s))  # noqa: E731
                    width = nproc
                elif nthreads > 1 and len(starts) > 1:     # numpy's LAPACK loops release the GIL
                    from concurrent.futures import ThreadPoolExecutor
                    pool, width = ThreadPoolExecutor(nthreads), nthreads
                    submit = lambda ex, s: ex.submit(job, s)  # noqa: E731
                if pool is None:
                    for s in starts:
                        emit(job(s), bar, task)
                else:
                    with pool:
                        window = []
                        for s in starts:                    # bounded look-ahead, written in order
                            window.append(submit(pool, s))
                            if len(window) > 2 * width:
                                emit(window.pop(0).result(), bar, task)
                        for f in window:
                            emit(f.result(), bar, task)
            else:
                from distributed import as_completed
                pres_f = client.scatter(pres, broadcast=True)
                futs = {}
                for i, s in enumerate(starts):
                    data, start, n, chunk_names = piece(s)
                    f = client.submit(_chunk_table, pres_f, data, start, n, chunk_names, req, pure=False)
                    futs[f] = i
                pending, nxt = {}, 0
                for f in as_completed(list(futs)):
                    pending[futs[f]] = f.result()
                    f.release()
                    while nxt in pending:                      # write in order, as soon as contiguous
                        emit(pending.pop(nxt), bar, task)
                        nxt += 1
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
        writer.close()
    engine = "local" if client is None else "dask"
    return BatchResult(_concat(done), tuple(next(iter(p.values())).name for p in pres), N,
                       time.perf_counter() - t0, engine,
                       None if out is None else str(getattr(out, "name", out)), None if req is None else req.text)


def dask_client(workers: int | None = None, scheduler: str | None = None):
    """A ``dask.distributed.Client``: to ``scheduler`` if given, else a LocalCluster of ``workers``
    threads in this process (``processes=False``; fits a small machine). Close it after use."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise _err("the Dask engine needs dask[distributed]: pip install graspkit[dask]", None) from None
    if scheduler:
        return Client(scheduler)
    n = max(1, int(workers or 1))
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=False, dashboard_address=None)
    return Client(cluster)


def close_client(client) -> None:
    """Close a client made by :func:`dask_client` (and its LocalCluster, if it made one)."""
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def run_batch_dask(grasps, cands, *, workers: int | None = None, scheduler: str | None = None, **kw) -> BatchResult:
    """:func:`run_batch` on a Dask cluster (``scheduler`` address, or a LocalCluster of ``workers``)."""
    client = dask_client(workers, scheduler)
    try:
        return run_batch(grasps, cands, client=client, **kw)
    finally:
        close_client(client)


