import { describe, expect, it } from 'vitest';
import { type Clock, Connection, type SocketLike } from './connection';

class FakeSocket implements SocketLike {
  readyState = 0;
  sent: any[] = [];
  closed: { code?: number; reason?: string } | null = null;
  onopen: ((ev: unknown) => void) | null = null;
  onmessage: ((ev: { data: unknown }) => void) | null = null;
  onclose: ((ev: { code: number; reason: string }) => void) | null = null;
  onerror: ((ev: unknown) => void) | null = null;
  constructor(readonly url: string, readonly protocols: string[]) {}
  send(data: string) {
    this.sent.push(JSON.parse(data));
  }
  close(code?: number, reason?: string) {
    this.closed = { code, reason };
    this.readyState = 3;
  }
  // server side
  open() {
    this.readyState = 1;
    this.onopen?.({});
  }
  receive(m: unknown) {
    this.onmessage?.({ data: typeof m === 'string' ? m : JSON.stringify(m) });
  }
  drop(code = 1006, reason = '') {
    this.readyState = 3;
    this.onclose?.({ code, reason });
  }
}

class FakeClock implements Clock {
  t = 0;
  timers: { at: number; fn: () => void; every?: number; id: number }[] = [];
  private id = 0;
  now() {
    return this.t;
  }
  setTimeout(fn: () => void, ms: number) {
    this.timers.push({ at: this.t + ms, fn, id: ++this.id });
    return this.id;
  }
  clearTimeout(h: unknown) {
    this.timers = this.timers.filter((x) => x.id !== h);
  }
  setInterval(fn: () => void, ms: number) {
    this.timers.push({ at: this.t + ms, fn, every: ms, id: ++this.id });
    return this.id;
  }
  clearInterval(h: unknown) {
    this.clearTimeout(h);
  }
  advance(ms: number) {
    const end = this.t + ms;
    for (;;) {
      const next = this.timers.filter((x) => x.at <= end).sort((a, b) => a.at - b.at)[0];
      if (!next) break;
      this.t = next.at;
      if (next.every) next.at += next.every;
      else this.timers = this.timers.filter((x) => x !== next);
      next.fn();
    }
    this.t = end;
  }
}

const hello = (id = 's1') => ({
  op: 'hello', protocol: 'graspd.v1', role: 'control', topics: [], max_rate_hz: 120, max_message_bytes: 65536,
  session: { id, scenario: 'lift', object: 'sphere', physics: 'ode', t_s: 0, tick: 0, paused: false, time_scale: 1, clients: 1, age_s: 0, idle_s: 0 },
  scene: { robot: { links: [], joints: [] }, objects: [] }, params: [], history: { columns: [], rows: [], every_ticks: 20, seconds: 10 }, recent_events: [],
});

function setup() {
  const clock = new FakeClock();
  const sockets: FakeSocket[] = [];
  const states: string[] = [];
  const closes: [number, string, number][] = [];
  const invalid: string[] = [];
  const got: any[] = [];
  const conn = new Connection(
    {
      url: () => 'ws://h/api/v1/sessions/s1/ws',
      protocols: ['graspd.v1'],
      createSocket: (u, p) => {
        const s = new FakeSocket(u, p);
        sockets.push(s);
        return s;
      },
      clock,
      telemetry_hz: 60,
      timing_hz: 10,
    },
    {
      state: (s) => states.push(s),
      closed: (c, r, a) => closes.push([c, r, a]),
      invalid: (r) => invalid.push(r),
      message: (m) => got.push(m),
    },
  );
  return { clock, sockets, states, closes, invalid, got, conn };
}

