"""graspd_client: a Python client of graspd serve (REST and the graspd.v1 WebSocket).

The standard library for REST and Debian's python3-websockets for the WebSocket (its synchronous
client, websockets.sync is not in 10.4: this module runs a small asyncio loop of its own).

    from graspd_client import Server
    server = Server("http://127.0.0.1:8080", token=None)
    with server.create_session("lift", physics="ode") as s:
        s.subscribe(["telemetry", "events"], rate_hz=60)
        s.wait_for_event("touch", timeout_s=10)
        push(s, impulse_N_s=0.05, direction=(0, 1, 0))
        s.record_csv("push.csv", seconds=2.0)

Every command of the API has a method (pause, resume, step, reset, set_params, drag_start,
drag_move, drag_end, disturb, move_object, time_scale, estop, recover); each waits for the
server's ack and raises GraspdError with the server's code and message when refused.
"""

from __future__ import annotations

import asyncio
import csv
import itertools
import json
import math
import threading
import time
import urllib.error
import urllib.request
from typing import Any, Callable, Iterable, Optional, Sequence

import websockets

__all__ = ["GraspdError", "Server", "Session", "push", "flatten_telemetry", "object_radius_m"]


class GraspdError(RuntimeError):
    """A request the server refused: `code` is its error code (bad_request, forbidden, ...)."""

    def __init__(self, code: str, message: str):
        super().__init__(f"{code}: {message}")
        self.code = code
        self.message = message


class Server:
    """A graspd server at `url` (http://host:port); `token` for control when it requires one."""

    def __init__(self, url: str, token: Optional[str] = None, timeout_s: float = 10.0):
        self.url = url.rstrip("/")
        self.api = self.url + "/api/v1"
        self.token = token
        self.timeout_s = timeout_s

    def request(self, method: str, path: str, body: Any = None, raw: bool = False) -> Any:
        """One REST call; returns the decoded JSON (or the bytes with raw=True)."""
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.api + path, data=data, method=method)
        if data is not None:
            req.add_header("Content-Type", "application/json")
        if self.token:
            req.add_header("Authorization", "Bearer " + self.token)
        try:
            with urllib.request.urlopen(req, timeout=self.timeout_s) as res:
                payload = res.read()
        except urllib.error.HTTPError as e:
            payload = e.read()
            try:
                err = json.loads(payload)["error"]
            except (ValueError, KeyError, TypeError):
                raise GraspdError(f"http_{e.code}", payload.decode(errors="replace")) from None
            raise GraspdError(err.get("code", f"http_{e.code}"), err.get("message", "")) from None
        return payload if raw else json.loads(payload)

    def health(self) -> dict:
        return self.request("GET", "/health")

    def scenarios(self) -> list:
        return self.request("GET", "/scenarios")["scenarios"]

    def params(self) -> list:
        return self.request("GET", "/params")["params"]

    def sessions(self) -> list:
        return self.request("GET", "/sessions")["sessions"]

    def create_session(self, scenario: str = "fig12", physics: str = "none", obj: Optional[str] = None,
                       params: Optional[dict] = None, connect: bool = True) -> "Session":
        """Creates a session (physics "ode" or "none") and, unless connect=False, opens its WebSocket."""
        body: dict = {"scenario": scenario, "physics": physics}
        if obj:
            body["object"] = obj
        if params:
            body["params"] = params
        created = self.request("POST", "/sessions", body)
        session = Session(self, created["id"])
        if connect:
            session.connect()
        return session

    def recordings(self, session_id: Optional[str] = None) -> list:
        """The on-disk MCAP recordings (serve --data-dir), all or one session's."""
        path = f"/sessions/{session_id}/recordings" if session_id else "/recordings"
        return self.request("GET", path)["recordings"]

    def download_recording(self, name: str, path: str) -> str:
        with open(path, "wb") as f:
            f.write(self.request("GET", "/recordings/" + name, raw=True))
        return path


def flatten_telemetry(frame: dict) -> dict:
    """One telemetry frame as a flat row (pandas-friendly): eps_*, palm/object xyz, theta_i, ..."""
    row: dict = {"t_s": frame.get("t_s"), "tick": frame.get("tick")}
    eps = frame.get("eps", {})
    for k, v in eps.items():
        row["eps_" + k] = v
    for name in ("palm", "object", "object_estimate", "grasp_target"):
        pose = frame.get(name)
        if pose:
            for axis, v in zip("xyz", pose["p"]):
                row[f"{name}_{axis}"] = v
    for i, v in enumerate(frame.get("theta_rad", [])):
        row[f"theta_{i}"] = v
    for i, v in enumerate(frame.get("contact_distance_m", [])):
        row[f"l_{i}"] = v
    pads = frame.get("pads", {})
    for i, v in enumerate(pads.get("force_N", []) or []):
        row[f"pad_force_{i}_N"] = v
    for i, v in enumerate(pads.get("touching", []) or []):
        row[f"pad_touching_{i}"] = int(bool(v))
    return row


