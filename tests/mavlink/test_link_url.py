"""Connection URLs: parsing, clear errors, and opening real loopback links."""

from __future__ import annotations

import pytest

from quicknav_mav.errors import ConfigError, LinkError, LinkTimeout
from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.link_tcp import TcpLink, TcpServerLink
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.link_url import LinkUrl, open_link, parse_link_url
from quicknav_mav.mavlink.messages import Heartbeat


@pytest.mark.parametrize(
    ("url", "expected"),
    [
        ("udpin:0.0.0.0:14550", LinkUrl("udpin", host="0.0.0.0", port=14550)),
        ("udp:127.0.0.1:14540", LinkUrl("udpin", host="127.0.0.1", port=14540)),
        ("udpout:localhost:14550", LinkUrl("udpout", host="localhost", port=14550)),
        ("tcp:127.0.0.1:5760", LinkUrl("tcp", host="127.0.0.1", port=5760)),
        ("tcpin:[::1]:5760", LinkUrl("tcpin", host="::1", port=5760)),
        ("serial:/dev/ttyAMA0:921600", LinkUrl("serial", device="/dev/ttyAMA0", baud=921600)),
        ("serial:/dev/ttyUSB0", LinkUrl("serial", device="/dev/ttyUSB0", baud=57600)),
        ("SERIAL:COM3:115200", LinkUrl("serial", device="COM3", baud=115200)),
    ],
)
def test_accepted_forms(url: str, expected: LinkUrl) -> None:
    assert parse_link_url(url) == expected


@pytest.mark.parametrize(
    ("url", "why"),
    [
        ("14550", "no scheme or address"),
        ("udpin:", "no scheme or address"),
        ("http://x:1", "unknown scheme 'http'"),
        ("udpin:127.0.0.1", "no port"),
        ("udpout::14550", "no host"),
        ("tcp:host:99999", "port '99999' is not a number from 0 to 65535"),
        ("tcp:host:abc", "port 'abc'"),
        ("tcpin:[::1]5760", "IPv6"),
        ("serial:/dev/ttyS0:fast", "baud rate 'fast'"),
    ],
)
def test_bad_urls_are_one_clear_user_error(url: str, why: str) -> None:
    with pytest.raises(ConfigError) as caught:
        parse_link_url(url)
    message = str(caught.value)
    assert why in message and "expected udpin:HOST:PORT" in message and "\n" not in message
    assert caught.value.exit_status == 2


def test_open_link_opens_udp_and_tcp_on_loopback() -> None:
    server = open_link("udpin:127.0.0.1:0")
    assert isinstance(server, UdpLink)
    client = open_link(f"udpout:127.0.0.1:{server.local_address[1]}")
    client.send(b"ping")  # not MAVLink: received, but it does not make the sender a peer
    assert server.recv(5.0) == b"ping" and len(server.peers) == 0
    beat = MavCodec(255, 190).encode(Heartbeat(type=6, autopilot=8, system_status=4))
    client.send(beat)
    assert server.recv(5.0) == beat and len(server.peers) == 1
    server.send(b"pong")
    assert client.recv(5.0) == b"pong"
    listener = open_link("tcpin:127.0.0.1:0")
    assert isinstance(listener, TcpServerLink)
    tcp = open_link(f"tcp:127.0.0.1:{listener.local_address[1]}")
    assert isinstance(tcp, TcpLink)
    for link in (server, client, listener, tcp):
        link.close()


def test_udpin_drops_what_it_cannot_address_yet() -> None:
    server = UdpLink.listen("127.0.0.1", 0)
    server.send(b"nobody is listening")
    assert server.unaddressed_drops == 1
    with pytest.raises(LinkTimeout):
        server.recv(0.0)
    server.close()


def test_os_refusals_are_link_errors() -> None:
    taken = UdpLink.listen("127.0.0.1", 0)
    port = taken.local_address[1]
    listener = TcpServerLink("127.0.0.1", 0)
    tcp_port = listener.local_address[1]
    listener.close()
    with pytest.raises(LinkError, match="cannot connect"):
        open_link(f"tcp:127.0.0.1:{tcp_port}")
    with pytest.raises(LinkError, match="cannot open the serial port"):
        open_link("serial:/dev/does-not-exist:57600")
    with pytest.raises(LinkError, match="cannot bind"):
        open_link("udpin:192.0.2.1:0")  # TEST-NET address, not on this machine
    taken.close()
    assert port > 0


# -- the forms users bring from MAVSDK, MAVProxy and pymavlink ------------------------------------

