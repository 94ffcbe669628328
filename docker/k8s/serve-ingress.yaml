# The way in from outside the cluster: every path to the session-routing proxy
# (serve-proxy.yaml), which sends a session's REST and WebSocket paths to the instance that
# holds it. The annotations are ingress-nginx's: WebSocket connections live up to an hour.
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: graspd
  labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: serve-proxy}
  annotations:
    nginx.ingress.kubernetes.io/proxy-read-timeout: "3600"
    nginx.ingress.kubernetes.io/proxy-send-timeout: "3600"
spec:
  ingressClassName: nginx
  rules:
    - host: graspd.example.org
      http:
        paths:
          - path: /
            pathType: Prefix
            backend:
              service:
                name: graspd-serve-proxy
                port: {name: http}
