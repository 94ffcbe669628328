import { describe, expect, it } from 'vitest';
import {
  recordingColumnOf,
  commands,
  CommandError,
  describeEvent,
  parseServerMessage,
  RequestTracker,
  searchWithSession,
  sessionIdFromSearch,
  subprotocols,
  wsUrl,
} from './protocol';

const pose = { p: [0, 0, 0], q: [1, 0, 0, 0] };
const telemetry = {
  op: 'telemetry', seq: 3, t_s: 1.25, tick: 1250, wall_ns: 1, paused: false, time_scale: 1,
  eps: { grasp: 0.1, contact: 1e-5, contact_true: 1e-5 }, approach_active: false,
  contact_distance_m: [0.01], contact_distance_true_m: [0.01], theta_rad: [0.2],
  palm: pose, object: pose, object_estimate: pose, grasp_target: pose, links: [pose, pose],
  pads: { touching: [0], force_N: [0], provided: false },
  drag: { active: false, target_world_m: [0, 0, 0], force_N: [0, 0, 0] },
  disturbance: { force_N: [0, 0, 0], count: 0 },
};

describe('recordingColumnOf', () => {
  it('finds the recording column of a telemetry member from the scene, and null when none holds it', () => {
    const scene = {
      recording_columns: [
        { name: 't', unit: 's', description: 'time' },
        { name: 'eps_grasp', unit: '1', description: 'e', telemetry: '/eps/grasp' },
        { name: 'l_a', unit: 'm', description: 'l', telemetry: '/contact_distance_m/0' },
      ],
    } as unknown as Parameters<typeof recordingColumnOf>[0];
    expect(recordingColumnOf(scene, '/eps/grasp')).toBe('eps_grasp');
    expect(recordingColumnOf(scene, '/contact_distance_m/0')).toBe('l_a');
    expect(recordingColumnOf(scene, '/eps/contact')).toBeNull();
  });
});

describe('parseServerMessage', () => {
  it('accepts a telemetry frame and types it', () => {
    const r = parseServerMessage(JSON.stringify(telemetry));
    expect(r.ok).toBe(true);
    if (r.ok && r.message.op === 'telemetry') expect(r.message.t_s).toBe(1.25);
  });
  it('refuses what is not JSON, not an object, or of an unknown op, naming why', () => {
    expect(parseServerMessage('{nope')).toEqual({ ok: false, reason: 'not valid JSON' });
    expect(parseServerMessage('[1,2]')).toEqual({ ok: false, reason: 'not a JSON object' });
    expect(parseServerMessage('{"op":"frobnicate"}')).toEqual({ ok: false, reason: "unknown op 'frobnicate'" });
    expect(parseServerMessage('{"x":1}')).toEqual({ ok: false, reason: 'no op' });
  });
  it('refuses a telemetry frame without a field the client reads or with a broken pose', () => {
    const { eps, ...noEps } = telemetry;
    void eps;
    expect(parseServerMessage(JSON.stringify(noEps))).toEqual({ ok: false, reason: "telemetry: missing field 'eps'" });
    const bad = { ...telemetry, object: { p: [0, 0], q: [1, 0, 0, 0] } };
    expect(parseServerMessage(JSON.stringify(bad))).toEqual({ ok: false, reason: 'telemetry: a pose is malformed' });
    const badLinks = { ...telemetry, links: [pose, { p: [0, 0, 0] }] };
    expect(parseServerMessage(JSON.stringify(badLinks))).toEqual({ ok: false, reason: 'telemetry: links malformed' });
  });
  it('reads errors and refuses malformed ones', () => {
    const r = parseServerMessage('{"op":"error","id":4,"error":{"code":"out_of_range","message":"scale: in [0.01, 1]"}}');
    expect(r.ok && r.message.op === 'error' && r.message.error.code).toBe('out_of_range');
    expect(parseServerMessage('{"op":"error","error":"boom"}').ok).toBe(false);
  });
});

