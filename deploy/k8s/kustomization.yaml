# kubectl apply -k deploy/k8s
# First put the bearer token in deploy/k8s/token (git ignores it), e.g.
#   openssl rand -hex 32 > deploy/k8s/token
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - configmap.yaml
  - service.yaml
  - statefulset.yaml
secretGenerator:
  - name: diamesh-auth
    files:
      - token
    options:
      # A fixed name: the StatefulSet mounts diamesh-auth, also when the
      # Secret is made by hand (kubectl create secret, for apply -f).
      disableNameSuffixHash: true
# To run an image from your registry:
#   cd deploy/k8s && kustomize edit set image diamesh=REGISTRY/diamesh:TAG
images:
  - name: diamesh
    newTag: latest
