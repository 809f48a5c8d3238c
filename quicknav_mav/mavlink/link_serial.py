"""Serial link: ``serial:DEVICE[:BAUD]``, e.g. a companion computer's UART to the autopilot.

Layer: adapters (mavlink). The only module that imports pyserial (``serial``); imports the
standard library, ``errors`` and ``link`` otherwise.

A serial port is a byte stream like TCP: chunks merge and split, order is kept. It cannot tell
that the other end went away (``recv`` times out). pyserial's exceptions become ``LinkError``.
"""

from __future__ import annotations

from typing import Any

from ..errors import LinkClosed, LinkError, LinkTimeout

__all__ = ["DEFAULT_BAUD", "SerialLink"]

DEFAULT_BAUD = 57600
"""The usual telemetry-radio and ArduPilot SERIALn_BAUD default."""


class SerialLink:
    """A MAVLink link over a serial device."""

    def __init__(self, device: str, baud: int = DEFAULT_BAUD) -> None:
        import serial  # only here: pyserial is needed for serial ports alone

        self.label = f"serial:{device}:{baud}"
        self._serial_error: type[Exception] = serial.SerialException
        try:
            self._port: Any = serial.Serial(device, baudrate=baud, timeout=0, write_timeout=2.0)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise LinkError(f"{self.label}: cannot open the serial port: {exc}") from exc
        self._closed = False

    def __repr__(self) -> str:
        return f"SerialLink({self.label!r}, closed={self._closed})"

    @property
    def closed(self) -> bool:
        return self._closed

    def send(self, data: bytes) -> None:
        if self._closed:
            raise LinkClosed(f"{self.label}: send on a closed link")
        try:
            self._port.write(data)
        except (self._serial_error, OSError) as exc:
            raise LinkError(f"{self.label}: write failed: {exc}") from exc

    def recv(self, timeout_s: float) -> bytes:
        if self._closed:
            raise LinkClosed(f"{self.label}: recv on a closed link")
        try:
            self._port.timeout = max(timeout_s, 0.0)
            first: bytes = self._port.read(1)
            if not first:
                raise LinkTimeout(f"{self.label}: nothing received in {timeout_s:g} s")
            rest: bytes = self._port.read(self._port.in_waiting) if self._port.in_waiting else b""
        except (self._serial_error, OSError, TypeError) as exc:
            if self._closed:
                raise LinkClosed(f"{self.label}: closed while receiving") from exc
            raise LinkError(f"{self.label}: read failed: {exc}") from exc
        return first + rest

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._port.close()