describe('commands', () => {
  it('builds the documented JSON', () => {
    expect(commands.step(5)).toEqual({ op: 'step', n: 5 });
    expect(commands.reset()).toEqual({ op: 'reset' });
    expect(commands.reset('lift')).toEqual({ op: 'reset', scenario: 'lift' });
    expect(commands.dragStart([0.4, 0, 0.75], [0.45, 0, 0.8], 'sphere')).toEqual({
      op: 'drag_start', point_world_m: [0.4, 0, 0.75], target_world_m: [0.45, 0, 0.8], object: 'sphere',
    });
    expect(commands.impulse([0, 0.4, 0], [0.45, 0, 0.73])).toEqual({
      op: 'disturb', kind: 'impulse', vector: [0, 0.4, 0], point_world_m: [0.45, 0, 0.73],
    });
    expect(commands.force([1, 0, 0], [0, 0, 1], 0.5).duration_s).toBe(0.5);
    expect(commands.moveObject([0.5, 0.03, 0.73])).toEqual({ op: 'move_object', position_m: [0.5, 0.03, 0.73] });
    expect(commands.timeScale(0.25)).toEqual({ op: 'time_scale', scale: 0.25 });
  });
  it('refuses values the server would refuse, naming the field', () => {
    expect(() => commands.step(0)).toThrow(CommandError);
    expect(() => commands.step(1.5)).toThrow(/n: an integer/);
    expect(() => commands.timeScale(2)).toThrow(/scale/);
    expect(() => commands.timeScale(NaN)).toThrow(/scale/);
    expect(() => commands.impulse([6, 0, 0], [0, 0, 0])).toThrow(/vector.*at most 5/);
    expect(() => commands.force([60, 0, 0], [0, 0, 0], 1)).toThrow(/at most 50/);
    expect(() => commands.force([1, 0, 0], [0, 0, 0], 0)).toThrow(/duration_s/);
    expect(() => commands.dragMove([0, 0, 6])).toThrow(/target_world_m/);
    expect(() => commands.dragMove([0, NaN, 0])).toThrow(/finite/);
  });
  it('checks set_params against the specs and splits more than 16 keys', () => {
    const specs = Array.from({ length: 20 }, (_, i) => ({ key: `k.${i}`, unit: '1', min: 0, max: 10, help: '' }));
    const values = Object.fromEntries(specs.map((s, i) => [s.key, i % 10]));
    const out = commands.setParams(values, specs);
    expect(out).toHaveLength(2);
    expect(Object.keys(out[0].params as object)).toHaveLength(16);
    expect(Object.keys(out[1].params as object)).toHaveLength(4);
    expect(() => commands.setParams({ 'k.1': 11 }, specs)).toThrow(/at most 10/);
    expect(() => commands.setParams({ nope: 1 }, specs)).toThrow(/unknown parameter/);
    expect(() => commands.setParams({}, specs)).toThrow(/nothing/);
    const open = [{ key: 'u', unit: 's', min: 0, max: null, help: '' }];
    expect(commands.setParams({ u: 1e9 }, open)[0].params).toEqual({ u: 1e9 });
  });
});

describe('session ids and URLs', () => {
  it('reads the session id from the query, refusing malformed ones', () => {
    expect(sessionIdFromSearch('?session=s12')).toBe('s12');
    expect(sessionIdFromSearch('?x=1&session=s3&y=2')).toBe('s3');
    expect(sessionIdFromSearch('')).toBeNull();
    expect(sessionIdFromSearch('?session=../../etc')).toBeNull();
    expect(sessionIdFromSearch('?session=s')).toBeNull();
  });
  it('sets the session in the query and keeps the rest', () => {
    expect(searchWithSession('?physics=none', 's4')).toBe('?physics=none&session=s4');
    expect(searchWithSession('?session=s1', 's2')).toBe('?session=s2');
  });
  it('maps http to ws and https to wss', () => {
    expect(wsUrl('http://127.0.0.1:8080', 's1')).toBe('ws://127.0.0.1:8080/api/v1/sessions/s1/ws');
    expect(wsUrl('https://example.org', 's2')).toBe('wss://example.org/api/v1/sessions/s2/ws');
  });
  it('offers the token as a subprotocol', () => {
    expect(subprotocols(null)).toEqual(['graspd.v1']);
    expect(subprotocols('abc')).toEqual(['graspd.v1', 'graspd.token.abc']);
  });
});

describe('RequestTracker', () => {
  it('resolves on the ack and rejects on the error of the same id', async () => {
    const tr = new RequestTracker(1000);
    const a = tr.track({ op: 'pause' }, 0);
    const b = tr.track({ op: 'time_scale', scale: 3 }, 0);
    expect(a.message.id).not.toBe(b.message.id);
    expect(tr.handle({ op: 'ack', command: 'pause', id: a.message.id as number })).toBe(true);
    expect(tr.handle({ op: 'error', id: b.message.id as number, error: { code: 'out_of_range', message: 'scale' } })).toBe(true);
    await expect(a.reply).resolves.toMatchObject({ op: 'ack', command: 'pause' });
    await expect(b.reply).rejects.toThrow('time_scale: out_of_range: scale');
    expect(tr.size).toBe(0);
    expect(tr.handle({ op: 'ack', command: 'x', id: 999 })).toBe(false);
  });
  it('rejects overdue and dropped commands', async () => {
    const tr = new RequestTracker(1000);
    const a = tr.track({ op: 'pause' }, 0);
    const b = tr.track({ op: 'resume' }, 900);
    expect(tr.expire(1500)).toBe(1);
    await expect(a.reply).rejects.toThrow(/no reply within 1000 ms/);
    tr.failAll('the connection closed');
    await expect(b.reply).rejects.toThrow('resume: the connection closed');
  });
});

describe('describeEvent', () => {
  it('says what happened with magnitudes', () => {
    expect(describeEvent({ seq: 1, t_s: 1, type: 'impulse', values: [0, 0.3, 0.4, 0.4, 0, 0.7] })).toBe('impulse 0.50 N s at (0.400, 0.000, 0.700) m');
    expect(describeEvent({ seq: 1, t_s: 1, type: 'touch', values: [1, 0, 0, 0, 0, 0] }, [
      { name: 'a', link: 'l', position_link_m: [0, 0, 0], normal_link: [0, 0, 1], radius_m: 0.01, finger: 0 },
      { name: 'b', link: 'l', position_link_m: [0, 0, 0], normal_link: [0, 0, 1], radius_m: 0.01, finger: 0 },
    ])).toBe('touch b');
    expect(describeEvent({ seq: 1, t_s: 1, type: 'approach_merged', values: [0, 0, 0, 0, 0, 0] })).toBe('approach merged');
  });
});
