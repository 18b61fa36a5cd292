"""A real one-node Slurm cluster on this machine, for tests: munged, slurmctld and slurmd (Debian's munge and
slurm-wlm), each started in the foreground by this module with its own key, socket, config, ports, state, spool
and log paths under one temporary folder, and stopped with everything they started.

    with SlurmCluster() as cluster:          # needs root; SlurmUnavailable says why it cannot run here
        subprocess.run(["sbatch", ...], env=cluster.env)

The test process becomes a child subreaper (prctl PR_SET_CHILD_SUBREAPER), so whatever the daemons start and
leave behind (slurmstepd, job scripts) is reparented to it and can be found and killed: stop() leaves no
process of the cluster running, and `leftover_processes()` proves it.
"""
import ctypes
import os
import pathlib
import shutil
import signal
import socket
import subprocess
import tempfile
import time

DAEMONS = ("munged", "slurmctld", "slurmd")
CLIENTS = ("sbatch", "squeue", "scontrol", "scancel", "sinfo")
PR_SET_CHILD_SUBREAPER = 36


class SlurmUnavailable(RuntimeError):
    """The cluster cannot run here (not root, a package missing, daemons refused to start)."""


def missing_programs():
    return [p for p in DAEMONS + CLIENTS if not shutil.which(p, path=os.environ.get("PATH", "") + ":/usr/sbin")]


def free_ports(count):
    """`count` distinct TCP ports that are free on the loopback now (the kernel picks them)."""
    sockets = [socket.socket() for _ in range(count)]
    try:
        for s in sockets:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in sockets]
    finally:
        for s in sockets:
            s.close()


def node_line():
    """`slurmd -C`'s NodeName line (this machine's CPUs, sockets, cores, threads, RealMemory)."""
    done = subprocess.run([shutil.which("slurmd", path="/usr/sbin:/usr/bin"), "-C"], capture_output=True,
                          text=True, timeout=30)
    for line in done.stdout.splitlines():
        if line.startswith("NodeName="):
            return line.strip()
    raise SlurmUnavailable(f"slurmd -C printed no NodeName line: {done.stdout.strip()} {done.stderr.strip()}")


