"""Where the mission file corpus is: $QUICKNAV_CORPUS, ../shared/corpus, or tests/data/corpus."""

from __future__ import annotations

import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SHARED = REPO / ".." / "shared" / "corpus"
COPY = REPO / "tests" / "data" / "corpus"


def corpus_dir() -> Path:
    """The corpus to test against; the shared one when present, so new files get tested."""
    configured = os.environ.get("QUICKNAV_CORPUS")
    if configured:
        return Path(configured)
    if SHARED.is_dir():
        return SHARED.resolve()
    return COPY


CORPUS = corpus_dir()

# The malformed files (PROVENANCE.md), with the error each must raise: (file, error class name,
# line or None, item or None, field).
MALFORMED = {
    "waypoints/ardupilot__ArduCopter_Tests-MissionPreArms-inf_loop.txt": (
        "WaypointsFormatError",
        5,
        None,
        "seq",
    ),
    "waypoints/fence_test__mission.txt": ("WaypointsFormatError", 1, None, "header"),
    "plan/mavsdk__test_plans-qgroundcontrol_sample_with_structured_scan.plan": (
        "UnsupportedItemError",
        None,
        "mission.items[1]",
        "complexItemType",
    ),
    "plan/mavsdk__test_plans-qgroundcontrol_sample_with_survey_missing_items.plan": (
        "PlanFormatError",
        None,
        "mission.items[1]",
        "TransectStyleComplexItem.Items",
    ),
    "plan/mavsdk__test_plans-qgroundcontrol_sample_with_survey_wrong_version.plan": (
        "PlanFormatError",
        None,
        "mission.items[1]",
        "version",
    ),
    "plan/mavsdk__test_plans-qgroundcontrol_sample_wrong_mission_version.plan": (
        "PlanFormatError",
        None,
        "mission",
        "version",
    ),
    "plan/mavsdk__test_plans-qgroundcontrol_sample_wrong_overall_version.plan": (
        "PlanFormatError",
        None,
        None,
        "version",
    ),
    "plan/px4__test-mavsdk_tests-fw_mission.plan": ("PlanFormatError", 82, None, None),
}


def corpus_files(*folders: str) -> list[str]:
    """Relative names of the corpus files in ``folders`` (sorted), without the tlog."""
    names = []
    for folder in folders:
        names.extend(f"{folder}/{p.name}" for p in sorted((CORPUS / folder).iterdir()) if p.is_file())
    return names


def valid_files(*folders: str) -> list[str]:
    return [name for name in corpus_files(*folders) if name not in MALFORMED]


FLIGHT_LOG = "tlog/dronekit__examples-flight_replay-flight.tlog"
"""The corpus's 23-minute ArduPilot telemetry log (76,792 records, no mission transfer)."""


def flight_log() -> Path:
    """The corpus flight log: in the corpus in use, else in the repository's copy."""
    for base in (CORPUS, COPY):
        if (base / FLIGHT_LOG).is_file():
            return base / FLIGHT_LOG
    raise AssertionError(f"the corpus log {FLIGHT_LOG} is in neither {CORPUS} nor {COPY}")
