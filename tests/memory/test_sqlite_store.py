"""The SQLite store: WAL, schema versions and migrations, refusal of foreign,
corrupt or newer files (never replaced), crash safety under SIGKILL."""

from __future__ import annotations

import hashlib
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from omniact_sdk.memory import HierarchicalMemory, Note, Preference, UserRequest
from omniact_sdk.memory.records import EventRecord
from omniact_sdk.memory.sqlite_store import APPLICATION_ID, SCHEMA_VERSION, SQLiteStore
from omniact_sdk.memory.store import MemoryStoreCorruptError, MemoryStoreError, MemoryStoreVersionError


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _event(i: int, text: str = "x") -> EventRecord:
    return EventRecord(timestamp=1000.0 + i, kind="note", text=f"{text} {i}", brief=f"{i}", tokens=2,
                       brief_tokens=1, payload={"kind": "note", "text": f"{text} {i}", "timestamp": 1000.0 + i})


def test_new_file_is_wal_with_current_schema(tmp_path):
    path = tmp_path / "sub" / "memory.db"
    with SQLiteStore(path) as store:
        assert store.schema_version == SCHEMA_VERSION
        store.add_event(_event(1))
    conn = sqlite3.connect(path)
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert conn.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    conn.close()


def test_transaction_is_all_or_nothing(tmp_path):
    with SQLiteStore(tmp_path / "m.db") as store:
        store.add_event(_event(1))
        with pytest.raises(RuntimeError):
            with store.transaction():
                store.add_event(_event(2))
                store.add_event(_event(3))
                raise RuntimeError("boom")
        assert [e.id for e in store.events()] == [1]


def test_migrates_a_version_1_file_and_keeps_its_data(tmp_path):
    path = tmp_path / "old.db"
    with SQLiteStore(path, _target_version=1) as old:
        assert old.schema_version == 1
        old.add_event(_event(1, "kept"))
    with SQLiteStore(path) as store:
        assert store.schema_version == SCHEMA_VERSION
        assert [e.text for e in store.events()] == ["kept 1"]
        cols = {r[1] for r in store._conn.execute("PRAGMA table_info(reflections)")}
        assert {"last_seen", "supersedes"} <= cols


def test_newer_schema_is_refused_and_left_untouched(tmp_path):
    path = tmp_path / "new.db"
    SQLiteStore(path).close()
    conn = sqlite3.connect(path)
    conn.execute(f"PRAGMA user_version={SCHEMA_VERSION + 3}")
    conn.close()
    before = _digest(path)
    with pytest.raises(MemoryStoreVersionError, match="upgrade omniact-sdk"):
        SQLiteStore(path)
    assert _digest(path) == before


def test_garbage_file_is_refused_and_left_untouched(tmp_path):
    path = tmp_path / "garbage.db"
    path.write_bytes(os.urandom(8192))
    before = _digest(path)
    with pytest.raises(MemoryStoreCorruptError, match="not an SQLite database.*left untouched"):
        SQLiteStore(path)
    assert _digest(path) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["garbage.db"]


def test_damaged_database_is_refused_and_left_untouched(tmp_path):
    path = tmp_path / "damaged.db"
    with SQLiteStore(path) as store:
        for i in range(300):
            store.add_event(_event(i, "payload " * 20))
    conn = sqlite3.connect(path)
    conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    conn.execute("PRAGMA journal_mode=DELETE")
    conn.close()
    data = bytearray(path.read_bytes())
    for offset in range(4096 + 100, len(data), 4096):  # scribble over every page after the first
        data[offset:offset + 64] = b"\xff" * 64
    path.write_bytes(bytes(data))
    before = _digest(path)
    with pytest.raises(MemoryStoreCorruptError, match="cannot be used"):
        SQLiteStore(path)
    assert _digest(path) == before


def test_foreign_sqlite_database_is_refused(tmp_path):
    path = tmp_path / "other.db"
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE songs (title TEXT)")
    conn.commit()
    conn.close()
    with pytest.raises(MemoryStoreCorruptError, match="another application"):
        SQLiteStore(path)


def test_memory_survives_a_restart(tmp_path, t0):
    path = tmp_path / "m.db"
    with HierarchicalMemory(SQLiteStore(path)) as mem:
        mem.record(UserRequest(text="Bring me the blue mug.", timestamp=t0))
        mem.record(Preference(content="no sugar in my drinks", category="hard_preference", timestamp=t0 + 5))
        mem.record(Note(text="Kitchen lights checked.", topic="status", timestamp=t0 + 10))
    with HierarchicalMemory(SQLiteStore(path)) as again:
        ctx = again.context("make me a coffee")
        assert "no sugar in my drinks" in ctx.text
        assert "Kitchen lights checked." in again.context("x", strategy="raw").text
        assert again.stats()["events"] == 3


WRITER = textwrap.dedent("""
    import sys
    from omniact_sdk.memory.records import EventRecord
    from omniact_sdk.memory.sqlite_store import SQLiteStore
    store = SQLiteStore(sys.argv[1])
    big = "x" * 20000  # large rows so a kill often lands inside a write
    i = 0
    while True:
        i += 1
        with store.transaction():  # a group of three rows: all or none
            for part in range(3):
                store.add_event(EventRecord(timestamp=float(i), kind="note", text=f"{i}:{part}:" + big,
                                            brief=str(i), tokens=1, brief_tokens=1, payload={"group": i}))
        print(i, flush=True)  # only after COMMIT returned
""")


def test_sigkill_mid_write_loses_no_committed_record(tmp_path):
    path = tmp_path / "crash.db"
    SQLiteStore(path).close()
    script = tmp_path / "writer.py"
    script.write_text(WRITER)
    proc = subprocess.Popen([sys.executable, str(script), str(path)], stdout=subprocess.PIPE, text=True)
    committed: list[int] = []
    deadline = time.monotonic() + 30
    assert proc.stdout is not None
    while len(committed) < 150 and time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        committed.append(int(line))
    os.kill(proc.pid, signal.SIGKILL)
    rest = proc.stdout.read()
    proc.wait(timeout=10)
    committed += [int(x) for x in rest.split()]
    assert proc.returncode == -signal.SIGKILL
    assert len(committed) >= 150

    with SQLiteStore(path) as store:  # opens cleanly: integrity check passes
        assert store._conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        groups: dict[int, int] = {}
        for e in store.events():
            groups[e.payload["group"]] = groups.get(e.payload["group"], 0) + 1
    assert set(committed) <= set(groups), "a committed group is missing"
    assert all(n == 3 for n in groups.values()), "a transaction was partly kept"
    assert max(groups) <= max(committed) + 1  # at most the one in flight, and only whole


def test_closed_store_gives_a_clear_error(tmp_path):
    store = SQLiteStore(tmp_path / "m.db")
    store.close()
    with pytest.raises(MemoryStoreError):
        store.add_event(_event(1))