def descendants(pid):
    """Every live process whose chain of parents leads to `pid` (not `pid` itself)."""
    parents = {}
    for entry in pathlib.Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parents[int(entry.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return sorted(found)


class SlurmCluster:
    """A one-node cluster in a temporary folder (kept with `keep=True`, for its logs)."""

    def __init__(self, cpus=None, partition="test", name="sonartest", max_array_size=1001, keep=False):
        self.partition, self.name, self.keep = partition, name, keep
        self.max_array_size = max_array_size
        self.cpus = cpus
        self.root = None
        self.daemons = {}
        self.env = None

    # ---- start ----
    def __enter__(self):
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *_exc):
        self.stop()

    def start(self):
        if os.geteuid() != 0:
            raise SlurmUnavailable("the test cluster runs its daemons as root (SlurmUser=root): run as root")
        missing = missing_programs()
        if missing:
            raise SlurmUnavailable(f"missing {' '.join(missing)}: apt-get install slurm-wlm munge")
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) != 0:
            raise SlurmUnavailable(f"prctl(PR_SET_CHILD_SUBREAPER): {os.strerror(ctypes.get_errno())}")
        self.root = pathlib.Path(tempfile.mkdtemp(prefix="sonar-slurm-"))
        for sub in ("munge", "state", "spool", "log"):
            (self.root / sub).mkdir(mode=0o700)
        self.socket = self.root / "munge" / "munge.socket"
        key = self.root / "munge" / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        self.conf = self.root / "slurm.conf"
        self.conf.write_text(self.slurm_conf())
        self.env = dict(os.environ, SLURM_CONF=str(self.conf))
        self.env["PATH"] = self.env.get("PATH", "/usr/bin:/bin") + ":/usr/sbin:/sbin"
        self.spawn("munged", ["munged", "-F", "--force", f"--socket={self.socket}", f"--key-file={key}",
                              f"--pid-file={self.root / 'munge' / 'munged.pid'}",
                              f"--log-file={self.root / 'log' / 'munged.log'}",
                              f"--seed-file={self.root / 'munge' / 'munged.seed'}"])
        self.wait_for(lambda: self.socket.exists(), "munged's socket", "munged")
        self.spawn("slurmctld", ["slurmctld", "-D", "-i", "-f", str(self.conf)])
        self.wait_for(lambda: self.client(["scontrol", "ping"]).stdout.count("UP") > 0, "slurmctld", "slurmctld")
        self.spawn("slurmd", ["slurmd", "-D", "-f", str(self.conf)])
        self.wait_for(lambda: self.client(["sinfo", "--noheader", "--format=%t"]).stdout.strip() == "idle",
                      "the node idle in sinfo", "slurmd")

    def slurm_conf(self):
        host = socket.gethostname().split(".")[0]
        node = node_line()
        fields = dict(f.split("=", 1) for f in node.split())
        fields.pop("UpTime", None)
        fields["NodeName"] = host
        if self.cpus:
            fields["CPUs"] = str(self.cpus)
            for f in ("Boards", "SocketsPerBoard", "CoresPerSocket", "ThreadsPerCore"):
                fields.pop(f, None)
        ctld_port, node_port = free_ports(2)
        r = self.root
        lines = [
            f"ClusterName={self.name}", f"SlurmctldHost={host}(127.0.0.1)",
            "SlurmUser=root", "SlurmdUser=root",
            "AuthType=auth/munge", "CredType=cred/munge", f"AuthInfo=socket={self.socket}",
            f"SlurmctldPort={ctld_port}", f"SlurmdPort={node_port}",
            f"StateSaveLocation={r / 'state'}", f"SlurmdSpoolDir={r / 'spool'}",
            f"SlurmctldPidFile={r / 'slurmctld.pid'}", f"SlurmdPidFile={r / 'slurmd.pid'}",
            f"SlurmctldLogFile={r / 'log' / 'slurmctld.log'}", f"SlurmdLogFile={r / 'log' / 'slurmd.log'}",
            "SlurmctldDebug=info", "SlurmdDebug=info",
            "ProctrackType=proctrack/linuxproc", "TaskPlugin=task/none", "SwitchType=switch/none",
            "MpiDefault=none", "SelectType=select/cons_tres", "SelectTypeParameters=CR_CPU",
            "SchedulerType=sched/backfill", "SchedulerParameters=sched_interval=2,bf_interval=2",
            "JobAcctGatherType=jobacct_gather/none", "AccountingStorageType=accounting_storage/none",
            "JobCompType=jobcomp/filetxt", f"JobCompLoc={r / 'log' / 'jobcomp.txt'}",
            f"PlugStackConfig={r / 'plugstack.conf'}",
            "ReturnToService=2", "MinJobAge=600", "KillWait=5", "InactiveLimit=0", "MailProg=/bin/true",
            f"MaxArraySize={self.max_array_size}",
            " ".join(f"{k}={v}" for k, v in fields.items()) + " NodeAddr=127.0.0.1 State=UNKNOWN",
            f"PartitionName={self.partition} Nodes={host} Default=YES MaxTime=INFINITE State=UP",
        ]
        (r / "plugstack.conf").write_text("")
        return "\n".join(lines) + "\n"

    def spawn(self, name, command):
        log = open(self.root / "log" / f"{name}.out", "w")
        try:
            self.daemons[name] = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT,
                                                  stdin=subprocess.DEVNULL, env=self.env, start_new_session=True)
        finally:
            log.close()

    def wait_for(self, ready, what, daemon, timeout=60):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.daemons[daemon].poll() is not None:
                raise SlurmUnavailable(f"{daemon} exited ({self.daemons[daemon].returncode}) before {what}: "
                                       f"{self.log_tail(daemon)}")
            if ready():
                return
            time.sleep(0.2)
        raise SlurmUnavailable(f"no {what} after {timeout} s: {self.log_tail(daemon)}")

    def log_tail(self, daemon, lines=5):
        texts = []
        for path in (self.root / "log" / f"{daemon}.out", self.root / "log" / f"{daemon}.log"):
            if path.exists():
                texts += path.read_text(errors="replace").splitlines()[-lines:]
        return " | ".join(texts)

    # ---- use ----
    def client(self, command, check=False, timeout=30):
        """Runs a Slurm client command against this cluster."""
        return subprocess.run(command, capture_output=True, text=True, env=self.env, check=check, timeout=timeout)

    def queue(self):
        """{job id (e.g. '12_3'): state} of every job still in the queue."""
        done = self.client(["squeue", "--noheader", "--array", "--format=%i %T"])
        return dict(line.split() for line in done.stdout.splitlines() if line.strip())

    def job_states(self, job_id):
        """{array task id or job id: state} of `job_id`, also once it is done (scontrol keeps jobs MinJobAge)."""
        done = self.client(["scontrol", "--oneliner", "show", "job", str(job_id)])
        states = {}
        for line in done.stdout.splitlines():
            fields = dict(f.split("=", 1) for f in line.split() if "=" in f)
            key = fields.get("ArrayTaskId", fields.get("JobId"))
            states[key] = fields.get("JobState")
        return states

    def wait_idle(self, timeout=120):
        """Waits until no job is queued or running; returns False on timeout."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if not self.queue():
                return True
            time.sleep(0.5)
        return False

    # ---- stop ----
    def stop(self):
        if self.env and "slurmctld" in self.daemons and self.daemons["slurmctld"].poll() is None:
            self.client(["scancel", "--full", "--user=root"])
        for name in reversed(DAEMONS):
            proc = self.daemons.get(name)
            if proc is None or proc.poll() is not None:
                continue
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        # What the daemons left (slurmstepd, job scripts) was reparented to this process.
        for _ in range(50):
            left = descendants(os.getpid())
            if not left:
                break
            for pid in left:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            self.reap()
            time.sleep(0.1)
        self.reap()
        if self.root and not self.keep:
            shutil.rmtree(self.root, ignore_errors=True)

    @staticmethod
    def reap():
        while True:
            try:
                pid, _status = os.waitpid(-1, os.WNOHANG)
            except ChildProcessError:
                return
            if pid == 0:
                return

    def leftover_processes(self):
        """Processes of this cluster still alive: the test's descendants, and any process naming its folder."""
        named = subprocess.run(["pgrep", "-f", str(self.root)], capture_output=True, text=True).stdout.split()
        return sorted(set(descendants(os.getpid())) | {int(p) for p in named})
