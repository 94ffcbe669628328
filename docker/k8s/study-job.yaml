# A graspd study as a Kubernetes Indexed Job: one pod per shard (JOB_COMPLETION_INDEX of
# completions), every pod writing one result file per run into the shared volume. A pod that is
# retried or a Job that is re-created skips the runs its shard has done. When the Job completes,
# merge with `graspd study collect /results` (the collect Job below, or any pod on the volume).
#
#   kubectl create configmap graspd-study --from-file=study.yaml=assets/studies/sensor_speed.yaml
#   kubectl apply -f docker/k8s/study-job.yaml
#   kubectl wait --for=condition=complete job/graspd-study --timeout=24h
#   kubectl apply -f docker/k8s/study-collect-job.yaml
#
# Set completions and SHARDS together (they must be equal); parallelism is how many run at once.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: graspd-study-results
  labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: study}
spec:
  accessModes: [ReadWriteMany]   # every shard's pod writes here at once
  resources:
    requests:
      storage: 5Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: graspd-study
  labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: study}
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 2        # a shard that fails is retried alone (resumes where it stopped)
  maxFailedIndexes: 4
  template:
    metadata:
      labels: {app.kubernetes.io/name: graspd, app.kubernetes.io/component: study}
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: graspd:latest
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "-c"]
          args:
            - exec graspd study run /study/study.yaml --out /results --shard "${JOB_COMPLETION_INDEX}/${SHARDS}" --jobs "${JOBS}"
          env:
            - name: SHARDS
              value: "16"
            - name: JOBS
              value: "2"
          resources:
            requests: {cpu: "2", memory: 1Gi}
            limits: {cpu: "2", memory: 2Gi}
          volumeMounts:
            - {name: study, mountPath: /study, readOnly: true}
            - {name: results, mountPath: /results}
      volumes:
        - name: study
          configMap:
            name: graspd-study
        - name: results
          persistentVolumeClaim:
            claimName: graspd-study-results
