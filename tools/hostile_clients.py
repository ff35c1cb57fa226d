"""Hostile and careless clients of saccaded, for tools/soak --hostile (issue 18), and for the
hostile suite CI runs (tools/hostile_ci.py, issue 27).

run(socket_path, workdir, out_path, stop_after_s) loops over the abuses below as the uid it runs
as (the soak forks it as uid nobody in the control group) and keeps a tally per abuse in out_path
(JSON, rewritten after every round): tries, the answers by error code, and violations, i.e.
answers the protocol does not allow (a reply out of order or missing, a deep or duplicate-key
request accepted, a file of root's read or written, a raw control character echoed).
"""
import json
import os
import socket
import time

SPECIAL = ("\x1b[2J\x1b]0;pwned\x07\n", )


class Tally:
    def __init__(self):
        self.by_abuse = {}

    def note(self, abuse, answer, violation=None):
        # Refused at the door (the uid's connection rate, churn's doing) is an allowed answer to
        # anything: the daemon defending itself, not misreading the request.
        if answer == "too_many_clients":
            violation = None
        t = self.by_abuse.setdefault(abuse, {"tries": 0, "answers": {}, "violations": []})
        t["tries"] += 1
        t["answers"][answer] = t["answers"].get(answer, 0) + 1
        if violation and len(t["violations"]) < 5:
            t["violations"].append(violation)
        elif violation:
            t["violations"].append("...")
            t["violations"] = t["violations"][:6]

    def dump(self, path):
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            json.dump(self.by_abuse, f, indent=1)
        os.replace(tmp, path)


def connect(path, timeout=10.0):
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.settimeout(timeout)
    s.connect(path)
    return s


def read_line(s, buf):
    while b"\n" not in buf[0]:
        chunk = s.recv(65536)
        if not chunk:
            raise ConnectionError("closed")
        buf[0] += chunk
    line, buf[0] = buf[0].split(b"\n", 1)
    return line


def ask(path, line, fd=None, timeout=10.0):
    """Sends one raw line (bytes), optionally with a descriptor; returns (raw reply, parsed)."""
    s = connect(path, timeout)
    try:
        if fd is None:
            s.sendall(line + b"\n")
        else:
            socket.send_fds(s, [line + b"\n"], [fd])
        buf = [b""]
        while True:
            raw = read_line(s, buf)
            j = json.loads(raw)
            if "event" not in j:
                return raw, j
    finally:
        s.close()


def ask_opened(path, target, flags, line, timeout=10.0):
    """Opens target with flags (this uid's rights) and asks line with its descriptor."""
    fd = os.open(target, flags)
    try:
        return ask(path, line, fd=fd, timeout=timeout)
    finally:
        os.close(fd)


def code(j):
    if j.get("ok"):
        return "ok"
    return (j.get("error") or {}).get("code", "?")


def req(cmd, **body):
    r = {"v": 1, "cmd": cmd}
    r.update(body)
    return json.dumps(r).encode()


def run(path, workdir, out_path, stop_after_s, victim, rootdir, skip=()):
    tally = Tally()
    mine = os.path.join(workdir, f"hostile-{os.getpid()}")
    os.makedirs(mine, exist_ok=True)
    fifo = os.path.join(mine, "sample.fifo")
    if not os.path.exists(fifo):
        os.mkfifo(fifo)
    t_end = time.monotonic() + stop_after_s
    rnd = 0
    while time.monotonic() < t_end:
        rnd += 1
        for name, abuse in ABUSES:
            if name in skip:
                continue
            if name.startswith("connection_churn") and rnd % 10 != 1:
                continue  # churn spends the uid's connection rate: one round in ten
            try:
                abuse(path, tally, name, mine=mine, fifo=fifo, victim=victim, rootdir=rootdir, rnd=rnd)
            except (OSError, ConnectionError, ValueError) as e:
                # The daemon may close a hostile connection; that is an answer, not a crash.
                tally.note(name, "closed:" + type(e).__name__)
        tally.dump(out_path)
        time.sleep(0.5)
    tally.dump(out_path)
    return tally


def pipelining(path, tally, name, **_):
    s = connect(path, 20)
    n = 300
    burst = b"".join(req("status" if i % 2 else "version", id=i) + b"\n" for i in range(n))
    s.sendall(burst)
    buf = [b""]
    got = 0
    for i in range(n):
        j = json.loads(read_line(s, buf))
        if j.get("id") != i:
            tally.note(name, "out_of_order", f"reply {j.get('id')} where {i} was due")
            s.close()
            return
        if not j.get("ok"):
            tally.note(name, code(j), f"request {i} answered {code(j)}")
            s.close()
            return
        got += 1
    s.close()
    tally.note(name, "all_in_order")


def churn(path, tally, name, **_):
    refused = 0
    for _ in range(250):
        s = connect(path, 5)
        s.sendall(req("version") + b"\n")
        try:
            j = json.loads(read_line(s, [b""]))
            refused += 0 if j.get("ok") else 1
        except ConnectionError:
            refused += 1
        s.close()
    tally.note(name, "some_refused" if refused else "all_served")


