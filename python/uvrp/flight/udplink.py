"""A CRTP link driver for `udp://HOST:PORT`, for Crazyflie simulators and hardware-free tests.

cflib 0.1.28's own `cflib.crtp.udpdriver` cannot talk to anything that speaks CRTP over UDP: it
sends only the packet's port as the first byte (the channel is lost), appends a checksum, UTF-8
encodes every byte >= 0x80 and, on receipt, sets only the port (the channel is always 0). cflib
0.1.29 fixed the driver, but 0.1.29 and later require numpy 2, which this project cannot use (see
pyproject.toml). So this module carries a driver with the fixed wire format, and `install()` makes
cflib use it in place of its own.

Wire format: one datagram per CRTP packet, no framing, no checksum: byte 0 is the CRTP header
(port in the high nibble, channel in the low two bits), the payload (at most 30 bytes) follows.
"""

from __future__ import annotations

import queue
import socket
import threading
from collections.abc import Callable
from urllib.parse import urlparse

import cflib.crtp
from cflib.crtp.crtpdriver import CRTPDriver
from cflib.crtp.crtpstack import CRTPPacket
from cflib.crtp.exceptions import WrongUriType
from cflib.crtp.udpdriver import UdpDriver

__all__ = ["UdpLink", "install"]

#: How often the receive thread looks up from a quiet socket to see whether it should stop.
_POLL_S = 0.05
#: A CRTP packet is a header byte and at most 30 bytes of payload; read with room to spare.
_MAX_DATAGRAM = 64


class UdpLink(CRTPDriver):
    """cflib link driver: CRTP packets as UDP datagrams to and from one peer."""

    def __init__(self) -> None:
        super().__init__()
        # Like cflib's other non-radio drivers: no request re-sending. The transport does not ack,
        # and re-sent requests to a silent peer would only pile up.
        self.needs_resending = False
        self._socket: socket.socket | None = None
        self._queue: queue.Queue[CRTPPacket] = queue.Queue()
        self._receiver: threading.Thread | None = None
        self._stop = threading.Event()
        self._link_error_callback: Callable[[str], None] | None = None
        self._send_failure: str | None = None

    def connect(self, uri: str, radio_link_statistics_callback: Callable[[dict[str, float]], None] | None,
                link_error_callback: Callable[[str], None] | None) -> None:
        """Open the link to `udp://HOST:PORT`. No link statistics (there is no radio to report)."""
        if not uri.startswith("udp://"):
            raise WrongUriType("Not a UDP URI")
        if self._socket is not None:
            raise RuntimeError("link already open")
        parsed = urlparse(uri)
        if parsed.hostname is None or parsed.port is None:
            raise ValueError(f"a UDP URI needs a host and a port (udp://HOST:PORT): {uri!r}")
        self._link_error_callback = link_error_callback
        self._send_failure = None
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        # Connected, so datagrams from anyone but the peer are dropped by the kernel, and an ICMP
        # "port unreachable" (the peer's socket is gone) surfaces as an error on this socket.
        sock.connect((parsed.hostname, parsed.port))
        sock.settimeout(_POLL_S)
        self._socket = sock
        self._stop.clear()
        self._receiver = threading.Thread(target=self._receive_loop, args=(sock,),
                                          name=f"UdpLink {parsed.hostname}:{parsed.port}", daemon=True)
        self._receiver.start()

    def send_packet(self, pk: CRTPPacket) -> None:
        sock = self._socket
        if sock is None:
            return
        try:
            sock.send(bytes((pk.header,)) + bytes(pk.data))
        except OSError as error:
            # Reported by the receive thread: the sender may be any cflib thread, holding its send
            # lock, and cflib's error handling sends packets and joins threads (the pinger, say).
            self._send_failure = f"UdpLink: could not send to the Crazyflie: {error}"

    def receive_packet(self, wait: float = 0) -> CRTPPacket | None:
        """The next received packet: `wait` 0 does not block, < 0 blocks until one arrives, > 0
        waits at most that many seconds. None when there is none."""
        try:
            if wait == 0:
                return self._queue.get(block=False)
            return self._queue.get(block=True, timeout=None if wait < 0 else wait)
        except queue.Empty:
            return None

    def close(self) -> None:
        self._stop.set()
        # cflib closes the link from inside the link-error callback, which runs on the receive
        # thread: that thread ends by itself and cannot be joined from there.
        if self._receiver is not None and self._receiver is not threading.current_thread():
            self._receiver.join()
        self._receiver = None
        if self._socket is not None:
            self._socket.close()
            self._socket = None

    def get_name(self) -> str:
        return "udp"

    def scan_interface(self, address: str | None = None) -> list[list[str]]:
        return []

    def _receive_loop(self, sock: socket.socket) -> None:
        """Queue what arrives until closed or the socket fails; a failure is reported (once: cflib
        answers it by closing the link) and ends the thread."""
        while not self._stop.is_set():
            if self._send_failure is not None:
                self._report(self._send_failure)
                return
            try:
                datagram = sock.recv(_MAX_DATAGRAM)
            except TimeoutError:
                continue
            except OSError as error:
                if not self._stop.is_set():
                    self._report(f"UdpLink: could not receive from the Crazyflie: {error}")
                return
            if datagram:  # an empty datagram carries no CRTP header: ignore it
                self._queue.put(CRTPPacket(datagram[0], datagram[1:]))

    def _report(self, message: str) -> None:
        if self._link_error_callback is not None:
            self._link_error_callback(message)


def install() -> None:
    """Make cflib open `udp://` URIs with `UdpLink` instead of its own broken `UdpDriver`.

    Initialises cflib's drivers first if nobody has (`cflib.crtp.init_drivers()`). Idempotent.
    """
    classes = cflib.crtp.CLASSES
    if not classes:
        cflib.crtp.init_drivers()
    classes[:] = [UdpLink if cls is UdpDriver else cls for cls in classes]
    if UdpLink not in classes:  # someone removed cflib's driver: still serve udp:// URIs
        classes.insert(0, UdpLink)
