"""The persistent memory store: one SQLite file in WAL mode.

Durability: every write is a transaction; with WAL a killed process loses
nothing that was committed (``synchronous=NORMAL``, the default, may lose the
last transactions on power loss; ``FULL`` syncs each commit). The schema
version lives in ``PRAGMA user_version`` and is migrated forward in
transactions. A file that is not an omniact store, is corrupt, or was
written by a newer version raises a :class:`MemoryStoreError` and is never
replaced or modified.
"""

from __future__ import annotations

import json
import logging
import os
import sqlite3
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator, Optional, Union

from .records import Category, EventRecord, ReflectionKind, ReflectionRecord, SummaryRecord
from .store import MemoryStoreCorruptError, MemoryStoreError, MemoryStoreVersionError

__all__ = ["APPLICATION_ID", "MIGRATIONS", "SCHEMA_VERSION", "SQLiteStore"]

APPLICATION_ID = 0x4F4D4E4D  # "OMNM": marks the file as an omniact memory store
_HEADER = b"SQLite format 3\x00"

# MIGRATIONS[i] takes the schema from version i to i + 1. Append only.
MIGRATIONS: tuple[tuple[str, ...], ...] = (
    (
        """CREATE TABLE events (
            id INTEGER PRIMARY KEY, ts REAL NOT NULL, kind TEXT NOT NULL,
            topic TEXT NOT NULL DEFAULT '', text TEXT NOT NULL, brief TEXT NOT NULL,
            tokens INTEGER NOT NULL, brief_tokens INTEGER NOT NULL, payload TEXT NOT NULL)""",
        """CREATE TABLE summaries (
            id INTEGER PRIMARY KEY, created_at REAL NOT NULL, start_event INTEGER NOT NULL,
            end_event INTEGER NOT NULL, start_ts REAL NOT NULL, end_ts REAL NOT NULL,
            trigger TEXT NOT NULL, topic TEXT NOT NULL, summary TEXT NOT NULL,
            text TEXT NOT NULL, tokens INTEGER NOT NULL)""",
        """CREATE TABLE reflections (
            id INTEGER PRIMARY KEY, created_at REAL NOT NULL, kind TEXT NOT NULL,
            category TEXT, content TEXT NOT NULL, scope TEXT NOT NULL, source TEXT NOT NULL,
            source_event INTEGER, data TEXT NOT NULL, expires_at REAL,
            active INTEGER NOT NULL DEFAULT 1, text TEXT NOT NULL, tokens INTEGER NOT NULL)""",
        "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
    ),
    (  # v2: conflict bookkeeping (superseded items stay, marked) and lookup indexes
        "ALTER TABLE reflections ADD COLUMN last_seen REAL",
        "ALTER TABLE reflections ADD COLUMN supersedes INTEGER",
        "CREATE INDEX reflections_active ON reflections (active, kind)",
        "CREATE INDEX summaries_end ON summaries (end_event)",
    ),
)
SCHEMA_VERSION = len(MIGRATIONS)
log = logging.getLogger("omniact.memory")


