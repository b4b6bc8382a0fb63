# `kubectl apply -k deploy/kubernetes` creates the volume and the judge Job; the merge Job is
# applied by run.sh once the judge Job is complete (Kubernetes has no dependencies between Jobs).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - pvc.yaml
  - judge-job.yaml
