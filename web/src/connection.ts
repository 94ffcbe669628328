// The WebSocket to one session: subscribes after `hello`, hands typed messages on, matches
// command replies, and reconnects by itself with a growing back-off (0.5 s doubling to 5 s)
// when the socket closes or goes silent. The socket and the clock are injected so that the
// protocol handling is tested without a browser.

import {
  type Ack,
  type Command,
  CommandError,
  type Hello,
  parseServerMessage,
  RequestTracker,
  type ServerMessage,
} from './protocol';

export type ConnectionState = 'connecting' | 'open' | 'reconnecting' | 'stopped';

/// The part of the browser WebSocket this class uses.
export interface SocketLike {
  readonly readyState: number;
  send(data: string): void;
  close(code?: number, reason?: string): void;
  onopen: ((ev: unknown) => void) | null;
  onmessage: ((ev: { data: unknown }) => void) | null;
  onclose: ((ev: { code: number; reason: string }) => void) | null;
  onerror: ((ev: unknown) => void) | null;
}

export interface Clock {
  now(): number;
  setTimeout(fn: () => void, ms: number): unknown;
  clearTimeout(handle: unknown): void;
  setInterval(fn: () => void, ms: number): unknown;
  clearInterval(handle: unknown): void;
}

export const browserClock: Clock = {
  now: () => performance.now(),
  setTimeout: (fn, ms) => setTimeout(fn, ms),
  clearTimeout: (h) => clearTimeout(h as number),
  setInterval: (fn, ms) => setInterval(fn, ms),
  clearInterval: (h) => clearInterval(h as number),
};

export interface ConnectionOptions {
  url: () => string;
  protocols: string[];
  createSocket: (url: string, protocols: string[]) => SocketLike;
  clock?: Clock;
  telemetry_hz?: number;
  timing_hz?: number;
  initial_backoff_ms?: number;
  max_backoff_ms?: number;
  /// An open socket without any message for this long is closed and reconnected.
  silence_ms?: number;
}

export interface ConnectionHandlers {
  state?: (s: ConnectionState, detail: string) => void;
  hello?: (h: Hello) => void;
  message?: (m: ServerMessage) => void;
  /// A frame the client cannot read (the reason names the problem).
  invalid?: (reason: string) => void;
  /// Every close, before the reconnect is scheduled: the app checks whether the session still exists.
  closed?: (code: number, reason: string, attempt: number) => void;
}

const OPEN = 1;

export class Connection {
  state: ConnectionState = 'connecting';
  hello: Hello | null = null;
  /// Reconnects since the page loaded (0 on the first connection).
  reconnects = 0;
  private socket: SocketLike | null = null;
  private tracker: RequestTracker;
  private clock: Clock;
  private backoff_ms: number;
  private attempt = 0;
  private retryTimer: unknown = null;
  private watchdog: unknown = null;
  private lastMessage_ms = 0;
  private stoppedByUser = false;

  constructor(private o: ConnectionOptions, private h: ConnectionHandlers = {}) {
    this.clock = o.clock ?? browserClock;
    this.tracker = new RequestTracker(5000);
    this.backoff_ms = o.initial_backoff_ms ?? 500;
  }

  get connected(): boolean {
    return this.state === 'open';
  }

  start(): void {
    this.stoppedByUser = false;
    this.open();
    if (this.watchdog === null)
      this.watchdog = this.clock.setInterval(() => this.checkSilence(), 1000);
  }

  stop(): void {
    this.stoppedByUser = true;
    if (this.retryTimer !== null) this.clock.clearTimeout(this.retryTimer);
    if (this.watchdog !== null) this.clock.clearInterval(this.watchdog);
    this.retryTimer = this.watchdog = null;
    this.socket?.close(1000, 'client stopped');
    this.setState('stopped', 'stopped by the page');
  }

  /// Sends a command; resolves with its ack, rejects with the server's error (code and message),
  /// when not connected, or when no reply comes within 5 s.
  send(command: Command): Promise<Ack> {
    if (!this.socket || this.socket.readyState !== OPEN || this.state !== 'open')
      return Promise.reject(new CommandError(`${command.op}: not connected`));
    const { message, reply } = this.tracker.track(command, this.clock.now());
    this.socket.send(JSON.stringify(message));
    return reply;
  }

