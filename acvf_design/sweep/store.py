"""The SQLite store of a sweep: one row per finished case, one transaction per case, what a rerun resumes from.

WAL journal and ``synchronous = NORMAL``; only a run's coordinating process writes (never its workers), so
``kill -9`` at any moment loses at most the cases in flight and never leaves a half-written row. (In WAL mode
NORMAL makes a commit durable against the death of the process, which is what a killed sweep needs; only a
power cut or an operating-system crash can lose the last commits, never the file's consistency. FULL would
add one ``fsync`` per case, which can take longer than computing the case.)

**Claims.** Several runs may share a store. Before computing, a run claims the cases it lacks in the
``claims`` table (case key, run id, process id, host, time claimed, lease expiry), in one transaction; it
takes only cases that are unclaimed, whose lease has expired, or whose claimant is a dead process on this
host. Storing a case releases its claim in the same transaction; a run releases the rest when it ends or
is interrupted, and renews its leases while it runs (:class:`LeaseKeeper`). A run killed with ``kill -9``
leaves its claims behind: a run on the same host takes them over at once (the process is gone), a run on
another host once the lease (:data:`LEASE_S`) expires.

**Export.** The stored cases of a configuration, flattened into one row per case (parameters, then
results as ``metrics.settled_fraction`` ...), are written as CSV or Parquet (:func:`export_sweep`).
Parquet needs ``pyarrow`` (the optional ``parquet`` extra), imported only when a Parquet file is written.
"""

from __future__ import annotations

import csv
import io
import json
import os
import socket
import sqlite3
import threading
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from acvf_design.errors import ConfigError, ParameterError
from acvf_design.fileio import atomic_write_bytes, atomic_write_text, pid_alive
from acvf_design.sweep.config import SCHEMA, Case, SweepConfig, plan
from acvf_design.version import __version__

#: Seconds a claim holds without renewal; a live run renews its claims every :data:`RENEW_S`.
LEASE_S = 300.0
RENEW_S = 30.0


