#!/usr/bin/env python3
"""The hostile suite as CI runs it (issue 27): a saccaded of its own, the abuses of
hostile_clients.py for some seconds as this uid, and around them the checks a client cannot make
itself: the daemon's descriptors, the files in its temporary folder and its peak RSS before and
after, its log (no raw bidirectional control, no flood of accept errors), descriptor exhaustion
(no spinning, the waiting client told why, the metric counted), a client that never reads (told
why before it is closed), configurations that name a device, a FIFO or a missing group, and
saccadectl --timeout against a full backlog. Exits 0 when everything held, 1 with what did not.

    tools/hostile_ci.py --bin build/bin --source . [--seconds 10]
"""
import argparse
import json
import os
import resource
import shutil
import socket
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hostile_clients as hc  # noqa: E402


def fd_count(pid):
    return len(os.listdir(f"/proc/{pid}/fd"))


def status_kb(pid, field):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return -1


def cpu_s(pid):
    with open(f"/proc/{pid}/stat") as f:
        rest = f.read().rsplit(")", 1)[1].split()
    return (int(rest[11]) + int(rest[12])) / os.sysconf("SC_CLK_TCK")


def status(sock):
    return hc.ask(sock, hc.req("status"))[1]


class Run:
    def __init__(self):
        self.failures = []

    def check(self, ok, what):
        print(("ok    " if ok else "FAIL  ") + what, flush=True)
        if not ok:
            self.failures.append(what)


def check_configs(r, saccaded, work, scene):
    fifo = os.path.join(work, "scene.fifo")
    os.mkfifo(fifo)
    cases = [
        (f"sim:\n  scene: /dev/zero\n", "a character device, not a regular file"),
        (f"sim:\n  scene: {fifo}\n", "a FIFO, not a regular file"),
        (f'sim:\n  scene: {scene}\ncontrol:\n  socket: "{work}/a.sock\\0x"\n', "the path contains a NUL"),
        (f"sim:\n  scene: {scene}\n---\ncontrol:\n  max_clients: 2\n", "a second YAML document"),
        (f"sim:\n  scene: {scene}\ncontrol:\n  group: no-such-group-27\n", "control.group: no group"),
    ]
    for text, want in cases:
        cfg = os.path.join(work, "check.yaml")
        with open(cfg, "w") as f:
            f.write(text)
        t0 = time.monotonic()
        try:
            p = subprocess.run([saccaded, "--check-config", "--config", cfg], capture_output=True, text=True, timeout=20)
            rc, out = p.returncode, p.stdout + p.stderr
        except subprocess.TimeoutExpired:
            rc, out = -1, "timed out"
        r.check(rc == 78 and want in out and time.monotonic() - t0 < 10,
                f"--check-config refuses {text.splitlines()[-1].strip()!r} at once ({rc}: {out.strip()[:100]})")


def check_saccadectl_timeout(r, saccadectl, work):
    path = os.path.join(work, "full.sock")
    lst = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    lst.bind(path)
    lst.listen(0)
    queued = []
    for _ in range(64):
        s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        s.setblocking(False)
        try:
            s.connect(path)
        except OSError:
            s.close()
            break
        queued.append(s)
    t0 = time.monotonic()
    try:
        p = subprocess.run([saccadectl, "--socket", path, "--timeout", "1", "status"], capture_output=True, text=True,
                           timeout=20)
        rc, out = p.returncode, p.stderr
    except subprocess.TimeoutExpired:
        rc, out = -1, "hung"
    r.check(rc == 69 and time.monotonic() - t0 < 5, f"saccadectl --timeout 1 bounds connect() ({rc}: {out.strip()})")
    for s in queued:
        s.close()
    lst.close()


def check_exhaustion(r, pid, sock):
    base = fd_count(pid)
    soft, hard = resource.prlimit(pid, resource.RLIMIT_NOFILE)
    resource.prlimit(pid, resource.RLIMIT_NOFILE, (base + 8, hard))
    first = hc.connect(sock, 10)
    clients = []
    try:
        for _ in range(30):
            try:
                clients.append(hc.connect(sock, 2))
            except OSError:
                break
        time.sleep(0.5)
        c0, t0 = cpu_s(pid), time.monotonic()
        time.sleep(2)
        share = (cpu_s(pid) - c0) / (time.monotonic() - t0)
        r.check(share < 0.3, f"at the descriptor limit the daemon does not spin ({share:.0%} CPU)")
        told = 0
        for c in clients:
            c.settimeout(0.05)
            try:
                told += b"out of file descriptors" in c.recv(4096)
            except OSError:
                pass
        r.check(told > 0, f"clients beyond the limit are told why ({told})")
    finally:
        for c in clients:
            c.close()
        first.close()
        resource.prlimit(pid, resource.RLIMIT_NOFILE, (soft, hard))
    served = False
    for _ in range(50):
        try:
            served = status(sock).get("ok", False)
            break
        except (OSError, ConnectionError, ValueError):
            time.sleep(0.1)
    r.check(served, "served again once descriptors are free")
    n = status(sock)["result"]["counters"].get("accept_fd_exhausted", 0)
    r.check(n > 0, f"counters.accept_fd_exhausted counts it ({n})")