  /// Sends without waiting for the reply (drag moves at display rate); errors still reach `message`.
  sendNoReply(command: Command): boolean {
    if (!this.socket || this.socket.readyState !== OPEN || this.state !== 'open') return false;
    this.socket.send(JSON.stringify(command));
    return true;
  }

  /// Drops the current socket and connects again now (e.g. to a new session URL).
  reconnectNow(): void {
    if (this.retryTimer !== null) this.clock.clearTimeout(this.retryTimer);
    this.retryTimer = null;
    this.backoff_ms = this.o.initial_backoff_ms ?? 500;
    const s = this.socket;
    this.socket = null;
    if (s) {
      s.onclose = null;
      s.close(1000, 'reconnecting');
    }
    this.tracker.failAll('reconnecting');
    this.open();
  }

  private open(): void {
    this.setState(this.reconnects === 0 && !this.hello ? 'connecting' : 'reconnecting', 'connecting');
    let s: SocketLike;
    try {
      s = this.o.createSocket(this.o.url(), this.o.protocols);
    } catch (e) {
      this.scheduleRetry(`cannot open the WebSocket: ${(e as Error).message}`);
      return;
    }
    this.socket = s;
    this.lastMessage_ms = this.clock.now();
    s.onopen = () => {
      this.lastMessage_ms = this.clock.now();
    };
    s.onmessage = (ev) => this.onMessage(ev.data);
    s.onerror = () => {
      /* the close event follows and carries the code */
    };
    s.onclose = (ev) => {
      if (this.socket !== s) return;
      this.socket = null;
      this.tracker.failAll('the connection closed');
      ++this.attempt;
      this.h.closed?.(ev.code, ev.reason, this.attempt);
      if (this.stoppedByUser) return;
      this.scheduleRetry(ev.reason ? `closed (${ev.code}): ${ev.reason}` : `closed (${ev.code})`);
    };
  }

  private scheduleRetry(detail: string): void {
    if (this.stoppedByUser) return;
    this.setState('reconnecting', `${detail}; retrying in ${(this.backoff_ms / 1000).toFixed(1)} s`);
    this.retryTimer = this.clock.setTimeout(() => {
      this.retryTimer = null;
      ++this.reconnects;
      this.open();
    }, this.backoff_ms);
    this.backoff_ms = Math.min(this.backoff_ms * 2, this.o.max_backoff_ms ?? 5000);
  }

  private onMessage(data: unknown): void {
    this.lastMessage_ms = this.clock.now();
    if (typeof data !== 'string') return this.h.invalid?.('a binary frame (the protocol is JSON text)');
    const parsed = parseServerMessage(data);
    if (!parsed.ok) return this.h.invalid?.(parsed.reason);
    const m = parsed.message;
    if (m.op === 'hello') {
      this.hello = m;
      this.attempt = 0;
      this.backoff_ms = this.o.initial_backoff_ms ?? 500;
      this.socket?.send(
        JSON.stringify({ op: 'subscribe', id: 'telemetry', topics: ['telemetry', 'events'], rate_hz: this.o.telemetry_hz ?? 60 }),
      );
      this.socket?.send(JSON.stringify({ op: 'subscribe', id: 'timing', topics: ['timing'], rate_hz: this.o.timing_hz ?? 10 }));
      this.setState('open', `session ${m.session.id} (${m.role})`);
      this.h.hello?.(m);
    }
    this.tracker.handle(m);
    this.h.message?.(m);
  }

  private checkSilence(): void {
    const now = this.clock.now();
    this.tracker.expire(now);
    const limit = this.o.silence_ms ?? 5000;
    if (this.state === 'open' && this.socket && now - this.lastMessage_ms > limit) {
      const s = this.socket;
      this.socket = null;
      s.onclose = null;
      s.close(4000, 'silent');
      this.tracker.failAll('the connection went silent');
      ++this.attempt;
      this.h.closed?.(4000, 'no message for ' + limit + ' ms', this.attempt);
      this.scheduleRetry(`no message for ${(limit / 1000).toFixed(0)} s`);
    }
  }

  private setState(s: ConnectionState, detail: string): void {
    this.state = s;
    this.h.state?.(s, detail);
  }
}
