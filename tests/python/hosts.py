"""Several hosts on one machine: network namespaces joined by a bridge.

Each host is a network namespace with its loopback and one interface, eth0,
on a 10.201.0.0/24 network; the eth0s are veth pairs whose other ends sit on a
bridge in a switch namespace of their own. Nothing is added to the machine's
own namespace: the addresses exist only inside the namespaces, which are
removed on exit (also when the test fails or is interrupted), and traffic goes
nowhere else. Multicast (DDS discovery) flows across the bridge (snooping off,
a multicast route in every host).

Faults are nftables rules inside a host (the kernels here have no netem):
random loss of the UDP packets a host sends on eth0, a partition (all of
its eth0 traffic dropped, both ways) switched on and off, and a network
without multicast (the multicast a host sends on eth0 dropped).

    with Hosts(["sensing", "motion"]) as hosts:
        p = subprocess.Popen(hosts.wrap("sensing", ["target/release/gus"]))
        hosts.set_loss("motion", 0.02)

Needs root, `ip` (iproute2) and `nft`.
"""
import atexit
import json
import os
import re
import shutil
import signal
import subprocess

_LIVE = set()


def _ip(*args, check=True):
    return subprocess.run(["ip", *args], check=check, capture_output=True, text=True)


def _cleanup_all():
    for ns in list(_LIVE):
        _ip("netns", "del", ns, check=False)
        _LIVE.discard(ns)


atexit.register(_cleanup_all)


def available():
    """Whether this machine can make hosts (root, ip, nft, a namespace made
    and removed); the reason if not."""
    if os.geteuid() != 0:
        return False, "needs root"
    for tool in ("ip", "nft"):
        if shutil.which(tool) is None:
            return False, f"needs {tool}"
    # The kernel may still refuse namespaces (a container without the right).
    probe = f"rtprobe{os.getpid()}"
    made = _ip("netns", "add", probe, check=False)
    _ip("netns", "del", probe, check=False)
    if made.returncode != 0:
        return False, f"cannot create a network namespace: {made.stderr.strip()}"
    return True, ""


class Hosts:
    """Hosts named `names` (see the module's documentation)."""

    SUBNET = "10.201.0"

    def __init__(self, names, tag=None):
        self.names = list(names)
        self.tag = tag or f"rt{os.getpid() % 100000}"
        self.switch = f"{self.tag}-sw"
        self.ns = {n: f"{self.tag}-{n}" for n in self.names}
        self.addr = {n: f"{self.SUBNET}.{i + 1}" for i, n in enumerate(self.names)}
        self._old_handlers = {}

    # -- set-up and removal
    def __enter__(self):
        # An interrupted run removes its namespaces too.
        for sig in (signal.SIGINT, signal.SIGTERM):
            old = signal.getsignal(sig)
            self._old_handlers[sig] = old

            def handler(signum, frame, old=old):
                self.remove()
                if callable(old):
                    old(signum, frame)
                else:
                    raise KeyboardInterrupt

            signal.signal(sig, handler)
        try:
            self._create()
        except Exception:
            self.remove()
            raise
        return self

    def __exit__(self, *exc):
        self.remove()
        for sig, old in self._old_handlers.items():
            signal.signal(sig, old)
        return False

    def _add_ns(self, ns):
        _ip("netns", "del", ns, check=False)  # a leftover of an earlier, killed run
        _ip("netns", "add", ns)
        _LIVE.add(ns)
        _ip("-n", ns, "link", "set", "lo", "up")

    def _create(self):
        self._add_ns(self.switch)
        _ip("-n", self.switch, "link", "add", "br0", "type", "bridge", "mcast_snooping", "0")
        _ip("-n", self.switch, "link", "set", "br0", "up")
        for i, name in enumerate(self.names):
            ns = self.ns[name]
            self._add_ns(ns)
            port = f"h{i}"
            _ip("-n", self.switch, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", ns)
            _ip("-n", self.switch, "link", "set", port, "master", "br0", "up")
            _ip("-n", ns, "addr", "add", f"{self.addr[name]}/24", "dev", "eth0")
            _ip("-n", ns, "link", "set", "eth0", "multicast", "on", "up")
            _ip("-n", ns, "route", "add", "224.0.0.0/4", "dev", "eth0")
            self._nft(name, "add table inet faults")
            self._nft(name, "add chain inet faults out { type filter hook output priority 0 ; }")
            self._nft(name, "add chain inet faults in { type filter hook input priority 0 ; }")
            self._nft(name, "add chain inet faults mcast { type filter hook output priority 1 ; }")

    def remove(self):
        for ns in [*self.ns.values(), self.switch]:
            if ns in _LIVE:
                _ip("netns", "del", ns, check=False)
                _LIVE.discard(ns)

    # -- use
    def wrap(self, name, argv):
        """The command line that runs `argv` on host `name`."""
        return ["ip", "netns", "exec", self.ns[name], *argv]

    def _nft(self, name, rule):
        subprocess.run(["ip", "netns", "exec", self.ns[name], "nft", *rule.split()], check=True,
                       capture_output=True, text=True)

    def _flush(self, name, chain):
        self._nft(name, f"flush chain inet faults {chain}")

    def set_loss(self, name, share):
        """Host `name` loses this share of the UDP packets it sends (0 = none)."""
        self._flush(name, "out")
        if share > 0:
            per_mille = int(round(share * 1000))
            self._nft(name, f"add rule inet faults out oifname eth0 meta l4proto udp numgen random mod 1000 < {per_mille} counter drop")

    def partition(self, name, cut=True):
        """Cuts host `name` off (everything on eth0 dropped, both ways), or
        reconnects it (its loss rule is removed too)."""
        self._flush(name, "out")
        self._flush(name, "in")
        if cut:
            self._nft(name, "add rule inet faults out oifname eth0 counter drop")
            self._nft(name, "add rule inet faults in iifname eth0 counter drop")

    def block_multicast(self, name, block=True):
        """Host `name` sends no multicast on eth0 (a network without
        multicast: DDS discovery then needs static peers), or sends it again."""
        self._flush(name, "mcast")
        if block:
            self._nft(name, "add rule inet faults mcast oifname eth0 ip daddr 224.0.0.0/4 counter drop")

    def multicast_dropped(self, name):
        """Multicast packets host `name` was kept from sending."""
        out = subprocess.run(["ip", "netns", "exec", self.ns[name], "nft", "list", "chain", "inet", "faults", "mcast"],
                             check=True, capture_output=True, text=True).stdout
        return sum(int(m) for m in re.findall(r"counter packets (\d+)", out))

    def dropped(self, name):
        """Packets the host's fault rules have dropped so far."""
        out = subprocess.run(["ip", "netns", "exec", self.ns[name], "nft", "list", "table", "inet", "faults"],
                             check=True, capture_output=True, text=True).stdout
        return sum(int(m) for m in re.findall(r"counter packets (\d+)", out))

    def counters(self, name):
        """The host's eth0 packet counters (rx, tx)."""
        out = _ip("-n", self.ns[name], "-s", "-j", "link", "show", "eth0").stdout
        stats = json.loads(out)[0]["stats64"]
        return stats["rx"]["packets"], stats["tx"]["packets"]