def check_slow_reader(r, pid, sock, log_path):
    """3000 requests and no read (issue 27, point 5): dropped after control.unread_timeout_s, told
    why (slow_reader) before the close, its descriptor released, everyone else served."""
    fds0 = fd_count(pid)
    s = hc.connect(sock, 60)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    burst = b"".join(hc.req("status", id=i) + b"\n" for i in range(3000))
    sender = __import__("threading").Thread(target=lambda: _send_quietly(s, burst), daemon=True)
    sender.start()
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and b"does not read its replies" not in open(log_path, "rb").read():
        time.sleep(0.1)
    r.check(status(sock).get("ok", False), "served while a client does not read")
    buf, got, last = [b""], 0, None
    try:
        while True:
            j = json.loads(hc.read_line(s, buf))
            if not j.get("ok"):
                last = j
                break
            if j.get("id") != got:
                break
            got += 1
    except (ConnectionError, OSError):
        pass
    s.close()
    sender.join(5)
    r.check(last is not None and hc.code(last) == "slow_reader" and 0 < got < 3000,
            f"a client that never reads gets {got} replies in order, then why it is closed: {json.dumps(last)[:160]}")
    fds1 = fds0 + 1
    for _ in range(20):
        fds1 = fd_count(pid)
        if fds1 <= fds0:
            break
        time.sleep(0.1)
    r.check(fds1 <= fds0, f"its descriptor is released ({fds0} -> {fds1})")


def _send_quietly(s, data):
    try:
        s.sendall(data)
    except OSError:
        pass  # the daemon closed it: expected


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--seconds", type=float, default=10)
    a = ap.parse_args(argv)
    saccaded, saccadectl = os.path.join(a.bin, "saccaded"), os.path.join(a.bin, "saccadectl")
    scene = os.path.join(os.path.abspath(a.source), "config", "scenes", "default.yaml")
    work = tempfile.mkdtemp(prefix="hostile-ci-")
    os.chmod(work, 0o755)
    tmp = os.path.join(work, "tmp")
    os.mkdir(tmp)
    sock = os.path.join(work, "control.sock")
    cfg = os.path.join(work, "saccaded.yaml")
    with open(cfg, "w") as f:
        f.write(f"sim:\n  scene: {scene}\n  time_scale: 50\ncontrol:\n  socket: {sock}\n  max_clients: 64\n"
                f"  max_connects_per_uid_s: 100000\n  unread_timeout_s: 2\n  drop_grace_s: 10\nlogging:\n  sink: stderr\n  level: info\n")
    log_path = os.path.join(work, "saccaded.log")
    env = dict(os.environ, TMPDIR=tmp, OPENCV_TEMP_PATH=tmp)
    r = Run()
    with open(log_path, "wb") as log:
        daemon = subprocess.Popen([saccaded, "--config", cfg], stdout=log, stderr=log, env=env)
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                if status(sock).get("ok"):
                    break
            except (OSError, ConnectionError, ValueError):
                pass
            if time.monotonic() > deadline or daemon.poll() is not None:
                print("hostile_ci: the daemon did not start:\n" + open(log_path).read(), file=sys.stderr)
                return 1
            time.sleep(0.1)
        pid = daemon.pid
        fds0, hwm0 = fd_count(pid), status_kb(pid, "VmHWM")
        mine = os.path.join(work, "clients")
        os.mkdir(mine)
        victim = os.path.join(work, "victim")
        with open(victim, "w") as f:
            f.write("not to be written through a link\n")
        tally = hc.run(sock, mine, os.path.join(work, "tally.json"), a.seconds, victim, work,
                       skip=hc.NEEDS_OTHER_UID)
        for abuse, t in sorted(tally.by_abuse.items()):
            r.check(not t["violations"], f"{abuse}: {t['tries']} tries, answers {t['answers']} {t['violations']}")
        r.check(daemon.poll() is None, "the daemon is alive")
        time.sleep(1)
        samples = []
        for _ in range(5):
            samples.append(fd_count(pid))
            time.sleep(0.1)
        fds1 = min(samples)
        r.check(fds1 <= fds0 + 1, f"descriptors {fds0} -> {fds1}")
        left = os.listdir(tmp)
        r.check(not left, f"files in the daemon's temporary folder: {left}")
        hwm1 = status_kb(pid, "VmHWM")
        r.check(hwm1 - hwm0 < 512 * 1024, f"peak RSS {hwm0 // 1024} -> {hwm1 // 1024} MB")
        check_exhaustion(r, pid, sock)
        check_slow_reader(r, pid, sock, log_path)
        with open(log_path, "rb") as f:
            text = f.read()
        r.check("\u202e".encode() not in text, "no raw U+202E in the log")
        r.check(text.count(b"control: accept:") <= 3, f"accept errors logged {text.count(b'control: accept:')} times")
    finally:
        daemon.terminate()
        try:
            daemon.wait(20)
        except subprocess.TimeoutExpired:
            daemon.kill()
    check_configs(r, saccaded, work, scene)
    check_saccadectl_timeout(r, saccadectl, work)
    if r.failures:
        print(f"hostile_ci: {len(r.failures)} failed; the daemon's log: {log_path}", file=sys.stderr)
        return 1
    shutil.rmtree(work, ignore_errors=True)
    print(json.dumps({"passed": True}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
