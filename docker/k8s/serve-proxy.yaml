# The session-routing proxy in front of the graspd serve instances (serve.yaml): nginx with the
# routes below. routes.conf is the part that decides where a request goes; the test
# tests/server/proxy.test.mjs runs a real nginx with this very routes.conf in front of two
# local `graspd serve --instance` processes (only nginx.conf's two maps differ: loopback ports
# there, the instances' DNS names here).
apiVersion: v1
kind: ConfigMap
metadata:
  name: graspd-serve-proxy
  labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve-proxy}
data:
  nginx.conf: |
    worker_processes 1;
    error_log /dev/stderr warn;
    pid /tmp/nginx.pid;
    events { worker_connections 4096; }
    http {
      access_log off;
      client_body_temp_path /tmp/client_body;
      proxy_temp_path /tmp/proxy;
      fastcgi_temp_path /tmp/fastcgi;
      uwsgi_temp_path /tmp/uwsgi;
      scgi_temp_path /tmp/scgi;
      # The cluster's DNS: the instance names below are looked up per request (pods come and go).
      resolver kube-dns.kube-system.svc.cluster.local valid=5s ipv6=off;
      # The instance named in a session id -> the pod that holds the session (ready or not).
      map $graspd_instance $graspd_backend {
        default "";
        "~^(?<pod>graspd-serve-[0-9]+)$" "$pod.graspd-serve-pods.graspd.svc.cluster.local:8080";
      }
      # New sessions: the instances with room (the Service lists ready pods only).
      upstream graspd_new_sessions {
        server graspd-serve.graspd.svc.cluster.local:8080 max_fails=0;
      }
      map $http_upgrade $graspd_connection { default upgrade; "" ""; }
      server {
        listen 8080;
        include /etc/nginx/graspd/routes.conf;
      }
    }
  routes.conf: |
    # A session's REST and WebSocket paths go to the instance that holds it: its name is the
    # session id's prefix (graspd serve --instance NAME hands out NAME-s<number>).
    location ~ ^/api/v1/sessions/(?<graspd_instance>[A-Za-z0-9-]+)-s[0-9]+(/.*)?$ {
      if ($graspd_backend = "") {
        add_header Content-Type application/json always;
        return 404 '{"error":{"code":"unknown_instance","message":"no graspd instance holds this session"}}';
      }
      proxy_pass http://$graspd_backend;
      proxy_http_version 1.1;
      proxy_set_header Upgrade $http_upgrade;
      proxy_set_header Connection $graspd_connection;
      proxy_set_header Host $host;
      proxy_set_header X-Forwarded-For $proxy_add_x_forwarded_for;
      proxy_buffering off;
      proxy_read_timeout 3600s;
      proxy_send_timeout 3600s;
    }
    # A new session: to an instance with room. A full one answers 503 (nothing created), so the
    # POST may go on to the next instance.
    location = /api/v1/sessions {
      proxy_pass http://graspd_new_sessions;
      proxy_next_upstream error timeout http_502 http_503 non_idempotent;
      proxy_http_version 1.1;
      proxy_set_header Connection "";
      proxy_set_header Host $host;
      proxy_set_header X-Forwarded-For $proxy_add_x_forwarded_for;
    }
    # Everything else (health, scenarios, params, meshes, the web client) is the same everywhere.
    location / {
      proxy_pass http://graspd_new_sessions;
      proxy_next_upstream error timeout http_502 http_503;
      proxy_http_version 1.1;
      proxy_set_header Connection "";
      proxy_set_header Host $host;
      proxy_set_header X-Forwarded-For $proxy_add_x_forwarded_for;
    }
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: graspd-serve-proxy
  labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve-proxy}
spec:
  replicas: 2
  selector:
    matchLabels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve-proxy}
  template:
    metadata:
      labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve-proxy}
    spec:
      containers:
        - name: nginx
          image: nginx:1.22
          args: ["nginx", "-c", "/etc/nginx/graspd/nginx.conf", "-g", "daemon off;"]
          ports:
            - {name: http, containerPort: 8080, protocol: TCP}
          volumeMounts:
            - {name: config, mountPath: /etc/nginx/graspd, readOnly: true}
          readinessProbe:
            tcpSocket: {port: http}
            periodSeconds: 5
          resources:
            requests: {cpu: 100m, memory: 64Mi}
            limits: {memory: 256Mi}
      volumes:
        - name: config
          configMap: {name: graspd-serve-proxy}
---
apiVersion: v1
kind: Service
metadata:
  name: graspd-serve-proxy
  labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve-proxy}
spec:
  selector: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve-proxy}
  ports:
    - {name: http, port: 80, targetPort: http, protocol: TCP}
