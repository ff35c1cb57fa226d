#!/usr/bin/python3
"""The live view (docs/live-view.md) with a real Foxglove WebSocket client (python3-websockets)
against a real saccaded on the simulated world and a real saccade-foxglove.

    live_view.py BIN_DIR SOURCE_DIR WORK_DIR

1. A reference search (no viewer) is watched and recorded (record start, a bag).
2. The same search again with saccade-foxglove serving it: serverInfo with the subprotocol, an
   advertise naming every channel and schema, a 640x480 JPEG during the search, the joint state
   following the PTU's moves, a detection with its 3D position, the weights after each update;
   meanwhile a slow client, a client that never reads, a control-socket subscriber that never
   reads and a hostile client (garbage frames, unknown ops, 10000 subscriptions, an oversized
   message). The drops are counted (saccade-foxglove's stats channel, the daemon's counters) and
   the search's fixations are those of the reference search.
3. saccade-foxglove --replay plays the recorded bag: every wide image of it, at its speed.
"""
import asyncio
import base64
import json
import os
import re
import signal
import socket
import struct
import subprocess
import sys
import time

try:
    import websockets
except ImportError:
    print("skipped: python3-websockets is not installed (tools/setup)")
    sys.exit(77)

BIN, SRC, WORK = (os.path.abspath(a) for a in sys.argv[1:4])
SUB = "foxglove.websocket.v1"
TOPICS = {
    "/wide/left/image": "foxglove.CompressedImage",
    "/wide/left/annotations": "foxglove.ImageAnnotations",
    "/saliency/image": "foxglove.CompressedImage",
    "/object_map/image": "foxglove.CompressedImage",
    "/telephoto/image": "foxglove.CompressedImage",
    "/telephoto/annotations": "foxglove.ImageAnnotations",
    "/ptu/joint_state": "saccade.JointState",
    "/tf": "foxglove.FrameTransforms",
    "/detections": "foxglove.SceneUpdate",
    "/search/state": "saccade.SearchState",
    "/search/weights": "saccade.Weights",
    "/search/events": "saccade.Event",
    "/saccade_foxglove/stats": "saccade.ViewerStats",
}
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)


def jpeg_size(data):
    """(width, height) from a JPEG's SOF marker; None when it is no JPEG."""
    if data[:2] != b"\xff\xd8":
        return None
    i = 2
    while i + 9 < len(data):
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        length = struct.unpack(">H", data[i + 2:i + 4])[0]
        if marker in (0xC0, 0xC1, 0xC2):
            h, w = struct.unpack(">HH", data[i + 5:i + 9])
            return w, h
        i += 2 + length
    return None


class Control:
    """A client of saccaded's control socket (JSON lines)."""

    def __init__(self, path):
        self.s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.s.connect(path)
        self.f = self.s.makefile("rb")

    def request(self, obj, fd=None):
        line = (json.dumps(obj) + "\n").encode()
        if fd is None:
            self.s.sendall(line)
        else:
            socket.send_fds(self.s, [line], [fd])
        while True:
            j = json.loads(self.f.readline())
            if "ok" in j:
                return j

    def event(self, timeout):
        self.s.settimeout(timeout)
        try:
            line = self.f.readline()
        except (socket.timeout, TimeoutError):
            return None
        finally:
            self.s.settimeout(None)
        return json.loads(line) if line else None


def start_daemon(name):
    sock = os.path.join(WORK, name + ".sock")
    cfg = os.path.join(WORK, "saccaded.yaml")
    with open(cfg, "w") as f:
        f.write("sim:\n  scene: %s/config/scenes/default.yaml\n  time_scale: 50\n"
                "logging:\n  sink: stderr\n  level: info\n" % SRC)
    log = open(os.path.join(WORK, name + ".log"), "w")
    p = subprocess.Popen([BIN + "/saccaded", "--config", cfg, "--socket", sock], stdout=log, stderr=log)
    for _ in range(200):
        if os.path.exists(sock):
            try:
                Control(sock).request({"v": 1, "cmd": "version"})
                return p, sock
            except OSError:
                pass
        time.sleep(0.05)
    p.kill()
    raise SystemExit("saccaded did not come up; see " + log.name)


SEARCH = {"v": 1, "cmd": "search", "sample": SRC + "/tests/data/box.png", "count": 4, "strategy": "B1T1K1",
          "views": 4}


def fixation_key(e):
    return (e["view"], e["band"], e["rank"], e["target"])


