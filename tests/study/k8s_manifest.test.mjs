// The study's Kubernetes manifests (docker/k8s/study*.yaml), validated offline against the
// Kubernetes schemas by kubernetes-models (no cluster is reachable here), and checked for what
// the study needs: an Indexed Job whose shard comes from JOB_COMPLETION_INDEX, results to a volume.
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';
import { fileURLToPath } from 'node:url';
import { parseAllDocuments } from 'yaml';
import { Job } from 'kubernetes-models/batch/v1/Job';
import { PersistentVolumeClaim } from 'kubernetes-models/v1/PersistentVolumeClaim';

const here = path.dirname(fileURLToPath(import.meta.url));
const k8s = path.resolve(here, '../../docker/k8s');
const models = { Job, PersistentVolumeClaim };

function load(name) {
  const docs = parseAllDocuments(readFileSync(path.join(k8s, name), 'utf8'));
  for (const d of docs) assert.equal(d.errors.length, 0, `${name}: ${d.errors.join('; ')}`);
  return docs.map((d) => d.toJS()).filter((d) => d);
}

function validate(doc) {
  const Model = models[doc.kind];
  assert.ok(Model, `no model for kind ${doc.kind}`);
  new Model(doc).validate();  // throws with the schema path of what is wrong
}

test('every document of the study manifests is valid', () => {
  const docs = [...load('study-job.yaml'), ...load('study-collect-job.yaml')];
  assert.deepEqual(docs.map((d) => d.kind), ['PersistentVolumeClaim', 'Job', 'Job']);
  for (const d of docs) validate(d);
});

test('the study Job is Indexed, one shard per index, results on the claimed volume', () => {
  const [claim, job] = load('study-job.yaml');
  assert.equal(job.spec.completionMode, 'Indexed');
  const c = job.spec.template.spec.containers[0];
  const env = Object.fromEntries(c.env.map((e) => [e.name, e.value]));
  assert.equal(Number(env.SHARDS), job.spec.completions, 'SHARDS must equal completions');
  const command = [...c.command, ...c.args].join(' ');
  assert.match(command, /graspd study run \S+ --out \/results --shard "\$\{JOB_COMPLETION_INDEX\}\/\$\{SHARDS\}"/);
  const results = c.volumeMounts.find((m) => m.mountPath === '/results');
  const volume = job.spec.template.spec.volumes.find((v) => v.name === results.name);
  assert.equal(volume.persistentVolumeClaim.claimName, claim.metadata.name);
  assert.ok(claim.spec.accessModes.includes('ReadWriteMany'), 'every shard writes at once');
  const [collect] = load('study-collect-job.yaml');
  assert.match(collect.spec.template.spec.containers[0].args.join(' '), /graspd study collect \/results/);
});

test('the validation rejects a broken Job (so the test above can fail)', () => {
  const [, job] = load('study-job.yaml');
  const broken = structuredClone(job);
  broken.spec.completions = 'sixteen';
  assert.throws(() => validate(broken));
  const noImage = structuredClone(job);
  delete noImage.spec.template.spec.containers[0].name;
  assert.throws(() => validate(noImage));
});
