"""The viewer's web server (viser): the address it binds and whether other machines can reach it,
starting it on a port and stopping it.

The server binds 127.0.0.1 (this machine only) unless another address is asked for; a non-loopback
address makes the viewer reachable from the network (it has no authentication), and the viewer warns.
"""

from __future__ import annotations

import contextlib
import io
import ipaddress
import socket
from typing import Any

from armlab.errors import ArgumentError

__all__ = [
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "is_loopback",
    "host_warning",
    "check_bind",
    "start_server",
    "stop_server",
]

#: The address the viewer binds unless asked otherwise: this machine only.
DEFAULT_HOST = "127.0.0.1"
#: The default port (the next free one is taken when it is busy; ``0`` asks the OS for any).
DEFAULT_PORT = 8080


def is_loopback(host: str) -> bool:
    """True when ``host`` names this machine only: ``localhost`` or an address of 127.0.0.0/8 or ::1."""
    h = host.strip().strip("[]").lower()
    if h == "localhost" or h.endswith(".localhost"):
        return True
    try:
        return ipaddress.ip_address(h).is_loopback
    except ValueError:
        return False


def host_warning(host: str) -> str | None:
    """The warning to print when the viewer would be reachable from other machines, else None."""
    if is_loopback(host):
        return None
    return (
        f"the viewer binds {host}, which is not a loopback address: anyone who can reach this "
        "machine on that address can see and move the arm in the viewer (it has no "
        f"authentication). Use --host {DEFAULT_HOST} to keep it on this machine."
    )


def check_bind(host: str) -> None:
    """Raises :class:`ArgumentError` unless ``host`` resolves to an address of this machine that a
    server can bind (viser itself would retry forever on an address it cannot bind)."""
    try:
        infos = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (socket.gaierror, UnicodeError) as e:
        raise ArgumentError(f"host {host!r}: not an address or a known name ({e})") from None
    errors = []
    for family, kind, proto, _name, addr in infos:
        try:
            with socket.socket(family, kind, proto) as s:
                s.bind((addr[0], 0, *addr[2:]))  # the address only; the port is tried by viser
            return
        except OSError as e:
            errors.append(f"{addr[0]}: {e.strerror or e}")
    raise ArgumentError(
        f"host {host!r}: cannot bind it on this machine ({'; '.join(errors)}); use "
        f"{DEFAULT_HOST} or an address of one of this machine's interfaces"
    )


def start_server(host: str, port: int, label: str) -> tuple[Any, int, str]:
    """Starts a :class:`viser.ViserServer` on ``host`` and ``port`` (0..65535; 0: any free port;
    a busy one: the next free port) with the page title ``label``, after checking that the address
    can be bound. Returns the server, its port and the page's URL."""
    import viser

    port = int(port)
    if not 0 <= port <= 65535:
        raise ArgumentError(f"port: expected 0..65535, got {port}")
    check_bind(host)
    with contextlib.redirect_stdout(io.StringIO()):  # viser prints its own banner
        server = viser.ViserServer(host=host, port=port, label=label, verbose=False)
    try:
        port = int(server.get_port())
    except BaseException:
        stop_server(server)
        raise
    shown = f"[{host}]" if ":" in host else host
    if host in ("0.0.0.0", "::", ""):
        shown = DEFAULT_HOST
    return server, port, f"http://{shown}:{port}"


def stop_server(server: Any) -> None:
    """Stops the server (quietly: viser prints "Server stopped")."""
    with contextlib.redirect_stdout(io.StringIO()):
        server.stop()
