"""Reading a vehicle's parameters (PARAM_REQUEST_READ / PARAM_VALUE) from the mock autopilot,
which serves each firmware's defaults and ``--param`` overrides as the firmware does."""

from __future__ import annotations

import math
import struct

import pytest

from quicknav_mav.flight import DEFAULTS, Vehicle
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.messages import Heartbeat, OtherMessage
from quicknav_mav.mavlink.params import decode_param_value, read_parameters, read_vehicle_params
from quicknav_mav.mavlink.wire_items import Flavour
from quicknav_mav.testing.autopilot_params import ParamServer, parse_param_overrides
from quicknav_mav.testing.faults import Faults, FaultyLink

from .conftest import LinkRig, make_rig


def _client(rig: LinkRig) -> MissionClient:
    return MissionClient(rig.ground, rig.clock, heartbeat_timeout_s=rig.timeouts(fake=5.0, udp=5.0))


@pytest.mark.parametrize(("flavour", "vehicle"), [("ardupilot", Vehicle.COPTER), ("px4", Vehicle.PX4_MC)])
def test_reads_the_firmware_defaults_over_each_link(
    link_pair: LinkRig, flavour: str, vehicle: Vehicle
) -> None:
    link_pair.autopilot(flavour=flavour)
    names = [row.name for row in DEFAULTS[vehicle]]
    reading = read_parameters(_client(link_pair), names, timeout_s=link_pair.timeouts(fake=1.0, udp=1.0))
    assert reading.missing == ()
    assert reading.values == {row.name: pytest.approx(row.value) for row in DEFAULTS[vehicle]}
    assert reading.requests == len(names)  # one burst: every answer came back


def test_overrides_and_names_the_vehicle_lacks(link_pair: LinkRig) -> None:
    link_pair.autopilot(
        flavour="ardupilot", vehicle=Vehicle.PLANE, parameters={"WP_RADIUS": 45, "ROLL_LIMIT_DEG": 35}
    )
    reading = read_parameters(
        _client(link_pair),
        ["WP_RADIUS", "ROLL_LIMIT_DEG", "WPNAV_RADIUS"],
        timeout_s=link_pair.timeouts(fake=0.5, udp=0.3),
    )
    assert reading.values == {"WP_RADIUS": 45.0, "ROLL_LIMIT_DEG": 35.0}
    # a Plane has no WPNAV_RADIUS: never answered, asked three times, then absent
    assert reading.missing == ("WPNAV_RADIUS",)
    assert reading.requests == 2 + 3


def test_px4_integers_are_decoded_byte_for_byte(link_pair: LinkRig) -> None:
    link_pair.autopilot(flavour="px4")
    reading = read_parameters(
        _client(link_pair), ["SYS_AUTOSTART"], timeout_s=link_pair.timeouts(fake=1.0, udp=1.0)
    )
    assert reading.values == {"SYS_AUTOSTART": 4001.0}


def test_decode_param_value_by_flavour() -> None:
    bits = struct.unpack("<f", struct.pack("<i", 4001))[0]
    message = OtherMessage(
        name="PARAM_VALUE", fields=(("param_id", "SYS_AUTOSTART"), ("param_value", bits), ("param_type", 6))
    )
    assert decode_param_value(message, Flavour.PX4) == ("SYS_AUTOSTART", 4001.0)
    # ArduPilot sends the value itself as a float: the same bits mean a tiny number
    name, value = decode_param_value(message, Flavour.ARDUPILOT)  # type: ignore[misc]
    assert name == "SYS_AUTOSTART" and value != 4001.0
    nan = OtherMessage(
        name="PARAM_VALUE", fields=(("param_id", b"X\0\0"), ("param_value", math.nan), ("param_type", 9))
    )
    assert decode_param_value(nan, Flavour.ARDUPILOT) is None
    assert decode_param_value(OtherMessage(name="STATUSTEXT"), Flavour.PX4) is None


def test_server_answers_as_each_firmware() -> None:
    copter = ParamServer(Vehicle.COPTER, {"WPNAV_RADIUS": 350})
    read = OtherMessage(
        name="PARAM_REQUEST_READ", fields=(("param_id", b"WPNAV_RADIUS"), ("param_index", -1))
    )
    (value,) = copter.answer(read)
    assert isinstance(value, OtherMessage)
    assert value.get("param_value") == 350.0 and value.get("param_type") == 9
    unknown = OtherMessage(name="PARAM_REQUEST_READ", fields=(("param_id", b"NO_SUCH"), ("param_index", -1)))
    assert copter.answer(unknown) == []  # no answer, as AP_Param::find failing
    listing = copter.answer(OtherMessage(name="PARAM_REQUEST_LIST"))
    names = [m.get("param_id") for m in listing]  # type: ignore[union-attr]
    assert names == sorted(names) and len(names) == listing[0].get("param_count")  # type: ignore[union-attr]
    by_index = OtherMessage(name="PARAM_REQUEST_READ", fields=(("param_id", b""), ("param_index", 1)))
    assert copter.answer(by_index)[0].get("param_id") == names[1]  # type: ignore[union-attr]
    past = OtherMessage(name="PARAM_REQUEST_READ", fields=(("param_id", b""), ("param_index", len(names))))
    assert copter.answer(past) == []
    px4 = ParamServer(Vehicle.PX4_MC).answer(OtherMessage(name="PARAM_REQUEST_LIST"))
    assert px4[0].get("param_id") == b"_HASH_CHECK" and px4[0].get("param_index") == -1  # type: ignore[union-attr]