# (as typed, our canonical form, what it does). Sources: MAVSDK src/mavsdk/core/cli_arg.cpp
# (CliArg::parse_udp: an empty or 0.0.0.0 host listens; parse_tcp likewise), pymavlink
# mavutil.mavlink_connection (udp: and a bare HOST:PORT listen, input=True), MAVProxy's
# mavproxy.py (--master DEVICE,BAUD).
FOREIGN_FORMS = [
    ("udp://:14540", "udpin:0.0.0.0:14540", "listen for UDP on 0.0.0.0:14540"),
    ("udp://0.0.0.0:14540", "udpin:0.0.0.0:14540", "listen for UDP on 0.0.0.0:14540"),
    ("udpin://0.0.0.0:14550", "udpin:0.0.0.0:14550", "listen for UDP on 0.0.0.0:14550"),
    ("udpin://:14550", "udpin:0.0.0.0:14550", "listen for UDP on 0.0.0.0:14550"),
    ("udpout://127.0.0.1:14560", "udpout:127.0.0.1:14560", "send UDP to 127.0.0.1:14560"),
    ("tcp://10.1.1.2:5760", "tcp:10.1.1.2:5760", "connect to the TCP server at 10.1.1.2:5760"),
    ("tcp://:5760", "tcpin:0.0.0.0:5760", "listen for TCP connections on 0.0.0.0:5760"),
    ("tcpout://sitl:5760", "tcp:sitl:5760", "connect to the TCP server at sitl:5760"),
    ("tcpin://0.0.0.0:5760", "tcpin:0.0.0.0:5760", "listen for TCP connections on 0.0.0.0:5760"),
    ("serial:///dev/ttyACM0:57600", "serial:/dev/ttyACM0:57600", "serial port /dev/ttyACM0 at 57600 baud"),
    ("serial://COM3:115200", "serial:COM3:115200", "serial port COM3 at 115200 baud"),
    ("/dev/ttyACM0,57600", "serial:/dev/ttyACM0:57600", "serial port /dev/ttyACM0 at 57600 baud"),
    ("/dev/ttyUSB0,921600", "serial:/dev/ttyUSB0:921600", "serial port /dev/ttyUSB0 at 921600 baud"),
    ("COM4,57600", "serial:COM4:57600", "serial port COM4 at 57600 baud"),
    ("/dev/ttyAMA0", "serial:/dev/ttyAMA0:57600", "serial port /dev/ttyAMA0 at 57600 baud"),
    ("udp:127.0.0.1:14550", "udpin:127.0.0.1:14550", "listen for UDP on 127.0.0.1:14550"),
    ("127.0.0.1:14550", "udpin:127.0.0.1:14550", "listen for UDP on 127.0.0.1:14550"),
    ("tcpin:0.0.0.0:5760", "tcpin:0.0.0.0:5760", "listen for TCP connections on 0.0.0.0:5760"),
    ("tcp:127.0.0.1:5760", "tcp:127.0.0.1:5760", "connect to the TCP server at 127.0.0.1:5760"),
    ("udpin:[::]:14550", "udpin:[::]:14550", "listen for UDP on [::]:14550"),
]


@pytest.mark.parametrize(("url", "canonical", "meaning"), FOREIGN_FORMS)
def test_foreign_forms_are_read_with_their_meaning(url: str, canonical: str, meaning: str) -> None:
    parsed = parse_link_url(url)
    assert str(parsed) == canonical
    assert parsed.describe() == meaning
    assert parse_link_url(canonical) == parsed  # the canonical form reads back the same


@pytest.mark.parametrize(
    ("url", "why", "shown"),
    [
        # MAVSDK itself changed its mind about this one: refuse, and show both spellings.
        ("udp://192.168.1.10:14550", "older versions and 'send to", "udpin://192.168.1.10:14550"),
        ("udpout://0.0.0.0:14550", "cannot send to 0.0.0.0", "udpout:HOST:PORT"),
        ("tcpout://0.0.0.0:5760", "cannot send to 0.0.0.0", "tcp:HOST:PORT"),
        ("udpbcast:192.168.1.255:14550", "broadcast is not supported", "udpin:HOST:PORT"),
        ("mcast:", "multicast is not supported", "udpin:HOST:PORT"),
        ("serial_flowcontrol:///dev/ttyACM0:57600", "flow control", "serial:DEVICE[:BAUD]"),
        ("udp://:14540@192.168.1.2:14557", "MAVROS-style", "udpin:HOST:PORT"),
        ("serial:///dev/ttyACM0:57600?ids=1,1", "MAVROS-style", "serial:DEVICE[:BAUD]"),
        ("file:flight.tlog", "quicknav-mav replay", "udpin:HOST:PORT"),
        ("/dev/ttyACM0,fast", "baud rate 'fast'", "serial:DEVICE[:BAUD]"),
        ("serial://", "no serial device", "serial:DEVICE[:BAUD]"),
        ("udpin://0.0.0.0", "no port", "udpin:HOST:PORT"),
        ("udpout://:14550", "no host", "udpout:HOST:PORT"),
        ("ws://127.0.0.1:8080", "WebSocket", "udpin:HOST:PORT"),
        ("bogus:1", "unknown scheme 'bogus'", "udpin:HOST:PORT"),  # a typo, not a host to bind
    ],
)
def test_foreign_forms_that_cannot_be_read_are_one_line_showing_the_accepted_form(
    url: str, why: str, shown: str
) -> None:
    with pytest.raises(ConfigError) as caught:
        parse_link_url(url)
    message = str(caught.value)
    assert why in message and shown in message and "\n" not in message
    assert caught.value.exit_status == 2


