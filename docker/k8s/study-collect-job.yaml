# The collect step of docker/k8s/study-job.yaml: merges every shard's runs into
# /results/results.csv and the summaries, and writes the report. Apply it after the study Job
# completes (Kubernetes has no dependency between Jobs: `kubectl wait` is the dependency).
apiVersion: batch/v1
kind: Job
metadata:
  name: graspd-study-collect
  labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: study-collect}
spec:
  backoffLimit: 2
  template:
    metadata:
      labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: study-collect}
    spec:
      restartPolicy: Never
      containers:
        - name: collect
          image: graspd:latest
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "-c"]
          args:
            - graspd study collect /results && graspd study report /results
          resources:
            requests: {cpu: "1", memory: 512Mi}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: graspd-study-results
