"""Network namespaces standing in for hosts (issue 14: a fleet across hosts), as
tests/test_netns.py and `gcs bench fleet --hosts` make them.

Each role (the ground, a vehicle site) is a namespace joined to the root namespace by a
veth pair: 10.<net>.<n>.1 on the root end (where `gcs router` listens), 10.<net>.<n>.2 in
the namespace. There is no forwarding between the subnets: everything goes through the
router. Names carry a tag (the process id) so that several runs may share the machine,
and the whole topology is deleted in `remove` (also after a partial `make`). Needs root
and iproute2; `refused()` says why not, where they are missing.
"""

from __future__ import annotations

import os
import subprocess


def ip(*args, netns: str | None = None, check: bool = True):
    """`ip ARGS`, in namespace `netns` if given (20 s bound)."""
    cmd = (["ip", "netns", "exec", netns] if netns else []) + ["ip", *args]
    return subprocess.run(cmd, capture_output=True, text=True, check=check, timeout=20)


def refused(tag: str) -> str | None:
    """Why network namespaces cannot be made here, or None."""
    probe = f"{tag}probe"
    try:
        r = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True, timeout=20)
    except FileNotFoundError:
        return "`ip` (iproute2) is not installed"
    if r.returncode != 0:
        return f"`ip netns add` is not permitted: {r.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", probe], capture_output=True, timeout=20)
    return None


class Topology:
    """Namespaces `roles` (role -> subnet number 1..254) on 10.<net>.0.0/16."""

    def __init__(self, roles: dict[str, int], net: int = 214, tag: str | None = None):
        self.tag = tag or f"g{os.getpid() % 100000}"
        self.roles = dict(roles)
        self.net = net
        self.namespaces = {role: f"{self.tag}{role}" for role in self.roles}

    def router_ip(self, role: str) -> str:
        return f"10.{self.net}.{self.roles[role]}.1"

    def veth(self, role: str) -> tuple[str, str]:
        """(root end, namespace end): interface names of at most 15 characters."""
        return f"{self.tag}{role}r", f"{self.tag}{role}n"

    def make(self) -> "Topology":
        try:
            for role, ns in self.namespaces.items():
                root_end, ns_end = self.veth(role)
                ip("netns", "add", ns)
                ip("link", "add", root_end, "type", "veth", "peer", "name", ns_end)
                ip("link", "set", ns_end, "netns", ns)
                ip("addr", "add", f"{self.router_ip(role)}/24", "dev", root_end)
                ip("link", "set", root_end, "up")
                ip("addr", "add", f"10.{self.net}.{self.roles[role]}.2/24", "dev", ns_end, netns=ns)
                ip("link", "set", ns_end, "up", netns=ns)
                ip("link", "set", "lo", "up", netns=ns)
        except BaseException:
            self.remove()
            raise
        return self

    def remove(self) -> None:
        for role, ns in self.namespaces.items():
            ip("link", "del", self.veth(role)[0], check=False)  # takes its peer with it
            ip("netns", "del", ns, check=False)