def test_the_flag_the_url_came_from_is_named() -> None:
    with pytest.raises(ConfigError, match="field --listen: bad connection URL 'udpbcast:x:1'"):
        parse_link_url("udpbcast:x:1", flag="--listen")


def _heartbeat() -> bytes:
    return MavCodec(255, 190).encode(Heartbeat(type=6, autopilot=8, system_status=4))


def _exchange(ours: object, theirs: object, *, we_speak_first: bool) -> None:
    """A HEARTBEAT each way between the link a URL opened and its counterpart."""
    beat = _heartbeat()
    first, second = (ours, theirs) if we_speak_first else (theirs, ours)
    first.send(beat)  # type: ignore[attr-defined]
    assert second.recv(5.0) == beat  # type: ignore[attr-defined]
    second.send(beat)  # type: ignore[attr-defined]
    assert first.recv(5.0) == beat  # type: ignore[attr-defined]


@pytest.mark.parametrize("url", ["udp://:{port}", "udpin://0.0.0.0:{port}", "udp:127.0.0.1:{port}",
                                 "127.0.0.1:{port}", "udpin://:{port}"])  # fmt: skip
def test_udp_listening_forms_listen_on_real_sockets(url: str) -> None:
    link = open_link(url.format(port=0))
    peer = UdpLink.connect("127.0.0.1", link.local_address[1])  # type: ignore[attr-defined]
    try:
        _exchange(link, peer, we_speak_first=False)
    finally:
        link.close()
        peer.close()


@pytest.mark.parametrize("url", ["udpout://127.0.0.1:{port}", "udpout:127.0.0.1:{port}"])
def test_udp_sending_forms_send_on_real_sockets(url: str) -> None:
    peer = UdpLink.listen("127.0.0.1", 0)
    link = open_link(url.format(port=peer.local_address[1]))
    try:
        _exchange(link, peer, we_speak_first=True)
    finally:
        link.close()
        peer.close()


@pytest.mark.parametrize("url", ["tcp://127.0.0.1:{port}", "tcpout://127.0.0.1:{port}", "tcp:127.0.0.1:{port}"])
def test_tcp_connecting_forms_connect_on_real_sockets(url: str) -> None:
    server = TcpServerLink("127.0.0.1", 0)
    link = open_link(url.format(port=server.local_address[1]))
    try:
        _exchange(link, server, we_speak_first=True)
    finally:
        link.close()
        server.close()


@pytest.mark.parametrize("url", ["tcp://:{port}", "tcpin://127.0.0.1:{port}", "tcpin:127.0.0.1:{port}"])
def test_tcp_listening_forms_listen_on_real_sockets(url: str) -> None:
    link = open_link(url.format(port=0))
    assert isinstance(link, TcpServerLink)
    client = TcpLink.connect("127.0.0.1", link.local_address[1])
    try:
        _exchange(link, client, we_speak_first=False)
    finally:
        client.close()
        link.close()


@pytest.mark.parametrize("url", ["serial://{dev}:57600", "{dev},57600", "serial:{dev}", "{dev}"])
def test_serial_forms_open_a_real_terminal_device(url: str) -> None:
    """A pseudo-terminal stands in for the flight controller's USB port (pyserial opens it)."""
    import os

    controller, device = os.openpty()
    link = open_link(url.format(dev=os.ttyname(device)))
    try:
        beat = _heartbeat()
        os.write(controller, beat)
        received = b""
        while len(received) < len(beat):
            received += link.recv(5.0)
        assert received == beat
        link.send(beat)
        assert os.read(controller, 4096) == beat
    finally:
        link.close()
        os.close(controller)
        os.close(device)