def reference_search():
    """The search with no viewer: its fixations, and a bag of it."""
    p, sock = start_daemon("reference")
    try:
        w = Control(sock)
        w.request({"v": 1, "cmd": "watch"})
        c = Control(sock)
        bag = os.path.join(WORK, "run.bag")
        fd = os.open(bag, os.O_WRONLY | os.O_CREAT, 0o644)
        r = c.request({"v": 1, "cmd": "record", "action": "start", "file": "run.bag", "fd": True}, fd=fd)
        os.close(fd)
        check(r.get("ok"), "record start: " + json.dumps(r)[:200])
        r = c.request(SEARCH)
        check(r.get("ok"), "reference search started")
        fixations, deadline = [], time.time() + 120
        while time.time() < deadline:
            e = w.event(5)
            if e and e.get("event") == "fixation":
                fixations.append(e)
            if e and e.get("event") == "done":
                break
        hop = c.request({"v": 1, "cmd": "status"})["result"]["search"]["event_hop_ms"]
        print("measured: without a viewer, the engine's event hop p50 %.2f ms, p99 %.2f ms, max %.2f ms" %
              (hop["p50"], hop["p99"], hop["max"]))
        r = c.request({"v": 1, "cmd": "record", "action": "stop"})
        check(r.get("ok"), "record stop: %s" % json.dumps(r)[:200])
        return fixations, bag
    finally:
        p.terminate()
        p.wait(10)


def start_foxglove(args):
    err = open(os.path.join(WORK, "foxglove-%d.err" % time.monotonic_ns()), "w+")
    p = subprocess.Popen([BIN + "/saccade-foxglove", "--port", "0"] + args, stdout=err, stderr=err)
    for _ in range(200):
        err.seek(0)
        m = re.search(r"ws://127\.0\.0\.1:(\d+)", err.read())
        if m:
            return p, int(m.group(1)), err
        if p.poll() is not None:
            break
        time.sleep(0.05)
    err.seek(0)
    raise SystemExit("saccade-foxglove did not start: " + err.read())


def parse_data(msg):
    check(isinstance(msg, bytes) and msg[0] == 1, "message data is binary with opcode 1") if not isinstance(
        msg, bytes) or msg[0] != 1 else None
    sub, ns = struct.unpack("<IQ", msg[1:13])
    return sub, ns, json.loads(msg[13:])


async def handshake(port, rcvbuf=None, **kw):
    if rcvbuf:
        # A small receive buffer, so that the kernel does not read for a slow client.
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        s.connect(("127.0.0.1", port))
        kw["sock"] = s
    ws = await websockets.connect("ws://127.0.0.1:%d" % port, subprotocols=[SUB], max_size=1 << 24, **kw)
    info = json.loads(await ws.recv())
    adv = json.loads(await ws.recv())
    return ws, info, adv


def channel_ids(adv):
    return {c["topic"]: c["id"] for c in adv["channels"]}


async def subscribe(ws, adv, topics, base):
    ids = channel_ids(adv)
    subs = [{"id": base + i, "channelId": ids[t]} for i, t in enumerate(topics)]
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
    return {base + i: t for i, t in enumerate(topics)}


async def hostile(port, results):
    ws, _, adv = await handshake(port)
    statuses = []

    async def drain(n, timeout=5):
        end = time.time() + timeout
        while len(statuses) < n and time.time() < end:
            try:
                m = await asyncio.wait_for(ws.recv(), timeout=end - time.time())
            except asyncio.TimeoutError:
                break
            if isinstance(m, str) and json.loads(m).get("op") == "status":
                statuses.append(json.loads(m))

    await ws.send("}{ not json")
    await ws.send(b"\x00\xff\x13garbage")
    await ws.send(json.dumps({"op": "launchMissiles"}))
    await ws.send(json.dumps([1, 2, 3]))
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": i, "channelId": 1} for i in range(10000)]}))
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": -1, "channelId": "x"}, {"id": 5,
                                                                                                  "channelId": 999}]}))
    await ws.send(json.dumps({"op": "unsubscribe", "subscriptionIds": [123456789]}))
    await drain(7)
    results["statuses"] = statuses
    # Too large a message: the server closes this connection, and only this one.
    try:
        await ws.send("x" * (2 << 20))
        await asyncio.wait_for(ws.recv(), timeout=5)
        while True:
            await asyncio.wait_for(ws.recv(), timeout=5)
    except websockets.exceptions.ConnectionClosed as e:
        results["closed"] = e.code if e.rcvd else -1
    except asyncio.TimeoutError:
        results["closed"] = None


