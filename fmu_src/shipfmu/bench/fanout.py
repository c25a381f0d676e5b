"""One datagram to many receivers: the AIS fan-out of a fleet.

On the air every AIS station within range hears every report: "AIS to all" means each ship's
listeners get each other ship's report. In the bench that is one datagram per receiver per report
(!AIVDM, one fragment each, as before): N ships reporting every 3-10 s make N - 1 + len(--ais-out)
datagrams per report, so N^2 / interval a second in all. The report is encoded once (Ship.prepare)
and the same bytes go to every receiver; what costs is then the sending. A Python sendto() per
receiver is 2-7 us of interpreter and syscall per datagram, 20 000 a step at 1 000 ships. Here
the receivers' addresses are built once into an array of struct mmsghdr (Linux sendmmsg(2)) that
all point at one iovec: a report is one or two sendmmsg calls whatever N (the kernel still delivers
N datagrams: the work left is the kernel's, O(N) per report). Without sendmmsg (not Linux) it is
a sendto() per receiver, as before.

The receivers of all ships are one list (each ship's NMEA outputs in turn, then --ais-out); ship i's
"others" are that list without its own block: two slices of one array, O(N) memory for the fleet.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import errno
import os
import socket
import sys


class _Iovec(ctypes.Structure):
    _fields_ = [("iov_base", ctypes.c_void_p), ("iov_len", ctypes.c_size_t)]


class _Msghdr(ctypes.Structure):
    _fields_ = [("msg_name", ctypes.c_void_p), ("msg_namelen", ctypes.c_uint32),
                ("msg_iov", ctypes.POINTER(_Iovec)), ("msg_iovlen", ctypes.c_size_t),
                ("msg_control", ctypes.c_void_p), ("msg_controllen", ctypes.c_size_t),
                ("msg_flags", ctypes.c_int)]


class _Mmsghdr(ctypes.Structure):
    _fields_ = [("msg_hdr", _Msghdr), ("msg_len", ctypes.c_uint)]


class _SockaddrIn(ctypes.Structure):
    _fields_ = [("sin_family", ctypes.c_ushort), ("sin_port", ctypes.c_uint16),
                ("sin_addr", ctypes.c_uint8 * 4), ("sin_zero", ctypes.c_uint8 * 8)]


def _load_sendmmsg():
    if not sys.platform.startswith("linux") or os.environ.get("SHIPFMU_NO_SENDMMSG"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        f = libc.sendmmsg
    except (OSError, AttributeError):
        return None
    f.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_uint, ctypes.c_int]
    f.restype = ctypes.c_int
    return f


_SENDMMSG = _load_sendmmsg()
#: at most this many messages a sendmmsg call (the kernel's UIO_MAXIOV caps vlen at 1024)
_VLEN_MAX = 1024


class Receivers:
    """Every ship's receivers in one array: `blocks[i]` = (start, end) of ship i's own addresses, then
    `extra` (the --ais-out addresses, every ship's "others")."""

    def __init__(self, per_ship: list, extra: list):
        self.dests: list = []
        self.blocks: list = []
        for outs in per_ship:
            a = len(self.dests)
            self.dests.extend(outs)
            self.blocks.append((a, len(self.dests)))
        self.dests.extend(extra)
        self.calls = 0  # sendmmsg calls (or sendto, without it)
        self.datagrams = 0  # datagrams handed to the kernel
        self._arr = None
        self._sendmmsg = _SENDMMSG
        if self._sendmmsg is not None and self.dests:
            self._build()

    def _build(self) -> None:
        n = len(self.dests)
        names = (_SockaddrIn * n)()
        for i, (host, port) in enumerate(self.dests):
            try:
                packed = socket.inet_aton(host)
            except OSError:
                return  # a name, not an IPv4 address (the config resolves them: not expected): sendto
            names[i].sin_family = socket.AF_INET
            names[i].sin_port = socket.htons(port)
            names[i].sin_addr[:] = list(packed)
        self._iov = _Iovec()
        arr = (_Mmsghdr * n)()
        iov = ctypes.pointer(self._iov)
        base = ctypes.addressof(names)
        for i in range(n):
            h = arr[i].msg_hdr
            h.msg_name = base + i * ctypes.sizeof(_SockaddrIn)
            h.msg_namelen = ctypes.sizeof(_SockaddrIn)
            h.msg_iov = iov
            h.msg_iovlen = 1
        self._names, self._arr = names, arr

    def others(self, ship: int) -> "Group":
        """Ship `ship`'s others: every receiver but its own."""
        a, b = self.blocks[ship]
        return Group(self, ((0, a), (b, len(self.dests))))

    def send(self, sock, data: bytes, spans) -> list:
        """Send `data` to the receivers in `spans` ((start, end) index ranges); [(address, OSError)] failed."""
        failed = []
        if self._arr is None:
            for a, b in spans:
                for dest in self.dests[a:b]:
                    self.calls += 1
                    try:
                        sock.sendto(data, dest)
                        self.datagrams += 1
                    except OSError as e:
                        failed.append((dest, e))
            return failed
        buf = ctypes.c_char_p(data)  # alive until return: the kernel copies it during the call
        self._iov.iov_base = ctypes.cast(buf, ctypes.c_void_p).value
        self._iov.iov_len = len(data)
        fd = sock.fileno()
        size = ctypes.sizeof(_Mmsghdr)
        base = ctypes.addressof(self._arr)
        for a, b in spans:
            i = a
            while i < b:
                self.calls += 1
                r = self._sendmmsg(fd, base + i * size, min(b - i, _VLEN_MAX), 0)
                if r < 0:  # the message at i failed: count it, go on with the next one
                    code = ctypes.get_errno()
                    failed.append((self.dests[i], OSError(code, os.strerror(code) or errno.errorcode.get(code, ""))))
                    i += 1
                else:
                    self.datagrams += r
                    i += r
        return failed


    def send_batch(self, sock, reports: list) -> tuple:
        """ais_batch: [(ship index, [report bytes])] of one step to every receiver, one datagram per receiver
        (more when over BATCH_BYTES): a ship's own receivers get all reports but its own. Returns (datagrams
        each receiver of none of the reporters got, [(address, OSError)] failed)."""
        mine = {i: rs for i, rs in reports}
        every = [r for _, rs in reports for r in rs]
        failed = []
        spans, a = [], 0
        for i in sorted(mine):  # the receivers of the ships that did not report: the whole batch
            start, end = self.blocks[i]
            if start > a:
                spans.append((a, start))
            a = end
        spans.append((a, len(self.dests)))
        chunks = pack(every)
        for data in chunks:
            failed += self.send(sock, data, spans)
        for i, rs in mine.items():  # a reporter's receivers: everyone else's
            if self.blocks[i][1] > self.blocks[i][0]:
                own = set(map(id, rs))
                for data in pack([r for r in every if id(r) not in own]):
                    failed += self.send(sock, data, (self.blocks[i],))
        return len(chunks), failed


#: at most this many bytes a batched datagram (a 1 500-byte Ethernet MTU less IP and UDP headers, with room)
BATCH_BYTES = 1400


def pack(reports: list) -> list:
    """The reports (each whole: a type 5's two fragments stay together) joined into datagrams of at most
    BATCH_BYTES (a report longer than that alone in one)."""
    out, cur, size = [], [], 0
    for r in reports:
        if cur and size + len(r) > BATCH_BYTES:
            out.append(b"".join(cur))
            cur, size = [], 0
        cur.append(r)
        size += len(r)
    if cur:
        out.append(b"".join(cur))
    return out


class Group:
    """Some receivers of a Receivers (iterable as their addresses, like the list it replaces)."""

    def __init__(self, receivers: Receivers, spans: tuple):
        self.receivers, self.spans = receivers, spans

    def __iter__(self):
        d = self.receivers.dests
        for a, b in self.spans:
            yield from d[a:b]

    def __len__(self) -> int:
        return sum(b - a for a, b in self.spans)

    def send(self, sock, data: bytes) -> list:
        return self.receivers.send(sock, data, self.spans)


def available() -> bool:
    """Whether sends go through sendmmsg (Linux) rather than a sendto per receiver."""
    return _SENDMMSG is not None

