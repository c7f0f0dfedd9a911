"""A Foxglove WebSocket protocol client, written from the published
specification (foxglove/ws-protocol, docs/spec.md, subprotocol
`foxglove.websocket.v1`) on the `websockets` package: nothing of the
project's or of Foxglove's own code.

What it speaks of the protocol:
- the handshake offers the subprotocol `foxglove.websocket.v1` and its
  newer name `foxglove.sdk.v1` (the same protocol, renamed by Foxglove when
  its SDK and foxglove_bridge 3 took the server over; those accept only the
  new name), and the server must select one;
- text frames are JSON objects with an `op`: the server sends `serverInfo`
  first, then `advertise` (channels: id, topic, encoding, schemaName, schema,
  schemaEncoding) and `unadvertise`; the client sends `subscribe`
  (subscriptions: client-chosen id, channelId);
- binary frames start with a 1-byte opcode; 0x01 is Message Data: uint32
  subscription id, uint64 receive timestamp (ns), then the payload, all
  integers little-endian.
"""

from __future__ import annotations

import asyncio
import json
import struct
import time
from dataclasses import dataclass, field

import websockets

SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
OP_MESSAGE_DATA = 0x01


@dataclass
class Channel:
    id: int
    topic: str
    encoding: str
    schema_name: str
    schema: str
    schema_encoding: str | None


@dataclass
class Message:
    channel: Channel
    receive_ns: int
    payload: bytes


@dataclass
class Session:
    server_info: dict = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    subscribed: dict[int, Channel] = field(default_factory=dict)  # subscription id -> channel
    subscribed_at_ns: int | None = None
    closed_by_server: bool = False
    log: list[str] = field(default_factory=list)


async def connect(url: str, timeout_s: float) -> websockets.ClientConnection:
    """Connects, retrying while the server is not up yet."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            return await websockets.connect(url, subprotocols=SUBPROTOCOLS, max_size=None)
        except (OSError, websockets.InvalidHandshake):
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.2)


def parse_message_data(frame: bytes) -> tuple[int, int, bytes]:
    """(subscription id, receive timestamp ns, payload) of a Message Data frame."""
    if len(frame) < 13 or frame[0] != OP_MESSAGE_DATA:
        raise ValueError(f"not a Message Data frame: {frame[:13]!r}")
    sub_id, receive_ns = struct.unpack_from("<IQ", frame, 1)
    return sub_id, receive_ns, frame[13:]


async def run(url: str, want: list[str], until, connect_timeout_s: float = 60.0,
              advertise_timeout_s: float = 60.0) -> Session:
    """Connects to `url`, waits until every topic of `want` is advertised,
    subscribes to them, and collects messages until `until()` is true or the
    server closes the connection."""
    s = Session()
    ws = await connect(url, connect_timeout_s)
    if ws.subprotocol not in SUBPROTOCOLS:
        raise AssertionError(f"server selected subprotocol {ws.subprotocol!r}, not one of {SUBPROTOCOLS}")
    s.log.append(f"connected to {url}, subprotocol {ws.subprotocol}")
    advertise_deadline = time.monotonic() + advertise_timeout_s
    next_sub_id = 0
    try:
        while not until():
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=0.5)
            except asyncio.TimeoutError:
                frame = None
            except websockets.ConnectionClosed:
                s.closed_by_server = True
                break
            if isinstance(frame, str):
                msg = json.loads(frame)
                op = msg.get("op")
                if op == "serverInfo":
                    s.server_info = msg
                    s.log.append(f"serverInfo: name {msg.get('name')!r}, capabilities {msg.get('capabilities')}")
                elif op == "advertise":
                    for c in msg["channels"]:
                        ch = Channel(c["id"], c["topic"], c["encoding"], c["schemaName"], c["schema"],
                                     c.get("schemaEncoding"))
                        s.channels[ch.id] = ch
                elif op == "unadvertise":
                    for cid in msg["channelIds"]:
                        s.channels.pop(cid, None)
                elif op == "status":
                    s.log.append(f"status level {msg.get('level')}: {msg.get('message')}")
            elif isinstance(frame, bytes):
                sub_id, receive_ns, payload = parse_message_data(frame)
                if sub_id not in s.subscribed:
                    raise AssertionError(f"message for unknown subscription {sub_id}")
                s.messages.append(Message(s.subscribed[sub_id], receive_ns, payload))
            if s.subscribed_at_ns is None:
                by_topic = {c.topic: c for c in s.channels.values()}
                if all(t in by_topic for t in want):
                    subs = []
                    for t in want:
                        s.subscribed[next_sub_id] = by_topic[t]
                        subs.append({"id": next_sub_id, "channelId": by_topic[t].id})
                        next_sub_id += 1
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                    s.subscribed_at_ns = time.time_ns()
                    s.log.append(f"subscribed to {', '.join(want)}")
                elif time.monotonic() > advertise_deadline:
                    missing = [t for t in want if t not in by_topic]
                    raise AssertionError(f"not advertised within {advertise_timeout_s} s: {missing}")
    finally:
        await ws.close()
    return s