async def live(port, sock, reference):
    # Without the subprotocol: refused at the handshake.
    try:
        async with websockets.connect("ws://127.0.0.1:%d" % port):
            refused = False
    except websockets.exceptions.InvalidHandshake:
        refused = True
    check(refused, "a client without the foxglove.websocket.v1 subprotocol is refused")

    ws, info, adv = await handshake(port)
    check(ws.subprotocol == SUB, "the server chose subprotocol " + str(ws.subprotocol))
    check(info.get("op") == "serverInfo" and info.get("name") == "saccade-foxglove" and
          isinstance(info.get("capabilities"), list) and isinstance(info.get("supportedEncodings"), list) and
          "sessionId" in info, "serverInfo: " + json.dumps(info))
    got = {c["topic"]: c for c in adv.get("channels", [])}
    check(adv.get("op") == "advertise" and all(t in got and got[t]["schemaName"] == s for t, s in TOPICS.items()),
          "advertise names every channel with its schema: " + ", ".join(sorted(got)))
    check(all(c["encoding"] == "json" and c["schemaEncoding"] == "jsonschema" and
              isinstance(json.loads(c["schema"]), dict) for c in got.values()), "every schema is a JSON Schema")
    subs = await subscribe(ws, adv, list(TOPICS), 100)

    slow, _, slow_adv = await handshake(port, rcvbuf=16384, max_queue=1)
    await subscribe(slow, slow_adv, ["/wide/left/image", "/telephoto/image", "/saliency/image"], 1)
    deaf, _, deaf_adv = await handshake(port, rcvbuf=16384, max_queue=1, read_limit=1 << 12)
    await subscribe(deaf, deaf_adv, list(TOPICS), 1)
    # A control-socket subscriber that never reads: the daemon drops its frames, not the search.
    deaf_unix = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    deaf_unix.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    deaf_unix.connect(sock)
    deaf_unix.sendall(b'{"v":1,"cmd":"live","rate_hz":10}\n')

    ctl = Control(sock)
    for bad in ({"v": 1, "cmd": "live", "rate_hz": 100}, {"v": 1, "cmd": "live", "rate_hz": "fast"},
                {"v": 1, "cmd": "live", "colour": True}):
        r = ctl.request(bad)
        check(not r["ok"] and r["error"]["code"] == "bad_request", "live refuses " + json.dumps(bad))
    r = ctl.request(SEARCH)
    check(r.get("ok"), "search started")
    hostile_results = {}
    hostile_task = asyncio.ensure_future(hostile(port, hostile_results))

    async def slow_reader():
        n = 0
        try:
            while True:
                await slow.recv()
                n += 1
                await asyncio.sleep(1.0)
        except (websockets.exceptions.ConnectionClosed, asyncio.CancelledError):
            return n

    slow_task = asyncio.ensure_future(slow_reader())

    images, joints, fixations, detections, weights, states, stats = [], [], [], [], [], [], []
    done = None
    t_end = time.time() + 120
    t_first = None
    while time.time() < t_end and done is None:
        try:
            m = await asyncio.wait_for(ws.recv(), timeout=10)
        except asyncio.TimeoutError:
            break
        if isinstance(m, str):
            continue
        sub, ns, payload = parse_data(m)
        topic = subs.get(sub)
        now = time.time()
        if topic == "/wide/left/image":
            images.append((now, jpeg_size(base64.b64decode(payload["data"])), payload))
            t_first = t_first or now
        elif topic == "/ptu/joint_state":
            joints.append((now, payload))
        elif topic == "/search/events":
            if payload.get("event") == "fixation":
                fixations.append((now, payload))
            if payload.get("event") == "done":
                done = payload
        elif topic == "/detections":
            detections.append(payload)
        elif topic == "/search/weights":
            weights.append(payload)
        elif topic == "/search/state":
            states.append(payload)
        elif topic == "/saccade_foxglove/stats":
            stats.append(payload)
    # More stats, the slow and deaf clients still connected: at least 2.5 s, and until both have
    # had frames dropped (the stream goes on after the search; how soon a queue passes its bound
    # depends on how long the search ran and on the kernel's socket buffers), at most 30 s.
    def both_dropped(st):
        cl = st["clients"]
        fastest = max(cl, key=lambda c: c["sent"]) if cl else {}
        sl = [c for c in cl if c["subscriptions"] == 3]
        de = [c for c in cl if c["subscriptions"] == 13 and c is not fastest]
        return bool(sl and sl[0]["dropped"] > 0 and de and de[0]["dropped"] > 0)

    least, end = time.time() + 2.5, time.time() + 30
    while time.time() < end and not (time.time() > least and stats and both_dropped(stats[-1])):
        try:
            m = await asyncio.wait_for(ws.recv(), timeout=1)
        except asyncio.TimeoutError:
            continue
        if isinstance(m, bytes):
            sub, ns, payload = parse_data(m)
            if subs.get(sub) == "/saccade_foxglove/stats":
                stats.append(payload)
            elif subs.get(sub) == "/search/state":
                states.append(payload)
    await hostile_task
    slow_task.cancel()
    slow_read = await slow_task

    check(done is not None, "the search ended: " + json.dumps(done)[:200])
    searching = [s for _, s, p in images if s]
    check(any(s == (640, 480) for s in searching), "a 640x480 JPEG of the wide image during the search (%d images)" %
          len(images))
    if images:
        span = images[-1][0] - images[0][0]
        rate = (len(images) - 1) / span if span > 0 else 0
        check(rate >= 3, "the fast client got %.1f wide images a second beside the slow ones" % rate)
        check(rate <= 10.5, "the rate is bounded (%.1f a second, at most 10)" % rate)
    # The joint state follows each move: a joint state at the fixation's pan and tilt.
    followed = 0
    for t, f in fixations:
        if any(abs(j["position_deg"][0] - f["pan"]) < 0.5 and abs(j["position_deg"][1] - f["tilt"]) < 0.5
               for tj, j in joints if t - 5 <= tj <= t + 1):
            followed += 1
    check(fixations and followed == len(fixations),
          "the joint state reached each of the %d fixations' pan and tilt (%d did)" % (len(fixations), followed))
    check(len({tuple(round(x, 2) for x in j["position_deg"]) for _, j in joints}) > len(fixations),
          "the joint state moves (%d distinct poses)" % len({tuple(j["position_deg"]) for _, j in joints}))
    positioned = [e for d in detections for e in d["entities"] if e["spheres"]]
    check(positioned, "a detection as a SceneUpdate entity with a 3D position")
    if positioned:
        p = positioned[0]["spheres"][0]["pose"]["position"]
        dist = (p["x"] ** 2 + p["y"] ** 2 + p["z"] ** 2) ** 0.5
        check(0.3 < dist < 50 and positioned[0]["frame_id"] == "room", "its position %s is %.2f m away" % (p, dist))
    check(len(weights) >= 2 and all(len(w["values"]) == 45 for w in weights),
          "the weights, 45 of them, after each update (%d messages)" % len(weights))
    check(any(s["state"] == "searching" for s in states) and states and states[-1]["end_reason"] != "none",
          "the search state, then its end reason (%s)" % (states[-1]["end_reason"] if states else None))

    # The drops, counted; the search unchanged.
    last = stats[-1]["clients"] if stats else []
    fast = max(last, key=lambda c: c["sent"]) if last else {}
    slow_stats = [c for c in last if c["subscriptions"] == 3]
    deaf_stats = [c for c in last if c["subscriptions"] == 13 and c is not fast]
    check(len(last) >= 3 and slow_stats and slow_stats[0]["dropped"] > 0,
          "saccade-foxglove counts the slow client's drops: %s" % last)
    check(deaf_stats and deaf_stats[0]["dropped"] > 0, "and the deaf client's")
    check(fast.get("dropped") == 0, "the fast client lost nothing")
    check(slow_read > 0, "the slow client read %d messages" % slow_read)
    status = ctl.request({"v": 1, "cmd": "status"})["result"]
    counters = status["counters"]
    hop = status["search"]["event_hop_ms"]
    print("measured: with 4 viewers, the engine's event hop p50 %.2f ms, p99 %.2f ms, max %.2f ms" %
          (hop["p50"], hop["p99"], hop["max"]))
    check(counters["live_frames_dropped"] > 0 and counters["live_frames_sent"] > 0,
          "the daemon counts the frames it dropped for its deaf subscriber (%d sent, %d dropped)" %
          (counters["live_frames_sent"], counters["live_frames_dropped"]))
    got_keys = [fixation_key(f) for _, f in fixations]
    ref_keys = [fixation_key(f) for f in reference]
    check(got_keys == ref_keys, "the fixations are the reference search's: %s vs %s" % (got_keys, ref_keys))
    # Two searches without any viewer differ by up to 0.5 degrees in the later views (the base's
    # turn and the PTU's ringing run in real time); the decisions above are exact.
    check(all(abs(a["pan"] - b["pan"]) < 1.0 and abs(a["tilt"] - b["tilt"]) < 1.0
              for (_, a), b in zip(fixations, reference)), "at the same pan and tilt (1 degree): %s vs %s" %
          ([(round(a["pan"], 2), round(a["tilt"], 2)) for _, a in fixations],
           [(round(b["pan"], 2), round(b["tilt"], 2)) for b in reference]))

    st = hostile_results.get("statuses", [])
    texts = " | ".join(s["message"] for s in st)
    check(any(s["level"] == 2 and "JSON" in s["message"] for s in st), "garbage text is answered with an error status")
    check(any("binary" in s["message"] for s in st), "a binary frame is refused")
    check(any(s["level"] == 1 and "launchMissiles" in s["message"] for s in st), "an unknown op gets a warning")
    check(any("over the limit of 256" in s["message"] for s in st), "10000 subscriptions: the excess is refused")
    check(any("unknown channels" in s["message"] and "malformed" in s["message"] for s in st),
          "bad subscriptions are refused: " + texts[:300])
    check(hostile_results.get("closed") == 1009, "an oversized message closes that client (code %s)" %
          hostile_results.get("closed"))
    await ws.close()
    await slow.close()
    deaf_unix.close()
    try:
        await asyncio.wait_for(deaf.close(), timeout=3)
    except asyncio.TimeoutError:
        pass


