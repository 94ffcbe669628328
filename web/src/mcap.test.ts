// The MCAP replay source on files written with @mcap/core's own writer in graspd's layout
// (docs/recordings.md): the scene, 1 kHz state rows and events; chunks plain and zstd-compressed
// (the zstd command; graspd's server writes zstd), a whole file and one cut short.
import { spawnSync } from 'node:child_process';
import { McapWriter, TempBuffer } from '@mcap/core';
import { describe, expect, it } from 'vitest';
import { recordingFromMcap, rowTime } from './mcap';

const scene = {
  frame: 'world',
  robot: { name: 'r', links: [{ name: 'base', parent_joint: -1, visuals: [] }, { name: 'palm', parent_joint: 0, visuals: [] }], joints: [], palm_link: 'palm' },
  objects: [{ name: 'sphere', shape: { type: 'sphere', radius_m: 0.03 }, mass_kg: 0.1, color: '#f00', in_session: true }],
  object: 'sphere',
  table: { height_m: 0.7, half_extents_m: [0.3, 0.3, 0.02], centre_xy_m: [0.4, 0] },
  camera: { world_T_camera: { p: [1, 0, 1], q: [1, 0, 0, 0] }, fov_deg: 45 },
  pads: [{ name: 'thumb', link: 'palm', position_link_m: [0, 0, 0], normal_link: [0, 0, 1], radius_m: 0.01, finger: 0 }],
  finger_joints: ['j1'],
  fingers: ['thumb'],
  evaluation_names: ['eps_velocity_1'],
};
const zstdCommand = spawnSync('zstd', ['--version']).status === 0;

/// A 1 s recording at 1 kHz: the object moves along x at 0.1 m/s, the pad touches at 0.5 s.
async function recording(compress: boolean): Promise<Uint8Array> {
  const buffer = new TempBuffer();
  const writer = new McapWriter({
    writable: buffer,
    chunkSize: 16 * 1024,
    compressChunk: compress
      ? (data) => ({ compression: 'zstd', compressedData: new Uint8Array(spawnSync('zstd', ['-q', '-c', '-3'], { input: data }).stdout) })
      : undefined,
  });
  await writer.start({ profile: 'graspd', library: 'test' });
  const json = new TextEncoder();
  const schema = await writer.registerSchema({ name: 'graspd.State', encoding: 'jsonschema', data: json.encode('{}') });
  const channel = async (topic: string) => writer.registerChannel({ topic, schemaId: schema, messageEncoding: 'json', metadata: new Map() });
  const [sceneCh, stateCh, eventCh] = [await channel('/graspd/scene'), await channel('/graspd/state'), await channel('/graspd/events')];
  const write = (channelId: number, seq: number, t_s: number, msg: unknown) =>
    writer.addMessage({ channelId, sequence: seq, logTime: BigInt(Math.round(t_s * 1e9)), publishTime: BigInt(Math.round(t_s * 1e9)), data: json.encode(JSON.stringify(msg)) });
  await writer.addMetadata({ name: 'graspd', metadata: new Map([['physics', 'none'], ['scenario', 'hold']]) });
  await write(sceneCh, 0, 0, { scene, scenario: 'hold', object: 'sphere' });
  for (let i = 0; i <= 1000; ++i) {
    const t = i / 1000;
    await write(stateCh, i, t, { t, eps_grasp: 0.5, eps_contact: 1e-6 * t, eps_velocity_1: 2, l_thumb: 0.01 - 0.01 * t, q_j1: 0.3 * t, obj_x: 0.1 * t, obj_y: 0.2, obj_z: 0.8, f_thumb: t >= 0.5 ? 1.5 : 0, approach: 0 });
    if (i === 500) await write(eventCh, 0, t, { seq: 4, t_s: t, type: 'touch', values: [0, 0, 0, 0, 0, 0] });
  }
  await writer.end();
  return buffer.get();
}

describe('recordingFromMcap', () => {
  for (const compress of [false, true])
    it.skipIf(compress && !zstdCommand)(`reads the scene, the state as frames and the events (${compress ? 'zstd' : 'plain'} chunks)`, async () => {
      const r = await recordingFromMcap(await recording(compress), 'test.mcap');
      expect(r.rows).toBe(1001);
      expect(r.hello.scene.object).toBe('sphere');
      expect(r.hello.session.physics).toBe('none');
      expect(r.hello.session.scenario).toBe('hold');
      // One frame per 5 ms: 201 frames from 0 to 1 s.
      expect(r.telemetry).toHaveLength(201);
      expect(r.telemetry[0].t_s).toBe(0);
      expect(r.telemetry.at(-1)!.t_s).toBe(1);
      for (const f of r.telemetry) {
        expect(f.object.p[0]).toBeCloseTo(0.1 * f.t_s, 12);
        expect(f.object.p[1]).toBe(0.2);
        expect(f.theta_rad[0]).toBeCloseTo(0.3 * f.t_s, 12);
        expect(f.contact_distance_m[0]).toBeCloseTo(0.01 - 0.01 * f.t_s, 12);
        expect(f.eps.eps_velocity_1).toBe(2);
        expect(f.pads.touching[0]).toBe(f.t_s >= 0.5 ? 1 : 0);
      }
      expect(r.events.map((e) => [e.type, e.t_s])).toEqual([['touch', 0.5]]);
    });

  it('reads a file cut short up to its last whole chunk', async () => {
    const bytes = await recording(false);
    const r = await recordingFromMcap(bytes.subarray(0, Math.floor(bytes.byteLength / 2)), 'cut.mcap');
    expect(r.telemetry.length).toBeGreaterThan(20);
    expect(r.telemetry.length).toBeLessThan(201);
    const last = r.telemetry.at(-1)!;
    expect(last.object.p[0]).toBeCloseTo(0.1 * last.t_s, 12);
  });

  it('refuses a file that is not a graspd recording', async () => {
    await expect(recordingFromMcap(new Uint8Array([1, 2, 3]), 'x.mcap')).rejects.toThrow();
  });
});

describe('rowTime', () => {
  const enc = (s: string) => new TextEncoder().encode(s);
  it("reads a state row's time from its first column without parsing the row", () => {
    expect(rowTime(enc('{"t":1.234,"eps_grasp":0.5}'))).toBe(1.234);
    expect(rowTime(enc('{"t":-2e-3}'))).toBe(-0.002);
    expect(rowTime(enc('{"eps_grasp":0.5,"t":1}'))).toBeNaN();
  });
});