class SweepStore:
    """The SQLite store of a sweep: one row per finished case, keyed by the case key.

    WAL journal, ``synchronous = NORMAL``, one transaction per case written; only the coordinating
    process writes. Open it as a context manager.

    Parameters
    ----------
    path
        The store's file (created, with its folder, if missing), or ``":memory:"``.

    Raises
    ------
    ConfigError
        When the file cannot be opened as a SQLite database.

    Examples
    --------
    >>> with SweepStore(":memory:") as db:
    ...     db.done_keys(["0123"]), db.integrity()
    (set(), 'ok')
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        try:
            if self.path.parent and not self.path.parent.exists():
                self.path.parent.mkdir(parents=True, exist_ok=True)
            self.db = sqlite3.connect(str(self.path), timeout=30.0, isolation_level=None)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")
            self.db.execute("PRAGMA busy_timeout=30000")
            self.db.executescript(
                """
                CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
                CREATE TABLE IF NOT EXISTS cases (
                    key TEXT PRIMARY KEY,
                    spec TEXT NOT NULL,
                    label TEXT NOT NULL,
                    status TEXT NOT NULL,
                    error TEXT,
                    result TEXT,
                    seconds REAL,
                    worker TEXT,
                    run_id TEXT,
                    finished_at REAL
                );
                CREATE TABLE IF NOT EXISTS runs (
                    run_id TEXT PRIMARY KEY,
                    started_at REAL,
                    finished_at REAL,
                    config_hash TEXT,
                    config TEXT,
                    scheduler TEXT,
                    cases_total INTEGER,
                    cases_computed INTEGER,
                    version TEXT
                );
                CREATE TABLE IF NOT EXISTS claims (
                    key TEXT PRIMARY KEY,
                    run_id TEXT NOT NULL,
                    pid INTEGER NOT NULL,
                    host TEXT NOT NULL,
                    claimed_at REAL NOT NULL,
                    expires_at REAL NOT NULL
                );
                """
            )
            columns = {row[1] for row in self.db.execute("PRAGMA table_info(runs)")}
            for name, kind in (("cases_attempted", "INTEGER"), ("pid", "INTEGER"), ("host", "TEXT")):
                if name not in columns:  # a store written before claims: add the columns
                    self.db.execute(f"ALTER TABLE runs ADD COLUMN {name} {kind}")
            self.db.execute("INSERT OR IGNORE INTO meta (name, value) VALUES ('schema', ?)", (str(SCHEMA),))
        except sqlite3.DatabaseError as exc:
            raise ConfigError(f"cannot open the sweep store {self.path}: {exc}") from None

    def __enter__(self) -> SweepStore:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        self.db.close()

    def done_keys(self, keys: Iterable[str]) -> set[str]:
        """The subset of ``keys`` that is in the store.

        Parameters
        ----------
        keys
            Case keys.

        Returns
        -------
        set of str
            Those stored (results and user errors).
        """
        wanted = list(keys)
        found: set[str] = set()
        for i in range(0, len(wanted), 500):
            part = wanted[i : i + 500]
            rows = self.db.execute(f"SELECT key FROM cases WHERE key IN ({','.join('?' * len(part))})", part)
            found.update(row[0] for row in rows)
        return found

    def write(self, case: Case, outcome: Mapping[str, Any], run_id: str) -> bool:
        """Store one finished case in its own transaction, releasing this run's claim on it.

        Parameters
        ----------
        case
            The case.
        outcome
            Its outcome (:func:`acvf_design.sweep.compute.compute_batch`).
        run_id
            The run that computed it.

        Returns
        -------
        bool
            False if the case was already stored (the row is then left as it was).
        """
        with self._transaction():
            cursor = self.db.execute(
                "INSERT INTO cases (key, spec, label, status, error, result, seconds, worker, run_id, finished_at) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT(key) DO NOTHING",
                (
                    case.key,
                    json.dumps(case.spec, sort_keys=True, allow_nan=False),
                    json.dumps(case.label, sort_keys=True),
                    outcome["status"],
                    outcome.get("error"),
                    json.dumps(outcome.get("result"), allow_nan=False) if outcome.get("result") is not None else None,
                    outcome.get("seconds"),
                    outcome.get("worker"),
                    run_id,
                    time.time(),
                ),
            )
            self.db.execute("DELETE FROM claims WHERE key = ? AND run_id = ?", (case.key, run_id))
            return cursor.rowcount == 1

    def claim(self, keys: Iterable[str], run_id: str, lease_s: float = LEASE_S) -> tuple[set[str], dict[str, dict[str, Any]]]:
        """Claim the cases of ``keys`` that are neither stored nor held by another live run, in one transaction.

        A claim is taken over when its lease has expired or its process is dead on this host.

        Parameters
        ----------
        keys
            The keys of the cases this run would compute.
        run_id
            This run's id.
        lease_s
            Seconds until the new claims expire unless renewed (:meth:`renew`).

        Returns
        -------
        tuple of (set of str, dict)
            The keys this run now holds (not yet stored), and for each key held by another run its claim
            (``run_id``, ``pid``, ``host``, ``expires_at``).
        """
        wanted = list(dict.fromkeys(keys))
        host, pid, now = socket.gethostname(), os.getpid(), time.time()
        mine: set[str] = set()
        others: dict[str, dict[str, Any]] = {}
        with self._transaction():
            for i in range(0, len(wanted), 500):
                part = wanted[i : i + 500]
                marks = ",".join("?" * len(part))
                stored = {row[0] for row in self.db.execute(f"SELECT key FROM cases WHERE key IN ({marks})", part)}
                held = {
                    row[0]: {"run_id": row[1], "pid": row[2], "host": row[3], "expires_at": row[4]}
                    for row in self.db.execute(f"SELECT key, run_id, pid, host, expires_at FROM claims WHERE key IN ({marks})", part)
                }
                for key in part:
                    if key in stored:
                        continue
                    other = held.get(key)
                    if other is not None and other["run_id"] != run_id and not _stale(other, host, now):
                        others[key] = other
                        continue
                    self.db.execute(
                        "INSERT OR REPLACE INTO claims (key, run_id, pid, host, claimed_at, expires_at) VALUES (?, ?, ?, ?, ?, ?)",
                        (key, run_id, pid, host, now, now + lease_s),
                    )
                    mine.add(key)
        return mine, others

    def renew(self, run_id: str, lease_s: float = LEASE_S) -> None:
        """Extend every claim of ``run_id`` to ``lease_s`` seconds from now.

        Parameters
        ----------
        run_id
            The run whose claims are renewed.
        lease_s
            Seconds from now the claims expire.
        """
        with self._transaction():
            self.db.execute("UPDATE claims SET expires_at = ? WHERE run_id = ?", (time.time() + lease_s, run_id))

    def release(self, run_id: str) -> int:
        """Drop every claim of ``run_id`` (its unstored cases become free for other runs).

        Parameters
        ----------
        run_id
            The run whose claims are dropped.

        Returns
        -------
        int
            The number of claims dropped.
        """
        with self._transaction():
            return int(self.db.execute("DELETE FROM claims WHERE run_id = ?", (run_id,)).rowcount)

    def start_run(self, run_id: str, cfg: SweepConfig, scheduler: str, total: int) -> None:
        """Record the start of a run (with its process id and host).

        Parameters
        ----------
        run_id
            The run's id.
        cfg
            Its configuration (its digest and canonical form are recorded).
        scheduler
            Where the cases run, in words.
        total
            Cases of the plan.
        """
        with self._transaction():
            self.db.execute(
                "INSERT INTO runs (run_id, started_at, config_hash, config, scheduler, cases_total, cases_computed, version, "
                "cases_attempted, pid, host) VALUES (?, ?, ?, ?, ?, ?, 0, ?, 0, ?, ?)",
                (
                    run_id,
                    time.time(),
                    cfg.digest(),
                    json.dumps(cfg.canonical(), sort_keys=True),
                    scheduler,
                    total,
                    __version__,
                    os.getpid(),
                    socket.gethostname(),
                ),
            )

    def finish_run(self, run_id: str, computed: int, attempted: int | None = None) -> None:
        """Record the end of a run.

        Parameters
        ----------
        run_id
            The run's id.
        computed
            Cases it stored.
        attempted
            Cases it computed (stored, errors and crashes); ``None`` for ``computed``.
        """
        with self._transaction():
            self.db.execute(
                "UPDATE runs SET finished_at = ?, cases_computed = ?, cases_attempted = ? WHERE run_id = ?",
                (time.time(), computed, computed if attempted is None else attempted, run_id),
            )

    def rows(self, keys: Iterable[str] | None = None) -> list[dict[str, Any]]:
        """Stored cases as dicts with parsed spec, label and result.

        Parameters
        ----------
        keys
            The cases wanted, in that order (those not stored are left out); ``None`` for every case, in
            the order they were stored.

        Returns
        -------
        list of dict
            ``key, spec, label, status, error, result, seconds, worker, run_id`` per case.
        """
        if keys is None:
            cursor = self.db.execute("SELECT key, spec, label, status, error, result, seconds, worker, run_id FROM cases ORDER BY rowid")
            raw = list(cursor)
        else:
            order = list(keys)
            by_key = {}
            for i in range(0, len(order), 500):
                part = order[i : i + 500]
                cursor = self.db.execute(
                    "SELECT key, spec, label, status, error, result, seconds, worker, run_id FROM cases "
                    f"WHERE key IN ({','.join('?' * len(part))})",
                    part,
                )
                by_key.update({row[0]: row for row in cursor})
            raw = [by_key[k] for k in order if k in by_key]
        out = []
        for key, spec, label, status, error, result, seconds, worker, run_id in raw:
            out.append(
                {
                    "key": key,
                    "spec": json.loads(spec),
                    "label": json.loads(label),
                    "status": status,
                    "error": error,
                    "result": json.loads(result) if result else None,
                    "seconds": seconds,
                    "worker": worker,
                    "run_id": run_id,
                }
            )
        return out

    def integrity(self) -> str:
        """``PRAGMA integrity_check`` ("ok" when the file is sound)."""
        return str(self.db.execute("PRAGMA integrity_check").fetchone()[0])

    def _transaction(self) -> Any:
        store = self

        class _Tx:
            def __enter__(self) -> None:
                store.db.execute("BEGIN IMMEDIATE")

            def __exit__(self, kind: Any, *rest: Any) -> None:
                store.db.execute("COMMIT" if kind is None else "ROLLBACK")

        return _Tx()


def _stale(claim: Mapping[str, Any], host: str, now: float) -> bool:
    """Whether another run's claim may be taken over: its lease expired, or its process is gone from this host."""
    return float(claim["expires_at"]) < now or (claim["host"] == host and not pid_alive(int(claim["pid"])))


