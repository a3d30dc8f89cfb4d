"""The listening TCP sockets of a set of processes, read from /proc/net/tcp{,6} (Linux)."""

from __future__ import annotations

import os
import socket
from collections.abc import Iterable

import psutil

_LISTEN = "0A"


def _address(text: str) -> tuple[str, int]:
    """``0100007F:1F90`` (little-endian words, as the kernel prints them) → ("127.0.0.1", 8080)."""
    host, port = text.split(":")
    raw = bytes.fromhex(host)
    words = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
    family = socket.AF_INET if len(raw) == 4 else socket.AF_INET6
    return socket.inet_ntop(family, words), int(port, 16)


def _listening_inodes() -> dict[str, tuple[str, int]]:
    inodes = {}
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not os.path.exists(table):
            continue
        with open(table, encoding="ascii") as stream:
            for line in stream.readlines()[1:]:
                fields = line.split()
                if fields[3] == _LISTEN:
                    inodes[fields[9]] = _address(fields[1])
    return inodes


def process_tree(pid: int) -> list[int]:
    """``pid`` and every live descendant."""
    try:
        root = psutil.Process(pid)
        return [pid, *(child.pid for child in root.children(recursive=True))]
    except psutil.NoSuchProcess:
        return []


def listening_addresses(pids: Iterable[int]) -> set[tuple[str, int]]:
    """(host, port) of every TCP socket in LISTEN state held by one of ``pids``."""
    inodes = _listening_inodes()
    found = set()
    for pid in pids:
        try:
            descriptors = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for descriptor in descriptors:
            try:
                target = os.readlink(f"/proc/{pid}/fd/{descriptor}")
            except OSError:
                continue
            if target.startswith("socket:[") and target[8:-1] in inodes:
                found.add(inodes[target[8:-1]])
    return found
