"""What "the read-back matches the upload" means, exactly: ``VerifyPolicy`` and ``compare_missions``.

Layer: adapters (mavlink). Pure: imports ``mission.model`` and ``wire_items``.

Both sides are compared after passing through the wire encoding (``quantized_fields``, the
fields of ``quantize_item`` without building the item): params
and z as float32, x/y as degE7 (or metres*1e4, or raw ints). So float32 and degE7 rounding is
never a mismatch, for any autopilot: the wire cannot carry more, and every autopilot stores at
least that. On top of that, these differences are tolerated, and nothing else:

* **Frame synonyms** (always): 0/5 (AMSL), 3/6 (relative), 10/11 (terrain). MAVLink calls the
  ``_INT`` frames synonyms, and both ArduPilot and PX4 report the non-INT frame back.
* **ArduPilot only:**
  - the home item (seq 0) is the vehicle's own: ArduPilot returns its current home there,
    whatever was uploaded;
  - ``autocontinue``: ArduPilot always reports 1 on download;
  - z within 1 cm: ArduPilot stores altitudes as integer centimetres;
  - in a FENCE list, z and the frame's altitude reference (any global frame matches any other):
    ArduPilot's fence has no altitudes and reads z back as 0.
* ``current`` is never compared (it is not part of ``wire_fields()``; ArduPilot derives it from
  the running mission).

Everything else — command, params 1-4, x/y, z beyond the tolerance, the number of items, the
mission type — must match.

**Against the firmware model** (``VerifyPolicy.for_target``, what the client uses for MISSION
lists of ArduPilot and PX4): the read-back is compared with what the firmware model says that
firmware stores for what was sent (``expected_read_back``: no yaw on ArduPilot, altitudes in
cm, DO items in frame 0, PX4's _INT frames and wrapped yaw...), exactly, with no tolerance but
the home item: any difference the model does not predict fails (a changed latitude still does).
``preflight`` says before the upload which items the firmware refuses and which fields it will
drop or change.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, replace

from ..errors import InvalidMissionError
from ..firmware import Firmware, Target, WireItem
from ..firmware import model as firmware
from ..firmware.item import ITEM_FIELDS
from ..mission.model import Frame, Mission, MissionItem, MissionType, command_name, is_global_frame
from .messages import MissionItemInt
from .wire_items import Flavour, mission_from_wire, mission_to_wire, quantized_fields

__all__ = ["VerifyPolicy", "compare_missions", "expected_read_back", "preflight", "stored_mission"]

_SYNONYMS: dict[int, int] = {
    Frame.GLOBAL_INT: Frame.GLOBAL,
    Frame.GLOBAL_RELATIVE_ALT_INT: Frame.GLOBAL_RELATIVE_ALT,
    Frame.GLOBAL_TERRAIN_ALT_INT: Frame.GLOBAL_TERRAIN_ALT,
}
_FIELDS = (
    "command",
    "frame",
    "param1",
    "param2",
    "param3",
    "param4",
    "x",
    "y",
    "z",
    "autocontinue",
    "mission_type",
)


@dataclass(frozen=True, slots=True)
class VerifyPolicy:
    """Which read-back differences are tolerated (see the module docstring).

    Attributes:
        compare_home: compare the seq-0 home item.
        compare_autocontinue: compare the autocontinue flag.
        z_tolerance_m: largest tolerated |z sent - z read| after float32 rounding.
        frame_synonyms: treat the _INT global frames as their non-INT synonyms.
        fence_altitudes: compare z and the altitude reference of FENCE items.
    """

    compare_home: bool = False
    compare_autocontinue: bool = True
    z_tolerance_m: float = 0.0
    frame_synonyms: bool = True
    fence_altitudes: bool = True

    @classmethod
    def for_target(cls, target: Target, flavour: Flavour, mission_type: MissionType) -> VerifyPolicy:
        """Exact comparison with the model's prediction (MISSION lists of ArduPilot and PX4);
        the flavour's tolerances otherwise (FENCE and RALLY are not modelled)."""
        if mission_type != MissionType.MISSION or target.firmware is Firmware.GENERIC:
            return cls.for_flavour(flavour)
        return cls(compare_home=False, compare_autocontinue=True, z_tolerance_m=0.0, frame_synonyms=False)

    @classmethod
    def for_flavour(cls, flavour: Flavour) -> VerifyPolicy:
        if flavour is Flavour.ARDUPILOT:
            return cls(
                compare_home=False, compare_autocontinue=False, z_tolerance_m=0.01, fence_altitudes=False
            )
        return cls()


def _frame(frame: int, policy: VerifyPolicy) -> int:
    return _SYNONYMS.get(frame, frame) if policy.frame_synonyms else frame