def test_param_overrides_parsing() -> None:
    assert parse_param_overrides(["wpnav_radius=350", "NAV_ACC_RAD = 2.5"]) == {
        "WPNAV_RADIUS": 350.0,
        "NAV_ACC_RAD": 2.5,
    }
    for bad in ["WPNAV_RADIUS", "=3", "X=abc", "X=nan", "A_NAME_LONGER_THAN_16=1"]:
        with pytest.raises(ValueError, match="--param"):
            parse_param_overrides([bad])


def test_an_old_or_new_name_is_one_parameter_and_other_traffic_is_handed_on(link_pair: LinkRig) -> None:
    """ArduCopter 4.x has WPNAV_RADIUS, not the newer WP_RADIUS_M: the reader waits for one of
    the two, not for the full retries of the other."""
    link_pair.autopilot(flavour="ardupilot", parameters={"WPNAV_RADIUS": 350})
    client = _client(link_pair)
    others: list[object] = []
    clock = link_pair.clock
    started = clock.monotonic()
    params = read_vehicle_params(
        client, Vehicle.COPTER, timeout_s=link_pair.timeouts(fake=1.0, udp=1.0), on_message=others.append
    )
    assert params is not None and params.value("WPNAV_RADIUS") == 350.0 and params.source == "the vehicle"
    # one burst, answered: well under the three timeouts a missing name costs
    assert clock.monotonic() - started < link_pair.timeouts(fake=1.0, udp=1.0)
    assert not [m for m in others if isinstance(m, OtherMessage) and m.name == "PARAM_VALUE"]


def test_what_arrives_while_reading_is_handed_on(link_pair: LinkRig) -> None:
    """A name the vehicle lacks keeps the reader waiting through its retries; what else the link
    shows meanwhile (the autopilot's 1 Hz HEARTBEATs) goes to ``on_message`` (the daemon's
    watcher) instead of being lost."""
    link_pair.autopilot(flavour="ardupilot")
    others: list[object] = []
    reading = read_parameters(
        _client(link_pair),
        ["NO_SUCH_PARAM"],
        timeout_s=link_pair.timeouts(fake=1.0, udp=0.8),
        on_message=others.append,
    )
    assert reading.missing == ("NO_SUCH_PARAM",)
    assert sum(isinstance(m, Heartbeat) for m in others) >= 2


def test_the_vehicle_type_comes_from_the_heartbeat(link_pair: LinkRig) -> None:
    link_pair.autopilot(flavour="px4", parameters={"NAV_ACC_RAD": 4})
    params = read_vehicle_params(_client(link_pair), timeout_s=link_pair.timeouts(fake=1.0, udp=1.0))
    assert params is not None and params.vehicle is Vehicle.PX4_MC and params.value("NAV_ACC_RAD") == 4.0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_lost_duplicated_and_reordered_answers_are_asked_for_again(seed: int) -> None:
    """Over a link that drops a third of the frames each way (and duplicates and reorders
    some), the reader asks again for what did not come back and ends with every value the
    vehicle has, never a wrong one."""
    rig = make_rig("memory")
    try:
        rig.autopilot(flavour="ardupilot", vehicle=Vehicle.COPTER, parameters={"WPNAV_RADIUS": 350})
        messy = Faults(drop=0.3, duplicate=0.1, reorder=0.1)
        faulty = FaultyLink(rig.ground, rig.clock, outbound=messy, inbound=messy, seed=seed)
        client = MissionClient(faulty, rig.clock, heartbeat_timeout_s=10.0)
        names = [row.name for row in DEFAULTS[Vehicle.COPTER]]
        reading = read_parameters(client, names, timeout_s=1.0, attempts=8)
        assert faulty.outbound.dropped + faulty.inbound.dropped > 0  # the faults hit
        assert reading.missing == ()
        expected = {row.name: row.value for row in DEFAULTS[Vehicle.COPTER]} | {"WPNAV_RADIUS": 350.0}
        assert reading.values == {name: pytest.approx(value) for name, value in expected.items()}
        assert reading.requests > len(names)  # lost ones were asked for again
    finally:
        rig.close()
