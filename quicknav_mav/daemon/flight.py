"""The daemon's flight model: the vehicle's parameters, read once per connection.

Layer: edge (daemon). Reads the ``params`` file, or the vehicle's own parameters over the link
(``mavlink.params``: PARAM_REQUEST_READ), the first time a rewrite needs them; every other
message that arrives while it reads goes to ``observe`` (the watcher), so an upload seen
meanwhile is not lost. ``docs/flight.md`` section 4.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

from ..flight import VehicleParams, vehicle_from_heartbeat
from ..formats.params import guess_vehicle, read_params
from ..mavlink.client import MissionClient
from ..mavlink.messages import Message
from ..mavlink.params import read_vehicle_params
from ..rewriting.flyable import FlightOptions
from .config import DaemonSettings

__all__ = ["VehicleFlight"]

log = logging.getLogger(__name__)


class VehicleFlight:
    """The flight options for one connection (``flight_model``, ``params``, ``flight_lever``,
    ``flight_policy``)."""

    def __init__(
        self, settings: DaemonSettings, client: MissionClient, observe: Callable[[Message], None]
    ) -> None:
        self.settings = settings
        self.client = client
        self.observe = observe
        self.params: VehicleParams | None = None
        """Read on first use; kept for the connection."""

    def options(self) -> FlightOptions | None:
        """The options, the parameters read on first use; None with ``flight_model: off`` or an
        autopilot the flight model does not know."""
        settings = self.settings
        if settings.flight_model == "off":
            return None
        if self.params is None:
            self.params = self._read()
            if self.params is None:
                return None
            log.info(
                "flight model: %s",
                self.params.describe(),
                extra={"event": "flight_params", "vehicle": self.params.vehicle.value},
            )
        return FlightOptions(params=self.params, lever=settings.flight_lever, policy=settings.flight_policy)

    def _read(self) -> VehicleParams | None:
        path = self.settings.params
        if not path:
            return read_vehicle_params(self.client, on_message=self.observe)
        read = read_params(path)
        heartbeat = self.client.heartbeat or self.client.wait_heartbeat()
        vehicle = guess_vehicle(read) or vehicle_from_heartbeat(heartbeat.autopilot, heartbeat.type)
        return None if vehicle is None else VehicleParams.from_mapping(vehicle, read.values, source=path)
