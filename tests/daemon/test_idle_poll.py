"""The timed poll reads the vehicle without busy polling; every other check keeps it.

The poll usually finds what it read last time and nobody waits for it, so spinning on the socket
for each item's answer only costs CPU on a companion computer that has other work
(docs/performance.md, "Idle daemon"). A check the vehicle raised (a new plan id, an upload seen)
is answered as fast as the link allows.
"""

from __future__ import annotations

from typing import Any

import pytest

from quicknav_mav.daemon.cycle import CheckRunner
from quicknav_mav.daemon.watcher import Reason
from quicknav_mav.mavlink.client import MissionClient

from .helpers import CROSSING, fake_rig


def test_only_the_timed_poll_downloads_without_busy_polling(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[tuple[frozenset[Reason], float]] = []
    download = CheckRunner._download
    count = MissionClient.count

    def recording(self: CheckRunner, check: Any, **kwargs: Any) -> Any:
        seen.append((check.reasons, self.client.config.busy_poll_s))
        return download(self, check, **kwargs)

    counted: list[float] = []

    def counting(self: MissionClient, *args: Any) -> Any:
        counted.append(self.config.busy_poll_s)
        return count(self, *args)

    monkeypatch.setattr(CheckRunner, "_download", recording)
    monkeypatch.setattr(MissionClient, "count", counting)
    configs: list[float] = []
    with fake_rig(flavour="ardupilot", vehicle="copter", mission=CROSSING) as rig:
        daemon = rig.daemon(busy_poll=0.002, full_poll_interval=2.0)
        rig.at_time(6.0, rig.stop.request)
        original_upload = MissionClient.upload

        def upload(self: MissionClient, *args: Any, **kwargs: Any) -> Any:
            configs.append(self.config.busy_poll_s)
            return original_upload(self, *args, **kwargs)

        monkeypatch.setattr(MissionClient, "upload", upload)
        daemon.run()
    polls = [busy for reasons, busy in seen if reasons == {Reason.POLL}]
    others = [busy for reasons, busy in seen if reasons != {Reason.POLL}]
    assert len(polls) >= 2 and others, seen  # a startup check, then a full poll every 2 s
    assert set(polls) == {0.0}, seen
    assert len(counted) >= 2 and set(counted) == {0.0}, counted  # the light polls in between
    assert set(others) == {0.002}, seen
    assert configs == [0.002]  # the rewrite's upload (after the startup check) polls as configured