class LeaseKeeper:
    """Renews a run's claims every :data:`RENEW_S` seconds from a thread with its own connection, until :meth:`stop`.

    Parameters
    ----------
    path
        The store's file (nothing is renewed for ``":memory:"``, which no other run can see).
    run_id
        The run whose claims are renewed.
    lease_s, every_s
        The lease given at each renewal, and the time between renewals (s).
    """

    def __init__(self, path: str | os.PathLike[str], run_id: str, lease_s: float = LEASE_S, every_s: float = RENEW_S) -> None:
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if str(path) in ("", ":memory:"):
            return
        self._args = (str(path), run_id, lease_s, every_s)
        self._thread = threading.Thread(target=self._run, name="acvf-sweep-lease", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        path, run_id, lease_s, every_s = self._args
        while not self._stop.wait(every_s):
            try:
                db = sqlite3.connect(path, timeout=30.0, isolation_level=None)
                try:
                    db.execute("UPDATE claims SET expires_at = ? WHERE run_id = ?", (time.time() + lease_s, run_id))
                finally:
                    db.close()
            except sqlite3.Error:  # a busy or vanished store: the next renewal tries again
                continue

    def stop(self) -> None:
        """Stop renewing (the run then releases its claims)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)


# ---- export: the stored cases flattened, one row per case ----

#: File suffixes written as Parquet.
PARQUET_SUFFIXES = (".parquet", ".pq")


def require_parquet() -> None:
    """Check that Parquet can be written (``pyarrow`` is installed), before a run whose export needs it.

    Raises
    ------
    ConfigError
        When ``pyarrow`` is missing.
    """
    import importlib.util

    if importlib.util.find_spec("pyarrow") is None:
        raise ConfigError("a Parquet export needs pyarrow (pip install pyarrow, or the acvf-design[parquet] extra)")


def flatten_row(row: Mapping[str, Any]) -> dict[str, Any]:
    """One stored case as flat columns: key, status, parameters, then results (``metrics.settled_fraction`` ...).

    Parameters
    ----------
    row
        A row of :meth:`SweepStore.rows`.

    Returns
    -------
    dict
        Column name to value.

    Examples
    --------
    >>> from acvf_design.sweep.config import parse_config, plan
    >>> case = plan(parse_config("[parameters]\\nk = 0.12\\n"))[0]
    >>> row = {"key": case.key, "status": "ok", "error": None, "spec": case.spec, "label": case.label,
    ...        "seconds": 0.5, "worker": "host:1", "result": {"metrics": {"settled_fraction": 1.0}}}
    >>> flat = flatten_row(row)
    >>> flat["law"], flat["k"], flat["initial_conditions"], flat["metrics.settled_fraction"]
    ('proposed', 0.12, 'table1', 1.0)
    """
    spec = row["spec"]
    flat: dict[str, Any] = {
        "key": row["key"],
        "status": row["status"],
        "error": row["error"],
        "path": spec["path"],
        "law": spec["law"],
        **{name: value for name, value in spec["params"].items()},
        "mu": spec.get("mu"),
        "airspeed": spec["airspeed"],
        "wind_speed": spec["wind_speed"],
        "wind_direction_deg": spec["wind_direction_deg"],
        "initial_conditions": row["label"].get("initial_conditions"),
        "seconds": row["seconds"],
        "worker": row["worker"],
    }
    for group, values in (row["result"] or {}).items():
        for name, value in values.items():
            flat[f"{group}.{name}"] = value
    return flat


def export_rows(rows: Sequence[Mapping[str, Any]], target: str | os.PathLike[str]) -> Path:
    """Write flattened rows to ``target`` (``.csv`` or ``.parquet``) atomically.

    Parameters
    ----------
    rows
        Rows of :meth:`SweepStore.rows`.
    target
        The file: ``.csv``, or ``.parquet`` / ``.pq`` (needs ``pyarrow``).

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ParameterError
        For another suffix.
    ConfigError
        For Parquet without ``pyarrow``.

    Examples
    --------
    >>> import tempfile
    >>> from acvf_design.sweep.config import parse_config, plan
    >>> case = plan(parse_config("[parameters]\\nk = 0.12\\n"))[0]
    >>> row = {"key": case.key, "status": "error", "error": "ParameterError: ...", "spec": case.spec,
    ...        "label": case.label, "seconds": 0.0, "worker": "host:1", "result": None}
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     written = export_rows([row], Path(folder) / "cases.csv")
    ...     header = written.read_text().splitlines()[0]
    >>> header.split(",")[:5]
    ['key', 'status', 'error', 'path', 'law']
    """
    path = Path(target)
    flat = [flatten_row(r) for r in rows]
    columns: list[str] = []
    for item in flat:
        for name in item:
            if name not in columns:
                columns.append(name)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
        writer.writeheader()
        for item in flat:
            writer.writerow({c: ("" if item.get(c) is None else item.get(c)) for c in columns})
        return atomic_write_text(path, buffer.getvalue())
    if suffix in PARQUET_SUFFIXES:
        require_parquet()
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pylist([{c: item.get(c) for c in columns} for item in flat])
        sink = io.BytesIO()
        pq.write_table(table, sink)
        return atomic_write_bytes(path, sink.getvalue())
    raise ParameterError(f"export file must end in .csv or .parquet, got {path.name!r}")


def export_sweep(cfg: SweepConfig, store: str | os.PathLike[str], target: str | os.PathLike[str]) -> Path:
    """Export the stored cases of ``cfg`` (in plan order) to CSV or Parquet.

    Parameters
    ----------
    cfg
        The configuration whose cases are exported (cases of other configurations in the store are not).
    store
        The store's file.
    target
        The file to write (see :func:`export_rows`).

    Returns
    -------
    pathlib.Path
        The file written.

    Examples
    --------
    >>> import csv, tempfile
    >>> from acvf_design.sweep.config import parse_config
    >>> from acvf_design.sweep.run import run_sweep
    >>> cfg = parse_config("[parameters]\\nk = [0.08, 0.12]\\n[simulation]\\nduration = 1.0\\n")
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     summary = run_sweep(cfg, Path(folder) / "store.sqlite", workers=0)
    ...     written = export_sweep(cfg, Path(folder) / "store.sqlite", Path(folder) / "cases.csv")
    ...     with written.open() as handle:
    ...         table = list(csv.DictReader(handle))
    >>> [(row["k"], row["status"]) for row in table]
    [('0.08', 'ok'), ('0.12', 'ok')]
    """
    with SweepStore(store) as db:
        rows = db.rows(c.key for c in plan(cfg))
    return export_rows(rows, target)


__all__ = ["PARQUET_SUFFIXES", "SweepStore", "export_rows", "export_sweep", "flatten_row"]
