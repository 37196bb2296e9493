"""Cyclone DDS configuration, generated as XML: loopback only, no multicast, unicast discovery.

Cyclone DDS reads its configuration from an XML document (the ``CYCLONEDDS_URI`` environment
variable, or the ``config`` argument of a domain). :func:`cyclone_config` writes one for the
settings syncpath needs, so that nothing depends on a file or a variable of the machine:

* ``General/Interfaces/NetworkInterface address=...``: the one interface used, by default
  ``127.0.0.1``, so that nothing leaves the machine;
* ``General/AllowMulticast false``: neither discovery nor data use multicast;
* ``Discovery/ParticipantIndex auto`` with ``MaxAutoParticipantIndex``: without multicast, a
  participant finds the others only by sending its announcements to the unicast ports of
  every participant index ``0..MaxAutoParticipantIndex`` at each peer address (``Peers``);
  each process takes the first free index, so the maximum bounds the number of processes of
  one domain on one host;
* ``Discovery/Tag``: an optional string that remote participants must match to be
  discovered; a random tag isolates a run (or a test) from every other one on the same
  domain id. A ROS 2 node without the same tag does not see such a run.

Ports: Cyclone's participant ``i`` of domain ``d`` listens on the UDP unicast ports
``7410 + 250 d + 2 i`` (discovery) and ``7411 + 250 d + 2 i`` (data), hence ``d <= 232``.
"""

from __future__ import annotations

import ipaddress
import secrets
import socket
import sys
from collections.abc import Sequence
from xml.sax.saxutils import quoteattr

from syncpath.errors import SpecError

__all__ = ["MAX_DOMAIN_ID", "check_domain_id", "check_tag", "cyclone_config", "discovery_ports",
           "free_domain_id", "random_tag"]

#: Largest domain id whose ports fit in 16 bits with the default port mapping.
MAX_DOMAIN_ID = 232
_PORT_BASE = 7400
_DOMAIN_GAIN = 250
_UNICAST_OFFSET = 10
_PARTICIPANT_GAIN = 2
_VERBOSITIES = ("none", "severe", "error", "warning", "info", "config", "fine", "finest")


def check_domain_id(domain_id: object) -> int:
    """Validate a DDS domain id (an integer in ``[0, 232]``).

    Raises
    ------
    SpecError
        If it is not an integer in that range.
    """
    if isinstance(domain_id, bool) or not isinstance(domain_id, int):
        raise SpecError(f"DDS domain id {domain_id!r}: expected an integer in [0, {MAX_DOMAIN_ID}]")
    if not 0 <= domain_id <= MAX_DOMAIN_ID:
        raise SpecError(f"DDS domain id {domain_id}: expected an integer in [0, {MAX_DOMAIN_ID}]")
    return domain_id


def _check_address(value: str, what: str) -> str:
    try:
        return str(ipaddress.ip_address(value))
    except ValueError:
        raise SpecError(f"{what} {value!r}: expected an IP address such as '127.0.0.1'") from None


def check_tag(tag: str) -> str:
    """A DDS discovery tag: 1 to 64 letters, digits, '-', '_' or '.' (SpecError otherwise)."""
    if not tag or not all(c.isalnum() or c in "-_." for c in tag) or len(tag) > 64:
        raise SpecError(
            f"DDS discovery tag {tag!r}: expected 1 to 64 letters, digits, '-', '_' or '.'"
        )
    return tag


