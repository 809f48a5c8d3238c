"""The firmware model's shortcuts give what the plain rule gives, for any item.

``changes`` returns at once when the stored item equals the sent one field by field and looks
only at the fields that differ; ArduPilot's ``refusal`` skips its per-param NaN/inf checks when
the params' sum is finite; ``stored_altitude_m`` is cached. Each is compared here with the
plain version (written out below, as the model had it) over random items, every vehicle.
"""

from __future__ import annotations

import math

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from quicknav_mav.firmware import Target, WireItem, ardupilot, changes, refusal
from quicknav_mav.firmware.model import Change, _why, stored
from quicknav_mav.firmware.vehicle import Vehicle

_SYNONYMS = {5: 0, 6: 3, 11: 10}
_NAMES = ("command", "frame", "param1", "param2", "param3", "param4", "x", "y", "z", "autocontinue")

# Values the firmware rules treat specially: 0, NaN, inf, negatives, fractions, big ints.
params = st.one_of(
    st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 300.0, 70000.0, math.nan, math.inf, -math.inf]),
    st.floats(width=32, allow_nan=True, allow_infinity=True),
)
commands = st.one_of(
    st.sampled_from(
        [0, 16, 17, 18, 19, 20, 21, 22, 31, 80, 82, 84, 85, 93, 112, 177, 178, 183, 201, 206, 5001]
    ),
    st.integers(0, 65535),
)
items = st.builds(
    WireItem,
    frame=st.sampled_from([0, 1, 2, 3, 5, 6, 10, 11, 4, 7]),
    command=commands,
    current=st.integers(0, 2),
    autocontinue=st.integers(0, 3),
    param1=params, param2=params, param3=params, param4=params,
    x=st.integers(-(2**31), 2**31 - 1), y=st.integers(-(2**31), 2**31 - 1),
    z=st.one_of(params, st.floats(-1000, 10000, width=32)),
)  # fmt: skip
targets = st.builds(
    Target,
    vehicle=st.sampled_from(list(Vehicle)),
    version=st.sampled_from([None, (4, 2), (4, 4), (4, 6), (1, 15)]),
)


def plain_changes(item: WireItem, target: Target) -> list[Change]:
    """``changes`` without shortcuts: every field converted and compared."""
    kept = stored(item, target)
    out: list[Change] = []
    for name in _NAMES:
        sent_value, kept_value = float(getattr(item, name)), float(getattr(kept, name))
        if name == "frame" and _SYNONYMS.get(int(sent_value), int(sent_value)) == _SYNONYMS.get(
            int(kept_value), int(kept_value)
        ):
            continue
        if not ((math.isnan(sent_value) and math.isnan(kept_value)) or sent_value == kept_value):
            out.append(Change(name, sent_value, kept_value, _why(item, name, target)))
    return out


def first_bad_param(item: WireItem) -> tuple[int, str] | None:
    """ArduPilot's ``sanity_check_params`` one param at a time: (index, kind) of the first."""
    spec = ardupilot.COMMANDS.get(item.command)
    nan_ok = spec.nan_ok if spec is not None else frozenset()
    for index, value in enumerate((item.param1, item.param2, item.param3, item.param4), start=1):
        if math.isinf(value):
            return index, "infinite"
        if math.isnan(value) and index not in nan_ok:
            return index, "NaN"
    return None


def same(a: list[Change], b: list[Change]) -> bool:
    return repr(a) == repr(b)  # NaN equal to NaN


@settings(max_examples=600, deadline=None)
@given(item=items, target=targets)
def test_changes_are_the_plain_rules(item: WireItem, target: Target) -> None:
    # PX4's ROI with a NaN/inf param1 (C's (int) cast of it) is not modelled: refusal raises.
    assume(not (item.command in (80, 201) and not math.isfinite(item.param1)))
    if refusal(item, target) is not None:
        return  # ``changes`` is asked only of items the firmware accepts
    assert same(changes(item, target), plain_changes(item, target))


@settings(max_examples=600, deadline=None)
@given(item=items, vehicle=st.sampled_from([Vehicle.COPTER, Vehicle.PLANE, Vehicle.ROVER]))
def test_ardupilots_param_check_is_the_one_by_one_check(item: WireItem, vehicle: Vehicle) -> None:
    refused = ardupilot.refusal(item, vehicle, (4, 6))
    bad = first_bad_param(item)
    if bad is None:
        assert refused is None or "sanity_check_params" not in refused.why
    else:
        index, kind = bad
        assert refused is not None
        assert (refused.field, refused.why) == (f"param{index}", f"{kind} is refused by sanity_check_params")


@given(z=st.floats(-80_000, 80_000, width=32), terrain=st.booleans())
def test_the_cached_altitude_is_the_computed_one(z: float, terrain: bool) -> None:
    assert ardupilot.stored_altitude_m(z, terrain) == ardupilot.stored_altitude_m.__wrapped__(z, terrain)
    assert ardupilot.stored_altitude_m(-z, terrain) == ardupilot.stored_altitude_m.__wrapped__(-z, terrain)


def test_a_stored_target_knows_its_firmware() -> None:
    for vehicle in Vehicle:
        assert Target(vehicle).firmware is vehicle.firmware
        assert Target(vehicle) == Target(vehicle) and hash(Target(vehicle)) == hash(Target(vehicle))
    assert "firmware" not in repr(Target(Vehicle.COPTER))
