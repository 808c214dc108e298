# The 1 000 random cells as a Kubernetes Indexed Job: 10 pods, pod I runs the variants with
# index mod 10 = I (kairos reads JOB_COMPLETION_INDEX; --shard-count must equal
# .spec.completions) into /results/cells-1000/shard-I on a shared volume. When the Job is
# complete, the second Job merges the shards.
#
#   kubectl create configmap kairos-sweeps --from-file=scenarios/sweeps/cells-1000.toml
#   kubectl apply -f docs/cluster/k8s-cells-1000.yaml
#   kubectl wait --for=condition=complete job/kairos-cells-1000 --timeout=1h
#   kubectl apply -f docs/cluster/k8s-cells-1000.yaml -l step=merge   # or create it now:
#                                                 # the merge refuses missing shards anyway
#
# The image is yours: any image with the release `kairos` binary on its PATH.
apiVersion: batch/v1
kind: Job
metadata:
  name: kairos-cells-1000
  labels: { app: kairos, step: sweep }
spec:
  completionMode: Indexed
  completions: 10
  parallelism: 10
  backoffLimitPerIndex: 3        # a failed pod is retried; --resume keeps its rows
  maxFailedIndexes: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: registry.example.invalid/kairos:latest
          command: ["kairos", "sweep", "/sweeps/cells-1000.toml",
                    "--out", "/results/cells-1000",
                    "--shard-count", "10", "--threads", "2", "--resume"]
          resources:
            requests: { cpu: "2", memory: 512Mi }
            limits: { cpu: "2", memory: 1Gi }
          volumeMounts:
            - { name: sweeps, mountPath: /sweeps, readOnly: true }
            - { name: results, mountPath: /results }
      volumes:
        - name: sweeps
          configMap: { name: kairos-sweeps }
        - name: results
          persistentVolumeClaim: { claimName: kairos-results }   # ReadWriteMany
---
apiVersion: batch/v1
kind: Job
metadata:
  name: kairos-cells-1000-merge
  labels: { app: kairos, step: merge }
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example.invalid/kairos:latest
          command: ["sh", "-c",
                    "kairos sweep merge /results/cells-1000/shard-* --out /results/cells-1000/merged && kairos sweep report /results/cells-1000/merged"]
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim: { claimName: kairos-results }
