# The shards of an armbench batch as an Indexed Job: pod K (JOB_COMPLETION_INDEX, 0 to N-1)
# judges shard K/N of /data/entries into /data/out/shards/K. completions and SHARDS must both
# be N. A pod that fails is retried by the Job (backoffLimitPerIndex) and resumes: what it had
# judged is reused. Then merge-job.yaml joins the shards (run.sh does both in order).
apiVersion: batch/v1
kind: Job
metadata:
  name: armbench-judge
  labels:
    app.kubernetes.io/name: armbench
    app.kubernetes.io/component: judge
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 2
  maxFailedIndexes: 4
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels:
        app.kubernetes.io/name: armbench
        app.kubernetes.io/component: judge
    spec:
      restartPolicy: Never
      # The image's user (deploy/container/Dockerfile); fsGroup makes the volume writable to it.
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        fsGroup: 10001
      containers:
        - name: judge
          image: armbench:latest
          # Kubernetes expands $(VAR) in command and args from the env below, in order.
          command: ["armbench"]
          args:
            - batch
            - $(ENTRIES)
            - --out
            - $(OUT)/shards/$(JOB_COMPLETION_INDEX)
            - --shard
            - $(JOB_COMPLETION_INDEX)/$(SHARDS)
            - --jobs
            - "2"
          env:
            # The Job sets this annotation (and the variable) for each pod; declared here so
            # that the expansion above does not depend on the variable being injected first.
            - name: JOB_COMPLETION_INDEX
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
            - name: SHARDS
              value: "4"
            - name: ENTRIES
              value: /data/entries
            - name: OUT
              value: /data/out
            - name: RAYON_NUM_THREADS
              value: "2"
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              memory: 2Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: armbench-data
