"""FaultyLink: seeded drop, duplicate, reorder and delay, per direction, on any link."""

from __future__ import annotations

import pytest

from quicknav_mav.errors import LinkTimeout
from quicknav_mav.mavlink.link import FakeClock, RealClock
from quicknav_mav.mavlink.link_memory import memory_link_pair
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.testing.conformance import LinkPair, check_link
from quicknav_mav.testing.faults import Faults, FaultyLink


def chunks(n: int) -> list[bytes]:
    return [f"chunk-{i:05d}".encode() for i in range(n)]


def drain(link: FaultyLink | object, wait_s: float = 0.5) -> list[bytes]:
    got: list[bytes] = []
    while True:
        try:
            got.append(link.recv(wait_s))  # type: ignore[attr-defined]
        except LinkTimeout:
            return got


def send_through(faults: Faults, n: int, seed: int = 1) -> tuple[list[bytes], FaultyLink]:
    clock = FakeClock()
    a, b = memory_link_pair(clock)
    faulty = FaultyLink(a, clock, outbound=faults, seed=seed)
    for chunk in chunks(n):
        faulty.send(chunk)
    clock.advance(faults.delay_s + faults.hold_s + 1.0)
    return drain(b), faulty


def test_same_seed_same_outcome_and_another_seed_another() -> None:
    faults = Faults(drop=0.2, duplicate=0.05, reorder=0.05)
    first, _ = send_through(faults, 500, seed=7)
    again, _ = send_through(faults, 500, seed=7)
    other, _ = send_through(faults, 500, seed=8)
    assert first == again
    assert first != other


def test_rates_match_what_was_asked() -> None:
    got, faulty = send_through(Faults(drop=0.2, duplicate=0.05, reorder=0.05), 10_000)
    counts = faulty.outbound
    assert counts.chunks == 10_000
    assert 1800 < counts.dropped < 2200
    assert 400 < counts.duplicated < 600
    assert 300 < counts.reordered < 500  # only kept chunks can be held back
    assert len(got) == 10_000 - counts.dropped + counts.duplicated


def test_nothing_but_what_was_sent_arrives() -> None:
    sent = chunks(2000)
    got, _ = send_through(Faults(drop=0.3, duplicate=0.1, reorder=0.1), 2000)
    assert set(got) <= set(sent)


def test_duplicate_delivers_twice_in_a_row() -> None:
    got, _ = send_through(Faults(duplicate=1.0), 3)
    assert got == [c for c in chunks(3) for _ in range(2)]


def test_reorder_swaps_a_chunk_with_its_successor() -> None:
    clock = FakeClock()
    a, b = memory_link_pair(clock)
    faulty = FaultyLink(a, clock, outbound=Faults(reorder=0.5), seed=3)
    sent = chunks(200)
    for chunk in sent:
        faulty.send(chunk)
    clock.advance(1.0)
    got = drain(b)
    assert sorted(got) == sent
    swaps = [i for i in range(len(got) - 1) if got[i] > got[i + 1]]
    # Every held chunk makes one adjacent swap (the last one may have had no successor).
    assert swaps and len(swaps) in (faulty.outbound.reordered, faulty.outbound.reordered - 1)


def test_a_held_chunk_without_successor_arrives_after_the_hold_time() -> None:
    clock = FakeClock()
    a, b = memory_link_pair(clock)
    faulty = FaultyLink(a, clock, outbound=Faults(reorder=1.0, hold_s=0.2))
    start = clock.monotonic()
    faulty.send(b"alone")
    assert b.recv(1.0) == b"alone"
    assert clock.monotonic() - start == pytest.approx(0.2)


def test_delay_holds_every_chunk_for_that_long() -> None:
    clock = FakeClock()
    a, b = memory_link_pair(clock)
    faulty = FaultyLink(a, clock, outbound=Faults(delay_s=0.3))
    start = clock.monotonic()
    faulty.send(b"late")
    with pytest.raises(LinkTimeout):
        b.recv(0.1)
    assert b.recv(1.0) == b"late"
    assert clock.monotonic() - start == pytest.approx(0.3)


