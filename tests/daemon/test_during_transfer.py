"""Messages the daemon's client reads during its own transfers still reach the daemon."""

from __future__ import annotations

import logging

from .helpers import CROSSING, fake_rig


def test_the_stream_request_is_answered_while_the_startup_check_reads_the_mission(caplog) -> None:
    caplog.set_level(logging.INFO, logger="quicknav_mav")
    with fake_rig("ardupilot", mission=CROSSING, vehicle="copter") as rig:
        daemon = rig.daemon()
        rig.at_time(6.0, rig.stop.request)
        daemon.run()
    requests = [r for r in caplog.records if getattr(r, "event", None) == "stream_request"]
    first = next(r for r in requests if r.stream == "MISSION_CURRENT")
    # Its COMMAND_ACK came while the start-up check downloaded the list: taken, not dropped
    # (dropped, the request ran out its 1 s and was sent again).
    assert (first.method, first.attempts) == ("set_message_interval", 1)