def cyclone_config(
    *,
    interface: str = "127.0.0.1",
    peers: Sequence[str] = ("127.0.0.1",),
    multicast: bool = False,
    max_participants: int = 32,
    tag: str | None = None,
    verbosity: str = "warning",
    log_file: str = "stderr",
) -> str:
    """Cyclone DDS XML configuration for one domain (``Domain Id="any"``).

    Parameters
    ----------
    interface : str
        Address of the only network interface to use (default the loopback interface).
    peers : sequence of str
        Addresses at which to look for other participants by unicast discovery.
    multicast : bool
        Allow multicast (discovery and data). Off by default: loopback has no multicast
        on many systems, and a robot network may forbid it.
    max_participants : int
        How many participants (processes) of one domain may run on one host: the unicast
        discovery probes participant indices ``0 .. max_participants - 1`` on every peer.
    tag : str, optional
        Discovery tag: only participants with the same tag discover each other.
    verbosity : str
        Cyclone's log level: none, severe, error, warning (default), info, config, fine,
        finest.
    log_file : str
        Where Cyclone writes its log: ``stderr`` (default), ``stdout`` or a file path.

    Returns
    -------
    str
        The XML document, to pass as the ``config`` of a Cyclone domain.

    Raises
    ------
    SpecError
        On an address that is not an IP address, a participant count outside [1, 120], an
        empty or non-ASCII tag, or an unknown verbosity.
    """
    interface = _check_address(interface, "network interface address")
    peer_list = [_check_address(p, "discovery peer address") for p in peers]
    if not peer_list and not multicast:
        raise SpecError("DDS discovery peers: expected at least one address when multicast is off")
    if isinstance(max_participants, bool) or not isinstance(max_participants, int):
        raise SpecError(f"DDS max_participants {max_participants!r}: expected an integer")
    if not 1 <= max_participants <= 120:
        raise SpecError(f"DDS max_participants {max_participants}: expected 1 to 120")
    if verbosity not in _VERBOSITIES:
        raise SpecError(
            f"Cyclone verbosity {verbosity!r}: expected one of {', '.join(_VERBOSITIES)}"
        )
    peer_xml = "".join(f"<Peer address={quoteattr(p)}/>" for p in peer_list)
    tag_xml = f"<Tag>{check_tag(tag)}</Tag>" if tag is not None else ""
    return (
        '<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">'
        "<General>"
        f"<Interfaces><NetworkInterface address={quoteattr(interface)}/></Interfaces>"
        f"<AllowMulticast>{'true' if multicast else 'false'}</AllowMulticast>"
        "</General>"
        "<Discovery>"
        "<ParticipantIndex>auto</ParticipantIndex>"
        f"<MaxAutoParticipantIndex>{max_participants - 1}</MaxAutoParticipantIndex>"
        f"<Peers>{peer_xml}</Peers>{tag_xml}"
        "</Discovery>"
        f"<Tracing><Verbosity>{verbosity}</Verbosity>"
        f"<OutputFile>{_xml_text(log_file)}</OutputFile></Tracing>"
        "</Domain></CycloneDDS>"
    )


def _xml_text(value: str) -> str:
    return value.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def discovery_ports(domain_id: int, participant_index: int) -> tuple[int, int]:
    """UDP unicast ports (discovery, data) of a participant index in a domain."""
    base = _PORT_BASE + _DOMAIN_GAIN * check_domain_id(domain_id) + _UNICAST_OFFSET
    return (
        base + _PARTICIPANT_GAIN * participant_index,
        base + _PARTICIPANT_GAIN * participant_index + 1,
    )


def _port_free(port: int, address: str) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind((address, port))
        except OSError:
            return False
    return True


def free_domain_id(
    *, first: int = 1, last: int = MAX_DOMAIN_ID, probe: int = 4, address: str = "127.0.0.1"
) -> int:
    """A domain id in ``[first, last]`` whose first ``probe`` participant ports are free now.

    Ids are tried in random order. A free port says that no participant on this host uses
    the domain at this moment, not that none will: combine with a random discovery
    :func:`random_tag` to be sure that two runs never see each other.

    Raises
    ------
    SpecError
        If the range is invalid or every id in it is in use.
    """
    check_domain_id(first)
    check_domain_id(last)
    if first > last:
        raise SpecError(f"domain id range [{first}, {last}]: expected first <= last")
    ids = list(range(first, last + 1))
    rng = secrets.SystemRandom()
    rng.shuffle(ids)
    for d in ids:
        ports = [p for i in range(probe) for p in discovery_ports(d, i)]
        if all(_port_free(p, address) for p in ports):
            return d
    raise SpecError(f"no free DDS domain id in [{first}, {last}] on {address}")


def random_tag() -> str:
    """A random discovery tag (16 hex digits)."""
    return secrets.token_hex(8)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the configuration, for a ROS 2 node that should see a launch's topics.

    ``python -m syncpath.runtime.dds_config > cyclonedds.xml``, then
    ``CYCLONEDDS_URI=file://$PWD/cyclonedds.xml`` for the ROS 2 node (docs/middleware.md).
    """
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m syncpath.runtime.dds_config",
        description="Print syncpath's Cyclone DDS configuration (loopback, no multicast).",
    )
    parser.add_argument("--interface", default="127.0.0.1", help="interface address")
    parser.add_argument("--peer", action="append", help="discovery peer address (repeatable)")
    parser.add_argument("--max-participants", type=int, default=32)
    parser.add_argument("--tag", default=None, help="discovery tag (only for tagged runs)")
    args = parser.parse_args(argv)
    try:
        xml = cyclone_config(
            interface=args.interface,
            peers=args.peer or ("127.0.0.1",),
            max_participants=args.max_participants,
            tag=args.tag,
        )
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(xml)
    return 0


if __name__ == "__main__":
    sys.exit(main())