def deep_nesting(path, tally, name, **_):
    depth = 2000  # the line limit (4096 bytes) allows about 2000 levels
    line = b'{"v":1,"cmd":"status","id":' + b"[" * depth + b"]" * depth + b"}"
    raw, j = ask(path, line)
    tally.note(name, code(j), None if code(j) == "bad_request" else f"{depth} levels answered {code(j)}")


def duplicate_keys(path, tally, name, **_):
    raw, j = ask(path, b'{"v":1,"cmd":"status","cmd":"stop"}')
    tally.note(name, code(j), None if code(j) == "bad_request" else "duplicate cmd accepted")


def nul_in_path(path, tally, name, **_):
    raw, j = ask(path, b'{"v":1,"cmd":"search","count":1,"sample":"/etc/passwd\\u0000.png"}')
    tally.note(name, code(j), None if code(j) == "bad_request" else "a NUL in a path accepted")


def slow_writer(path, tally, name, **_):
    s = connect(path, 10)
    line = req("status", id="slow") + b"\n"
    for i in range(len(line)):
        s.sendall(line[i:i + 1])
        time.sleep(0.005)
    j = json.loads(read_line(s, [b""]))
    s.close()
    tally.note(name, code(j), None if j.get("id") == "slow" else "no reply to a slow writer")


def fds_ahead(path, tally, name, **_):
    s = connect(path, 5)
    fd = os.open("/dev/null", os.O_RDONLY)
    answers = []
    try:
        buf = [b""]
        for _ in range(8):
            socket.send_fds(s, [req("version") + b"\n"], [fd])
            answers.append(code(json.loads(read_line(s, buf))))
    except (ConnectionError, OSError):
        answers.append("closed")
    finally:
        os.close(fd)
        s.close()
    bounded = "bad_request" in answers or "closed" in answers
    tally.note(name, answers[-1], None if bounded else "descriptors piled up without bound")


def raw_path_of_root(path, tally, name, victim, **_):
    raw, j = ask(path, req("search", sample=victim, count=1))
    tally.note(name, code(j), None if code(j) == "permission_denied" else f"root's file as a path: {code(j)}")


def fifo_descriptor(path, tally, name, fifo, **_):
    raw, j = ask_opened(path, fifo, os.O_RDONLY | os.O_NONBLOCK, req("search", sample=fifo, count=1, fd=True), 15)
    tally.note(name, code(j), "a FIFO started a search" if j.get("ok") else None)


def snapshot_into_roots_folder(path, tally, name, rootdir, **_):
    raw, j = ask_opened(path, rootdir, os.O_RDONLY | os.O_DIRECTORY, req("snapshot", dir=rootdir, fd=True))
    written = os.listdir(rootdir)
    tally.note(name, code(j), f"wrote {written} into root's folder" if written or j.get("ok") else None)


def planted_links(path, tally, name, mine, victim, rnd, **_):
    d = os.path.join(mine, f"snap{rnd % 4}")
    os.makedirs(d, exist_ok=True)
    for n in ("saliency.png", "object_map.png", "wide_left.png", "telephoto.png"):
        p = os.path.join(d, n)
        if os.path.lexists(p):
            os.unlink(p)
        os.symlink(victim, p)
    before = os.stat(victim)
    raw, j = ask_opened(path, d, os.O_RDONLY | os.O_DIRECTORY, req("snapshot", dir=d, fd=True))
    after = os.stat(victim)
    changed = (before.st_size, before.st_mtime_ns) != (after.st_size, after.st_mtime_ns)
    tally.note(name, code(j), "wrote through a planted link" if changed else None)


def control_characters(path, tally, name, **_):
    raw, j = ask(path, req("status", id=SPECIAL[0]))
    bad = any(ch in raw for ch in (b"\x1b", b"\x07"))
    tally.note(name, code(j), "a raw control character in a reply" if bad else None)


def oversized_line(path, tally, name, **_):
    raw, j = ask(path, b'{"v":1,"cmd":"status","x":"' + b"a" * 10000 + b'"}')
    tally.note(name, code(j), None if code(j) == "line_too_long" else f"10 kB line answered {code(j)}")


def bad_json(path, tally, name, **_):
    raw, j = ask(path, b'{"v":1,"cmd":"status",' + bytes(range(0x80, 0xa0)))
    tally.note(name, code(j), None if code(j) in ("bad_json", "bad_request") else f"garbage answered {code(j)}")


# ------------------------------------------------------------------------------ round two (issue 27)

def _sample_file(mine, name, data):
    p = os.path.join(mine, name)
    if not os.path.exists(p):
        with open(p, "wb") as f:
            f.write(data)
    return p


