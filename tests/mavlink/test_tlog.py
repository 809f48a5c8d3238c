"""tlog read and write: the corpus log, round trips, corruption, and the link tap."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from quicknav_mav.errors import TlogError
from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.connection import MavConnection
from quicknav_mav.mavlink.link import FakeClock
from quicknav_mav.mavlink.link_memory import memory_link_pair
from quicknav_mav.mavlink.messages import Heartbeat, MissionCount, MissionItemReached, OtherMessage
from quicknav_mav.mavlink.tlog import TlogStats, TlogWriter, iter_tlog, iter_tlog_records
from tests.formats.corpus import flight_log

FLIGHT = flight_log()


def test_corpus_flight_log_reads_every_record_and_counts_the_bad_ones() -> None:
    stats = TlogStats()
    first = None
    names: set[str] = set()
    last_ts = 0
    for ts, message in iter_tlog(FLIGHT, stats=stats):
        first = first or (ts, message)
        names.add(message.name if isinstance(message, OtherMessage) else type(message).__name__)
        assert ts >= last_ts - 10_000_000  # timestamps run forward (small jitter allowed)
        last_ts = max(last_ts, ts)
    # 76,792 packets per PROVENANCE.md; 1,315 are msgid 142, whose definition (and CRC) changed.
    assert stats.records == 75_477 and stats.bad_records == 1_315
    assert stats.records + stats.bad_records == 76_792
    assert first is not None and first[0] == 1436056003484195
    assert isinstance(first[1], Heartbeat) and first[1].mavlink_version == 1
    assert {"MissionCurrent", "GLOBAL_POSITION_INT", "Heartbeat"} <= names


def _frames() -> list[bytes]:
    codec = MavCodec(1, 1)
    return [codec.encode(MissionItemReached(seq=i)) for i in range(20)]


def test_writer_and_reader_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "out.tlog"
    with TlogWriter(path) as log:
        for i, frame in enumerate(_frames()):
            log.write(1_700_000_000_000_000 + i, frame)
    records = list(iter_tlog_records(path))
    assert [r.timestamp_us for r in records] == [1_700_000_000_000_000 + i for i in range(20)]
    assert [r.message.seq for r in records] == list(range(20))  # type: ignore[attr-defined]
    assert path.read_bytes()[:8] == struct.pack(">Q", 1_700_000_000_000_000)


def test_corrupt_records_are_skipped_and_counted(tmp_path: Path) -> None:
    frames = _frames()
    blob = bytearray()
    for i, frame in enumerate(frames):
        record = bytearray(struct.pack(">Q", 1000 + i) + frame)
        if i == 3:
            record[12] ^= 0xFF  # bad CRC
        if i == 7:
            record = record[:14]  # truncated record
        if i == 11:
            blob += b"\x00garbage\xfe\x09"
        blob += record
    blob += struct.pack(">Q", 5) + frames[0][:6]  # a log cut off mid-record
    path = tmp_path / "bad.tlog"
    path.write_bytes(bytes(blob))
    stats = TlogStats()
    seqs = [m.seq for _, m in iter_tlog(path, stats=stats)]  # type: ignore[attr-defined]
    assert seqs == [i for i in range(20) if i not in (3, 7)]
    assert stats.records == 18 and stats.bad_records >= 3 and stats.skipped_bytes > 0


def test_missing_file_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(TlogError, match="nope.tlog: cannot open"):
        list(iter_tlog(tmp_path / "nope.tlog"))
    with pytest.raises(TlogError, match="cannot create"):
        TlogWriter(tmp_path / "no-such-dir" / "x.tlog")


def test_writer_as_a_tap_records_both_directions(tmp_path: Path) -> None:
    clock = FakeClock()
    a, b = memory_link_pair(clock)
    ticks = iter(range(100, 10_000))
    with TlogWriter(tmp_path / "tap.tlog", time_us=lambda: next(ticks)) as log:
        ours = MavConnection(a, clock, source_system=255, source_component=190, tap=log)
        theirs = MavConnection(b, clock, source_system=1, source_component=1)
        ours.send(MissionCount(target_system=1, target_component=1, count=3))
        theirs.recv(1.0)
        theirs.send(Heartbeat(autopilot=3))
        ours.recv(1.0)
    records = list(iter_tlog_records(tmp_path / "tap.tlog"))
    assert [type(r.message) for r in records] == [MissionCount, Heartbeat]
    assert [r.message.src_system for r in records] == [255, 1]
    assert [r.timestamp_us for r in records] == [100, 101]