class Session:
    """One session: its REST calls and its WebSocket (a background thread reads it)."""

    def __init__(self, server: Server, session_id: str):
        self.server = server
        self.id = session_id
        self.hello: dict = {}
        self.telemetry: Optional[dict] = None  # the newest frame
        self.events: list = []
        self._cond = threading.Condition()
        self._replies: dict = {}
        self._ids = itertools.count(1)
        self._listeners: list = []
        self._loop: Optional[asyncio.AbstractEventLoop] = None
        self._ws = None
        self._thread: Optional[threading.Thread] = None
        self._closed = False
        self.error: Optional[BaseException] = None

    # --- connection ----------------------------------------------------------------------------
    def connect(self, timeout_s: float = 10.0) -> "Session":
        ws_url = self.server.url.replace("http://", "ws://").replace("https://", "wss://")
        ws_url += f"/api/v1/sessions/{self.id}/ws"
        headers = {"Authorization": "Bearer " + self.server.token} if self.server.token else None
        ready = threading.Event()

        async def main() -> None:
            try:
                async with websockets.connect(ws_url, extra_headers=headers, subprotocols=["graspd.v1"],
                                              max_size=8 << 20, open_timeout=timeout_s) as ws:
                    self._ws = ws
                    ready.set()
                    async for text in ws:
                        self._dispatch(json.loads(text))
            except BaseException as e:  # noqa: BLE001 - reported to the caller's thread
                self.error = e
            finally:
                ready.set()
                with self._cond:
                    self._closed = True
                    self._cond.notify_all()

        def run() -> None:
            self._loop = asyncio.new_event_loop()
            self._loop.run_until_complete(main())
            self._loop.close()

        self._thread = threading.Thread(target=run, name=f"graspd-{self.id}", daemon=True)
        self._thread.start()
        ready.wait(timeout_s)
        self.wait_for(lambda: bool(self.hello), timeout_s, "hello")
        return self

    def close(self, delete: bool = True) -> None:
        """Closes the WebSocket and (by default) deletes the session."""
        if self._loop and self._ws and not self._closed:
            asyncio.run_coroutine_threadsafe(self._ws.close(), self._loop).result(5)
        if self._thread:
            self._thread.join(5)
        if delete:
            try:
                self.server.request("DELETE", f"/sessions/{self.id}")
            except GraspdError:
                pass

    def __enter__(self) -> "Session":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _dispatch(self, m: dict) -> None:
        op = m.get("op")
        with self._cond:
            if op == "hello":
                self.hello = m
                self.events.extend(m.get("recent_events", []))
            elif op == "telemetry":
                self.telemetry = m
            elif op == "event":
                self.events.append(m)
            if "id" in m and op in ("ack", "error", "subscribed", "unsubscribed", "pong"):
                self._replies[m["id"]] = m
            self._cond.notify_all()
        for f in list(self._listeners):
            f(m)

    def wait_for(self, predicate: Callable[[], bool], timeout_s: float, what: str = "a condition") -> None:
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not predicate():
                left = deadline - time.monotonic()
                if self._closed:
                    raise GraspdError("closed", f"the WebSocket closed while waiting for {what}: {self.error}")
                if left <= 0:
                    raise TimeoutError(f"no {what} within {timeout_s} s")
                self._cond.wait(left)

    def send(self, message: dict, timeout_s: float = 5.0) -> dict:
        """Sends one message with a fresh id and returns the server's reply (raises on an error reply)."""
        mid = next(self._ids)
        message = {**message, "id": mid}
        if not self._loop or self._closed:
            raise GraspdError("closed", "the WebSocket is not open")
        asyncio.run_coroutine_threadsafe(self._ws.send(json.dumps(message)), self._loop).result(timeout_s)
        self.wait_for(lambda: mid in self._replies, timeout_s, f"the reply to {message['op']}")
        with self._cond:
            reply = self._replies.pop(mid)
        if reply.get("op") == "error":
            err = reply.get("error", {})
            raise GraspdError(err.get("code", "error"), err.get("message", ""))
        return reply

    # --- subscriptions -------------------------------------------------------------------------
    def subscribe(self, topics: Sequence[str] = ("telemetry", "events"), rate_hz: float = 30.0) -> dict:
        return self.send({"op": "subscribe", "topics": list(topics), "rate_hz": rate_hz})

    def unsubscribe(self, topics: Sequence[str]) -> dict:
        return self.send({"op": "unsubscribe", "topics": list(topics)})

    def ping(self) -> dict:
        return self.send({"op": "ping"})

    def on_message(self, listener: Callable[[dict], None]) -> None:
        """Calls `listener(message)` for every message (from the reader thread)."""
        self._listeners.append(listener)

    def wait_for_event(self, event_type: str, timeout_s: float = 10.0, after_seq: int = 0) -> dict:
        """The first event of `event_type` (touch, release, impulse, ...) with seq > after_seq: from
        the subscription, the hello's recent events, or the session's log (an event can happen
        before the subscription)."""
        deadline = time.monotonic() + timeout_s
        while True:
            with self._cond:
                for e in self.events:
                    if e.get("type") == event_type and e.get("seq", 0) > after_seq:
                        return e
            for e in self.inspect().get("recent_events", []):
                if e.get("type") == event_type and e.get("seq", 0) > after_seq:
                    return e
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no '{event_type}' event within {timeout_s} s")
            time.sleep(min(0.25, left))

    def latest(self, timeout_s: float = 5.0) -> dict:
        """The newest telemetry frame (subscribe to telemetry first)."""
        self.wait_for(lambda: self.telemetry is not None, timeout_s, "telemetry")
        return self.telemetry

    # --- commands (each returns the ack) -------------------------------------------------------
    def command(self, op: str, **fields: Any) -> dict:
        return self.send({"op": op, **{k: v for k, v in fields.items() if v is not None}})

    def pause(self) -> dict: return self.command("pause")
    def resume(self) -> dict: return self.command("resume")
    def step(self, n: int = 1) -> dict: return self.command("step", n=n)
    def reset(self, scenario: Optional[str] = None, params: Optional[dict] = None) -> dict:
        return self.command("reset", scenario=scenario, params=params)
    def set_params(self, params: dict) -> dict: return self.command("set_params", params=params)
    def drag_start(self, point_world_m: Sequence[float], target_world_m: Optional[Sequence[float]] = None) -> dict:
        return self.command("drag_start", point_world_m=list(point_world_m),
                            target_world_m=list(target_world_m) if target_world_m is not None else None)
    def drag_move(self, target_world_m: Sequence[float]) -> dict:
        return self.command("drag_move", target_world_m=list(target_world_m))
    def drag_end(self) -> dict: return self.command("drag_end")
    def disturb(self, kind: str, vector: Sequence[float], point_world_m: Sequence[float],
                duration_s: Optional[float] = None) -> dict:
        """kind "impulse" (vector in N s) or "force" (N, for duration_s)."""
        return self.command("disturb", kind=kind, vector=list(vector), point_world_m=list(point_world_m),
                            duration_s=duration_s)
    def move_object(self, position_m: Sequence[float], rpy_rad: Optional[Sequence[float]] = None) -> dict:
        return self.command("move_object", position_m=list(position_m),
                            rpy_rad=list(rpy_rad) if rpy_rad is not None else None)
    def time_scale(self, scale: float) -> dict: return self.command("time_scale", scale=scale)
    def estop(self) -> dict: return self.command("estop")
    def recover(self) -> dict: return self.command("recover")

    # --- REST of this session ------------------------------------------------------------------
    def inspect(self) -> dict:
        return self.server.request("GET", f"/sessions/{self.id}")

    def telemetry_csv(self, path: str, from_s: Optional[float] = None, to_s: Optional[float] = None) -> str:
        """The server's 1 kHz recording window as CSV (the same columns as graspd run --csv)."""
        query = "?format=csv" + (f"&from={from_s}" if from_s is not None else "") + (f"&to={to_s}" if to_s is not None else "")
        with open(path, "wb") as f:
            f.write(self.server.request("GET", f"/sessions/{self.id}/telemetry{query}", raw=True))
        return path

    def record_csv(self, path: str, seconds: float, columns: Optional[Iterable[str]] = None) -> int:
        """Writes the telemetry frames received over `seconds` as a flat CSV (pandas.read_csv ready);
        returns the rows written. Subscribe to telemetry first (its rate sets the rows' spacing)."""
        rows: list = []
        self.on_message(lambda m: rows.append(flatten_telemetry(m)) if m.get("op") == "telemetry" else None)
        time.sleep(seconds)
        self._listeners.pop()
        header = list(columns) if columns else list(dict.fromkeys(k for r in rows for k in r))
        with open(path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=header, extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)
        return len(rows)


