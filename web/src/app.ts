// The state the client's modules share: the session, the latest frames, the views, and the
// ways to tell the user something (`message`) and to send a command (`send`, `fire`).

import type { Connection } from './connection';
import type { Hud } from './hud';
import type { MessageKind } from './messagelog';
import type { Panel } from './panel';
import type { Plots } from './plots';
import type { Command, Hello, Telemetry, Timing, Vec3 } from './protocol';
import { LiveWindow, ReplayClock } from './replay';
import type { Rest } from './rest';
import type { SceneView } from './scene';

export class App {
  sessionId: string | null = null;
  hello: Hello | null = null;
  lastTelemetry: Telemetry | null = null;
  lastTiming: Timing | null = null;
  /// The parameter values the server reported last (GET /sessions/{id}).
  serverParams: Record<string, number> = {};
  scenarioNames: string[] = [];
  /// Animation frames drawn since the page loaded.
  frames = 0;
  /// What this page received of the session (the last 60 s), and the replay cursor over it or a file.
  readonly window = new LiveWindow();
  readonly replay = new ReplayClock(this.window);
  /// The hello the view and the plots were built for (the session's, or a replayed file's).
  builtFor: Hello | null = null;
  /// Set once the connection exists (main.ts).
  conn!: Connection;

  constructor(
    readonly rest: Rest,
    readonly query: URLSearchParams,
    readonly view: SceneView,
    readonly plots: Plots,
    readonly panel: Panel,
    readonly hud: Hud,
  ) {}

  message(text: string, kind: MessageKind = 'info'): void {
    this.hud.message(text, kind);
  }

  /// Sends a command; a refusal shows as a message (and rejects).
  send(c: Command): Promise<unknown> {
    return this.conn.send(c).catch((e: Error) => {
      this.message(e.message, 'error');
      throw e;
    });
  }

  /// Sends a command (or builds it first) and forgets the reply; a bad one shows as a message.
  fire(c: Command | (() => Command)): void {
    try {
      this.send(typeof c === 'function' ? c() : c).catch(() => {});
    } catch (e) {
      this.message((e as Error).message, 'error');
    }
  }

  /// The session's object: its name and mass (kg) from the hello.
  get object(): { name: string; mass_kg: number } | null {
    const s = this.hello?.scene;
    const o = s?.objects.find((x) => x.name === s.object);
    return o ? { name: o.name, mass_kg: o.mass_kg } : null;
  }

  /// The object's position now (world, m), from the latest telemetry.
  objectPoint(): Vec3 | null {
    return this.lastTelemetry ? (this.lastTelemetry.object.p.map((x) => x ?? 0) as Vec3) : null;
  }
}