class SQLiteStore:
    """A :class:`~omniact_sdk.memory.store.MemoryStore` in one SQLite file.

    Safe to share between threads of one process (one connection behind a
    lock). Several processes may read; write from one process at a time.
    """

    def __init__(self, path: Union[str, Path], *, synchronous: str = "NORMAL",
                 check_integrity: bool = True, timeout_s: float = 5.0,
                 _target_version: int = SCHEMA_VERSION) -> None:
        self.path = Path(path).expanduser()
        if synchronous.upper() not in ("NORMAL", "FULL", "EXTRA"):
            raise ValueError("synchronous must be NORMAL, FULL or EXTRA")
        self._lock = threading.RLock()
        self._depth = 0
        self._check_header()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._conn = sqlite3.connect(str(self.path), timeout=timeout_s, isolation_level=None,
                                         check_same_thread=False)
        except sqlite3.Error as exc:
            raise MemoryStoreError(f"cannot open memory store {self.path}: {exc}") from None
        try:
            self._open(synchronous.upper(), check_integrity, _target_version)
        except BaseException:
            self._conn.close()
            raise

    # -- opening -----------------------------------------------------------
    def _check_header(self) -> None:
        # Refuse foreign files before SQLite touches them (it would not write
        # to them, but a WAL/journal file next to them would be created).
        try:
            size = self.path.stat().st_size
            if size == 0:
                return
            with open(self.path, "rb") as fh:
                head = fh.read(len(_HEADER))
        except FileNotFoundError:
            return
        except OSError as exc:
            raise MemoryStoreError(self._access_msg(exc)) from None
        if head != _HEADER:
            raise MemoryStoreCorruptError(self._corrupt_msg("it is not an SQLite database"))

    def _corrupt_msg(self, why: str) -> str:
        return (f"memory store {self.path} cannot be used: {why}. The file was left untouched; "
                "move it away (or restore a backup) or set [memory] options.path to another file.")

    def _access_msg(self, exc: BaseException) -> str:
        return (f"cannot open memory store {self.path}: {exc}. The file was not judged corrupt and was left "
                f"untouched: check that {self.path.parent} is writable by this user (SQLite's WAL mode keeps "
                f"{self.path.name}-wal and {self.path.name}-shm beside it) and that no other process holds it")

    def _open(self, synchronous: str, check_integrity: bool, target: int) -> None:
        c = self._conn
        try:
            version = c.execute("PRAGMA user_version").fetchone()[0]
            app_id = c.execute("PRAGMA application_id").fetchone()[0]
            tables = c.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
            if check_integrity and tables:
                result = c.execute("PRAGMA quick_check").fetchone()[0]
                if result != "ok":
                    raise MemoryStoreCorruptError(self._corrupt_msg(f"integrity check failed ({result})"))
        except sqlite3.OperationalError as exc:  # cannot open or lock: the file may well be healthy
            raise MemoryStoreError(self._access_msg(exc)) from None
        except sqlite3.DatabaseError as exc:
            raise MemoryStoreCorruptError(self._corrupt_msg(str(exc))) from None
        if tables and app_id != APPLICATION_ID:
            raise MemoryStoreCorruptError(self._corrupt_msg(
                f"it is an SQLite database of another application (application_id {app_id:#x})"))
        if version > SCHEMA_VERSION:
            raise MemoryStoreVersionError(
                f"memory store {self.path} has schema version {version}, but this omniact-sdk reads "
                f"up to version {SCHEMA_VERSION}: upgrade omniact-sdk, or set [memory] options.path "
                "to another file. The file was left untouched.")
        try:
            mode = c.execute("PRAGMA journal_mode=WAL").fetchone()[0]
            c.execute(f"PRAGMA synchronous={synchronous}")
            c.execute("PRAGMA foreign_keys=ON")
        except sqlite3.DatabaseError as exc:
            raise MemoryStoreError(self._access_msg(exc)) from None
        if str(mode).lower() != "wal":
            raise MemoryStoreError(f"memory store {self.path}: the file system does not support WAL "
                                   f"(journal_mode stayed {mode}); put the file on a local disk")
        self._migrate(version, min(target, SCHEMA_VERSION))

    def _migrate(self, current: int, target: int) -> None:
        for version in range(current, target):
            try:
                with self.transaction():
                    # Another process may have migrated since we read the version: the
                    # write lock of this transaction makes this second reading the truth.
                    if self._conn.execute("PRAGMA user_version").fetchone()[0] > version:
                        continue
                    for statement in MIGRATIONS[version]:
                        self._conn.execute(statement)
                    if version == 0:
                        self._conn.execute(f"PRAGMA application_id={APPLICATION_ID}")
                    self._conn.execute(f"PRAGMA user_version={version + 1}")
            except sqlite3.Error as exc:
                raise MemoryStoreError(
                    f"migrating memory store {self.path} from schema {version} to {version + 1} failed: "
                    f"{exc}; the file is unchanged") from None

    @property
    def schema_version(self) -> int:
        with self._lock:
            return int(self._conn.execute("PRAGMA user_version").fetchone()[0])

    # -- transactions ------------------------------------------------------
    @contextmanager
    def transaction(self) -> Iterator[None]:
        with self._lock:
            if self._depth == 0:
                self._exec("BEGIN IMMEDIATE")
            self._depth += 1
            try:
                yield
            except BaseException:
                self._depth -= 1
                if self._depth == 0:
                    self._conn.execute("ROLLBACK")
                raise
            self._depth -= 1
            if self._depth == 0:
                self._exec("COMMIT")

    def _exec(self, sql: str, params: tuple[Any, ...] = ()) -> sqlite3.Cursor:
        try:
            return self._conn.execute(sql, params)
        except sqlite3.ProgrammingError as exc:
            raise MemoryStoreError(f"memory store {self.path}: {exc}") from None
        except sqlite3.OperationalError as exc:
            raise MemoryStoreError(f"memory store {self.path}: {exc} (is another process writing?)") from None
        except sqlite3.DatabaseError as exc:
            raise MemoryStoreCorruptError(self._corrupt_msg(str(exc))) from None

    def _write(self, sql: str, params: tuple[Any, ...]) -> int:
        with self.transaction():
            return int(self._exec(sql, params).lastrowid or 0)

    # -- writes --------------------------------------------------------------
    def add_event(self, record: EventRecord) -> int:
        return self._write(
            "INSERT INTO events (ts, kind, topic, text, brief, tokens, brief_tokens, payload) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
            (record.timestamp, record.kind, record.topic, record.text, record.brief, record.tokens,
             record.brief_tokens, json.dumps(record.payload, ensure_ascii=False)))

    def add_summary(self, record: SummaryRecord) -> int:
        return self._write(
            "INSERT INTO summaries (created_at, start_event, end_event, start_ts, end_ts, trigger, topic, "
            "summary, text, tokens) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (record.created_at, record.start_event, record.end_event, record.start_ts, record.end_ts,
             record.trigger, record.topic, json.dumps(record.summary, ensure_ascii=False), record.text,
             record.tokens))

    def add_reflection(self, record: ReflectionRecord) -> int:
        return self._write(
            "INSERT INTO reflections (created_at, kind, category, content, scope, source, source_event, data, "
            "expires_at, active, text, tokens, last_seen, supersedes) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (record.created_at, record.kind.value, record.category.value if record.category else None,
             record.content, record.scope, record.source, record.source_event,
             json.dumps(record.data, ensure_ascii=False), record.expires_at, int(record.active), record.text,
             record.tokens, record.last_seen, record.supersedes))

    def update_reflection(self, id: int, *, active: Optional[bool] = None,
                          last_seen: Optional[float] = None) -> None:
        with self.transaction():
            if active is not None:
                self._exec("UPDATE reflections SET active = ? WHERE id = ?", (int(active), id))
            if last_seen is not None:
                self._exec("UPDATE reflections SET last_seen = ? WHERE id = ?", (last_seen, id))

    def set_meta(self, key: str, value: str) -> None:
        self._write("INSERT INTO meta (key, value) VALUES (?, ?) "
                    "ON CONFLICT(key) DO UPDATE SET value = excluded.value", (key, value))

    # -- reads ---------------------------------------------------------------
    def _rows(self, sql: str, params: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
        with self._lock:
            return self._exec(sql, params).fetchall()

    _EVENT_COLS = "id, ts, kind, topic, text, brief, tokens, brief_tokens, payload"

    def _json(self, text: Any, table: str, row_id: Any, column: str) -> Any:
        """A JSON column's value; one that does not parse is read as empty, with a warning
        naming the file and row, so one bad row cannot stop every later run."""
        try:
            value = json.loads(text)
        except (TypeError, ValueError, RecursionError) as exc:
            log.warning("memory store %s: %s row %s: %s is not JSON (%s); read as empty. Fix or delete "
                        "the row (sqlite3 %s \"DELETE FROM %s WHERE id = %s\")", self.path, table, row_id,
                        column, exc, self.path, table, row_id)
            return {}
        return value if isinstance(value, dict) else {}

    def _event(self, row: tuple[Any, ...]) -> EventRecord:
        return EventRecord(id=row[0], timestamp=row[1], kind=row[2], topic=row[3], text=row[4], brief=row[5],
                           tokens=row[6], brief_tokens=row[7], payload=self._json(row[8], "events", row[0], "payload"))

    def events(self, *, after_id: int = 0, limit: Optional[int] = None) -> list[EventRecord]:
        sql = f"SELECT {self._EVENT_COLS} FROM events WHERE id > ? ORDER BY id"
        params: tuple[Any, ...] = (after_id,)
        if limit is not None:
            sql += " LIMIT ?"
            params += (limit,)
        return [self._event(r) for r in self._rows(sql, params)]

    def last_events(self, n: int) -> list[EventRecord]:
        rows = self._rows(f"SELECT {self._EVENT_COLS} FROM events ORDER BY id DESC LIMIT ?", (max(0, n),))
        return [self._event(r) for r in reversed(rows)]

    def summaries(self, *, after_id: int = 0) -> list[SummaryRecord]:
        rows = self._rows("SELECT id, created_at, start_event, end_event, start_ts, end_ts, trigger, topic, "
                          "summary, text, tokens FROM summaries WHERE id > ? ORDER BY id", (after_id,))
        return [SummaryRecord(id=r[0], created_at=r[1], start_event=r[2], end_event=r[3], start_ts=r[4],
                              end_ts=r[5], trigger=r[6], topic=r[7], summary=self._json(r[8], "summaries", r[0], "summary"), text=r[9],
                              tokens=r[10]) for r in rows]

    def reflections(self, *, active_only: bool = True) -> list[ReflectionRecord]:
        sql = ("SELECT id, created_at, kind, category, content, scope, source, source_event, data, expires_at, "
               "active, text, tokens, last_seen, supersedes FROM reflections")
        if active_only:
            sql += " WHERE active = 1"
        rows = self._rows(sql + " ORDER BY id")
        return [ReflectionRecord(id=r[0], created_at=r[1], kind=ReflectionKind(r[2]),
                                 category=Category(r[3]) if r[3] else None, content=r[4], scope=r[5],
                                 source=r[6], source_event=r[7], data=self._json(r[8], "reflections", r[0], "data"),
                                 expires_at=r[9],
                                 active=bool(r[10]), text=r[11], tokens=r[12], last_seen=r[13],
                                 supersedes=r[14]) for r in rows]

    def get_meta(self, key: str) -> Optional[str]:
        rows = self._rows("SELECT value FROM meta WHERE key = ?", (key,))
        return rows[0][0] if rows else None

    def counts(self) -> dict[str, int]:
        return {t: int(self._rows(f"SELECT count(*) FROM {t}")[0][0])
                for t in ("events", "summaries", "reflections")}

    def close(self) -> None:
        with self._lock:
            try:
                self._conn.close()
            except sqlite3.Error:  # closing twice or after a failure is harmless
                pass

    def __enter__(self) -> "SQLiteStore":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"SQLiteStore({os.fspath(self.path)!r})"