def object_radius_m(shape: dict, direction: Sequence[float]) -> float:
    """How far the surface of a scene shape lies from its centre along the unit `direction`."""
    t = shape.get("type")
    if t == "sphere":
        return shape["radius_m"]
    if t == "box":
        return sum(abs(d) * h for d, h in zip(direction, shape["half_extents_m"]))
    if t in ("cylinder", "capsule"):
        return shape["radius_m"]
    if t == "ellipsoid":
        return sum(abs(d) * r for d, r in zip(direction, shape["radii_m"]))
    return 0.0


def push(session: Session, impulse_N_s: float, direction: Sequence[float]) -> dict:
    """An impulse of `impulse_N_s` (N s) on the session's object along `direction` (world frame),
    at the point of the object's surface that faces the push (from its current pose and shape)."""
    norm = math.sqrt(sum(d * d for d in direction))
    if not norm > 0:
        raise ValueError("direction must be a non-zero vector")
    d = [x / norm for x in direction]
    frame = session.telemetry or session.inspect()["snapshot"]
    centre = frame["object"]["p"]
    shape: dict = {}
    for o in session.hello.get("scene", {}).get("objects", []):
        if o.get("in_session"):
            shape = o.get("shape", {})
    r = object_radius_m(shape, d)
    point = [c - r * x for c, x in zip(centre, d)]
    return session.disturb("impulse", [impulse_N_s * x for x in d], point)
