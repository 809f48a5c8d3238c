"""``check_link``: the contract every ``Link`` implementation must pass.

Layer: testing (imports the mavlink adapters; nothing outside ``testing/`` and ``tests/`` imports
this). After trio's ``check_two_way_stream``: one function, run against the memory pair, UDP,
TCP and serial alike, each declaring what its transport promises.

Every check sends real MAVLink frames (packed by ``MavCodec``), so the payloads have the sizes
and byte patterns a link really carries.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

from ..errors import LinkClosed, LinkTimeout
from ..mavlink.codec import MavCodec
from ..mavlink.link import Clock, FakeClock, Link
from ..mavlink.messages import MissionItemInt

__all__ = ["LinkPair", "check_link"]


@dataclass
class LinkPair:
    """Two connected links and what their transport promises.

    Attributes:
        a, b: connected ends; ``a`` may send first only if ``b`` has spoken (``make_pair`` primes
            listeners such as ``udpin`` before returning).
        clock: the clock the links time ``recv`` with.
        ordered: chunks (or, for streams, bytes) arrive in the order sent.
        reliable: nothing is lost, even in a burst.
        stream: chunk boundaries may merge or split (TCP, serial).
        detects_peer_close: ``recv`` raises ``LinkClosed`` after the peer closed.
        wait_s: how long a check may wait for data that must come (real sockets only).
    """

    a: Link
    b: Link
    clock: Clock
    ordered: bool = True
    reliable: bool = True
    stream: bool = False
    detects_peer_close: bool = True
    wait_s: float = 5.0

    def close(self) -> None:
        self.a.close()
        self.b.close()


def _frames(count: int, marker: int) -> list[bytes]:
    codec = MavCodec(marker, 1)
    return [
        codec.encode(
            MissionItemInt(
                target_system=1, target_component=1, seq=seq, frame=6, command=16,
                param1=float(marker), x=473977420 + seq, y=85455940 - seq, z=float(seq),
            )
        )
        for seq in range(count)
    ]  # fmt: skip


def _receive(pair: LinkPair, link: Link, expected: list[bytes], *, max_timeouts: int) -> list[bytes]:
    """Chunks read from ``link`` until ``expected`` is complete or the waits run out."""
    total = sum(len(chunk) for chunk in expected)
    got: list[bytes] = []
    received = 0
    timeouts = 0
    want = len(expected)
    while (received < total) if pair.stream else (len(got) < want):
        try:
            chunk = link.recv(pair.wait_s)
        except LinkTimeout:
            timeouts += 1
            if timeouts >= max_timeouts:
                break
            continue
        assert chunk, "recv returned an empty chunk"
        got.append(chunk)
        received += len(chunk)
    return got


def _check_delivery(pair: LinkPair, sent: list[bytes], got: list[bytes], what: str) -> None:
    if pair.stream:
        joined = b"".join(got)
        expected = b"".join(sent)
        assert joined == expected, f"{what}: stream bytes differ ({len(joined)} of {len(expected)} bytes)"
        return
    if pair.reliable:
        assert len(got) == len(sent), f"{what}: {len(got)} of {len(sent)} chunks arrived"
    assert len(set(got)) == len(got), f"{what}: a chunk arrived twice"
    assert set(got) <= set(sent), f"{what}: a chunk arrived that was never sent (corrupted)"
    assert got, f"{what}: nothing arrived"
    if pair.ordered:
        positions = [sent.index(chunk) for chunk in got]
        assert positions == sorted(positions), f"{what}: chunks arrived out of order"


def _check_round_trip(pair: LinkPair) -> None:
    for sender, receiver, name in ((pair.b, pair.a, "b->a"), (pair.a, pair.b, "a->b")):
        frames = _frames(3, 7)
        for frame in frames:
            sender.send(frame)
        got = _receive(pair, receiver, frames, max_timeouts=2)
        _check_delivery(pair, frames, got, f"round trip {name}")


def _check_timeouts(pair: LinkPair) -> None:
    try:
        pair.b.recv(0.0)
    except LinkTimeout:
        pass
    else:
        raise AssertionError("recv(0) on an idle link returned data")
    if isinstance(pair.clock, FakeClock):
        before = pair.clock.monotonic()
        try:
            pair.a.recv(2.5)
        except LinkTimeout:
            pass
        else:
            raise AssertionError("recv(2.5) on an idle link returned data")
        elapsed = pair.clock.monotonic() - before
        assert abs(elapsed - 2.5) < 1e-9, f"a 2.5 s timeout moved the fake clock by {elapsed}"


def _check_burst(pair: LinkPair, count: int) -> None:
    frames = _frames(count, 9)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.extend(_receive(pair, pair.b, frames, max_timeouts=2)))
    if isinstance(pair.clock, FakeClock):
        # A fake clock has no real waiting: queue everything, then read.
        for frame in frames:
            pair.a.send(frame)
        got.extend(_receive(pair, pair.b, frames, max_timeouts=2))
    else:
        reader.start()
        for frame in frames:
            pair.a.send(frame)
        reader.join(timeout=pair.wait_s * 4)
        assert not reader.is_alive(), "burst reader did not finish"
    _check_delivery(pair, frames, got, f"burst of {count}")


def _check_bidirectional(pair: LinkPair, count: int) -> None:
    to_b = _frames(count, 11)
    to_a = _frames(count, 12)
    results: dict[str, list[bytes]] = {}
    errors: list[BaseException] = []
    # With a fake clock an empty recv returns at once, so the bound is a count, not time.
    max_timeouts = 100_000 if isinstance(pair.clock, FakeClock) else 2

    def side(name: str, link: Link, outgoing: list[bytes], incoming: list[bytes]) -> None:
        try:

            def send_all() -> None:
                for frame in outgoing:
                    link.send(frame)

            sender = threading.Thread(target=send_all)
            sender.start()
            results[name] = _receive(pair, link, incoming, max_timeouts=max_timeouts)
            sender.join()
        except BaseException as exc:  # noqa: BLE001 - reported to the main thread
            errors.append(exc)

    threads = [
        threading.Thread(target=side, args=("a", pair.a, to_b, to_a)),
        threading.Thread(target=side, args=("b", pair.b, to_a, to_b)),
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=pair.wait_s * 6)
    assert not any(thread.is_alive() for thread in threads), "bidirectional traffic hung"
    if errors:
        raise errors[0]
    _check_delivery(pair, to_a, results["a"], "concurrent b->a")
    _check_delivery(pair, to_b, results["b"], "concurrent a->b")


def _check_close(pair: LinkPair) -> None:
    last = _frames(1, 13)
    pair.a.send(last[0])
    pair.a.close()
    assert pair.a.closed, "closed is False after close()"
    pair.a.close()  # idempotent
    for action in (lambda: pair.a.send(last[0]), lambda: pair.a.recv(0.0)):
        try:
            action()
        except LinkClosed:
            pass
        else:
            raise AssertionError("a closed link still works")
    got = _receive(pair, pair.b, last, max_timeouts=1)
    if pair.reliable:
        _check_delivery(pair, last, got, "data sent before close")
    if pair.detects_peer_close:
        try:
            pair.b.recv(pair.wait_s)
        except LinkClosed:
            pass
        else:
            raise AssertionError("recv after the peer closed returned data")
    pair.b.close()
    assert pair.b.closed


def check_link(make_pair: Callable[[], LinkPair], *, burst: int = 1000) -> None:
    """Run the link contract on fresh pairs from ``make_pair``; raises AssertionError on a breach.

    Checks: a round trip each way; ``recv`` timeouts (exact on a fake clock); a burst of
    ``burst`` frames; concurrent traffic both ways from several threads; close semantics
    (idempotent, ``LinkClosed`` afterwards, data sent before close still delivered, the peer
    told where the transport can tell).
    """
    checks: list[Callable[[LinkPair], None]] = [
        _check_round_trip,
        _check_timeouts,
        lambda pair: _check_burst(pair, burst),
        lambda pair: _check_bidirectional(pair, burst // 4),
        _check_close,
    ]
    for check in checks:
        pair = make_pair()
        try:
            check(pair)
        finally:
            pair.close()