async def replay(bag):
    import rosbag
    times = [t.to_sec() for _, _, t in rosbag.Bag(bag).read_messages(topics=["/wide/left/image_raw"])]
    check(len(times) >= 3, "the bag holds %d wide images" % len(times))
    speed = 50.0
    p, port, err = start_foxglove(["--replay", bag, "--speed", str(speed)])
    try:
        ws, info, adv = await handshake(port)
        subs = await subscribe(ws, adv, ["/wide/left/image", "/ptu/joint_state", "/search/events"], 1)
        got, first, last = 0, None, None
        while True:
            try:
                m = await asyncio.wait_for(ws.recv(), timeout=10)
            except asyncio.TimeoutError:
                break
            if isinstance(m, str):
                if "replay finished" in m:
                    break
                continue
            sub, ns, payload = parse_data(m)
            if subs[sub] == "/wide/left/image":
                got += 1
                first = first or time.time()
                last = time.time()
                check(jpeg_size(base64.b64decode(payload["data"])) == (640, 480), "replayed image %d is a 640x480 JPEG"
                      % got) if got == 1 else None
        check(got == len(times), "the replay sent the bag's %d wide images (%d)" % (len(times), got))
        if got > 1:
            want = (times[-1] - times[0]) / speed
            took = last - first
            check(abs(took - want) < 0.25 * want + 0.5, "at the recorded speed x%g: %.2f s for %.2f s" %
                  (speed, took, want))
        await ws.close()
    finally:
        p.send_signal(signal.SIGTERM)
        check(p.wait(10) == 0, "saccade-foxglove --replay exits 0 on SIGTERM")


