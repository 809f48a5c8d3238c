"""The flying mock's ArduPilot mission rules, one by one, each as the firmware has it
(docs/firmware.md, "In flight"): the program reads storage as it stands, the running command
is a copy in memory, Copter's change detector restarts it, Plane has none, and
DO_SET_MISSION_CURRENT jumps at once."""

from __future__ import annotations

from quicknav_mav.firmware import Vehicle
from quicknav_mav.firmware.item import WireItem
from quicknav_mav.testing.autopilot_flight_ardupilot import ArduPilotProgram

HOME = WireItem(frame=0, command=16, x=-353632620, y=1491652370, z=584.0)


def waypoint(north: int) -> WireItem:
    return WireItem(frame=3, command=16, x=-353632620 + north * 90, y=1491652370, z=20.0)


def program(vehicle: Vehicle, storage: list[WireItem]) -> tuple[ArduPilotProgram, list[str]]:
    texts: list[str] = []
    mission = ArduPilotProgram(
        vehicle=vehicle,
        storage=lambda: storage,
        home=lambda: HOME,
        run_do=lambda index, item: None,
        text=lambda severity, text: texts.append(text),
    )
    mission.running = True
    mission.set_current(1)
    return mission, texts


def flying_to_item_2(vehicle: Vehicle) -> tuple[ArduPilotProgram, list[WireItem], list[str]]:
    storage = [HOME, waypoint(0), waypoint(100), waypoint(200), waypoint(300)]
    mission, texts = program(vehicle, storage)
    mission.nav_done()  # item 1 reached: flying to item 2
    assert mission.nav == (2, waypoint(100))
    mission.check_for_change()  # the detector's first look (AP_Mission_ChangeDetector keeps a copy)
    return mission, storage, texts


def test_plane_flies_on_to_the_command_in_memory_when_its_item_is_overwritten() -> None:
    mission, storage, texts = flying_to_item_2(Vehicle.PLANE)
    storage[2] = waypoint(50)  # an upload wrote a new item 2 in place
    assert not mission.check_for_change()  # Plane has no change detector
    assert mission.nav == (2, waypoint(100))  # the copy read when the command started
    mission.nav_done()
    assert mission.nav == (3, waypoint(200))  # the next item is read from storage as it stands
    assert "Auto mission changed, restarted command" not in texts


def test_copter_restarts_the_current_command_when_it_changed_at_the_same_index() -> None:
    mission, storage, texts = flying_to_item_2(Vehicle.COPTER)
    storage[2] = waypoint(50)
    assert mission.check_for_change()
    assert mission.nav == (2, waypoint(50))
    assert texts[-1] == "Auto mission changed, restarted command"


def test_copter_restarts_when_one_of_the_next_two_nav_commands_changed_but_not_further() -> None:
    mission, storage, _ = flying_to_item_2(Vehicle.COPTER)
    storage[3] = waypoint(250)  # the next nav command: compared
    assert mission.check_for_change()
    mission, storage, _ = flying_to_item_2(Vehicle.COPTER)
    storage.append(waypoint(400))
    storage.append(waypoint(500))
    mission.check_for_change()
    storage[5] = waypoint(450)  # the fourth nav command from the current: not compared
    assert not mission.check_for_change()
    assert mission.nav == (2, waypoint(100))


def test_a_half_written_list_ends_the_mission_when_the_vehicle_reads_past_it() -> None:
    mission, storage, texts = flying_to_item_2(Vehicle.PLANE)
    del storage[3:]  # MISSION_COUNT truncated the list; items 3... not written yet
    mission.nav_done()
    assert mission.complete and mission.nav is None
    assert texts[-1] == "Mission complete"


def test_do_set_mission_current_starts_the_command_at_once() -> None:
    mission, storage, _ = flying_to_item_2(Vehicle.PLANE)
    storage[2] = waypoint(50)
    assert mission.set_current(2)  # handle_command_do_set_mission_current -> set_current_cmd
    assert mission.nav == (2, waypoint(50))
    assert not mission.set_current(len(storage))  # past the list: refused
