// `graspd run --mcap` read by the reference reader (@mcap/core): a 10 s lift has every channel,
// all 10,000 states, every record kind and a consistent index; a file cut at random bytes still
// yields every chunk before the cut; `graspd export --csv` writes every state.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { graspd, indexedReader, readBytes, streamRecords } from './mcap_helpers.mjs';

const dir = mkdtempSync(path.join(os.tmpdir(), 'graspd-mcap-'));
const file = path.join(dir, 'lift.mcap');
const topics = ['/graspd/state', '/graspd/events', '/graspd/params', '/graspd/scene', '/graspd/safety'];
let bytes;

test.before(() => {
  graspd(['run', '--scenario', 'lift', '--physics', 'ode', '--duration', '10', '--mcap', file]);
  bytes = readBytes(file);
});
test.after(() => rmSync(dir, { recursive: true, force: true }));

test('a 10 s lift opens with @mcap/core with every channel and all 10,000 states', async () => {
  const reader = await indexedReader(bytes);
  assert.equal(reader.header.profile, 'graspd');
  const byTopic = new Map([...reader.channelsById.values()].map((c) => [c.topic, c]));
  for (const t of topics) {
    const ch = byTopic.get(t);
    assert.ok(ch, `channel ${t}`);
    assert.equal(ch.messageEncoding, 'json');
    const schema = reader.schemasById.get(ch.schemaId);
    assert.equal(schema.encoding, 'jsonschema');
    assert.equal(JSON.parse(new TextDecoder().decode(schema.data)).type, 'object');
  }
  const state = byTopic.get('/graspd/state');
  const props = Object.keys(JSON.parse(new TextDecoder().decode(reader.schemasById.get(state.schemaId).data)).properties);
  assert.ok(props.includes('t') && props.includes('eps_contact'), 'the state schema has the recording columns');

  // The statistics and the index agree with the messages read.
  assert.equal(reader.statistics.channelMessageCounts.get(state.id), 10000n);
  assert.equal(BigInt(reader.chunkIndexes.length), BigInt(reader.statistics.chunkCount));
  assert.ok(reader.chunkIndexes.length >= 5, `${reader.chunkIndexes.length} chunks`);
  let n = 0, last = -1n;
  for await (const m of reader.readMessages({ topics: ['/graspd/state'] })) {
    assert.ok(m.logTime > last, 'state log times increase');
    last = m.logTime;
    if (n % 1000 === 0) {
      const s = JSON.parse(new TextDecoder().decode(m.data));
      assert.deepEqual(Object.keys(s), props, 'a state has the schema\'s fields in order');
      assert.ok(Math.abs(s.t - Number(m.logTime) * 1e-9) < 1e-6);
    }
    n++;
  }
  assert.equal(n, 10000);
  let all = 0;
  const perTopic = new Map();
  for await (const m of reader.readMessages()) {
    all++;
    const t = reader.channelsById.get(m.channelId).topic;
    perTopic.set(t, (perTopic.get(t) ?? 0) + 1);
  }
  assert.equal(BigInt(all), reader.statistics.messageCount);
  for (const t of topics) assert.ok(perTopic.get(t) >= 1, `messages on ${t}`);
  const events = [];
  for await (const m of reader.readMessages({ topics: ['/graspd/events'] })) events.push(JSON.parse(new TextDecoder().decode(m.data)));
  assert.ok(events.some((e) => e.type === 'touch'), 'the lift touches the object');
  const scene = [];
  for await (const m of reader.readMessages({ topics: ['/graspd/scene'] })) scene.push(JSON.parse(new TextDecoder().decode(m.data)));
  assert.equal(scene.length, 1);
  assert.equal(scene[0].scenario, 'lift');
  assert.ok(Array.isArray(scene[0].scene.links) || typeof scene[0].scene === 'object');

  // Attachments (the URDF) and metadata, through their indexes.
  assert.ok(reader.attachmentIndexes.some((a) => a.name.endsWith('.urdf')), 'the URDF is attached');
  const atts = [];
  for await (const a of reader.readAttachments()) atts.push(a);
  assert.equal(atts.length, reader.attachmentIndexes.length);
  assert.ok(new TextDecoder().decode(atts.find((a) => a.name.endsWith('.urdf')).data).includes('<robot'));
  const meta = [];
  for await (const m of reader.readMetadata({ name: 'graspd' })) meta.push(m);
  assert.equal(meta.length, 1);
  assert.equal(meta[0].metadata.get('scenario'), 'lift');
});

test('the file holds every record kind of the specification', async () => {
  const kinds = new Set((await streamRecords(bytes)).map((r) => r.type));
  for (const k of ['Header', 'Schema', 'Channel', 'Message', 'Chunk', 'MessageIndex', 'ChunkIndex', 'Attachment',
    'AttachmentIndex', 'Metadata', 'MetadataIndex', 'Statistics', 'SummaryOffset', 'DataEnd', 'Footer'])
    assert.ok(kinds.has(k), `record ${k}`);
});

test('a file cut at random bytes still yields every chunk before the cut', async () => {
  const reader = await indexedReader(bytes);
  // Messages per chunk, in file order, from the whole file's stream.
  const perChunk = [];
  for (const r of await streamRecords(bytes)) {
    if (r.type === 'Chunk') perChunk.push(0);
    else if (r.type === 'Message') perChunk[perChunk.length - 1]++;
  }
  const chunks = [...reader.chunkIndexes].sort((a, b) => (a.chunkStartOffset < b.chunkStartOffset ? -1 : 1));
  assert.equal(perChunk.length, chunks.length);
  let seed = 17;
  const random = () => ((seed = (seed * 1103515245 + 12345) % 2147483648) / 2147483648);
  for (let trial = 0; trial < 25; trial++) {
    const cut = Math.floor(random() * bytes.byteLength);
    let expected = 0;
    chunks.forEach((c, i) => { if (c.chunkStartOffset + c.chunkLength <= BigInt(cut)) expected += perChunk[i]; });
    const records = await streamRecords(bytes.subarray(0, cut));
    const got = records.filter((r) => r.type === 'Message').length;
    assert.equal(got, expected, `cut at byte ${cut} of ${bytes.byteLength}`);
    if (cut > 200) assert.ok(records.some((r) => r.type === 'Channel' && r.topic === '/graspd/state'));
  }
});

test('graspd export writes every state as CSV for pandas', () => {
  const csv = path.join(dir, 'lift.csv');
  graspd(['export', file, '--csv', csv]);
  const lines = readFileSync(csv, 'utf8').trimEnd().split('\n');
  assert.equal(lines.length, 10001);
  assert.ok(lines[0].startsWith('t,eps_grasp,eps_contact'));
  const cols = lines[0].split(',').length;
  assert.equal(lines[5000].split(',').length, cols);
  const bad = require_fail(() => graspd(['export', path.join(dir, 'missing.mcap'), '--csv', csv]));
  assert.match(bad, /missing\.mcap/);
});

function require_fail(f) {
  try { f(); } catch (e) { return e.message; }
  throw new Error('expected a failure');
}
