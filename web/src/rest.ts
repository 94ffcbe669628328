// The REST client of the page: JSON requests with the page's token, sessions (create, exists),
// the scenario list and the CSV export of a session's 1 kHz recording (api/openapi.yaml).

/// The page's control token: `?token=` of the URL (remembered in localStorage for the next
/// visit), else the one remembered; null: watch only.
export function pageToken(search: string, storage: Pick<Storage, 'getItem' | 'setItem'> | null): string | null {
  const fromUrl = new URLSearchParams(search).get('token');
  if (fromUrl) {
    try {
      storage?.setItem('graspd.token', fromUrl);
    } catch {
      /* storage refused (private mode): the URL still has it */
    }
    return fromUrl;
  }
  return storage?.getItem('graspd.token') ?? null;
}

/// What a new session is made of; the server's defaults for what is left out.
export interface SessionRequest {
  physics?: string;
  scenario?: string;
  object?: string;
  profile?: string;
}

export class Rest {
  constructor(
    readonly token: string | null,
    private readonly base = '/api/v1',
  ) {}

  private headers(json: boolean): Record<string, string> {
    return {
      ...(this.token ? { Authorization: `Bearer ${this.token}` } : {}),
      ...(json ? { 'content-type': 'application/json' } : {}),
    };
  }

  /// A JSON request; a refusal throws an Error naming the request, the status and the server's error.
  async json(method: string, path: string, body?: unknown): Promise<any> {
    const url = this.base + path;
    const res = await fetch(url, {
      method,
      headers: this.headers(body !== undefined),
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    const text = await res.text();
    let json: any = undefined;
    try {
      json = JSON.parse(text);
    } catch {
      /* not JSON */
    }
    if (!res.ok) {
      const e = json?.error;
      throw new Error(e ? `${method} ${url}: ${res.status} ${e.code}: ${e.message}` : `${method} ${url}: HTTP ${res.status}`);
    }
    return json;
  }

  /// POST /sessions: the new session's id.
  async createSession(request: SessionRequest): Promise<string> {
    const body = Object.fromEntries(Object.entries(request).filter(([, v]) => v));
    return (await this.json('POST', '/sessions', body)).id as string;
  }

  /// true: it exists; false: 404; null: the server did not answer.
  async sessionExists(id: string): Promise<boolean | null> {
    try {
      const res = await fetch(`${this.base}/sessions/${id}`, { headers: this.headers(false) });
      if (res.ok) return true;
      return res.status === 404 ? false : null;
    } catch {
      return null;
    }
  }

  session(id: string): Promise<any> {
    return this.json('GET', `/sessions/${id}`);
  }

  async scenarioNames(): Promise<string[]> {
    const s = await this.json('GET', '/scenarios');
    return s.scenarios.map((x: { name: string }) => x.name);
  }

  /// The 1 kHz recording as CSV, over a session-time range (s) or all that is kept.
  async telemetryCsv(id: string, range: { from: number; to: number } | null): Promise<Blob> {
    const q = range ? `&from=${range.from}&to=${range.to}` : '';
    const res = await fetch(`${this.base}/sessions/${id}/telemetry?format=csv${q}`, { headers: this.headers(false) });
    if (!res.ok) throw new Error(`CSV export: HTTP ${res.status}`);
    return res.blob();
  }

  /// The server's MCAP recordings (serve --data-dir), newest first; throws when it keeps none.
  async recordingNames(): Promise<string[]> {
    const list = await this.json('GET', '/recordings');
    const recs = list.recordings as { name: string; age_s: number }[];
    return recs.sort((a, b) => a.age_s - b.age_s).map((r) => r.name);
  }

  /// One recording's bytes (a live one up to its last flushed chunk).
  async recording(name: string): Promise<Uint8Array> {
    const res = await fetch(`${this.base}/recordings/${encodeURIComponent(name)}`, { headers: this.headers(false) });
    if (!res.ok) throw new Error(`GET recording ${name}: HTTP ${res.status}`);
    return new Uint8Array(await res.arrayBuffer());
  }
}