def layout():
    """The shipped Foxglove layout names only advertised topics."""
    with open(os.path.join(SRC, "tools/saccade-foxglove/saccade-layout.json")) as f:
        text = f.read()
    lay = json.loads(text)
    named = set(re.findall(r'"(/[a-z_/]+?)(?:\.[^"]*)?"', text))
    check("layout" in lay and "configById" in lay and named and named <= set(TOPICS),
          "the layout names advertised topics only: %s" % sorted(named - set(TOPICS)))


def main():
    os.makedirs(WORK, exist_ok=True)
    layout()
    reference, bag = reference_search()
    check(len(reference) >= 2, "the reference search made %d fixations" % len(reference))
    d, sock = start_daemon("live")
    fox, port, err = start_foxglove(["--socket", sock])
    try:
        asyncio.run(live(port, sock, reference))
        check(fox.poll() is None, "saccade-foxglove survived")
        check(d.poll() is None, "saccaded survived")
    finally:
        fox.send_signal(signal.SIGTERM)
        check(fox.wait(10) == 0, "saccade-foxglove exits 0 on SIGTERM")
        d.terminate()
        d.wait(10)
    asyncio.run(replay(bag))
    # Issue 29, point 6: with --json, stdout is the JSON alone (the log goes to stderr).
    r = subprocess.run([BIN + "/saccade-bench", "search", "--replay", bag, "--json"], capture_output=True, text=True,
                       timeout=300)
    try:
        result = json.loads(r.stdout)
    except ValueError:
        result = None
    check(r.returncode == 0 and isinstance(result, dict) and result.get("replay") == bag,
          "saccade-bench search --replay --json prints only JSON on stdout: %r" % r.stdout[:200])
    if os.path.exists(bag):
        os.unlink(bag)
    if failures:
        print("%d failed:\n  " % len(failures) + "\n  ".join(failures))
        err.seek(0)
        print(err.read()[-3000:])
        sys.exit(1)
    print("all passed")


main()
