"""The SQLite store of a sweep: one row per finished case, one transaction per case, what a rerun resumes from.

WAL journal and ``synchronous = NORMAL``; only the coordinating process writes, so ``kill -9`` at any
moment loses at most the cases in flight and never leaves a half-written row. (In WAL mode NORMAL makes a
commit durable against the death of the process, which is what a killed sweep needs; only a power cut or
an operating-system crash can lose the last commits, never the file's consistency. FULL would add one
``fsync`` per case, about 6 ms each here: longer than computing a case.)
"""

from __future__ import annotations

import json
import os
import sqlite3
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from acvf_design.errors import ConfigError
from acvf_design.sweep.plan import Case
from acvf_design.sweep.schema import SCHEMA, SweepConfig
from acvf_design.version import __version__


class SweepStore:
    """The SQLite store of a sweep: one row per finished case, keyed by the case key.

    WAL journal, ``synchronous = NORMAL``, one transaction per case written; only the coordinating
    process writes. Open it as a context manager.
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
                """
            )
            self.db.execute("INSERT OR IGNORE INTO meta (name, value) VALUES ('schema', ?)", (str(SCHEMA),))
        except sqlite3.DatabaseError as exc:
            raise ConfigError(f"cannot open the sweep store {self.path}: {exc}") from None

    def __enter__(self) -> SweepStore:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        """Close the connection."""
        self.db.close()

    def done_keys(self, keys: Iterable[str]) -> set[str]:
        """The subset of ``keys`` that is in the store."""
        wanted = list(keys)
        found: set[str] = set()
        for i in range(0, len(wanted), 500):
            part = wanted[i : i + 500]
            rows = self.db.execute(f"SELECT key FROM cases WHERE key IN ({','.join('?' * len(part))})", part)
            found.update(row[0] for row in rows)
        return found

    def write(self, case: Case, outcome: Mapping[str, Any], run_id: str) -> bool:
        """Store one finished case in its own transaction; False if it was already there."""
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
            return cursor.rowcount == 1

    def start_run(self, run_id: str, cfg: SweepConfig, scheduler: str, total: int) -> None:
        """Record the start of a run."""
        with self._transaction():
            self.db.execute(
                "INSERT INTO runs (run_id, started_at, config_hash, config, scheduler, cases_total, cases_computed, version) "
                "VALUES (?, ?, ?, ?, ?, ?, 0, ?)",
                (run_id, time.time(), cfg.digest(), json.dumps(cfg.canonical(), sort_keys=True), scheduler, total, __version__),
            )

    def finish_run(self, run_id: str, computed: int) -> None:
        """Record the end of a run."""
        with self._transaction():
            self.db.execute("UPDATE runs SET finished_at = ?, cases_computed = ? WHERE run_id = ?", (time.time(), computed, run_id))

    def rows(self, keys: Iterable[str] | None = None) -> list[dict[str, Any]]:
        """Stored cases (all, or those of ``keys`` in that order) as dicts with parsed spec, label and result."""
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


__all__ = ["SweepStore"]