def test_inbound_faults_apply_to_recv() -> None:
    clock = FakeClock()
    a, b = memory_link_pair(clock)
    faulty = FaultyLink(b, clock, inbound=Faults(drop=1.0))
    a.send(b"lost")
    with pytest.raises(LinkTimeout):
        faulty.recv(0.5)
    assert faulty.inbound.dropped == 1


def test_inbound_delay_applies_to_recv() -> None:
    clock = FakeClock()
    a, b = memory_link_pair(clock)
    faulty = FaultyLink(b, clock, inbound=Faults(delay_s=0.25))
    start = clock.monotonic()
    a.send(b"slow")
    assert faulty.recv(1.0) == b"slow"
    assert clock.monotonic() - start == pytest.approx(0.25)


def test_inbound_faults_apply_in_push_mode() -> None:
    clock = FakeClock()
    a, b = memory_link_pair(clock)
    faulty = FaultyLink(b, clock, inbound=Faults(duplicate=1.0, delay_s=0.1))
    got: list[tuple[float, bytes]] = []
    faulty.set_receiver(lambda chunk: got.append((clock.monotonic(), chunk)))
    start = clock.monotonic()
    a.send(b"twice")
    clock.advance(1.0)
    assert [c for _, c in got] == [b"twice", b"twice"]
    assert all(t - start == pytest.approx(0.1) for t, _ in got)


def test_over_udp_no_faults_pass_everything_and_full_drop_nothing() -> None:
    listener = UdpLink.listen("127.0.0.1", 0)
    sender = UdpLink.connect(*listener.local_address)
    try:
        clean = FaultyLink(sender, RealClock())
        for chunk in chunks(20):
            clean.send(chunk)
        assert drain(listener, 0.3) == chunks(20)
        lossy = FaultyLink(sender, RealClock(), outbound=Faults(drop=1.0))
        for chunk in chunks(20):
            lossy.send(chunk)
        assert drain(listener, 0.2) == []
        assert lossy.outbound.dropped == 20
    finally:
        listener.close()
        sender.close()


def test_over_udp_reordered_chunk_is_released_while_receiving() -> None:
    listener = UdpLink.listen("127.0.0.1", 0)
    sender = UdpLink.connect(*listener.local_address)
    try:
        sender.send(b"hello")
        assert listener.recv(2.0) == b"hello"
        faulty = FaultyLink(listener, RealClock(), inbound=Faults(reorder=1.0, hold_s=0.05))
        sender.send(b"first")
        sender.send(b"second")
        # "first" is held; "second" also draws reorder but only one chunk is held at a time.
        assert [faulty.recv(2.0), faulty.recv(2.0)] == [b"second", b"first"]
    finally:
        listener.close()
        sender.close()


@pytest.mark.parametrize("bad", [{"drop": 1.5}, {"duplicate": -0.1}, {"delay_s": -1.0}, {"hold_s": 0.0}])
def test_invalid_rates_are_refused(bad: dict[str, float]) -> None:
    with pytest.raises(ValueError):
        Faults(**bad)


def faulty_memory_pair(faults: Faults) -> LinkPair:
    clock = FakeClock()
    a, b = memory_link_pair(clock)
    return LinkPair(FaultyLink(a, clock, outbound=faults, inbound=faults, seed=5), b, clock)


def faulty_udp_pair() -> LinkPair:
    server = UdpLink.listen("127.0.0.1", 0)
    client = UdpLink.connect(*server.local_address)
    client.send(b"hello")  # udpin answers only peers it has heard from
    assert server.recv(5.0) == b"hello"
    wrapped = FaultyLink(client, RealClock(), outbound=Faults(delay_s=0.001), inbound=Faults(delay_s=0.001))
    return LinkPair(server, wrapped, RealClock(), detects_peer_close=False, wait_s=2.0)


@pytest.mark.parametrize("faults", [Faults(), Faults(delay_s=0.02)], ids=["no-faults", "delay"])
def test_a_faulty_link_keeps_the_link_contract_it_promises(faults: Faults) -> None:
    """Delay alone keeps order and delivery: the wrapper passes the whole Link contract."""
    check_link(lambda: faulty_memory_pair(faults), burst=300)


def test_a_delaying_udp_link_keeps_the_link_contract() -> None:
    check_link(faulty_udp_pair, burst=200)
