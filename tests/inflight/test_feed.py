"""The live obstacle feed: its JSON messages, what the feed holds, lifetimes, and the socket
(UDP and Unix) that answers each message with one JSON object."""

from __future__ import annotations

import json
import socket
import time
from pathlib import Path

import pytest

from quicknav_mav.daemon.feed import ObstacleFeed
from quicknav_mav.daemon.feed_socket import FeedSocket
from quicknav_mav.errors import ConfigError

CRANE = {"id": "crane-1", "lat": -35.3629, "lon": 149.1651, "half_size_m": 10}


def send(feed: ObstacleFeed, message: object, now: float = 0.0) -> dict[str, object]:
    data = message if isinstance(message, bytes) else json.dumps(message).encode()
    answer = json.loads(feed.handle(data, now))
    assert isinstance(answer, dict)
    return answer


def test_add_move_remove_and_clear() -> None:
    feed = ObstacleFeed()
    assert send(feed, {"op": "add", "obstacle": CRANE}) == {
        "ok": True, "op": "add", "id": "crane-1", "obstacles": 1, "version": 1,
    }  # fmt: skip
    moved = {**CRANE, "lat": -35.3631}
    assert send(feed, {"op": "move", "obstacle": moved})["version"] == 2
    (held,) = feed.obstacles().obstacles
    assert held.id == "crane-1" and held.shape.lat_deg == pytest.approx(-35.3631)  # type: ignore[union-attr]
    assert [e.op for e in feed.events] == ["add", "move"]
    assert send(feed, {"op": "remove", "id": "crane-1"})["obstacles"] == 0
    send(feed, {"op": "add", "obstacle": CRANE})
    assert send(feed, {"op": "clear"})["obstacles"] == 0 and not feed.obstacles().obstacles


def test_a_lifetime_expires_the_obstacle_and_a_move_keeps_it() -> None:
    feed = ObstacleFeed()
    send(feed, {"op": "add", "obstacle": CRANE, "lifetime_s": 10}, now=100.0)
    send(feed, {"op": "move", "obstacle": {**CRANE, "lon": 149.1652}}, now=105.0)
    assert feed.next_expiry() == 110.0
    assert feed.expire(109.9) == [] and feed.obstacles().obstacles
    assert feed.expire(110.0) == ["crane-1"] and not feed.obstacles().obstacles
    assert feed.events[-1].op == "expire" and feed.next_expiry() is None


@pytest.mark.parametrize(
    ("message", "names"),
    [
        (b"{not json", "not a JSON object"),
        ([1, 2], "a message must be a JSON object"),
        ({"op": "explode"}, "op must be one of add, move, remove, clear"),
        ({"op": "add", "obstacle": CRANE, "colour": "red"}, "'colour'"),
        ({"op": "add"}, "needs an 'obstacle' object"),
        ({"op": "add", "obstacle": {**CRANE, "lat": 95.0}}, "obstacle.lat"),
        ({"op": "add", "obstacle": CRANE, "lifetime_s": 0}, "lifetime_s must be 0.1 to 86400 s"),
        ({"op": "add", "obstacle": CRANE, "lifetime_s": "soon"}, "lifetime_s must be a number"),
        ({"op": "remove", "id": "nothing"}, "no obstacle 'nothing' to remove"),
        ({"op": "move", "obstacle": CRANE}, "no obstacle 'crane-1' to move"),
        ({"op": "remove"}, "remove needs the obstacle's id"),
    ],
)
def test_a_bad_message_gets_one_answer_naming_what_is_wrong(message: object, names: str) -> None:
    feed = ObstacleFeed()
    answer = send(feed, message)
    assert answer["ok"] is False
    error = answer["error"]
    assert isinstance(error, str) and "obstacle feed" in error and names in error and "\n" not in error
    assert feed.version == 0 and not feed.events  # nothing changed


def test_an_obstacle_files_id_is_refused() -> None:
    feed = ObstacleFeed(reserved_ids=frozenset({"crane-1"}))
    answer = send(feed, {"op": "add", "obstacle": CRANE})
    assert answer["ok"] is False and "is an obstacle file's" in str(answer["error"])


@pytest.mark.parametrize("kind", ["udp", "unix"])
def test_the_socket_answers_each_datagram(kind: str, tmp_path: Path) -> None:
    path = tmp_path / "feed.sock"
    feed_socket = FeedSocket("udp:127.0.0.1:0" if kind == "udp" else f"unix:{path}")
    feed = ObstacleFeed()
    if kind == "udp":
        client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    else:
        client = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        client.bind(str(tmp_path / "client.sock"))  # a Unix sender needs an address to be answered
    client.settimeout(2.0)
    try:
        client.sendto(json.dumps({"op": "add", "obstacle": CRANE}).encode(), feed_socket.address)  # type: ignore[arg-type]
        received: list[tuple[bytes, object]] = []
        for _ in range(200):
            received = feed_socket.receive()
            if received:
                break
            time.sleep(0.005)  # a bounded poll: loopback delivers within a moment
        ((data, sender),) = received
        feed_socket.answer(sender, feed.handle(data, 0.0))
        assert json.loads(client.recv(65536))["ok"] is True
    finally:
        client.close()
        feed_socket.close()
    assert not path.exists()  # the Unix socket's path is removed on close


def test_a_feed_address_that_cannot_be_bound_is_one_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="obstacle feed unix:.*cannot bind"):
        FeedSocket(f"unix:{tmp_path / 'missing-dir' / 'feed.sock'}")
    with pytest.raises(ConfigError, match="expected udp:HOST:PORT"):
        FeedSocket("tcp:127.0.0.1:1")