def _item_differences(seq: int, sent: MissionItem, got: MissionItem, policy: VerifyPolicy) -> list[str]:
    sent_fields = quantized_fields(sent)
    got_fields = quantized_fields(got)
    if sent_fields == got_fields and policy.z_tolerance_m >= 0:
        return []  # identical on the wire: no rule below can find a difference
    heightless = sent.mission_type == MissionType.FENCE and not policy.fence_altitudes
    out: list[str] = []
    for name, left, right in zip(_FIELDS, sent_fields, got_fields, strict=True):
        if name == "autocontinue" and not policy.compare_autocontinue:
            continue
        if name == "z" and heightless:
            continue
        if name == "frame":
            assert isinstance(left, int) and isinstance(right, int)
            if _frame(left, policy) == _frame(right, policy):
                continue
            if heightless and is_global_frame(left) and is_global_frame(right):
                continue
        elif name == "z" and isinstance(left, float) and isinstance(right, float):
            if abs(left - right) <= policy.z_tolerance_m:
                continue
        elif left == right:
            continue
        out.append(f"seq {seq} ({command_name(sent.command)}): {name} sent {left!r}, read back {right!r}")
    return out


def compare_missions(sent: Mission, read_back: Mission, policy: VerifyPolicy) -> list[str]:
    """Every difference that ``policy`` does not tolerate, as readable lines (empty = match).

    Seqs in the lines are the model's (home is 0, ``items[i]`` is ``i + 1``).
    """
    out: list[str] = []
    if sent.mission_type != read_back.mission_type:
        out.append(f"mission type sent {sent.mission_type.name}, read back {read_back.mission_type.name}")
    if len(sent.items) != len(read_back.items):
        out.append(f"sent {len(sent.items)} items, read back {len(read_back.items)}")
    if policy.compare_home and sent.home is not None:
        if read_back.home is None:
            out.append("seq 0 (home): sent, but none read back")
        else:
            out.extend(_item_differences(0, sent.home, read_back.home, policy))
    for index, (a, b) in enumerate(zip(sent.items, read_back.items, strict=False)):
        out.extend(_item_differences(Mission.seq_of(index), a, b, policy))
    return out


def _wire_item(message: MissionItemInt) -> WireItem:
    return WireItem(**{name: getattr(message, name) for name in ITEM_FIELDS})


def _first_item_seq(flavour: Flavour, mission_type: MissionType) -> int:
    """The wire seq of ``items[0]``: 1 after ArduPilot's home, else 0."""
    return 1 if (flavour.home_on_wire and mission_type == MissionType.MISSION) else 0


def expected_read_back(
    wire: Sequence[MissionItemInt], target: Target, flavour: Flavour, mission_type: MissionType
) -> Mission:
    """What a download returns after ``wire`` was uploaded to ``target``, per the firmware model."""
    kept = [
        replace(message, **{
            name: getattr(firmware.stored(_wire_item(message), target, int(mission_type)), name)
            for name in ITEM_FIELDS
        })  # fmt: skip
        for message in wire
    ]
    return mission_from_wire(kept, flavour, mission_type)


def _value(value: float) -> str:
    return f"{value:g}"


def preflight(
    wire: Sequence[MissionItemInt], target: Target, flavour: Flavour, mission_type: MissionType
) -> tuple[str, ...]:
    """What ``target`` will change of ``wire``, one line per command and field; refusals raise.

    Seqs in the lines are the model's (home 0, ``items[i]`` is ``i + 1``).

    Raises:
        InvalidMissionError: an item the firmware refuses, naming its seq, command and field,
            with the MAV_MISSION_RESULT it would answer (nothing has been sent).
    """
    first = _first_item_seq(flavour, mission_type)
    grouped: dict[tuple[str, str, str], list[tuple[int, float, float]]] = defaultdict(list)
    for index, message in enumerate(wire[first:]):
        seq = Mission.seq_of(index)
        item = _wire_item(message)
        refused = firmware.refusal(item, target, int(mission_type))
        name = command_name(item.command)
        if refused is not None:
            sent = getattr(item, refused.field, None)
            shown = f" = {_value(float(sent))}" if isinstance(sent, int | float) and refused.field != "command" else ""
            raise InvalidMissionError(
                f"{target.describe()} refuses {name}'s {refused.field}{shown} with "
                f"MAV_MISSION_{refused.result_name} ({refused.why}); nothing was sent",
                item=seq,
                field=refused.field,
            )
        for change in firmware.changes(item, target, int(mission_type)):
            grouped[(name, change.field, change.why)].append((seq, change.sent, change.kept))
    lines: list[str] = []
    for (name, field, why), where in grouped.items():
        seqs = ", ".join(str(seq) for seq, _, _ in where[:8]) + (" ..." if len(where) > 8 else "")
        _, sent, kept = where[0]
        noun = "item" if len(where) == 1 else "items"
        lines.append(f"{name} {field} {why}: {noun} {seqs} ({_value(sent)} reads back as {_value(kept)})")
    return tuple(lines)


def stored_mission(mission: Mission, target: Target, flavour: Flavour) -> Mission:
    """``mission`` as ``target`` keeps it: what a download returns after uploading it.

    ArduPilot's seq 0 reads back as the vehicle's home, not as ``mission.home``: compare with
    ``compare_home=False`` (every policy here does).

    Raises:
        InvalidMissionError: an item the wire cannot carry.
    """
    wire = mission_to_wire(mission, flavour, target_system=1, target_component=1)
    return expected_read_back(wire, target, flavour, mission.mission_type)
