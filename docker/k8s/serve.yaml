# graspd serve instances behind Kubernetes (docs/deploy.md). Apply in order:
#   kubectl create namespace graspd
#   kubectl apply -n graspd -f docker/k8s/serve.yaml -f docker/k8s/serve-proxy.yaml -f docker/k8s/serve-ingress.yaml
#
# A StatefulSet gives each instance a stable name (graspd-serve-0, graspd-serve-1, ...): the
# instance passes it to `graspd serve --instance`, which prefixes it to every session id it hands
# out (graspd-serve-1-s7). The proxy (serve-proxy.yaml) routes a session's REST and WebSocket
# paths by that prefix to the pod that holds the session, through the headless Service below
# (which lists pods whether ready or not: a full instance still serves its own sessions). New
# sessions go through the ordinary Service, which lists ready pods only: an instance answers
# /api/v1/ready with 503 while a new session would be refused there, so new sessions go where
# there is room.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: graspd-serve
  labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve}
spec:
  serviceName: graspd-serve-pods
  replicas: 2
  podManagementPolicy: Parallel
  selector:
    matchLabels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve}
  template:
    metadata:
      labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve}
    spec:
      terminationGracePeriodSeconds: 10
      containers:
        - name: graspd
          image: graspd:latest  # docker build --target runtime -t graspd:latest -f docker/Dockerfile .
          imagePullPolicy: IfNotPresent
          args:
            - serve
            - --host=0.0.0.0
            - --port=8080
            - --web=/opt/graspd/web/dist
            - --instance=$(POD_NAME)
            - --max-sessions=16
          env:
            - name: POD_NAME
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
            - name: GRASPD_TOKEN
              valueFrom: {secretKeyRef: {name: graspd-token, key: token, optional: true}}
          ports:
            - {name: http, containerPort: 8080, protocol: TCP}
          # The loops try SCHED_FIFO and mlockall (a failure is one warning): grant them.
          securityContext:
            capabilities: {add: [SYS_NICE, IPC_LOCK]}
          # Two loop workers (one per core) at most 75% busy each: request what they use.
          resources:
            requests: {cpu: "2", memory: 512Mi}
            limits: {cpu: "2", memory: 1Gi}
          readinessProbe:
            httpGet: {path: /api/v1/ready, port: http}
            periodSeconds: 2
            failureThreshold: 1
            successThreshold: 1
          livenessProbe:
            httpGet: {path: /api/v1/health, port: http}
            periodSeconds: 10
            failureThreshold: 3
---
# Every instance by name, ready or not: graspd-serve-N.graspd-serve-pods.<namespace>.svc (the proxy's
# route to the instance that holds a session).
apiVersion: v1
kind: Service
metadata:
  name: graspd-serve-pods
  labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve}
spec:
  clusterIP: None
  publishNotReadyAddresses: true
  selector: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve}
  ports:
    - {name: http, port: 8080, targetPort: http, protocol: TCP}
---
# The instances that have room (ready): where new sessions are created.
apiVersion: v1
kind: Service
metadata:
  name: graspd-serve
  labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve}
spec:
  selector: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve}
  ports:
    - {name: http, port: 8080, targetPort: http, protocol: TCP}
