// The Kubernetes manifests of `graspd serve` (docker/k8s/serve*.yaml), offline: every object
// validates against the Kubernetes API schemas (npm kubernetes-models), and the pieces fit each
// other (selectors, ports, the probes' paths, the proxy's DNS names and its config files).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, readdirSync } from 'node:fs';
import path from 'node:path';
import YAML from 'yaml';
import { StatefulSet } from 'kubernetes-models/apps/v1/StatefulSet';
import { Deployment } from 'kubernetes-models/apps/v1/Deployment';
import { Service } from 'kubernetes-models/v1/Service';
import { ConfigMap } from 'kubernetes-models/v1/ConfigMap';
import { Ingress } from 'kubernetes-models/networking.k8s.io/v1/Ingress';
import { sourceDir } from './helpers.mjs';

const k8sDir = path.join(sourceDir, 'docker/k8s');
const kinds = { StatefulSet, Deployment, Service, ConfigMap, Ingress };

function load() {
  const objects = [];
  for (const file of readdirSync(k8sDir).filter((f) => /^serve.*\.ya?ml$/.test(f)).sort())
    for (const doc of YAML.parseAllDocuments(readFileSync(path.join(k8sDir, file), 'utf8'))) {
      assert.equal(doc.errors.length, 0, `${file}: ${doc.errors.join('; ')}`);
      const value = doc.toJSON();
      if (value) objects.push({ file, value });
    }
  return objects;
}
const objects = load();
const find = (kind, name) => objects.find((o) => o.value.kind === kind && o.value.metadata.name === name)?.value;
const matches = (selector, labels) => Object.entries(selector).every(([k, v]) => labels?.[k] === v);

test('every object validates against the Kubernetes API schema', () => {
  assert.ok(objects.length >= 7, `${objects.length} objects`);
  for (const { file, value } of objects) {
    const Model = kinds[value.kind];
    assert.ok(Model, `${file}: kind ${value.kind} is not expected here`);
    assert.doesNotThrow(() => new Model(value).validate(), `${file}: ${value.kind} ${value.metadata?.name}`);
  }
});

test('the validation catches a broken object (the test can fail)', () => {
  const broken = structuredClone(find('StatefulSet', 'graspd-serve'));
  broken.spec.template.spec.containers[0].ports[0].containerPort = 'eighty';
  assert.throws(() => new StatefulSet(broken).validate(), /containerPort/);
});

test('the StatefulSet names its instances for the proxy and probes readiness', () => {
  const sts = find('StatefulSet', 'graspd-serve');
  assert.ok(sts);
  const pods = find('Service', sts.spec.serviceName);
  assert.ok(pods, `the governing Service ${sts.spec.serviceName}`);
  assert.equal(pods.spec.clusterIP, 'None', 'headless: a DNS name per pod');
  assert.equal(pods.spec.publishNotReadyAddresses, true, 'a full (not ready) instance still serves its sessions');
  assert.ok(matches(sts.spec.selector.matchLabels, sts.spec.template.metadata.labels));
  const c = sts.spec.template.spec.containers[0];
  assert.ok(c.args.includes('serve'));
  assert.ok(c.args.includes('--instance=$(POD_NAME)'), 'session ids carry the pod name');
  assert.equal(c.env.find((e) => e.name === 'POD_NAME')?.valueFrom?.fieldRef?.fieldPath, 'metadata.name');
  assert.equal(c.readinessProbe.httpGet.path, '/api/v1/ready');
  assert.equal(c.livenessProbe.httpGet.path, '/api/v1/health');
  const port = c.ports.find((p) => p.name === c.readinessProbe.httpGet.port);
  assert.ok(port, 'the probe names a container port');
  assert.ok(c.args.includes(`--port=${port.containerPort}`));
  const ready = find('Service', 'graspd-serve');
  assert.ok(ready && !ready.spec.publishNotReadyAddresses, 'new sessions: ready pods only');
  for (const svc of [pods, ready]) {
    assert.ok(matches(svc.spec.selector, sts.spec.template.metadata.labels), `${svc.metadata.name} selects the pods`);
    assert.equal(svc.spec.ports[0].targetPort, port.name);
  }
});

test('the proxy routes to the names the StatefulSet and Services give', () => {
  const cm = find('ConfigMap', 'graspd-serve-proxy');
  const conf = cm.data['nginx.conf'], routes = cm.data['routes.conf'];
  assert.match(conf, /include \/etc\/nginx\/graspd\/routes\.conf;/);
  assert.match(conf, /graspd-serve-\[0-9\]\+\)\$" "\$pod\.graspd-serve-pods\.graspd\.svc\.cluster\.local:8080"/);
  assert.match(conf, /server graspd-serve\.graspd\.svc\.cluster\.local:8080/);
  assert.match(routes, /location ~ \^\/api\/v1\/sessions\/\(\?<graspd_instance>/);
  assert.match(routes, /proxy_set_header Upgrade \$http_upgrade;/);
  assert.match(routes, /proxy_next_upstream [^;]*http_503[^;]*non_idempotent;/);
  const dep = find('Deployment', 'graspd-serve-proxy');
  const mount = dep.spec.template.spec.containers[0].volumeMounts[0];
  assert.equal(mount.mountPath, '/etc/nginx/graspd');
  assert.equal(dep.spec.template.spec.volumes.find((v) => v.name === mount.name).configMap.name, cm.metadata.name);
  const svc = find('Service', 'graspd-serve-proxy');
  assert.ok(matches(svc.spec.selector, dep.spec.template.metadata.labels));
  const ing = find('Ingress', 'graspd');
  const backend = ing.spec.rules[0].http.paths[0].backend.service;
  assert.equal(backend.name, svc.metadata.name);
  assert.ok(svc.spec.ports.some((p) => p.name === backend.port.name));
});
