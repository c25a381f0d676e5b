"""The order input: UDP sockets read so that a flood from one sender cannot shut out another.

All senders share one socket bound to --cmd-in, and the kernel queues their datagrams in one
receive buffer. Once a flood has filled it, the kernel drops every new datagram, whoever sent it:
a good controller then loses its orders with the flood's, and times out. Reading faster only
helps as long as the reader outruns the flood, which any local process can outrun. So:

* **A queue of its own for each good sender** (Linux >= 5.7): after a sender's first accepted
  order, a second socket is bound to the same address (SO_REUSEPORT) and connected to that
  sender, and the kernel delivers that sender's datagrams to it, not to the shared queue. A flood
  from any other address or port then fills only the shared queue. At most `max_peers` such
  sockets; the one whose sender gave its last good order longest ago is closed first.
* **Fair reading**: each round reads a batch of BATCH datagrams from every queue in turn, the
  shared one first (so that without a flood datagrams are read in the order they came), until
  every queue is empty or the caller's time or count runs out (the runner gives a flood at most
  half of each wait: it costs idle time, not steps).
* **Bounded cost per datagram**: at most MAX_DATAGRAM + 1 bytes are read (more is refused
  whole), and the caller's handler is cheap for garbage (commands.parse_datagram).

A sender's datagrams in its own queue were all sent after any of its datagrams still waiting in
the shared queue (those were queued before the connection existed). Once its own queue has
delivered, one read later from the shared queue is older than an order already applied: it is
handed over marked `overtaken` (the caller refuses it as stale), so orders never go backwards.

SO_REUSEPORT is set on the shared socket only after it is bound, so an ordinary bind of the same
port by anyone (another bench, say) still fails with "address in use"; only sockets of the same
user that ask for port sharing can join, and the bench's own peer sockets are the only ones that do.
"""
from __future__ import annotations

import platform
import re
import socket
import sys
import time
from collections import OrderedDict
from typing import Callable, Optional

from .commands import MAX_DATAGRAM

#: datagrams read from one queue before the next queue's turn
BATCH = 8
#: senders with a queue of their own
MAX_PEERS = 8
#: receive buffer asked for on the shared socket [bytes] (the kernel caps it at net.core.rmem_max):
#: a burst waits there instead of being dropped
SHARED_RCVBUF = 1 << 20


def kernel_prefers_connected() -> bool:
    """True where a SO_REUSEPORT group hands a connected socket all of its peer's datagrams.

    Linux since 5.7 ("udp: correct reuseport selection with connected sockets"); before it, and
    elsewhere, the group would spread datagrams over its sockets by hash, so peer sockets are not
    used (everything goes through the shared socket, still read fairly).
    """
    if not sys.platform.startswith("linux") or not hasattr(socket, "SO_REUSEPORT"):
        return False
    m = re.match(r"(\d+)\.(\d+)", platform.release())
    return bool(m) and (int(m.group(1)), int(m.group(2))) >= (5, 7)


class _Peer:
    __slots__ = ("sock", "delivered")

    def __init__(self, sock: socket.socket):
        self.sock, self.delivered = sock, False


class Inbox:
    """The command sockets at `address` (host, port; port 0 = any free port).

    `handle(data, sender, overtaken) -> bool` is called for every datagram and returns True when
    it carried an accepted order (which gives its sender a queue of its own). `on_error(msg)`
    reports a socket error (not fatal). `peers` False uses the shared socket only.
    """

    def __init__(self, address: tuple, handle: Callable[[bytes, tuple, bool], bool],
                 on_error: Callable[[str], None] = lambda msg: None, max_peers: int = MAX_PEERS,
                 peers: Optional[bool] = None, clock: Callable[[], float] = time.monotonic):
        self.handle, self.on_error, self.clock = handle, on_error, clock
        self.max_peers = max_peers
        self.use_peers = (kernel_prefers_connected() if peers is None else peers) and max_peers > 0
        self.shared = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            try:
                self.shared.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, SHARED_RCVBUF)
            except OSError:
                pass  # the default buffer still works
            self.shared.bind(address)
            self.shared.setblocking(False)
            if self.use_peers:
                self.shared.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        except BaseException:
            self.shared.close()
            raise
        self.address = self.shared.getsockname()
        self.peers: OrderedDict = OrderedDict()  # sender -> _Peer, the most recent good order last
        self._promote: list = []

    def sockets(self) -> list:
        """Every socket to wait on (for select)."""
        return [p.sock for p in self.peers.values()] + [self.shared]

    def read(self, until: Optional[float] = None, budget: Optional[int] = None) -> tuple[int, bool]:
        """Read datagrams round-robin until every queue is empty, the clock reaches `until` or
        `budget` datagrams are read; returns (datagrams read, whether every queue was read empty).
        With neither bound it reads until the queues are empty, which a sustained flood never lets
        happen: the runner always gives one."""
        live = [(None, None)] + list(self.peers.items())  # (sender, _Peer); (None, None): the shared queue
        n = 0
        try:
            while live:
                for entry in list(live):
                    owner, peer = entry
                    sock = self.shared if peer is None else peer.sock
                    for _ in range(BATCH):
                        if budget is not None and n >= budget or until is not None and self.clock() >= until:
                            return n, False
                        try:
                            data, sender = sock.recvfrom(MAX_DATAGRAM + 1)
                        except (BlockingIOError, InterruptedError):
                            live.remove(entry)
                            break
                        except OSError as e:  # e.g. an ICMP error reported on the socket: not fatal
                            self.on_error(f"command socket: {e}")
                            live.remove(entry)
                            break
                        n += 1
                        self._take(data, sender, owner, peer)
            return n, True
        finally:
            for sender in self._promote:  # only now: the set of queues stays fixed while reading
                self._add_peer(sender)
            self._promote.clear()

    def _take(self, data: bytes, sender: tuple, owner, peer) -> None:
        if peer is not None:
            overtaken = False
            if sender == owner:  # (a peer socket may hold others' datagrams from before its connect)
                peer.delivered = True
        else:
            own = self.peers.get(sender)
            overtaken = own is not None and own.delivered
        if self.handle(data, sender, overtaken):
            if sender in self.peers:
                self.peers.move_to_end(sender)
            elif self.use_peers and sender not in self._promote:
                self._promote.append(sender)

    def _add_peer(self, sender: tuple) -> None:
        if sender in self.peers:
            return
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
            s.bind(self.address)
            s.connect(sender)
            s.setblocking(False)
        except OSError as e:  # e.g. out of file descriptors: the shared socket still takes it
            s.close()
            self.on_error(f"no queue of its own for {sender[0]}:{sender[1]}: {e}")
            return
        self.peers[sender] = _Peer(s)
        while len(self.peers) > self.max_peers:
            old, peer = self.peers.popitem(last=False)
            self._retire(old, peer)

    def _retire(self, sender: tuple, peer: _Peer) -> None:
        """Close a peer socket, first handing on what waits in it (up to a queue's worth)."""
        for _ in range(256):
            try:
                data, src = peer.sock.recvfrom(MAX_DATAGRAM + 1)
            except OSError:
                break
            self.handle(data, src, False)
        peer.sock.close()

    def close(self) -> None:
        for peer in self.peers.values():
            peer.sock.close()
        self.peers.clear()
        self.shared.close()
