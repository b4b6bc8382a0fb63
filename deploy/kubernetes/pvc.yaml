# The volume every pod of the batch shares: the entries folder (/data/entries), the shard
# folders (/data/out/shards/K) and the merged output (/data/out). Shards run on several nodes
# at once, so it must be ReadWriteMany (NFS, CephFS, EFS, Filestore, Azure Files, ...): set
# storageClassName to such a class of your cluster.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: armbench-data
  labels:
    app.kubernetes.io/name: armbench
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 20Gi
