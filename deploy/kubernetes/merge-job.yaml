# The merge of the shards written by judge-job.yaml: /data/out/shards/0 .. N-1 into /data/out
# (results/, traces/, leaderboard.json) and the static site /data/out/site. Start it once the
# judge Job is complete (run.sh waits for it). armbench merge refuses, naming the shard or entry,
# when a shard is missing or unfinished, an entry is missing or judged twice, or the shards are
# of different batches; nothing is written then, and the Job fails.
apiVersion: batch/v1
kind: Job
metadata:
  name: armbench-merge
  labels:
    app.kubernetes.io/name: armbench
    app.kubernetes.io/component: merge
spec:
  completions: 1
  backoffLimit: 0
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels:
        app.kubernetes.io/name: armbench
        app.kubernetes.io/component: merge
    spec:
      restartPolicy: Never
      # The image's user (deploy/container/Dockerfile); fsGroup makes the volume writable to it.
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        fsGroup: 10001
      containers:
        - name: merge
          image: armbench:latest
          command: ["sh", "-c"]
          args:
            - |
              set -eu
              dirs=""
              k=0
              while [ "$k" -lt "$SHARDS" ]; do dirs="$dirs $OUT/shards/$k"; k=$((k + 1)); done
              armbench merge $dirs --out "$OUT" --entries "$ENTRIES"
              armbench-leaderboard "$OUT"
          env:
            - name: SHARDS
              value: "4"
            - name: ENTRIES
              value: /data/entries
            - name: OUT
              value: /data/out
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
            limits:
              memory: 4Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: armbench-data