describe('Connection', () => {
  it('subscribes to telemetry, events and timing after hello and is then connected', () => {
    const { sockets, conn, states } = setup();
    conn.start();
    expect(sockets).toHaveLength(1);
    expect(sockets[0].protocols).toEqual(['graspd.v1']);
    sockets[0].open();
    expect(conn.connected).toBe(false);
    sockets[0].receive(hello());
    expect(conn.connected).toBe(true);
    expect(states.at(-1)).toBe('open');
    expect(sockets[0].sent).toEqual([
      { op: 'subscribe', id: 'telemetry', topics: ['telemetry', 'events'], rate_hz: 60 },
      { op: 'subscribe', id: 'timing', topics: ['timing'], rate_hz: 10 },
    ]);
  });

  it('matches command replies by id, and refuses to send while disconnected', async () => {
    const { sockets, conn } = setup();
    await expect(conn.send({ op: 'pause' })).rejects.toThrow('pause: not connected');
    conn.start();
    sockets[0].open();
    sockets[0].receive(hello());
    const p = conn.send({ op: 'pause' });
    const sent = sockets[0].sent.at(-1);
    expect(sent.op).toBe('pause');
    sockets[0].receive({ op: 'ack', command: 'pause', id: sent.id });
    await expect(p).resolves.toMatchObject({ command: 'pause' });
    const q = conn.send({ op: 'time_scale', scale: 7 });
    sockets[0].receive({ op: 'error', id: sockets[0].sent.at(-1).id, error: { code: 'out_of_range', message: 'scale: must be in [0.01, 1]' } });
    await expect(q).rejects.toThrow('time_scale: out_of_range: scale: must be in [0.01, 1]');
  });

  it('reconnects by itself with a growing back-off and fails pending commands on a drop', async () => {
    const { sockets, conn, clock, states, closes } = setup();
    conn.start();
    sockets[0].open();
    sockets[0].receive(hello());
    const p = conn.send({ op: 'resume' });
    sockets[0].drop(1006);
    await expect(p).rejects.toThrow('resume: the connection closed');
    expect(states.at(-1)).toBe('reconnecting');
    expect(closes).toEqual([[1006, '', 1]]);
    clock.advance(499);
    expect(sockets).toHaveLength(1);
    clock.advance(1);
    expect(sockets).toHaveLength(2); // after 0.5 s
    sockets[1].drop(1006);
    clock.advance(999);
    expect(sockets).toHaveLength(2);
    clock.advance(1);
    expect(sockets).toHaveLength(3); // after 1 s
    sockets[2].open();
    sockets[2].receive(hello());
    expect(conn.connected).toBe(true);
    expect(conn.reconnects).toBe(2);
    sockets[2].drop(1011, 'server going away');
    clock.advance(500);
    expect(sockets).toHaveLength(4); // the back-off starts again after a good hello
  });

  it('closes and reconnects a socket that goes silent', () => {
    const { sockets, conn, clock, closes } = setup();
    conn.start();
    sockets[0].open();
    sockets[0].receive(hello());
    clock.advance(4000);
    sockets[0].receive({ op: 'pong' });
    clock.advance(4000);
    expect(sockets[0].closed).toBeNull();
    clock.advance(2000);
    expect(sockets[0].closed?.code).toBe(4000);
    expect(closes.at(-1)?.[0]).toBe(4000);
    clock.advance(600);
    expect(sockets).toHaveLength(2);
  });

  it('reports unreadable frames and still passes the good ones on', () => {
    const { sockets, conn, invalid, got } = setup();
    conn.start();
    sockets[0].open();
    sockets[0].receive('{oops');
    sockets[0].receive({ op: 'warp' });
    sockets[0].receive(hello());
    expect(invalid).toEqual(['not valid JSON', "unknown op 'warp'"]);
    expect(got.map((m) => m.op)).toEqual(['hello']);
  });

  it('stops for good when the page stops it', () => {
    const { sockets, conn, clock, states } = setup();
    conn.start();
    sockets[0].open();
    sockets[0].receive(hello());
    conn.stop();
    expect(states.at(-1)).toBe('stopped');
    sockets[0].drop(1000);
    clock.advance(10000);
    expect(sockets).toHaveLength(1);
  });
});