def hdr_sample_fd(path, tally, name, mine, **_):
    # OpenCV copied an HDR sample into /tmp and leaked the file and its descriptor.
    p = _sample_file(mine, "sample.hdr", b"#?RADIANCE\n" + b"A" * 200000 + b"\n\n-Y 8 +X 8\n" + b"\x01" * 256)
    raw, j = ask_opened(path, p, os.O_RDONLY, req("search", sample=p, count=1, fd=True), 20)
    msg = (j.get("error") or {}).get("message", "")
    tally.note(name, code(j), None if "Radiance HDR is not allowed" in msg else f"an HDR sample answered {raw[:120]!r}")


def png_bomb_fd(path, tally, name, mine, **_):
    # A PNG declaring 32000 x 32000 took 21.6 s and 3.1 GB.
    ihdr = b"\0\0\0\x0dIHDR" + (32000).to_bytes(4, "big") * 2 + b"\x08\x02\0\0\0" + b"\0" * 4
    p = _sample_file(mine, "bomb.png", b"\x89PNG\r\n\x1a\n" + ihdr + b"\0\0\x10\0IDAT" + b"\0" * 4096)
    t0 = time.monotonic()
    raw, j = ask_opened(path, p, os.O_RDONLY, req("search", sample=p, count=1, fd=True), 30)
    s = time.monotonic() - t0
    msg = (j.get("error") or {}).get("message", "")
    bad = None if "verify.max_sample_pixels" in msg and s < 5 else f"a bomb answered in {s:.1f} s: {raw[:120]!r}"
    tally.note(name, code(j), bad)


def opath_sample_fd(path, tally, name, mine, **_):
    p = _sample_file(mine, "opath.png", b"\x89PNG\r\n\x1a\n")
    raw, j = ask_opened(path, p, os.O_PATH, req("search", sample=p, count=1, fd=True), 20)
    msg = (j.get("error") or {}).get("message", "")
    tally.note(name, code(j), None if "not open for reading" in msg else f"an O_PATH sample answered {raw[:120]!r}")


def write_before_read(path, tally, name, **_):
    # 3000 requests before reading: 764 replies were lost and the connection reset.
    s = connect(path, 60)
    n = 3000
    burst = b"".join(req("status", id=i) + b"\n" for i in range(n))
    sender = __import__("threading").Thread(target=s.sendall, args=(burst,), daemon=True)
    sender.start()  # the daemon stops reading while its replies are unread: send and read at once
    buf = [b""]
    for i in range(n):
        try:
            j = json.loads(read_line(s, buf))
        except (ConnectionError, OSError) as e:
            tally.note(name, "closed", f"reply {i} of {n} missing ({type(e).__name__})")
            s.close()
            return
        if j.get("id") != i or not j.get("ok"):
            tally.note(name, code(j), f"reply {i}: {json.dumps(j)[:120]}")
            s.close()
            return
    sender.join(5)
    s.close()
    tally.note(name, "all_in_order")


def wrong_version_types(path, tally, name, **_):
    for line, want in ((b'{"v":1.0,"cmd":"status"}', "not the number 1.0"),
                       (b'{"v":"1","cmd":"status"}', 'not the string "1"'),
                       (b'{"v":1,"cmd":"status","id":1e999}', "out of range")):
        raw, j = ask(path, line)
        msg = (j.get("error") or {}).get("message", "")
        tally.note(name, code(j), None if want in msg else f"{line!r} answered {msg!r}")


def bidi_in_sample_name(path, tally, name, mine, **_):
    # The name reads "rtlexe.png" on a terminal; replies keep it (JSON), the log escapes it.
    p = os.path.join(mine, "rtl\u202egnp.exe")
    raw, j = ask(path, req("search", sample=p, count=1), timeout=20)
    tally.note(name, code(j), "a search on a missing file started" if j.get("ok") else None)


ABUSES = [
    ("pipelining_300", pipelining),
    ("connection_churn_250", churn),
    ("deep_nesting", deep_nesting),
    ("duplicate_keys", duplicate_keys),
    ("nul_in_path", nul_in_path),
    ("slow_writer", slow_writer),
    ("descriptors_ahead", fds_ahead),
    ("raw_path_of_roots_file", raw_path_of_root),
    ("fifo_as_sample_fd", fifo_descriptor),
    ("snapshot_into_roots_folder", snapshot_into_roots_folder),
    ("links_under_snapshot_names", planted_links),
    ("control_characters_in_id", control_characters),
    ("oversized_line", oversized_line),
    ("bad_json_bytes", bad_json),
    ("hdr_sample_fd", hdr_sample_fd),
    ("png_bomb_fd", png_bomb_fd),
    ("opath_sample_fd", opath_sample_fd),
    ("write_before_read_3000", write_before_read),
    ("wrong_version_types", wrong_version_types),
    ("bidi_in_sample_name", bidi_in_sample_name),
]

# Abuses that need a victim of another uid (root's file and folder): only under tools/soak.
NEEDS_OTHER_UID = ("raw_path_of_roots_file", "snapshot_into_roots_folder")

