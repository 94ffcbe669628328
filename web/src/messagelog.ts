// The page's messages, grouped: a message whose text (less its session-time prefix) repeats one
// already listed counts up that entry ("limit hit ×8") instead of adding a line, and each entry
// has a kind the user can filter by. Pure logic (no DOM): the list view is in hud.ts.

export const messageKinds = ['info', 'event', 'contact', 'error'] as const;
/// info: the page's own notes; event: what happened in the session; contact: touches, releases
/// and drags (many per second while grasping); error: refusals and lost connections.
export type MessageKind = (typeof messageKinds)[number];

export interface Message {
  /// Wall time (ms since the epoch) of the newest occurrence.
  t: number;
  kind: MessageKind;
  /// The newest occurrence's text, e.g. "1.17 s: limit hit".
  text: string;
}

export interface MessageGroup extends Message {
  /// The text less the session-time prefix: what repeats.
  key: string;
  count: number;
  /// Session time (s) of the first and of the newest occurrence, when the text has one.
  first_s: number | null;
  last_s: number | null;
  /// Increases with every change (the view redraws an entry whose revision changed).
  revision: number;
}

const timePrefix = /^(-?[0-9]+(?:\.[0-9]+)?) s: /;

/// "1.17 s: limit hit" -> { key: "limit hit", t_s: 1.17 }.
export function splitTime(text: string): { key: string; t_s: number | null } {
  const m = timePrefix.exec(text);
  return m ? { key: text.slice(m[0].length), t_s: Number(m[1]) } : { key: text, t_s: null };
}

export class MessageLog {
  /// Every message, newest last (at most `keep`): what automation reads.
  readonly all: Message[] = [];
  /// The groups, newest first (at most `maxGroups`).
  groups: MessageGroup[] = [];
  readonly shown = new Set<MessageKind>(['info', 'event', 'error']);
  private revision = 0;

  constructor(
    private readonly maxGroups = 100,
    private readonly keep = 500,
  ) {}

  /// Adds a message: a new group, or one more of a group with the same kind and text.
  add(text: string, kind: MessageKind, now_ms: number): MessageGroup {
    this.all.push({ t: now_ms, kind, text });
    if (this.all.length > this.keep) this.all.shift();
    const { key, t_s } = splitTime(text);
    const i = this.groups.findIndex((g) => g.kind === kind && g.key === key);
    let g: MessageGroup;
    if (i >= 0) {
      g = this.groups[i];
      this.groups.splice(i, 1);
      g.count += 1;
      g.t = now_ms;
      g.text = text;
      g.last_s = t_s;
      if (g.first_s === null) g.first_s = t_s;
    } else {
      g = { t: now_ms, kind, text, key, count: 1, first_s: t_s, last_s: t_s, revision: 0 };
    }
    g.revision = ++this.revision;
    this.groups.unshift(g);
    if (this.groups.length > this.maxGroups) this.groups.length = this.maxGroups;
    return g;
  }

  /// The groups of the kinds shown, newest first.
  visible(): MessageGroup[] {
    return this.groups.filter((g) => this.shown.has(g.kind));
  }

  setShown(kind: MessageKind, on: boolean): void {
    if (on) this.shown.add(kind);
    else this.shown.delete(kind);
  }

  /// Messages of each kind so far (the filter buttons show them).
  counts(): Record<MessageKind, number> {
    const c = Object.fromEntries(messageKinds.map((k) => [k, 0])) as Record<MessageKind, number>;
    for (const g of this.groups) c[g.kind] += g.count;
    return c;
  }

  clear(): void {
    this.groups = [];
  }
}

/// The text an entry shows: "limit hit ×8 (0.52–1.17 s)".
export function groupLabel(g: MessageGroup): string {
  if (g.count === 1) return g.text;
  const when =
    g.first_s !== null && g.last_s !== null && g.first_s !== g.last_s
      ? ` (${g.first_s.toFixed(2)}–${g.last_s.toFixed(2)} s)`
      : g.last_s !== null
        ? ` (${g.last_s.toFixed(2)} s)`
        : '';
  return `${g.key} ×${g.count}${when}`;
}
